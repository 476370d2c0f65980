"""Render farms (issue 20): the Open Job Description template farm/openjd/render.yaml checked and run
with the reference runner (openjd-cli, installed by ./codim: ``CODIM_OPENJD``) on a worker without
Codim, whose frames equal ``blender -c codim render`` of the same file; and tools/blender, the
``blender`` stand-in the farm tests run, read as Blender reads its command line."""

import math
import os
import pathlib
import subprocess
import sys

import bpy
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "farm" / "openjd" / "render.yaml"


def _openjd():
    tool = os.environ.get("CODIM_OPENJD") or str(pathlib.Path(sys.prefix) / "openjd" / "bin" / "openjd")
    assert pathlib.Path(tool).exists(), f"openjd-cli {tool} is missing: run the tests through ./codim test"
    return tool


def _pixels(path):
    image = bpy.data.images.load(str(path))
    try:
        return np.array(image.pixels[:], dtype=np.float32).reshape(image.size[1], image.size[0], -1)
    finally:
        bpy.data.images.remove(image)


@pytest.fixture
def shot(tmp_path):
    """A two-frame shot as a farm gets it: a live torus under a sun that turns between frames 1 and
    2, a 4-D torus curve lit in n-space and baked (its light does not move), and a camera."""
    scene = bpy.context.scene
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(sun)
    for frame, angle in ((1, 0.3), (2, 1.4)):
        sun.rotation_euler = (angle, 0.2, 0.5)
        sun.keyframe_insert("rotation_euler", frame=frame)
    bpy.ops.codim.add_torus(dimension=3)
    assert bpy.context.active_object.codim.live
    bpy.ops.codim.add_torus_curve(dimension=4)
    knot = bpy.context.active_object
    knot.location = (0.0, 0.0, 1.5)
    knot.codim.live = False
    knot.codim.space = "AMBIENT"
    bpy.ops.codim.bake()
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -9.0, 2.0)
    camera.rotation_euler = (math.radians(80), 0.0, 0.0)
    scene.camera = camera
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 2
    scene.render.resolution_x, scene.render.resolution_y = 48, 32
    scene.render.resolution_percentage = 100
    scene.frame_start, scene.frame_end = 1, 2
    path = tmp_path / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def test_openjd_checks_the_template(tmp_path):
    done = subprocess.run([_openjd(), "check", str(TEMPLATE)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "passes validation" in done.stdout


def test_openjd_run_on_a_worker_without_codim_equals_codim_render(shot, tmp_path, blender_tool):
    """``openjd run`` of the template in chunks of one frame, BlenderExecutable=tools/blender without
    Codim installed: the frames equal ``-c codim render``'s (which bakes every frame itself)."""
    env = dict(os.environ, CODIM_PYTHON=sys.executable, CODIM_PLAIN_BLENDER="1")
    params = {
        "BlendFile": shot,
        "Frames": "1-2",
        "ChunkSize": 1,
        "OutputPattern": tmp_path / "farm" / "frame_####",
        "BlenderExecutable": blender_tool.path,
    }
    argv = [_openjd(), "run", str(TEMPLATE)]
    for key, value in params.items():
        argv += ["-p", f"{key}={value}"]
    done = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Chunks run: 2" in done.stdout
    assert "Codim" not in "".join(line for line in done.stdout.splitlines() if "Registered" in line)

    codim = blender_tool(
        "-c", "codim", "render", shot.name, "--frames", "1-2", "--output", "codim/frame_####", cwd=tmp_path
    )
    assert codim.returncode == 0, codim.stderr
    farm = [_pixels(tmp_path / "farm" / f"frame_000{f}.png") for f in (1, 2)]
    own = [_pixels(tmp_path / "codim" / f"frame_000{f}.png") for f in (1, 2)]
    assert sorted(p.name for p in (tmp_path / "farm").iterdir()) == ["frame_0001.png", "frame_0002.png"]
    for a, b in zip(farm, own):
        assert a.shape == b.shape == (32, 48, 4)
        assert np.abs(a - b).max() <= 1.0 / 255.0
    assert np.abs(farm[0] - farm[1]).max() > 0.1  # the live torus followed the turning sun
    assert farm[0][..., :3].std() > 0.05  # something was drawn


def test_tools_blender_reads_blenders_command_line_in_order(shot, tmp_path, blender_tool):
    """-b FILE, then -o/-F/-s/-e before -a, -f N, --python-expr, and -c: as Blender reads them."""
    done = blender_tool("-b", shot.name, "-o", "//anim/f_##", "-F", "JPEG", "-s", "2", "-e", "2", "-a", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert [p.name for p in (tmp_path / "anim").iterdir()] == ["f_02.jpg"]
    done = blender_tool("-b", shot.name, "-o", "still/s_###", "-f", "1", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert [p.name for p in (tmp_path / "still").iterdir()] == ["s_001.png"]
    expr = "import bpy, sys; print('frames', bpy.context.scene.frame_start, bpy.context.scene.frame_end)"
    done = blender_tool("-b", shot.name, "-s", "5", "-e", "9", "--python-expr", expr, cwd=tmp_path)
    assert "frames 5 9" in done.stdout
    missing = blender_tool("-b", "nowhere.blend", "-f", "1", cwd=tmp_path)
    assert missing.returncode == 1 and "no such file" in missing.stderr
    unknown = blender_tool("-c", "paint", cwd=tmp_path)
    assert unknown.returncode == 1 and "codim" in unknown.stderr
