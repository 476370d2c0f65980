# SPDX-License-Identifier: GPL-3.0-or-later
"""What a bake tells the user, apart from what it computes: the sentences of a refused bake
(``bake.BakeError``: an object that cannot be baked, a term that needs a camera, an engine error
named after its object), the notes a finished bake adds (an object lit in n-space whose 3D
deformation is not lit, n-D fur that is neither conditioned nor attenuated, strands whose roots are
on no face of the surface's UV map, an object skipped) and the operator's one-line summary. Each
sentence names its object once, in quotes, first.
"""


def not_bakeable(obj):
    """Why ``obj`` (anything) cannot be baked at all."""
    return (
        f"'{getattr(obj, 'name', obj)}' cannot be baked: Codim bakes mesh and hair curves objects "
        "with at least one point"
    )


def skipped(obj):
    """The note for an object a bake of several skips."""
    return f"'{obj.name}' skipped: Codim bakes mesh and hair curves objects"


def needs_camera(obj, term):
    """The refusal of a bake in 3-space without a camera when ``term`` ('Specular', ...) needs a view."""
    return f"'{obj.name}': {term} needs a view: add a camera (Add > Camera) or set {term} to 0"


def engine_error(obj, error):
    """The refusal for a ValueError ``error`` raised while reading or shading ``obj``, naming it once."""
    text = str(error)
    return text if text.startswith(f"'{obj.name}'") else f"'{obj.name}': {text}"


def lit_in_n_space(obj, n, *, deformation_ignored, fur_unconditioned):
    """The notes for ``obj`` lit in n-space ('AMBIENT'): the deformation its modifiers or shape keys
    draw in 3-space is not lit (``deformation_ignored``), and fur with 3-D root normals is neither
    conditioned nor attenuated (``fur_unconditioned``)."""
    notes = []
    if deformation_ignored:
        notes.append(
            f"'{obj.name}': lit in {n}-space from its n-D coordinates: the deformation its "
            "modifiers or shape keys draw in 3-space is not lit"
        )
    if fur_unconditioned:
        notes.append(
            f"'{obj.name}': fur lit in {n}-space is not conditioned or attenuated "
            "(its root normals are 3-D): Self-Shadowing and Coat Density act when it is "
            "lit in 3-Space"
        )
    return notes


def off_surface(obj, strands):
    """The note for ``strands`` (> 0) of fur ``obj`` whose roots are on no face of its surface's UV map."""
    plural = "s have roots" if strands != 1 else " has its root"
    return (
        f"'{obj.name}': {strands:,} strand{plural} "
        f"on no face of the UV map '{obj.data.surface_uv_map or 'UVMap'}' of its surface "
        f"'{obj.data.surface.name}': they are lit by the ambient term only, as live shading lights them"
    )


NOTHING_SELECTED = "Nothing to bake: select a mesh or hair curves object"


def summary(objects, points, seconds):
    """The operator's line once a bake of ``objects`` objects and ``points`` points is done."""
    plural = "s" if objects != 1 else ""
    return f"Baked {objects} object{plural}, {points:,} points in {seconds:.2f} s"
