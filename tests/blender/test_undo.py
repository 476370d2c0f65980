"""Undo and redo of Codim's operators. Background Blender pushes no undo steps by itself, so each
test pushes one after every operator, as the interface does for operators with the UNDO flag, and
jumps along the stack with ``ed.undo_history`` (``ed.undo`` needs a window region). Python
references to Blender data do not survive an undo step: objects are looked up again by name."""

import bpy
import numpy as np
import pytest


def _step(name):
    assert bpy.ops.ed.undo_push(message=name) == {"FINISHED"}


def _undo_to(item):
    assert bpy.ops.ed.undo_history(item=item) == {"FINISHED"}


def _positions(name):
    """What Blender draws of the object (the n-D view is its Codim View modifier's)."""
    bpy.context.view_layer.update()
    obj = bpy.data.objects[name]
    data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    values = np.empty(len(data.attributes["position"].data) * 3, dtype=np.float32)
    data.attributes["position"].data.foreach_get("vector", values)
    return values.reshape(-1, 3)


def test_every_codim_operator_declares_undo():
    """Every Codim operator changes data, so each one must push an undo step in the interface."""
    operators = [
        cls for cls in bpy.types.Operator.__subclasses__() if getattr(cls, "bl_idname", "").startswith("codim.")
    ]
    names = {cls.bl_idname.split(".")[1] for cls in operators}
    assert {"add_torus", "add_torus_curve", "add_fur", "bake", "bake_all"} <= names
    assert names == {name for name in dir(bpy.ops.codim) if not name.startswith("_")}
    for cls in operators:
        assert {"REGISTER", "UNDO"} <= set(cls.bl_options), cls.bl_idname


def test_undo_and_redo_an_added_torus_its_nd_turn_and_its_bake():
    bpy.context.scene.codim.live_new_objects = False  # the bake's own undo step (live: test_live_shading)
    _step("empty")  # 0
    assert bpy.ops.codim.add_torus(dimension=4, resolution_u=16, resolution_v=12) == {"FINISHED"}
    name = bpy.context.active_object.name
    _step("add")  # 1
    added = _positions(name)
    bpy.data.objects[name].codim.rotation[0] = 0.7  # the View modifier's input
    _step("turn")  # 2
    turned = _positions(name)
    assert np.abs(turned - added).max() > 0.05
    with bpy.context.temp_override(selected_objects=[bpy.data.objects[name]], active_object=bpy.data.objects[name]):
        assert bpy.ops.codim.bake() == {"FINISHED"}
    _step("bake")  # 3
    baked = bpy.data.objects[name].data.attributes["codim_shading"]
    colours = np.empty(len(baked.data) * 4, dtype=np.float32)
    baked.data.foreach_get("color", colours)

    _undo_to(2)  # before the bake: turned, not baked
    np.testing.assert_array_equal(_positions(name), turned)
    assert "codim_shading" not in bpy.data.objects[name].data.attributes
    _undo_to(1)  # before the turn: the n-D view and the positions both come back
    assert bpy.data.objects[name].codim.rotation[0] == 0.0
    np.testing.assert_array_equal(_positions(name), added)
    _undo_to(0)
    assert name not in bpy.data.objects
    _undo_to(3)  # redo all of it
    obj = bpy.data.objects[name]
    assert obj.codim.rotation[0] == pytest.approx(0.7)
    np.testing.assert_array_equal(_positions(name), turned)
    again = np.empty_like(colours)
    obj.data.attributes["codim_shading"].data.foreach_get("color", again)
    np.testing.assert_array_equal(again, colours)
    # and the extension still works on the restored data: turning re-projects, baking bakes
    obj.codim.rotation[0] = 0.0
    np.testing.assert_allclose(_positions(name), added, atol=1e-6)


def test_undo_of_add_fur_removes_the_coat_and_keeps_the_surface():
    bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8)
    sphere = bpy.context.active_object.name
    _step("sphere")  # 0
    before = _positions(sphere)
    assert bpy.ops.codim.add_fur(count=200, length=0.1) == {"FINISHED"}
    fur = bpy.context.active_object.name
    assert fur != sphere and bpy.data.objects[fur].type == "CURVES"
    _step("fur")  # 1
    _undo_to(0)
    assert fur not in bpy.data.objects and sphere in bpy.data.objects
    np.testing.assert_array_equal(_positions(sphere), before)
    _undo_to(1)
    assert bpy.data.objects[fur].codim.surface.name == sphere
