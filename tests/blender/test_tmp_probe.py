import bpy
import numpy as np

from tests.blender.test_nd_fur_live import _attribute, _evaluated, _scene


def test_probe(mods):
    scene = bpy.context.scene
    _scene()
    assert bpy.ops.codim.add_torus_curve(dimension=4) == {"FINISHED"}
    obj = bpy.context.active_object
    obj.codim.space = "PROJECTED"
    obj.codim.live = True
    print("PROBE", obj.codim.note, [m.name for m in obj.modifiers], mods.view_nodes.modifier(obj).node_group.name)
    live, _ = _attribute(_evaluated(obj), mods.ndstore.SHADING, 4)
    baked, _ = mods.bake.compute(obj, scene)
    print("PROBE", np.abs(live - baked).max(), live[:2], baked[:2])
    obj.codim.rotation[3] = 0.8
    live, _ = _attribute(_evaluated(obj), mods.ndstore.SHADING, 4)
    baked, _ = mods.bake.compute(obj, scene)
    print("PROBE", np.abs(live - baked).max())
