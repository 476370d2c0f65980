# SPDX-License-Identifier: GPL-3.0-or-later
"""Why an object cannot be shaded live and what its live shading does not do as the bake would, as
sentences for the panel. :func:`why_not_live` refuses what is not a mesh or hair curves, what is
linked from a library, a k or n that does not describe the data, a mesh without faces, and an
object lit in n-space that is neither a Codim n-D object nor a Codim object of 3-space lit in its
own space (those are lit by their View modifier, whose colour the live modifier's "n-Space" input
keeps). :func:`problems`
names an object lit live by one scene's lamps in several scenes or from a library, lamps of
collection instances (they light the bake, not Live), modifiers that change what is drawn of an
object lit in n-space, and a view-dependent term without a camera.
"""

from ..data import codim_modifiers, ndstore, scene_data, subject
from ..view import nd_objects
from .live_group import lit_by

AMBIENT_NOTE = (
    "lit in n-space, its own: Live lights Codim's objects there and others in the scene's 3-space; "
    "bake it (or use Auto Re-Bake), or set Lit In to 3-Space"
)


def why_not_live(obj):
    """Why ``obj`` cannot be live (a sentence for the panel), or None when it can."""
    if obj is None or obj.type not in {"MESH", "CURVES"}:
        return "Live shading lights mesh and hair curves objects"
    if obj.library is not None or obj.data.library is not None:
        return "linked from a library: make a Library Override to shade it live"
    reason = nd_objects.dimension_refusal(obj)
    if reason is not None:
        return reason
    if obj.codim.space == "AMBIENT" and not (nd_objects.needs_view(obj) or nd_objects.lit_in_own_space(obj)):
        return AMBIENT_NOTE
    if obj.type == "MESH" and not len(obj.data.polygons):
        return "a mesh without faces: Live shades surfaces; bake it (loose edges are lit as curves)"
    return None


def problems(obj, scene):
    """What live shading of ``obj`` does not do as the bake would in ``scene``, as sentences for
    the panel (none for an object that is not live, or lit in n-space, where each scene's n-D light
    lights it): an object in several scenes, or linked from a library, is lit live by one scene's
    lamps (named) in all of them; lamps of collection instances light the bake, not Live; a term
    that needs a view, without a camera (the bake refuses it)."""
    mod = codim_modifiers.live_modifier(obj) if obj is not None else None
    if mod is None:
        return []
    found = []
    lamps_of = lit_by(mod) if mod.node_group is not None else scene
    lit = lamps_of or scene
    if obj.codim.space == "PROJECTED":
        if lamps_of is None:
            where = f" of '{obj.library.filepath}'" if obj.library is not None else ""
            tagged = mod.node_group.get(ndstore.LIVE_SCENE, "") or "another file"
            found.append(
                f"Live lights it with the lamps of scene '{tagged}'{where}, not of '{scene.name}': "
                "bake it here, or make it local (Object > Relations > Make Local)"
            )
        elif lamps_of != scene or len(obj.users_scene) > 1:
            others = ", ".join(f"'{s.name}'" for s in sorted(obj.users_scene, key=lambda s: s.name) if s != lamps_of)
            found.append(
                f"In scenes {others} too, Live lights it with the lamps of '{lamps_of.name}' (the camera is "
                "each scene's own): bake it there, or give each scene its own copy"
            )
    rigs = scene_data.lamp_instancers(lit)
    if rigs:
        names = ", ".join(f"'{o.name}'" for o in rigs)
        found.append(
            f"The lamps of collection instance {names} light the bake, not Live: "
            "Object > Apply > Make Instances Real to light it live"
        )
    if obj.codim.space == "AMBIENT" and subject.may_deform(obj):
        found.append(
            f"Lit in n-space from its n-D coordinates (as the bake lights it): {subject.what_changes(obj)} "
            "what is drawn, which is not lit; set Lit In to 3-Space to light what is drawn"
        )
    if scene.camera is None and obj.codim.space == "PROJECTED":
        attributes = obj.data.attributes
        coat = obj.type == "CURVES" and ndstore.ROOT_NORMAL in attributes and ndstore.COAT_DEPTH in attributes
        term = scene_data.needs_view(obj.codim, coat)
        if term is not None:
            found.append(f"{term} needs a view: add a camera (Add > Camera) or set {term} to 0")
    return found
