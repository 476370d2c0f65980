# SPDX-License-Identifier: GPL-3.0-or-later
"""Codim's command line: ``blender -c codim bake|render|info scene.blend ...`` (registered with
``bpy.utils.register_cli_command``; ``./codim bake|render|info`` runs the same :func:`main` in the
bpy wheel). ``bake`` opens the file, bakes the named (or all) Codim objects, optionally at one
frame, and saves a copy to ``--output`` (the input is never written unless ``--output`` names it);
``render`` renders a frame range, baking every frame, to files named from a ``####`` pattern;
``info`` lists the Codim objects and, per object, whether a Blender without Codim renders it right
(``plain_render``); ``info --json`` prints the same as one JSON document (README "Command line" gives
its schema) and nothing else on stdout. One progress line per object or frame goes to stdout,
errors to stderr. Exit status: 0 done, 1 a user error (missing file, not a .blend, unknown object, failed
bake or render, an output that cannot be written), 2 bad usage; never a Python traceback.

Paths take the forms Blender takes: absolute, relative to the folder the command was started in
(``CODIM_CALLER_CWD`` when set: ``./codim`` changes folder and passes the caller's on; else the
current one), ``~`` for the home folder, and for outputs ``//`` relative to the folder of the input
.blend (Blender's blend-relative prefix).

Live objects count as Codim objects: ``info`` marks them live, ``bake`` keeps in their data the
colours Live shows (``shown.keep``; one line instead where modifiers change the number of points)
and leaves Live on, ``render`` lets them shade themselves. Inputs may be Blender's backups
(``.blend1``, ``.blend2``...); a ``render --output`` without an extension gets the file's format's.

Render farms: ``render`` writes each frame to a name that depends only on the pattern and the frame
number (``frame_####.png`` -> ``frame_0007.png``, ``-1`` -> ``frame_-0001.png`` as Blender names
pre-roll frames), so a manager can split a range into chunks, each with its own ``--frames``
(Blender's and the farms' list syntax: ``1-10``, ``-5--1``, ``1,3,5..7``, ``1-9:2``); chunks never
write each other's files. The job definitions Codim ships (``farm/``, README "Render farms") run
Blender itself, which renders live objects and objects baked under a still light without Codim
(``plain_render`` says which), or, when asked, this ``render`` on workers that have Codim.
"""

import argparse
import contextlib
import ctypes
import json
import os
import re
import sys
import tempfile
import time

import bpy

from ..bake import auto_rebake as live
from ..bake import bake, plain_render
from ..data import codim_modifiers, ndstore, scene_data, shown
from ..data import objects as blender_objects

PROG = "blender -c codim"

_handle = None


class UserError(Exception):
    """A mistake the user can fix: printed on stderr, exit status 1."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse would sys.exit(2) from here; main() turns it into a return
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _parser():
    parser = _Parser(prog=PROG, description="Bake and render Codim scenes without the interface.")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True

    bake = commands.add_parser(
        "bake",
        help="bake Codim objects and save the result to a new file",
        description="Open BLEND, bake its Codim objects and save a copy to --output.",
    )
    bake.add_argument("blend", help="the .blend file to read (never written unless --output names it)")
    bake.add_argument("--output", "-o", required=True, help="the .blend file to write")
    bake.add_argument("--objects", help="comma-separated object names (default: every Codim object)")
    bake.add_argument("--frame", type=int, help="bake at this frame (default: the file's current frame)")
    bake.add_argument("--scene", help="scene name (default: the file's active scene)")

    render = commands.add_parser(
        "render",
        help="bake and render a frame range",
        description="Open BLEND and, for every frame, bake and render it to a file.",
    )
    render.add_argument("blend", help="the .blend file to read (never written)")
    render.add_argument(
        "--frames",
        required=True,
        type=frame_list,
        help="the frames: N, A-B or A..B (inclusive), A-B:S (every S-th), comma lists of these; negative frames "
        "(pre-roll) too: -5--1, -2..3",
    )
    render.add_argument(
        "--output",
        "-o",
        required=True,
        help="file name pattern; the run of # becomes the zero-padded frame number, e.g. out/frame_####.png "
        "(without an extension, out/frame_####, Blender adds the file's format's)",
    )
    render.add_argument(
        "--format",
        choices=sorted(set(_FORMATS.values())),
        help="image format when --output has no extension (default: the file's own)",
    )
    render.add_argument("--samples", type=_positive, help="render samples (Cycles and EEVEE)")
    render.add_argument("--scene", help="scene name (default: the file's active scene)")

    info = commands.add_parser(
        "info",
        help="list the Codim objects of a file",
        description="List the Codim objects of BLEND with their settings.",
    )
    info.add_argument("blend", help="the .blend file to read")
    info.add_argument("--scene", help="scene name (default: the file's active scene)")
    info.add_argument("--json", action="store_true", help="print one JSON document (schema: README) and nothing else")
    return parser


_PART = re.compile(r"\s*(-?\d+)\s*(?:(?:-|\.\.)\s*(-?\d+)\s*(?::\s*(\d+)\s*)?)?")


def frame_list(text):
    """The frames ``text`` names, in order, each once: comma-separated parts ``N``, ``A-B`` or
    ``A..B`` (inclusive; Blender's ``-f`` and the farms' forms) and ``A-B:S`` (every S-th from A, as
    Open Job Description writes steps); negative frames too (``-5--1``, ``-2..3``)."""
    frames = []
    for part in text.split(","):
        match = _PART.fullmatch(part)
        if not match:
            raise argparse.ArgumentTypeError(f"expected frames like 1-10, -5--1 or 1,3,5..7, got {text!r}")
        start = int(match.group(1))
        end = int(match.group(2)) if match.group(2) is not None else start
        step = int(match.group(3) or 1)
        if end < start:
            raise argparse.ArgumentTypeError(f"the range {part.strip()!r} ends before it starts")
        if step < 1:
            raise argparse.ArgumentTypeError(f"the step of {part.strip()!r} must be at least 1")
        frames.extend(range(start, end + 1, step))
    return list(dict.fromkeys(frames))


def frames_text(frames):
    """``frames`` written short, runs of consecutive frames as ``A..B`` (``1..3,7``)."""
    parts, run = [], [frames[0]]
    for frame in frames[1:] + [None]:
        if frame is not None and frame == run[-1] + 1:
            run.append(frame)
            continue
        parts.append(f"{run[0]}..{run[-1]}" if len(run) > 1 else f"{run[0]}")
        run = [frame]
    return ",".join(parts)


def _positive(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, got {value}")
    return value


def frame_number(frame, digits):
    """``frame`` as Blender writes it for a run of ``digits`` '#' (C's ``%.*d``: the digits padded,
    a minus sign before them: -1 -> ``-0001``)."""
    return f"{'-' if frame < 0 else ''}{abs(frame):0{digits}d}"


def frame_filename(pattern, frame):
    """The file a frame renders to: the last run of '#' in ``pattern`` replaced by the frame number
    zero-padded to its length (``frame_####.png``, 7 -> ``frame_0007.png``, -1 -> ``frame_-0001.png``);
    without '#', ``_####`` goes before the extension."""
    directory, name = os.path.split(pattern)
    runs = list(re.finditer(r"#+", name))
    if runs:
        run = runs[-1]
        number = frame_number(frame, len(run.group()))
        name = name[: run.start()] + number + name[run.end() :]
    else:
        stem, extension = os.path.splitext(name)
        name = f"{stem}_{frame_number(frame, 4)}{extension}"
    return os.path.join(directory, name)


def output_extension(pattern):
    """The image extension ``pattern`` names, lower case, or '' when it has none (``frame_####``,
    ``frame.####``: Blender then adds the format's own)."""
    extension = os.path.splitext(os.path.basename(pattern))[1].lower()
    return "" if "#" in extension else extension


_FORMATS = {
    ".png": "PNG",
    ".jpg": "JPEG",
    ".jpeg": "JPEG",
    ".exr": "OPEN_EXR",
    ".tif": "TIFF",
    ".tiff": "TIFF",
    ".bmp": "BMP",
    ".webp": "WEBP",
}


def _say(text):
    print(f"codim: {text}", flush=True)


CALLER_CWD = "CODIM_CALLER_CWD"
"""Environment variable naming the folder relative paths are resolved in (set by ``./codim``)."""


def resolve(text, blend=None):
    """The absolute path ``text`` names: ``~`` expanded; ``//`` relative to the folder of the .blend
    file ``blend`` (a UserError without one); other relative paths in :data:`CALLER_CWD` or, when
    that is not set, the current folder."""
    if text.startswith("//"):
        if blend is None:
            raise UserError(
                f"{text!r} starts with //, Blender's prefix for a path relative to the open .blend "
                "file, but no file is open yet: give the input as a relative or absolute path"
            )
        return os.path.normpath(os.path.join(os.path.dirname(blend), text[2:]))
    path = os.path.expanduser(text)
    if not os.path.isabs(path):
        path = os.path.join(os.environ.get(CALLER_CWD) or os.getcwd(), path)
    return os.path.normpath(path)


def writable_folder(folder, what):
    """Raise UserError unless ``folder`` is an existing folder this process can write a file into
    (tried with a file of its own: permissions alone do not say it, e.g. /proc as root)."""
    if not os.path.isdir(folder):
        problem = "is a file, not a folder" if os.path.exists(folder) else "does not exist"
        raise UserError(f"the folder of {what} {problem}: {folder}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UserError(f"the folder of {what} is not writable: {folder}")
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".codim-write-test-"):
            pass
    except OSError as error:
        raise UserError(f"the folder of {what} cannot hold new files ({error.strerror or error}): {folder}") from None


@contextlib.contextmanager
def _stdout_to_stderr():
    """Blender's own messages while a file is read (``Read blend: ...``, written by its C code on
    file descriptor 1) go to stderr: stdout holds the command's output only (``info --json``)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        _flush_c_stdio()  # Blender's log may sit in C's stdout buffer: out before fd 1 is put back
        os.dup2(saved, 1)
        os.close(saved)


def _flush_c_stdio():
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to ask (not on Linux or macOS): nothing buffered to lose
        pass


def _open(path):
    path = resolve(path)
    if os.path.isdir(path):
        raise UserError(f"{path} is a folder, not a .blend file: give the .blend file inside it")
    if not os.path.isfile(path):
        raise UserError(f"no such file: {path}")
    if not re.search(r"\.blend\d*$", path.lower()):  # .blend1, .blend2...: Blender's backups open too
        raise UserError(f"not a .blend file: {path}")
    try:
        with _stdout_to_stderr():
            bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
    except RuntimeError as error:
        raise UserError(f"could not open {path}: {str(error).strip()}") from None
    return path


def _scene(name):
    if name is None:
        return bpy.context.scene
    scene = bpy.data.scenes.get(name)
    if scene is None:
        raise UserError(f"no scene {name!r}; scenes: {', '.join(s.name for s in bpy.data.scenes)}")
    return scene


def codim_objects(scene):
    """Objects of ``scene`` the command line bakes by default: those made by Codim (or baked by it
    before) that can be baked, live ones included."""
    return bake.codim_objects(scene)


def _chosen(scene, names):
    if names is None:
        objects = codim_objects(scene)
        if not objects:
            raise UserError(f"scene {scene.name!r} has no Codim objects to bake")
        return objects
    objects = []
    for name in (part.strip() for part in names.split(",")):
        if not name:
            continue
        obj = scene.objects.get(name)
        if obj is None:
            known = ", ".join(o.name for o in codim_objects(scene)) or "none"
            raise UserError(f"no object {name!r} in scene {scene.name!r} (Codim objects: {known})")
        if not bake.bakeable(obj):
            raise UserError(f"object {name!r} ({obj.type.lower()}) cannot be baked")
        objects.append(obj)
    if not objects:
        raise UserError("--objects names no object")
    return objects


def _bake_all(objects, scene, prefix=""):
    """Bake ``objects`` one by one with a progress line each; returns the total points. A live
    object keeps in its data the colours Live shows (``shown.keep``), or says in one line why it
    cannot (its modifiers change the number of points) and stays as it is."""
    total = 0
    with live.suspended():
        for index, obj in enumerate(objects, 1):
            started = time.perf_counter()
            what = ""
            if codim_modifiers.is_live(obj):
                points, reason = shown.keep(obj, scene_data.depsgraph(scene))
                if reason is not None:
                    _say(f"{prefix}{obj.name} [{index}/{len(objects)}] is live and left as it is: {reason}")
                    continue
                what = " (the colours Live shows)"
            else:
                try:
                    points = bake.bake_object(obj, scene)
                except bake.BakeError as error:
                    raise UserError(f"baking {obj.name!r} failed: {error}") from None
            total += int(points or 0)
            _say(
                f"{prefix}baked {obj.name} [{index}/{len(objects)}]: {int(points or 0):,} points{what} in "
                f"{time.perf_counter() - started:.2f} s"
            )
    return total


@contextlib.contextmanager
def _quiet_frames():
    """Frame changes bake nothing on their own (we bake explicitly after them)."""
    with live.suspended():
        yield


def _check_output(output):
    if not output.lower().endswith(".blend"):
        raise UserError(f"--output must name a .blend file: {output}")
    if os.path.isdir(output):
        raise UserError(f"--output names a folder, not a .blend file: {output}")
    writable_folder(os.path.dirname(output), "--output")
    if os.path.exists(output) and not os.access(output, os.W_OK):
        raise UserError(f"--output exists and cannot be overwritten: {output}")


def _save_copy(output):
    try:
        bpy.ops.wm.save_as_mainfile(filepath=output, copy=True)
    except RuntimeError as error:
        raise UserError(f"could not write {output}: {str(error).strip()}") from None
    if not os.path.isfile(output):
        raise UserError(f"could not write {output}")


def _cmd_bake(args):
    blend_relative = args.output.startswith("//")
    if not blend_relative:  # checked before the work; a //-path once the input names its folder
        _check_output(resolve(args.output))
    path = _open(args.blend)
    output = resolve(args.output, path)
    _check_output(output)
    scene = _scene(args.scene)
    if args.frame is not None:
        with _quiet_frames():
            scene.frame_set(args.frame)
    objects = _chosen(scene, args.objects)
    _say(f"baking {len(objects)} object(s) of {os.path.basename(path)} at frame {scene.frame_current}")
    points = _bake_all(objects, scene)
    _save_copy(output)
    _say(f"saved {output} ({points:,} points baked)")
    return 0


def _cmd_render(args):
    path = _open(args.blend)
    scene = _scene(args.scene)
    if scene.camera is None:
        raise UserError(f"scene {scene.name!r} has no camera to render with")
    frames = args.frames
    pattern = resolve(args.output, path)
    extension = output_extension(pattern)  # checked before any folder is made
    if extension in _FORMATS:
        if args.format and args.format != _FORMATS[extension]:
            raise UserError(f"--format {args.format} and the extension {extension!r} of --output disagree")
        _set_format(scene, _FORMATS[extension])
    elif extension:
        raise UserError(f"unknown image extension {extension!r}; use one of {', '.join(sorted(_FORMATS))}")
    elif args.format:
        _set_format(scene, args.format)
    elif scene.render.is_movie_format:
        raise UserError(
            f"the file renders to a movie ({scene.render.image_settings.file_format}): give --output an "
            f"image extension, one of {', '.join(sorted(_FORMATS))}"
        )
    folder = os.path.dirname(frame_filename(pattern, frames[0]))
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as error:
        raise UserError(f"cannot make the folder of --output {folder}: {error.strerror or error}") from None
    writable_folder(folder, "--output")
    scene.render.use_file_extension = not extension  # none given: Blender adds the format's, as it does
    if args.samples is not None:
        if hasattr(scene, "cycles"):
            scene.cycles.samples = args.samples
        if hasattr(scene, "eevee"):
            scene.eevee.taa_render_samples = args.samples
    objects = codim_objects(scene)
    baked = [obj for obj in objects if not codim_modifiers.is_live(obj)]  # live ones shade themselves
    live_count = len(objects) - len(baked)
    _say(
        f"rendering frames {frames_text(frames)} of {os.path.basename(path)} ({len(objects)} Codim object(s)"
        + (f", {live_count} live" if live_count else "")
        + ")"
    )
    for frame in frames:
        started = time.perf_counter()
        with _quiet_frames():
            scene.frame_set(frame)
        _bake_all(baked, scene, prefix=f"frame {frame}: ")
        target = frame_filename(pattern, frame)
        scene.render.filepath = target
        with _quiet_frames():
            result = bpy.ops.render.render(write_still=True, scene=scene.name)
        if not extension:
            target += scene.render.file_extension
        if result != {"FINISHED"} or not os.path.exists(target):
            raise UserError(f"rendering frame {frame} failed")
        _say(f"frame {frame}: wrote {target} in {time.perf_counter() - started:.2f} s")
    return 0


def _set_format(scene, name):
    settings = scene.render.image_settings
    if hasattr(settings, "media_type"):  # Blender 5: the media type first, then its format
        settings.media_type = "MULTI_LAYER_IMAGE" if name == "OPEN_EXR_MULTILAYER" else "IMAGE"
    settings.file_format = name


SCHEMA = 1
"""The version of ``info --json``'s document (README "Command line"); raised when a field changes."""


def info(path, scene):
    """What ``info`` reports, as ``info --json`` prints it (README "Command line" has the schema)."""
    needs = plain_render.needs(scene)
    objects = []
    for obj in codim_objects(scene):
        settings = obj.codim
        k, n = blender_objects.dimensions(obj)
        if codim_modifiers.is_live(obj):
            state = "live"
        else:
            state = "baked" if ndstore.SHADING in obj.data.attributes else "not baked"
        need = needs.get(obj.name)
        objects.append(
            {
                "name": obj.name,
                "kind": settings.kind,
                "k": k,
                "n": n,
                "space": settings.space,
                "compensation": settings.compensation,
                "compensation_text": blender_objects.compensation_text(obj),
                "points": ndstore.point_count(obj.data),
                "state": state,
                "plain_blender": need is None,
                "needs": None if need is None else need["needs"],
                "reason": None if need is None else need["reason"],
            }
        )
    return {
        "schema": SCHEMA,
        "file": path,
        "scene": scene.name,
        "frame_start": scene.frame_start,
        "frame_end": scene.frame_end,
        "frame_step": scene.frame_step,
        "plain_blender": all(entry["plain_blender"] for entry in objects),
        "objects": objects,
    }


def _cmd_info(args):
    path = _open(args.blend)
    report = info(path, _scene(args.scene))
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"{os.path.basename(path)}, scene {report['scene']!r}: {len(report['objects'])} Codim object(s)")
    for entry in report["objects"]:
        plain = "a plain Blender renders it right" if entry["plain_blender"] else f"needs Codim: {entry['reason']}"
        print(
            f"  {entry['name']}: kind {entry['kind']}, k={entry['k']}, n={entry['n']}, space {entry['space']}, "
            f"compensation {entry['compensation']} ({entry['compensation_text']}), {entry['points']:,} points, "
            f"{entry['state']}; {plain}"
        )
    return 0


_COMMANDS = {"bake": _cmd_bake, "render": _cmd_render, "info": _cmd_info}


def _joined(argv):
    """``--frames -5--1`` read as ``--frames=-5--1``: argparse takes a value starting with '-' for
    an option unless it is joined to its option."""
    out = []
    for i, arg in enumerate(argv):
        if i and argv[i - 1] == "--frames" and arg.startswith("-") and out and out[-1] == "--frames":
            out[-1] = f"--frames={arg}"
        else:
            out.append(arg)
    return out


def main(argv):
    """Run the command line with ``argv`` (without the program name); returns the exit status."""
    try:
        args = _parser().parse_args(_joined(list(argv)))
    except SystemExit as exit_:
        return 0 if exit_.code in (0, None) else 2
    try:
        return _COMMANDS[args.command](args)
    except UserError as error:
        print(f"codim: error: {error}", file=sys.stderr, flush=True)
        return 1
    except OSError as error:  # a file system failure we did not foresee: still a message, not a traceback
        print(f"codim: error: {error}", file=sys.stderr, flush=True)
        return 1


classes = ()


def register():
    global _handle
    if hasattr(bpy.utils, "register_cli_command"):  # Blender 4.2 and newer
        _handle = bpy.utils.register_cli_command("codim", main)


def unregister():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
