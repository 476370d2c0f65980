"""Make data/nd_view_b75550d.blend: a file saved by Codim at b75550d, the version before the
"Codim View" modifier, for test_nd_live's upgrade test. A 4D Clifford torus (16 x 12,
the Add operator's radii), its n-D rotation keyframed as sample_scenes/animated_torus.py keys it
(``obj.keyframe_insert("codim.rotation", index=i)``: xw 0 -> 1.2 and zw 0.4 -> -0.6, frames 1 ->
21, linear), yz at 0.3 unkeyed, eye distance 5, lit in 4-space; saved at frame 1, compressed.

Run from the repository root with the current Blender's venv (5.3.1): it builds b75550d's zip in
a temporary git worktree, then saves the file in a process of its own with that zip installed:
``.venv/bin/python tests/blender/data/make_nd_view_b75550d.py``
"""

import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[3]
REVISION = "b75550d"
OUTPUT = pathlib.Path(__file__).resolve().parent / f"nd_view_{REVISION}.blend"

SAVE = r"""
import pathlib, sys, tempfile
sys.path[:0] = [sys.argv[3]]
import blender_wheel
blender_wheel.start(pathlib.Path(tempfile.mkdtemp()), zip_path=sys.argv[1])
import bpy

bpy.ops.wm.read_homefile(use_empty=True)
assert bpy.ops.codim.add_torus(dimension=4, resolution_u=16, resolution_v=12) == {"FINISHED"}
obj = bpy.context.active_object
obj.name = "Old Torus"
obj.codim.space = "AMBIENT"
obj.codim.eye_distance = 5.0
obj.codim.rotation[5] = 0.3
for index, angles in ((0, (0.0, 1.2)), (2, (0.4, -0.6))):
    for frame, angle in zip((1, 21), angles):
        obj.codim.rotation[index] = angle
        obj.keyframe_insert("codim.rotation", index=index, frame=frame)
action = obj.animation_data.action
if hasattr(action, "fcurves") and len(action.fcurves):
    fcurves = action.fcurves
else:
    fcurves = action.layers[0].strips[0].channelbags[0].fcurves
for fcurve in fcurves:
    for point in fcurve.keyframe_points:
        point.interpolation = "LINEAR"
scene = bpy.context.scene
scene.frame_start, scene.frame_end = 1, 21
scene.frame_set(1)
bpy.ops.wm.save_as_mainfile(filepath=sys.argv[2], compress=True)
"""


def main():
    sys.path[:0] = [str(ROOT / "benchmarks"), str(ROOT / "tools")]
    import revisions

    zip_path = revisions.build_zip(REVISION, tempfile.mkdtemp(prefix="codim-old-"))
    subprocess.run([sys.executable, "-c", SAVE, str(zip_path), str(OUTPUT), str(ROOT / "tools")], check=True)
    print(OUTPUT, OUTPUT.stat().st_size, "bytes")


if __name__ == "__main__":
    main()
