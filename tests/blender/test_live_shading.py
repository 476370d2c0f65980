"""Live shading (``Object.codim.live``): the "Codim Shading" Geometry Nodes modifier lights what
Blender draws, and must equal the numpy engine's bake of the same drawn geometry within one 8-bit
level (1/255), for every kind of object, lamp and camera, follow lamps and cameras with no operator
called, shade Blender's own procedural hair, and keep working in a Blender without Codim."""

import os
import pathlib
import subprocess
import sys

import bpy
import helpers
import numpy as np
import pytest

SHADING = "codim_shading"
LEVEL = 1.0 / 255.0


# ------------------------------------------------------------------------------------------------
# live equals the bake of what is drawn


def test_live_adds_one_modifier_last_and_removes_only_it(mods):
    helpers.lamp()
    obj = helpers.sphere(24, 12)
    obj.modifiers.new("Bend", "SIMPLE_DEFORM")
    obj.codim.live = True
    assert [m.name for m in obj.modifiers] == ["Bend", "Codim Shading"]
    assert obj.modifiers[-1].type == "NODES"
    assert mods.materials.has_display_material(obj)
    assert obj.data.color_attributes.active_color_name == SHADING
    before = {a.name for a in obj.data.attributes}
    obj.codim.live = False
    assert [m.name for m in obj.modifiers] == ["Bend"]
    assert {a.name for a in obj.data.attributes} == before


def test_subdivided_mesh_matches_the_bake_of_an_applied_copy(mods):
    helpers.lamp()
    helpers.camera()
    obj = helpers.sphere(24, 12, k_specular=0.4, shininess=12.0)
    obj.modifiers.new("Subdivision", "SUBSURF").levels = 2
    obj.codim.live = True
    live = helpers.live_colours(obj)
    assert len(live) > len(obj.data.vertices) * 3  # the drawn, subdivided points
    helpers.assert_close(live, helpers.baked(mods, helpers.applied_copy(obj)))


def test_shape_keyed_mesh_matches_the_bake_of_an_applied_copy(mods):
    helpers.lamp()
    obj = helpers.sphere(24, 12)
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Squash")
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    key.data.foreach_get("co", co)
    co = co.reshape(-1, 3)
    co[:, 2] *= 0.3
    co[:, 0] += 0.4 * co[:, 2]
    key.data.foreach_set("co", co.ravel())
    key.value = 0.8
    obj.codim.live = True
    live = helpers.live_colours(obj)
    reference = helpers.baked(mods, helpers.applied_copy(obj))
    helpers.assert_close(live, reference)
    plain = helpers.sphere(24, 12)
    plain.codim.live = True
    assert np.abs(helpers.live_colours(plain) - live).max() > 0.05  # the shape key is seen


def _stretch_and_subdivide(tree, geometry):
    """Set Position by position * (0.5, -0.3, 0.8) (a deformation), then Subdivide Mesh (a generator)."""
    subdivide = tree.nodes.new("GeometryNodeSubdivideMesh")
    tree.links.new(helpers.offset(tree, geometry, (0.5, -0.3, 0.8)), subdivide.inputs["Mesh"])
    return subdivide.outputs[0]


@pytest.mark.parametrize("deform", ["armature", "geometry nodes"])
def test_armature_and_geometry_nodes_match_the_bake_of_an_applied_copy(mods, deform):
    helpers.lamp()
    helpers.camera()
    obj = helpers.sphere(24, 12, k_specular=0.4, shininess=12.0)
    obj.codim.live = True
    before = helpers.live_colours(obj)
    if deform == "armature":
        helpers.armature_deformed(obj)
    else:
        helpers.nodes_modifier(obj, _stretch_and_subdivide)
    mods.live_stack.move_last(obj)
    live = helpers.live_colours(obj)
    if deform == "geometry nodes":
        assert len(live) > len(obj.data.vertices) * 3  # the generated points
    else:
        assert np.abs(live - before).max() > 0.1  # the pose is seen
    helpers.assert_close(live, helpers.baked(mods, helpers.applied_copy(obj)))


@pytest.mark.parametrize("kind", ["SUN", "POINT", "SPOT", "AREA"])
def test_each_lamp_type_in_colour(mods, kind):
    lamp = helpers.lamp(kind, location=(2.5, -2.0, 3.0), color=(1.0, 0.6, 0.3))
    helpers.aim(lamp, (0.3, 0.0, 0.0))
    obj = helpers.sphere(24, 12)
    obj.location = (0.3, 0.2, -0.1)
    obj.codim.live = True
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))


def test_several_lamps_and_specular_from_a_perspective_camera(mods):
    for kind, place in (("SUN", (0, 0, 5)), ("POINT", (3, 1, 2)), ("SPOT", (-2, -3, 3)), ("AREA", (0, 4, 1))):
        helpers.aim(helpers.lamp(kind, location=place, color=(0.9, 0.8, 1.0)))
    helpers.camera(kind="PERSP")
    obj = helpers.sphere(24, 12, k_specular=0.6, shininess=30.0)
    obj.codim.live = True
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))


def test_whole_and_fractional_shininess_match_the_bake(mods):
    """clamp(S)^e by squaring for a whole e below 2^10 and by Power otherwise: each as baked."""
    helpers.lamp()
    helpers.camera(kind="PERSP")
    obj = helpers.sphere(24, 12, k_specular=0.8, shininess=20.0)
    obj.codim.live = True
    seen = []
    for e in (20.0, 20.5, 1.0, 7.0, 1023.0, 1024.0, 3.25):
        obj.codim.shininess = e
        live = helpers.live_colours(obj)
        helpers.assert_close(live, helpers.baked(mods, obj))
        seen.append(live)
    assert np.abs(seen[0] - seen[1]).max() > 1e-3  # the exponent reaches the highlight
    assert np.abs(seen[2] - seen[3]).max() > 0.05


def test_specular_from_an_orthographic_camera(mods):
    helpers.lamp()
    camera = helpers.camera(kind="ORTHO")
    obj = helpers.sphere(24, 12, k_specular=0.8, shininess=8.0)
    obj.codim.live = True
    ortho = helpers.live_colours(obj)
    helpers.assert_close(ortho, helpers.baked(mods, obj))
    camera.data.type = "PERSP"  # the camera type reaches the tree through a driver
    persp = helpers.live_colours(obj)
    helpers.assert_close(persp, helpers.baked(mods, obj))
    assert np.abs(ortho - persp).max() > 0.01


def test_codim_objects_use_their_analytic_frames(mods):
    helpers.lamp()
    helpers.camera()
    bpy.ops.codim.add_torus(dimension=4, resolution_u=24, resolution_v=24)
    torus = bpy.context.active_object
    torus.codim.k_specular = 0.3
    bpy.ops.codim.add_torus_curve(dimension=3)
    curve = bpy.context.active_object
    curve.codim.compensation = "AUTO"
    for obj in (torus, curve):
        obj.codim.live = True
        helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))
    torus.codim.rotation[0] = 0.8  # re-projected: positions and tangents follow
    helpers.assert_close(helpers.live_colours(torus), helpers.baked(mods, torus))
    bend = torus.modifiers.new("Twist", "SIMPLE_DEFORM")  # deformed: the frames of what is drawn
    bend.deform_method = "TWIST"
    bend.angle = 1.2
    mods.live_stack.move_last(torus)
    helpers.assert_close(helpers.live_colours(torus), helpers.baked(mods, torus))
    torus.codim.live = False  # the tangents kept for live shading go with it
    assert not [a.name for a in torus.data.attributes if a.name.startswith("codim_tangent")]


@pytest.mark.parametrize("dimension", [3, 4])
def test_a_closed_curve_a_modifier_moves_is_lit_closed_at_its_seam(mods, dimension):
    """Codim closes a curve by repeating its first point at its end (``objects.close_strands``; Blender's
    cyclic flag stays off). Moved by a modifier, it is lit by the tangents of the drawn points: at
    the seam the bake's run across it (``frames.polyline_tangents`` on the closed strand, skipping
    the zero closing chord), and so must live's (the soak: a turned 4D curve with a Geometry Nodes
    modifier after its View, 25/255 from its bake at the two seam points)."""
    helpers.lamp()
    helpers.camera()
    bpy.ops.codim.add_torus_curve(dimension=dimension, samples=48)
    curve = bpy.context.active_object
    assert mods.objects.curve_cyclic(curve.data).all()
    if dimension == 4:
        curve.codim.rotation[2] = 0.8
    curve.codim.live = True
    helpers.nodes_modifier(curve, helpers.offset)
    mods.live_stack.move_last(curve)
    assert mods.subject.may_deform(curve)
    helpers.assert_close(helpers.live_colours(curve), helpers.baked(mods, curve))


def test_fur_with_conditioning_and_attenuation(mods):
    helpers.lamp("SUN", rotation=(0.9, 0.1, 0.3))
    helpers.lamp("POINT", location=(-2.0, 1.0, 2.0))
    helpers.camera()
    surface = helpers.sphere(24, 12)
    surface.rotation_euler = (0.3, 0.0, 0.5)
    surface.scale = (1.5, 1.5, 1.5)
    bpy.ops.codim.add_fur(count=1500, length=0.3, segments=3, direction_random=0.4)
    fur = bpy.context.active_object
    fur.codim.density = 0.6
    fur.codim.k_specular = 0.2
    fur.codim.live = True
    live = helpers.live_colours(fur)
    reference = helpers.baked(mods, fur)
    helpers.assert_close(live, reference)
    fur.codim.condition = False
    assert np.abs(helpers.live_colours(fur) - live).max() > 0.05  # conditioning is on the live path
    helpers.assert_close(helpers.live_colours(fur), helpers.baked(mods, fur))


def test_deformed_fur_samples_its_surface_when_baked_as_when_live(mods):
    """Fur whose points a modifier moves no longer matches the coat depths it was grown with: bake
    and live both sample its surface at the roots' UVs (one predicate, ``subject``)."""
    helpers.lamp("SUN", rotation=(0.9, 0.1, 0.3))
    helpers.camera()
    surface = helpers.sphere(24, 12)
    surface.rotation_euler = (0.3, 0.0, 0.5)
    bpy.ops.codim.add_fur(count=800, length=0.3, segments=3, direction_random=0.4)
    fur = bpy.context.active_object
    fur.codim.density, fur.codim.k_specular = 0.6, 0.2
    helpers.nodes_modifier(fur, helpers.offset)
    lit = mods.subject.subject(fur)
    assert lit.deformed and lit.roots == mods.subject.ROOT_SURFACE
    fur.codim.live = True
    helpers.assert_close(helpers.live_colours(fur), helpers.baked(mods, fur))


def test_roots_sampled_in_object_space_are_the_world_ones_mapped_back(mods):
    """Lit in its own coordinates ('AMBIENT'), deformed fur samples the same surface normals, taken
    to its object space by the transpose of its own linear map."""
    surface = helpers.sphere(24, 12)
    surface.rotation_euler = (0.3, 0.0, 0.5)
    surface.scale = (1.0, 1.4, 0.8)
    bpy.ops.codim.add_fur(count=200, length=0.3, segments=3)
    fur = bpy.context.active_object
    helpers.nodes_modifier(fur, helpers.offset)
    from mathutils import Matrix

    fur.matrix_world = fur.matrix_world @ Matrix.Rotation(0.7, 4, "X")
    bpy.context.view_layer.update()
    scene, depsgraph = bpy.context.scene, bpy.context.evaluated_depsgraph_get()
    normals = {}
    for space in ("PROJECTED", "AMBIENT"):
        lit = mods.subject.subject(fur, deformed=True, space=space)
        drawn, local = mods.gather.drawn(fur, scene, depsgraph)
        normals[space] = mods.gather.geometry(fur, lit, depsgraph, drawn, local).fur[0]
    back = normals["PROJECTED"] @ np.array(fur.matrix_world, dtype=np.float64)[:3, :3]
    back /= np.linalg.norm(back, axis=1, keepdims=True)
    np.testing.assert_allclose(normals["AMBIENT"], back, atol=2e-6)
    assert np.abs(normals["AMBIENT"] - normals["PROJECTED"]).max() > 0.1  # the two spaces differ


def test_strands_off_the_uv_map_get_the_ambient_term_and_the_bake_says_so(mods):
    helpers.lamp("SUN", rotation=(0.9, 0.1, 0.3))
    helpers.camera()
    helpers.sphere(24, 12)
    bpy.ops.codim.add_fur(count=200, length=0.3, segments=3)
    fur = bpy.context.active_object
    helpers.nodes_modifier(fur, helpers.offset)
    # hair grown otherwise (no root triangles kept at growth) finds its roots by their UV
    fur.data.attributes.remove(fur.data.attributes["codim_root_weights"])
    uv = fur.data.attributes["surface_uv_coordinate"]
    off = np.empty(len(uv.data) * 2, dtype=np.float32)
    uv.data.foreach_get("vector", off)
    off[:20] = 7.0  # ten strands' roots on no face of the UV map
    uv.data.foreach_set("vector", off)
    rgba, messages = mods.bake.compute(fur, bpy.context.scene)
    assert any("10 strands have roots on no face of the UV map 'UVMap'" in m for m in messages), messages
    ambient = np.float32(fur.codim.k_ambient) * np.float32(fur.codim.color)
    per = len(fur.data.points) // len(fur.data.curves)
    np.testing.assert_allclose(rgba[: 10 * per, :3], np.broadcast_to(ambient, (10 * per, 3)), atol=1e-6)
    assert (rgba[10 * per :, :3] > ambient + 0.01).any()
    fur.codim.live = True
    helpers.assert_close(helpers.live_colours(fur), rgba)


def test_linked_duplicates_are_each_lit_by_their_own_transform(mods):
    helpers.lamp()
    first = helpers.sphere(24, 12)
    first.codim.live = True
    second = first.copy()  # Alt+D: the same mesh
    helpers.link(second)
    second.location = (3.0, 0.0, 0.0)
    second.rotation_euler = (1.2, 0.0, 0.7)
    assert second.data is first.data
    a, b = helpers.live_colours(first), helpers.live_colours(second)
    helpers.assert_close(a, helpers.baked(mods, first))
    helpers.assert_close(b, helpers.baked(mods, second))
    assert np.abs(a - b).max() > 0.1


TRANSFORMS = {
    # a similarity: lit in the object's own space, with no per-point transform
    "rotated and scaled": ((0.7, -0.4, 1.1), (2.5, 2.5, 2.5)),
    "mirrored": ((0.3, 0.2, 0.0), (-0.6, 0.6, 0.6)),
    # anything else: lit in world space
    "non-uniform scale": ((0.5, 0.0, 0.9), (1.0, 0.4, 2.2)),
}


@pytest.mark.parametrize("transform", list(TRANSFORMS))
def test_any_object_transform_matches_the_bake(mods, transform):
    rotation, scale = TRANSFORMS[transform]
    helpers.aim(helpers.lamp("POINT", location=(3.0, -2.0, 2.5)))
    helpers.lamp("SUN", rotation=(0.9, 0.1, 0.3))
    helpers.camera()
    obj = helpers.sphere(24, 12, k_specular=0.5, shininess=15.0)
    obj.rotation_euler, obj.scale = rotation, scale
    bpy.ops.codim.add_fur(count=800, length=0.3, segments=3, direction_random=0.4)
    fur = bpy.context.active_object
    fur.codim.density = 0.5
    fur.codim.k_specular = 0.3
    bpy.ops.codim.add_torus(dimension=4, resolution_u=24, resolution_v=24)  # analytic frames
    torus = bpy.context.active_object
    torus.rotation_euler, torus.scale = rotation, scale
    torus.codim.k_specular = 0.3
    for each in (obj, fur, torus):
        each.codim.live = True
        assert mods.live_inputs.inputs(each)["Analytic Frame"] == (each is not obj)
        helpers.assert_close(helpers.live_colours(each), helpers.baked(mods, each))


def _uneven_strands(count=60, seed=3):
    """A plain hair curves object (no surface) with unevenly spaced points along bent strands,
    where Blender's curve tangents (chord bisectors) and the bake's differ."""
    rng = np.random.default_rng(seed)
    curves = bpy.data.hair_curves.new("Uneven")
    curves.add_curves([5] * count)
    s = np.cumsum(rng.uniform(0.05, 0.6, (count, 5)), axis=1)
    s -= s[:, :1]
    angle = rng.uniform(0, 2 * np.pi, (count, 1))
    points = np.stack([np.cos(angle) + 0.3 * s, np.sin(angle) + 0.6 * s**2, 0.8 * s], axis=-1)
    curves.attributes["position"].data.foreach_set("vector", points.astype(np.float32).ravel())
    return helpers.link(bpy.data.objects.new("Uneven", curves))


def test_hair_keeps_the_bakes_strand_tangents_in_step_with_its_points(mods, drawn):
    helpers.lamp("SUN", rotation=(1.1, 0.3, 0.2))
    helpers.camera()
    obj = _uneven_strands()
    obj.codim.k_specular = 0.4
    obj.codim.live = True
    live = helpers.live_colours(obj)
    helpers.assert_close(live, helpers.baked(mods, obj))
    assert not drawn.attribute(obj, "codim_drawn_frames").any()  # the kept tangents are in use
    # an edit of the points in Object Mode: the kept tangents follow on the next update
    position = obj.data.attributes["position"]
    points = np.empty(len(position.data) * 3, dtype=np.float32)
    position.data.foreach_get("vector", points)
    points = points.reshape(-1, 3)
    points[:, 2] *= -1.5
    position.data.foreach_set("vector", points.ravel())
    obj.data.update_tag()
    bpy.context.view_layer.update()  # its handler recomputes the tangents
    edited = helpers.live_colours(obj)
    assert np.abs(edited - live).max() > 0.05
    helpers.assert_close(edited, helpers.baked(mods, obj))
    # in Edit Mode a stroke would wait for them: Blender's curve tangents stand in until Object Mode
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    points[:, 0] += 0.4 * points[:, 2] ** 2
    position.data.foreach_set("vector", points.ravel())
    obj.data.update_tag()
    bpy.context.view_layer.update()
    assert drawn.attribute(obj, "codim_drawn_frames").all()  # the group sees points off their rest
    bpy.ops.object.mode_set(mode="OBJECT")
    bpy.context.view_layer.update()
    assert not drawn.attribute(obj, "codim_drawn_frames").any()
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))


def _workbench(tmp_path, name):
    """A Workbench render (Solid mode's engine) of the scene as float RGB (H, W, 3), linear."""
    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.render_aa = "OFF"
    scene.render.dither_intensity = 0.0
    scene.render.resolution_x = scene.render.resolution_y = 176
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.filepath = str(tmp_path / f"{name}.exr")
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(scene.render.filepath)
    pixels = np.array(image.pixels[:], dtype=np.float32).reshape(176, 176, -1)[:, :, :3]
    bpy.data.images.remove(image)
    return pixels


def test_solid_mode_shows_the_live_colours_as_they_are(mods, tmp_path):
    """Live sets Solid mode (and Workbench renders) to Flat lighting with attribute colours, and
    what Workbench draws is the live colour of each vertex: Studio lighting would light it again."""
    helpers.lamp("POINT", location=(0.4, -0.3, 0.9), energy=60.0)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=12, y_subdivisions=12, size=2.0)
    grid = bpy.context.active_object
    own = grid.data.color_attributes.new("Col", "BYTE_COLOR", "POINT")  # the user's own, active
    grid.data.color_attributes.active_color = own
    grid.codim.live = True
    shading = bpy.context.scene.display.shading
    assert (shading.light, shading.color_type) == ("FLAT", "VERTEX")
    camera = helpers.camera(kind="ORTHO", location=(0.0, 0.0, 5.0))
    camera.rotation_euler = (0.0, 0.0, 0.0)
    camera.data.ortho_scale = 2.0  # the grid fills the frame
    live = helpers.live_colours(grid)[:, :3]
    assert np.ptp(live) > 0.1
    co = np.empty(len(grid.data.vertices) * 3, dtype=np.float32)
    grid.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    inner = np.flatnonzero((np.abs(co[:, 0]) < 0.95) & (np.abs(co[:, 1]) < 0.95))
    # the four pixels around each inner vertex (rows from the bottom, as Blender stores images)
    column = np.round((co[inner, 0] + 1.0) / 2.0 * 176).astype(int)
    row = np.round((co[inner, 1] + 1.0) / 2.0 * 176).astype(int)

    def around(pixels):
        return 0.25 * sum(pixels[row + dr, column + dc] for dr in (-1, 0) for dc in (-1, 0))

    flat = around(_workbench(tmp_path, "flat"))
    error = np.abs(flat - live[inner]).max()
    assert error <= 2.0 * LEVEL, f"Solid mode differs from the live colours by {error:.4g}"
    shading.light = "STUDIO"
    assert np.abs(around(_workbench(tmp_path, "studio")) - live[inner]).max() > 0.05


# ------------------------------------------------------------------------------------------------
# following the scene without an operator


def test_colours_follow_a_turning_lamp_and_a_moving_camera(mods):
    lamp = helpers.lamp()
    camera = helpers.camera()
    obj = helpers.sphere(24, 12, k_specular=0.7, shininess=10.0)
    obj.codim.live = True
    first = helpers.live_colours(obj)
    lamp.rotation_euler = (-0.7, 0.9, 0.0)
    turned = helpers.live_colours(obj)
    assert np.abs(turned - first).max() > 0.1
    helpers.assert_close(turned, helpers.baked(mods, obj))
    lamp.data.color = (0.2, 0.5, 1.0)
    lamp.data.energy = 3.0
    recoloured = helpers.live_colours(obj)
    assert np.abs(recoloured - turned).max() > 0.1
    helpers.assert_close(recoloured, helpers.baked(mods, obj))
    camera.location = (-5.0, 2.0, 1.0)
    helpers.aim(camera)
    moved = helpers.live_colours(obj)
    assert np.abs(moved - recoloured).max() > 0.02
    helpers.assert_close(moved, helpers.baked(mods, obj))
    obj.location = (1.0, 2.0, 0.5)
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))


def test_adding_and_removing_a_lamp_relights(mods):
    obj = helpers.sphere(24, 12)
    helpers.camera()
    obj.codim.live = True
    default = helpers.live_colours(obj)
    helpers.assert_close(default, helpers.baked(mods, obj))  # the default light, from the camera
    lamp = helpers.lamp("POINT", location=(0.0, -3.0, 0.5))
    lit = helpers.live_colours(obj)
    assert np.abs(lit - default).max() > 0.1
    helpers.assert_close(lit, helpers.baked(mods, obj))
    bpy.data.objects.remove(lamp)
    assert np.abs(helpers.live_colours(obj) - default).max() <= LEVEL


def test_settings_reach_the_modifier(mods):
    helpers.lamp()
    obj = helpers.sphere(24, 12)
    obj.codim.live = True
    before = helpers.live_colours(obj)
    obj.codim.color = (0.1, 0.9, 0.2)
    obj.codim.compensation = "CUSTOM"
    obj.codim.exponent = 3.0
    after = helpers.live_colours(obj)
    assert np.abs(after - before).max() > 0.1
    helpers.assert_close(after, helpers.baked(mods, obj))


# ------------------------------------------------------------------------------------------------
# what cannot be live, the stack, undo


def test_ordinary_objects_lit_in_their_own_space_are_not_live_codim_objects_are(mods):
    bpy.ops.mesh.primitive_torus_add()
    torus = bpy.context.active_object
    torus.codim.space = "AMBIENT"
    assert mods.live_problems.why_not_live(torus) == mods.live_problems.AMBIENT_NOTE
    assert not mods.codim_modifiers.is_live(torus)
    torus.codim.live = True
    assert not torus.codim.live and not mods.codim_modifiers.is_live(torus)
    assert "n-space" in torus.codim.note
    for dimension in (3, 4):  # Codim's objects are lit by their View modifier
        bpy.ops.codim.add_torus(dimension=dimension, resolution_u=12, resolution_v=12)
        clifford = bpy.context.active_object
        clifford.codim.space = "AMBIENT"
        assert mods.live_problems.why_not_live(clifford) is None
        clifford.codim.live = True
        assert mods.codim_modifiers.is_live(clifford)
        helpers.assert_close(helpers.live_colours(clifford), helpers.baked(mods, clifford))


def test_a_modifier_moved_after_it_is_reported_and_moved_last(mods):
    obj = helpers.sphere(24, 12)
    obj.codim.live = True
    obj.modifiers.new("Later", "SIMPLE_DEFORM")
    bpy.context.view_layer.update()  # a modifier added goes before it (test_live_paths)
    obj.modifiers.move(1, 0)
    bpy.context.view_layer.update()
    assert not mods.live_stack.is_last(obj)
    with bpy.context.temp_override(active_object=obj, object=obj):
        assert bpy.ops.codim.live_move_last() == {"FINISHED"}
    assert [m.name for m in obj.modifiers] == ["Later", "Codim Shading"]


def test_new_codim_objects_start_live_unless_the_scene_says_no(mods):
    bpy.ops.codim.add_torus(dimension=3, resolution_u=12, resolution_v=8)
    assert mods.codim_modifiers.is_live(bpy.context.active_object)
    bpy.context.scene.codim.live_new_objects = False
    bpy.ops.codim.add_torus(dimension=3, resolution_u=12, resolution_v=8)
    assert not mods.codim_modifiers.is_live(bpy.context.active_object)


def test_undo_and_redo_of_toggling_live():
    assert bpy.ops.ed.undo_push(message="empty") == {"FINISHED"}  # 0
    name = helpers.sphere(24, 12).name
    assert bpy.ops.ed.undo_push(message="sphere") == {"FINISHED"}  # 1
    bpy.data.objects[name].codim.live = True
    assert bpy.ops.ed.undo_push(message="live") == {"FINISHED"}  # 2
    assert bpy.ops.ed.undo_history(item=1) == {"FINISHED"}
    obj = bpy.data.objects[name]
    assert not obj.codim.live and "Codim Shading" not in obj.modifiers
    assert bpy.ops.ed.undo_history(item=2) == {"FINISHED"}
    obj = bpy.data.objects[name]
    assert obj.codim.live and "Codim Shading" in obj.modifiers
    assert SHADING in helpers.evaluated(obj).data.attributes


# ------------------------------------------------------------------------------------------------
# Blender's own procedural hair


def _hair_groups():
    """Generate and Interpolate Hair Curves, appended from the Essentials library as a user does."""
    root = pathlib.Path(bpy.utils.system_resource("DATAFILES")) / "assets"
    path = next(
        p
        for p in (
            root / "nodes" / "procedural_hair_node_assets.blend",
            root / "geometry_nodes" / "procedural_hair_node_assets.blend",
        )
        if p.exists()
    )
    with bpy.data.libraries.load(str(path)) as (_source, target):
        target.node_groups = ["Generate Hair Curves", "Interpolate Hair Curves"]
    return {group.name: group for group in target.node_groups}


def _set_modifier_input(mods, mod, name, value, kind=None, optional=False):
    """Set the group input ``name``; ``optional``: skip it when this Blender's group has none."""
    item = next(
        (
            i
            for i in mod.node_group.interface.items_tree
            if i.item_type == "SOCKET"
            and i.in_out == "INPUT"
            and i.name == name
            and (kind is None or i.socket_type == kind)
        ),
        None,
    )
    if item is None and optional:
        return
    assert item is not None, f"{mod.node_group.name} has no input {name!r}"
    if item.socket_type == "NodeSocketVector":  # a field input: read the named attribute
        mods.modifier_inputs.read_attribute(mod, item.identifier, value)
    else:
        mods.modifier_inputs.write(mod, item.identifier, value)


def _hair_object(surface, name="Hair"):
    curves = bpy.data.hair_curves.new(name)
    curves.surface = surface
    curves.surface_uv_map = "UVMap"
    obj = helpers.link(bpy.data.objects.new(name, curves))
    obj.parent = surface
    return obj


def _uv_root_normals(surface, uv):
    """Reference root normals (S, 3), world space: the surface's vertex normals interpolated in
    the triangle of its UV map that contains each root's UV (numpy, independent of the nodes)."""
    mesh = surface.data
    mesh.calc_loop_triangles()
    loops = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("loops", loops)
    verts = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", verts)
    uvs = np.empty(len(mesh.loops) * 2, dtype=np.float32)
    mesh.uv_layers["UVMap"].data.foreach_get("uv", uvs)
    tri_uv = uvs.reshape(-1, 2)[loops].reshape(-1, 3, 2).astype(np.float64)
    normals = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertex_normals.foreach_get("vector", normals)
    tri_n = normals.reshape(-1, 3)[verts].reshape(-1, 3, 3).astype(np.float64)
    a, b, c = tri_uv[None, :, 0], tri_uv[None, :, 1], tri_uv[None, :, 2]
    p = uv[:, None, :2].astype(np.float64)
    v0, v1, v2 = b - a, c - a, p - a
    den = v0[..., 0] * v1[..., 1] - v1[..., 0] * v0[..., 1]
    den = np.where(np.abs(den) > 1e-18, den, np.inf)
    w1 = (v2[..., 0] * v1[..., 1] - v1[..., 0] * v2[..., 1]) / den
    w2 = (v0[..., 0] * v2[..., 1] - v2[..., 0] * v0[..., 1]) / den
    w0 = 1.0 - w1 - w2
    inside = np.minimum(np.minimum(w0, w1), w2)
    best = inside.argmax(axis=1)
    rows = np.arange(len(uv))
    assert (inside[rows, best] > -1e-4).all()  # every root lies on the UV map
    bary = np.stack([w0[rows, best], w1[rows, best], w2[rows, best]], axis=1)
    local = np.einsum("sk,skn->sn", bary, tri_n[best])
    world = local @ np.linalg.inv(np.array(surface.matrix_world)[:3, :3])
    return world / np.linalg.norm(world, axis=1, keepdims=True)


def _engine_reference(mods, engine, obj, density):
    """What the model gives for the drawn strands of ``obj``: the numpy engine on the evaluated
    points, conditioned by the UV-sampled root normals and attenuated by the height of each point
    below its strand's tip, above the root's tangent plane."""
    data = helpers.evaluated(obj).data
    points = np.empty(len(data.points) * 3, dtype=np.float32)
    data.position_data.foreach_get("vector", points)
    m = np.array(obj.matrix_world, dtype=np.float64)
    points = (points.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]).astype(np.float32)
    offsets = np.empty(len(data.curves) + 1, dtype=np.int32)
    data.curve_offset_data.foreach_get("value", offsets)
    counts = np.diff(offsets)
    uv = np.empty(len(data.curves) * 2, dtype=np.float32)
    data.attributes["surface_uv_coordinate"].data.foreach_get("vector", uv)
    normals = np.repeat(_uv_root_normals(obj.data.surface, uv.reshape(-1, 2)), counts, axis=0).astype(np.float32)
    tips = np.repeat(points[offsets[1:] - 1], counts, axis=0)
    height = np.maximum(np.einsum("ij,ij->i", tips - points, normals), 0.0).astype(np.float32)
    tangent, _ = engine.frames.polyline_tangents(points, counts)
    scene = bpy.context.scene
    lights, _ = mods.scene_data.scene_lights(scene, 0.5 * (points.min(axis=0) + points.max(axis=0)))
    material = mods.bake._material(obj.codim)
    return engine.shading.shade(
        points,
        tangent,
        material,
        lights,
        eye=tuple(scene.camera.location),
        surface_normal=normals,
        condition=True,
        height=height,
        density=density,
        exponent=1.0,
    )


def test_blender_generate_and_interpolate_hair_curves_are_shaded_on_every_strand(mods, engine):
    helpers.lamp("SUN", rotation=(0.7, -0.3, 0.2))
    helpers.lamp("POINT", location=(1.5, -2.0, 1.0))
    helpers.camera()
    groups = _hair_groups()
    surface = helpers.sphere(24, 12)
    bpy.ops.object.shade_smooth()
    surface.rotation_euler = (0.2, 0.0, 0.4)

    generated = _hair_object(surface, "Generated")
    mod = generated.modifiers.new("Generate", "NODES")
    mod.node_group = groups["Generate Hair Curves"]
    _set_modifier_input(mods, mod, "Surface", surface, "NodeSocketObject")
    _set_modifier_input(mods, mod, "Surface UV Map", "UVMap")
    _set_modifier_input(mods, mod, "Hair Length", 0.4)
    _set_modifier_input(mods, mod, "Density", 60.0)
    _set_modifier_input(mods, mod, "Control Points", 5)

    guides = mods.fur.make_fur(surface, count=60, length=0.35, segments=3, direction_random=0.3)
    mod = guides.modifiers.new("Interpolate", "NODES")
    mod.node_group = groups["Interpolate Hair Curves"]
    # from 5.2 the group takes the guides' attached surface and has no surface inputs
    _set_modifier_input(mods, mod, "Surface", surface, "NodeSocketObject", optional=bpy.app.version >= (5, 2, 0))
    _set_modifier_input(mods, mod, "Surface UV Map", "UVMap", optional=bpy.app.version >= (5, 2, 0))
    _set_modifier_input(mods, mod, "Density", 80.0)

    for obj in (generated, guides):
        obj.codim.density = 0.5
        obj.codim.live = True
        assert obj.modifiers[-1].name == "Codim Shading"
        drawn = helpers.evaluated(obj).data
        assert len(drawn.points) > 2 * max(len(obj.data.points), 100)  # the node groups' strands
        live = helpers.live_colours(obj)
        reference = _engine_reference(mods, engine, obj, 0.5)
        helpers.assert_close(live, reference)
        assert (live[:, :3].max(axis=1) > 0.0).all()  # no black points


def _applied_generated_hair(mods, groups, surface, name="Applied"):
    """Hair made with Blender's Generate Hair Curves on ``surface`` and applied: plain hair curves
    attached to the surface (``surface``, ``surface_uv_coordinate``), no modifiers, no root normals."""
    hair = _hair_object(surface, name)
    mod = hair.modifiers.new("Generate", "NODES")
    mod.node_group = groups["Generate Hair Curves"]
    _set_modifier_input(mods, mod, "Surface", surface, "NodeSocketObject")
    _set_modifier_input(mods, mod, "Surface UV Map", "UVMap")
    _set_modifier_input(mods, mod, "Hair Length", 0.4)
    _set_modifier_input(mods, mod, "Density", 60.0)
    _set_modifier_input(mods, mod, "Control Points", 6)
    bpy.context.view_layer.update()
    with bpy.context.temp_override(object=hair, active_object=hair, selected_objects=[hair]):
        assert bpy.ops.object.modifier_apply(modifier=mod.name) == {"FINISHED"}
    assert not hair.modifiers and len(hair.data.curves) > 100
    assert "surface_uv_coordinate" in hair.data.attributes
    return hair


def test_applied_blender_hair_is_lit_by_its_surface_in_the_bake_as_live(mods, engine):
    """The one predicate of what is drawn (``subject``): hair attached to a surface is conditioned
    and attenuated by the surface's normals at its roots' UVs when baked, as when live."""
    helpers.lamp("SUN", rotation=(0.7, -0.3, 0.2))
    helpers.lamp("POINT", location=(1.5, -2.0, 1.0))
    helpers.camera()
    groups = _hair_groups()
    surface = helpers.sphere(24, 12)
    bpy.ops.object.shade_smooth()
    surface.rotation_euler = (0.2, 0.0, 0.4)
    hair = _applied_generated_hair(mods, groups, surface)
    hair.codim.density = 0.5
    hair.codim.k_specular = 0.3
    reference = _engine_reference(mods, engine, hair, 0.5)
    helpers.assert_close(helpers.baked(mods, hair), reference)
    hair.codim.live = True
    helpers.assert_close(helpers.live_colours(hair), reference)
    helpers.assert_close(helpers.baked(mods, hair), helpers.live_colours(hair))
    subject = mods.subject.subject(hair)
    assert (subject.kind, subject.roots) == ("FIBRE", mods.subject.ROOT_SURFACE)


# ------------------------------------------------------------------------------------------------
# a saved file, in a Blender without Codim

_WITHOUT_CODIM = r"""
import sys
import bpy
import numpy as np

bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
assert not hasattr(bpy.types.Object, "codim"), "Codim is installed in this Blender"
scene = bpy.context.scene
obj = bpy.data.objects["Sphere"]
out = {}

def colours():
    data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    attribute = data.attributes["codim_shading"]
    values = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", values)
    return values.reshape(-1, 4)

for frame in (1, 12):
    scene.frame_set(frame)
    out[f"frame{frame}"] = colours()
bpy.data.objects["Point"].location = (-2.0, -2.0, 1.0)
bpy.context.view_layer.update()
out["moved"] = colours()
scene.render.filepath = sys.argv[3]
bpy.ops.render.render(write_still=True)
np.savez(sys.argv[2], **out)
"""


def test_a_saved_file_relights_and_renders_without_codim(mods, tmp_path):
    scene = bpy.context.scene
    sun = helpers.lamp("SUN")
    sun.keyframe_insert("rotation_euler", frame=1)
    sun.rotation_euler = (-0.8, 0.5, 0.0)
    sun.keyframe_insert("rotation_euler", frame=12)
    helpers.lamp("POINT", location=(2.0, -2.0, 1.0), color=(0.3, 0.6, 1.0))
    helpers.camera()
    obj = helpers.sphere(24, 12, k_specular=0.3)
    obj.name = "Sphere"
    obj.modifiers.new("Subdivision", "SUBSURF").levels = 1
    obj.codim.live = True
    blend = tmp_path / "live.blend"
    helpers.tiny_render(scene, tmp_path / "with.png")
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)

    home = tmp_path / "home"
    env = dict(os.environ, **{f"BLENDER_USER_{k}": str(home / k.lower()) for k in ("EXTENSIONS", "CONFIG", "SCRIPTS")})
    result = subprocess.run(
        [sys.executable, "-c", _WITHOUT_CODIM, str(blend), str(tmp_path / "out.npz"), str(tmp_path / "without.png")],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    without = np.load(tmp_path / "out.npz")

    for frame in (1, 12):
        scene.frame_set(frame)
        here = helpers.live_colours(obj)
        assert np.abs(without[f"frame{frame}"] - here).max() <= LEVEL
        helpers.assert_close(here, helpers.baked(mods, helpers.applied_copy(obj)))
    assert np.abs(without["frame1"] - without["frame12"]).max() > 0.1  # the animated lamp re-lights
    bpy.data.objects["Point"].location = (-2.0, -2.0, 1.0)
    moved = helpers.live_colours(obj)
    assert np.abs(without["moved"] - moved).max() <= LEVEL
    assert np.abs(without["moved"] - without["frame12"]).max() > 0.02

    scene.frame_set(12)
    bpy.data.objects["Point"].location = (-2.0, -2.0, 1.0)
    bpy.ops.render.render(write_still=True)
    rendered = helpers.pixels(tmp_path / "with.png")
    assert rendered[..., :3].max() > 0.2
    assert np.abs(helpers.pixels(tmp_path / "without.png") - rendered).max() <= 2 * LEVEL
