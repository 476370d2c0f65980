# SPDX-License-Identifier: GPL-3.0-or-later
"""Baking: the illumination model evaluated for every point of a mesh or hair curves object and
stored as its ``codim_shading`` colour attribute, shown by the "Codim Shading" display material.

What is baked: Codim objects (``Object.codim.kind`` Surface, Curve or Fur with stored n-D data) and
any ordinary mesh (k = 2 in 3-space, Blender's vertex normals as the normal space) or hair Curves
object (k = 1 in 3-space, polyline tangents). Fur (curves with ``ndstore.ROOT_NORMAL``) is
conditioned by its root normals and, with a coat density, attenuated by ``ndstore.COAT_DEPTH``.
With Self-Shadowing on, a surface lit in 3-space is one-sided: its light is conditioned by its own
outward normal (clamp(n . l), the paper's Illustration 2 B); off, it is lit two-sided (eq. 1).
'PROJECTED' space lights the object as drawn, in world space (object transform applied; Codim
objects use their pushed-forward analytic tangents), with the scene's lamps and camera
(``scene_data``). 'AMBIENT' space lights the object's own coordinates: the n-D points and frames
rotated by the object's n-D view (``ndview.view_rotation``; the light and eye stay fixed, as the
projection's eye does), ordinary objects in object space; the light is ``Scene.codim.light_direction``
(first n components, normalised) with ``light_intensity``, the eye ``projection.eye_position(n,
eye_distance)`` (a direction along the last axis for an orthographic view). Compensation 'AUTO'
uses p(k, n) of the space the lighting happens in. Everything is computed first and written last
(:func:`bake_objects` computes all objects before writing any), so a failed bake raises
:class:`BakeError` and leaves every object as it was; re-baking overwrites the same attribute and
reuses the same material. No per-point Python loops: data moves with ``foreach_get``/``foreach_set``.
"""

import time
from dataclasses import dataclass, field

import bpy
import numpy as np

from ..codim_addon import frames, model, projection, shading
from . import materials, ndstore, ndview, quality, scene_data
from . import objects as blender_objects

PROGRESS_THRESHOLD = 300_000
"""Bakes of more points than this show window-manager progress in the operator."""


class BakeError(ValueError):
    """A bake the user can fix (its message says how); nothing was written."""


@dataclass
class BakeSummary:
    """What :func:`bake_objects` did: objects baked, points baked, seconds taken and messages for
    the user (fallbacks used, warnings); ``names`` of the objects baked."""

    objects: int = 0
    points: int = 0
    seconds: float = 0.0
    messages: list = field(default_factory=list)
    names: list = field(default_factory=list)


@dataclass
class _Baked:
    obj: object
    rgba: np.ndarray
    messages: list


def bakeable(obj):
    """Whether ``obj`` can be baked: a mesh or hair curves object with at least one point."""
    try:
        return obj is not None and obj.type in {"MESH", "CURVES"} and ndstore.point_count(obj.data) > 0
    except (ReferenceError, KeyError):
        return False


def _is_codim(obj):
    settings = obj.codim
    return settings.kind != "NONE" and ndstore.has_nd(obj.data, settings.ambient_dimension)


def _is_fur(obj):
    return obj.type == "CURVES" and ndstore.ROOT_NORMAL in obj.data.attributes


def _material(settings):
    return shading.Material(color=tuple(settings.color), k_ambient=settings.k_ambient,
                            k_diffuse=settings.k_diffuse, k_specular=settings.k_specular,
                            shininess=settings.shininess, specular_color=tuple(settings.specular_color))


def _exponent(settings, k, n):
    if settings.compensation == "AUTO":
        return model.compensation_exponent(k, n)
    if settings.compensation == "CUSTOM":
        return max(float(settings.exponent), 1e-6)
    return 1.0


def _matrix(obj, depsgraph):
    if depsgraph is not None:
        try:
            obj = obj.evaluated_get(depsgraph)
        except (RuntimeError, ReferenceError):
            pass
    m = np.array(obj.matrix_world, dtype=np.float64)
    linear = m[:3, :3]
    if not np.isfinite(m).all() or abs(np.linalg.det(linear)) < 1e-12:
        raise BakeError(f"'{obj.name}' has a zero or invalid scale: apply a non-zero scale before baking")
    return linear.astype(np.float32), m[:3, 3].astype(np.float32)


def _finite(obj, array, what="coordinates"):
    if not np.isfinite(array).all():
        bad = int(np.count_nonzero(~np.isfinite(array).reshape(len(array), -1).all(axis=1)))
        raise BakeError(f"'{obj.name}': {bad} point{'s have' if bad != 1 else ' has'} non-finite {what} "
                        "(NaN or infinity): fix the geometry before baking")


def _transform(rows, matrix, offset=None):
    """``rows`` (..., d) mapped by the d x d ``matrix`` (x -> M x), plus ``offset``, in float32,
    into one new array (the offset is added in place: every fresh array of 4.8M points costs
    tens of milliseconds of page faults)."""
    d = rows.shape[-1]
    flat = np.dot(np.asarray(rows, dtype=np.float32).reshape(-1, d), np.ascontiguousarray(matrix.T, dtype=np.float32))
    if offset is not None:
        flat += offset
    return flat.reshape(rows.shape)


def _unit_rows(v):
    """Normalise the rows of ``v`` (N, 3) in place (zero rows stay zero) and return it."""
    length = np.sqrt(np.einsum("ij,ij->i", v, v))
    np.maximum(length, 1e-30, out=length)
    v /= length[:, None]
    return v


def _similarity_scale(linear):
    """s when ``linear`` is s times a rotation (or reflection): then normals turn with it unchanged
    in length and lengths scale by s; None for a shear or a non-uniform scale."""
    gram = linear.T.astype(np.float64) @ linear
    s2 = float(np.trace(gram)) / 3.0
    if s2 > 0 and np.allclose(gram, s2 * np.eye(3), rtol=0.0, atol=1e-6 * s2):
        return float(np.sqrt(s2))
    return None


def _vertex_normals(mesh):
    normals = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertex_normals.foreach_get("vector", normals)
    return normals.reshape(-1, 3)


def _curves_tangents(obj, points):
    data = obj.data
    counts, cyclic = blender_objects.curve_counts(data), blender_objects.curve_cyclic(data)
    tangent, _ = frames.polyline_tangents(points, counts, cyclic)
    return tangent


def _fur_inputs(obj, linear=None):
    """Root normals (N, 3) and coat depths (N,) of fur, in world space when ``linear`` is given."""
    data = obj.data
    normal = ndstore.read_attribute(data, ndstore.ROOT_NORMAL, 3)
    depth = ndstore.read_attribute(data, ndstore.COAT_DEPTH)
    _finite(obj, normal, "root normals")
    normal = _unit_rows(normal)
    if depth is not None:
        _finite(obj, depth, "coat depths")
        depth = np.maximum(depth, 0.0)
    if linear is None:
        return normal, depth
    scale = _similarity_scale(linear)
    if scale is not None:  # the usual case (rotation and uniform scale): one product, or none
        if not np.allclose(linear, scale * np.eye(3), rtol=0.0, atol=1e-6 * scale):
            normal = _transform(normal, linear / scale)
        if depth is not None and scale != 1.0:
            depth *= np.float32(scale)
        return normal, depth
    if depth is not None:  # the depth is a displacement along the local normal
        displaced = _transform(normal, linear)
        depth = depth * np.sqrt(np.einsum("ij,ij->i", displaced, displaced))
    return _unit_rows(_transform(normal, np.linalg.inv(linear).T)), depth


def _geometry(obj, space, depsgraph):
    """(points (N, n) float32, frame (N, rows, n), frame_is_normal, k, n, fur) where fur is None or
    (root normals, coat depths) in the same space."""
    data = obj.data
    settings = obj.codim
    codim = _is_codim(obj)
    fur_like = _is_fur(obj)
    n = settings.ambient_dimension if codim else 3
    fur = None
    if space == "AMBIENT":
        if codim and not (fur_like and n == 3):
            points, frame, _, _ = ndview.nd_frames(obj)
            _finite(obj, points)
            R = ndview.view_rotation(obj)
            points = _transform(points, R)
            frame = _transform(frame, R)
            basis, is_normal = frames.smaller_space(frame)
            return points, basis, is_normal, frame.shape[1], n, None
        points = ndstore.read_positions(data)
        _finite(obj, points)
        if obj.type == "MESH":
            return points, _vertex_normals(data)[:, None, :], True, 2, 3, None
        if fur_like:
            fur = _fur_inputs(obj)
        return points, _curves_tangents(obj, points), False, 1, 3, fur

    linear, offset = _matrix(obj, depsgraph)
    if codim and not fur_like:
        positions, tangents = ndview.project_object(obj)
        if tangents is None:
            _, frame_nd, _, _ = ndview.nd_frames(obj)
            positions, tangents = ndview.project_object(obj, tangents=frame_nd)
        _finite(obj, positions)
        positions = positions.astype(np.float32)
        points = _transform(positions, linear, offset)
        frame, _ = frames.tangent_frame(_transform(tangents.astype(np.float32), linear))
        basis, is_normal = frames.smaller_space(frame)
        return points, basis, is_normal, frame.shape[1], 3, None
    local = ndstore.read_positions(data)
    _finite(obj, local)
    points = _transform(local, linear, offset)
    if obj.type == "MESH":
        normals = _unit_rows(_transform(_vertex_normals(data), np.linalg.inv(linear).T))
        return points, normals[:, None, :], True, 2, 3, None
    if fur_like:
        fur = _fur_inputs(obj, linear)
    return points, _curves_tangents(obj, points), False, 1, 3, fur


def _outward(obj, basis, space, depsgraph):
    """Outward unit normals (N, 3) of a surface in 3-space, for its self-shadowing: the normal rows
    of ``basis`` turned to agree with Blender's vertex normals, which follow the face winding
    (outward on Codim's closed surfaces and on ordinary closed meshes)."""
    reference = _vertex_normals(obj.data)
    if space == "PROJECTED":
        linear, _ = _matrix(obj, depsgraph)
        reference = _transform(reference, np.linalg.inv(linear).T)
    normal = basis[:, 0, :]
    inward = np.einsum("ij,ij->i", normal, reference) < 0
    return np.where(inward[:, None], -normal, normal)


def _nd_light(obj, scene, n):
    direction = np.asarray(scene.codim.light_direction[:n], dtype=np.float64)
    if not np.linalg.norm(direction) > 0:
        raise BakeError(f"'{obj.name}' is lit in {n}-space but the n-D Light Direction has no components "
                        f"in its first {n} axes: set Scene > Codim > n-D Light Direction")
    intensity = float(scene.codim.light_intensity)
    return shading.Light(color=(intensity,) * 3, direction=tuple(direction))


def _nd_view(obj, n):
    _, mode, distance = ndview.view_settings(obj)
    if mode == "ORTHOGRAPHIC":
        axis = np.zeros(n)
        axis[-1] = 1.0
        return {"view": tuple(axis)}
    return {"eye": tuple(projection.eye_position(n, distance))}


def _needs_view(settings, fur):
    """The term that needs a view ('Specular', 'Coat Density') or None."""
    lit = settings.k_diffuse > 0 or settings.k_specular > 0
    if settings.k_specular > 0 and any(c > 0 for c in settings.specular_color):
        return "Specular"
    if fur and lit and settings.density > 0:
        return "Coat Density"
    return None


def compute(obj, scene, *, depsgraph=None, progress=None):
    """The baked colours (N, 4) float32 of ``obj`` and the messages for the user, without writing
    anything. Raises BakeError."""
    if not bakeable(obj):
        raise BakeError(f"'{getattr(obj, 'name', obj)}' cannot be baked: Codim bakes mesh and hair curves objects "
                        "with at least one point")
    settings = obj.codim
    space = settings.space
    messages = quality.notes(obj, scene)
    fur_like = _is_fur(obj)
    if space == "PROJECTED" and scene.camera is None:
        term = _needs_view(settings, fur_like and ndstore.COAT_DEPTH in obj.data.attributes)
        if term is not None:
            raise BakeError(f"'{obj.name}': {term} needs a view: add a camera (Add > Camera) "
                            f"or set {term} to 0")
    try:
        points, basis, is_normal, k, n, fur = _geometry(obj, space, depsgraph)
        if space == "AMBIENT":
            if fur_like and fur is None and n > 3:
                messages.append(f"'{obj.name}': fur lit in {n}-space is not conditioned or attenuated "
                                "(its root normals are 3-D)")
            lights = [_nd_light(obj, scene, n)]
            view = _nd_view(obj, n)
        else:
            centre = (0.0, 0.0, 0.0)
            if scene_data.has_positional(scene):
                centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
            lights, default = scene_data.scene_lights(scene, centre, depsgraph)
            if default:
                messages.append(scene_data.DEFAULT_LIGHT)
            view = scene_data.scene_view(scene, depsgraph) or {}
        kwargs = {}
        if fur is None and obj.type == "MESH" and (k, n) == (2, 3) and is_normal and settings.condition:
            # a surface of codimension 1 shadows itself: lit one-sided, clamp(n . l) (Illustration 2 B)
            kwargs.update(surface_normal=_outward(obj, basis, space, depsgraph), condition=True, one_sided=True)
        if fur is not None:
            normal, depth = fur
            kwargs.update(surface_normal=normal, condition=bool(settings.condition))
            if depth is not None and settings.density > 0:
                kwargs.update(height=depth, density=float(settings.density))
        rgba = shading.shade(points, basis, _material(settings), lights, frame_is_normal=is_normal,
                             exponent=_exponent(settings, k, n), progress=progress, **view, **kwargs)
    except BakeError:
        raise
    except ValueError as error:
        raise BakeError(f"'{obj.name}': {error}") from error
    return rgba, messages


def _make_active(data):
    colors = getattr(data, "color_attributes", None)
    if colors is None or not hasattr(colors, "active_color_name"):
        return  # hair curves (5.0) have no active colour attribute
    if colors.active_color_name != ndstore.SHADING:
        colors.active_color_name = ndstore.SHADING
    index = colors.find(ndstore.SHADING)
    if colors.render_color_index != index:
        colors.render_color_index = index


def _write(baked):
    obj = baked.obj
    data = obj.data
    ndstore.write_attribute(data, ndstore.SHADING, baked.rgba, "FLOAT_COLOR", "POINT")
    _make_active(data)
    if not materials.has_display_material(obj):
        materials.ensure_display_material(obj)
    if obj.type == "CURVES":
        # the mean colour, as one BLAS product (a strided numpy mean over the rows costs 7x more)
        mean = np.ones(len(baked.rgba), dtype=baked.rgba.dtype) @ baked.rgba / max(len(baked.rgba), 1)
        materials.set_viewport_color(obj, mean[:3])
    data.update_tag()


def bake_object(obj, scene, *, depsgraph=None, progress=None):
    """Bake ``obj`` under ``scene``'s lights (or the n-D light), write ``codim_shading`` and make
    the display material show it. ``progress(done_points, total_points)`` is called while shading.
    Returns the number of points baked; raises BakeError leaving the object untouched."""
    baked = _Baked(obj, *compute(obj, scene, depsgraph=depsgraph, progress=progress))
    _write(baked)
    materials.use_standard_view(scene)
    return len(baked.rgba)


def _update_transforms(scene):
    """Evaluate the view layer so objects, lamps and cameras a script just moved have current
    world matrices (the interface keeps them current; scripts often do not)."""
    try:
        if bpy.context.scene == scene and bpy.context.view_layer is not None:
            bpy.context.view_layer.update()
    except (AttributeError, RuntimeError):
        pass


def bake_objects(objects, scene, *, progress=None):
    """Bake every bakeable object of ``objects`` (others are skipped with a message). All colours
    are computed before any is written, so a BakeError leaves every object untouched.
    ``progress(done_points, total_points)`` covers all of them. World matrices are brought up to
    date first (the view layer is evaluated). Returns a :class:`BakeSummary`."""
    start = time.perf_counter()
    summary = BakeSummary()
    _update_transforms(scene)
    todo = []
    for obj in objects:
        if bakeable(obj):
            if obj not in todo:
                todo.append(obj)
        elif obj is not None:
            summary.messages.append(f"'{obj.name}' skipped: Codim bakes mesh and hair curves objects")
    sizes = [ndstore.point_count(o.data) for o in todo]
    total = sum(sizes)
    results = []
    done = 0
    for obj, size in zip(todo, sizes):
        report = None
        if progress is not None:
            def report(d, _t, base=done):
                progress(base + d, total)
        results.append(_Baked(obj, *compute(obj, scene, progress=report)))
        done += size
    for baked in results:
        _write(baked)
        summary.messages.extend(baked.messages)
        summary.names.append(baked.obj.name)
        summary.points += len(baked.rgba)
    summary.objects = len(results)
    if results:
        warning = materials.use_standard_view(scene)
        if warning:
            summary.messages.append(warning)
    summary.messages = list(dict.fromkeys(summary.messages))
    summary.seconds = time.perf_counter() - start
    return summary


def codim_objects(scene):
    """The objects ``codim.bake_all`` bakes: bakeable Codim objects of ``scene`` and any baked before."""
    return [o for o in scene.objects
            if bakeable(o) and (o.codim.kind != "NONE" or ndstore.SHADING in o.data.attributes)]


class _BakeOperator:
    bl_options = {"REGISTER", "UNDO"}

    def targets(self, context):
        raise NotImplementedError

    def execute(self, context):
        targets = self.targets(context)
        if not targets:
            self.report({"ERROR"}, "Nothing to bake: select a mesh or hair curves object")
            return {"CANCELLED"}
        scene = context.scene
        total = sum(ndstore.point_count(o.data) for o in targets)
        wm = context.window_manager
        show = total > PROGRESS_THRESHOLD and wm is not None and context.window is not None
        progress = None
        if show:
            wm.progress_begin(0, 100)

            def progress(done, all_points):
                wm.progress_update(int(100 * done / max(all_points, 1)))
        try:
            summary = bake_objects(targets, scene, progress=progress)
        except BakeError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        finally:
            if show:
                wm.progress_end()
        scene.codim.last_bake_seconds = summary.seconds
        scene.codim.last_bake_points = summary.points
        materials.show_attribute_colors(context.screen)
        for message in summary.messages:
            self.report({"WARNING"}, message)
        plural = "s" if summary.objects != 1 else ""
        self.report({"INFO"}, f"Baked {summary.objects} object{plural}, {summary.points:,} points "
                              f"in {summary.seconds:.2f} s")
        return {"FINISHED"}


class CODIM_OT_bake(_BakeOperator, bpy.types.Operator):
    """Bake the Codim illumination of the selected objects (or the active one) into their colour attributes"""

    bl_idname = "codim.bake"
    bl_label = "Bake Codim Shading"
    bl_options = {"REGISTER", "UNDO"}

    def targets(self, context):
        chosen = [o for o in (getattr(context, "selected_objects", None) or []) if bakeable(o)]
        active = getattr(context, "active_object", None)
        if not chosen and bakeable(active):
            chosen = [active]
        return chosen


class CODIM_OT_bake_all(_BakeOperator, bpy.types.Operator):
    """Bake every Codim object of the scene (and every object baked before)"""

    bl_idname = "codim.bake_all"
    bl_label = "Bake All Codim Objects"
    bl_options = {"REGISTER", "UNDO"}

    def targets(self, context):
        return codim_objects(context.scene)


classes = (CODIM_OT_bake, CODIM_OT_bake_all)

register, unregister = bpy.utils.register_classes_factory(classes)
