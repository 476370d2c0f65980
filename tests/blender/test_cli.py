"""The command line (``blender -c codim ...``, ``./codim bake|render|info``), called through
``operators.pipeline.cli.main`` as Blender would: baking a saved .blend into a new file without touching
the input, rendering a frame range to deterministic names, listing objects, and the exit status
and message for bad usage and user errors."""

import hashlib
import importlib
import json
import math
import os
import pathlib
import shutil
import subprocess
import tempfile

import addon_utils
import blender_wheel
import bpy
import numpy as np
import pytest

SHADING = "codim_shading"
CODIM = pathlib.Path(__file__).resolve().parents[2] / "codim"


@pytest.fixture
def cli(mods):
    return mods.cli


@pytest.fixture
def frame_files(mods):
    """The frame lists and frame file names of ``render``."""
    return mods.frame_files


def _small_render(scene, samples):
    """A camera looking along +Y from (0, -10, 0) and a 32 x 24 Cycles render of ``samples``."""
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -10.0, 0.0)
    camera.rotation_euler = (math.pi / 2, 0.0, 0.0)
    scene.camera = camera
    scene.render.engine = "CYCLES"
    scene.cycles.samples = samples
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    scene.render.resolution_percentage = 100


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def scene_file(tmp_path):
    """A saved, unbaked scene: a 3D torus, a 4D torus curve, a plain cube, a sun and a camera
    (not live: what is checked is what the bake writes)."""
    scene = bpy.context.scene
    scene.codim.live_new_objects = False
    bpy.ops.codim.add_torus(dimension=3)
    bpy.context.active_object.name = "Torus"
    bpy.ops.codim.add_torus_curve(dimension=4)
    bpy.context.active_object.name = "Knot"
    bpy.ops.mesh.primitive_cube_add(location=(4, 0, 0))
    bpy.context.active_object.name = "Cube"
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(sun)
    sun.rotation_euler = (0.7, 0.2, 0.0)
    _small_render(scene, samples=4)
    path = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def test_bake_writes_a_new_file_and_leaves_the_input(cli, scene_file, tmp_path, capsys):
    before = _digest(scene_file)
    mtime = scene_file.stat().st_mtime_ns
    out = tmp_path / "baked.blend"
    assert cli.main(["bake", str(scene_file), "--output", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "baked Torus" in printed and "baked Knot" in printed
    assert _digest(scene_file) == before and scene_file.stat().st_mtime_ns == mtime

    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert SHADING in bpy.data.objects["Torus"].data.attributes
    assert SHADING in bpy.data.objects["Knot"].data.attributes
    assert SHADING not in bpy.data.objects["Cube"].data.attributes  # not a Codim object
    bpy.ops.wm.open_mainfile(filepath=str(scene_file))
    assert SHADING not in bpy.data.objects["Torus"].data.attributes


def test_bake_named_objects_at_a_frame(cli, scene_file, tmp_path):
    out = tmp_path / "cube.blend"
    assert cli.main(["bake", str(scene_file), "--objects", "Cube, Torus", "--frame", "7", "-o", str(out)]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert bpy.context.scene.frame_current == 7
    assert SHADING in bpy.data.objects["Cube"].data.attributes
    assert SHADING in bpy.data.objects["Torus"].data.attributes
    assert SHADING not in bpy.data.objects["Knot"].data.attributes


def test_render_two_frames(cli, scene_file, tmp_path, capsys):
    out = tmp_path / "frames" / "frame_####.png"
    assert cli.main(["render", str(scene_file), "--frames", "1-2", "--output", str(out), "--samples", "1"]) == 0
    names = sorted(p.name for p in (tmp_path / "frames").iterdir())
    assert names == ["frame_0001.png", "frame_0002.png"]
    printed = capsys.readouterr().out
    assert "frame 1" in printed and "frame 2" in printed
    image = bpy.data.images.load(str(tmp_path / "frames" / "frame_0002.png"))
    assert tuple(image.size) == (32, 24)


def test_frame_filename(frame_files):
    assert frame_files.frame_filename("out/frame_####.png", 7) == "out/frame_0007.png"
    assert frame_files.frame_filename("/r/#/shot_##.exr", 123) == "/r/#/shot_123.exr"
    assert frame_files.frame_filename("shot.png", 3) == "shot_0003.png"


def test_info_lists_codim_objects(cli, scene_file, capsys):
    assert cli.main(["info", str(scene_file)]) == 0
    printed = capsys.readouterr().out
    torus = next(line for line in printed.splitlines() if "Torus:" in line)
    knot = next(line for line in printed.splitlines() if "Knot:" in line)
    assert "k=2, n=3" in torus and "SURFACE" in torus
    assert "k=1, n=4" in knot and "CURVE" in knot
    points = len(bpy.data.objects["Knot"].data.points)
    assert f"{points:,} points" in knot
    assert "Cube" not in printed


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["paint"],
        ["bake"],
        ["bake", "x.blend"],
        ["render", "x.blend", "--frames", "5-2", "--output", "f.png"],
        ["render", "x.blend", "--frames", "a-b", "--output", "f.png"],
        ["render", "x.blend", "--frames", "1,,2", "--output", "f.png"],
        ["render", "x.blend", "--frames", "-1--3", "--output", "f.png"],
        ["render", "x.blend", "--frames", "1-5:0", "--output", "f.png"],
        ["info", "x.blend", "--bogus"],
        ["render", "x.blend", "--frames", "1", "--output", "f.png", "--samples", "0"],
    ],
)
def test_bad_usage_exits_2(cli, argv, capsys):
    assert cli.main(argv) == 2
    assert "usage:" in capsys.readouterr().err


def test_help_exits_0(cli, capsys):
    assert cli.main(["--help"]) == 0
    assert cli.main(["bake", "--help"]) == 0
    assert "--output" in capsys.readouterr().out


def test_user_errors_exit_1_with_a_message(cli, scene_file, tmp_path, capsys):
    missing = tmp_path / "missing.blend"
    assert cli.main(["info", str(missing)]) == 1
    assert "no such file" in capsys.readouterr().err

    text = tmp_path / "notes.txt"
    text.write_text("hello")
    assert cli.main(["bake", str(text), "--output", str(tmp_path / "o.blend")]) == 1
    assert "not a .blend" in capsys.readouterr().err

    fake = tmp_path / "fake.blend"
    fake.write_text("not really a blend file")
    assert cli.main(["info", str(fake)]) == 1
    assert "could not open" in capsys.readouterr().err

    out = tmp_path / "o.blend"
    assert cli.main(["bake", str(scene_file), "--objects", "Nope", "--output", str(out)]) == 1
    err = capsys.readouterr().err
    assert "Nope" in err and "Torus" in err
    assert not out.exists()

    assert cli.main(["bake", str(scene_file), "--objects", "Sun", "--output", str(out)]) == 1
    assert "cannot be baked" in capsys.readouterr().err


def test_bake_error_exits_1(cli, scene_file, tmp_path, capsys):
    bpy.ops.wm.open_mainfile(filepath=str(scene_file))
    bpy.data.objects["Torus"].scale = (0.0, 0.0, 0.0)
    broken = tmp_path / "broken.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(broken))
    out = tmp_path / "o.blend"
    assert cli.main(["bake", str(broken), "--output", str(out)]) == 1
    assert "scale" in capsys.readouterr().err
    assert not out.exists()


def test_registered_as_a_blender_command_while_enabled(cli, codim):
    handle = cli._handle
    assert type(handle).__name__ == "PyCapsule"  # what bpy.utils.register_cli_command returns
    addon_utils.disable(codim.__name__, default_set=True)
    try:
        with pytest.raises(ValueError, match="already been removed"):  # disabling unregistered it
            bpy.utils.unregister_cli_command(handle)
    finally:
        addon_utils.enable(codim.__name__, default_set=True)
    fresh = importlib.import_module(cli.__name__)._handle
    assert type(fresh).__name__ == "PyCapsule" and fresh is not handle


# ------------------------------------------------------------------------------------------------
# paths in the forms Blender takes, resolved where the user typed them


def test_relative_paths_resolve_in_the_callers_folder(cli, codim, scene_file, tmp_path, monkeypatch):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # as ./codim does: the process runs in another folder
    monkeypatch.setenv(blender_wheel.module(codim, "blend_files").CALLER_CWD, str(tmp_path))
    assert cli.main(["bake", scene_file.name, "--output", "baked.blend"]) == 0
    assert (tmp_path / "baked.blend").is_file() and not (elsewhere / "baked.blend").exists()
    assert cli.main(["info", "baked.blend"]) == 0
    assert cli.main(["render", scene_file.name, "--frames", "1", "--output", "shots/f_##.png", "--samples", "1"]) == 0
    assert (tmp_path / "shots" / "f_01.png").is_file()


def test_blend_relative_and_home_paths(cli, scene_file, tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    assert cli.main(["bake", "~/scene.blend", "--output", "//next_to_it.blend"]) == 0
    assert (scene_file.parent / "next_to_it.blend").is_file()
    assert cli.main(["bake", str(scene_file), "-o", "~/home.blend"]) == 0
    assert (tmp_path / "home.blend").is_file()
    assert cli.main(["render", str(scene_file), "--frames", "2", "-o", "//frames/f_####.png", "--samples", "1"]) == 0
    assert (scene_file.parent / "frames" / "f_0002.png").is_file()


@pytest.mark.parametrize("output", ["{file}/o.blend", "{dir}", "{missing}/o.blend"])
def test_an_output_that_cannot_be_written_is_a_clear_error(cli, scene_file, tmp_path, capsys, output):
    (tmp_path / "plain.txt").write_text("x")
    (tmp_path / "taken.blend").mkdir()
    target = output.format(file=tmp_path / "plain.txt", dir=tmp_path / "taken.blend", missing=tmp_path / "nope")
    assert cli.main(["bake", str(scene_file), "--output", target]) == 1
    err = capsys.readouterr().err
    assert err.startswith("codim: error:") and "Traceback" not in err and "--output" in err


def test_a_render_output_under_a_file_is_a_clear_error(cli, scene_file, tmp_path, capsys):
    (tmp_path / "plain.txt").write_text("x")
    assert cli.main(["render", str(scene_file), "--frames", "1", "-o", str(tmp_path / "plain.txt" / "f_#.png")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("codim: error:") and "Traceback" not in err


def test_an_input_with_the_blend_relative_prefix_is_refused(cli, capsys):
    assert cli.main(["info", "//scene.blend"]) == 1
    assert "//" in capsys.readouterr().err


def test_the_codim_script_passes_the_callers_folder(scene_file, tmp_path):
    """``./codim`` itself, from another folder: relative paths name files there."""
    import pathlib  # noqa: PLC0415
    import subprocess  # noqa: PLC0415

    script = pathlib.Path(__file__).resolve().parents[2] / "codim"
    done = subprocess.run(
        [str(script), "info", scene_file.name], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert "Torus:" in done.stdout
    missing = subprocess.run(
        [str(script), "bake", scene_file.name, "-o", "x/y.blend"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert missing.returncode == 1 and "Traceback" not in missing.stderr and str(tmp_path / "x") in missing.stderr


# ------------------------------------------------------------------------------------------------
# live files, through tools/blender and ./codim as a user types them, from another folder

LEVEL = 1.0 / 255.0


def _shown(obj):
    """The colours ``obj``'s live modifier shows: ``codim_shading`` of the evaluated object."""
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    attribute = evaluated.data.attributes[SHADING]
    values = np.empty(len(attribute.data) * 4, np.float32)
    attribute.data.foreach_get("color", values)
    return values.reshape(-1, 4)


def _stored(obj):
    attribute = obj.data.attributes[SHADING]
    values = np.empty(len(attribute.data) * 4, np.float32)
    attribute.data.foreach_get("color", values)
    return values.reshape(-1, 4)


@pytest.fixture
def live_file(tmp_path):
    """A file made the default way: a torus added by Codim (so live), a cube made live under a
    Subdivision Surface (more points drawn than its data has), a sun and a camera. Returns (path,
    the torus's live colours)."""
    scene = bpy.context.scene
    assert scene.codim.live_new_objects
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(sun)
    sun.rotation_euler = (0.7, 0.2, 0.0)
    bpy.ops.codim.add_torus(dimension=3)
    torus = bpy.context.active_object
    torus.name = "Torus"
    assert torus.codim.live
    bpy.ops.mesh.primitive_cube_add(location=(3, 0, 0))
    blob = bpy.context.active_object
    blob.name = "Blob"
    blob.modifiers.new("Subdivision", "SUBSURF")
    blob.codim.live = True
    _small_render(scene, samples=1)
    shown = _shown(torus)
    assert np.ptp(shown[:, :3]) > 0.1  # lit: not one colour
    path = tmp_path / "live.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path, shown


def test_info_lists_live_objects(live_file, tmp_path, blender_tool):
    path, _ = live_file
    done = blender_tool("-c", "codim", "info", path.name, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "2 Codim object(s)" in done.stdout
    torus = next(line for line in done.stdout.splitlines() if "Torus:" in line)
    blob = next(line for line in done.stdout.splitlines() if "Blob:" in line)
    assert torus.endswith(", live; a plain Blender renders it right") and ", live; " in blob


def test_bake_keeps_the_colours_live_shows(live_file, tmp_path):
    """``./codim bake`` from another folder: the torus's data gets the colours Live shows; the
    cube, drawn with more points than its data, is named in one line and the run goes on (exit 0);
    the input is not changed."""
    path, shown = live_file
    folder = tmp_path / "elsewhere"
    folder.mkdir()
    before = _digest(path)
    done = subprocess.run(
        [str(CODIM), "bake", f"../{path.name}", "-o", "baked.blend"],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "baked Torus [1/2]: 32,768 points (the colours Live shows)" in done.stdout
    blob = [line for line in done.stdout.splitlines() if "Blob" in line]
    assert len(blob) == 1 and "'Subdivision'" in blob[0] and "number of points (8 to 26)" in blob[0]
    assert _digest(path) == before

    bpy.ops.wm.open_mainfile(filepath=str(folder / "baked.blend"))
    torus = bpy.data.objects["Torus"]
    assert torus.codim.live  # still live: the modifier keeps shading what is drawn
    stored = _stored(torus)
    assert stored.shape == shown.shape and np.abs(stored - shown).max() <= LEVEL
    assert torus.data.color_attributes.active_color_name == SHADING


def test_render_counts_live_objects_and_adds_the_formats_extension(live_file, tmp_path, blender_tool):
    """``--output frame_####`` (no extension, as render managers pass it): Blender adds .png and
    the frame is reported written."""
    path, _ = live_file
    done = blender_tool("-c", "codim", "render", path.name, "--frames", "3", "--output", "out/frame_####", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    target = tmp_path / "out" / "frame_0003.png"
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [target.name]
    assert "(2 Codim object(s), 2 live)" in done.stdout
    assert f"frame 3: wrote {target}" in done.stdout


def test_render_output_forms(cli, scene_file, tmp_path, capsys, frame_files):
    """``frame.####`` takes the format's extension too; a path with an extension keeps it."""
    assert cli.main(["render", str(scene_file), "--frames", "2", "-o", str(tmp_path / "a" / "f.####")]) == 0
    assert cli.main(["render", str(scene_file), "--frames", "2", "-o", str(tmp_path / "b" / "f_##.jpg")]) == 0
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["f.0002.png"]
    assert [p.name for p in (tmp_path / "b").iterdir()] == ["f_02.jpg"]
    assert frame_files.output_extension("out/frame.####") == "" and frame_files.output_extension("o/f_#.EXR") == ".exr"


def test_a_blend_backup_opens(live_file, tmp_path, blender_tool):
    path, _ = live_file
    backup = tmp_path / "live.blend1"
    backup.write_bytes(path.read_bytes())
    before = _digest(backup)
    done = blender_tool("-c", "codim", "bake", backup.name, "-o", "recovered.blend", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "recovered.blend").is_file() and _digest(backup) == before


def test_a_file_without_codim_objects_is_still_an_error(tmp_path, blender_tool):
    bpy.ops.mesh.primitive_cube_add()
    path = tmp_path / "plain.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    before = _digest(path)
    done = blender_tool("-c", "codim", "bake", path.name, "-o", "out.blend", cwd=tmp_path)
    assert done.returncode == 1
    errors = [line for line in done.stderr.splitlines() if line.startswith("codim:")]
    assert errors == ["codim: error: scene 'Scene' has no Codim objects to bake"]
    assert not (tmp_path / "out.blend").exists() and _digest(path) == before


def test_bake_named_live_objects(cli, live_file, tmp_path, capsys):
    """``--objects`` names live objects too: the one drawn with more points is reported and left,
    and the run still saves the file (exit 0)."""
    path, shown = live_file
    out = tmp_path / "named.blend"
    assert cli.main(["bake", str(path), "--objects", "Blob,Torus", "-o", str(out)]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert any(line.startswith("codim: Blob [1/2] is live and left as it is") for line in printed)
    assert any("baked Torus [2/2]" in line for line in printed)
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert np.abs(_stored(bpy.data.objects["Torus"]) - shown).max() <= LEVEL
    blob = bpy.data.objects["Blob"]
    assert blob.codim.live and [m.name for m in blob.modifiers] == ["Subdivision", "Codim Shading"]


# ------------------------------------------------------------------------------------------------
# frames as farms write them, what a file needs, info --json, bad input


def test_frame_lists(frame_files):
    """Blender's and the farms' forms: lists, ranges with - or .., steps, negative frames."""
    assert frame_files.frame_list("1,3,5..7") == [1, 3, 5, 6, 7]
    assert frame_files.frame_list("-5--1") == [-5, -4, -3, -2, -1]
    assert frame_files.frame_list("-2..1, 4") == [-2, -1, 0, 1, 4]
    assert frame_files.frame_list("1-9:4,2,1") == [1, 5, 9, 2]
    assert frame_files.frames_text([-2, -1, 0, 3, 5, 6]) == "-2..0,3,5..6"


def test_pre_roll_frames_are_named_as_blender_names_them(frame_files):
    """A negative frame's name is Blender's own (C's %.*d: the sign before the padded digits)."""
    scene = bpy.context.scene
    for pattern in ("/r/f_####.png", "/r/f_##.png"):
        scene.render.filepath = pattern
        scene.render.use_file_extension = False
        for frame in (-12, -1, 0, 7):
            assert frame_files.frame_filename(pattern, frame) == scene.render.frame_path(frame=frame)


def test_render_takes_lists_and_pre_roll(cli, scene_file, tmp_path, capsys):
    """``--frames -2--1`` as a farm passes it (not joined to its option) and a list ``1,3``."""
    out = tmp_path / "frames" / "f_####.png"
    assert cli.main(["render", str(scene_file), "--frames", "-2--1", "-o", str(out), "--samples", "1"]) == 0
    assert cli.main(["render", str(scene_file), "--frames", "1,3", "-o", str(out), "--samples", "1"]) == 0
    names = sorted(p.name for p in out.parent.iterdir())
    assert names == ["f_-0001.png", "f_-0002.png", "f_0001.png", "f_0003.png"]
    printed = capsys.readouterr().out
    assert "rendering frames -2..-1 of" in printed and "rendering frames 1,3 of" in printed
    jpeg = ["render", str(scene_file), "--frames", "2", "-o", str(tmp_path / "x" / "f_#"), "--format", "JPEG"]
    assert cli.main([*jpeg, "--samples", "1"]) == 0
    assert [p.name for p in (tmp_path / "x").iterdir()] == ["f_2.jpg"]


@pytest.fixture
def mixed_file(tmp_path):
    """A live torus, a torus baked under a sun that turns (lit as drawn), a 4-D curve baked in
    n-space (its n-D light is still) and a sphere made a Codim object but never baked."""
    scene = bpy.context.scene
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(sun)
    for frame, angle in ((1, 0.2), (3, 1.5)):
        sun.rotation_euler = (angle, 0.3, 0.4)
        sun.keyframe_insert("rotation_euler", frame=frame)
    bpy.ops.codim.add_torus(dimension=3)
    bpy.context.active_object.name = "Live"
    scene.codim.live_new_objects = False
    bpy.ops.codim.add_torus(dimension=3)
    bpy.context.active_object.name = "Baked"
    bpy.ops.codim.bake()
    bpy.ops.codim.add_torus_curve(dimension=4)
    knot = bpy.context.active_object
    knot.name = "Knot"
    knot.codim.space = "AMBIENT"
    bpy.ops.codim.bake()
    bpy.ops.codim.add_torus(dimension=3)
    bpy.context.active_object.name = "Unbaked"
    path = tmp_path / "mixed.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def test_info_json_says_what_a_plain_blender_renders_right(mixed_file, tmp_path):
    """``./codim info --json`` from another folder: one JSON document on stdout and nothing else
    (Blender's "Read blend:" line goes to stderr), per object whether a Blender without Codim
    renders it right and why not; the text form says the same."""
    done = subprocess.run(
        [str(CODIM), "info", mixed_file.name, "--json"], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("{"), done.stdout[:300]
    report = json.loads(done.stdout)  # the whole of stdout
    assert "Read blend" in done.stderr
    assert {k: report[k] for k in ("schema", "file", "scene", "frame_start", "frame_end", "plain_blender")} == {
        "schema": 1,
        "file": str(mixed_file),
        "scene": "Scene",
        "frame_start": 1,
        "frame_end": 250,
        "plain_blender": False,
    }
    objects = {entry["name"]: entry for entry in report["objects"]}
    assert set(objects) == {"Live", "Baked", "Knot", "Unbaked"}
    assert {name: (e["state"], e["plain_blender"], e["needs"]) for name, e in objects.items()} == {
        "Live": ("live", True, None),
        "Baked": ("baked", False, "codim"),
        "Knot": ("baked", True, None),
        "Unbaked": ("not baked", False, "render"),
    }
    assert "'Sun' is animated" in objects["Baked"]["reason"] and objects["Knot"]["reason"] is None
    assert objects["Knot"]["k"] == 1 and objects["Knot"]["n"] == 4 and objects["Knot"]["points"] > 0
    text = subprocess.run([str(CODIM), "info", str(mixed_file)], capture_output=True, text=True, timeout=300)
    baked = next(line for line in text.stdout.splitlines() if "Baked:" in line)
    assert "needs Codim: baked at one frame, but the lamp 'Sun' is animated" in baked
    assert "Read blend" not in text.stdout


def test_a_folder_as_input_is_named_as_a_folder(cli, tmp_path, capsys):
    folder = tmp_path / "shot.blend"
    folder.mkdir()
    assert cli.main(["info", str(folder)]) == 1
    assert (
        capsys.readouterr().err
        == f"codim: error: {folder} is a folder, not a .blend file: give the .blend file inside it\n"
    )


def test_an_unknown_image_extension_leaves_no_folder(cli, scene_file, tmp_path, capsys):
    assert cli.main(["render", str(scene_file), "--frames", "1", "-o", str(tmp_path / "new" / "f_#.gif")]) == 1
    assert "unknown image extension '.gif'" in capsys.readouterr().err
    assert not (tmp_path / "new").exists()


def test_a_format_the_extension_contradicts_is_refused_before_rendering(cli, scene_file, tmp_path, capsys):
    out = tmp_path / "new" / "f_#.png"
    assert cli.main(["render", str(scene_file), "--frames", "1", "-o", str(out), "--format", "JPEG"]) == 1
    captured = capsys.readouterr()
    assert "--format JPEG and the extension '.png' of --output disagree" in captured.err
    assert "rendering" not in captured.out and not (tmp_path / "new").exists()


def test_an_output_that_takes_no_files_fails_before_baking(cli, scene_file, capsys):
    """/proc takes no new files, even for root (whose permission bits say yes): the bake is not run."""
    assert cli.main(["bake", str(scene_file), "-o", "/proc/codim-out.blend"]) == 1
    captured = capsys.readouterr()
    assert "baked" not in captured.out and captured.err.startswith("codim: error: the folder of --output")
    assert cli.main(["render", str(scene_file), "--frames", "1", "-o", "/proc/f_#.png"]) == 1
    assert "rendering" not in capsys.readouterr().out


# ------------------------------------------------------------------------------------------------
# ./codim never destroys a working environment


def _bare_env(home):
    """A farm service account's environment: no pyenv, no Python 3.13 on PATH, a home of its own."""
    return {"PATH": "/usr/bin:/bin", "HOME": str(home), "LANG": "C.UTF-8"}


def _venv_state(venv):
    return {
        p: p.stat().st_mtime_ns for p in (venv / ".codim-requirements", venv / "bin" / "python", venv / "pyvenv.cfg")
    }


def test_codim_runs_from_its_venv_without_a_python_on_path(scene_file, tmp_path):
    venv = CODIM.parent / ".venv"
    before = _venv_state(venv)
    done = subprocess.run(
        [str(CODIM), "info", scene_file.name, "--json"],
        cwd=tmp_path,
        env=_bare_env(tmp_path),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert {o["name"] for o in json.loads(done.stdout)["objects"]} == {"Torus", "Knot"}
    assert "setting up" not in done.stderr and "making it again" not in done.stderr
    assert _venv_state(venv) == before


@pytest.mark.skipif(os.geteuid() != 0 or not shutil.which("setpriv"), reason="needs root and setpriv")
def test_codim_as_another_user_says_what_it_needs_in_one_line(tmp_path):
    """As ``nobody`` (setpriv), who cannot run the venv's Python (it lives in root's home here) or
    write the repository: one line saying so and what to do; the venv is left as it is."""
    venv = CODIM.parent / ".venv"
    before = _venv_state(venv)
    public = pathlib.Path(tempfile.mkdtemp(prefix="codim-nobody-"))
    try:
        public.chmod(0o755)
        argv = ["setpriv", "--reuid=nobody", "--regid=nogroup", "--clear-groups", str(CODIM), "info", "x.blend"]
        done = subprocess.run(argv, cwd=public, env=_bare_env(public), capture_output=True, text=True, timeout=300)
    finally:
        shutil.rmtree(public)
    lines = done.stderr.splitlines()
    if done.returncode == 0 or lines[-1].startswith("codim: error: no such file"):
        pytest.skip("user nobody can run this venv's Python here")
    assert done.returncode == 1 and len(lines) == 1, done.stderr
    assert lines[0].startswith(f"codim: {venv} exists but its Python") and "as user nobody" in lines[0]
    assert "removes no venv" in lines[0]
    assert _venv_state(venv) == before


@pytest.mark.parametrize(
    ("python", "message"),
    [
        ("#!/bin/sh\necho 3.12\n", "runs Python 3.12"),  # a venv of another Python
        ("#!/bin/sh\nexit 1\n", "its Python (/made/elsewhere/python) cannot run"),  # one that cannot run
    ],
)
def test_codim_removes_no_venv_it_cannot_use(tmp_path, python, message):
    """A copy of ./codim beside a .venv it did not make: one line naming the venv and what to do;
    every file of the venv stays."""
    root = tmp_path / "repo"
    (root / "tests").mkdir(parents=True)
    shutil.copy2(CODIM, root / "codim")
    shutil.copy2(CODIM.parent / "tests" / "requirements.txt", root / "tests" / "requirements.txt")
    (root / ".venv" / "bin").mkdir(parents=True)
    (root / ".venv" / "bin" / "python").write_text(python)
    (root / ".venv" / "bin" / "python").chmod(0o755)
    (root / ".venv" / "pyvenv.cfg").write_text("home = /made/elsewhere\n")
    (root / ".venv" / "work.txt").write_text("someone's")
    done = subprocess.run(
        [str(root / "codim"), "info", "x.blend"], env=_bare_env(tmp_path), capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 1 and len(done.stderr.splitlines()) == 1, done.stderr
    assert message in done.stderr and "removes no venv" in done.stderr
    assert (root / ".venv" / "work.txt").read_text() == "someone's" and (root / ".venv" / "bin" / "python").is_file()
