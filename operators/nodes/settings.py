# SPDX-License-Identifier: GPL-3.0-or-later
"""Where ``Object.codim``'s material settings live: custom properties of the object itself
(``codim_color``, ``codim_k_diffuse``, ... : ``ndstore.SETTING``), which every Blender keys, plays,
saves, undoes, copies and appends with the object whether it is live, baked or neither; the live
modifiers' inputs ("Codim Shading"'s, and the "Codim View" modifier's n-space light) are driven by
them (``drivers.plain_driver``; the exponent p by a simple expression of Compensation and the
custom Exponent, which Blender evaluates without Python). So a key made on the setting, on the
custom property (the I key over the panel's field) or edited in the Dope Sheet or Graph Editor
plays live, in Codim and in a Blender without it, and the bake reads the same values at the same
frame (``Object.codim`` reads and writes them, :func:`accessors`). Keys made on
``codim.<setting>`` (scripts) are moved onto the custom properties (``view_nodes.migrate_animation``).
"""

from ...codim_addon import model
from ..data import modifier_inputs, ndstore
from . import drivers

COMPENSATIONS = ("NONE", "AUTO", "CUSTOM")
"""Compensation as the custom property keeps it: its index here (an enum keys as an integer)."""

INPUTS = {
    "color": "Color",
    "k_ambient": "Ambient",
    "k_diffuse": "Diffuse",
    "k_specular": "Specular",
    "shininess": "Shininess",
    "specular_color": "Specular Color",
    "condition": "Self-Shadowing",
    "density": "Density",
    "compensation": None,  # with the exponent, the "Exponent" input p
    "exponent": None,
}
"""Each setting kept as a custom property, and the modifiers' input it drives."""
EXPONENT = "Exponent"
ANIMATABLE = tuple(INPUTS)


def key(name):
    """The custom property of the object that keeps the setting ``name``."""
    return ndstore.SETTING.format(name)


def _rna(group, name):
    return group.bl_rna.properties[name]


def _default(group, name):
    rna = _rna(group, name)
    if rna.type == "ENUM":
        return COMPENSATIONS.index(rna.default)
    if getattr(rna, "array_length", 0):
        return [float(c) for c in rna.default_array]
    return rna.default


def _convert(rna, value):
    if rna.type == "ENUM":
        return int(value)
    if rna.type == "BOOLEAN":
        return bool(value)
    if getattr(rna, "array_length", 0):
        return [float(c) for c in value]
    return float(value)


def _clamp(rna, value):
    """``value`` within the setting's hard range, as Blender keeps a stored property's."""
    if rna.type not in {"FLOAT", "INT"}:
        return value
    if isinstance(value, list):
        return [min(max(c, rna.hard_min), rna.hard_max) for c in value]
    return min(max(value, rna.hard_min), rna.hard_max)


def value(obj, name):
    """The setting ``name`` of ``obj``: its custom property, else what an older file kept in
    ``Object.codim`` (``ndstore.saved``), else the default."""
    stored = obj.get(key(name))
    if stored is None:
        stored = ndstore.saved(obj.codim, name, _default(obj.codim, name))
    return _convert(_rna(obj.codim, name), stored.to_list() if hasattr(stored, "to_list") else stored)


def ensure(obj, name, current=None):
    """``obj``'s custom property for ``name`` (made with the setting's range and tooltip when
    missing, holding ``current`` or the value the object has). Returns its key."""
    name_key = key(name)
    if name_key in obj:
        return name_key
    rna = _rna(obj.codim, name)
    obj[name_key] = value(obj, name) if current is None else current
    ui = {"description": f"Codim: {rna.description}"}
    if rna.type in {"FLOAT", "INT", "ENUM"}:
        if rna.type == "ENUM":
            ui.update(min=0, max=len(COMPENSATIONS) - 1)
        else:
            ui.update(min=rna.hard_min, max=rna.hard_max, soft_min=rna.soft_min, soft_max=rna.soft_max)
        if rna.subtype == "COLOR":
            ui["subtype"] = "COLOR"
    obj.id_properties_ui(name_key).update(**ui)
    try:  # library overrides may change it
        obj.property_overridable_library_set(f'["{name_key}"]', True)
    except (AttributeError, TypeError, RuntimeError):
        pass
    return name_key


def ensure_all(obj):
    for name in INPUTS:
        ensure(obj, name)


def accessors(name):
    """(get, set) of ``Object.codim.<name>`` kept in the object's custom property (:func:`value`,
    :func:`ensure`); an enum as its index in :data:`COMPENSATIONS`."""

    def get(self):
        return value(self.id_data, name)

    def set(self, new):
        obj = self.id_data
        rna = _rna(self, name)
        new = _clamp(rna, _convert(rna, new))
        if key(name) not in obj:
            ensure(obj, name, new)
        else:
            obj[key(name)] = new
        if not getattr(obj, "is_evaluated", False):  # animation writing an evaluated copy: nothing to tag
            obj.update_tag()

    return get, set


def exponent(compensation, custom, k, n):
    """p for a Compensation index and custom exponent (``model.diffuse_exponent``); 1 where k and
    n are no manifold (k >= n: refused elsewhere, never raised here)."""
    if not 1 <= k < n and compensation == 1:
        return 1.0
    return model.diffuse_exponent(COMPENSATIONS[int(compensation)], custom, k, n)


def exponent_expression(k, n):
    """The driver expression of p from Compensation ``c`` and the custom exponent ``e`` (a simple
    expression: Blender evaluates it without Python, as ``exponent`` computes it)."""
    auto = exponent(1, 1.0, k, n)
    return f"1.0 if c < 0.5 else ({auto!r} if c < 1.5 else max(e, 1e-06))"


def _identifiers(mod):
    tree = mod.node_group
    if tree is None:
        return {}
    return {
        item.name: item.identifier
        for item in tree.interface.items_tree
        if item.item_type == "SOCKET" and item.in_out == "INPUT" and item.socket_type != "NodeSocketGeometry"
    }


def _driven_by(fcurve, obj, paths):
    """Whether ``fcurve`` is a driver of ``obj``'s ``paths`` (made identity again when a file
    saved it mapped through Blender 5's default keys, ``drivers.make_identity``)."""
    driver = fcurve.driver if fcurve is not None else None
    if driver is None or len(driver.variables) != len(paths):
        return False
    targets = [v.targets[0] for v in driver.variables]
    if not all(t.id == obj and t.data_path == p for t, p in zip(targets, paths)):
        return False
    if drivers.has_default_keys(fcurve):
        drivers.make_identity(fcurve)
    return True


def _find(obj, path, index):
    anim = obj.animation_data
    return None if anim is None else anim.drivers.find(path, index=max(index or 0, 0))


def drive(obj, mod, k, n):
    """Drive ``mod``'s inputs that are material settings by ``obj``'s custom properties (made when
    missing), its "Exponent" by p(k, n) of its Compensation and Exponent. Drivers already there
    are kept. Returns whether one was made."""
    ids = _identifiers(mod)
    if not ids:
        return False
    ensure_all(obj)
    made = False
    for name, input_name in INPUTS.items():
        if input_name not in ids:
            continue
        path = modifier_inputs.path(mod, ids[input_name])
        size = len(value(obj, name)) if isinstance(value(obj, name), list) else 0
        for index in range(size) if size else (None,):
            source = f'["{key(name)}"]' + (f"[{index}]" if index is not None else "")
            fcurve = _find(obj, path, index)
            if not _driven_by(fcurve, obj, [source]):
                drivers.plain_driver(obj, path, index, "OBJECT", obj, source)
                made = True
            else:
                made = _revive(fcurve) or made
    if EXPONENT in ids:
        path = modifier_inputs.path(mod, ids[EXPONENT])
        fcurve = _find(obj, path, None)
        sources = [f'["{key("compensation")}"]', f'["{key("exponent")}"]']
        expression = exponent_expression(k, n)
        if not _driven_by(fcurve, obj, sources) or fcurve.driver.expression != expression:
            variables = (("c", "OBJECT", obj, sources[0]), ("e", "OBJECT", obj, sources[1]))
            drivers.expression_driver(obj, path, None, expression, variables)
            made = True
        else:
            made = _revive(fcurve) or made
    return made


def _revive(fcurve):
    """Let Blender evaluate ``fcurve``'s driver again when it stopped because its input was missing
    for a while (the modifier's group deleted, then rebuilt): Blender never retries a driver it
    found invalid. Returns whether it had stopped."""
    if fcurve.driver.is_valid:
        return False
    fcurve.driver.is_valid = True
    return True


def undrive(obj, mod):
    """Remove the drivers Codim put on ``mod``'s inputs (before the modifier goes, so no driver is
    left on a path that no longer exists)."""
    anim = obj.animation_data
    if anim is None:
        return
    prefix = f'modifiers["{modifier_inputs.bpy_escape(mod.name)}"]'
    for fcurve in [f for f in anim.drivers if f.data_path.startswith(prefix)]:
        anim.drivers.remove(fcurve)


def undrive_missing(obj):
    """Remove the drivers of ``obj``'s settings on inputs of modifiers that are gone (applied or
    removed by hand), which would otherwise be reported invalid on every evaluation."""
    anim = obj.animation_data
    if anim is None:
        return
    names = {f'modifiers["{modifier_inputs.bpy_escape(m.name)}"]' for m in obj.modifiers}
    for fcurve in list(anim.drivers):
        path = fcurve.data_path
        if not path.startswith("modifiers[") or path[: path.index('"]') + 2] in names:
            continue
        sources = [t.data_path for v in fcurve.driver.variables for t in v.targets]
        if sources and all(s.startswith(f'["{ndstore.SETTING.format("")}') for s in sources):
            anim.drivers.remove(fcurve)


def migrate_target(obj, fcurve):
    """(path, index) a key on ``codim.<setting>`` moves to (the custom property, made when
    missing), or None for other paths."""
    if not fcurve.data_path.startswith("codim."):
        return None
    name = fcurve.data_path[len("codim.") :]
    if name not in INPUTS:
        return None
    return f'["{ensure(obj, name)}"]', fcurve.array_index
