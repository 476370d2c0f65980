# SPDX-License-Identifier: GPL-3.0-or-later
"""Export: the baked colours leave Blender through Blender's own glTF and USD exporters; this module
adds what USD needs to show them.

glTF needs nothing here. The bake makes ``codim_shading`` the active and render colour attribute of
a mesh, so Blender's glTF exporter with Vertex Color "Active" (``export_vertex_color='ACTIVE'``,
4.2 and 5.0) writes it as COLOR_0: linear, as glTF wants, with no colour-space conversion (Blender's
float colours are linear already), as normalised unsigned shorts round(clamp(c, 0, 1) * 65535).
glTF has no curves: hair curves objects are left out of a glTF file.

USD: Blender writes every colour attribute as a primvar, so the bake becomes ``primvars:codim_shading``
(vertex interpolation; color4f from 5.0, color3f in 4.2, on meshes, and from 5.0 on hair curves too,
which leave as BasisCurves), but it writes no ``primvars:displayColor``, the colour that USD tools
show when they have no other, and it exports the "Codim Shading" material without a shader (an
Emission of an Attribute node has no UsdPreviewSurface counterpart). The USD hook :class:`CodimUSDHook`
fills in both: ``on_export`` authors displayColor from codim_shading on every prim that has it (same
interpolation, every time sample), ``on_material_export`` gives the display material a
UsdPreviewSurface whose emissive colour reads displayColor over a black, non-reflective base, the USD
twin of the Emission material.

The hook uses USD's Python bindings (``pxr``) that Blender bundles; the extension depends on nothing
else. It is registered only when ``pxr`` can be imported: Blender hands a registered hook its export
context through ``pxr`` and aborts the whole process when it cannot. Blender 4.2 and 5.0 bundle
``pxr``; the bpy 4.2 wheels have none, and the bpy 5.0 wheel ships it off ``sys.path`` (in its
bundled Python's site-packages, which ``tools/blender_wheel.py`` adds as Blender does).
"""

import importlib.util

import bpy
import numpy as np

from ..data import ndstore

DISPLAY_COLOR = "displayColor"
"""The standard USD primvar authored from ``ndstore.SHADING``."""
READER_NAME = "codim_display_color"
SURFACE_NAME = "codim_preview_surface"
"""Names of the shaders :func:`author_preview_surface` adds under the display material."""


def usd_python_available():
    """Whether USD's Python bindings (``pxr``) can be imported in this Blender."""
    try:
        return importlib.util.find_spec("pxr") is not None
    except (ImportError, ValueError):
        return False


def author_display_color(stage):
    """Author ``primvars:displayColor`` (color3f) from ``primvars:codim_shading`` (color3f or color4f;
    alpha is always 1 in a bake and is dropped) on every geometric prim of ``stage`` that has it, with
    the same interpolation and element size, at every time sample. Returns the prims changed."""
    from pxr import Usd, UsdGeom, Vt

    changed = []
    for prim in stage.Traverse():
        gprim = UsdGeom.Gprim(prim)
        if not gprim:
            continue
        source = UsdGeom.PrimvarsAPI(prim).GetPrimvar(ndstore.SHADING)
        if not source or not source.HasValue():
            continue
        target = gprim.CreateDisplayColorPrimvar(source.GetInterpolation(), source.GetElementSize())
        for time in source.GetAttr().GetTimeSamples() or [Usd.TimeCode.Default()]:
            values = source.ComputeFlattened(time)
            if values is None:
                continue
            rgba = np.asarray(values, dtype=np.float32)
            rgb = np.ascontiguousarray(rgba.reshape(len(rgba), -1)[:, :3])
            target.Set(Vt.Vec3fArray.FromNumpy(rgb), time)
        changed.append(prim.GetPath())
    return changed


def author_preview_surface(stage, usd_material):
    """Give ``usd_material`` a UsdPreviewSurface that shows displayColor as emission (diffuse black, no
    specular), unless its surface output is connected already. Returns whether it did."""
    from pxr import Gf, Sdf, UsdShade

    output = usd_material.GetSurfaceOutput()
    if output and output.HasConnectedSource():
        return False
    path = usd_material.GetPath()
    reader = UsdShade.Shader.Define(stage, path.AppendChild(READER_NAME))
    reader.CreateIdAttr("UsdPrimvarReader_float3")
    reader.CreateInput("varname", Sdf.ValueTypeNames.String).Set(DISPLAY_COLOR)
    reader.CreateOutput("result", Sdf.ValueTypeNames.Float3)
    surface = UsdShade.Shader.Define(stage, path.AppendChild(SURFACE_NAME))
    surface.CreateIdAttr("UsdPreviewSurface")
    surface.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(0.0))
    surface.CreateInput("useSpecularWorkflow", Sdf.ValueTypeNames.Int).Set(1)
    surface.CreateInput("specularColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(0.0))
    surface.CreateInput("emissiveColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(reader.ConnectableAPI(), "result")
    surface.CreateOutput("surface", Sdf.ValueTypeNames.Token)
    usd_material.CreateSurfaceOutput().ConnectToSource(surface.ConnectableAPI(), "surface")
    return True


class CodimUSDHook(bpy.types.USDHook):
    """USD export: displayColor from the baked colours, and a preview surface for the display material."""

    bl_idname = "codim_shading"
    bl_label = "Codim Shading"
    bl_description = "Codim: primvars:displayColor from the baked codim_shading colours"

    @staticmethod
    def on_export(export_context):
        author_display_color(export_context.get_stage())
        return True

    @staticmethod
    def on_material_export(export_context, bl_material, usd_material):
        if bl_material is None or not bl_material.get(ndstore.MATERIAL_TAG):
            return False
        return author_preview_surface(export_context.get_stage(), usd_material)


classes = (CodimUSDHook,) if usd_python_available() else ()
"""Empty where ``pxr`` cannot be imported (see the module docstring)."""

register, unregister = bpy.utils.register_classes_factory(classes)
