# SPDX-License-Identifier: GPL-3.0-or-later
"""Codim's command line: ``blender -c codim bake|render|info scene.blend ...`` (registered with
``bpy.utils.register_cli_command``; ``./codim bake|render|info`` runs the same :func:`main` in the
bpy wheel). ``bake`` opens the file, bakes the named (or all) Codim objects, optionally at one
frame, and saves a copy to ``--output`` (the input is never written unless ``--output`` names it);
``render`` renders a frame range, baking every frame, to files named from a ``####`` pattern
(``frame_files``: a farm's chunks, each with its own ``--frames``, never write each other's files);
``info`` lists the Codim objects and, per object, whether a Blender without Codim renders it right
(``plain_render``); ``info --json`` prints the same as one JSON document (README "Command line" gives
its schema) and nothing else on stdout. Paths are taken as Blender takes them (``blend_files``).
Live objects count as Codim objects: ``info`` marks them live, ``bake`` keeps in their data the
colours Live shows (``shown.keep``; one line instead where modifiers change the number of points)
and leaves Live on, ``render`` lets them shade themselves. One progress line per object or frame
goes to stdout, errors to stderr. Exit status: 0 done, 1 a user error (missing file, not a .blend,
unknown object, failed bake or render, an output that cannot be written), 2 bad usage; never a
Python traceback.
"""

import argparse
import json
import os
import sys
import time

import bpy

from ..bake import auto_rebake, bake, plain_render
from ..data import codim_modifiers, ndstore, scene_data, shown
from ..data import objects as blender_objects
from . import blend_files, frame_files
from .blend_files import UserError

PROG = "blender -c codim"

_handle = None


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
        type=frame_files.frame_list,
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
        choices=sorted(set(frame_files.FORMATS.values())),
        help="image format when --output has no extension (default: the file's own)",
    )
    render.add_argument("--samples", type=frame_files.positive, help="render samples (Cycles and EEVEE)")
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


def _say(text):
    print(f"codim: {text}", flush=True)


def _scene(name):
    if name is None:
        return bpy.context.scene
    scene = bpy.data.scenes.get(name)
    if scene is None:
        raise UserError(f"no scene {name!r}; scenes: {', '.join(s.name for s in bpy.data.scenes)}")
    return scene


def _chosen(scene, names):
    if names is None:
        objects = bake.codim_objects(scene)
        if not objects:
            raise UserError(f"scene {scene.name!r} has no Codim objects to bake")
        return objects
    objects = []
    for name in (part.strip() for part in names.split(",")):
        if not name:
            continue
        obj = scene.objects.get(name)
        if obj is None:
            known = ", ".join(o.name for o in bake.codim_objects(scene)) or "none"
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
    with auto_rebake.suspended():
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


def _cmd_bake(args):
    blend_relative = args.output.startswith("//")
    if not blend_relative:  # checked before the work; a //-path once the input names its folder
        blend_files.check_output(blend_files.resolve(args.output))
    path = blend_files.open_blend(args.blend)
    output = blend_files.resolve(args.output, path)
    blend_files.check_output(output)
    scene = _scene(args.scene)
    if args.frame is not None:
        with auto_rebake.suspended():  # frame changes bake nothing on their own: we bake after them
            scene.frame_set(args.frame)
    objects = _chosen(scene, args.objects)
    _say(f"baking {len(objects)} object(s) of {os.path.basename(path)} at frame {scene.frame_current}")
    points = _bake_all(objects, scene)
    blend_files.save_copy(output)
    _say(f"saved {output} ({points:,} points baked)")
    return 0


def _image_format(scene, extension, requested):
    """Set the image format ``scene`` renders to from the output's ``extension`` or, without one,
    ``--format`` (``requested``); else keep the file's own, unless that is a movie."""
    formats = frame_files.FORMATS
    if extension in formats:
        if requested and requested != formats[extension]:
            raise UserError(f"--format {requested} and the extension {extension!r} of --output disagree")
        frame_files.set_format(scene, formats[extension])
    elif extension:
        raise UserError(f"unknown image extension {extension!r}; use one of {', '.join(sorted(formats))}")
    elif requested:
        frame_files.set_format(scene, requested)
    elif scene.render.is_movie_format:
        raise UserError(
            f"the file renders to a movie ({scene.render.image_settings.file_format}): give --output an "
            f"image extension, one of {', '.join(sorted(formats))}"
        )


def _cmd_render(args):
    path = blend_files.open_blend(args.blend)
    scene = _scene(args.scene)
    if scene.camera is None:
        raise UserError(f"scene {scene.name!r} has no camera to render with")
    frames = args.frames
    pattern = blend_files.resolve(args.output, path)
    extension = frame_files.output_extension(pattern)  # checked before any folder is made
    _image_format(scene, extension, args.format)
    folder = os.path.dirname(frame_files.frame_filename(pattern, frames[0]))
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as error:
        raise UserError(f"cannot make the folder of --output {folder}: {error.strerror or error}") from None
    blend_files.writable_folder(folder, "--output")
    scene.render.use_file_extension = not extension  # none given: Blender adds the format's, as it does
    if args.samples is not None:
        if hasattr(scene, "cycles"):
            scene.cycles.samples = args.samples
        if hasattr(scene, "eevee"):
            scene.eevee.taa_render_samples = args.samples
    objects = bake.codim_objects(scene)
    baked = [obj for obj in objects if not codim_modifiers.is_live(obj)]  # live ones shade themselves
    live_count = len(objects) - len(baked)
    _say(
        f"rendering frames {frame_files.frames_text(frames)} of {os.path.basename(path)} "
        f"({len(objects)} Codim object(s)" + (f", {live_count} live" if live_count else "") + ")"
    )
    for frame in frames:
        started = time.perf_counter()
        with auto_rebake.suspended():  # the frame change bakes nothing: we bake next
            scene.frame_set(frame)
        _bake_all(baked, scene, prefix=f"frame {frame}: ")
        target = frame_files.frame_filename(pattern, frame)
        scene.render.filepath = target
        with auto_rebake.suspended():
            result = bpy.ops.render.render(write_still=True, scene=scene.name)
        if not extension:
            target += scene.render.file_extension
        if result != {"FINISHED"} or not os.path.exists(target):
            raise UserError(f"rendering frame {frame} failed")
        _say(f"frame {frame}: wrote {target} in {time.perf_counter() - started:.2f} s")
    return 0


SCHEMA = 1
"""The version of ``info --json``'s document (README "Command line"); raised when a field changes."""


def info(path, scene):
    """What ``info`` reports, as ``info --json`` prints it (README "Command line" has the schema)."""
    needs = plain_render.needs(scene)
    objects = []
    for obj in bake.codim_objects(scene):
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
    path = blend_files.open_blend(args.blend)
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
