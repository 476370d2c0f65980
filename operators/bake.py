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

What is drawn is what is baked: when an object's modifiers or shape keys move its points (deform
modifiers such as Armature, Lattice, Simple Deform or Displace, shape keys; the evaluated geometry
has as many points as ``obj.data``), the bake reads the evaluated positions and lights them with the
frames of the drawn geometry: the evaluated vertex normals of a mesh, the polyline tangents of the
evaluated points of curves (a Codim object then loses its analytic frames in 3-space, which no
longer describe what is drawn; lit in n-space, n > 3, it keeps its n-D coordinates and the bake
says that the drawn deformation is not lit). Fur whose points deform keeps the root normals
(``ndstore.ROOT_NORMAL``) and coat depths stored when it was grown: its surface's deformation
does not reach them. An object whose evaluated points equal its data's (no modifiers, no shape
keys, or ones that move nothing; Codim's own live-shading modifier :data:`LIVE_MODIFIER` never
does) takes exactly the undeformed path. Modifiers that change the number of points (Subdivision
Surface, generators, hair node groups) are refused with :class:`BakeError`: turn on Live shading
or apply them. The depsgraph is the caller's or ``bpy.context.evaluated_depsgraph_get()``.

Re-bakes reuse geometry: the world-space points and frames computed from the drawn 3-D positions
(meshes, curves, fur; not the analytic frames of Codim's n-D objects, which are recomputed) are
kept in a small module-level cache (:data:`CACHE_POINTS`, least recently used dropped first) with
every input they came from, and reused only when each input read again (positions, vertex normals
or strand offsets and closed flags, fur root normals and depths, the object matrix) is bitwise
equal to the one kept, so a stale entry is never used; :func:`clear_cache` empties it, and so
does loading a file. Reading and comparing the inputs costs a few memory passes; the polyline
tangents, transforms and normalisations they replace cost many more (the 4.8M-point fur coat of
Illustration 3 re-bakes after a lamp turn in 0.35 s instead of 0.56 s, benchmarks/bench_rebake.py).
A mesh lit in object space ('AMBIENT') has nothing to reuse: it is lit with its data as read.
"""

import contextlib
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import bpy
import numpy as np
from bpy.app.handlers import persistent

from ..codim_addon import frames, model, projection, shading, transforms
from . import checks, handlers, materials, ndstore, ndview, quality, scene_data
from . import objects as blender_objects

PROGRESS_THRESHOLD = 300_000
"""Bakes of more points than this show window-manager progress in the operator."""

LIVE_MODIFIER = ndstore.LIVE_MODIFIER
"""Name of Codim's own live-shading Geometry Nodes modifier: it never changes geometry, so it never
makes an object count as deformed."""

CACHE_POINTS = 8_000_000
"""Most points whose geometry the re-bake cache keeps, over all objects (about 70 bytes a fur
point, 48 a mesh vertex): the least recently used entries are dropped first; a larger object is
not cached."""

cache_stats = {"hits": 0, "misses": 0}
"""Re-bake cache look-ups (geometry reused, geometry computed and kept) since :func:`clear_cache`."""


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


def _is_fur(obj):
    return obj.type == "CURVES" and ndstore.ROOT_NORMAL in obj.data.attributes


def _material(settings):
    return shading.Material(
        color=tuple(settings.color),
        k_ambient=settings.k_ambient,
        k_diffuse=settings.k_diffuse,
        k_specular=settings.k_specular,
        shininess=settings.shininess,
        specular_color=tuple(settings.specular_color),
    )


def exponent(settings, k, n):
    """The diffuse exponent p of ``settings`` for a k-manifold lit in n-space (eq. 5)."""
    return model.diffuse_exponent(settings.compensation, settings.exponent, k, n)


def _matrix(obj, depsgraph):
    if depsgraph is not None:
        try:
            obj = obj.evaluated_get(depsgraph)
        except (RuntimeError, ReferenceError):
            pass
    m = np.array(obj.matrix_world, dtype=np.float64)
    linear = m[:3, :3]
    if not np.isfinite(m).all() or np.linalg.det(linear) == 0:  # the size-relative test: checks.refusal
        raise BakeError(f"'{obj.name}' has a zero or invalid scale: apply a non-zero scale before baking")
    return linear.astype(np.float32), m[:3, 3].astype(np.float32)


def _finite(obj, array, what="coordinates"):
    if not np.isfinite(array).all():
        bad = int(np.count_nonzero(~np.isfinite(array).reshape(len(array), -1).all(axis=1)))
        raise BakeError(
            f"'{obj.name}': {bad} point{'s have' if bad != 1 else ' has'} non-finite {what} "
            "(NaN or infinity): fix the geometry before baking"
        )


def _vertex_normals(mesh):
    normals = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertex_normals.foreach_get("vector", normals)
    return normals.reshape(-1, 3)


def _curve_offsets(curves):
    """The first point of each strand and the total, (S + 1,) int32 (strand counts are their differences)."""
    offsets = np.empty(len(curves.curves) + 1, dtype=np.int32)
    curves.curve_offset_data.foreach_get("value", offsets)
    return offsets


def _cyclic(obj, curves):
    """Per-strand closed flags of ``curves`` (``obj.data`` or its evaluated curves, which do not
    carry the flags: they are the original's when the strand counts agree)."""
    flags = blender_objects.curve_cyclic(obj.data)
    if len(flags) != len(curves.curves):
        return np.zeros(len(curves.curves), dtype=bool)
    return flags


def _read_fur(data):
    """Raw root normals (N, 3) and coat depths (N,) or None, as stored."""
    return ndstore.read_attribute(data, ndstore.ROOT_NORMAL, 3), ndstore.read_attribute(data, ndstore.COAT_DEPTH)


@dataclass
class _Geometry:
    """What the engine lights: points (N, n), frame (N, rows, n) (normal rows when ``is_normal``),
    k, n; ``fur`` None or (root normals (N, 3), coat depths (N,) or None) in the same space;
    ``outward`` the outward unit normals (N, 3) of a mesh lit in 3-space when they are known
    already (None: :func:`_outward` finds them); ``centre`` of the points' bounding box, filled
    when first needed."""

    points: np.ndarray
    basis: np.ndarray
    is_normal: bool
    k: int
    n: int
    fur: tuple = None
    outward: np.ndarray = None
    centre: np.ndarray = None

    def box_centre(self):
        if self.centre is None:  # per column: a strided (N, 3) reduction costs 4x more
            p = self.points
            lo = np.array([p[:, i].min() for i in range(p.shape[1])], dtype=p.dtype)
            hi = np.array([p[:, i].max() for i in range(p.shape[1])], dtype=p.dtype)
            self.centre = 0.5 * (lo + hi)
        return self.centre


# ------------------------------------------------------------------------------------------------
# what Blender draws: modifiers and shape keys


def _deforming_modifiers(obj):
    """The modifiers of ``obj`` that may change what it draws: enabled in the viewport or in
    renders, except Codim's own live-shading modifier."""
    return [
        m
        for m in obj.modifiers
        if (m.show_viewport or m.show_render) and not (m.type == "NODES" and m.name == LIVE_MODIFIER)
    ]


def _may_deform(obj):
    """Whether ``obj`` may draw points other than its data's: modifiers, shape keys or a
    deforming parent (Blender's virtual Armature and Lattice modifiers). Cheap: no evaluation."""
    if _deforming_modifiers(obj):
        return True
    keys = getattr(obj.data, "shape_keys", None)
    if keys is not None and len(keys.key_blocks):
        return True
    parent = obj.parent
    return parent is not None and obj.parent_type in {"ARMATURE", "LATTICE"} and parent.type in {"ARMATURE", "LATTICE"}


def _depsgraph(scene, depsgraph):
    """``depsgraph``, or the evaluated depsgraph of ``scene``'s view layer: the window's (the
    usual case) or, for another scene, its first view layer's (made and evaluated on demand)."""
    if depsgraph is not None:
        return depsgraph
    context = bpy.context
    if context.scene == scene and context.view_layer is not None:
        return context.evaluated_depsgraph_get()
    with context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        return bpy.context.evaluated_depsgraph_get()


def depsgraph_of(scene, depsgraph=None):
    """The evaluated depsgraph :func:`compute` reads ``scene`` through (``depsgraph`` when given)."""
    return _depsgraph(scene, depsgraph)


def _count(data):
    try:
        return ndstore.point_count(data)
    except (KeyError, AttributeError, ReferenceError):  # no points at all: no position attribute
        return 0


def _changes_count(obj, count):
    modifiers = [m.name for m in _deforming_modifiers(obj)]
    names = ", ".join(f"'{name}'" for name in modifiers)
    what = (
        f"its modifier {names} changes"
        if len(modifiers) == 1
        else f"its modifiers {names} change"
        if modifiers
        else "what it draws changes"
    )
    expected = ndstore.point_count(obj.data)
    return BakeError(
        f"'{obj.name}': {what} the number of points ({expected:,} to {count:,}), so a bake of its "
        "points cannot colour what is drawn: turn on Live shading (Object.codim.live, in the Codim "
        "sidebar's Bake panel) or apply the modifiers"
    )


def _drawn(obj, scene, depsgraph):
    """(evaluated data, its positions (N, 3)) when ``obj`` draws points other than ``obj.data``'s
    (deform modifiers, shape keys), else (None, the data's positions or None when not read).
    Raises BakeError when what is drawn has another number of points."""
    if not _may_deform(obj):
        return None, None
    try:
        evaluated = obj.evaluated_get(_depsgraph(scene, depsgraph))
    except (RuntimeError, ReferenceError, AttributeError, TypeError, IndexError) as error:
        raise BakeError(
            f"'{obj.name}': its modifiers or shape keys could not be evaluated ({error}): "
            "bake it in a scene with a view layer, or apply them"
        ) from error
    data = evaluated.data
    count = _count(data) if data is not None else 0
    if count != ndstore.point_count(obj.data):
        raise _changes_count(obj, count)
    drawn = ndstore.read_positions(data)
    local = ndstore.read_positions(obj.data)
    if _same(drawn, local):
        return None, local
    return data, drawn


# ------------------------------------------------------------------------------------------------
# the re-bake cache


@dataclass
class _Entry:
    inputs: tuple
    geometry: _Geometry
    size: int


_cache = OrderedDict()
"""Cache key -> :class:`_Entry`, least recently used first."""


def clear_cache():
    """Forget every geometry kept for re-bakes and reset :data:`cache_stats`."""
    _cache.clear()
    for key in cache_stats:
        cache_stats[key] = 0


_COMPARE_CHUNK = 1 << 17
"""Words compared at a time by :func:`_same` (one small buffer instead of an N-element temporary)."""


def _same(a, b):
    """Whether ``a`` and ``b`` are both None or arrays of one shape and dtype with the same bits
    (exact: -0.0 and 0.0 differ, as results computed from them may). One pass over both, in
    chunks, stopping at the first difference."""
    if a is None or b is None:
        return a is None and b is None
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    a, b = np.ascontiguousarray(a).reshape(-1), np.ascontiguousarray(b).reshape(-1)
    if a.dtype.itemsize not in (1, 2, 4, 8):
        return bool(np.array_equal(a, b))
    a, b = a.view(f"u{a.dtype.itemsize}"), b.view(f"u{a.dtype.itemsize}")
    equal = np.empty(min(len(a), _COMPARE_CHUNK), dtype=bool)
    for start in range(0, len(a), _COMPARE_CHUNK):
        stop = min(start + _COMPARE_CHUNK, len(a))
        part = equal[: stop - start]
        np.equal(a[start:stop], b[start:stop], out=part)
        if not part.all():
            return False
    return True


def _cached(key, inputs):
    entry = _cache.get(key)
    if entry is None or len(entry.inputs) != len(inputs) or not all(map(_same, entry.inputs, inputs)):
        cache_stats["misses"] += 1
        return None
    _cache.move_to_end(key)
    cache_stats["hits"] += 1
    return entry.geometry


def _frozen(array):
    if isinstance(array, np.ndarray):
        array.flags.writeable = False  # what the cache hands out again is never changed in place
    return array


def _keep(key, inputs, geometry):
    _cache.pop(key, None)
    size = len(geometry.points)
    if size > CACHE_POINTS:
        return
    while _cache and sum(e.size for e in _cache.values()) + size > CACHE_POINTS:
        _cache.popitem(last=False)
    for array in (*inputs, geometry.points, geometry.basis, geometry.outward, *(geometry.fur or ())):
        _frozen(array)
    _cache[key] = _Entry(tuple(inputs), geometry, size)


# ------------------------------------------------------------------------------------------------
# geometry


def _from_positions(obj, space, depsgraph, drawn=None, local=None):
    """:class:`_Geometry` from the 3-D positions Blender draws: ``obj.data``'s, or ``drawn`` (the
    evaluated data) with its positions ``local``; ``local`` may also be the data's positions
    already read. In world space for 'PROJECTED', in object space for 'AMBIENT'. Reused from
    the cache when every input is the same as last time."""
    data = obj.data
    source = data if drawn is None else drawn
    if local is None:
        local = ndstore.read_positions(data)
    projected = space == "PROJECTED"
    mesh = obj.type == "MESH"
    fur_like = _is_fur(obj)
    inputs = [local]
    if projected:
        linear, offset = _matrix(obj, depsgraph)
        inputs += [linear, offset]
    else:
        linear = offset = None
    if mesh:
        normals = _vertex_normals(source)
        inputs.append(normals)
        if not projected:  # nothing to compute: the data as it is
            _finite(obj, local)
            return _Geometry(local, normals[:, None, :], True, 2, 3, outward=normals)
    else:
        offsets = _curve_offsets(source)
        cyclic = _cyclic(obj, source)
        inputs += [offsets, cyclic]
        if fur_like:
            inputs += list(_read_fur(data))
    key = (obj.name_full, obj.type, space, drawn is not None)
    geometry = _cached(key, inputs)
    if geometry is not None:
        return geometry

    _finite(obj, local)
    points = local if linear is None else transforms.apply(local, linear, offset)
    if mesh:
        normal = transforms.unit_rows(transforms.apply(normals, np.linalg.inv(linear).T))
        geometry = _Geometry(points, normal[:, None, :], True, 2, 3, outward=normal)
    else:
        tangent, _ = frames.polyline_tangents(points, np.diff(offsets).astype(np.int64), cyclic)
        fur = None
        if fur_like:
            normal, depth = inputs[-2:]
            _finite(obj, normal, "root normals")
            if depth is not None:
                _finite(obj, depth, "coat depths")
            fur = transforms.fur_to_world(normal.copy(), depth, linear)  # normalised in a copy: the input is kept
        geometry = _Geometry(points, tangent, False, 1, 3, fur=fur)
    _keep(key, inputs, geometry)
    return geometry


def _geometry(obj, space, depsgraph, drawn=None, local=None):
    """The :class:`_Geometry` of ``obj`` lit in ``space``. ``drawn``, ``local``: what
    :func:`_drawn` found (the evaluated data and its positions when deformed)."""
    settings = obj.codim
    codim = blender_objects.is_codim(obj) and ndstore.has_nd(obj.data, settings.ambient_dimension)
    fur_like = _is_fur(obj)
    n = settings.ambient_dimension if codim else 3
    if checks.is_wire(obj):
        return _from_edges(obj, space, depsgraph, drawn, local)
    if space == "AMBIENT":
        if codim and not (fur_like and n == 3) and (drawn is None or n > 3):
            points, frame, _, _ = ndview.nd_frames(obj)
            _finite(obj, points)
            R = ndview.view_rotation(obj)
            points = transforms.apply(points, R)
            frame = transforms.apply(frame, R)
            basis, is_normal = frames.smaller_space(frame)
            return _Geometry(points, basis, is_normal, frame.shape[1], n)
        return _from_positions(obj, space, depsgraph, drawn, local)

    if codim and not fur_like and drawn is None:
        linear, offset = _matrix(obj, depsgraph)
        positions, tangents = ndview.projected_frames(obj)
        _finite(obj, positions)
        positions = positions.astype(np.float32)
        points = transforms.apply(positions, linear, offset)
        frame, _ = frames.tangent_frame(transforms.apply(tangents.astype(np.float32), linear))
        basis, is_normal = frames.smaller_space(frame)
        return _Geometry(points, basis, is_normal, frame.shape[1], 3)
    return _from_positions(obj, space, depsgraph, drawn, local)


def _from_edges(obj, space, depsgraph, drawn=None, local=None):
    """:class:`_Geometry` of a mesh of loose edges (no faces): curves, k = 1 in 3-space, with the
    tangent lines of its edges (``frames.edge_tangents``), not Blender's meaningless loose-vertex
    normals; in world space for 'PROJECTED', in object space for 'AMBIENT'."""
    source = obj.data if drawn is None else drawn
    if local is None:
        local = ndstore.read_positions(obj.data)
    _finite(obj, local)
    points = local
    if space == "PROJECTED":
        linear, offset = _matrix(obj, depsgraph)
        points = transforms.apply(local, linear, offset)
    tangent, _ = frames.edge_tangents(points, checks.edges(source))
    return _Geometry(points, tangent.astype(np.float32), False, 1, 3)


def _outward(obj, basis, space, depsgraph):
    """Outward unit normals (N, 3) of a surface in 3-space, for its self-shadowing: the normal rows
    of ``basis`` turned to agree with Blender's vertex normals, which follow the face winding
    (outward on Codim's closed surfaces and on ordinary closed meshes)."""
    reference = _vertex_normals(obj.data)
    if space == "PROJECTED":
        linear, _ = _matrix(obj, depsgraph)
        reference = transforms.apply(reference, np.linalg.inv(linear).T)
    normal = basis[:, 0, :]
    inward = np.einsum("ij,ij->i", normal, reference) < 0
    return np.where(inward[:, None], -normal, normal)


def _nd_light(obj, scene, n):
    direction = np.asarray(scene.codim.light_direction[:n], dtype=np.float64)
    if not np.linalg.norm(direction) > 0:
        raise BakeError(
            f"'{obj.name}' is lit in {n}-space but the n-D Light Direction has no components "
            f"in its first {n} axes: set Scene > Codim > n-D Light Direction"
        )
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
    anything. What is lit is what Blender draws (see the module notes): ``depsgraph`` evaluates the
    modifiers, shape keys and transforms (default ``bpy.context.evaluated_depsgraph_get()``, so a
    script that moved the object, a lamp or the camera need not update the view layer first).
    Raises BakeError."""
    if not bakeable(obj):
        raise BakeError(
            f"'{getattr(obj, 'name', obj)}' cannot be baked: Codim bakes mesh and hair curves objects "
            "with at least one point"
        )
    if depsgraph is None and obj.codim.space == "PROJECTED":
        try:  # the object, its lamps and the camera where they are now, not where last drawn
            depsgraph = _depsgraph(scene, None)
        except (RuntimeError, ReferenceError, AttributeError, TypeError, IndexError):
            depsgraph = None  # no view layer to evaluate: the transforms as last evaluated
    reason = checks.refusal(obj)
    if reason is not None:
        raise BakeError(reason)
    settings = obj.codim
    space = settings.space
    messages = quality.notes(obj, scene)
    fur_like = _is_fur(obj)
    if space == "PROJECTED" and scene.camera is None:
        term = _needs_view(settings, fur_like and ndstore.COAT_DEPTH in obj.data.attributes)
        if term is not None:
            raise BakeError(f"'{obj.name}': {term} needs a view: add a camera (Add > Camera) or set {term} to 0")
    try:
        drawn, local = _drawn(obj, scene, depsgraph)
        geometry = _geometry(obj, space, depsgraph, drawn, local)
        points, basis, is_normal, k, n, fur = (
            geometry.points,
            geometry.basis,
            geometry.is_normal,
            geometry.k,
            geometry.n,
            geometry.fur,
        )
        if space == "AMBIENT":
            if drawn is not None and n > 3:
                messages.append(
                    f"'{obj.name}': lit in {n}-space from its n-D coordinates: the deformation its "
                    "modifiers or shape keys draw in 3-space is not lit"
                )
            if fur_like and fur is None and n > 3:
                messages.append(
                    f"'{obj.name}': fur lit in {n}-space is not conditioned or attenuated "
                    "(its root normals are 3-D): Self-Shadowing and Coat Density act when it is "
                    "lit in 3-Space"
                )
            lights = [_nd_light(obj, scene, n)]
            view = _nd_view(obj, n)
        else:
            centre = (0.0, 0.0, 0.0)
            if scene_data.has_positional(scene):
                centre = geometry.box_centre()
            lights, default = scene_data.scene_lights(scene, centre, depsgraph)
            if default:
                messages.append(scene_data.DEFAULT_LIGHT)
            view = scene_data.scene_view(scene, depsgraph) or {}
        kwargs = {}
        if fur is None and obj.type == "MESH" and (k, n) == (2, 3) and is_normal and settings.condition:
            # a surface of codimension 1 shadows itself: lit one-sided, clamp(n . l) (Illustration 2 B)
            outward = geometry.outward
            if outward is None:
                outward = _outward(obj, basis, space, depsgraph)
            kwargs.update(surface_normal=outward, condition=True, one_sided=True)
        if fur is not None:
            normal, depth = fur
            kwargs.update(surface_normal=normal, condition=bool(settings.condition))
            if depth is not None and settings.density > 0:
                kwargs.update(height=depth, density=float(settings.density))
        rgba = shading.shade(
            points,
            basis,
            _material(settings),
            lights,
            frame_is_normal=is_normal,
            exponent=exponent(settings, k, n),
            progress=progress,
            **view,
            **kwargs,
        )
    except BakeError:
        raise
    except ValueError as error:
        text = str(error)
        raise BakeError(text if text.startswith(f"'{obj.name}'") else f"'{obj.name}': {text}") from error
    return rgba, messages


def _write(baked):
    obj = baked.obj
    data = obj.data
    ndstore.write_attribute(data, ndstore.SHADING, baked.rgba, "FLOAT_COLOR", "POINT")
    materials.make_active(data)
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
    prepared = _prepare(obj)
    baked = _Baked(obj, *compute(obj, scene, depsgraph=depsgraph, progress=progress))
    for chosen in _one_per_data([baked], scene, depsgraph):
        _write_local(chosen)
    materials.use_standard_view(scene)
    if prepared:
        obj.codim.note = prepared[0]
    return len(baked.rgba)


def _prepare(obj):
    """What a bake repairs before it reads ``obj``: points joined into an n-D object get n-D
    coordinates (``ndview.embed_joined``). Returns the messages for the user."""
    return [obj.codim.note] if ndview.embed_joined(obj) else []


def _one_per_data(results, scene, depsgraph=None):
    """The :class:`_Baked` of ``results`` to write, one per mesh or curves data (linked duplicates
    share theirs): the colours of one not shaded live, when there is one. Raises BakeError (see
    ``checks.shared_refusal``) when another object of ``scene`` not shaded live draws that data
    with other colours (computed for objects not in ``results``)."""
    groups = {}
    for baked in results:
        groups.setdefault((baked.obj.type, baked.obj.data.name_full), []).append(baked)  # meshes and curves share names
    chosen = []
    for group in groups.values():
        unlit = [b for b in group if not checks.shaded_live(b.obj)]
        writer = (unlit or group)[-1]
        known = {b.obj.name_full: b.rgba for b in group}
        others = []
        for other in checks.sharers(writer.obj, scene):
            rgba = known.get(other.name_full)
            if rgba is None:
                rgba, _ = compute(other, scene, depsgraph=depsgraph)
            others.append((other, rgba))
        reason = checks.shared_refusal(writer.obj, writer.rgba, others)
        if reason is not None:
            raise BakeError(reason)
        chosen.append(writer)
    return chosen


def _write_local(baked):
    """:func:`_write`, after giving an object whose data is linked a local copy to hold the colours
    (``checks.make_data_local``); its message is added to the baked messages."""
    message = checks.make_data_local(baked.obj)
    if message:
        baked.messages.append(message)
    _write(baked)


@contextlib.contextmanager
def _notes_kept_on_error(objects):
    """Reading frames may leave a note on an object (``ndview.nd_frames``): when the bake is refused
    (BakeError), every object's note is put back, so a refusal changes nothing."""
    notes = [(obj, obj.codim.note) for obj in objects]
    try:
        yield
    except BakeError:
        for obj, note in notes:
            if obj.codim.note != note:
                obj.codim.note = note
        raise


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
    for obj in todo:
        summary.messages.extend(_prepare(obj))
    sizes = [ndstore.point_count(o.data) for o in todo]
    total = sum(sizes)
    results = []
    done = 0
    with _notes_kept_on_error([o for o in scene.objects if o.type in {"MESH", "CURVES"}]):  # linked duplicates too
        for obj, size in zip(todo, sizes):
            report = None
            if progress is not None:

                def report(d, _t, base=done):
                    progress(base + d, total)

            results.append(_Baked(obj, *compute(obj, scene, progress=report)))
            done += size
        written = _one_per_data(results, scene)
    for baked in written:
        _write_local(baked)
    for baked in results:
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


def in_bake_all(obj):
    """Whether ``codim.bake_all`` bakes ``obj``: a bakeable Codim object, or one baked before."""
    return bakeable(obj) and (blender_objects.is_codim(obj) or ndstore.SHADING in obj.data.attributes)


def codim_objects(scene):
    """The objects ``codim.bake_all`` bakes: bakeable Codim objects of ``scene`` and any baked before."""
    return [o for o in scene.objects if in_bake_all(o)]


class _BakeOperator:
    bl_options = {"REGISTER", "UNDO"}

    def targets(self, context):
        raise NotImplementedError

    def execute(self, context):
        with checks.object_mode(context):  # Bake pressed in Edit Mode bakes the mesh as edited
            return self._run(context)

    def _run(self, context):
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
        materials.show_attribute_colors(context.screen, scene.codim.set_flat_lighting, scene)
        for message in summary.messages:
            self.report({"WARNING"}, message)
        plural = "s" if summary.objects != 1 else ""
        self.report(
            {"INFO"}, f"Baked {summary.objects} object{plural}, {summary.points:,} points in {summary.seconds:.2f} s"
        )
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

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


@persistent
def _on_load(*_args):
    clear_cache()  # another file: what the cache keeps is another file's (never reused wrongly, but memory)


_handlers = ((bpy.app.handlers.load_post, _on_load),)


def register():
    _register_classes()
    handlers.attach(_handlers)


def unregister():
    handlers.detach(_handlers)
    _unregister_classes()
    clear_cache()
