"""Fur on any mesh (operators/ui/fur.py): strand and point counts, attachment to the surface like
Blender's own hair, seeded reproducibility, roots on the surface, the root normal and coat depth
the bake needs, direction fields, vertex groups, legacy particle hair, n-D surfaces, bad input,
and (when the bake exists) conditioning and attenuation of the baked colour."""

import math

import bpy
import helpers
import numpy as np
import pytest


@pytest.fixture
def fur(mods):
    return mods.fur


@pytest.fixture
def nd(mods):
    return mods.ndstore


@pytest.fixture
def bake(mods):
    return mods.bake


def _strands(nd, obj, per):
    return nd.read_positions(obj.data).astype(np.float64).reshape(-1, per, 3)


def _grid():
    """A 2 x 2 grid in z = 0 whose UVs are ((x + 1) / 2, (y + 1) / 2)."""
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=9, y_subdivisions=9, size=2.0)
    return bpy.context.object


def test_counts(fur):
    surface = helpers.sphere()
    for count, segments in ((500, 1), (321, 4)):
        obj = fur.make_fur(surface, count=count, segments=segments, length=0.1)
        assert obj.type == "CURVES"
        assert len(obj.data.curves) == count
        assert len(obj.data.points) == count * (segments + 1)


def test_density_gives_count_by_world_area(fur):
    surface = _grid()  # area 4
    surface.scale = (2.0, 1.0, 1.0)  # world area 8
    bpy.context.view_layer.update()
    obj = fur.make_fur(surface, density=100.0)
    assert len(obj.data.curves) == 800


def test_attachment_like_blender_hair(fur, nd):
    surface = _grid()
    surface.location = (1.0, 2.0, 3.0)
    surface.rotation_euler = (0.3, 0.0, 0.5)
    obj = fur.make_fur(surface, count=400)
    bpy.context.view_layer.update()
    assert obj.data.surface == surface
    assert obj.data.surface_uv_map == surface.data.uv_layers.active.name
    assert obj.parent == surface
    assert np.allclose(np.array(obj.matrix_world), np.array(surface.matrix_world), atol=1e-6)
    assert obj.codim.kind == "FUR" and obj.codim.surface == surface
    assert obj.codim.manifold_dimension == 1 and obj.codim.ambient_dimension == 3 and obj.codim.condition
    assert len(obj.material_slots) >= 1
    attribute = obj.data.attributes["surface_uv_coordinate"]
    assert attribute.domain == "CURVE" and attribute.data_type == "FLOAT2"
    uv = np.empty(len(attribute.data) * 2, dtype=np.float32)
    attribute.data.foreach_get("vector", uv)
    uv = uv.reshape(-1, 2)
    assert np.all((uv >= 0) & (uv <= 1))
    roots = _strands(nd, obj, 2)[:, 0]
    assert np.allclose(uv, (roots[:, :2] + 1.0) / 2.0, atol=1e-5)


def test_seeded_reproducibility(fur, nd):
    surface = helpers.sphere()
    kwargs = dict(count=300, segments=2, length_random=0.5, direction_random=0.3)
    a = nd.read_positions(fur.make_fur(surface, seed=7, **kwargs).data)
    b = nd.read_positions(fur.make_fur(surface, seed=7, **kwargs).data)
    c = nd.read_positions(fur.make_fur(surface, seed=8, **kwargs).data)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_roots_on_surface_and_uniform_by_area(fur, nd):
    bpy.ops.mesh.primitive_cube_add(size=2.0)
    cube = bpy.context.object
    cube.data.vertices[0].co.x -= 1.0  # stretch one corner: faces get different areas
    obj = fur.make_fur(cube, count=20000, seed=3)
    roots = _strands(nd, obj, 2)[:, 0]
    # every root lies in the plane of some triangle of the mesh, inside it
    mesh = cube.data
    mesh.calc_loop_triangles()
    tris = np.array([t.vertices[:] for t in mesh.loop_triangles])
    co = np.array([v.co[:] for v in mesh.vertices])
    a, b, c = co[tris[:, 0]], co[tris[:, 1]], co[tris[:, 2]]
    normal = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(normal, axis=1)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    dist = np.abs(np.einsum("rtj,tj->rt", roots[:, None, :] - a[None], normal))
    # barycentric inside test per triangle
    inside = np.ones(dist.shape, dtype=bool)
    for p, q in ((a, b), (b, c), (c, a)):
        edge = np.cross(q - p, normal)
        inside &= np.einsum("rtj,tj->rt", roots[:, None, :] - p[None], edge) <= 1e-5
    hit = (dist < 1e-5) & inside
    assert np.all(hit.any(axis=1))
    # roots per triangle follow its area (chi-square-like bound, 20000 samples)
    owner = np.argmax(hit, axis=1)
    observed = np.bincount(owner, minlength=len(tris))
    expected = len(roots) * area / area.sum()
    assert np.all(np.abs(observed - expected) < 5 * np.sqrt(expected) + 5)


def test_root_normal_and_coat_depth_for_straight_normal_strands(fur, nd):
    surface = helpers.sphere()
    length, segments = 0.25, 3
    obj = fur.make_fur(surface, count=1000, length=length, segments=segments)
    per = segments + 1
    strands = _strands(nd, obj, per)
    normal = nd.read_attribute(obj.data, nd.ROOT_NORMAL, 3).astype(np.float64).reshape(-1, per, 3)
    depth = nd.read_attribute(obj.data, nd.COAT_DEPTH).reshape(-1, per)
    assert obj.data.attributes[nd.ROOT_NORMAL].domain == "POINT"
    assert obj.data.attributes[nd.COAT_DEPTH].domain == "POINT"
    assert np.allclose(np.linalg.norm(normal, axis=2), 1.0, atol=1e-5)
    assert np.all(normal == normal[:, :1])  # one normal per strand
    roots = strands[:, 0]
    assert np.all(np.einsum("ij,ij->i", normal[:, 0], roots) > 0.9 * np.linalg.norm(roots, axis=1))  # outward
    assert np.allclose(strands[:, -1] - roots, length * normal[:, 0], atol=1e-5)
    assert np.allclose(depth[:, 0], length, atol=1e-5)
    assert np.allclose(depth[:, -1], 0.0, atol=1e-6)
    assert np.allclose(depth, length * (1 - np.linspace(0, 1, per)), atol=1e-5)


def test_coat_depth_matches_engine_for_tilted_strands(fur, nd, engine):
    surface = helpers.sphere()
    segments = 3
    obj = fur.make_fur(surface, count=500, length=0.2, segments=segments, direction_random=2.0, length_random=0.3)
    per = segments + 1
    points = nd.read_positions(obj.data).astype(np.float64)
    normal = nd.read_attribute(obj.data, nd.ROOT_NORMAL, 3).astype(np.float64)[::per]
    expected = engine.fur.coat_depth(points, points[::per], normal, np.full(500, per))
    depth = nd.read_attribute(obj.data, nd.COAT_DEPTH)
    assert np.allclose(depth, expected, atol=1e-5)
    assert np.any(depth[::per] == 0) and np.any(depth[::per] > 0.05)  # some strands tilt below the tangent plane


def test_length_randomness_shortens(fur, nd):
    surface = helpers.sphere()
    obj = fur.make_fur(surface, count=2000, length=0.2, length_random=0.5)
    strands = _strands(nd, obj, 2)
    lengths = np.linalg.norm(strands[:, 1] - strands[:, 0], axis=1)
    assert lengths.max() <= 0.2 + 1e-6 and lengths.min() >= 0.1 - 1e-6
    assert lengths.std() > 0.01
    depth = nd.read_attribute(obj.data, nd.COAT_DEPTH).reshape(-1, 2)
    assert np.allclose(depth[:, 0], lengths, atol=1e-5)


def test_meridian_field_points_north_in_tangent_plane(fur, nd):
    surface = helpers.sphere(segments=64, rings=32)
    obj = fur.make_fur(surface, count=2000, length=0.1, direction="MERIDIAN")
    strands = _strands(nd, obj, 2)
    roots = strands[:, 0]
    d = (strands[:, 1] - roots) / 0.1
    n = nd.read_attribute(obj.data, nd.ROOT_NORMAL, 3).reshape(-1, 2, 3)[:, 0]
    away = np.abs(roots[:, 2]) < 0.95  # the field is singular at the poles
    assert np.allclose(np.einsum("ij,ij->i", d, n)[away], 0.0, atol=1e-5)
    assert np.all(d[away, 2] > 0)
    # blend lifts the field toward the normal: 0.5 gives 45 degrees
    lifted = fur.make_fur(surface, count=2000, length=0.1, direction="MERIDIAN", blend=0.5)
    s = _strands(nd, lifted, 2)
    n2 = nd.read_attribute(lifted.data, nd.ROOT_NORMAL, 3).reshape(-1, 2, 3)[:, 0]
    cos = np.einsum("ij,ij->i", (s[:, 1] - s[:, 0]) / 0.1, n2)
    assert np.allclose(cos[np.abs(s[:, 0, 2]) < 0.95], math.cos(math.pi / 4), atol=1e-4)
    # depth follows the height above the tangent plane at the root
    depth = nd.read_attribute(lifted.data, nd.COAT_DEPTH).reshape(-1, 2)
    assert np.allclose(depth[:, 0], 0.1 * cos, atol=1e-5)


def test_uv_and_attribute_directions(fur, nd):
    surface = _grid()
    obj = fur.make_fur(surface, count=200, length=0.1, direction="UV")
    s = _strands(nd, obj, 2)
    assert np.allclose((s[:, 1] - s[:, 0]) / 0.1, [1.0, 0.0, 0.0], atol=1e-5)
    field = np.tile(np.array([0.0, -1.0, 0.5], dtype=np.float32), len(surface.data.vertices))
    surface.data.attributes.new("comb", "FLOAT_VECTOR", "POINT").data.foreach_set("vector", field)
    obj = fur.make_fur(surface, count=200, length=0.1, direction="ATTRIBUTE", direction_attribute="comb")
    s = _strands(nd, obj, 2)
    assert np.allclose((s[:, 1] - s[:, 0]) / 0.1, [0.0, -1.0, 0.0], atol=1e-5)
    with pytest.raises(ValueError, match="attribute"):
        fur.make_fur(surface, count=10, direction="ATTRIBUTE", direction_attribute="missing")


def test_vertex_group_restricts_roots(fur, nd):
    surface = _grid()
    group = surface.vertex_groups.new(name="patch")
    xs = np.array([v.co.x for v in surface.data.vertices])
    group.add([int(i) for i in np.flatnonzero(xs > 0.3)], 1.0, "REPLACE")
    obj = fur.make_fur(surface, count=1000, vertex_group="patch")
    roots = _strands(nd, obj, 2)[:, 0]
    cell = 2.0 / 8
    assert np.all(roots[:, 0] > 0.3 - cell - 1e-6)
    empty = surface.vertex_groups.new(name="empty")
    before = len(bpy.data.objects)
    with pytest.raises(ValueError, match="zero total weight"):
        fur.make_fur(surface, count=10, vertex_group=empty.name)
    assert len(bpy.data.objects) == before


def test_bad_input_creates_nothing(fur):
    before = (len(bpy.data.objects), len(bpy.data.hair_curves))
    with pytest.raises(ValueError, match="mesh"):
        fur.make_fur(None, count=10)
    mesh = bpy.data.meshes.new("points")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [])
    loose = bpy.data.objects.new("points", mesh)
    bpy.context.collection.objects.link(loose)
    before = (len(bpy.data.objects), len(bpy.data.hair_curves))
    with pytest.raises(ValueError, match="no faces"):
        fur.make_fur(loose, count=10)
    surface = helpers.sphere()
    before = (len(bpy.data.objects), len(bpy.data.hair_curves))
    with pytest.raises(ValueError, match="at least one strand"):
        fur.make_fur(surface, count=0)
    assert (len(bpy.data.objects), len(bpy.data.hair_curves)) == before
    # the operator reports the error (bpy raises it as RuntimeError) and creates nothing
    for active in (None, loose):
        bpy.context.view_layer.objects.active = active
        with pytest.raises(RuntimeError, match="mesh|faces"):
            bpy.ops.codim.add_fur(count=10)
        assert (len(bpy.data.objects), len(bpy.data.hair_curves)) == before


def test_operator_grows_fur_on_active_mesh(fur, nd):
    surface = helpers.sphere()
    assert bpy.ops.codim.add_fur(count=123, length=0.05, segments=2, seed=4) == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj.type == "CURVES" and obj.codim.kind == "FUR" and obj.data.surface == surface
    assert len(obj.data.curves) == 123 and len(obj.data.points) == 369
    same = fur.make_fur(surface, count=123, length=0.05, segments=2, seed=4)
    assert np.allclose(nd.read_positions(obj.data), nd.read_positions(same.data), atol=1e-6)  # float32 length


def _particle_emitter(count=40, children=True):
    surface = helpers.sphere(location=(2.0, 0.0, 0.0))
    surface.modifiers.new("hair", "PARTICLE_SYSTEM")
    settings = surface.particle_systems[0].settings
    settings.type = "HAIR"
    settings.count = count
    settings.hair_length = 0.3
    settings.child_type = "INTERPOLATED" if children else "NONE"
    settings.child_percent = 5
    settings.rendered_child_count = 5
    return surface


def test_particle_hair_converts_with_root_normals(fur, nd):
    surface = _particle_emitter()
    before = len(bpy.data.objects)
    assert bpy.ops.codim.convert_particle_hair() == {"FINISHED"}
    assert len(bpy.data.objects) == before + 1
    obj = bpy.context.active_object
    bpy.context.view_layer.update()
    assert obj.type == "CURVES" and obj.codim.kind == "FUR" and obj.data.surface == surface
    assert obj.parent == surface
    assert np.allclose(np.array(obj.matrix_world), np.array(surface.matrix_world), atol=1e-6)
    assert len(obj.data.curves) == 40 * 5  # with children on, Blender converts the children
    offsets = np.empty(len(obj.data.curves) + 1, dtype=np.int32)
    obj.data.curve_offset_data.foreach_get("value", offsets)
    points = nd.read_positions(obj.data).astype(np.float64)
    roots = points[offsets[:-1]]
    normal = nd.read_attribute(obj.data, nd.ROOT_NORMAL, 3)
    depth = nd.read_attribute(obj.data, nd.COAT_DEPTH)
    assert np.allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-5)
    radial = roots / np.linalg.norm(roots, axis=1, keepdims=True)  # emitter-local: a sphere at its origin
    assert np.all(np.einsum("ij,ij->i", normal[offsets[:-1]], radial) > 0.98)
    tips = points[offsets[1:] - 1]
    heights = np.einsum("ij,ij->i", tips - roots, normal[offsets[:-1]])
    assert np.allclose(depth[offsets[:-1]], np.maximum(heights, 0), atol=1e-4)
    assert np.allclose(depth[offsets[1:] - 1], 0.0, atol=1e-6)
    assert not surface.modifiers[0].show_render  # not drawn twice
    with pytest.raises(RuntimeError, match="no hair particle system"):
        bpy.context.view_layer.objects.active = helpers.sphere()
        bpy.ops.codim.convert_particle_hair()


def _clifford(mods, engine, nu=24, nv=24):
    return mods.add.add_sampled("Clifford", engine.geometry.clifford_torus(nu=nu, nv=nv))


def test_fur_on_clifford_torus_grows_in_4_space(mods, engine, fur, nd):
    surface = _clifford(mods, engine)
    assert surface.codim.kind == "SURFACE" and surface.codim.ambient_dimension == 4
    length = 0.2
    obj = fur.make_fur(surface, count=500, length=length, segments=2)
    assert obj.codim.ambient_dimension == 4 and obj.codim.kind == "FUR" and obj.codim.surface == surface
    points, _ = nd.read_nd(obj.data, 4)
    strands = points.reshape(-1, 3, 4)
    roots, tips = strands[:, 0], strands[:, -1]
    radial = roots / np.linalg.norm(roots, axis=1, keepdims=True)
    assert np.allclose(tips - roots, length * radial, atol=1e-3)
    # roots on the (flat-faceted) torus: |x, y| and |z, w| near r1 = r2 = 1
    assert np.all(np.abs(np.linalg.norm(roots[:, :2], axis=1) - 1) < 0.01)
    assert np.all(np.abs(np.linalg.norm(roots[:, 2:], axis=1) - 1) < 0.01)
    # the 3D points are the surface's projection of the n-D points
    expected, _ = mods.view_projection.project_object(obj)
    assert np.allclose(nd.read_positions(obj.data), expected, atol=1e-5)
    # the surface's view re-projects the fur with it (its View modifier, driven by the surface's)
    surface.codim.rotation[0] = 0.7
    expected, _ = mods.view_projection.project_object(obj)
    assert np.allclose(nd.read_positions(_drawn(obj)), expected, atol=1e-5)
    depth = nd.read_attribute(obj.data, nd.COAT_DEPTH).reshape(-1, 3)
    assert np.allclose(depth, length * np.array([1.0, 0.5, 0.0]), atol=1e-4)
    normal = nd.read_attribute(obj.data, nd.ROOT_NORMAL, 3)
    assert np.allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-5)


def _drawn(obj):
    """What Blender draws of ``obj``: its evaluated data (the View modifier's output)."""
    bpy.context.view_layer.update()
    return obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data


def _projected_surface_normals_at(surface, points):
    """Normals of the projected surface mesh as drawn (its faces' normals) at the surface vertex
    nearest each point: an independent reference for the fur's root normals."""
    mesh = _drawn(surface)
    vertices = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", vertices)
    normals = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertex_normals.foreach_get("vector", normals)
    vertices, normals = vertices.reshape(-1, 3), normals.reshape(-1, 3)
    nearest = np.argmin(((points[:, None, :] - vertices[None, :, :]) ** 2).sum(axis=2), axis=1)
    return normals[nearest]


def test_root_normals_of_4d_fur_follow_the_projected_surface(mods, engine, fur, nd):
    """In 3-space the coat is conditioned by the projected surface's normal at each root, and that
    normal changes when the n-D view turns the surface: it is recomputed on every re-projection."""
    surface = _clifford(mods, engine, nu=48, nv=48)
    obj = fur.make_fur(surface, count=300, length=0.05, segments=1, seed=4)
    roots = lambda: nd.read_positions(obj.data)[::2]  # noqa: E731
    normal_before = nd.read_attribute(obj.data, nd.ROOT_NORMAL, 3)[::2]
    reference = _projected_surface_normals_at(surface, roots())
    agree = np.abs(np.einsum("ij,ij->i", normal_before, reference))
    assert np.median(agree) > 0.98  # the same tangent plane (up to the facets of a 48 x 48 mesh)
    grow = nd.read_positions(obj.data)[1::2] - roots()
    assert np.all(np.einsum("ij,ij->i", normal_before, grow) >= 0)  # turned to the side the strand grows
    surface.codim.rotation[0] = 0.9  # xw: the projected torus changes shape
    roots = lambda: nd.read_positions(_drawn(obj))[::2]  # noqa: E731  (the View modifier draws it now)
    normal_after = nd.read_attribute(_drawn(obj), nd.ROOT_NORMAL, 3)[::2]
    assert np.median(np.abs(np.einsum("ij,ij->i", normal_before, normal_after))) < 0.99
    agree = np.abs(np.einsum("ij,ij->i", normal_after, _projected_surface_normals_at(surface, roots())))
    assert np.median(agree) > 0.98


# ------------------------------------------------------------------------------------------------
# baking (skipped until operators/bake/bake.py has bake_object)


def _baked(bake, nd, obj, scene):
    bake.bake_object(obj, scene)
    return nd.read_attribute(obj.data, nd.SHADING, 4)


def _sun_from_top():
    """A Sun shining straight down (the light comes from +Z) and a camera on -Y facing the origin."""
    helpers.camera((0.0, -6.0, 0.0), (math.pi / 2, 0.0, 0.0))
    return helpers.sun()


def _fibre_settings(obj, density=0.0, condition=True):
    s = obj.codim
    s.color = (0.8, 0.6, 0.4)
    s.k_ambient, s.k_diffuse, s.k_specular = 0.1, 0.9, 0.0
    s.condition = condition
    s.density = density
    s.space = "PROJECTED"


def test_bake_conditioning_shadows_the_far_side(bake, fur, nd, empty_scene):
    surface = helpers.sphere()
    _sun_from_top()
    obj = fur.make_fur(surface, count=400, length=0.1)
    _fibre_settings(obj, condition=True)
    colour = _baked(bake, nd, obj, empty_scene).reshape(-1, 2, 4)
    normal = nd.read_attribute(obj.data, nd.ROOT_NORMAL, 3).reshape(-1, 2, 3)[:, 0]
    away = normal[:, 2] < -0.05
    ambient = 0.1 * np.array([0.8, 0.6, 0.4])
    assert away.sum() > 50
    assert np.allclose(colour[away, :, :3], ambient, atol=2e-6)
    facing = (normal[:, 2] > 0.5) & (normal[:, 2] < 0.9)  # lit, and across the light (sin(alpha) > 0.4)
    assert np.all(colour[facing, :, 0] > ambient[0] + 0.05)
    _fibre_settings(obj, condition=False)
    colour = _baked(bake, nd, obj, empty_scene).reshape(-1, 2, 4)
    side = away & (np.abs(normal[:, 2]) < 0.7)  # strands across the light are lit without conditioning
    assert np.all(colour[side, :, 0] > ambient[0] + 0.05)


def test_bake_coat_darkens_roots(bake, fur, nd, empty_scene):
    surface = helpers.sphere()
    _sun_from_top()
    # seen from the top, as lit; strands seen edge-on are left out: there the view term
    # 1 / |n . v| of eq. 8 changes from one point of a strand to the next as fast as the depth does
    empty_scene.camera.location, empty_scene.camera.rotation_euler = (0.0, 0.0, 6.0), (0.0, 0.0, 0.0)
    obj = fur.make_fur(surface, count=400, length=0.5, segments=2)
    _fibre_settings(obj, density=0.0)
    colour = _baked(bake, nd, obj, empty_scene).reshape(-1, 3, 4)[:, :, :3].sum(axis=2)
    facing = nd.read_attribute(obj.data, nd.ROOT_NORMAL, 3).reshape(-1, 3, 3)[:, 0, 2] > 0.3
    lit = (colour[:, -1] > 0.1 * 1.8 + 0.05) & facing  # tips well above ambient, not seen edge-on
    assert lit.sum() > 50
    assert np.allclose(colour[lit, 0], colour[lit, -1], atol=1e-5)  # no coat: uniform along the strand
    _fibre_settings(obj, density=0.5)
    colour = _baked(bake, nd, obj, empty_scene).reshape(-1, 3, 4)[:, :, :3].sum(axis=2)
    assert np.all(colour[lit, 0] < colour[lit, -1] - 1e-3)  # the root is darker than the tip
    assert np.all(colour[lit, 0] <= colour[lit, 1] + 1e-6) and np.all(colour[lit, 1] <= colour[lit, 2] + 1e-6)


def test_particle_hair_bakes(bake, mods, nd, empty_scene):
    surface = _particle_emitter(children=False)
    _sun_from_top()
    obj = mods.particle_hair.convert_particle_hair(surface)
    _fibre_settings(obj)
    colour = _baked(bake, nd, obj, empty_scene)
    assert colour.shape == (len(obj.data.points), 4)
    assert np.all(np.isfinite(colour)) and colour[:, :3].max() > 0.1 * 0.8 + 0.01


def test_every_writer_stores_unit_root_normals(mods, engine, fur, nd):
    """Live reads ``ndstore.ROOT_NORMAL`` as it is (the bake normalises): make_fur on a mesh and on
    a 4-D surface (again after an n-D turn), the satin sphere's fibres and converted particle
    hair all store unit normals."""
    coats = [fur.make_fur(helpers.sphere(), count=200, length=0.1, segments=2, seed=1)]
    surface = _clifford(mods, engine, nu=24, nv=24)
    coats.append(fur.make_fur(surface, count=200, length=0.05, segments=1, seed=2))
    bpy.ops.codim.add_satin_sphere()
    coats.append(next(o for o in bpy.context.scene.objects if o.type == "CURVES" and o.name.startswith("Satin")))
    _particle_emitter()
    assert bpy.ops.codim.convert_particle_hair() == {"FINISHED"}
    coats.append(bpy.context.active_object)
    for obj in coats:
        normal = nd.read_attribute(obj.data, nd.ROOT_NORMAL, 3).astype(np.float64)
        assert np.allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-6), obj.name
    surface.codim.rotation[0] = 0.9  # turned 4-D fur: its View modifier draws its normals
    normal = nd.read_attribute(_drawn(coats[1]), nd.ROOT_NORMAL, 3).astype(np.float64)
    assert np.allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-6)


# ------------------------------------------------------------------------------------------------
# fur on an animated character: it follows its deforming surface and is lit live per frame


FRAMES = (1, 6, 12)


def _character(deform):
    """A UV sphere deformed over frames 1-12 by ``deform``: a posed, keyframed Armature bending
    its upper half, an animated shape key, or a Wave modifier (animated by time)."""
    helpers.lamp("SUN", rotation=(0.9, 0.1, 0.3))
    helpers.camera()
    body = helpers.sphere(24, 12)
    body.name = "Body"
    if deform == "armature":
        rig = helpers.armature_deformed(body)
        group = body.vertex_groups["Bone"]
        upper = [v.index for v in body.data.vertices if v.co.z <= 0.0]
        group.remove(upper)  # the lower half stays, the upper half bends: a limb
        pose = rig.pose.bones["Bone"]
        pose.rotation_euler, pose.scale = (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)
        pose.keyframe_insert("rotation_euler", frame=1)
        pose.rotation_euler = (1.1, 0.0, 0.5)
        pose.keyframe_insert("rotation_euler", frame=12)
    elif deform == "shape key":
        body.shape_key_add(name="Basis")
        key = body.shape_key_add(name="Squash")
        co = np.empty(len(key.data) * 3, dtype=np.float32)
        key.data.foreach_get("co", co)
        co = co.reshape(-1, 3) * np.float32((1.4, 0.8, 0.6)) + np.float32((0.0, 0.0, 0.3)) * co.reshape(-1, 3)[:, :1]
        key.data.foreach_set("co", co.ravel())
        key.value = 0.0
        key.keyframe_insert("value", frame=1)
        key.value = 1.0
        key.keyframe_insert("value", frame=12)
    else:
        wave = body.modifiers.new("Wave", "WAVE")
        wave.height, wave.width, wave.speed = 0.25, 0.6, 0.1
    return body


def _roots_on(mods, fur, body):
    """How far each strand's first drawn point is from its root's triangle on the drawn surface."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    drawn = fur.evaluated_get(depsgraph).data
    surface = body.evaluated_get(depsgraph).data
    co = np.empty(len(surface.vertices) * 3, dtype=np.float32)
    surface.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    read = mods.ndstore.read_attribute
    vertices = np.stack([read(fur.data, f"codim_root_v{j}", dtype=np.int64) for j in range(3)], axis=1)
    weights = read(fur.data, "codim_root_weights", 3)
    expected = np.einsum("sk,skn->sn", weights, co[vertices])
    offsets = np.empty(len(drawn.curves) + 1, dtype=np.int32)
    drawn.curve_offset_data.foreach_get("value", offsets)
    first = mods.ndstore.read_positions(drawn)[offsets[:-1]]
    return np.linalg.norm(first - expected, axis=1)


@pytest.mark.parametrize("deform", ["armature", "shape key", "wave"])
def test_fur_on_a_deforming_surface_follows_it_and_is_lit_live_as_baked_per_frame(mods, deform):
    body = _character(deform)
    bpy.context.scene.frame_set(1)
    with bpy.context.temp_override(active_object=body, object=body, selected_objects=[body]):
        assert bpy.ops.codim.add_fur(count=500, length=0.25, segments=3, direction_random=0.3) == {"FINISHED"}
    fur = bpy.context.active_object
    fur.codim.density, fur.codim.k_specular = 0.5, 0.2
    fur.codim.live = True
    assert [m.name for m in fur.modifiers] == ["Codim Follow Surface", "Codim Shading"]
    assert mods.fur_follow.following_text(fur) and "'Body'" in mods.fur_follow.following_text(fur)
    assert body.add_rest_position_attribute
    seen = []
    for frame in FRAMES:
        bpy.context.scene.frame_set(frame)
        # Blender finds each root's triangle by its UV on the quads as split where they are drawn,
        # so a few roots sit in the other half of a bent quad than the one they were grown in
        off = _roots_on(mods, fur, body)
        assert np.mean(off < 1e-4) > 0.9 and off.max() < 0.15, "the fur follows its surface"
        colours = helpers.live_colours(fur)
        helpers.assert_close(colours, helpers.baked(mods, fur))
        seen.append(colours)
    assert max(np.abs(seen[0] - s).max() for s in seen[1:]) > 0.05  # the deformation re-lights it


@pytest.mark.parametrize("modifier", ["SUBSURF", "WAVE"])
def test_fur_on_a_modified_surface_away_from_the_origin_is_lit_live_as_baked(mods, modifier):
    """The soak's seed 707: fur grown on a cube at (-2, 0, 0) with a Subdivision Surface was lit
    live 229.5/255 from its bake. Its roots are sampled on the drawn surface (by UV where the
    modifier changes the point count, by the grown triangle where it deforms), and the sampled
    normal was taken to the fur's space by the product of the fur's world-to-object matrix and
    the surface's M^-T, whose translations (a column and a row) made its 3 x 3 part diag(5, 1, 1):
    every root normal leaned toward x. Here the Sun lights the cube's sides, so the conditioning
    [n . l > 0] of strands near its edges decides whether they are lit or only ambient."""
    helpers.sun(rotation=(0.7, 0.3, 0.2))
    helpers.camera(location=(0.0, -12.0, 2.0), rotation=(1.45, 0.0, 0.0))
    bpy.ops.mesh.primitive_cube_add(size=0.6, location=(-2.0, 0.0, 0.0))
    cube = bpy.context.active_object
    if modifier == "SUBSURF":
        cube.modifiers.new("Subdivision", "SUBSURF").levels = 1
    else:
        wave = cube.modifiers.new("Wave", "WAVE")
        wave.height, wave.width = 0.05, 0.3
    helpers.select(cube)
    assert bpy.ops.codim.add_fur(count=40, length=0.1) == {"FINISHED"}
    fur = bpy.context.active_object
    assert fur.codim.live and [m.name for m in fur.modifiers] == ["Codim Follow Surface", "Codim Shading"]
    assert tuple(fur.matrix_world.translation) == (-2.0, 0.0, 0.0)
    helpers.assert_close(helpers.live_colours(fur), helpers.baked(mods, fur))


def _root_normals_drawn(mods, fur, body):
    """Unit world-space normals of the drawn surface at each strand's root (by its triangle)."""
    surface = body.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    normals = np.empty(len(surface.vertices) * 3, dtype=np.float32)
    surface.vertex_normals.foreach_get("vector", normals)
    read = mods.ndstore.read_attribute
    vertices = np.stack([read(fur.data, f"codim_root_v{j}", dtype=np.int64) for j in range(3)], axis=1)
    n = np.einsum("sk,skn->sn", read(fur.data, "codim_root_weights", 3), normals.reshape(-1, 3)[vertices])
    n = n @ np.array(body.matrix_world.to_3x3(), dtype=np.float64).T
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def test_a_bent_limbs_fur_darkens_where_the_limb_faces_away(mods):
    """Conditioning follows the deformed surface's normals: strands whose root faced the sun at
    rest and faces away once the limb is bent get only the ambient term."""
    body = _character("armature")
    bpy.context.scene.frame_set(1)
    with bpy.context.temp_override(active_object=body, object=body, selected_objects=[body]):
        bpy.ops.codim.add_fur(count=800, length=0.2, segments=2)
    fur = bpy.context.active_object
    fur.codim.live = True
    sun = next(o for o in bpy.data.objects if o.type == "LIGHT")
    toward = np.array(sun.matrix_world.to_3x3().col[2], dtype=np.float64)
    per = len(fur.data.points) // len(fur.data.curves)
    rest = helpers.live_colours(fur)[::per, :3].sum(axis=1)
    facing = _root_normals_drawn(mods, fur, body) @ toward
    bpy.context.scene.frame_set(12)
    bent = helpers.live_colours(fur)[::per, :3].sum(axis=1)
    away = (facing > 0.3) & (_root_normals_drawn(mods, fur, body) @ toward < -0.05)
    assert away.sum() >= 10
    ambient = 3 * fur.codim.k_ambient * np.mean(fur.codim.color)
    assert (bent[away] < rest[away] - 0.05).all()
    np.testing.assert_allclose(
        bent[away], np.sum(np.float32(fur.codim.k_ambient) * np.float32(fur.codim.color)), atol=2e-3
    )
    assert ambient > 0


def test_a_surface_that_deforms_without_a_uv_map_is_refused_before_anything_is_made(mods):
    body = _character("wave")
    body.data.uv_layers.remove(body.data.uv_layers[0])
    before = set(bpy.data.objects)
    with pytest.raises(ValueError, match="no UV map"):
        mods.fur.make_fur(body, count=50)
    assert set(bpy.data.objects) == before


_PLAY_WITHOUT_CODIM = r"""
import sys
import bpy
import numpy as np

bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
assert not hasattr(bpy.types.Object, "codim"), "Codim is installed in this Blender"
scene = bpy.context.scene
fur = bpy.data.objects[sys.argv[3]]
out = {}
for frame in (1, 6, 12):
    scene.frame_set(frame)
    data = fur.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    attribute = data.attributes["codim_shading"]
    values = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", values)
    out[f"frame{frame}"] = values.reshape(-1, 4)
scene.render.filepath = sys.argv[4]
bpy.ops.render.render(write_still=True)
np.savez(sys.argv[2], **out)
"""


def test_an_animated_characters_fur_plays_and_renders_without_codim_with_the_same_colours(
    mods, tmp_path, without_codim, blender_tool
):
    body = _character("armature")
    scene = bpy.context.scene
    scene.frame_set(1)
    with bpy.context.temp_override(active_object=body, object=body, selected_objects=[body]):
        bpy.ops.codim.add_fur(count=400, length=0.25, segments=3)
    fur = bpy.context.active_object
    fur.codim.density = 0.5
    fur.codim.live = True
    helpers.tiny_render(scene, tmp_path / "with.png")
    blend = tmp_path / "character.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    without_codim(
        _PLAY_WITHOUT_CODIM, blend, tmp_path / "out.npz", fur.name, tmp_path / "without.png", home=tmp_path / "home"
    )
    played = np.load(tmp_path / "out.npz")
    for frame in (1, 6, 12):
        scene.frame_set(frame)
        here = helpers.live_colours(fur)
        assert np.abs(played[f"frame{frame}"] - here).max() <= helpers.LEVEL
    assert np.abs(played["frame1"] - played["frame12"]).max() > 0.05
    scene.frame_set(12)
    bpy.ops.render.render(write_still=True)
    rendered = helpers.pixels(tmp_path / "with.png")
    assert rendered[..., :3].max() > 0.1
    assert np.abs(helpers.pixels(tmp_path / "without.png") - rendered).max() <= 2 * helpers.LEVEL
    # the command line (./codim render) lights the frame the same way
    done = blender_tool("-c", "codim", "render", blend.name, "--frames", "12", "--output", "cli_####.png", cwd=tmp_path)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert np.abs(helpers.pixels(tmp_path / "cli_0012.png") - rendered).max() <= 2 * helpers.LEVEL
