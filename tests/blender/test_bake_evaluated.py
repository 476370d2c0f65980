"""The bake reads what Blender draws (operators/bake/bake.py): shape keys and deform modifiers are baked
as their applied copies, modifiers that change the number of points are refused leaving everything
untouched, Codim's own live-shading modifier changes nothing, and the re-bake cache gives the
colours of an uncached bake and is invalidated by every change of the geometry it came from."""

import math

import bpy
import helpers
import numpy as np
import pytest

LEVEL = 1.0 / 255.0


@pytest.fixture(autouse=True)
def fresh_cache(mods):
    mods.bake.clear_cache()
    yield
    mods.bake.clear_cache()


def _point_lamp(location=(2.0, -3.0, 2.5), energy=400.0):
    lamp = bpy.data.objects.new("Point", bpy.data.lights.new("Point", "POINT"))
    lamp.data.energy = energy
    lamp.location = location
    bpy.context.scene.collection.objects.link(lamp)
    return lamp


def _lit_scene():
    helpers.sun((0.4, -0.5, 0.8))
    _point_lamp()
    helpers.camera((0.5, -7.0, 1.5), (math.radians(80), 0.0, math.radians(4)))


def _material(obj, condition=True):
    s = obj.codim
    s.k_ambient, s.k_diffuse, s.k_specular, s.shininess = 0.1, 0.7, 0.4, 12.0
    s.condition = condition


def _sphere(name="Sphere", transform=True):
    """A 48 x 24 UV sphere with a specular material, moved, turned and scaled unevenly."""
    obj = helpers.sphere(48, 24, name=name)
    if transform:
        obj.location = (0.3, 0.2, -0.1)
        obj.rotation_euler = (0.3, -0.2, 0.5)
        obj.scale = (1.2, 0.8, 1.0)
    _material(obj)
    return obj


def _applied_copy(obj, name):
    """A copy of ``obj`` with its modifiers and shape keys applied by Blender, an ordinary mesh."""
    copy = obj.copy()
    copy.data = obj.data.copy()
    copy.name = name
    bpy.context.scene.collection.objects.link(copy)
    with bpy.context.temp_override(
        active_object=copy, object=copy, selected_objects=[copy], selected_editable_objects=[copy]
    ):
        assert bpy.ops.object.convert(target="MESH") == {"FINISHED"}
    copy = bpy.data.objects[name]
    assert len(copy.modifiers) == 0 and copy.data.shape_keys is None
    copy.codim.kind = "NONE"  # what is drawn, as a plain mesh: no n-D data to light it by
    return copy


def _shape_keys(obj):
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Squash")
    co = np.empty(len(key.data) * 3, dtype=np.float32)
    key.data.foreach_get("co", co)
    co = co.reshape(-1, 3)
    co[:, 0] *= 1.0 + 0.6 * co[:, 2]  # a pear: widens toward the top, not a similarity
    co[:, 2] += 0.3 * np.sin(3.0 * co[:, 1])
    key.data.foreach_set("co", co.ravel())
    key.value = 0.8
    return key


def _simple_deform(obj):
    modifier = obj.modifiers.new("Twist", "SIMPLE_DEFORM")
    modifier.deform_method = "TWIST"
    modifier.angle = 1.2
    return modifier


def _displace(obj):
    texture = bpy.data.textures.new("Clouds", "CLOUDS")
    texture.noise_scale = 0.6
    modifier = obj.modifiers.new("Displace", "DISPLACE")
    modifier.texture = texture
    modifier.strength = 0.4
    return modifier


def _node_group(name, build):
    """A Geometry Nodes group Geometry -> Geometry; ``build(nodes, links, input, output)`` fills it."""
    group = bpy.data.node_groups.new(name, "GeometryNodeTree")
    group.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    group.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes = group.nodes
    inp = nodes.new("NodeGroupInput")
    out = nodes.new("NodeGroupOutput")
    build(nodes, group.links, inp, out)
    return group


def _pass_through(nodes, links, inp, out):
    links.new(inp.outputs[0], out.inputs[0])


def _stretch(nodes, links, inp, out):
    """Set Position with offset = position * (0.5, -0.3, 0.8): an anisotropic stretch of every point."""
    position = nodes.new("GeometryNodeInputPosition")
    scale = nodes.new("ShaderNodeVectorMath")
    scale.operation = "MULTIPLY"
    scale.inputs[1].default_value = (0.5, -0.3, 0.8)
    setter = nodes.new("GeometryNodeSetPosition")
    links.new(position.outputs[0], scale.inputs[0])
    links.new(scale.outputs[0], setter.inputs["Offset"])
    links.new(inp.outputs[0], setter.inputs["Geometry"])
    links.new(setter.outputs[0], out.inputs[0])


def _subdivide_curves(nodes, links, inp, out):
    subdivide = nodes.new("GeometryNodeSubdivideCurve")
    links.new(inp.outputs[0], subdivide.inputs["Curve"])
    links.new(subdivide.outputs[0], out.inputs[0])


def _nodes_modifier(obj, name, build):
    modifier = obj.modifiers.new(name, "NODES")
    modifier.node_group = _node_group(name + " group", build)
    return modifier


def _fur(mods, name="Fur", strands=300, seed=4):
    rng = np.random.default_rng(seed)
    roots = rng.uniform(-1.0, 1.0, (strands, 3))
    normals = rng.normal(size=(strands, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    bend = 0.1 * rng.normal(size=(strands, 3))
    t = np.array([0.0, 0.35, 0.7, 1.0])[None, :, None]
    pts = (roots[:, None, :] + 0.4 * t * normals[:, None, :] + t * t * bend[:, None, :]).reshape(-1, 3)
    obj = mods.objects.new_curves_object(name, pts, [4] * strands, 0.01, kind="FUR")
    mods.ndstore.write_attribute(obj.data, mods.ndstore.ROOT_NORMAL, np.repeat(normals, 4, axis=0), "FLOAT_VECTOR")
    mods.ndstore.write_attribute(
        obj.data, mods.ndstore.COAT_DEPTH, np.tile(np.float32([0.4, 0.26, 0.12, 0.0]), strands)
    )
    s = obj.codim
    s.k_ambient, s.k_diffuse, s.k_specular, s.shininess = 0.1, 0.8, 0.3, 10.0
    s.condition, s.density = True, 0.5
    obj.location = (0.2, 0.0, 0.1)
    obj.rotation_euler = (0.2, 0.4, -0.3)
    return obj


def _snapshot(obj):
    data = obj.data
    return (
        [(a.name, a.data_type, a.domain) for a in data.attributes],
        [s.material for s in obj.material_slots],
        [m for m in data.materials],
    )


# ------------------------------------------------------------------------------------------------
# what is drawn is what is baked


@pytest.mark.parametrize("space", ["PROJECTED", "AMBIENT"])
@pytest.mark.parametrize("deform", ["shape keys", "simple deform", "displace", "shape keys + twist"])
def test_deformed_mesh_bakes_as_its_applied_copy(mods, deform, space):
    _lit_scene()
    bpy.context.scene.codim.light_direction = (0.3, -0.4, 0.85, 0.0, 0.0, 0.0, 0.0, 0.0)
    obj = _sphere()
    obj.codim.space = space
    undeformed = helpers.baked(mods, obj)
    if "shape keys" in deform:
        _shape_keys(obj)
    if deform in ("simple deform", "shape keys + twist"):
        _simple_deform(obj)
    if deform == "displace":
        _displace(obj)
    baked = helpers.baked(mods, obj)
    copy = _applied_copy(obj, "Applied")
    applied = helpers.baked(mods, copy)
    assert np.abs(baked - applied).max() <= LEVEL
    assert np.abs(baked - undeformed).max() > 0.1  # the deformation shows: a real comparison


def test_deformed_codim_surface_bakes_what_is_drawn(mods):
    """A Codim torus under a Twist modifier is lit by the drawn (twisted) vertex normals, not by its
    analytic frames; without the modifier it keeps the analytic path bit for bit."""
    _lit_scene()
    assert bpy.ops.codim.add_torus(dimension=3) == {"FINISHED"}
    torus = bpy.context.active_object
    _material(torus)
    torus.codim.space = "PROJECTED"
    plain = helpers.baked(mods, torus)
    modifier = _simple_deform(torus)
    modifier.angle = 0.9
    baked = helpers.baked(mods, torus)
    applied = helpers.baked(mods, _applied_copy(torus, "Applied Torus"))
    assert np.abs(baked - applied).max() <= LEVEL
    assert np.abs(baked - plain).max() > 0.1
    modifier.show_viewport = modifier.show_render = False
    np.testing.assert_array_equal(helpers.baked(mods, torus), plain)


def test_deformed_fur_bakes_its_drawn_points_with_its_stored_root_normals(mods):
    """Curves deformed by Geometry Nodes (Set Position) are lit with the tangents of the drawn
    points; fur keeps the root normals and coat depths it was grown with."""
    _lit_scene()
    fur = _fur(mods)
    undeformed = helpers.baked(mods, fur)
    _nodes_modifier(fur, "Stretch", _stretch)
    baked = helpers.baked(mods, fur)
    bpy.context.view_layer.update()
    drawn = mods.ndstore.read_positions(fur.evaluated_get(bpy.context.evaluated_depsgraph_get()).data)
    copy = _fur(mods, name="Drawn Fur")
    mods.ndstore.write_positions(copy.data, drawn)
    np.testing.assert_array_equal(
        mods.ndstore.read_attribute(copy.data, mods.ndstore.ROOT_NORMAL, 3),
        mods.ndstore.read_attribute(fur.data, mods.ndstore.ROOT_NORMAL, 3),
    )
    applied = helpers.baked(mods, copy)
    assert np.abs(baked - applied).max() <= LEVEL
    assert np.abs(baked - undeformed).max() > 0.1


def test_codim_shading_modifier_and_modifiers_that_move_nothing_keep_the_data_path(mods, engine):
    """Codim's own live-shading modifier (known by its group, whatever its name) is not a
    deformation; a modifier that moves no point (a pass-through node group, even one named
    "Codim Shading") leaves the bake exactly as without it, analytic frames included."""
    _lit_scene()
    sampled = engine.geometry.clifford_torus(nu=24, nv=24)
    positions, _ = mods.view_projection.project_points(sampled.points, None, np.zeros(6), "PERSPECTIVE", 4.0)
    torus = mods.objects.new_mesh_object("Clifford", sampled, positions)
    sphere = _sphere()
    for obj in (torus, sphere):
        _material(obj)
        before = helpers.baked(mods, obj)
        obj.codim.live = True
        live = mods.codim_modifiers.live_modifier(obj)
        live.name = "Renamed"  # still Codim's
        assert not mods.subject.may_deform(obj)  # never evaluated for
        np.testing.assert_array_equal(helpers.baked(mods, obj), before)
        _nodes_modifier(obj, mods.bake.LIVE_MODIFIER, _pass_through)  # the user's, named like Codim's
        assert mods.subject.may_deform(obj)
        np.testing.assert_array_equal(helpers.baked(mods, obj), before)


def test_ambient_nd_object_keeps_its_nd_frames_and_says_the_deformation_is_not_lit(mods, engine):
    sampled = engine.geometry.clifford_torus(nu=24, nv=24)
    positions, _ = mods.view_projection.project_points(sampled.points, None, np.zeros(6), "PERSPECTIVE", 4.0)
    torus = mods.objects.new_mesh_object("Clifford", sampled, positions)
    torus.codim.space = "AMBIENT"
    bpy.context.scene.codim.light_direction = (0.7, 0.6, 0.38, 0.2, 0.0, 0.0, 0.0, 0.0)
    bpy.context.view_layer.update()
    before, messages = mods.bake.compute(torus, bpy.context.scene)
    assert not any("not lit" in m for m in messages)
    _simple_deform(torus)
    bpy.context.view_layer.update()
    after, messages = mods.bake.compute(torus, bpy.context.scene)
    np.testing.assert_array_equal(after, before)
    assert any("4-space" in m and "not lit" in m for m in messages)


# ------------------------------------------------------------------------------------------------
# modifiers that change the number of points are refused


def test_subdivision_surface_is_refused_and_nothing_is_written(mods):
    _lit_scene()
    baked = _sphere("Baked")
    mods.bake.bake_object(baked, bpy.context.scene)
    colours = helpers.stored_colours(baked.data).copy()
    fresh = _sphere("Fresh")
    user = bpy.data.materials.new("Mine")
    fresh.data.materials.append(user)
    good = _sphere("Good", transform=False)
    for obj in (baked, fresh):
        modifier = obj.modifiers.new("Subdivision", "SUBSURF")
        modifier.levels = 1
    snapshots = {obj.name: _snapshot(obj) for obj in (baked, fresh, good)}
    for obj in (baked, fresh):
        with pytest.raises(mods.bake.BakeError, match="'Subdivision' changes the number of points") as error:
            mods.bake.bake_objects([good, obj], bpy.context.scene)
        assert "Live shading" in str(error.value) and "apply the modifiers" in str(error.value)
        assert f"{len(obj.data.vertices):,} to " in str(error.value)
    for obj in (baked, fresh, good):
        assert _snapshot(obj) == snapshots[obj.name]
    np.testing.assert_array_equal(helpers.stored_colours(baked.data), colours)
    assert mods.ndstore.SHADING not in fresh.data.attributes and mods.ndstore.SHADING not in good.data.attributes
    assert fresh.data.materials[0] is user and len(fresh.material_slots) == 1
    bpy.context.view_layer.objects.active = fresh
    fresh.select_set(True)
    with pytest.raises(RuntimeError, match="number of points"):  # the operator reports it (background: raises)
        bpy.ops.codim.bake()
    assert _snapshot(fresh) == snapshots[fresh.name]


def test_curves_generator_is_refused(mods):
    _lit_scene()
    fur = _fur(mods)
    _nodes_modifier(fur, "Subdivide", _subdivide_curves)
    snapshot = _snapshot(fur)
    with pytest.raises(mods.bake.BakeError, match="changes the number of points"):
        mods.bake.bake_object(fur, bpy.context.scene)
    assert _snapshot(fur) == snapshot and mods.ndstore.SHADING not in fur.data.attributes


def test_an_object_of_another_scene_is_evaluated_in_its_own_scene(mods):
    """Baking an object of a scene other than the window's evaluates that scene's modifiers."""
    other = bpy.data.scenes.new("Other")
    mesh = bpy.data.meshes.new("Cube")
    mesh.from_pydata(
        [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)],
        [],
        [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)],
    )
    obj = bpy.data.objects.new("Cube", mesh)
    obj.codim.k_specular = 0.0  # no camera in that scene
    other.collection.objects.link(obj)
    obj.modifiers.new("Subdivision", "SUBSURF")
    with pytest.raises(mods.bake.BakeError, match="number of points"):
        mods.bake.compute(obj, other)


# ------------------------------------------------------------------------------------------------
# the re-bake cache


def _uncached(mods, obj):
    mods.bake.clear_cache()
    return helpers.baked(mods, obj)


def test_rebake_cache_gives_the_colours_of_an_uncached_bake(mods):
    helpers.camera((0.5, -7.0, 1.5), (math.radians(80), 0.0, math.radians(4)))
    sun = helpers.sun((0.4, -0.5, 0.8))
    lamp = _point_lamp()
    fur = _fur(mods)
    sphere = _sphere()
    deformed = _sphere("Deformed")
    _simple_deform(deformed)
    for obj in (fur, sphere, deformed):
        mods.bake.clear_cache()
        for turn in range(3):
            sun.rotation_euler.z += 0.4
            lamp.location.x -= 0.5
            bpy.context.view_layer.update()
            hits = mods.bake.cache_stats["hits"]
            cached = helpers.baked(mods, obj)
            assert mods.bake.cache_stats["hits"] == hits + (turn > 0)  # the first bake computes, the others reuse
            np.testing.assert_array_equal(cached, _uncached(mods, obj))
            mods.bake.bake_object(obj, bpy.context.scene)  # writing the colours changes no input


def _move_a_vertex(mods, obj):
    positions = mods.ndstore.read_positions(obj.data)
    lit = int(np.argmax(positions @ np.float32([0.4, -0.5, 0.8])))  # one facing the sun
    positions[lit] *= 1.2
    mods.ndstore.write_positions(obj.data, positions)
    obj.data.update()  # its vertex normals, too


def _flip_the_faces(mods, obj):
    """The same positions, the other winding: the vertex normals flip."""
    obj.data.flip_normals()
    obj.data.update()


def _scale_the_root_normals(mods, obj):
    """The same positions: other stored root normals (an n-D re-projection rewrites them)."""
    normals = mods.ndstore.read_attribute(obj.data, mods.ndstore.ROOT_NORMAL, 3)
    normals[::4] = normals[::4][:, [1, 2, 0]]
    mods.ndstore.write_attribute(obj.data, mods.ndstore.ROOT_NORMAL, normals, "FLOAT_VECTOR")


def _deepen_the_coat(mods, obj):
    depth = mods.ndstore.read_attribute(obj.data, mods.ndstore.COAT_DEPTH)
    mods.ndstore.write_attribute(obj.data, mods.ndstore.COAT_DEPTH, 2.0 * depth)


def _move_the_object(mods, obj):
    obj.rotation_euler.x += 0.3


def _turn_the_twist(mods, obj):
    obj.modifiers["Twist"].angle += 0.4


def _more_shape(mods, obj):
    obj.data.shape_keys.key_blocks["Squash"].value = 0.3


def _reverse_a_strand(mods, obj):
    """Same point count and positions, other strands: two strands of 4 points become one of 2 and one of 6."""
    offsets = np.empty(len(obj.data.curves) + 1, dtype=np.int32)
    obj.data.curve_offset_data.foreach_get("value", offsets)
    offsets[1] -= 2
    obj.data.curve_offset_data.foreach_set("value", offsets)
    obj.data.update_tag()


@pytest.mark.parametrize(
    "change",
    [
        _move_a_vertex,
        _flip_the_faces,
        _move_the_object,
        _turn_the_twist,
        _more_shape,
        _scale_the_root_normals,
        _deepen_the_coat,
        _reverse_a_strand,
    ],
)
def test_rebake_cache_is_invalidated_when_the_geometry_changes(mods, change):
    _lit_scene()
    fur_change = change in (_scale_the_root_normals, _deepen_the_coat, _reverse_a_strand)
    if fur_change:
        obj = _fur(mods)
    else:
        obj = _sphere()
        if change in (_turn_the_twist, _more_shape):
            _shape_keys(obj)
            _simple_deform(obj)
    before = helpers.baked(mods, obj)
    np.testing.assert_array_equal(helpers.baked(mods, obj), before)  # cached
    change(mods, obj)
    after = helpers.baked(mods, obj)
    assert np.abs(after - before).max() > 1e-3  # the change shows
    np.testing.assert_array_equal(after, _uncached(mods, obj))


def test_rebake_cache_follows_an_nd_reprojection(mods):
    """n-D fur on a Clifford torus: turning the surface in 4-space re-projects the fur (positions and
    root normals); the re-bake equals a fresh bake, before and after."""
    _lit_scene()
    assert bpy.ops.codim.add_torus(dimension=4) == {"FINISHED"}
    torus = bpy.context.active_object
    assert bpy.ops.codim.add_fur(count=400, length=0.2) == {"FINISHED"}
    fur = next(o for o in bpy.context.scene.objects if o.type == "CURVES" and o.codim.surface == torus)
    fur.codim.space = "PROJECTED"
    fur.codim.k_specular = 0.3
    before = helpers.baked(mods, fur)
    np.testing.assert_array_equal(helpers.baked(mods, fur), before)
    rotation = list(torus.codim.rotation)
    rotation[2] += 0.6
    torus.codim.rotation = rotation
    after = helpers.baked(mods, fur)
    assert np.abs(after - before).max() > 1e-3
    np.testing.assert_array_equal(after, _uncached(mods, fur))


def test_rebake_cache_is_bounded(mods, monkeypatch):
    _lit_scene()
    small = [_sphere(f"S{i}", transform=False) for i in range(3)]
    size = len(small[0].data.vertices)
    monkeypatch.setattr(mods.cache, "CACHE_POINTS", 2 * size)
    for obj in small:
        helpers.baked(mods, obj)
    assert len(mods.cache._cache) == 2  # the least recently used one was dropped
    assert sum(e.size for e in mods.cache._cache.values()) <= 2 * size
    monkeypatch.setattr(mods.cache, "CACHE_POINTS", size - 1)
    mods.bake.clear_cache()
    np.testing.assert_array_equal(helpers.baked(mods, small[0]), _uncached(mods, small[0]))
    assert len(mods.cache._cache) == 0  # too large to keep


def test_loading_a_file_empties_the_rebake_cache(mods):
    _lit_scene()
    obj = _sphere()
    helpers.baked(mods, obj)
    assert len(mods.cache._cache) == 1
    bpy.ops.wm.read_homefile(use_empty=True)
    assert len(mods.cache._cache) == 0 and mods.bake.cache_stats == {"hits": 0, "misses": 0}
