# SPDX-License-Identifier: GPL-3.0-or-later
"""What an object is lit as, decided once for the bake and for live shading alike: :func:`subject`
gives a :class:`Subject` (its kind of geometry, the space it is lit in, where its frames come from,
where fibres find their root normals), and both paths act on it, so what the bake colours and what
the live modifier colours are the same thing. One fact differs between the two callers: whether
what Blender draws differs from the object's data. The bake evaluates the object and passes the
exact answer (the drawn points differ from the data's; :func:`may_deform`, a modifier, shape keys
or a deforming parent, is its cheap first look), so a modifier that moves nothing keeps the data's
path; live shading asks for the undeformed subject (what the object has) and its group makes the
same comparison on the points it receives (``shading_reads.as_data``). Everything else, given
that fact, is one rule: analytic frames while a Codim object is drawn as its data (and, in
3-space, was not edited: ``ndstore.edited``), the kept polyline tangents of hair drawn as its
data, else the frames of what is drawn; stored root normals for Codim fur drawn as its data,
else the attached surface's normals sampled at each strand's ``surface_uv_coordinate``
(Blender's own hair, deformed fur), else stored, else none.
"""

from dataclasses import dataclass

from . import codim_modifiers, ndstore
from . import objects as blender_objects

SURFACE, FIBRE = "SURFACE", "FIBRE"
"""Kinds of geometry: a mesh with faces (k = 2, normals), curves or loose edges (k = 1, tangents)."""

ANALYTIC, KEPT, DISCRETE = "ANALYTIC", "KEPT", "DISCRETE"
"""Where frames come from: Codim's analytic n-D derivatives (pushed forward in 3-space); the
polyline tangents of hair drawn as its data, which live keeps as ``ndstore.TANGENT``; the frames
of what is drawn (vertex normals, polyline or edge tangents computed from the drawn points)."""

ROOT_NONE, ROOT_STORED, ROOT_SURFACE = 0, 1, 2
"""Where fibres find their root normals (the Shading group's "Root Normals" input): none (plain
fibres), stored at growth (Codim fur drawn as its data), sampled on the attached surface."""


@dataclass(frozen=True)
class Subject:
    """What an object is lit as. ``kind`` :data:`SURFACE` or :data:`FIBRE`; ``wire`` a mesh of
    loose edges (a fibre); ``space`` 'PROJECTED' (as drawn, in world space) or 'AMBIENT' (its own
    coordinates); ``n`` the dimension of that space; ``codim`` whether it has n-D data for it;
    ``fur`` whether it stores root normals (``ndstore.ROOT_NORMAL``); ``deformed`` whether what is
    drawn differs from its data; ``frames`` :data:`ANALYTIC`, :data:`KEPT` or :data:`DISCRETE`;
    ``roots`` ``ROOT_NONE``, ``ROOT_STORED`` or ``ROOT_SURFACE``."""

    kind: str
    wire: bool
    space: str
    n: int
    codim: bool
    fur: bool
    deformed: bool
    frames: str
    roots: int

    @property
    def world(self):
        """Whether it is lit in world space (its transform applied), not in its own coordinates."""
        return self.space == "PROJECTED"


def is_wire(obj):
    """Whether ``obj`` is a mesh of loose edges only (no faces): lit as curves, k = 1."""
    return obj.type == "MESH" and not len(obj.data.polygons) and len(obj.data.edges) > 0


def deforming_modifiers(obj):
    """The modifiers of ``obj`` that may change what it draws: enabled in the viewport or in
    renders, except Codim's own live-shading modifier and its View modifier (which draws the n-D
    data as Codim projects it: ``view_projection.drawn_positions``)."""
    return [
        m
        for m in obj.modifiers
        if (m.show_viewport or m.show_render)
        and not codim_modifiers.is_live_modifier(m)
        and not codim_modifiers.is_view_modifier(m)
    ]


def what_changes(obj):
    """Which of ``obj``'s modifiers change what it draws, as the subject of a sentence ("its
    modifier 'Subdivision' changes", "its modifiers 'A', 'B' change", "what it draws changes")."""
    modifiers = deforming_modifiers(obj)
    names = ", ".join(f"'{m.name}'" for m in modifiers)
    if not modifiers:
        return "what it draws changes"
    return f"its modifier {names} changes" if len(modifiers) == 1 else f"its modifiers {names} change"


def may_deform(obj):
    """Whether ``obj`` may draw points other than its data's: modifiers, shape keys or a
    deforming parent (Blender's virtual Armature and Lattice modifiers). Cheap: no evaluation."""
    if deforming_modifiers(obj):
        return True
    keys = getattr(obj.data, "shape_keys", None)
    if keys is not None and len(keys.key_blocks):
        return True
    parent = obj.parent
    return parent is not None and obj.parent_type in {"ARMATURE", "LATTICE"} and parent.type in {"ARMATURE", "LATTICE"}


def _surface(obj):
    surface = getattr(obj.data, "surface", None) if obj.type == "CURVES" else None
    return surface if surface is not None and surface.type == "MESH" else None


def subject(obj, *, deformed=None, space=None):
    """The :class:`Subject` of ``obj`` (a mesh or hair curves object) lit in ``space`` (default its
    ``Object.codim.space``). ``deformed``: whether what is drawn differs from its data, when the
    caller knows (the bake, after evaluating); None: :func:`may_deform`."""
    settings = obj.codim
    space = settings.space if space is None else space
    if deformed is None:
        deformed = may_deform(obj)
    wire = is_wire(obj)
    kind = SURFACE if obj.type == "MESH" and not wire else FIBRE
    codim = blender_objects.is_codim(obj) and ndstore.has_nd(obj.data, settings.ambient_dimension)
    fur = obj.type == "CURVES" and ndstore.ROOT_NORMAL in obj.data.attributes
    n = settings.ambient_dimension if codim else 3
    if wire:
        analytic = False
    elif space == "AMBIENT":  # its own coordinates, also deformed, as its View lights it (the bake
        analytic = codim and not (fur and n == 3)  # says the deformation is not lit)
    else:  # a Codim object of 3-space whose points were edited: what is drawn (edit_moves)
        analytic = codim and not fur and not deformed and not (n == 3 and ndstore.edited(obj.data))
    if analytic:
        frames = ANALYTIC
    elif obj.type == "CURVES" and not deformed:
        frames = KEPT
    else:
        frames = DISCRETE
    if obj.type != "CURVES" or (analytic and n > 3):  # n-D fur: its root normals are 3-D
        roots = ROOT_NONE
    elif fur and not deformed:
        roots = ROOT_STORED
    elif _surface(obj) is not None:
        roots = ROOT_SURFACE
    else:
        roots = ROOT_STORED if fur else ROOT_NONE
    return Subject(kind, wire, space, n, codim, fur, deformed, frames, roots)
