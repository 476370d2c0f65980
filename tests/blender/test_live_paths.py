"""The live group decides from the geometry it receives which frames and root normals a point is
lit with (``shading_reads.as_data``: every point at its ``ndstore.REST`` position): the kept
tangents and stored root normals while the points are the data's, whatever the stack holds, else
those of what is drawn. The tests read the group's own choice back (``ndstore.DRAWN_FRAMES`` on the
evaluated geometry), and hold live to the bake of the same evaluated frame within 1/255."""

import bpy
import helpers
import numpy as np
import pytest

DRAWN = "codim_drawn_frames"


def _pass_through(tree, geometry):
    """A Geometry Nodes modifier that changes nothing (a Set Position with no offset)."""
    setter = tree.nodes.new("GeometryNodeSetPosition")
    tree.links.new(geometry, setter.inputs["Geometry"])
    return setter.outputs[0]


def _choice(drawn, obj):
    """The group's choice per point: True where lit with the frames of what is drawn."""
    values = drawn.attribute(obj, DRAWN)
    assert values is not None, "the live group stores its choice"
    return values[:, 0]


def _fur(**settings):
    helpers.lamp("SUN", rotation=(0.9, 0.1, 0.3))
    helpers.camera()
    surface = helpers.sphere(24, 12)
    surface.rotation_euler = (0.3, 0.0, 0.5)
    bpy.ops.codim.add_fur(count=600, length=0.3, segments=3, direction_random=0.4)
    fur = bpy.context.active_object
    fur.codim.density, fur.codim.k_specular = 0.6, 0.2
    for key, value in settings.items():
        setattr(fur.codim, key, value)
    fur.codim.live = True
    return surface, fur


def _move(obj, index, target):
    obj.modifiers.move(list(obj.modifiers).index(obj.modifiers[-1 if index is None else index]), target)


@pytest.mark.parametrize("where", ["before", "after"])
def test_a_harmless_modifier_before_or_after_keeps_the_fast_path(mods, drawn, where):
    _, fur = _fur()
    alone = helpers.live_colours(fur)
    assert not _choice(drawn, fur).any()
    helpers.nodes_modifier(fur, _pass_through)
    if where == "before":
        fur.modifiers.move(len(fur.modifiers) - 1, 0)
    names = [m.name for m in fur.modifiers]
    assert names.index("Deform") == (0 if where == "before" else len(names) - 1)
    assert not _choice(drawn, fur).any(), "a modifier that moves nothing keeps the kept frames"
    assert np.array_equal(helpers.live_colours(fur), alone)
    helpers.assert_close(helpers.live_colours(fur), helpers.baked(mods, fur))


def test_a_real_deformer_before_switches_to_the_drawn_frames(mods, drawn):
    _, fur = _fur()
    alone = helpers.live_colours(fur)
    helpers.nodes_modifier(fur, helpers.offset)
    fur.modifiers.move(len(fur.modifiers) - 1, 0)
    assert _choice(drawn, fur).all()
    live = helpers.live_colours(fur)
    assert np.abs(live - alone).max() > 0.05
    helpers.assert_close(live, helpers.baked(mods, fur))
    fur.modifiers["Deform"].show_viewport = False  # hidden in the viewport, on in renders
    assert not _choice(drawn, fur).any(), "the viewport decides on what it evaluates"
    assert np.array_equal(helpers.live_colours(fur), alone)


def test_moved_points_of_the_data_light_as_drawn_until_the_tangents_follow(mods, drawn):
    """Points written into the data (a script, a sculpt stroke): the group sees them off their rest
    positions at once and lights what is drawn; the handler then keeps tangents and rest again."""
    _, fur = _fur()
    data = fur.data
    positions = mods.ndstore.read_positions(data).copy()
    positions[1::3] += np.float32(0.01)
    mods.ndstore.write_positions(data, positions)
    data.update_tag()
    bpy.context.view_layer.update()
    assert not _choice(drawn, fur).any()  # the handler kept the new positions' tangents
    helpers.assert_close(helpers.live_colours(fur), helpers.baked(mods, fur))
    rest = mods.ndstore.read_attribute(data, mods.ndstore.REST, 3)
    assert np.array_equal(rest, positions)


def test_a_codim_torus_with_simple_deform_after_its_view_lights_the_deformed_frames(mods, drawn):
    """A 3D Codim torus with a Simple Deform after its View is lit by the deformed frames, live as
    baked (live once lit the undeformed, analytic frames and the bake the deformed geometry, 0.485
    apart)."""
    helpers.lamp("SUN", rotation=(0.7, 0.3, 0.2))
    helpers.camera()
    bpy.ops.codim.add_torus(dimension=3)
    torus = bpy.context.active_object
    torus.codim.k_specular = 0.3
    torus.codim.live = True
    assert not _choice(drawn, torus).any()  # analytic frames while drawn as its data
    helpers.assert_close(helpers.live_colours(torus), helpers.baked(mods, torus))
    deform = torus.modifiers.new("Twist", "SIMPLE_DEFORM")
    deform.deform_method, deform.angle = "TWIST", 1.2
    mods.live_stack.move_last(torus)
    assert _choice(drawn, torus).all()
    helpers.assert_close(helpers.live_colours(torus), helpers.baked(mods, torus))


def test_a_clifford_torus_deformed_after_its_view_lights_the_deformed_frames(mods, drawn):
    helpers.lamp("SUN", rotation=(0.7, 0.3, 0.2))
    helpers.camera()
    bpy.ops.codim.add_torus(dimension=4)
    torus = bpy.context.active_object
    torus.codim.space = "PROJECTED"
    torus.codim.live = True
    assert not _choice(drawn, torus).any()
    kept = helpers.live_colours(torus)
    helpers.nodes_modifier(torus, _pass_through)
    mods.live_stack.move_last(torus)
    assert not _choice(drawn, torus).any()
    assert np.array_equal(helpers.live_colours(torus), kept)
    torus.modifiers.remove(torus.modifiers["Deform"])
    deform = torus.modifiers.new("Twist", "SIMPLE_DEFORM")
    deform.deform_method, deform.angle = "TWIST", 1.2
    mods.live_stack.move_last(torus)
    assert _choice(drawn, torus).all()
    helpers.assert_close(helpers.live_colours(torus), helpers.baked(mods, torus))


def _lift(tree, geometry):
    """A deformer that lifts every point by 0.05 along z."""
    lift = tree.nodes.new("GeometryNodeSetPosition")
    lift.inputs["Offset"].default_value = (0.0, 0.0, 0.05)
    tree.links.new(geometry, lift.inputs["Geometry"])
    return lift.outputs[0]


def test_a_deformer_of_a_clifford_torus_with_a_part_far_away_is_lit_as_deformed_live_and_baked(mods, drawn):
    """The bake decides as the live group does whether an n-D object's points are those its View
    draws (bitwise at the View's ``ndstore.REST``), also where a part joined far away makes the
    largest coordinate 1e6 and a tolerance relative to it larger than the deformer's move (seed
    13113: 229/255 apart, the bake lighting the undeformed analytic frames)."""
    helpers.lamp("SUN", rotation=(0.7, 0.3, 0.2))
    helpers.camera()
    bpy.ops.codim.add_torus(dimension=4, resolution_u=12, resolution_v=8)
    torus = bpy.context.active_object
    torus.codim.space = "PROJECTED"
    torus.codim.live = True
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(1e6, 0.0, 0.0))
    helpers.select(torus, bpy.context.active_object)
    assert bpy.ops.object.join() == {"FINISHED"}
    helpers.nodes_modifier(torus, _lift)
    mods.live_stack.move_last(torus)
    assert _choice(drawn, torus).all()
    helpers.assert_close(helpers.live_colours(torus), helpers.baked(mods, torus))


def test_a_torus_lit_in_its_own_space_with_a_deformer_says_the_deformation_is_not_lit(mods):
    """Lit in n-space (its own 3-space, by its View), a twisted torus is lit from its n-D data
    live and in the bake alike (as n-D objects are), and the panel and the bake say so."""
    helpers.lamp("SUN", rotation=(0.7, 0.3, 0.2))
    helpers.camera()
    bpy.ops.codim.add_torus(dimension=3)
    torus = bpy.context.active_object
    torus.codim.space = "AMBIENT"
    torus.codim.live = True
    assert mods.live_problems.problems(torus, bpy.context.scene) == []
    deform = torus.modifiers.new("Twist", "SIMPLE_DEFORM")
    deform.deform_method, deform.angle = "TWIST", 1.2
    mods.live_stack.move_last(torus)
    assert any("'Twist'" in p and "not lit" in p for p in mods.live_problems.problems(torus, bpy.context.scene))
    bpy.context.view_layer.update()
    rgba, summary = mods.bake.compute(torus, bpy.context.scene)
    helpers.assert_close(helpers.live_colours(torus), rgba)
    assert any("not lit" in m for m in summary), summary


# ------------------------------------------------------------------------------------------------
# the stack stays right


def test_a_modifier_the_user_adds_lands_before_codims_shading(mods):
    helpers.lamp()
    helpers.camera()
    obj = helpers.sphere(24, 12, k_specular=0.3)
    obj.codim.live = True
    obj.modifiers.new("Later", "SIMPLE_DEFORM")
    bpy.context.view_layer.update()
    assert [m.name for m in obj.modifiers] == ["Later", "Codim Shading"]
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))
    # moved after it on purpose: left there, and the panel's button says so
    obj.modifiers.move(0, 1)
    bpy.context.view_layer.update()
    assert [m.name for m in obj.modifiers] == ["Codim Shading", "Later"]
    assert not mods.live_stack.is_last(obj)
    with bpy.context.temp_override(active_object=obj, object=obj):
        assert mods.live_stack.CODIM_OT_live_move_last.poll(bpy.context)


@pytest.mark.parametrize("where", ["as made", "reopened", "full copy"])
def test_an_n_d_objects_view_stays_first_and_its_shading_last(mods, tmp_path, where):
    """Also for the first modifier added after the file is opened or the scene copied (the soak:
    a live 5-D curve, saved, reopened and given a deformer, was lit before it, 108/255 off its
    bake; fur in a Full Copy, 248/255): the modifiers Codim saw are kept with the object."""
    helpers.sun()
    bpy.ops.codim.add_torus(dimension=4)
    torus = bpy.context.active_object
    torus.codim.space = "PROJECTED"
    torus.codim.live = True
    bpy.context.view_layer.update()
    name = torus.name
    if where == "reopened":
        path = str(tmp_path / "stack.blend")
        bpy.ops.wm.save_as_mainfile(filepath=path)
        bpy.ops.wm.open_mainfile(filepath=path)
        torus = bpy.data.objects[name]
    elif where == "full copy":
        bpy.ops.scene.new(type="FULL_COPY")
        torus = next(o for o in bpy.context.scene.objects if o.name.startswith(name) and o.name != name)
    torus.modifiers.new("Wave", "WAVE")
    bpy.context.view_layer.update()
    assert [m.name for m in torus.modifiers] == ["Codim View", "Wave", "Codim Shading"]
    helpers.assert_close(helpers.live_colours(torus), helpers.baked(mods, torus))


def test_fur_gets_a_deformer_added_later_before_its_shading(mods, drawn):
    _, fur = _fur()
    helpers.nodes_modifier(fur, helpers.offset)
    bpy.context.view_layer.update()
    names = [m.name for m in fur.modifiers]
    assert names[-1] == "Codim Shading" and "Deform" in names
    assert _choice(drawn, fur).all()
    helpers.assert_close(helpers.live_colours(fur), helpers.baked(mods, fur))


def test_a_live_torus_saved_before_rest_positions_keeps_its_analytic_frames(mods, drawn, tmp_path):
    """A file saved by the version before: the torus's kept tangents, no rest positions; on
    opening it the group lights the analytic frames again (not the drawn normals)."""
    helpers.lamp("SUN", rotation=(0.7, 0.3, 0.2))
    helpers.camera()
    bpy.ops.codim.add_torus(dimension=3)
    torus = bpy.context.active_object
    torus.codim.k_specular = 0.3
    torus.codim.live = True
    name = torus.name
    torus.data.attributes.remove(torus.data.attributes["codim_rest"])
    assert _choice(drawn, torus).all()  # without them it lights what is drawn
    path = tmp_path / "older.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    bpy.ops.wm.open_mainfile(filepath=str(path))
    torus = bpy.data.objects[name]
    assert not _choice(drawn, torus).any()
    helpers.assert_close(helpers.live_colours(torus), helpers.baked(mods, torus))


def test_fur_saved_before_rest_positions_keeps_its_stored_frames(mods, drawn, tmp_path):
    _, fur = _fur()
    name = fur.name
    fur.data.attributes.remove(fur.data.attributes["codim_rest"])
    assert _choice(drawn, fur).all()
    path = tmp_path / "older.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    bpy.ops.wm.open_mainfile(filepath=str(path))
    fur = bpy.data.objects[name]
    assert not _choice(drawn, fur).any()
    helpers.assert_close(helpers.live_colours(fur), helpers.baked(mods, fur))


def _rings(count=6, points=10):
    """Blender hair curves of ``count`` rings of ``points`` points each, not closed by Codim (no
    repeated first point): a user's or another add-on's curves."""
    curves = bpy.data.hair_curves.new("Rings")
    curves.add_curves([points] * count)
    t = np.linspace(0.0, 2.0 * np.pi, points, endpoint=False)
    rings = [np.stack([np.cos(t), np.sin(t), np.full_like(t, 0.3 * i)], axis=1) for i in range(count)]
    curves.position_data.foreach_set("vector", np.concatenate(rings).astype(np.float32).ravel())
    return helpers.link(bpy.data.objects.new("Rings", curves))


@pytest.mark.parametrize("deformed", [False, True], ids=["as data", "deformed"])
def test_hair_the_user_closes_is_lit_closed_live_and_baked(mods, drawn, deformed):
    """Blender's own ``cyclic`` flag of a strand (Edit Mode > Toggle Cyclic, Set Spline Cyclic):
    the live group wraps the chords across the seam of a cyclic strand, as the bake does for the
    strands Codim closes (their last point repeats the first); the bake and the kept tangents read
    it too, so both light the ring closed, as data and deformed, and when the flag is set after
    Live is on."""
    helpers.lamp("SUN", rotation=(0.9, 0.1, 0.3))
    helpers.camera()
    rings = _rings()
    rings.codim.k_specular = 0.3
    rings.codim.live = True
    if deformed:
        helpers.nodes_modifier(rings, helpers.offset)
        rings.modifiers.move(len(rings.modifiers) - 1, 0)
    open_rings = helpers.live_colours(rings)
    helpers.assert_close(open_rings, helpers.baked(mods, rings))
    # Edit Mode > Toggle Cyclic: a script's write of the attribute leaves Blender 5.0.1's curve
    # caches stale (a heap corruption on the next evaluation, with or without Codim)
    helpers.select(rings)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.curves.select_all(action="SELECT")
    assert bpy.ops.curves.cyclic_toggle() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    assert _choice(drawn, rings).all() == deformed
    live = helpers.live_colours(rings)
    ends = np.zeros(len(live), dtype=bool)
    ends[::10], ends[9::10] = True, True
    assert np.abs(live - open_rings)[ends].max() > 0.02, "the seam's points are lit along the closed ring"
    helpers.assert_close(live, helpers.baked(mods, rings))


def test_hair_that_turns_back_on_itself_is_lit_at_the_cusp_as_baked(mods, drawn):
    """Where a strand turns back (a point seen next to an n-D eye is drawn 3e4 away and the curve
    returns: seed 13313, 246/255), the bake's tangent is the forward chord, its chords' weighted
    mean being within float32's rounding of zero; the live group's neighbour tangent takes it too."""
    helpers.lamp("SUN", rotation=(0.9, 0.1, 0.3))
    helpers.camera()
    curves = bpy.data.hair_curves.new("Spikes")
    curves.add_curves([4] * 3)
    spike = np.array([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 2e-4, 0.0), (0.0, 1.0, 0.5)])
    strands = [spike + (0.0, 0.0, 0.4 * i) for i in range(3)]
    curves.position_data.foreach_set("vector", np.concatenate(strands).astype(np.float32).ravel())
    hair = helpers.link(bpy.data.objects.new("Spikes", curves))
    hair.codim.k_specular = 0.3
    hair.codim.live = True
    helpers.nodes_modifier(hair, helpers.offset)
    hair.modifiers.move(len(hair.modifiers) - 1, 0)
    assert _choice(drawn, hair).all()
    helpers.assert_close(helpers.live_colours(hair), helpers.baked(mods, hair))


@pytest.mark.parametrize("separated", [False, True], ids=["surface whole", "surface separated"])
def test_fur_not_found_on_its_surface_is_lit_moved_by_its_stored_root_normals(mods, drawn, separated):
    """The Satin Sphere's fibres are attached to the sphere but carry neither the triangles Codim
    grows fur in nor UVs: moved by a deformer, they cannot be found on it, so live and the bake
    both light them by their stored root normals (before: both by none, ambient only; in the soak,
    after a Separate of the sphere, live by the normal at UV (0, 0), 248.6/255 from the bake)."""
    helpers.lamp("SUN", rotation=(0.9, 0.1, 0.3))
    helpers.camera()
    bpy.context.scene.codim.live_new_objects = True
    bpy.ops.codim.add_satin_sphere(meridians=8, fibre_samples=5, resolution_u=16, resolution_v=8)
    fibres = next(o for o in bpy.data.objects if o.type == "CURVES")
    standing = helpers.live_colours(fibres)
    helpers.nodes_modifier(fibres, lambda tree, geometry: helpers.offset(tree, geometry, (0.0, 0.0, 0.02)))
    if separated:
        helpers.separate_half(fibres.data.surface)
    live = helpers.live_colours(fibres)
    assert _choice(drawn, fibres).all(), "moved: lit with the frames of what is drawn"
    helpers.assert_close(live, helpers.baked(mods, fibres))
    assert np.abs(live - standing).max() < 0.05, "lit by the same root normals as standing"


def test_hair_attached_without_uvs_is_lit_live_as_baked(mods, drawn):
    """Hair attached to a surface (``Curves.surface``) without ``surface_uv_coordinate``: no root
    lies on the surface, so live, as the bake, conditions none (before, live sampled the normal at
    UV (0, 0), a corner of the plane's UV map)."""
    helpers.lamp("SUN", rotation=(0.9, 0.1, 0.3))
    helpers.camera()
    bpy.ops.mesh.primitive_plane_add(size=4.0, location=(0.0, 0.0, -0.5))
    rings = _rings()
    rings.data.surface = bpy.data.objects["Plane"]
    rings.codim.live = True
    live = helpers.live_colours(rings)
    helpers.assert_close(live, helpers.baked(mods, rings))


@pytest.mark.parametrize("deformed", [False, True], ids=["as data", "deformed"])
def test_fur_on_a_surface_scaled_unevenly_is_lit_live_as_baked_after_an_edit(mods, drawn, deformed):
    """Strands whose chords differ in length (every third point moved in Edit Mode) on a surface
    scaled unevenly: the chord-length weights change under the map, so live and the bake both take
    the tangents of the object-space strands through it (11.5/255 apart before; the soak, seed
    61616)."""
    helpers.lamp("SUN", rotation=(0.7, 0.3, 0.2))
    helpers.camera()
    bpy.ops.mesh.primitive_cube_add(size=0.6)
    cube = bpy.context.active_object
    bpy.ops.codim.add_fur(count=40, length=0.1)
    fur = bpy.context.active_object
    fur.codim.live = True
    cube.scale = (1.0, 1.0, 0.01)
    helpers.select(fur)
    bpy.ops.object.mode_set(mode="EDIT")
    positions = np.empty(len(fur.data.points) * 3, dtype=np.float32)
    fur.data.position_data.foreach_get("vector", positions)
    positions = positions.reshape(-1, 3)
    positions[::3] += np.float32(0.05)
    fur.data.position_data.foreach_set("vector", positions.ravel())
    bpy.ops.object.mode_set(mode="OBJECT")
    if deformed:
        helpers.nodes_modifier(fur, helpers.offset)
        fur.modifiers.move(len(fur.modifiers) - 1, 0)
    live = helpers.live_colours(fur)
    assert _choice(drawn, fur).all() == deformed
    helpers.assert_close(live, helpers.baked(mods, fur))
