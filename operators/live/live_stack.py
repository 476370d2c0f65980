# SPDX-License-Identifier: GPL-3.0-or-later
"""The order of the modifier stack live shading needs: Codim's Shading last, so it shades what is
drawn, and Codim's View first. After the user adds a modifier (Blender adds it last),
:func:`keep_order` puts them back; a stack the user reorders by hand is left as it is, and the
panel offers ``codim.live_move_last`` (:class:`CODIM_OT_live_move_last`) while the Shading modifier
is not last.
"""

import bpy

from ..data import codim_modifiers


def is_last(obj):
    """Whether the live modifier is the last one of the stack (what it shades is what is drawn)."""
    mod = codim_modifiers.live_modifier(obj)
    return mod is None or obj.modifiers[-1] == mod


def move_last(obj):
    mod = codim_modifiers.live_modifier(obj)
    if mod is not None and not is_last(obj):
        obj.modifiers.move(list(obj.modifiers).index(mod), len(obj.modifiers) - 1)


def _seen(obj):
    """The ``persistent_uid`` of each modifier of ``obj`` when Codim last looked, or None (never):
    kept with the object (``Object.codim.modifiers_seen``), so a file opened, an append and a
    scene's Full Copy know them too."""
    text = obj.codim.modifiers_seen
    return frozenset(int(uid) for uid in text.split()) if text else None


def _remember_stack(obj):
    text = " ".join(str(uid) for uid in sorted(m.persistent_uid for m in obj.modifiers))
    if obj.codim.modifiers_seen != text:
        obj.codim.modifiers_seen = text


def remember_stacks(objects):
    """Remember the stacks of ``objects`` Codim never looked at (a file of an older version just
    opened: what it holds was not added, and the next modifier the user adds is)."""
    for obj in objects:
        if obj.library is None and _seen(obj) is None:
            _remember_stack(obj)


def keep_order(obj):
    """After the user added a modifier to the live ``obj`` (Blender adds it last, after Codim's
    Shading, where it would change what is drawn after it was lit): Codim's Shading last again, and
    its View first. A stack the user reorders without adding is left as it is (the panel says when
    Codim's Shading is not last, with the button). Returns whether it moved a modifier."""
    before = _seen(obj)
    _remember_stack(obj)
    if before is None or _seen(obj) <= before:
        return False
    moved = not is_last(obj)
    move_last(obj)
    view = codim_modifiers.view_modifier(obj)
    if view is not None and obj.modifiers[0] != view:
        obj.modifiers.move(list(obj.modifiers).index(view), 0)
        moved = True
    return moved


class CODIM_OT_live_move_last(bpy.types.Operator):
    """Move the Codim Shading modifier to the end of the stack, so it shades what Blender draws"""

    bl_idname = "codim.live_move_last"
    bl_label = "Move Codim Shading Last"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = getattr(context, "active_object", None)
        return codim_modifiers.is_live(obj) and not is_last(obj)

    def execute(self, context):
        move_last(context.active_object)
        return {"FINISHED"}


classes = (CODIM_OT_live_move_last,)


register, unregister = bpy.utils.register_classes_factory(classes)
