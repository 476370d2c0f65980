"""The Add operators (Shift+A > Codim) build the right Blender objects: right type and counts,
closed topology, UVs, k and n, stored n-D coordinates and exact derivatives, at the 3D cursor,
selected and active; bad formulas are refused and create nothing."""

import math
from fractions import Fraction

import bpy
import numpy as np
import pytest


def mesh_arrays(mesh):
    edges = np.empty(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("edge_index", edges)
    totals = np.empty(len(mesh.polygons), dtype=np.int32)
    mesh.polygons.foreach_get("loop_total", totals)
    return edges, totals


def positions(obj, mods):
    return mods.ndstore.read_positions(obj.data).astype(np.float64)


def assert_closed_quads(mesh, faces):
    edges, totals = mesh_arrays(mesh)
    assert len(totals) == faces and np.all(totals == 4)
    uses = np.bincount(edges, minlength=len(mesh.edges))
    assert len(mesh.edges) == 2 * faces and np.all(uses == 2), "every edge must have exactly two faces"


@pytest.mark.parametrize("dimension", [4, 3])
def test_add_torus_builds_a_closed_quad_mesh_with_nd_data(mods, dimension):
    scene = bpy.context.scene
    scene.cursor.location = (1.0, -2.0, 0.5)
    assert bpy.ops.codim.add_torus(dimension=dimension, resolution_u=12, resolution_v=10) == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj.type == "MESH" and obj.select_get()
    assert tuple(obj.location) == pytest.approx((1.0, -2.0, 0.5))
    assert obj.codim.kind == "SURFACE"
    assert (obj.codim.ambient_dimension, obj.codim.manifold_dimension) == (dimension, 2)
    mesh = obj.data
    assert len(mesh.vertices) == 12 * 10
    assert_closed_quads(mesh, 12 * 10)
    uv = mesh.uv_layers.get("UVMap")
    assert uv is not None and len(uv.data) == len(mesh.loops)
    values = np.empty(2 * len(mesh.loops), dtype=np.float32)
    uv.data.foreach_get("uv", values)
    assert values.min() >= 0.0 and values.max() <= 1.0 and values.max() > 0.9

    ndstore = mods.ndstore
    assert ndstore.has_nd(mesh, dimension) and not ndstore.edited(mesh)
    points, derivs = ndstore.read_nd(mesh, dimension, 2)
    assert points.shape == (120, dimension) and derivs.shape == (120, 2, dimension)
    if dimension == 4:  # on the Clifford torus, and drawn as its projection
        assert np.allclose(points[:, 0] ** 2 + points[:, 1] ** 2, 1.0, atol=1e-5)
        assert np.allclose(points[:, 2] ** 2 + points[:, 3] ** 2, 1.0, atol=1e-5)
        expected, _ = mods.view_projection.project_object(obj)
        assert np.allclose(positions(obj, mods), expected, atol=1e-5)
        assert not np.allclose(positions(obj, mods), points[:, :3], atol=1e-2)
    else:  # an ordinary torus: the positions are the points themselves
        assert np.allclose(positions(obj, mods), points, atol=1e-5)
        ring = np.hypot(points[:, 0], points[:, 1])
        assert np.allclose((ring - 1.5) ** 2 + points[:, 2] ** 2, 0.75**2, atol=1e-5)


def test_analytic_derivatives_agree_with_finite_differences(mods):
    nu, nv = 96, 80
    bpy.ops.codim.add_torus(dimension=4, radius_1=1.3, radius_2=0.6, resolution_u=nu, resolution_v=nv)
    obj = bpy.context.active_object
    points, derivs = mods.ndstore.read_nd(obj.data, 4, 2)
    grid = points.reshape(nu, nv, 4)
    du = (np.roll(grid, -1, axis=0) - np.roll(grid, 1, axis=0)) / (2 * 2 * math.pi / nu)
    dv = (np.roll(grid, -1, axis=1) - np.roll(grid, 1, axis=1)) / (2 * 2 * math.pi / nv)
    d = derivs.reshape(nu, nv, 2, 4)
    assert np.abs(d[..., 0, :] - du).max() < 2e-3 * 1.3
    assert np.abs(d[..., 1, :] - dv).max() < 2e-3 * 0.6 * 2


def test_add_torus_curve_accepts_a_float_winding_and_draws_closed(mods):
    assert bpy.ops.codim.add_torus_curve(dimension=4, winding=2.0, radius=0.02) == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj.type == "CURVES" and obj.select_get()
    assert obj.codim.kind == "CURVE"
    assert (obj.codim.ambient_dimension, obj.codim.manifold_dimension) == (4, 1)
    curves = obj.data
    assert len(curves.curves) == 1
    pos = positions(obj, mods)
    assert np.allclose(pos[0], pos[-1]), "a closed strand repeats its first point"
    assert np.linalg.norm(pos[1] - pos[0]) > 1e-3
    radius = mods.ndstore.read_attribute(curves, "radius")
    assert radius is not None and np.allclose(radius, 0.02)
    points, derivs = mods.ndstore.read_nd(curves, 4, 1)
    assert points.shape == (len(pos), 4) and derivs.shape == (len(pos), 1, 4)
    # w = 2 u on the Clifford torus: angle of (x3, x4) is twice the angle of (x1, x2)
    u = np.arctan2(points[:, 1], points[:, 0])
    w = np.arctan2(points[:, 3], points[:, 2])
    assert np.allclose(np.angle(np.exp(1j * (w - 2 * u))), 0.0, atol=1e-5)
    expected, _ = mods.view_projection.project_object(obj)
    assert np.allclose(pos, expected, atol=1e-5)


def test_add_torus_curve_with_integer_winding_closes_after_b_turns(mods):
    bpy.ops.codim.add_torus_curve(dimension=3, winding_a=3, winding_b=2, samples=300)
    obj = bpy.context.active_object
    assert obj.codim.ambient_dimension == 3
    points, derivs = mods.ndstore.read_nd(obj.data, 3, 1)
    assert len(points) == 301 and np.allclose(points[0], points[-1])
    ring = np.hypot(points[:, 0], points[:, 1])
    assert np.allclose((ring - 1.5) ** 2 + points[:, 2] ** 2, 0.75**2, atol=1e-5)
    # u runs over two turns: the curve's azimuth winds 2 times around the z axis
    azimuth = np.unwrap(np.arctan2(points[:, 1], points[:, 0]))
    assert abs(azimuth[-1] - azimuth[0]) == pytest.approx(2 * 2 * math.pi, rel=1e-3)
    assert np.allclose(positions(obj, mods), points, atol=1e-5)
    assert "3/2" in obj.name and Fraction(1.5).limit_denominator(64) == Fraction(3, 2)


def test_new_curves_object_is_a_plain_helper(mods):
    objects = mods.objects
    pts = np.random.default_rng(1).normal(size=(7, 3))
    nd = np.random.default_rng(2).normal(size=(7, 5))
    obj = objects.new_curves_object("H", pts, [3, 4], 0.05, None, nd_points=nd, cyclic=[False, True])
    assert obj.type == "CURVES" and obj.codim.kind == "CURVE" and obj.codim.ambient_dimension == 5
    assert obj.name in bpy.context.collection.objects
    assert list(objects.curve_counts(obj.data)) == [3, 5]
    assert list(objects.curve_cyclic(obj.data)) == [False, True]
    drawn = positions(obj, mods)
    assert np.allclose(drawn[[0, 1, 2, 3, 4, 5, 6, 7]], pts[[0, 1, 2, 3, 4, 5, 6, 3]], atol=1e-6)
    stored, _ = mods.ndstore.read_nd(obj.data, 5)
    assert np.allclose(stored[-1], nd[3]) and np.allclose(stored[:7], nd, atol=1e-6)


def test_add_satin_sphere_with_fibres_on_the_sphere(mods):
    done = bpy.ops.codim.add_satin_sphere(resolution_u=16, resolution_v=8, meridians=20, fibre_samples=9)
    assert done == {"FINISHED"}
    sphere = bpy.context.active_object
    assert sphere.type == "MESH" and sphere.codim.kind == "SURFACE"
    assert (sphere.codim.ambient_dimension, sphere.codim.manifold_dimension) == (3, 2)
    assert len(sphere.data.vertices) == 16 * 7 + 2
    edges, totals = mesh_arrays(sphere.data)
    assert np.all(np.bincount(edges) == 2)
    fibres = [o for o in bpy.context.scene.objects if o is not sphere]
    assert len(fibres) == 1
    fibre = fibres[0]
    assert fibre.type == "CURVES" and fibre.select_get()
    assert fibre.codim.kind == "FUR" and fibre.codim.surface == sphere and fibre.parent == sphere
    assert (fibre.codim.ambient_dimension, fibre.codim.manifold_dimension) == (3, 1)
    assert list(mods.objects.curve_counts(fibre.data)) == [9] * 20
    ndstore = mods.ndstore
    normals = ndstore.read_attribute(fibre.data, ndstore.ROOT_NORMAL, 3)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)
    radius = np.linalg.norm(positions(fibre, mods), axis=1)
    assert np.all(radius >= 1.0) and np.all(radius < 1.01)
    points, derivs = ndstore.read_nd(fibre.data, 3, 1)
    assert derivs is not None and np.allclose(np.einsum("pn,pn->p", derivs[:, 0], normals), 0, atol=1e-5)


def test_add_satin_sphere_without_fibres(mods):
    bpy.ops.codim.add_satin_sphere(fibres=False, resolution_u=8, resolution_v=6)
    assert [o.type for o in bpy.context.scene.objects] == ["MESH"]


def test_add_bumpy_torus(mods):
    bpy.ops.codim.add_bumpy_torus(resolution_u=32, resolution_v=16)
    obj = bpy.context.active_object
    assert obj.codim.kind == "SURFACE" and obj.codim.ambient_dimension == 3
    assert len(obj.data.vertices) == 32 * 16
    assert_closed_quads(obj.data, 32 * 16)
    points, _ = mods.ndstore.read_nd(obj.data, 3)
    ring = np.hypot(points[:, 0], points[:, 1])
    tube = np.hypot(ring - 1.5, points[:, 2])
    assert tube.min() < 0.75 * 0.95 and tube.max() > 0.75 * 1.05, "the bumps are there"


def test_add_parametric_surface_and_curve(mods):
    assert bpy.ops.codim.add_parametric(resolution_u=10, resolution_v=8) == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj.type == "MESH" and (obj.codim.ambient_dimension, obj.codim.manifold_dimension) == (4, 2)
    assert_closed_quads(obj.data, 80)
    assert bpy.ops.codim.add_parametric(
        dimension=5,
        manifold_dimension=1,
        x1="cos(u)",
        x2="sin(u)",
        x3="cos(2*u)",
        x4="sin(2*u)",
        x5="0.3*cos(3*u)",
        resolution_u=50,
        closed_u=True,
    ) == {"FINISHED"}
    curve = bpy.context.active_object
    assert curve.type == "CURVES" and (curve.codim.ambient_dimension, curve.codim.manifold_dimension) == (5, 1)
    points, derivs = mods.ndstore.read_nd(curve.data, 5, 1)
    assert len(points) == 51 and np.allclose(points[:, 4], 0.3 * np.cos(3 * np.r_[np.arange(50) * 2 * np.pi / 50, 0]))
    assert np.allclose(derivs[:, 0, 4], -0.9 * np.sin(3 * np.r_[np.arange(50) * 2 * np.pi / 50, 0]), atol=1e-6)


@pytest.mark.parametrize("formula", ["__import__('os').system('true')", "u.__class__", "cos(u", "open('x')"])
def test_add_parametric_refuses_unsafe_or_broken_formulas_and_creates_nothing(formula):
    meshes = len(bpy.data.meshes)
    with pytest.raises(RuntimeError, match="formula"):
        bpy.ops.codim.add_parametric(x2=formula)
    assert len(bpy.data.objects) == 0 and len(bpy.data.meshes) == meshes


def test_add_parametric_refuses_a_surface_that_does_not_close():
    with pytest.raises(RuntimeError, match="closed"):
        bpy.ops.codim.add_parametric(x1="u", closed_u=True)
    assert len(bpy.data.objects) == 0


def test_the_add_operators_are_in_the_add_menu(codim, mods):
    # (undo: tests/blender/test_undo.py)
    add = mods.add
    operators = [cls for cls in add.classes if issubclass(cls, bpy.types.Operator)]
    assert {cls.bl_idname for cls in operators} >= {
        "codim.add_torus",
        "codim.add_torus_curve",
        "codim.add_satin_sphere",
        "codim.add_bumpy_torus",
        "codim.add_parametric",
    }
    draw_funcs = getattr(bpy.types.VIEW3D_MT_add.draw, "_draw_funcs", [])
    assert add.menu_func in draw_funcs
    assert hasattr(bpy.types, "VIEW3D_MT_codim_add")
