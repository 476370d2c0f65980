"""Scenes a new user makes without thinking twice: each gets a right bake or a clear
refusal that changes nothing. Linked library data, Bake pressed in Edit Mode, an ordinary mesh
joined into an n-D torus, edited k and n, linked duplicates, meshes of loose edges or vertices,
extreme scales, and the warnings 4D fur gets. The operators run as the interface runs them;
``snapshot`` (conftest) compares every attribute, material and modifier byte for byte."""

import bpy
import helpers
import numpy as np
import pytest

SHADING = "codim_shading"


def _bake(*objects):
    """codim.bake on ``objects`` as the interface runs it: (result, the reports' text)."""
    helpers.select(*objects)
    bpy.context.view_layer.update()
    try:
        return bpy.ops.codim.bake(), ""
    except RuntimeError as error:  # an ERROR report raises in background operators
        return {"CANCELLED"}, str(error)


def _lit(rgba):
    assert rgba is not None
    assert np.isfinite(rgba).all() and rgba.min() >= 0.0 and rgba.max() <= 1.0
    assert np.ptp(rgba[:, :3]) > 0.05  # shaded, not one flat colour


@pytest.fixture
def no_live():
    bpy.context.scene.codim.live_new_objects = False


# ------------------------------------------------------------------------------------------------
# library data


def _library(tmp_path):
    """A library file holding a collection 'Props' with a sphere 'Ball' in it."""
    ball = helpers.sphere(16, 8, name="Ball")
    props = bpy.data.collections.new("Props")
    props.objects.link(ball)
    path = tmp_path / "library.blend"
    bpy.data.libraries.write(str(path), {props}, fake_user=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    return path


def _link_props(path):
    with bpy.data.libraries.load(str(path), link=True) as (_, into):
        into.collections = ["Props"]
    instance = bpy.data.objects.new("Props", None)
    instance.instance_type = "COLLECTION"
    instance.instance_collection = into.collections[0]
    bpy.context.scene.collection.objects.link(instance)
    return instance


def test_an_object_linked_from_a_library_is_refused_with_the_override_to_make(tmp_path, snapshot):
    path = _library(tmp_path)
    with bpy.data.libraries.load(str(path), link=True) as (_, into):
        into.objects = ["Ball"]
    ball = into.objects[0]
    bpy.context.scene.collection.objects.link(ball)
    before = snapshot(ball)
    result, text = _bake(ball)
    assert result == {"CANCELLED"}
    assert "library.blend" in text and "Library Override" in text
    assert snapshot(ball) == before


def test_a_library_override_bakes_and_keeps_its_colours_after_reopening(tmp_path):
    path = _library(tmp_path)
    instance = _link_props(path)
    helpers.select(instance)
    assert bpy.ops.object.make_override_library() == {"FINISHED"}
    ball = next(o for o in bpy.data.objects if o.type == "MESH" and o.library is None)
    assert ball.override_library is not None and ball.data.library is not None  # Blender keeps the mesh linked
    result, _ = _bake(ball)
    assert result == {"FINISHED"}
    baked = helpers.stored_colours(ball.data)
    _lit(baked)
    saved = tmp_path / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(saved))
    bpy.ops.wm.open_mainfile(filepath=str(saved))
    ball = next(o for o in bpy.data.objects if o.type == "MESH" and o.library is None)
    np.testing.assert_array_equal(helpers.stored_colours(ball.data), baked)
    assert any(slot.material is not None and slot.material.name == "Codim Shading" for slot in ball.material_slots)


# ------------------------------------------------------------------------------------------------
# Edit Mode


def test_bake_in_edit_mode_bakes_the_edited_mesh_and_the_colours_survive_leaving_it(mods, no_live):
    ball = helpers.sphere(16, 8, name="Ball")
    helpers.select(ball)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.mesh.subdivide()  # an edit the mesh data does not hold yet
    result, _ = _bake(ball)
    assert result == {"FINISHED"}
    assert bpy.context.mode == "EDIT_MESH"  # where the user was
    bpy.ops.object.mode_set(mode="OBJECT")
    rgba = helpers.stored_colours(ball.data)
    assert len(rgba) == len(ball.data.vertices) > 16 * 7 + 2  # the subdivided mesh, as seen
    _lit(rgba)
    expected, _ = mods.bake.compute(ball, bpy.context.scene)
    np.testing.assert_allclose(rgba, expected, atol=1e-6)


def test_bake_in_edit_mode_of_a_codim_torus(no_live):
    bpy.ops.codim.add_torus(dimension=4, resolution_u=16, resolution_v=12)
    torus = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    result, _ = _bake(torus)
    assert result == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    _lit(helpers.stored_colours(torus.data))


# ------------------------------------------------------------------------------------------------
# joining an ordinary mesh into an n-D object


def _joined(dimension, add=bpy.ops.mesh.primitive_cube_add, **kwargs):
    bpy.ops.codim.add_torus(dimension=dimension, resolution_u=16, resolution_v=12)
    torus = bpy.context.active_object
    add(location=(4.0, 0.0, 0.0), **({"size": 0.5} if not kwargs else kwargs))
    other = bpy.context.active_object
    helpers.select(torus, other)
    assert bpy.ops.object.join() == {"FINISHED"}
    return torus


@pytest.mark.parametrize("dimension", [3, 4])
def test_a_joined_mesh_keeps_its_place_and_turns_with_the_object(mods, no_live, dimension, drawn):
    torus = _joined(dimension)
    before = mods.ndstore.read_positions(torus.data)
    cube = np.linalg.norm(before - (4.0, 0.0, 0.0), axis=1) < 0.5
    assert cube.sum() == 8
    torus.codim.projection = "ORTHOGRAPHIC" if dimension == 4 else "PERSPECTIVE"  # any view change re-projects
    torus.codim.projection = "PERSPECTIVE"
    after = drawn.positions(torus)
    np.testing.assert_allclose(after, before, atol=1e-5)  # drawing the same view moves nothing
    assert "joined" in torus.codim.note
    if dimension == 4:
        torus.codim.rotation[0] = 0.6  # the xw plane: the cube's points turn, none collapse to the origin
        turned = drawn.positions(torus)
        assert np.linalg.norm(turned[cube], axis=1).min() > 1.0
        assert np.abs(turned[cube] - before[cube]).max() > 0.05


def test_a_joined_mesh_is_baked_where_it_is_drawn(mods, no_live):
    torus = _joined(4, bpy.ops.mesh.primitive_uv_sphere_add, radius=0.5, segments=32, ring_count=16)
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    bpy.context.scene.collection.objects.link(sun)
    sun.rotation_euler = (0.7, 0.4, 0.0)
    result, _ = _bake(torus)
    assert result == {"FINISHED"}
    rgba = helpers.stored_colours(torus.data)
    _lit(rgba)
    positions = mods.ndstore.read_positions(torus.data)
    ball = np.linalg.norm(positions - (4.0, 0.0, 0.0), axis=1) < 0.6
    assert ball.sum() == 32 * 15 + 2
    # lit like the same ball standing alone with the torus's settings: where it is drawn, not at the origin
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5, segments=32, ring_count=16, location=(4.0, 0.0, 0.0))
    alone = bpy.context.active_object
    for key in ("color", "k_ambient", "k_diffuse", "k_specular", "condition", "compensation"):
        setattr(alone.codim, key, getattr(torus.codim, key))
    bpy.context.view_layer.update()
    expected, _ = mods.bake.compute(alone, bpy.context.scene)
    order = np.lexsort(np.round(positions[ball], 4).T)
    reference = np.lexsort(np.round(mods.ndstore.read_positions(alone.data), 4).T)
    # (discrete frames are area-weighted, Blender's vertex normals angle-weighted: close, not equal)
    lit = expected[reference][:, 0] > torus.codim.k_ambient * 1.5  # the side facing the lamp
    error = np.abs(rgba[ball][order] - expected[reference])[:, 0]
    assert lit.sum() > 100 and error[lit].mean() < 0.01 and error.max() < 0.1, (error[lit].mean(), error.max())


# ------------------------------------------------------------------------------------------------
# k and n


@pytest.mark.parametrize(
    "setting, value",
    [("ambient_dimension", 3), ("ambient_dimension", 5), ("manifold_dimension", 3), ("manifold_dimension", 1)],
)
def test_edited_k_or_n_is_refused_with_one_clear_message(no_live, snapshot, setting, value):
    bpy.ops.codim.add_torus(dimension=4, resolution_u=16, resolution_v=12)
    torus = bpy.context.active_object
    setattr(torus.codim, setting, value)
    before = snapshot(torus)
    result, text = _bake(torus)
    assert result == {"CANCELLED"}
    assert text.count("Clifford Torus") == 1
    assert ("n = 4" if setting == "ambient_dimension" else "k = 2") in text
    assert snapshot(torus) == before


# ------------------------------------------------------------------------------------------------
# linked duplicates


def test_linked_duplicates_lit_differently_are_refused_without_live(mods, no_live, snapshot):
    ball = helpers.sphere(16, 8, name="Ball")
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    bpy.context.scene.collection.objects.link(sun)
    sun.rotation_euler = (0.8, 0.3, 0.0)
    helpers.select(ball)
    bpy.ops.object.duplicate_move_linked()
    twin = bpy.context.active_object
    twin.rotation_euler = (0.0, 2.0, 0.0)
    assert twin.data is ball.data
    before = snapshot(ball)
    result, text = _bake(ball, twin)
    assert result == {"CANCELLED"}
    assert "Live" in text and "Single User" in text
    assert snapshot(ball) == before
    result, text = _bake(ball)  # one of them alone: the other would show its light
    assert result == {"CANCELLED"} and twin.name in text


def test_linked_duplicates_lit_alike_bake_once(no_live):
    ball = helpers.sphere(16, 8, name="Ball")
    ball.codim.space = "AMBIENT"  # lit in object space: both are lit alike wherever they stand
    helpers.select(ball)
    bpy.ops.object.duplicate_move_linked()
    twin = bpy.context.active_object
    twin.location = (3.0, 0.0, 0.0)
    result, _ = _bake(ball, twin)
    assert result == {"FINISHED"}
    _lit(helpers.stored_colours(ball.data))


def test_linked_duplicates_with_live_are_each_right(no_live):
    ball = helpers.sphere(16, 8, name="Ball")
    ball.codim.live = True
    helpers.select(ball)
    bpy.ops.object.duplicate_move_linked()
    twin = bpy.context.active_object
    twin.rotation_euler = (0.0, 2.0, 0.0)
    assert twin.codim.live
    result, _ = _bake(ball, twin)  # baking live objects changes nothing they show: allowed
    assert result == {"FINISHED"}


# ------------------------------------------------------------------------------------------------
# loose edges and vertices


def _mesh(name, vertices, edges=(), faces=()):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices, list(edges), list(faces))
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def test_loose_edges_are_lit_as_curves(mods, engine):
    t = np.linspace(0.0, 2.0 * np.pi, 40, endpoint=False)
    ring = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1)
    edges = [(i, (i + 1) % 40) for i in range(40)]
    wire = _mesh("Wire", ring.tolist(), edges)
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    bpy.context.scene.collection.objects.link(sun)
    sun.rotation_euler = (0.9, 0.4, 0.0)
    result, _ = _bake(wire)
    assert result == {"FINISHED"}
    rgba = helpers.stored_colours(wire.data)
    _lit(rgba)
    # the same ring as hair curves (k = 1, polyline tangents) is lit the same
    ring_curves = mods.objects.new_curves_object("Ring", ring, [40], 0.01, cyclic=True, kind="NONE")
    bpy.context.view_layer.update()
    expected, _ = mods.bake.compute(ring_curves, bpy.context.scene)
    np.testing.assert_allclose(rgba, expected[:40], atol=2e-3)


def test_a_mesh_without_faces_is_not_live():
    wire = _mesh("Wire", [(0, 0, 0), (1, 0, 0), (1, 1, 0)], [(0, 1), (1, 2)])
    wire.codim.live = True  # Live's nodes light surfaces: refused, and the toggle goes back off
    assert not wire.codim.live and "without faces" in wire.codim.note
    assert not wire.modifiers


def test_loose_vertices_are_refused(snapshot):
    dots = _mesh("Dots", [(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    before = snapshot(dots)
    result, text = _bake(dots)
    assert result == {"CANCELLED"} and "loose vertices" in text and text.count("Dots") == 1
    assert snapshot(dots) == before


# ------------------------------------------------------------------------------------------------
# scale


@pytest.mark.parametrize("scale", [(1e-3,) * 3, (1e4,) * 3, (1e-6,) * 3, (1.0, 1.0, 1e-3), (3.0, 0.2, 50.0)])
def test_scales_blender_draws_bake(mods, scale):
    ball = helpers.sphere(16, 8, name="Ball")
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    bpy.context.scene.collection.objects.link(sun)
    sun.rotation_euler = (0.8, 0.3, 0.0)
    ball.scale = scale
    result, _ = _bake(ball)
    assert result == {"FINISHED"}
    _lit(helpers.stored_colours(ball.data))


@pytest.mark.parametrize("scale", [(0.0, 0.0, 0.0), (1.0, 0.0, 1.0)])
def test_scale_zero_is_refused(snapshot, scale):
    ball = helpers.sphere(16, 8, name="Ball")
    ball.scale = scale
    bpy.context.view_layer.update()
    before = snapshot(ball)
    result, text = _bake(ball)
    assert result == {"CANCELLED"} and "scale" in text and text.count("Ball") == 1
    assert snapshot(ball) == before


# ------------------------------------------------------------------------------------------------
# 4D fur with a coat density


def test_4d_fur_with_a_coat_density_gets_one_consistent_message(mods, no_live):
    bpy.ops.codim.add_torus(dimension=4, resolution_u=16, resolution_v=12)
    assert bpy.ops.codim.add_fur(count=100, length=0.1) == {"FINISHED"}
    fur = bpy.context.active_object
    fur.codim.density = 0.1
    fur.codim.space = "AMBIENT"
    summary = mods.bake.bake_objects([fur], bpy.context.scene)
    about = [m for m in summary.messages if "ensity" in m or "attenuat" in m or "darkening" in m]
    assert len(about) == 1, summary.messages
    assert "not conditioned or attenuated" in about[0] and "3-Space" in about[0]


# ------------------------------------------------------------------------------------------------
# found by the stateful test (test_stateful.py)


def test_a_turn_lights_with_the_normals_of_the_turned_surface(mods, no_live, tmp_path):
    """Positions written by an n-D turn must reach Blender's vertex normals (which orient the
    one-sided light): the bake before saving equals the bake after reopening."""
    bpy.ops.codim.add_torus(dimension=4, resolution_u=12, resolution_v=10)
    torus = bpy.context.active_object
    name = torus.name
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    bpy.context.scene.collection.objects.link(sun)
    sun.rotation_euler = (0.7, 0.3, 0.2)
    assert _bake(torus)[0] == {"FINISHED"}  # Blender now keeps the normals of the unturned positions
    torus.codim.rotation[0] = -4.0238
    result, _ = _bake(torus)
    assert result == {"FINISHED"}
    before = helpers.stored_colours(torus.data)
    path = tmp_path / "turned.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    torus = bpy.data.objects[name]
    again, _ = mods.bake.compute(torus, bpy.context.scene)
    np.testing.assert_allclose(again, before, atol=1e-6)


def test_a_refusal_over_linked_duplicates_leaves_every_note(no_live, snapshot):
    """Reading the frames of an edited Codim surface leaves a note: a refused bake puts it back, on
    the duplicate the refusal computed as well as on the object baked."""
    bpy.ops.codim.add_torus(dimension=3, resolution_u=12, resolution_v=10)
    torus = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.mesh.subdivide()
    bpy.ops.object.mode_set(mode="OBJECT")
    helpers.select(torus)
    bpy.ops.object.duplicate_move_linked()
    twin = bpy.context.active_object
    twin.rotation_euler = (0.0, 2.0, 0.0)
    torus.codim.note = twin.codim.note = ""
    bpy.context.view_layer.update()
    before = [snapshot(torus), snapshot(twin)]
    result, text = _bake(torus)
    assert result == {"CANCELLED"} and "linked duplicates" in text
    assert [snapshot(torus), snapshot(twin)] == before


def test_a_mesh_and_curves_of_the_same_name_are_each_baked(mods, no_live):
    """Meshes and hair curves have separate name spaces: a mesh 'Shape' and curves 'Shape' are two
    data-blocks, each baked, not one shared by linked duplicates (found by the soak run)."""
    ball = helpers.sphere(16, 8, name="Ball")
    ball.data.name = "Shape"
    curves = mods.objects.new_curves_object("Strands", [[0, 0, 0], [0, 0, 1], [1, 0, 1]], [3], 0.01, kind="NONE")
    curves.data.name = "Shape"
    assert ball.data.name_full == curves.data.name_full
    result, _ = _bake(ball, curves)
    assert result == {"FINISHED"}
    for obj in (ball, curves):
        expected, _ = mods.bake.compute(obj, bpy.context.scene)
        np.testing.assert_array_equal(helpers.stored_colours(obj.data), expected)
