"""Render farms (issue 20): the Open Job Description template farm/openjd/render.yaml checked and run
with the reference runner (openjd-cli, installed by ./codim: ``CODIM_OPENJD``) on a worker without
Codim, whose frames equal ``blender -c codim render`` of the same file; the Flamenco job type
farm/flamenco/codim_render.js compiled by node on a recorded job (tests/tools/flamenco_compile.mjs
stands in for Manager's author API) and its commands run as Flamenco's Worker runs them, with the
same frames; and tools/blender, the ``blender`` stand-in the farm tests run, read as Blender reads
its command line."""

import json
import math
import os
import pathlib
import shlex
import subprocess
import sys

import bpy
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "farm" / "openjd" / "render.yaml"
JOB_TYPE = ROOT / "farm" / "flamenco" / "codim_render.js"
TOOLS = ROOT / "tests" / "tools"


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

    _same_as_codim_render(shot, tmp_path, tmp_path / "farm", blender_tool)


def _same_as_codim_render(shot, tmp_path, folder, blender_tool):
    """The frames 1 and 2 in ``folder`` equal ``-c codim render``'s of ``shot``, and differ."""
    codim = blender_tool(
        "-c", "codim", "render", shot.name, "--frames", "1-2", "--output", "codim/frame_####", cwd=tmp_path
    )
    assert codim.returncode == 0, codim.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["frame_0001.png", "frame_0002.png"]
    farm = [_pixels(folder / f"frame_000{f}.png") for f in (1, 2)]
    own = [_pixels(tmp_path / "codim" / f"frame_000{f}.png") for f in (1, 2)]
    for a, b in zip(farm, own):
        assert a.shape == b.shape == (32, 48, 4)
        assert np.abs(a - b).max() <= 1.0 / 255.0
    assert np.abs(farm[0] - farm[1]).max() > 0.1  # the live torus followed the turning sun
    assert farm[0][..., :3].std() > 0.05  # something was drawn


def _compile(tmp_path, **settings):
    """What Flamenco Manager authors from the recorded job with ``settings`` changed: a dict."""
    job = json.loads((TOOLS / "flamenco-job.json").read_text())
    job["settings"].update(settings)
    path = tmp_path / "job.json"
    path.write_text(json.dumps(job))
    node = os.environ.get("CODIM_NODE") or "node"
    done = subprocess.run(
        [node, str(TOOLS / "flamenco_compile.mjs"), str(JOB_TYPE), str(path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.stderr == "", done.stderr
    return json.loads(done.stdout), done.returncode


def test_flamenco_job_type_renders_chunks(tmp_path):
    authored, status = _compile(tmp_path)
    assert status == 0
    assert authored["jobType"]["label"] == "Codim Render"
    keys = {setting["key"] for setting in authored["jobType"]["settings"]}
    assert {"frames", "chunk_size", "render_output_path", "blendfile", "format"} <= keys
    assert [task["name"] for task in authored["tasks"]] == ["render-1-10", "render-11-20", "render-21-25"]
    (command,) = authored["tasks"][2]["commands"]
    assert command["name"] == "blender-render" and authored["tasks"][2]["type"] == "blender"
    assert command["parameters"] == {
        "exe": "{blender}",
        "exeArgs": "{blenderArgs}",
        "argsBefore": [],
        "blendfile": "/projects/shot/shot.flamenco.blend",
        "args": ["--render-output", "/render/shot/frame_####", "--render-format", "PNG", "--render-frame", "21..25"],
    }
    two, _ = _compile(tmp_path, frames="1-3", chunk_size=2)
    assert [t["commands"][0]["parameters"]["args"][-1] for t in two["tasks"]] == ["1,2", "3"]


@pytest.mark.parametrize(
    ("settings", "message"),
    [({"format": "FFMPEG"}, "image sequences"), ({"render_output_path": "/render/shot/frame"}, "run of #")],
)
def test_flamenco_job_type_refuses_what_it_cannot_render(tmp_path, settings, message):
    authored, status = _compile(tmp_path, **settings)
    assert status == 1 and message in authored["error"]


def test_flamenco_commands_render_as_codim_render(shot, tmp_path, blender_tool):
    """Each authored command run as Flamenco's Worker runs ``blender-render`` (exe, exeArgs split
    as a shell would, argsBefore, blendfile, args), with Manager's default variables ``{blender}``
    (here tools/blender, without Codim) and ``{blenderArgs}`` = ``-b -y``."""
    output = tmp_path / "flamenco" / "frame_####"
    authored, status = _compile(
        tmp_path, blendfile=str(shot), frames="1-2", chunk_size=1, render_output_path=str(output)
    )
    assert status == 0 and len(authored["tasks"]) == 2
    variables = {"{blender}": str(blender_tool.path), "{blenderArgs}": "-b -y"}
    env = dict(os.environ, CODIM_PYTHON=sys.executable, CODIM_PLAIN_BLENDER="1")
    for task in authored["tasks"]:
        for command in task["commands"]:
            parameters = command["parameters"]
            argv = [
                variables.get(parameters["exe"], parameters["exe"]),
                *shlex.split(variables.get(parameters["exeArgs"], parameters["exeArgs"])),
                *parameters["argsBefore"],
                parameters["blendfile"],
                *parameters["args"],
            ]
            done = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
            assert done.returncode == 0, done.stdout + done.stderr
            assert "Saved: " in done.stdout  # what the Worker reads as "output produced"
    _same_as_codim_render(shot, tmp_path, output.parent, blender_tool)


def test_tools_blender_reads_blenders_command_line_in_order(shot, tmp_path, blender_tool):
    """-b FILE, then -o/-F/-s/-e before -a, -f N, --python-expr, and -c: as Blender reads them."""
    done = blender_tool("-b", shot.name, "-o", "//anim/f_##", "-F", "JPEG", "-s", "2", "-e", "2", "-a", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert [p.name for p in (tmp_path / "anim").iterdir()] == ["f_02.jpg"]
    expr = "import bpy; print('frames', bpy.context.scene.frame_start, bpy.context.scene.frame_end)"
    done = blender_tool(
        "-b", shot.name, "-o", "still/s_###", "-f", "1", "-s", "5", "-e", "9", "--python-expr", expr, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    assert [p.name for p in (tmp_path / "still").iterdir()] == ["s_001.png"]
    assert "frames 5 9" in done.stdout
    missing = blender_tool("-b", "nowhere.blend", "-f", "1", cwd=tmp_path, plain=True)
    assert missing.returncode == 1 and "no such file" in missing.stderr
    unknown = blender_tool("-c", "paint", cwd=tmp_path)
    assert unknown.returncode == 1 and "codim" in unknown.stderr
