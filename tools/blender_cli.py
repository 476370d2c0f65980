"""Blender's own command line, read by ``tools/blender`` and run in the PyPI bpy wheel, for tests of
what a render-farm worker runs (``blender -b scene.blend -o out/frame_#### -F PNG -s 1 -e 2 -a``,
``blender -c codim render ...``). Arguments are processed in order, as Blender does: a file name
opens it; ``-o/--render-output``, ``-F/--render-format``, ``-x/--use-extension``, ``-E/--engine``,
``-s/--frame-start``, ``-e/--frame-end``, ``-j/--frame-jump`` and ``-t/--threads`` set the scene's
render settings; ``-f/--render-frame N[,M,A..B]`` and ``-a/--render-anim`` render and write;
``--python-expr EXPR`` and ``-P/--python FILE`` run Python; ``-c/--command NAME ARGS...`` runs a
registered command with every remaining argument and exits with its status; ``--`` ends Blender's
arguments. ``-b``, ``-y``, ``-Y``, ``--factory-startup``, ``-noaudio`` and ``--log-level X`` are
accepted and change nothing (the wheel is always in the background). Unlike Blender, a failed
render or a Python error with ``--python-exit-code N`` ends the run with a non-zero status, and an
unknown argument is an error. ``CODIM_PLAIN_BLENDER=1``: Codim is not installed.
"""

import os
import shutil
import sys
import tempfile
import traceback

import blender_wheel

HOME = tempfile.mkdtemp(prefix="codim-blender-cli-")
"""Blender's user folders for this run (isolated from the user's own), removed at the end."""

_FORMATS = {"EXR": "OPEN_EXR", "MULTILAYER": "OPEN_EXR_MULTILAYER"}
_IGNORED = {"-b", "--background", "-y", "--enable-autoexec", "-Y", "--disable-autoexec", "--factory-startup"}
_IGNORED |= {"-noaudio", "--disable-crash-handler", "--quiet", "-q"}
_IGNORED_WITH_VALUE = {"--log-level", "--log", "--env-system-scripts"}


class Fail(Exception):
    """An argument Blender would reject, or a failed render: one line on stderr, exit 1."""


def _frames(text, scene):
    """The frames of ``-f``: N, +N/-N relative to the end/start... as Blender reads them (comma lists,
    A..B ranges)."""
    frames = []
    for part in text.split(","):
        low, _, high = part.partition("..")
        try:
            values = [_frame(low, scene), _frame(high, scene) if high else None]
        except ValueError:
            raise Fail(f"'-f' needs frame numbers, not {text!r}") from None
        if values[1] is None:
            frames.append(values[0])
        else:
            frames.extend(range(values[0], values[1] + 1))
    return frames


def _frame(text, scene):
    text = text.strip()
    if text.startswith("+"):
        return scene.frame_start + int(text[1:])
    if text.startswith("-") and text != "-0":
        return scene.frame_end - int(text[1:])
    return int(text)


def _value(args, i, name):
    if i + 1 >= len(args):
        raise Fail(f"'{name}' needs a value")
    return args[i + 1]


def _render_path(text):
    """Blender's ``-o``: '//' stays relative to the .blend file, other relative paths to the
    current folder."""
    return text if text.startswith("//") or os.path.isabs(text) else os.path.abspath(text)


def _render(bpy, **options):
    try:
        result = bpy.ops.render.render(**options)
    except RuntimeError as error:
        raise Fail(f"render failed: {str(error).strip()}") from None
    if result != {"FINISHED"}:
        raise Fail(f"render failed: {result}")


def run(args):
    """Process Blender's command line ``args`` (without the program name); returns the exit status."""
    if os.environ.get("CODIM_PLAIN_BLENDER") == "1":
        for name in ("EXTENSIONS", "CONFIG", "SCRIPTS"):
            os.environ[f"BLENDER_USER_{name}"] = os.path.join(HOME, name.lower())
        codim = None
    else:
        codim = blender_wheel.start(HOME)
    import bpy

    commands = {} if codim is None else {"codim": codim.operators.cli.main}
    python_exit_code = 0
    i = 0
    while i < len(args):
        arg = args[i]
        scene = bpy.context.scene
        if arg == "--":
            break
        if arg in _IGNORED:
            i += 1
            continue
        if arg in _IGNORED_WITH_VALUE or arg in {"-t", "--threads"}:
            value = _value(args, i, arg)
            if arg in {"-t", "--threads"}:
                scene.render.threads_mode = "AUTO" if value == "0" else "FIXED"
                if value != "0":
                    scene.render.threads = int(value)
            i += 2
            continue
        if arg in {"-c", "--command"}:
            name = _value(args, i, arg)
            if name not in commands:
                known = ", ".join(sorted(commands)) or "none (Codim is not installed)"
                raise Fail(f"unrecognized command {name!r}; registered commands: {known}")
            return int(commands[name](args[i + 2 :]) or 0)
        if arg in {"-o", "--render-output"}:
            scene.render.filepath = _render_path(_value(args, i, arg))
        elif arg in {"-F", "--render-format"}:
            value = _value(args, i, arg)
            try:
                scene.render.image_settings.file_format = _FORMATS.get(value, value)
            except TypeError:
                raise Fail(f"'-F' does not know the format {value!r}") from None
        elif arg in {"-x", "--use-extension"}:
            scene.render.use_file_extension = _value(args, i, arg) != "0"
        elif arg in {"-E", "--engine"}:
            value = _value(args, i, arg)
            try:
                scene.render.engine = value
            except TypeError:
                raise Fail(f"'-E' does not know the engine {value!r}") from None
        elif arg in {"-s", "--frame-start"}:
            scene.frame_start = _frame(_value(args, i, arg), scene)
        elif arg in {"-e", "--frame-end"}:
            scene.frame_end = _frame(_value(args, i, arg), scene)
        elif arg in {"-j", "--frame-jump"}:
            scene.frame_step = int(_value(args, i, arg))
        elif arg in {"-f", "--render-frame"}:
            pattern = scene.render.filepath
            try:
                for frame in _frames(_value(args, i, arg), scene):
                    scene.frame_set(frame)
                    scene.render.filepath = scene.render.frame_path(frame=frame)  # '#' numbered, as -f does
                    _render(bpy, write_still=True)
            finally:
                scene.render.filepath = pattern
        elif arg in {"-a", "--render-anim"}:
            _render(bpy, animation=True)
            i += 1
            continue
        elif arg in {"--python-exit-code"}:
            python_exit_code = int(_value(args, i, arg))
        elif arg in {"--python-expr", "-P", "--python"}:
            value = _value(args, i, arg)
            source = value if arg == "--python-expr" else open(value, encoding="utf-8").read()
            try:
                exec(compile(source, "<string>" if arg == "--python-expr" else value, "exec"), {"__name__": "__main__"})
            except Exception:
                traceback.print_exc()
                if python_exit_code:
                    return python_exit_code
        elif arg.startswith("-"):
            raise Fail(f"unknown argument {arg!r} (tools/blender reads a subset of Blender's command line)")
        else:
            path = os.path.abspath(arg)
            if not os.path.isfile(path):
                raise Fail(f"cannot read file {path!r}: no such file")
            try:
                bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
            except RuntimeError as error:
                raise Fail(f"cannot read file {path!r}: {str(error).strip()}") from None
            i += 1
            continue
        i += 2
    return 0


def main():
    try:
        status = run(sys.argv[1:])
    except Fail as error:
        print(f"tools/blender: error: {error}", file=sys.stderr, flush=True)
        status = 1
    sys.stdout.flush()
    sys.stderr.flush()
    shutil.rmtree(HOME, ignore_errors=True)
    os._exit(status)  # the bpy wheels do not all shut down cleanly (see tests/blender/conftest.py)


if __name__ == "__main__":
    main()
