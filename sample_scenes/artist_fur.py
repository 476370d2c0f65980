# SPDX-License-Identifier: GPL-3.0-or-later
"""Codim on an artist's ordinary mesh: fur grown with ``bpy.ops.codim.add_fur`` on Blender's
Suzanne (subdivided and smoothed), lit in 3-space by the scene's own lamps (a warm Sun and a cool
Point lamp), seen by a perspective camera, conditioned by the head's normals and attenuated in the
coat (equations 6 and 8). The head itself is an ordinary mesh: Codim bakes it with Blender's vertex
normals.

Run standalone: ``.venv/bin/python sample_scenes/artist_fur.py [strands]``.
"""

import math
import sys

if __name__ == "__main__" and "bpy" not in sys.modules:  # from the venv: install the extension first
    import blender_wheel

    blender_wheel.start()

import bpy  # noqa: E402
import common  # noqa: E402

STRANDS = 40_000
FUR_MATERIAL = dict(
    k_ambient=0.08, k_diffuse=0.85, k_specular=0.15, shininess=30.0, color=(0.75, 0.5, 0.3), condition=True, density=0.8
)
HEAD_MATERIAL = dict(k_ambient=0.08, k_diffuse=0.7, k_specular=0.0, color=(0.4, 0.25, 0.15))


def build(scene=None, *, strands=STRANDS):
    """Build the scene in ``scene`` (default: the context scene): 'head', 'fur', 'camera', 'sun'
    and 'point'."""
    with common.in_scene(scene) as scene:
        before = set(bpy.data.objects)
        bpy.ops.mesh.primitive_monkey_add(size=2.0, location=(0.0, 0.0, 0.0))
        head = common.new_objects(before)[0]
        head.name = "Suzanne"
        head.rotation_euler = (0.0, 0.0, math.radians(-20.0))
        modifier = head.modifiers.new("Subdivision", "SUBSURF")
        modifier.levels = modifier.render_levels = 2
        with bpy.context.temp_override(object=head, active_object=head, selected_objects=[head]):
            bpy.ops.object.modifier_apply(modifier=modifier.name)
            bpy.ops.object.shade_smooth()
        common.set_codim(head, space="PROJECTED", **HEAD_MATERIAL)
        fur = common.add_fur(
            head,
            count=int(strands),
            length=0.07,
            segments=3,
            direction="NORMAL",
            length_random=0.4,
            direction_random=math.radians(20.0),
            radius=0.0025,
            seed=7,
        )
        common.set_codim(fur, space="PROJECTED", **FUR_MATERIAL)
        cam = common.add_camera(scene, (1.5, -9.0, 1.6), (0.0, 0.0, 0.0), lens=75.0)
        sun = common.add_sun(scene, (-0.6, -0.5, 0.8), strength=1.6, name="Key Sun")
        sun.data.color = (1.0, 0.92, 0.8)
        point = common.add_point(scene, (3.0, -2.5, -0.5), power=250.0, color=(0.6, 0.75, 1.0), name="Rim Point")
        common.set_background(scene)
    return {"head": head, "fur": fur, "camera": cam, "sun": sun, "point": point}


def bake(created):
    """Bake the head (an ordinary mesh: ``codim.bake_all`` skips it until it is baked once) and the fur."""
    common.bake([created["head"], created["fur"]])


if __name__ == "__main__":
    count = int(sys.argv[1]) if len(sys.argv) > 1 else STRANDS
    common.fresh_scene()
    objects = build(strands=count)
    bake(objects)
    out = common.ROOT / "out"
    out.mkdir(exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(out / "artist_fur.blend"))
    print(common.render(out / "artist_fur.png", 16))
