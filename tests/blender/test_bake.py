"""Baking (operators/bake/bake.py, operators/data/scene_data.py) on the installed extension: the colour
attribute contract, n-space versus 3-space lighting, compensation, additive lights, the lamp
mapping, fur, and the errors that must leave objects untouched."""

import math

import bpy
import helpers
import numpy as np
import pytest
from mathutils import Vector

ALONG_Y = (math.pi / 2, 0.0, 0.0)
"""A camera turned by this looks along +Y."""


def _clifford(mods, engine, nu=24, nv=24):
    sampled = engine.geometry.clifford_torus(nu=nu, nv=nv)
    positions, _ = mods.view_projection.project_points(sampled.points, None, np.zeros(6), "PERSPECTIVE", 4.0)
    return mods.objects.new_mesh_object("Clifford", sampled, positions)


def _strands(mods, nd_points, counts, name="Strands", kind="CURVE"):
    nd_points = np.asarray(nd_points, dtype=np.float64)
    return mods.objects.new_curves_object(name, nd_points[:, :3], counts, 0.01, nd_points=nd_points, kind=kind)


def test_mesh_bake_writes_active_point_colour_attribute(mods):
    obj = helpers.sphere()
    helpers.sun((0.3, -0.5, 0.8))
    count = helpers.bake(mods, obj)
    mesh = obj.data
    attribute = mesh.attributes[mods.ndstore.SHADING]
    assert attribute.data_type == "FLOAT_COLOR" and attribute.domain == "POINT"
    assert count == len(attribute.data) == len(mesh.vertices)
    assert mesh.color_attributes.active_color_name == mods.ndstore.SHADING
    assert mesh.color_attributes[mesh.color_attributes.render_color_index].name == mods.ndstore.SHADING
    rgba = helpers.stored_colours(obj.data)
    assert np.isfinite(rgba).all() and rgba.min() >= 0.0 and rgba.max() <= 1.0
    assert rgba[:, 0].std() > 0.05  # actually lit, not flat ambient


def test_curves_bake_and_viewport_colour(mods):
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(300, 3))
    obj = _strands(mods, pts, [3] * 100, kind="NONE")
    helpers.sun((0.0, 0.0, 1.0))
    count = helpers.bake(mods, obj)
    attribute = obj.data.attributes[mods.ndstore.SHADING]
    assert attribute.data_type == "FLOAT_COLOR" and attribute.domain == "POINT" and count == 300
    rgba = helpers.stored_colours(obj.data)
    assert np.isfinite(rgba).all() and 0.0 <= rgba.min() and rgba.max() <= 1.0
    np.testing.assert_allclose(obj.color[:3], rgba[:, :3].mean(axis=0), atol=1e-5)


def test_ambient_equals_projected_for_a_3d_mesh(mods):
    scene = bpy.context.scene
    direction = np.array([0.7, 0.6, 0.38])
    scene.codim.light_direction = tuple(direction) + (0.0,) * 5
    scene.codim.light_intensity = 0.8
    helpers.sun(direction, energy=0.8)
    obj = helpers.sphere()
    obj.codim.space = "PROJECTED"
    helpers.bake(mods, obj)
    projected = helpers.stored_colours(obj.data)
    obj.codim.space = "AMBIENT"
    helpers.bake(mods, obj)
    np.testing.assert_allclose(helpers.stored_colours(obj.data), projected, atol=1e-5)


def test_ambient_and_projected_differ_for_the_clifford_torus(mods, engine):
    scene = bpy.context.scene
    scene.codim.light_direction = (0.7, 0.6, 0.38, 0.0, 0.0, 0.0, 0.0, 0.0)
    helpers.sun((0.7, 0.6, 0.38))
    obj = _clifford(mods, engine)
    obj.codim.space = "AMBIENT"
    helpers.bake(mods, obj)
    ambient = helpers.stored_colours(obj.data)
    obj.codim.space = "PROJECTED"
    helpers.bake(mods, obj)
    projected = helpers.stored_colours(obj.data)
    assert np.isfinite(ambient).all() and np.isfinite(projected).all()
    assert np.abs(ambient - projected).max() > 0.05


def test_ambient_light_follows_the_nd_rotation(mods, engine):
    """Rotating the object in n-space while the light stays fixed must change the n-space bake."""
    scene = bpy.context.scene
    scene.codim.light_direction = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
    obj = _clifford(mods, engine)
    obj.codim.space = "AMBIENT"
    helpers.bake(mods, obj)
    before = helpers.stored_colours(obj.data)
    rotation = list(obj.codim.rotation)
    rotation[0] = 0.7  # xw plane
    obj.codim.rotation = rotation
    helpers.bake(mods, obj)
    assert np.abs(helpers.stored_colours(obj.data) - before).max() > 0.05


def test_auto_compensation_brings_a_4d_curve_toward_a_3d_surface(mods):
    scene = bpy.context.scene
    scene.codim.light_direction = (0.3, -0.2, 0.5, 0.4, 0.0, 0.0, 0.0, 0.0)
    rng = np.random.default_rng(7)
    directions = rng.normal(size=(4000, 4))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    starts = rng.uniform(-0.5, 0.5, size=(4000, 4))
    pts = np.stack([starts, starts + 0.01 * directions], axis=1).reshape(-1, 4)
    curve = _strands(mods, pts, [2] * 4000)
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=5)  # near-uniform normals
    sphere = bpy.context.object
    for obj in (curve, sphere):
        obj.codim.k_ambient, obj.codim.k_diffuse, obj.codim.color = 0.0, 1.0, (1.0, 1.0, 1.0)
        obj.codim.space = "AMBIENT"
    sphere.codim.condition = False  # the paper's local model (eq. 1): two-sided
    helpers.bake(mods, sphere)
    surface = helpers.stored_colours(sphere.data)[:, 0].mean()
    means = {}
    for mode in ("NONE", "AUTO"):
        curve.codim.compensation = mode
        helpers.bake(mods, curve)
        means[mode] = helpers.stored_colours(curve.data)[:, 0].mean()
    assert abs(surface - 0.5) < 0.03
    assert means["NONE"] > 0.8  # 8 / (3 pi) = 0.849 for a curve in 4-space
    assert abs(means["AUTO"] - surface) < abs(means["NONE"] - surface)
    assert abs(means["AUTO"] - 0.5) < 0.03


def test_two_lamps_add(mods):
    obj = helpers.sphere()
    obj.codim.k_ambient = 0.1
    obj.codim.k_diffuse = 0.4
    a = helpers.sun((0.4, -0.3, 0.8), energy=0.5, color=(1.0, 0.8, 0.6), name="A")
    b = helpers.sun((-0.6, 0.2, 0.3), energy=0.7, color=(0.5, 0.9, 1.0), name="B")
    ambient = obj.codim.k_ambient * np.asarray(obj.codim.color)
    results = {}
    for name, on in (("A", (a,)), ("B", (b,)), ("AB", (a, b))):
        for lamp in (a, b):
            lamp.hide_render = lamp not in on
        helpers.bake(mods, obj)
        results[name] = helpers.stored_colours(obj.data)[:, :3]
    assert results["AB"].max() < 0.999  # unclamped
    np.testing.assert_allclose(results["AB"], results["A"] + results["B"] - ambient, atol=2e-5)


def test_a_script_need_not_update_the_view_layer_before_a_bake(mods):
    """Moving the object, a lamp and the camera from a script, then baking at once, bakes them
    where they are now (Blender updates world matrices only when the depsgraph is evaluated)."""
    obj = helpers.sphere()
    obj.codim.k_specular, obj.codim.shininess = 0.5, 10.0
    lamp = helpers.sun((0.4, -0.3, 0.8))
    camera = helpers.camera((0.0, -6.0, 0.0), ALONG_Y)
    helpers.bake(mods, obj)
    before = helpers.stored_colours(obj.data)
    obj.location = (0.5, 0.2, -0.3)
    obj.rotation_euler = (0.4, 0.0, 0.9)
    lamp.rotation_quaternion = Vector((-0.5, 0.4, 0.6)).normalized().to_track_quat("Z", "Y")
    camera.location = (3.0, -4.0, 2.0)
    mods.bake.bake_object(obj, bpy.context.scene)  # no view_layer.update() in between
    moved = helpers.stored_colours(obj.data)
    assert np.abs(moved - before).max() > 0.1
    helpers.bake(mods, obj)  # the same, after an update
    np.testing.assert_array_equal(moved, helpers.stored_colours(obj.data))


def test_point_lamp_matches_the_documented_sun_equivalent(mods):
    """Point lamp of P watts at distance r lights like a Sun of strength P / (4 pi r^2)."""
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=0.01)
    plane = bpy.context.object
    plane.codim.k_ambient, plane.codim.k_diffuse = 0.0, 1.0
    data = bpy.data.lights.new("Point", "POINT")
    data.energy = 10.0
    lamp = bpy.data.objects.new("Point", data)
    lamp.location = (0.0, 0.0, 2.0)
    scene.collection.objects.link(lamp)
    helpers.bake(mods, plane)
    point = helpers.stored_colours(plane.data)[:, 0]
    lamp.hide_viewport = True
    helpers.sun((0.0, 0.0, 1.0), energy=10.0 / (4 * math.pi * 4.0))
    helpers.bake(mods, plane)
    np.testing.assert_allclose(point, helpers.stored_colours(plane.data)[:, 0], rtol=1e-3)
    assert 0.05 < point.mean() < 0.95  # neither dark nor clamped


def test_no_lamps_uses_a_default_light_and_says_so(mods):
    obj = helpers.sphere()
    summary = mods.bake.bake_objects([obj], bpy.context.scene)
    assert summary.objects == 1 and summary.points == len(obj.data.vertices)
    assert any("default" in m for m in summary.messages)
    assert helpers.stored_colours(obj.data)[:, 0].std() > 0.05


def test_specular_without_camera_fails_and_writes_nothing(mods):
    obj = helpers.sphere()
    helpers.sun((0.0, 0.0, 1.0))
    obj.codim.k_specular = 0.5
    with pytest.raises(mods.bake.BakeError, match="camera"):
        helpers.bake(mods, obj)
    assert mods.ndstore.SHADING not in obj.data.attributes
    assert len(obj.material_slots) == 0
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    with pytest.raises(RuntimeError, match="camera"):  # background mode turns the ERROR report into this
        bpy.ops.codim.bake()
    assert mods.ndstore.SHADING not in obj.data.attributes
    helpers.camera((0.0, -6.0, 0.0), ALONG_Y)
    assert bpy.ops.codim.bake() == {"FINISHED"}
    assert bpy.context.scene.codim.last_bake_points == len(obj.data.vertices)
    assert mods.ndstore.SHADING in obj.data.attributes


def test_nan_coordinates_fail_clearly_and_leave_the_object_unchanged(mods):
    obj = helpers.sphere()
    good = helpers.sphere(name="Good")
    helpers.bake(mods, obj)
    before = helpers.stored_colours(obj.data).copy()
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", co)
    co[5] = np.nan
    obj.data.vertices.foreach_set("co", co)
    obj.data.update()
    with pytest.raises(mods.bake.BakeError, match="NaN"):
        mods.bake.bake_objects([good, obj], bpy.context.scene)
    np.testing.assert_array_equal(helpers.stored_colours(obj.data), before)
    assert mods.ndstore.SHADING not in good.data.attributes  # nothing written when any object fails


def test_rebake_is_idempotent_and_keeps_user_data(mods):
    obj = helpers.sphere()
    helpers.sun((0.2, 0.1, 1.0))
    mesh = obj.data
    mine = mesh.attributes.new("mine", "FLOAT", "POINT")
    values = np.arange(len(mesh.vertices), dtype=np.float32)
    mine.data.foreach_set("value", values)
    user = bpy.data.materials.new("Mine")
    mesh.materials.append(user)
    for _ in range(3):
        helpers.bake(mods, obj)
        assert len(mesh.attributes) == len({a.name for a in mesh.attributes})
        names = [a.name for a in mesh.attributes]
        assert names.count(mods.ndstore.SHADING) == 1
        assert len(bpy.data.materials) == 2 and len(obj.material_slots) == 1
    assert mesh.materials[0] is user  # the user's material stays in the mesh
    assert obj.material_slots[0].material.name == "Codim Shading"
    np.testing.assert_array_equal(mods.ndstore.read_attribute(mesh, "mine"), values)


def test_fur_is_conditioned_attenuated_and_finite(mods):
    scene = bpy.context.scene
    helpers.camera((0.0, -6.0, 0.0), ALONG_Y)
    helpers.sun((0.6, -0.3, 0.75))
    up, down = (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)
    strands = [
        ([[0, 0, 0], [0, 0, 0.5], [0, 0, 1.0]], up),  # upright fibre, lit side
        ([[1, 0, 0], [1, 0, 0.5], [1, 0, 1.0]], down),  # root normal facing away: shadowed
        ([[2, 0, 0], [2.5, 0, 0], [3.0, 0, 0]], up),  # lying in the surface
        ([[4, 0, 0], [4, 0, 0], [4, 0, 0]], up),  # singular: all points coincide
    ]
    pts = np.array([p for s, _ in strands for p in s], dtype=np.float64)
    normals = np.repeat(np.array([n for _, n in strands], dtype=np.float32), 3, axis=0)
    depth = np.tile(np.array([1.0, 0.5, 0.0], dtype=np.float32), 4)
    obj = _strands(mods, pts, [3] * 4, name="Fur", kind="FUR")
    mods.ndstore.write_attribute(obj.data, mods.ndstore.ROOT_NORMAL, normals, "FLOAT_VECTOR")
    mods.ndstore.write_attribute(obj.data, mods.ndstore.COAT_DEPTH, depth)
    settings = obj.codim
    settings.k_ambient, settings.k_diffuse, settings.k_specular = 0.1, 0.9, 0.3
    settings.condition, settings.density = True, 0.5
    helpers.bake(mods, obj)
    rgba = helpers.stored_colours(obj.data)
    assert np.isfinite(rgba).all() and rgba.min() >= 0.0 and rgba.max() <= 1.0
    ambient = settings.k_ambient * np.asarray(settings.color)
    np.testing.assert_allclose(rgba[3:6, :3], np.tile(ambient, (3, 1)), atol=1e-6)  # conditioned away
    upright = rgba[0:3, 0]
    assert upright[0] < upright[1] < upright[2]  # attenuated toward the root, brightest at the tip
    settings.density = 0.0
    helpers.bake(mods, obj)
    assert helpers.stored_colours(obj.data)[0, 0] > upright[0]
    scene.camera = None
    settings.k_specular, settings.density = 0.0, 0.5
    with pytest.raises(mods.bake.BakeError, match="Coat Density"):
        helpers.bake(mods, obj)


def test_bake_all_bakes_codim_objects_only(mods, engine):
    plain = helpers.sphere(name="Plain")
    torus = _clifford(mods, engine, nu=8, nv=8)
    bpy.ops.codim.bake_all()
    assert mods.ndstore.SHADING in torus.data.attributes
    assert mods.ndstore.SHADING not in plain.data.attributes


def test_self_shadowing_makes_a_surface_one_sided(mods):
    """With Self-Shadowing a closed surface in 3-space is dark (ambient only) where it faces away
    from the light, in both spaces; without it, both sides are lit (|n . l|)."""
    light = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    bpy.context.collection.objects.link(light)  # default sun points down -Z: the light is above
    bpy.context.scene.codim.light_direction = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # the same, for AMBIENT
    bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16)
    sphere = bpy.context.object
    sphere.codim.k_ambient, sphere.codim.k_diffuse, sphere.codim.color = 0.1, 1.0, (1.0, 1.0, 1.0)
    z = mods.ndstore.read_positions(sphere.data)[:, 2]
    lower, upper = z < -0.2, z > 0.2
    for space in ("PROJECTED", "AMBIENT"):
        sphere.codim.space = space
        sphere.codim.condition = True
        helpers.bake(mods, sphere)
        shadowed = helpers.stored_colours(sphere.data)[:, 0]
        np.testing.assert_allclose(shadowed[lower], 0.1, atol=1e-6)
        assert shadowed[upper].min() > 0.2
        sphere.codim.condition = False
        helpers.bake(mods, sphere)
        two_sided = helpers.stored_colours(sphere.data)[:, 0]
        assert two_sided[lower].min() > 0.2
        np.testing.assert_allclose(two_sided[upper], shadowed[upper], atol=1e-6)


@pytest.mark.parametrize("scale", [(2.0, 2.0, 2.0), (1.0, 2.5, 0.5)], ids=["uniform", "non-uniform"])
def test_transformed_fur_bakes_like_the_same_fur_in_world_space(mods, scale):
    """The object transform reaches root normals (inverse transpose) and coat depths (lengths along
    the normal) whatever the transform: baking transformed fur equals baking its world-space copy."""
    from mathutils import Matrix

    helpers.camera((0.5, -7.0, 1.0), ALONG_Y)
    helpers.sun((0.6, -0.3, 0.75))
    rng = np.random.default_rng(3)
    roots = rng.uniform(-1.0, 1.0, (40, 3))
    normals = rng.normal(size=(40, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    tips = roots + 0.3 * normals + 0.1 * rng.normal(size=(40, 3))
    pts = np.stack([roots, 0.5 * (roots + tips), tips], axis=1).reshape(-1, 3)
    point_normals = np.repeat(normals, 3, axis=0).astype(np.float32)
    depth = np.tile(np.float32([0.3, 0.15, 0.0]), 40)
    matrix = Matrix.LocRotScale((0.3, -0.2, 0.5), Matrix.Rotation(0.7, 3, (1.0, 2.0, 0.5)).to_quaternion(), scale)
    m = np.array(matrix)
    linear = m[:3, :3]
    world_normals = point_normals @ np.linalg.inv(linear)
    stretch = np.linalg.norm(point_normals @ linear.T, axis=1)
    world_normals /= np.linalg.norm(world_normals, axis=1, keepdims=True)
    colours = []
    for name, points, nrm, dep, transform in (
        ("Local", pts, point_normals, depth, matrix),
        ("World", pts @ linear.T + m[:3, 3], world_normals, depth * stretch, Matrix.Identity(4)),
    ):
        obj = _strands(mods, points, [3] * 40, name=name, kind="FUR")
        obj.matrix_world = transform
        mods.ndstore.write_attribute(obj.data, mods.ndstore.ROOT_NORMAL, nrm, "FLOAT_VECTOR")
        mods.ndstore.write_attribute(obj.data, mods.ndstore.COAT_DEPTH, dep)
        settings = obj.codim
        settings.k_ambient, settings.k_diffuse, settings.k_specular = 0.1, 0.7, 0.2
        settings.condition, settings.density = True, 0.6
        bpy.context.view_layer.update()
        helpers.bake(mods, obj)
        colours.append(helpers.stored_colours(obj.data))
    np.testing.assert_allclose(colours[0], colours[1], atol=2e-5)
    assert colours[0][:, 0].std() > 0.02  # lit, shadowed and attenuated points: a real comparison
