# SPDX-License-Identifier: GPL-3.0-or-later
"""The bake-time quality check: :func:`notes` compares how an object was sampled with what the
scene's quality preset (``Scene.codim.quality``, numbers in ``codim_addon.presets``, measured by
benchmarks/accuracy.py) asks for its kind and material, and returns a short note for each object
that is coarser, saying what may go wrong (highlights breaking up, steps along a curve, bands in a
coat). Surfaces and curves are recognised by the ``codim_sampling`` tag the Add operators leave
(``ndstore.SAMPLING``); fur by its kind and points per strand. Objects Codim did not sample (imported
or hand-made meshes) get no note. Reads only counts and settings; no per-element work.
"""

from ...codim_addon import presets
from . import ndstore

_SURFACE_RISK = "shading may show facets"
_HIGHLIGHT_RISK = "highlights may break up"


def _quality(scene):
    return presets.preset(getattr(scene.codim, "quality", "PREVIEW"))


def _shininess(obj):
    """Shininess the preset is looked up with: 0 when the object has no specular term."""
    return float(obj.codim.shininess) if obj.codim.k_specular > 0.0 else 0.0


def _surface_note(obj, sampling, quality):
    shininess = _shininess(obj) if sampling == "sphere" else 0.0
    required = presets.surface_resolution(sampling, quality.name, shininess)
    resolution = tuple(int(x) for x in obj.get(ndstore.RESOLUTION, ()))[:2]
    vertices = len(obj.data.vertices) if obj.type == "MESH" else 0
    what = f" for shininess {shininess:g}" if shininess else ""
    risk = _HIGHLIGHT_RISK if shininess else _SURFACE_RISK
    if len(resolution) == 2 and presets.vertex_count(sampling, resolution) == vertices:
        if not presets.coarser(resolution, required):
            return None
        return (
            f"'{obj.name}': {resolution[0]}x{resolution[1]} is coarser than the {quality.label} preset"
            f"{what} ({required[0]}x{required[1]}): {risk}"
        )
    needed = presets.vertex_count(sampling, required)  # edited since it was added: compare counts
    if vertices >= needed:
        return None
    return (
        f"'{obj.name}': {vertices:,} vertices is coarser than the {quality.label} preset{what} "
        f"({required[0]}x{required[1]}, {needed:,} vertices): {risk}"
    )


def _strands(obj):
    """(strands, points) of a curves object."""
    data = obj.data
    return len(data.curves), len(data.points)


def _curve_note(obj, quality):
    resolution = tuple(int(x) for x in obj.get(ndstore.RESOLUTION, (0, 1)))
    turns = resolution[1] if len(resolution) > 1 else 1
    _, points = _strands(obj)
    if points == resolution[0] + 1:  # a closed curve repeats its first point to draw closed
        points -= 1
    required = presets.curve_samples(quality.name, turns)
    if points >= required:
        return None
    return (
        f"'{obj.name}': {points:,} points ({points / turns:.0f} per turn) is coarser than the {quality.label} "
        f"preset ({required:,}, {quality.curve_per_turn} per turn): the colour along it may show steps"
    )


def _fibre_note(obj, quality):
    strands, points = _strands(obj)
    per = points // max(strands, 1)
    required = presets.fibre_samples(quality.name)
    if per >= required:
        return None
    return (
        f"'{obj.name}': {per} points per fibre is coarser than the {quality.label} preset ({required}): "
        f"the colour along the fibres may show steps near the poles"
    )


def _fur_note(obj, quality):
    density = float(obj.codim.density)
    if density <= 0.0:  # no attenuation: a straight strand's colour hardly changes along it
        return None
    if obj.codim.space == "AMBIENT" and obj.codim.ambient_dimension > 3:
        return None  # lit in n-space, fur is not attenuated at all: the bake says so, once

    strands, points = _strands(obj)
    segments = points // max(strands, 1) - 1
    required = presets.fur_segments(quality.name, density)
    if segments >= required:
        return None
    plural = "s" if segments != 1 else ""
    return (
        f"'{obj.name}': {segments} segment{plural} per strand is coarser than the {quality.label} preset for "
        f"coat density {density:g} ({required}): the darkening toward the roots may show bands"
    )


def notes(obj, scene) -> list:
    """Notes (strings) for ``obj`` when it is sampled more coarsely than ``scene``'s quality preset
    asks; an empty list when it is fine or Codim cannot tell."""
    quality = _quality(scene)
    sampling = obj.get(ndstore.SAMPLING)
    note = None
    if sampling in presets.SURFACES and obj.type == "MESH":
        note = _surface_note(obj, sampling, quality)
    elif obj.type == "CURVES":
        if sampling == "torus_curve":
            note = _curve_note(obj, quality)
        elif sampling == "meridian_fibres":
            note = _fibre_note(obj, quality)
        elif obj.codim.kind == "FUR":
            note = _fur_note(obj, quality)
    return [note] if note else []
