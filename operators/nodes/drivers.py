# SPDX-License-Identifier: GPL-3.0-or-later
"""Drivers Codim makes, all evaluated by Blender without Python: a plain driver (one variable, the
identity) keeps a node socket, modifier input or property equal to an RNA property
(:func:`plain_driver`; :class:`Driven` is the constant the node builder drives so), an expression
driver (:func:`expression_driver`) keeps one equal to a simple expression of several; both pass
their value through an identity F-curve (:func:`make_identity`), since Blender 5 gives a new driver
keys that snap values near 0 and 1. :func:`repair_drivers` makes identity the drivers of files saved
before that; :func:`reads_scene` tells a driver variable that reads a scene's property."""

from dataclasses import dataclass


@dataclass(frozen=True)
class Driven:
    """A constant kept equal to ``id.path`` (``index`` for one component of an array) by a driver."""

    id_type: str
    id: object
    path: str
    default: object
    index: int = -1


ACTIVE_SCENE = "ACTIVE_SCENE"
"""``plain_driver``'s id type for the scene being evaluated (a Context Property variable, Blender
3.6 and newer): the driver names no scene, so each scene that draws the owner gives its own value,
and appending the owner brings no scene along."""


def plain_driver(owner, path, index, id_type, source, source_path):
    """A driver (no Python) keeping ``owner``'s ``path`` (component ``index``, or None) equal to
    ``source``'s ``source_path`` (with ``id_type`` :data:`ACTIVE_SCENE`: the evaluated scene's, no
    ``source``), through an identity F-curve: Blender 5 gives a new driver the keys (0, 0) and
    (1, 1), which snap values within 1e-4 of them (:func:`make_identity`)."""
    owner.driver_remove(path, -1 if index is None else index)
    fcurve = owner.driver_add(path) if index is None else owner.driver_add(path, index)
    make_identity(fcurve)
    driver = fcurve.driver
    driver.type = "AVERAGE"
    variable = driver.variables.new()
    target = variable.targets[0]
    if id_type == ACTIVE_SCENE:
        variable.type = "CONTEXT_PROP"
        target.context_property = ACTIVE_SCENE
    else:
        variable.type = "SINGLE_PROP"
        target.id_type = id_type
        target.id = source
    target.data_path = source_path
    return fcurve


def reads_scene(variable, path_prefix=""):
    """Whether a driver variable reads a scene's ``path_prefix...``: a scene it names, or the
    evaluated one (:data:`ACTIVE_SCENE`)."""
    target = variable.targets[0]
    if not target.data_path.startswith(path_prefix):
        return False
    if variable.type == "CONTEXT_PROP":
        return target.context_property == ACTIVE_SCENE
    return variable.type == "SINGLE_PROP" and target.id_type == "SCENE"


def expression_driver(owner, path, index, expression, variables):
    """A driver keeping ``owner``'s ``path`` (component ``index``, or None) equal to ``expression``
    of ``variables`` ((name, id type, id, data path) each), through an identity F-curve. The
    expression must be a simple one (arithmetic, comparisons, ``a if c else b``, min, max), which
    Blender evaluates without Python, so it plays where scripts may not run."""
    owner.driver_remove(path, -1 if index is None else index)
    fcurve = owner.driver_add(path) if index is None else owner.driver_add(path, index)
    make_identity(fcurve)
    driver = fcurve.driver
    driver.type = "SCRIPTED"
    for name, id_type, source, source_path in variables:
        variable = driver.variables.new()
        variable.name = name
        variable.type = "SINGLE_PROP"
        variable.targets[0].id_type = id_type
        variable.targets[0].id = source
        variable.targets[0].data_path = source_path
    driver.expression = expression
    return fcurve


def make_identity(fcurve):
    """Make a driver's F-curve pass its driver's value through exactly: no keys (Blender 5's
    default (0, 0), (1, 1) return exactly 0 for values within 1e-4 of 0), only a new Generator
    modifier (the identity polynomial 0 + 1 x, what Blender 4 gives a new driver)."""
    fcurve.keyframe_points.clear()
    for modifier in list(fcurve.modifiers):
        fcurve.modifiers.remove(modifier)
    fcurve.modifiers.new("GENERATOR")


def has_default_keys(fcurve):
    """Whether a driver's F-curve maps its value through Blender 5's default keys (0, 0), (1, 1)
    and nothing else (a driver Codim made before :func:`make_identity`)."""
    points = [tuple(point.co) for point in fcurve.keyframe_points]
    return points == [(0.0, 0.0), (1.0, 1.0)] and not len(fcurve.modifiers)


def repair_drivers(owner, prefix=""):
    """Make identity (:func:`make_identity`) ``owner``'s plain drivers on paths starting with
    ``prefix`` that still map through Blender 5's default keys (made by Codim before it cleared
    them, in files saved then). Returns how many it repaired."""
    anim = getattr(owner, "animation_data", None)
    repaired = 0
    for fcurve in anim.drivers if anim is not None else ():
        driver = fcurve.driver
        plain = driver.type == "AVERAGE" and len(driver.variables) == 1
        plain = plain and driver.variables[0].type in {"SINGLE_PROP", "CONTEXT_PROP"}
        settings = [v.targets[0].data_path.startswith('["codim_') for v in driver.variables]
        plain = plain or (driver.type == "SCRIPTED" and bool(settings) and all(settings))  # p's expression
        if plain and fcurve.data_path.startswith(prefix) and has_default_keys(fcurve):
            make_identity(fcurve)
            repaired += 1
    return repaired
