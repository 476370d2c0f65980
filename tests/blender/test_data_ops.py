"""Blender's data operations on Codim's n-D objects (issue 25): Join and Separate, Apply and Remove
of the View modifier, deleting its node group, Edit Mode, Live off after modifiers that change the
point count and on linked duplicates. Each either gives the right result (drawn where it was, the
n-D rotation kept, the group rebuilt, an edit that stays) or says clearly what happened; positions
are compared with Codim's projection (1e-5 relative), colours with a bake (1/255)."""

import bpy
import numpy as np

PRECISION = 1e-5
LEVEL = 1.0 / 255.0


def _world(obj, positions):
    matrix = np.array(obj.matrix_world, dtype=np.float64)
    return positions.astype(np.float64) @ matrix[:3, :3].T + matrix[:3, 3]


def _close(a, b, what):
    scale = np.maximum(np.abs(b), 1.0)
    worst = float((np.abs(a - b) / scale).max())
    assert worst <= PRECISION, f"{what}: {worst:.3g} (relative) away"


def _torus(location=(0.0, 0.0, 0.0), turn=None, **kw):
    bpy.ops.codim.add_torus(dimension=4, resolution_u=12, resolution_v=10, **kw)
    obj = bpy.context.active_object
    obj.location = location
    for index, angle in (turn or {}).items():
        obj.codim.rotation[index] = angle
    bpy.context.view_layer.update()
    return obj


def _select(objects, active):
    for obj in bpy.context.view_layer.objects:
        obj.select_set(False)
    for obj in objects:
        obj.select_set(True)
    bpy.context.view_layer.objects.active = active


def _projected(obj, mods):
    return mods.ndview.project_object(obj, with_tangents=False)[0]


# ------------------------------------------------------------------------------------------------
# Join and Separate


def test_join_draws_the_second_torus_where_it_was(mods, drawn):
    a = _torus(turn={2: 0.7})
    b = _torus(location=(3.0, 0.5, 0.0), turn={1: 0.4, 4: -0.3})
    before_a, before_b = _world(a, drawn.positions(a)), _world(b, drawn.positions(b))
    _select([a, b], a)
    assert bpy.ops.object.join() == {"FINISHED"}
    bpy.context.view_layer.update()
    after = _world(a, drawn.positions(a))
    assert len(after) == len(before_a) + len(before_b)
    _close(after[: len(before_a)], before_a, "the first torus")
    _close(after[len(before_a) :], before_b, "the joined torus")
    _close(drawn.positions(a), _projected(a, mods), "the joined object against Codim's projection")
    note = a.codim.note
    assert "joined" in note and "'Clifford Torus.001'" in note, note
    a.codim.rotation[3] = 0.5  # a turn turns both parts through the joined object's view
    bpy.context.view_layer.update()
    _close(drawn.positions(a), _projected(a, mods), "after a turn")
    assert np.abs(drawn.positions(a)[len(before_a) :] - (after[len(before_a) :] - 0)).max() > 1e-3


def test_separate_keeps_both_parts_where_they_were(mods, drawn):
    a = _torus(location=(1.0, 0.0, 0.0), turn={2: 0.7, 5: 0.2})
    before = _world(a, drawn.positions(a))
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="DESELECT")
    bpy.ops.object.mode_set(mode="OBJECT")
    half = np.zeros(len(a.data.vertices), dtype=bool)
    half[: len(half) // 2] = True
    a.data.vertices.foreach_set("select", half)
    bpy.ops.object.mode_set(mode="EDIT")
    assert bpy.ops.mesh.separate(type="SELECTED") == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    parts = [o for o in bpy.context.scene.objects if o.type == "MESH"]
    assert len(parts) == 2
    shown = np.concatenate([_world(o, drawn.positions(o)) for o in parts])
    for obj in parts:
        _close(drawn.positions(obj), _projected(obj, mods), f"'{obj.name}' against Codim's projection")
        assert abs(obj.codim.rotation[2] - 0.7) < 1e-6
    # every point is drawn where one was (vertices on the cut are in both parts)
    nearest = np.abs(shown[:, None, :] - before[None, :, :]).max(axis=2).min(axis=1)
    assert nearest.max() <= PRECISION * max(1.0, np.abs(before).max()), nearest.max()
