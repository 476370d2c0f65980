# SPDX-License-Identifier: GPL-3.0-or-later
"""Baking: the illumination model evaluated for every point of a mesh or hair curves object and
stored as its ``codim_shading`` colour attribute, shown by the "Codim Shading" display material.

What is baked: Codim objects (``Object.codim.kind`` Surface, Curve or Fur with stored n-D data) and
any ordinary mesh (k = 2 in 3-space, Blender's vertex normals as the normal space) or hair Curves
object (k = 1 in 3-space, polyline tangents). Fur (curves with ``ndstore.ROOT_NORMAL``) is
conditioned by its root normals and, with a coat density, attenuated by ``ndstore.COAT_DEPTH``;
hair attached to a surface (Blender's own, and fur whose points deform) by the surface's normals
at its roots' UVs, as live shading lights it (``subject``, ``gather``).
With Self-Shadowing on, a surface lit in 3-space is one-sided: its light is conditioned by its own
outward normal (clamp(n . l), the paper's Illustration 2 B); off, it is lit two-sided (eq. 1).
'PROJECTED' space lights the object as drawn, in world space (object transform applied; Codim
objects use their pushed-forward analytic tangents), with the scene's lamps and camera
(``scene_data``). 'AMBIENT' space lights the object's own coordinates: the n-D points and frames
rotated by the object's n-D view (``nd_objects.view_rotation``; the light and eye stay fixed, as the
projection's eye does), ordinary objects in object space; the light is ``Scene.codim.light_direction``
(first n components, normalised) with ``light_intensity``, the eye ``projection.eye_position(n,
eye_distance)`` (a direction along the last axis for an orthographic view). Compensation 'AUTO'
uses p(k, n) of the space the lighting happens in. Everything is computed first and written last
(:func:`bake_objects` computes all objects before writing any), so a failed bake raises
:class:`BakeError` and leaves every object as it was; re-baking overwrites the same attribute and
reuses the same material. No per-point Python loops: data moves with ``foreach_get``/``foreach_set``.

The work is split by job: ``subject`` decides what an object is lit as (shared with live
shading), ``gather`` reads what to light (:func:`compute` shades it), ``bake_cache`` keeps what
re-bakes reuse, ``bake_write`` writes the colours, ``reports`` words what the bake tells the user;
this module holds :func:`compute` (checks, gather, lights, conditioning, shade, in named steps),
:func:`bake_objects`, the linked-duplicate policy and the operators. ``BakeError``,
``bakeable``, ``clear_cache`` and ``cache_stats`` stay importable from here.
"""

import contextlib
import time
from dataclasses import dataclass, field

import bpy
from bpy.app.handlers import persistent

from ...codim_addon import model, shading
from ..data import codim_modifiers, handlers, materials, ndstore, quality, scene_data, subject
from ..data import objects as blender_objects
from ..view import joins
from . import cache as bake_cache
from . import checks, gather, reports
from . import write as bake_write

BakeError = gather.BakeError
bakeable = gather.bakeable
clear_cache = bake_cache.clear_cache
cache_stats = bake_cache.cache_stats

PROGRESS_THRESHOLD = 300_000
"""Bakes of more points than this show window-manager progress in the operator."""


LIVE_MODIFIER = ndstore.LIVE_MODIFIER
"""Name of Codim's own live-shading Geometry Nodes modifier: it never changes geometry, so it never
makes an object count as deformed."""


@dataclass
class BakeSummary:
    """What :func:`bake_objects` did: objects baked, points baked, seconds taken and messages for
    the user (fallbacks used, warnings); ``names`` of the objects baked."""

    objects: int = 0
    points: int = 0
    seconds: float = 0.0
    messages: list = field(default_factory=list)
    names: list = field(default_factory=list)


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


def compute(obj, scene, *, depsgraph=None, progress=None):
    """The baked colours (N, 4) float32 of ``obj`` and the messages for the user, without writing
    anything. What is lit is what Blender draws (see the module notes): ``depsgraph`` evaluates the
    modifiers, shape keys and transforms (default ``bpy.context.evaluated_depsgraph_get()``, so a
    script that moved the object, a lamp or the camera need not update the view layer first).
    Raises BakeError."""
    depsgraph = _checked(obj, scene, depsgraph)
    settings = obj.codim
    messages = quality.notes(obj, scene)
    try:
        drawn, local = gather.drawn(obj, scene, depsgraph)
        lit = subject.subject(obj, deformed=drawn is not None)
        geometry = gather.geometry(obj, lit, depsgraph, drawn, local)
        if settings.space == "AMBIENT":
            messages += reports.lit_in_n_space(
                obj,
                geometry.n,
                deformation_ignored=drawn is not None and lit.frames == subject.ANALYTIC,
                fur_unconditioned=_fur_like(obj) and geometry.fur is None and geometry.n > 3,
            )
        lights, view, default_light = _lights_and_view(obj, scene, geometry, depsgraph)
        if default_light:
            messages.append(scene_data.DEFAULT_LIGHT)
        if geometry.off_surface:
            messages.append(reports.off_surface(obj, geometry.off_surface))
        rgba = shading.shade(
            geometry.points,
            geometry.basis,
            _material(settings),
            lights,
            frame_is_normal=geometry.is_normal,
            exponent=exponent(settings, geometry.k, geometry.n),
            progress=progress,
            **view,
            **_conditioning(obj, lit, geometry, depsgraph),
        )
    except BakeError:
        raise
    except ValueError as error:
        raise BakeError(reports.engine_error(obj, error)) from error
    return rgba, messages


def _fur_like(obj):
    """Whether ``obj`` is hair with root normals (Codim's fur, or converted particle hair)."""
    return obj.type == "CURVES" and ndstore.ROOT_NORMAL in obj.data.attributes


def _checked(obj, scene, depsgraph):
    """The depsgraph a bake of ``obj`` reads (in 'PROJECTED' space the scene's, evaluated now, when
    none is given and there is a view layer); raises BakeError for what a bake refuses."""
    if not bakeable(obj):
        raise BakeError(reports.not_bakeable(obj))
    if depsgraph is None and obj.codim.space == "PROJECTED":
        try:  # the object, its lamps and the camera where they are now, not where last drawn
            depsgraph = scene_data.depsgraph(scene)
        except (RuntimeError, ReferenceError, AttributeError, TypeError, IndexError):
            depsgraph = None  # no view layer to evaluate: the transforms as last evaluated
    reason = checks.refusal(obj)
    if reason is not None:
        raise BakeError(reason)
    settings = obj.codim
    if settings.space == "PROJECTED" and scene.camera is None:
        term = scene_data.needs_view(settings, _fur_like(obj) and ndstore.COAT_DEPTH in obj.data.attributes)
        if term is not None:
            raise BakeError(reports.needs_camera(obj, term))
    return depsgraph


def _lights_and_view(obj, scene, geometry, depsgraph):
    """(lights, the view's keyword arguments for ``shading.shade``, whether the default light is
    used): in 'AMBIENT' space the n-D light and eye, else the scene's lamps (positional ones aimed
    from the centre of the object's box) and camera."""
    if obj.codim.space == "AMBIENT":
        return [gather.nd_light(obj, scene, geometry.n)], gather.nd_view(obj, geometry.n), False
    centre = geometry.box_centre() if scene_data.has_positional(scene) else (0.0, 0.0, 0.0)
    lights, default = scene_data.scene_lights(scene, centre, depsgraph)
    return lights, scene_data.scene_view(scene, depsgraph) or {}, default


def _conditioning(obj, lit, geometry, depsgraph):
    """The keyword arguments of ``shading.shade`` that condition and attenuate: a surface of
    codimension 1 with Self-Shadowing on is lit one-sided by its outward normal, clamp(n . l) (the
    paper's Illustration 2 B); fur by its root normals and, with a coat density, its coat depths."""
    settings = obj.codim
    kwargs = {}
    if lit.kind == subject.SURFACE and (geometry.k, geometry.n) == (2, 3) and geometry.is_normal and settings.condition:
        outward = geometry.outward
        if outward is None:
            outward = gather.outward(obj, geometry.basis, settings.space, depsgraph)
        kwargs.update(surface_normal=outward, condition=True, one_sided=True)
    if geometry.fur is not None:
        normal, depth = geometry.fur
        kwargs.update(surface_normal=normal, condition=bool(settings.condition))
        if depth is not None and settings.density > 0:
            kwargs.update(height=depth, density=float(settings.density))
    return kwargs


def bake_object(obj, scene, *, depsgraph=None, progress=None):
    """Bake ``obj`` under ``scene``'s lights (or the n-D light), write ``codim_shading`` and make
    the display material show it. ``progress(done_points, total_points)`` is called while shading.
    Returns the number of points baked; raises BakeError leaving the object untouched."""
    prepared = _prepare(obj)
    baked = bake_write.Baked(obj, *compute(obj, scene, depsgraph=depsgraph, progress=progress))
    for chosen in _one_per_data([baked], scene, depsgraph):
        bake_write.write_local(chosen)
    materials.use_standard_view(scene)
    if prepared:
        obj.codim.note = prepared[0]
    return len(baked.rgba)


def _prepare(obj):
    """What a bake repairs before it reads ``obj``: points joined into an n-D object get n-D
    coordinates (``joins.embed_joined``). Returns the messages for the user."""
    return [obj.codim.note] if joins.embed_joined(obj) else []


def _one_per_data(results, scene, depsgraph=None):
    """The :class:`bake_write.Baked` of ``results`` to write, one per mesh or curves data (linked duplicates
    share theirs): the colours of one not shaded live, when there is one. Raises BakeError (see
    ``checks.shared_refusal``) when another object of ``scene`` not shaded live draws that data
    with other colours (computed for objects not in ``results``)."""
    groups = {}
    for baked in results:
        groups.setdefault((baked.obj.type, baked.obj.data.name_full), []).append(baked)  # meshes and curves share names
    chosen = []
    for group in groups.values():
        unlit = [b for b in group if not codim_modifiers.is_live(b.obj)]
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


@contextlib.contextmanager
def _notes_kept_on_error(objects):
    """Reading frames may leave a note on an object (``lighting_frames.nd_frames``): when the bake is refused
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
            summary.messages.append(reports.skipped(obj))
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

            results.append(bake_write.Baked(obj, *compute(obj, scene, progress=report)))
            done += size
        written = _one_per_data(results, scene)
    for baked in written:
        bake_write.write_local(baked)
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
            self.report({"ERROR"}, reports.NOTHING_SELECTED)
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
        self.report({"INFO"}, reports.summary(summary.objects, summary.points, summary.seconds))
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
