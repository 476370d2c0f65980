"""Render farms: the Open Job Description template farm/openjd/render.yaml checked and
run with the reference runner (openjd-cli, installed by ./codim: ``CODIM_OPENJD``) on a worker without
Codim, in chunks of 1, 2 and 3 frames of a range with pre-roll (negative frames), by a step and with
the file's own step; the Flamenco job type farm/flamenco/codim_render.js compiled by node on a
recorded job (tests/tools/flamenco_compile.mjs stands in for Manager's author API) and its commands
run as Flamenco's Worker runs them, the same way. Every written file's name and image is checked
against ``blender -c codim render`` of the same file. A file that needs Codim stops a worker without
it with one line, and renders right with ``RunCodim``. And tools/blender, the ``blender`` stand-in
the farm tests run, read as Blender reads its command line, case by case."""

import json
import math
import os
import pathlib
import re
import shlex
import subprocess
import sys

import bpy
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "farm" / "openjd" / "render.yaml"
JOB_TYPE = ROOT / "farm" / "flamenco" / "codim_render.js"
SCRIPT = ROOT / "farm" / "render_chunk.py"
TOOLS = ROOT / "tests" / "tools"
FRAMES = (-1, 0, 1, 2)
"""The shot's frames as the farm tests render them: two of pre-roll."""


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


def _name(frame, extension=".png"):
    return f"frame_{'-' if frame < 0 else ''}{abs(frame):04d}{extension}"


@pytest.fixture(scope="module")
def shot(tmp_path_factory):
    """A shot as a farm gets it: a live torus under a sun that turns from frame -1 (pre-roll) to 2,
    a 4-D torus curve lit in n-space and baked (its light does not move, so a plain Blender renders
    it right), and a camera. Made once for the module (its frames are rendered once, ``reference``)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(sun)
    for frame, angle in ((-1, 0.3), (2, 1.4)):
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
    path = tmp_path_factory.mktemp("shot") / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


@pytest.fixture(scope="module")
def reference(shot, blender_tool):
    """``-c codim render`` of the shot's frames -1..2 (it bakes every frame itself): {frame: pixels}."""
    done = blender_tool(
        "-c", "codim", "render", shot.name, "--frames", "-1-2", "--output", "codim/frame_####", cwd=shot.parent
    )
    assert done.returncode == 0, done.stderr
    images = {frame: _pixels(shot.parent / "codim" / _name(frame)) for frame in FRAMES}
    assert all(np.abs(images[f] - images[2]).max() > 0.05 for f in FRAMES[:-1])  # the sun turns each frame
    assert images[2][..., :3].std() > 0.05  # something was drawn
    return images


def _same_frames(folder, reference, frames, extension=".png"):
    """``folder`` holds exactly ``frames``, by Blender's names, each equal to ``reference``'s."""
    assert sorted(p.name for p in folder.iterdir()) == sorted(_name(f, extension) for f in frames)
    for frame in frames:
        image = _pixels(folder / _name(frame, extension))
        assert image.shape == reference[frame].shape == (32, 48, 4)
        assert np.abs(image - reference[frame]).max() <= 1.0 / 255.0, frame


def test_openjd_checks_the_template(tmp_path):
    done = subprocess.run([_openjd(), "check", str(TEMPLATE)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "passes validation" in done.stdout


def test_the_templates_carry_render_chunk_as_it_is():
    """farm/render_chunk.py is said once: the OpenJD template embeds it, the Flamenco job type holds it."""
    template = TEMPLATE.read_text()
    embedded = template[template.index("          data: |\n") :].split("\n", 1)[1]
    assert "".join(line[12:] + "\n" for line in embedded.splitlines()) == SCRIPT.read_text()
    job_type = JOB_TYPE.read_text()
    assert job_type[job_type.index("String.raw`") + len("String.raw`") : job_type.rindex("`;")] == SCRIPT.read_text()


def _openjd_run(tmp_path, blender_tool, plain=True, **params):
    env = dict(os.environ, CODIM_PYTHON=sys.executable)
    if plain:
        env["CODIM_PLAIN_BLENDER"] = "1"
    argv = [_openjd(), "run", str(TEMPLATE), "-p", f"BlenderExecutable={blender_tool.path}"]
    for key, value in params.items():
        argv += ["-p", f"{key}={value}"]
    return subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)


def test_openjd_chunks_of_any_size_pre_roll_and_steps(shot, reference, tmp_path, blender_tool):
    """``openjd run`` on a worker without Codim, frames -1..2 in chunks of 1, 2 and 3 (which does not
    divide 4), and every second frame as TIFF (OutputFormat): each written file has Blender's name and
    ``codim render``'s image. A task longer than TaskTimeout is canceled and the job fails."""
    cases = (
        (1, 0, FRAMES, 4, "FILE"),
        (2, 0, FRAMES, 2, "FILE"),
        (3, 0, FRAMES, 2, "FILE"),
        (3, 2, (-1, 1), 2, "TIFF"),
    )
    for chunk, step, frames, tasks, image_format in cases:
        folder = tmp_path / f"farm-{chunk}-{step}"
        done = _openjd_run(
            tmp_path,
            blender_tool,
            BlendFile=shot,
            Frames="-1-2",
            ChunkSize=chunk,
            FrameStep=step,
            OutputFormat=image_format,
            OutputPattern=folder / "frame_####",
        )
        assert done.returncode == 0, done.stdout + done.stderr
        assert f"Chunks run: {tasks}" in done.stdout
        _same_frames(folder, reference, frames, ".tif" if image_format == "TIFF" else ".png")
    late = _openjd_run(
        tmp_path,
        blender_tool,
        BlendFile=shot,
        Frames="1-2",
        ChunkSize=2,
        TaskTimeout=1,
        OutputPattern=tmp_path / "late" / "f_#",
    )
    assert late.returncode != 0 and "TIMEOUT - Runtime limit reached" in late.stdout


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


def _args(task):
    (command,) = task["commands"]
    return command["parameters"]["args"]


def test_flamenco_job_type_authors_chunks(tmp_path):
    authored, status = _compile(tmp_path)
    assert status == 0
    assert authored["jobType"]["label"] == "Codim Render"
    keys = {setting["key"] for setting in authored["jobType"]["settings"]}
    assert {"frames", "frame_step", "chunk_size", "render_output_path", "run_codim", "blendfile", "format"} <= keys
    assert [task["name"] for task in authored["tasks"]] == ["render-1..10", "render-11..20", "render-21..25"]
    (command,) = authored["tasks"][2]["commands"]
    assert command["name"] == "blender-render" and authored["tasks"][2]["type"] == "blender"
    parameters = command["parameters"]
    assert {k: parameters[k] for k in ("exe", "exeArgs", "argsBefore", "blendfile")} == {
        "exe": "{blender}",
        "exeArgs": "{blenderArgs}",
        "argsBefore": [],
        "blendfile": "/projects/shot/shot.flamenco.blend",
    }
    args = parameters["args"]
    assert args[:4] == ["--render-output", "/render/shot/frame_####", "--python-exit-code", "1"]
    assert args[4] == "--python-expr" and args[5] == SCRIPT.read_text()
    assert args[6:] == ["--", "21..25", "1..25", "0", "PNG", "no"]
    # pre-roll, lists and steps, chunks of a size that does not divide them
    two, _ = _compile(tmp_path, frames="-3--1, 4, 6-10:2", chunk_size=2, frame_step=0)
    assert [_args(t)[7] for t in two["tasks"]] == ["-3..-2", "-1,4", "6,8", "10"]
    stepped, _ = _compile(tmp_path, frames="1-7", chunk_size=3, frame_step=3, run_codim=True)
    assert [_args(t)[7:] for t in stepped["tasks"]] == [["1,4,7", "1..7", "1", "PNG", "yes"]]


@pytest.mark.parametrize(
    ("path", "pattern"),
    [
        ("/render/shot/frame_####", "/render/shot/frame_####"),
        ("/render/shot/frame_", "/render/shot/frame_####"),  # a prefix, as Blender reads it: not a folder
        ("/render/shot/", "/render/shot/####"),
    ],
)
def test_flamenco_output_path_is_read_as_blender_reads_it(tmp_path, path, pattern):
    authored, status = _compile(tmp_path, render_output_path=path)
    assert status == 0 and _args(authored["tasks"][0])[1] == pattern


@pytest.mark.parametrize(
    ("settings", "message"),
    [({"format": "FFMPEG"}, "image sequences"), ({"frames": "5-2"}, "empty"), ({"frames": "1-a"}, "frames must")],
)
def test_flamenco_job_type_refuses_what_it_cannot_render(tmp_path, settings, message):
    authored, status = _compile(tmp_path, **settings)
    assert status == 1 and message in authored["error"]


def _run_authored(authored, tmp_path, blender_tool, plain=True):
    """Each authored command run as Flamenco's Worker runs ``blender-render`` (exe, exeArgs split
    as a shell would, argsBefore, blendfile, args), with Manager's default variables ``{blender}``
    (here tools/blender) and ``{blenderArgs}`` = ``-b -y``."""
    variables = {"{blender}": str(blender_tool.path), "{blenderArgs}": "-b -y"}
    env = dict(os.environ, CODIM_PYTHON=sys.executable)
    if plain:
        env["CODIM_PLAIN_BLENDER"] = "1"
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


def test_flamenco_commands_render_any_chunk_as_codim_render(shot, reference, tmp_path, blender_tool):
    """Frames -1..2 in chunks of 1, 2 and 3 on a worker without Codim; then the file's own frame step
    (2, counted from the first frame) over a list: every file's name and image as ``codim render``'s."""
    for chunk in (1, 2, 3):
        folder = tmp_path / f"flamenco-{chunk}"
        authored, status = _compile(
            tmp_path, blendfile=str(shot), frames="-1-2", chunk_size=chunk, render_output_path=str(folder / "frame_")
        )
        assert status == 0 and len(authored["tasks"]) == -(-4 // chunk)
        _run_authored(authored, tmp_path, blender_tool)
        _same_frames(folder, reference, FRAMES)
    bpy.ops.wm.open_mainfile(filepath=str(shot))
    bpy.context.scene.frame_step = 2
    stepped = tmp_path / "stepped.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(stepped))
    folder = tmp_path / "flamenco-step"
    authored, _ = _compile(
        tmp_path, blendfile=str(stepped), frames="-1,0..2", chunk_size=4, frame_step=0, render_output_path=f"{folder}/"
    )
    _run_authored(authored, tmp_path, blender_tool)
    assert sorted(p.name for p in folder.iterdir()) == ["-0001.png", "0001.png"]


@pytest.fixture
def needs_codim(tmp_path):
    """A torus baked at frame 1 under a sun that turns by frame 2 (lit as drawn): only Codim renders
    frame 2 right."""
    scene = bpy.context.scene
    scene.codim.live_new_objects = False
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(sun)
    for frame, angle in ((1, 0.2), (2, 1.5)):
        sun.rotation_euler = (angle, 0.3, 0.4)
        sun.keyframe_insert("rotation_euler", frame=frame)
    scene.frame_set(1)
    bpy.ops.codim.add_torus(dimension=3)
    torus = bpy.context.active_object
    torus.name = "Torus"
    bpy.ops.codim.bake()
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -8.0, 0.0)
    camera.rotation_euler = (math.radians(90), 0.0, 0.0)
    scene.camera = camera
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 1
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    scene.frame_start, scene.frame_end = 1, 2
    path = tmp_path / "needs.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def test_a_worker_without_codim_stops_on_a_file_that_needs_it(needs_codim, tmp_path, blender_tool):
    """The file says so (``info``, and the scene's ``codim_needs`` written on save); the farm task on
    a worker without Codim ends with one line naming the object and why, writing nothing; with
    RunCodim the worker runs Codim's render, which re-bakes frame 2 under the turned sun."""
    info = blender_tool("-c", "codim", "info", needs_codim.name, "--json", cwd=tmp_path)
    (torus,) = json.loads(info.stdout)["objects"]
    assert torus["plain_blender"] is False and torus["needs"] == "codim" and "'Sun'" in torus["reason"]
    bpy.ops.wm.open_mainfile(filepath=str(needs_codim))
    assert json.loads(bpy.context.scene["codim_needs"])["Torus"]["needs"] == "codim"

    common = {"BlendFile": needs_codim, "Frames": "1-2", "ChunkSize": 2}
    refused = _openjd_run(tmp_path, blender_tool, OutputPattern=tmp_path / "plain" / "f_##", **common)
    assert refused.returncode != 0
    errors = [line for line in refused.stdout.splitlines() if "codim: error:" in line]
    assert len(errors) == 1 and "Torus" in errors[0] and "'Sun'" in errors[0] and "install Codim" in errors[0]
    assert not (tmp_path / "plain").exists() or not any((tmp_path / "plain").iterdir())

    done = _openjd_run(
        tmp_path, blender_tool, plain=False, OutputPattern=tmp_path / "codim" / "f_##", RunCodim="yes", **common
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert sorted(p.name for p in (tmp_path / "codim").iterdir()) == ["f_01.png", "f_02.png"]
    first, second = (_pixels(tmp_path / "codim" / f"f_0{f}.png") for f in (1, 2))
    assert np.abs(first - second).max() > 0.1  # frame 2 re-baked under the turned sun


# ------------------------------------------------------------------------------------------------
# tools/blender read as Blender reads its command line (the manual's "Command Line Arguments")


@pytest.fixture
def small(tmp_path):
    """A plain scene of frames 1-3, 8 x 6 pixels of Workbench: for tools/blender's cases."""
    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = 8, 6
    scene.frame_start, scene.frame_end = 1, 3
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    scene.camera = camera
    path = tmp_path / "small.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def _files(folder):
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


RENDER_CASES = (  # (arguments, folder, the files Blender writes there): processed in order, in one run
    (["-o", "//a/f_##", "-f", "1,3"], "a", ["f_01.png", "f_03.png"]),  # each frame its own name
    (["-o", "b/f_##", "-f", "1..2"], "b", ["f_01.png", "f_02.png"]),
    (["-o", "c/f_##", "-f", "-1"], "c", ["f_03.png"]),  # end - 1 + 1: the last frame
    (["-o", "d/f_##", "-f", "+1,2..-1"], "d", ["f_02.png", "f_03.png"]),  # start + 1; 2..end
    (["-o", "e/f_##", "-f", "+-2"], "e", ["f_-01.png"]),  # start - 2, named by C's %.*d
    (["-o", "f/render_", "-f", "2"], "f", ["render_0002.png"]),  # no '#': '####' appended
    (["-o", "g/a_##_b.png", "-x", "0", "-F", "JPEG", "-f", "2"], "g", ["a_02_b.png"]),
    (["-o", "h/r_", "-f", "2"], "h", ["r_0002"]),  # -x 0 still holds: no extension
    (["-x", "1", "-F", "TGA", "-o", "i/j_#", "-j", "2", "-a"], "i", ["j_1.tga", "j_3.tga"]),
    (["-F", "PNG", "-j", "1", "-o", "j/s_#", "-s", "+1", "-e", "-1", "-a"], "j", ["s_2.png"]),  # 1+1 .. 3-1
)


def test_tools_blender_renders_frames_as_blender(small, tmp_path, blender_tool):
    """-f lists, ranges and relative frames, -o with '#' runs, '//' and none, -x, -F, -j, -s/-e
    relative, -a: every case in one run, as Blender processes its arguments in order."""
    done = blender_tool("-b", small.name, *(arg for case in RENDER_CASES for arg in case[0]), cwd=tmp_path, plain=True)
    assert done.returncode == 0, done.stderr
    assert {folder: _files(tmp_path / folder) for _, folder, _ in RENDER_CASES} == {
        folder: names for _, folder, names in RENDER_CASES
    }
    assert done.stdout.startswith("Blender ") and " (hash " in done.stdout.splitlines()[0]  # -b's line


def test_tools_blender_settings_python_and_messages(small, tmp_path, blender_tool):
    """-s/-e relative forms, -t, -E, Python and --python-exit-code, and Blender's own error lines
    for bad values (the run goes on, as in Blender)."""
    show = "import bpy; s = bpy.context.scene; print('range', s.frame_start, s.frame_end, s.render.threads)"
    steps = ["-s", "+1", "-e", "+2", "--python-expr", show, "-s", "-1", "-e", "-3", "--python-expr", show]
    done = blender_tool("-b", small.name, "-t", "2", *steps, "-f", "x", "-E", "CYCLES", cwd=tmp_path, plain=True)
    assert done.returncode == 0, done.stderr
    assert re.findall(r"range (-?\d+) (-?\d+) (\d+)", done.stdout) == [("2", "5", "2"), ("1", "2", "2")]
    assert "Error: not a number '-f / --render-frame x'." in done.stderr
    script = tmp_path / "fail.py"
    script.write_text("raise ValueError('planted')\n")
    failed = blender_tool("-b", small.name, "--python-exit-code", "3", "--python", script, cwd=tmp_path, plain=True)
    assert failed.returncode == 3 and "planted" in failed.stderr and "script failed" in failed.stderr
    going_on = blender_tool(
        "-b", small.name, "--python", script, "--python-expr", "print('after')", cwd=tmp_path, plain=True
    )
    assert going_on.returncode == 0 and "after" in going_on.stdout
    engine = blender_tool("-b", small.name, "-E", "BOGUS", "-f", "1", cwd=tmp_path, plain=True)
    assert engine.returncode == 1 and "Error: engine not found 'BOGUS'" in engine.stderr
    missing = blender_tool("-b", "nowhere.blend", "-f", "1", cwd=tmp_path, plain=True)
    assert missing.returncode == 1 and "no such file" in missing.stderr
    folder = blender_tool("-b", tmp_path, "-f", "1", cwd=tmp_path, plain=True)
    assert folder.returncode == 1 and "is a folder" in folder.stderr


def test_tools_blender_answers_the_information_flags(tmp_path, blender_tool):
    version = blender_tool("--version", cwd=tmp_path, plain=True)
    lines = version.stdout.splitlines()
    assert version.returncode == 0 and lines[0] == f"Blender {bpy.app.version_string}"
    assert f"\tbuild hash: {bpy.app.build_hash.decode()}" in lines  # what Flamenco's Manager reads
    helped = blender_tool("-b", "--help", cwd=tmp_path, plain=True)
    assert helped.returncode == 0 and "Usage: blender [args ...] [file] [args ...]" in helped.stdout
    assert "-f, --render-frame <frame>" in helped.stdout
    engines = blender_tool("-E", "help", cwd=tmp_path, plain=True)
    assert engines.returncode == 0 and engines.stdout.splitlines()[0] == "Blender Engine Listing:"
    assert {"\tCYCLES", "\tBLENDER_WORKBENCH"} <= set(engines.stdout.splitlines())
    formats = blender_tool("-F", "help", cwd=tmp_path, plain=True)
    assert formats.returncode == 0 and "\tOPEN_EXR" in formats.stdout.splitlines()
    commands = blender_tool("-c", "help", cwd=tmp_path)
    assert commands.returncode == 0 and commands.stdout.splitlines()[-2:] == ["Blender Command Listing:", "\tcodim"]
    own = blender_tool("-c", "codim", "render", "--help", cwd=tmp_path)  # the command's help, not Blender's
    assert own.returncode == 0 and "--frames" in own.stdout and "Usage: blender" not in own.stdout
    unknown = blender_tool("-c", "paint", cwd=tmp_path)
    assert unknown.returncode == 1 and 'Unrecognized command: "paint"' in unknown.stderr and "codim" in unknown.stderr


def test_the_egl_lines_are_blenders_first_opengl_try(small, tmp_path, blender_tool):
    """EEVEE and Workbench draw through EGL: Blender asks for OpenGL 4.6 first, Mesa's software driver
    offers 4.5, and each refused try prints an ``EGL_BAD_MATCH`` line; Blender then draws with 4.5.
    Telling Mesa to offer 4.6 (``MESA_GL_VERSION_OVERRIDE=4.6``) removes the lines and changes no
    pixel (README "Render farms")."""
    plain = blender_tool("-b", small.name, "-o", "a/f_#", "-f", "1", cwd=tmp_path, plain=True)
    if "EGL_BAD_MATCH" not in plain.stderr:
        pytest.skip("this machine's OpenGL prints no EGL_BAD_MATCH lines")
    os.environ["MESA_GL_VERSION_OVERRIDE"] = "4.6"
    try:
        quiet = blender_tool("-b", small.name, "-o", "b/f_#", "-f", "1", cwd=tmp_path, plain=True)
    finally:
        del os.environ["MESA_GL_VERSION_OVERRIDE"]
    assert quiet.returncode == 0 and "EGL" not in quiet.stderr
    assert np.array_equal(_pixels(tmp_path / "a" / "f_1.png"), _pixels(tmp_path / "b" / "f_1.png"))
