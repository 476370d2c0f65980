"""The node backend against the numpy backend: ``equations.shade`` emitted by ``node_builder`` and
evaluated by Blender's Geometry Nodes on random per-point inputs equals the same description
evaluated by the numpy builder, at float32 precision, for every lamp type, surfaces and fibres,
both views, each flag (as sockets, so every Switch is in the tree, not folded away), and the
similarity test. Not a chosen scene: inputs drawn by hypothesis."""

import importlib
import math

import bpy
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

TOL = 2e-5  # float32 evaluation of values in [0, 1]


def _points(count):
    mesh = bpy.data.meshes.new("points")
    mesh.vertices.add(count)
    obj = bpy.data.objects.new("points", mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _write(mesh, name, values):
    kind = "FLOAT_VECTOR" if values.shape[1] == 3 else "FLOAT"
    attribute = mesh.attributes.new(name, kind, "POINT")
    attribute.data.foreach_set("vector" if kind == "FLOAT_VECTOR" else "value", values.astype(np.float32).ravel())


def _constant(b, value):
    """``value`` as the output of an input node: a socket, so the builder cannot fold it."""
    if isinstance(value, (bool, np.bool_)):
        return b.node("FunctionNodeInputBool", boolean=bool(value)).outputs[0]
    if isinstance(value, int):
        return b.node("FunctionNodeInputInt", integer=value).outputs[0]
    if isinstance(value, np.ndarray) and value.shape == (4, 4):
        node = b.node("FunctionNodeCombineMatrix")
        for i, c in enumerate(value.T.ravel()):  # column by column
            node.inputs[i].default_value = float(c)
        return node.outputs[0]
    if isinstance(value, tuple):
        node = b.node("FunctionNodeInputVector")
        node.vector = value
        return node.outputs[0]
    node = b.node("ShaderNodeValue")
    node.outputs[0].default_value = float(value)
    return node.outputs[0]


def _evaluate(mods, arrays, function):
    """``function(b, **inputs)`` (a vector socket) evaluated by Geometry Nodes on the points whose
    per-point ``arrays`` (name -> (N, 3) or (N, 1)) are its inputs."""
    count = len(next(iter(arrays.values())))
    obj = _points(count)
    for name, values in arrays.items():
        _write(obj.data, f"in_{name}", values)
    tree = bpy.data.node_groups.new("test", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    b = mods.node_builder.NodeBuilder(tree, {})
    group_in, group_out = b.node("NodeGroupInput"), b.node("NodeGroupOutput")
    inputs = {}
    for name, values in arrays.items():
        kind = "FLOAT_VECTOR" if values.shape[1] == 3 else "FLOAT"
        inputs[name] = b.node("GeometryNodeInputNamedAttribute", [("Name", f"in_{name}")], data_type=kind).outputs[0]
    result = function(b, **inputs)
    store = b.node("GeometryNodeStoreNamedAttribute", data_type="FLOAT_VECTOR", domain="POINT")
    b.set(store.inputs[0], group_in.outputs[0])
    b.set(store.inputs["Name"], "out")
    b.set(b.input(store, "Value"), result)
    b.set(group_out.inputs[0], store.outputs[0])
    obj.modifiers.new("test", "NODES").node_group = tree
    bpy.context.view_layer.update()
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    out = np.empty(count * 3, np.float32)
    evaluated.attributes["out"].data.foreach_get("vector", out)
    return out.reshape(-1, 3)


@st.composite
def lamp_specs(draw):
    kind = draw(st.sampled_from(["POINT", "SUN", "SPOT", "AREA"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    matrix = np.eye(4)
    matrix[:3, :3] = q * draw(st.sampled_from([1.0, 2.5]))
    matrix[:3, 3] = rng.uniform(-4, 4, 3)
    return dict(
        kind=kind,
        colour=tuple(float(c) for c in rng.uniform(0, 1, 3)),
        power=float(draw(st.sampled_from([1.0, 3.0, 400.0]))),
        matrix=matrix,
        spot_size=float(draw(st.floats(0.2, 3.0))),
        spot_blend=float(draw(st.floats(0.0, 1.0))),
    )


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.lists(lamp_specs(), min_size=1, max_size=3),
    st.booleans(),
    st.booleans(),
    st.booleans(),
    st.booleans(),
    st.sampled_from([1.0, 2.0, 4.7635]),
    st.sampled_from([0.0, 0.4]),
    st.sampled_from([0.0, 0.3]),
    st.integers(0, 2**31),
)
def test_the_node_tree_equals_the_numpy_description(
    mods, engine, lamps, fibre, roots, shadow, ortho, p, k_s, rho, seed
):
    bpy.ops.wm.read_homefile(use_empty=True)
    equations = engine.equations
    B = engine.numpy_builder.NumpyBuilder()
    rng = np.random.default_rng(seed)
    N = 257
    unit = lambda x: x / np.linalg.norm(x, axis=1, keepdims=True)  # noqa: E731
    P = rng.normal(size=(N, 3))
    arrays = {"P": P, "f": unit(rng.normal(size=(N, 3))), "n": unit(rng.normal(size=(N, 3)))}
    arrays["h"] = np.abs(rng.normal(size=(N, 1))) * 0.3
    eye = np.array([4.0, -6.0, 5.0])
    arrays["v"] = np.broadcast_to(np.array([0.36, 0.48, 0.8]), P.shape).copy() if ortho else unit(eye - P)
    arrays = {k: v.astype(np.float32).astype(np.float64) for k, v in arrays.items()}  # the values Blender holds
    centre = tuple(float(c) for c in P.mean(axis=0))
    material = dict(C=(1.0, 0.25, 0.3), k_a=0.1, k_d=0.8, k_s=k_s, e=12.0, C_s=(1.0, 0.9, 0.8), p=p)

    def lamp_list(constants):
        """The lamps as functions of the builder of the group they light in (``constants(b)``
        makes values there)."""

        def lamp(b, s):
            make = constants(b)
            return equations.Lamp(
                make(equations.LAMP_TYPES[s["kind"]]),
                s["colour"],
                make(s["power"]),
                make(s["matrix"]),
                spot_size=make(s["spot_size"]),
                spot_blend=make(s["spot_blend"]),
            )

        return [lambda b, s=s: lamp(b, s) for s in lamps]

    def shade(b, constants, **i):
        make = constants(b)
        m = {k: make(v) for k, v in material.items()}
        m["Root Normals"] = make(bool(fibre and roots))
        return equations.shade(
            b, P=i["P"], f=i["f"], fibre=make(bool(fibre)), v=i["v"], n=i["n"], h=i["h"], rho=make(rho),
            lamps=lamp_list(constants), material=m, to_space=None, centre=centre, self_shadowing=make(bool(shadow)),
        )  # fmt: skip

    got = _evaluate(mods, arrays, lambda b, **i: shade(b, lambda b: lambda v: _constant(b, v), **i))
    expected = shade(B, lambda b: lambda v: v, **arrays)
    assert np.isfinite(got).all()
    assert np.abs(got - expected).max() <= TOL


@pytest.mark.parametrize("shear", [False, True])
def test_the_similarity_nodes_equal_the_numpy_test(mods, engine, shear):
    equations = engine.equations
    B = engine.numpy_builder.NumpyBuilder()
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    linear = 2.0 * q @ (np.array([[1, 0.05, 0], [0, 1, 0], [0, 0, 1]]) if shear else np.eye(3))
    columns = [tuple(float(c) for c in col) for col in linear.T]

    def function(b, **i):
        similar, s = equations.similarity(b, *[_constant(b, c) for c in columns])
        return b.vscale(i["P"], b.select(similar, s, 0.0))

    got = _evaluate(mods, {"P": np.ones((4, 3))}, function)
    similar, s = equations.similarity(B, *linear.T)
    assert bool(similar) == (not shear)
    assert np.allclose(got, (float(np.reshape(s, -1)[0]) if not shear else 0.0), atol=1e-5)
    assert not math.isnan(got.sum())


def test_the_node_backend_implements_the_builder_interface(mods, engine):
    """The node builder has every operation of ``codim_addon.builder.Builder`` with its parameters
    (the numpy backend is held to the same in tests/core/test_builder.py)."""
    builder = importlib.import_module(f"{engine.__name__}.builder")
    assert builder.mismatches(mods.node_builder.NodeBuilder) == []


def test_the_side_a_normal_is_turned_to_is_the_bakes(mods, engine):
    """``equations.to_side`` (how the View group turns a surface lit in n-space outward, eq. 6a), as
    nodes and as numpy, is the bake's ``gather.outward``: each normal turned to the side of
    Blender's vertex normal, on normals drawn every way."""
    bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8)
    obj = bpy.context.active_object
    reference = np.empty(len(obj.data.vertices) * 3)
    obj.data.vertex_normals.foreach_get("vector", reference)
    reference = reference.reshape(-1, 3)
    normal = np.random.default_rng(5).normal(size=reference.shape).astype(np.float32).astype(np.float64)
    bake = mods.gather.outward(obj, normal[:, None, :], "AMBIENT", bpy.context.evaluated_depsgraph_get())
    side = engine.equations.to_side
    np.testing.assert_array_equal(side(engine.numpy_builder.NumpyBuilder(), normal, reference), bake)
    got = _evaluate(mods, {"n": normal, "m": reference}, lambda b, **i: side(b, i["n"], i["m"]))
    assert np.abs(got - bake).max() <= 1e-6
    agree = np.einsum("ij,ij->i", normal, reference)
    assert (agree < 0).any() and (agree > 0).any()
