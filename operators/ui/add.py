# SPDX-License-Identifier: GPL-3.0-or-later
"""Add operators (Shift+A > Codim): the Clifford torus in 4-space or the ordinary torus, curves
wound on them, the satin ball (a sphere with its meridian fibres), Illustration 3's bumpy torus
and any formula-defined curve or surface in 2- to 8-space. Each operator samples the manifold with
one ``codim_addon.geometry`` generator and hands it to :func:`add_sampled`, which projects it with
the default n-D view and builds the Blender object (``objects``), keeping the n-D coordinates and
analytic derivatives so the object can be re-projected and lit later. What the operators share
(placing the objects, the resolutions the quality preset chooses, the sampling tag) is in
``add_base``; every operator has a redo panel and undoes in one step.
"""

import math

import bpy
import numpy as np
from bpy.props import BoolProperty, FloatProperty, IntProperty, StringProperty

from ...codim_addon import geometry, presets
from ..data import ndstore, objects
from ..view import view_attach, view_projection
from . import add_base
from .properties import MAX_DIMENSION


def add_sampled(name, sampled, *, radius=0.01, collection=None):
    """Project ``sampled`` (a ``geometry.Sampled``) with the default n-D view (no rotation, the
    default projection and eye distance) and build its object: a mesh for k = 2, hair curves of
    strand ``radius`` for k = 1 (closed curves drawn closed). Raises ValueError, creating
    nothing, when the default view cannot show it (points behind the n-D eye). Returns the
    object; its positions are relative to its origin."""
    angles = np.zeros(sampled.n * (sampled.n - 1) // 2)
    positions, _ = view_projection.project_points(
        sampled.points, None, angles, add_base.object_default("projection"), add_base.object_default("eye_distance")
    )
    if sampled.k == 2:
        obj = objects.new_mesh_object(name, sampled, positions, collection)
    elif sampled.k == 1:
        obj = objects.new_curves_object(
            name,
            positions,
            sampled.counts,
            radius,
            collection,
            nd_points=sampled.points,
            nd_derivatives=sampled.derivatives,
            cyclic=sampled.cyclic,
        )
    else:
        raise ValueError(f"Codim can add curves (k = 1) and surfaces (k = 2), not k = {sampled.k}")
    view_attach.mark_projected(obj)
    return obj


def _draw_radii(layout, op):
    """The torus radii an operator with a ``dimension`` uses: the Clifford torus's or the ordinary one's."""
    for name in ("radius_1", "radius_2") if op.dimension == 4 else ("major_radius", "minor_radius"):
        layout.prop(op, name)


class CODIM_OT_add_torus(add_base.AddOperator, bpy.types.Operator):
    """Add a torus surface: the Clifford torus in 4-space, or the ordinary torus in 3-space"""

    bl_idname = "codim.add_torus"
    bl_label = "Torus (n-D)"

    dimension: IntProperty(
        name="Dimension (n)",
        default=4,
        min=3,
        max=4,
        description="4: the Clifford torus (r1 cos u, r1 sin u, r2 cos v, r2 sin v); 3: the ordinary torus",
    )
    radius_1: add_base.length("Radius 1", 1.0, "Clifford torus: radius r1 of the circle in the xy plane")
    radius_2: add_base.length("Radius 2", 1.0, "Clifford torus: radius r2 of the circle in the zw plane")
    major_radius: add_base.length("Major Radius", 1.5, "Ordinary torus: radius R of the central circle")
    minor_radius: add_base.length("Minor Radius", 0.75, "Ordinary torus: radius r of the tube")
    resolution_u: add_base.preset_resolution("Resolution u", 64)
    resolution_v: add_base.preset_resolution("Resolution v", 48)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "dimension")
        _draw_radii(layout, self)
        layout.prop(self, "resolution_u")
        layout.prop(self, "resolution_v")
        add_base.draw_preset(layout, self, context, "clifford" if self.dimension == 4 else "torus3")

    def build(self, context):
        surface = "clifford" if self.dimension == 4 else "torus3"
        nu, nv = add_base.surface_resolution(self, context, surface)
        if self.dimension == 4:
            sampled = geometry.clifford_torus(r1=self.radius_1, r2=self.radius_2, nu=nu, nv=nv)
            name = "Clifford Torus"
        else:
            sampled = geometry.torus3(R=self.major_radius, r=self.minor_radius, nu=nu, nv=nv)
            name = "Torus"
        return [add_base.tag(add_sampled(name, sampled), surface, (nu, nv))]


class CODIM_OT_add_torus_curve(add_base.AddOperator, bpy.types.Operator):
    """Add a closed curve w = A u wound on a torus (the Clifford torus in 4-space or the ordinary torus)"""

    bl_idname = "codim.add_torus_curve"
    bl_label = "Torus Curve (n-D)"

    dimension: IntProperty(
        name="Dimension (n)",
        default=4,
        min=3,
        max=4,
        description="4: wound on the Clifford torus; 3: wound on the ordinary torus",
    )
    winding: FloatProperty(
        name="Winding",
        default=1.5,
        soft_min=-8.0,
        soft_max=8.0,
        description="Slope A of w = A u, turned into the nearest fraction a/b with "
        "b <= 64 (the curve closes after b turns around u)",
    )
    winding_a: IntProperty(
        name="Winding a",
        default=0,
        soft_min=-16,
        soft_max=16,
        description="Numerator a of A = a/b; used instead of Winding when b is not 0",
    )
    winding_b: IntProperty(
        name="Winding b", default=0, min=0, soft_max=16, description="Denominator b of A = a/b; 0 uses Winding instead"
    )
    samples: IntProperty(
        name="Samples",
        default=0,
        min=0,
        soft_max=4096,
        max=1 << 20,
        options={"SKIP_SAVE"},
        description="Points on the curve; 0 (or unset) lets the scene's Quality preset choose "
        "them per turn (Preview: 128 per turn)",
    )
    radius: FloatProperty(
        name="Strand Radius",
        default=0.01,
        min=1e-5,
        soft_max=0.1,
        unit="LENGTH",
        description="Radius Cycles draws the curve with",
    )
    radius_1: add_base.length("Radius 1", 1.0, "Clifford torus: radius r1 of the circle in the xy plane")
    radius_2: add_base.length("Radius 2", 1.0, "Clifford torus: radius r2 of the circle in the zw plane")
    major_radius: add_base.length("Major Radius", 1.5, "Ordinary torus: radius R of the central circle")
    minor_radius: add_base.length("Minor Radius", 0.75, "Ordinary torus: radius r of the tube")

    def winding_value(self):
        """The winding as given: the pair (a, b) when b is not 0, else the float Winding."""
        if self.winding_b:
            return (int(self.winding_a), int(self.winding_b))
        return float(self.winding)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "dimension")
        layout.prop(self, "winding")
        row = layout.row(align=True)
        row.prop(self, "winding_a", text="a / b")
        row.prop(self, "winding_b", text="")
        fraction = geometry.winding_fraction(self.winding_value())
        layout.label(text=f"A = {fraction.numerator}/{fraction.denominator}")
        layout.prop(self, "samples")
        if not self.samples:
            turns = max(abs(fraction.numerator), fraction.denominator, 1)
            quality = add_base.scene_quality(context)
            layout.label(
                text=f"Using {presets.curve_samples(quality, turns)} points ({presets.preset(quality).label} preset)",
                icon="INFO",
            )
        layout.prop(self, "radius")
        _draw_radii(layout, self)

    def build(self, context):
        fraction = geometry.winding_fraction(self.winding_value())
        turns = max(abs(fraction.numerator), fraction.denominator, 1)
        samples = self.samples or presets.curve_samples(add_base.scene_quality(context), turns)
        sampled = geometry.torus_curve(
            dimension=self.dimension,
            winding=fraction,
            samples=samples,
            r1=self.radius_1,
            r2=self.radius_2,
            R=self.major_radius,
            r=self.minor_radius,
        )
        name = f"Torus Curve {fraction.numerator}/{fraction.denominator}"
        return [add_base.tag(add_sampled(name, sampled, radius=self.radius), "torus_curve", (samples, turns))]


class CODIM_OT_add_satin_sphere(add_base.AddOperator, bpy.types.Operator):
    """Add the satin ball of Illustration 2: a sphere and, optionally, its north-south meridian fibres"""

    bl_idname = "codim.add_satin_sphere"
    bl_label = "Satin Sphere"

    radius: add_base.length("Radius", 1.0, "Radius of the sphere")
    resolution_u: add_base.preset_resolution("Resolution u", 64)
    resolution_v: add_base.preset_resolution("Resolution v", 32)
    fibres: BoolProperty(
        name="Fibres", default=True, description="Add the meridian fibres as a hair curves object on the sphere"
    )
    meridians: IntProperty(
        name="Meridians", default=128, min=1, soft_max=4096, max=1 << 20, description="Number of fibres"
    )
    fibre_samples: IntProperty(
        name="Fibre Samples",
        default=33,
        min=2,
        soft_max=256,
        max=4096,
        options={"SKIP_SAVE"},
        description=f"Points per fibre{add_base.PRESET_NOTE}",
    )
    fibre_radius: FloatProperty(
        name="Fibre Radius",
        default=0.004,
        min=1e-5,
        soft_max=0.05,
        unit="LENGTH",
        description="Thickness of the meridian fibres as Cycles draws them",
    )
    pole_gap: FloatProperty(
        name="Pole Gap",
        default=0.0,
        min=0.0,
        max=1.5,
        unit="ROTATION",
        description="Latitude left bare around each pole (the field is singular there)",
    )

    def build(self, context):
        # a new object has the default material: shininess 20, no specular term
        nu, nv = add_base.surface_resolution(self, context, "sphere", add_base.object_default("shininess"))
        samples = add_base.chosen(self, "fibre_samples", presets.fibre_samples(add_base.scene_quality(context)))
        sphere = geometry.satin_sphere(radius=self.radius, nu=nu, nv=nv)
        fibres = None
        if self.fibres:
            # the fibres sit on the sphere: their axes one fibre radius above it
            fibres = geometry.satin_fibres(
                radius=self.radius + self.fibre_radius,
                meridians=self.meridians,
                samples=samples,
                pole_gap=self.pole_gap,
            )
            normals = geometry.sphere_normal(fibres.points)
        sphere_obj = add_base.tag(add_sampled("Satin Sphere", sphere), "sphere", (nu, nv))
        created = [sphere_obj]
        if fibres is not None:
            fibre_obj = add_base.tag(
                add_sampled("Satin Fibres", fibres, radius=self.fibre_radius), "meridian_fibres", (samples,)
            )
            fibre_obj.codim.kind = "FUR"
            fibre_obj.codim.surface = sphere_obj
            fibre_obj.data.surface = sphere_obj
            ndstore.write_attribute(fibre_obj.data, ndstore.ROOT_NORMAL, normals, kind="FLOAT_VECTOR")
            ndstore.write_attribute(fibre_obj.data, ndstore.COAT_DEPTH, np.zeros(len(normals)))
            fibre_obj.parent = sphere_obj
            created.append(fibre_obj)
        return created


class CODIM_OT_add_bumpy_torus(add_base.AddOperator, bpy.types.Operator):
    """Add the bumpy torus of Illustration 3 (radii 1.5 and 0.75, with bumps)"""

    bl_idname = "codim.add_bumpy_torus"
    bl_label = "Bumpy Torus"

    major_radius: add_base.length("Major Radius", 1.5, "Radius R of the central circle (the paper's figure: 1.5)")
    minor_radius: add_base.length("Minor Radius", 0.75, "Mean radius r of the bumpy tube (the paper's figure: 0.75)")
    bumps_u: IntProperty(
        name="Bumps Around", default=8, min=0, soft_max=64, description="Bumps around the central circle"
    )
    bumps_v: IntProperty(name="Bumps Across", default=4, min=0, soft_max=32, description="Bumps around the tube")
    amplitude: FloatProperty(
        name="Amplitude", default=0.1, min=-0.99, max=0.99, description="Bump height as a fraction of the minor radius"
    )
    resolution_u: add_base.preset_resolution("Resolution u", 128)
    resolution_v: add_base.preset_resolution("Resolution v", 64)

    def build(self, context):
        nu, nv = add_base.surface_resolution(self, context, "bumpy_torus")
        sampled = geometry.bumpy_torus(
            R=self.major_radius,
            r=self.minor_radius,
            bumps=(self.bumps_u, self.bumps_v),
            amplitude=self.amplitude,
            nu=nu,
            nv=nv,
        )
        return [add_base.tag(add_sampled("Bumpy Torus", sampled), "bumpy_torus", (nu, nv))]


_FORMULA_DEFAULTS = ("cos(u)", "sin(u)", "cos(v)", "sin(v)", "0", "0", "0", "0")


def _formula(i):
    return StringProperty(
        name=f"x{i + 1}",
        default=_FORMULA_DEFAULTS[i],
        maxlen=1000,
        description=f"Coordinate x{i + 1} as a formula of u (and v for a surface); "
        "numbers, + - * / ** %, pi, e, tau and functions such as sin, cos, "
        "exp, sqrt, atan2",
    )


class CODIM_OT_add_parametric(add_base.AddOperator, bpy.types.Operator):
    """Add a curve or surface in n-space given by a formula for each coordinate"""

    bl_idname = "codim.add_parametric"
    bl_label = "Parametric (n-D)"

    dimension: IntProperty(
        name="Dimension (n)",
        default=4,
        min=2,
        max=MAX_DIMENSION,
        description="Number of coordinates: the formulas x1 .. xn are used",
    )
    manifold_dimension: IntProperty(
        name="Manifold Dimension (k)", default=2, min=1, max=2, description="1: a curve in u; 2: a surface in u and v"
    )
    x1: _formula(0)
    x2: _formula(1)
    x3: _formula(2)
    x4: _formula(3)
    x5: _formula(4)
    x6: _formula(5)
    x7: _formula(6)
    x8: _formula(7)
    u_min: FloatProperty(name="u From", default=0.0, description="Start of the range of the parameter u")
    u_max: FloatProperty(name="u To", default=2.0 * math.pi, description="End of the range of the parameter u")
    v_min: FloatProperty(name="v From", default=0.0, description="Start of the range of v (surfaces)")
    v_max: FloatProperty(name="v To", default=2.0 * math.pi, description="End of the range of v (surfaces)")
    resolution_u: add_base.resolution("Resolution u", 64)
    resolution_v: add_base.resolution("Resolution v", 64)
    closed_u: BoolProperty(
        name="Closed in u", default=True, description="The formulas agree at both ends of u: join them (checked)"
    )
    closed_v: BoolProperty(
        name="Closed in v", default=True, description="The formulas agree at both ends of v: join them (checked)"
    )
    radius: FloatProperty(
        name="Strand Radius",
        default=0.01,
        min=1e-5,
        soft_max=0.1,
        unit="LENGTH",
        description="Radius Cycles draws a curve with",
    )

    def formulas(self):
        """The formula strings x1 .. xn."""
        return [getattr(self, f"x{i + 1}") for i in range(self.dimension)]

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "dimension")
        layout.prop(self, "manifold_dimension")
        for i in range(self.dimension):
            layout.prop(self, f"x{i + 1}")
        surface = self.manifold_dimension == 2
        for axis in ("u", "v") if surface else ("u",):
            col = layout.column(align=True)
            col.prop(self, f"{axis}_min")
            col.prop(self, f"{axis}_max")
            col.prop(self, f"resolution_{axis}")
            col.prop(self, f"closed_{axis}")
        if not surface:
            layout.prop(self, "radius")

    def build(self, context):
        k = self.manifold_dimension
        ranges = [(self.u_min, self.u_max), (self.v_min, self.v_max)][:k]
        resolution = [self.resolution_u, self.resolution_v][:k]
        closed = [self.closed_u, self.closed_v][:k]
        sampled = geometry.parametric(self.formulas(), k=k, ranges=ranges, resolution=resolution, closed=closed)
        return [add_sampled("Parametric", sampled, radius=self.radius)]


ADD_ENTRIES = (
    # (operator, label, icon, properties); None draws a separator
    ("codim.add_torus", "Clifford Torus (4D)", "MESH_TORUS", {"dimension": 4}),
    ("codim.add_torus", "Torus (3D)", "MESH_TORUS", {"dimension": 3}),
    ("codim.add_torus_curve", "Torus Curve (4D)", "CURVE_BEZCIRCLE", {"dimension": 4}),
    ("codim.add_torus_curve", "Torus Curve (3D)", "CURVE_BEZCIRCLE", {"dimension": 3}),
    None,
    ("codim.add_satin_sphere", "Satin Sphere", "MESH_UVSPHERE", {}),
    ("codim.add_bumpy_torus", "Bumpy Torus", "MOD_NOISE", {}),
    None,
    ("codim.add_parametric", "Parametric", "SCRIPT", {}),
)
"""Codim's generators as the Add > Codim menu and the sidebar's Add panel both show them."""


class VIEW3D_MT_codim_add(bpy.types.Menu):
    """Codim's entries in the Add menu"""

    bl_idname = "VIEW3D_MT_codim_add"
    bl_label = "Codim"

    def draw(self, context):
        layout = self.layout
        layout.operator_context = "EXEC_REGION_WIN"
        add_base.draw_entries(layout, ADD_ENTRIES)


def menu_func(self, context):
    self.layout.menu(VIEW3D_MT_codim_add.bl_idname, icon="OUTLINER_OB_POINTCLOUD")


classes = (
    CODIM_OT_add_torus,
    CODIM_OT_add_torus_curve,
    CODIM_OT_add_satin_sphere,
    CODIM_OT_add_bumpy_torus,
    CODIM_OT_add_parametric,
    VIEW3D_MT_codim_add,
)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    bpy.types.VIEW3D_MT_add.append(menu_func)


def unregister():
    bpy.types.VIEW3D_MT_add.remove(menu_func)
    _unregister_classes()
