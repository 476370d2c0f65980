"""Export (operators/pipeline/export.py): the baked colours leave Blender through its own glTF and USD
exporters and are read back by independent tools, Khronos' glTF Validator (node,
tests/tools/validate_gltf.mjs) and Pixar's usd-core (a venv of its own, tests/tools/read_usd.py), both
installed by ./codim (``CODIM_NODE``, ``CODIM_USD_PYTHON``).

The checks take an object (:func:`check_gltf`, :func:`check_usd`) and compare the file with the
colours of its *evaluated* geometry, so the same checks serve a bake (the attribute on the data) and
live shading (the attribute stored by a modifier), exported with modifiers applied.

What each format can carry: glTF has no curves, so a hair curves object leaves a glTF file as an
empty node; USD has BasisCurves, and Blender 5.0 exports hair curves with their attributes
(Blender 4.2 exports their float attributes but none of their colour attributes).
"""

import importlib.util
import json
import os
import pathlib
import struct
import subprocess
import sys

import bpy
import helpers
import numpy as np
import pytest

SHADING = "codim_shading"
TOLERANCE = 1.0 / 255.0
TOOLS = pathlib.Path(__file__).resolve().parents[1] / "tools"
HAS_PXR = importlib.util.find_spec("pxr") is not None
"""USD's Python bindings in this Blender: Blender 4.2 and 5.0 bundle them, and so does the bpy 5.0
wheel (put on sys.path by tools/blender_wheel.py, as Blender does); the bpy 4.2 wheels have none,
and there the extension registers no USD hook and exports no displayColor."""
CURVES_COLOURS_IN_USD = bpy.app.version >= (4, 5, 0)
"""Blender 4.2's USD exporter writes no colour attributes of hair curves (4.5 does)."""


# ---------------------------------------------------------------------------------------------------
# scenes


def _added(add, live):
    """A Codim object made by the operator ``add`` (3-space) under a Sun, with live shading on or off."""
    helpers.sun((0.7, 0.6, 0.38), energy=0.8)
    assert add(dimension=3) == {"FINISHED"}
    obj = bpy.context.active_object
    obj.codim.live = live
    assert [m.name for m in obj.modifiers] == (["Codim Shading"] if live else [])
    helpers.select(obj)
    bpy.context.view_layer.update()
    return obj


def _baked(add):
    """... baked by ``codim.bake``, live shading off: the colours are the data's attribute."""
    obj = _added(add, live=False)
    assert bpy.ops.codim.bake() == {"FINISHED"}
    return obj


def baked_mesh():
    return _baked(bpy.ops.codim.add_torus)


def baked_curves():
    return _baked(bpy.ops.codim.add_torus_curve)


def live_mesh():
    """Live shading, never baked: the colours exist only on the evaluated geometry."""
    return _added(bpy.ops.codim.add_torus, live=True)


def live_curves():
    return _added(bpy.ops.codim.add_torus_curve, live=True)


def evaluated(obj):
    """(positions (N, 3), colours (N, 4)) of ``obj``'s evaluated geometry, float32."""
    data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    attribute = data.attributes.get(SHADING)
    assert attribute is not None, f"{obj.name}'s evaluated geometry has no {SHADING}"
    assert (attribute.data_type, attribute.domain) == ("FLOAT_COLOR", "POINT")
    colours = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", colours)
    positions = np.empty(len(data.attributes["position"].data) * 3, dtype=np.float32)
    data.attributes["position"].data.foreach_get("vector", positions)
    return positions.reshape(-1, 3), colours.reshape(-1, 4)


def _varied(colours):
    """The bake must be worth comparing: lit and shadowed points, most of them unsaturated."""
    rgb = colours[:, :3]
    assert np.ptp(rgb[:, 0]) > 0.3 and 0.5 < np.mean((rgb > 0.0) & (rgb < 1.0))


# ---------------------------------------------------------------------------------------------------
# glTF


def validate_gltf(path):
    """The Khronos glTF Validator's report (a dict) for ``path``."""
    node = os.environ.get("CODIM_NODE") or "node"
    script = TOOLS / "validate_gltf.mjs"
    assert (TOOLS / "node_modules" / "gltf-validator").is_dir(), (
        "the glTF validator is not installed: run the tests through ./codim test (it installs it)"
    )
    done = subprocess.run([node, str(script), str(path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"{script} failed:\n{done.stdout}{done.stderr}"
    return json.loads(done.stdout)


def read_gltf(path):
    """(document, buffers) of a .glb or a .gltf with external buffers."""
    path = pathlib.Path(path)
    data = path.read_bytes()
    if data[:4] != b"glTF":
        document = json.loads(data)
        return document, [(path.parent / b["uri"]).read_bytes() for b in document.get("buffers", [])]
    _, _, length = struct.unpack_from("<4sII", data, 0)
    chunks, offset = {}, 12
    while offset < length:
        size, kind = struct.unpack_from("<II", data, offset)
        chunks[kind] = data[offset + 8 : offset + 8 + size]
        offset += 8 + size
    return json.loads(chunks[0x4E4F534A]), [chunks.get(0x004E4942, b"")]


def accessor(document, buffers, index):
    """(accessor dict, values (count, width)) of accessor ``index``, in its stored component type."""
    acc = document["accessors"][index]
    view = document["bufferViews"][acc["bufferView"]]
    dtype = np.dtype(
        {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}[
            acc["componentType"]
        ]
    )
    width = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[acc["type"]]
    item = dtype.itemsize * width
    stride = view.get("byteStride", item)
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    raw = np.frombuffer(buffers[view["buffer"]], np.uint8, count=stride * (acc["count"] - 1) + item, offset=start)
    rows = np.lib.stride_tricks.as_strided(raw, (acc["count"], item), (stride, 1))
    return acc, np.ascontiguousarray(rows).view(dtype).reshape(acc["count"], width)


def export_gltf(obj, path, apply_modifiers=False):
    helpers.select(obj)
    fmt = "GLB" if pathlib.Path(path).suffix == ".glb" else "GLTF_SEPARATE"
    done = bpy.ops.export_scene.gltf(
        filepath=str(path),
        export_format=fmt,
        use_selection=True,
        export_vertex_color="ACTIVE",
        export_apply=apply_modifiers,
        export_yup=False,
    )  # positions as in Blender, to match points
    assert done == {"FINISHED"}
    return path


def check_gltf(obj, path, apply_modifiers=False):
    """Export ``obj`` to glTF and check: the Khronos validator finds no error, the one primitive has
    COLOR_0, and COLOR_0 of every exported vertex is the baked colour of the Blender point at the same
    position, quantised as Blender's exporter does it (no colour-space conversion: Blender's float
    colours and glTF's COLOR_0 are both linear): normalised unsigned short round(clamp(c) * 65535).
    Returns the COLOR_0 values, as floats."""
    export_gltf(obj, path, apply_modifiers)
    report = validate_gltf(path)
    assert report["issues"]["numErrors"] == 0, json.dumps(report["issues"], indent=1)
    document, buffers = read_gltf(path)
    primitives = [p for mesh in document.get("meshes", []) for p in mesh["primitives"]]
    assert len(primitives) == 1
    attributes = primitives[0]["attributes"]
    assert "COLOR_0" in attributes, attributes

    points, colours = evaluated(obj)
    _, positions = accessor(document, buffers, attributes["POSITION"])
    acc, stored = accessor(document, buffers, attributes["COLOR_0"])
    assert (acc["componentType"], acc.get("normalized"), acc["type"]) == (5123, True, "VEC4")
    # each exported vertex is a Blender point (split where UVs or normals differ): match by position
    index = {row.tobytes(): i for i, row in enumerate(points)}
    assert len(index) == len(points), "the test needs distinct point positions"
    source = np.array([index.get(row.tobytes(), -1) for row in positions.astype(np.float32)])
    assert (source >= 0).all() and np.array_equal(np.unique(source), np.arange(len(points)))
    # Blender's arithmetic, in float32: uint16(clip(c, 0, 1) * 65535 + 0.5) (4.2 omits the clip;
    # a bake is within [0, 1] anyway)
    expected = (np.clip(colours[source], 0.0, 1.0) * np.float32(65535) + np.float32(0.5)).astype(np.uint16)
    assert np.abs(stored.astype(np.int64) - expected).max() == 0, np.abs(stored.astype(np.int64) - expected).max()
    values = stored / 65535.0
    assert np.abs(values - colours[source]).max() <= TOLERANCE
    return values


# ---------------------------------------------------------------------------------------------------
# USD


def read_usd(path, *primvars):
    """What tests/tools/read_usd.py (usd-core, in its own venv) reads from ``path``: a dict."""
    python = os.environ.get("CODIM_USD_PYTHON") or str(pathlib.Path(sys.prefix) / "usd" / "bin" / "python")
    assert pathlib.Path(python).exists(), (
        f"usd-core's Python {python} is missing: run the tests through ./codim test (it installs it)"
    )
    done = subprocess.run(
        [python, str(TOOLS / "read_usd.py"), str(path), *primvars], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads(done.stdout)


def export_usd(obj, path):
    helpers.select(obj)
    # Blender's USD exporter always writes evaluated geometry (modifiers applied, Render settings)
    assert bpy.ops.wm.usd_export(
        filepath=str(path),
        selected_objects_only=True,
        export_mesh_colors=True,
        export_curves=True,
        export_materials=True,
    ) == {"FINISHED"}
    return path


def check_usd(obj, path, prim_type="Mesh"):
    """Export ``obj`` to USD, read it back with usd-core and check: USD's validators find no error;
    one ``prim_type`` prim with one point per Blender point; ``primvars:codim_shading`` with vertex
    interpolation holding the colours of the evaluated geometry (color4f from Blender 5.0, color3f
    in 4.2); and, where Blender has pxr (so the extension's USD hook runs), ``primvars:displayColor``
    (color3f, vertex) holding the same colours and a display material whose UsdPreviewSurface emits
    displayColor over black. Without pxr the export still works and authors no displayColor.
    Returns what usd-core read."""
    export_usd(obj, path)
    stage = read_usd(path, SHADING, "displayColor")
    assert stage["validation_errors"] == []
    prims = [p for p in stage["prims"].values() if p["type"] == prim_type]
    assert len(prims) == 1, stage["prims"].keys()
    prim = prims[0]
    _, colours = evaluated(obj)
    assert prim["points"] == len(colours)

    shading = prim["primvars"].get(SHADING)
    assert shading is not None, f"no primvars:{SHADING}: {sorted(prim['primvars'])}"
    assert (shading["interpolation"], shading["element_size"]) == ("vertex", 1)
    values = np.asarray(shading["values"], dtype=np.float32)
    width = 4 if bpy.app.version >= (4, 5, 0) else 3  # 4.2 writes RGB, 4.5 and newer RGBA
    assert shading["type"] == f"color{width}f[]" and values.shape == (len(colours), width)
    assert np.abs(values - colours[:, :width]).max() <= TOLERANCE

    display = prim["primvars"].get("displayColor")
    if not HAS_PXR:
        assert display is None
        return stage
    assert display is not None, "no primvars:displayColor (the extension's USD hook did not run)"
    assert (display["type"], display["interpolation"]) == ("color3f[]", "vertex")
    rgb = np.asarray(display["values"], dtype=np.float32)
    assert rgb.shape == (len(colours), 3) and np.abs(rgb - colours[:, :3]).max() <= TOLERANCE

    material = stage["materials"][prim["material"]]
    assert material["surface"], f"the display material {prim['material']} has no surface shader"
    shaders = material["shaders"]
    surface = shaders[material["surface"]]
    assert surface["id"] == "UsdPreviewSurface"
    assert surface["inputs"]["diffuseColor"] == [0.0, 0.0, 0.0]
    reader, output = surface["connections"]["emissiveColor"]
    assert output == "result" and shaders[reader]["id"] == "UsdPrimvarReader_float3"
    assert shaders[reader]["inputs"]["varname"] == "displayColor"
    return stage


# ---------------------------------------------------------------------------------------------------
# tests


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_gltf_carries_the_bake_as_color_0(tmp_path, suffix):
    obj = baked_mesh()
    _varied(evaluated(obj)[1])
    check_gltf(obj, tmp_path / f"torus{suffix}")


def test_gltf_leaves_hair_curves_out(tmp_path):
    """glTF has no curves: the hair curves object becomes an empty node, a valid file with no mesh."""
    obj = baked_curves()
    path = export_gltf(obj, tmp_path / "curve.glb")
    report = validate_gltf(path)
    assert report["issues"]["numErrors"] == 0
    document, _ = read_gltf(path)
    assert not document.get("meshes") and [n["name"] for n in document["nodes"]] == [obj.name]


@pytest.mark.parametrize("suffix", [".usdc", ".usda"])
def test_usd_carries_the_bake_as_primvars(tmp_path, suffix):
    obj = baked_mesh()
    _varied(evaluated(obj)[1])
    check_usd(obj, tmp_path / f"torus{suffix}")


def test_usd_carries_hair_curves_as_basis_curves(tmp_path):
    if not CURVES_COLOURS_IN_USD:
        pytest.skip("Blender 4.2's USD exporter writes no colour attributes of hair curves")
    obj = baked_curves()
    check_usd(obj, tmp_path / "curve.usdc", prim_type="BasisCurves")


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_gltf_carries_live_shading_with_modifiers_applied(tmp_path, suffix):
    obj = live_mesh()
    _varied(evaluated(obj)[1])
    check_gltf(obj, tmp_path / f"live{suffix}", apply_modifiers=True)


def test_usd_carries_live_shading(tmp_path):
    obj = live_mesh()
    _varied(evaluated(obj)[1])
    check_usd(obj, tmp_path / "live.usdc")


def test_usd_carries_live_hair_curves(tmp_path):
    if not CURVES_COLOURS_IN_USD:
        pytest.skip("Blender 4.2's USD exporter writes no colour attributes of hair curves")
    check_usd(live_curves(), tmp_path / "live_curve.usdc", prim_type="BasisCurves")


def test_usd_hook_is_registered_exactly_when_blender_has_pxr(mods):
    # a hook registered without pxr would make every USD export abort the process
    if bpy.app.version >= (5, 0, 0):
        assert HAS_PXR, "the bpy 5.0 wheel bundles pxr: tools/blender_wheel.py should have put it on sys.path"
    assert mods.export.usd_python_available() == HAS_PXR
    assert mods.export.CodimUSDHook.is_registered == HAS_PXR


@pytest.mark.skipif(not HAS_PXR, reason="this Blender has no USD Python bindings (pxr)")
def test_display_color_from_every_shading_primvar(mods):
    """The hook's stage edit on its own, on what Blender 4.2 writes (color3f), what 5.0 writes
    (color4f), an indexed primvar and an animated one; prims without the primvar are left alone."""
    from pxr import Sdf, Usd, UsdGeom, Vt

    stage = Usd.Stage.CreateInMemory()
    rgb = np.float32([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6], [0.7, 0.8, 0.9]])

    def mesh(name, type_name, values, interpolation="vertex", indices=None, time=None):
        prim = UsdGeom.Mesh.Define(stage, f"/{name}")
        primvar = UsdGeom.PrimvarsAPI(prim).CreatePrimvar(SHADING, type_name, interpolation)
        array = (Vt.Vec3fArray if type_name == Sdf.ValueTypeNames.Color3fArray else Vt.Vec4fArray).FromNumpy(values)
        primvar.Set(array, Usd.TimeCode.Default() if time is None else time)
        if indices is not None:
            primvar.SetIndices(Vt.IntArray(indices))
        return prim

    mesh("v42", Sdf.ValueTypeNames.Color3fArray, rgb)
    mesh("v50", Sdf.ValueTypeNames.Color4fArray, np.c_[rgb, np.ones(3, np.float32)], "faceVarying")
    mesh("indexed", Sdf.ValueTypeNames.Color3fArray, rgb[:2], indices=[1, 0, 1])
    animated = mesh("animated", Sdf.ValueTypeNames.Color3fArray, rgb, time=1.0)
    UsdGeom.PrimvarsAPI(animated).GetPrimvar(SHADING).Set(Vt.Vec3fArray.FromNumpy(rgb[::-1].copy()), 2.0)
    plain = UsdGeom.Mesh.Define(stage, "/plain")

    changed = mods.export.author_display_color(stage)
    assert sorted(str(p) for p in changed) == ["/animated", "/indexed", "/v42", "/v50"]
    assert not plain.GetDisplayColorPrimvar().HasValue()

    def display(name, time=None):
        primvar = UsdGeom.Gprim(stage.GetPrimAtPath(f"/{name}")).GetDisplayColorPrimvar()
        assert primvar.GetTypeName() == Sdf.ValueTypeNames.Color3fArray
        return primvar, np.asarray(primvar.ComputeFlattened(Usd.TimeCode.Default() if time is None else time))

    for name in ("v42", "v50"):
        assert np.array_equal(display(name)[1], rgb)
    assert display("v50")[0].GetInterpolation() == "faceVarying"
    assert np.array_equal(display("indexed")[1], rgb[[1, 0, 1]])
    assert display("animated")[0].GetAttr().GetTimeSamples() == [1.0, 2.0]
    assert np.array_equal(display("animated", 1.0)[1], rgb)
    assert np.array_equal(display("animated", 2.0)[1], rgb[::-1])
