# SPDX-License-Identifier: GPL-3.0-or-later
"""A Clifford torus in 4-space with a curve wound on it, turning in the xw and zw planes: the n-D
rotation (``Object.codim.rotation``, for n = 4 ordered xw, yw, zw, xy, xz, yz) is keyframed like
any Blender property (the keys land on the "Codim View" modifier's inputs), and both objects are
live: the modifier draws and lights every frame in 4-space with the scene's n-D light, with no
Python running, so the saved file plays and renders the same in a Blender without Codim (the demo
still bakes each frame, ``bpy.ops.codim.bake_all``, so the data keeps the colours too). The curve
is compensated (p(1, 4) = 7.6737) so it is no brighter than the surface (p(2, 4) = 2).

Run standalone: ``.venv/bin/python sample_scenes/animated_torus.py`` (writes out/animated_torus.*).
"""

import math
import pathlib
import sys

if __name__ == "__main__" and "bpy" not in sys.modules:  # from the venv: install the extension first
    import blender_wheel

    blender_wheel.start()

import bpy  # noqa: E402
import common  # noqa: E402

FRAMES = 48
PLANES = {"xw": 0, "zw": 2}
"""Indices of the animated planes in ``Object.codim.rotation`` (n = 4)."""
TURNS = {"xw": 1.0, "zw": 0.5}
"""Full turns in each plane over the animation."""


def _fcurves(obj):
    """The F-curves animating ``obj`` (Blender 4.2's flat actions and 4.4+'s layered ones)."""
    animation = obj.animation_data
    action = animation.action if animation else None
    if action is None:
        return []
    if hasattr(action, "fcurves") and len(action.fcurves):
        return list(action.fcurves)
    from bpy_extras import anim_utils

    channelbag = anim_utils.action_get_channelbag_for_slot(action, animation.action_slot)
    return list(channelbag.fcurves) if channelbag else []


def _keyframe(obj, frames):
    for plane, index in PLANES.items():
        for frame, fraction in ((1, 0.0), (frames + 1, 1.0)):
            obj.codim.rotation[index] = 2.0 * math.pi * TURNS[plane] * fraction
            obj.keyframe_insert(data_path="codim.rotation", index=index, frame=frame)
    for curve in _fcurves(obj):
        for point in curve.keyframe_points:
            point.interpolation = "LINEAR"  # a steady turn, so the loop has no ease-in and ease-out
    obj.codim.rotation[0] = obj.codim.rotation[2] = 0.0


def build(scene=None, *, frames=FRAMES):
    """Build the scene in ``scene`` (default: the context scene): 'torus', 'curve', 'camera';
    frames 1 .. ``frames`` loop the rotation."""
    with common.in_scene(scene) as scene:
        scene.codim.light_direction[:4] = (0.7, 0.6, 0.38, 0.0)
        torus = common.run_add(
            bpy.ops.codim.add_torus, dimension=4, radius_1=1.0, radius_2=1.0, resolution_u=96, resolution_v=96
        )[0]
        common.set_codim(
            torus,
            space="AMBIENT",
            compensation="AUTO",
            k_ambient=0.08,
            k_diffuse=0.9,
            k_specular=0.0,
            color=(0.35, 0.55, 1.0),
        )
        curve = common.run_add(
            bpy.ops.codim.add_torus_curve,
            dimension=4,
            winding_a=7,
            winding_b=2,
            radius=0.03,
            radius_1=1.0,
            radius_2=1.0,
        )[0]
        common.set_codim(
            curve,
            space="AMBIENT",
            compensation="AUTO",
            k_ambient=0.08,
            k_diffuse=0.92,
            k_specular=0.0,
            color=(1.0, 0.8, 0.3),
        )
        for obj in (torus, curve):
            obj.rotation_euler = (math.radians(55.0), 0.0, 0.0)
            _keyframe(obj, frames)
        scene.frame_start, scene.frame_end = 1, frames
        scene.frame_set(1)
        cam = common.add_camera(scene, (0.0, -20.0, 0.0), (0.0, 0.0, 0.0), ortho_scale=6.4)
        common.set_background(scene)
    return {"torus": torus, "curve": curve, "camera": cam}


def render_frames(folder, frames, samples=8, resolution=(480, 270), scene=None):
    """Render ``frames`` (frame numbers) into ``folder``/animated_torus_<frame>.png, baking each
    frame first; returns the paths."""
    scene = scene or bpy.context.scene
    paths = []
    for frame in frames:
        scene.frame_set(frame)
        bpy.ops.codim.bake_all()
        path = pathlib.Path(folder) / f"animated_torus_{frame:03d}.png"
        paths.append(common.render(path, samples, resolution, scene))
    return paths


if __name__ == "__main__":
    common.main(build, "animated_torus")
    for written in render_frames(common.ROOT / "out", range(1, FRAMES + 1, FRAMES // 6)):
        print(written)
