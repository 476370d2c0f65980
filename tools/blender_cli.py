"""Blender's own command line, read by ``tools/blender`` and run in the PyPI bpy wheel, for tests of
what a render-farm worker runs (``blender -b scene.blend -o out/frame_#### -F PNG -s 1 -e 2 -a``,
``blender -c codim render ...``). It follows Blender 4.2-5.3's ``creator_args.cc`` (the manual's
"Command Line Arguments"), argument by argument, in order:

- a file name opens it (``-b`` prints the short version line, as Blender does);
- ``-o/--render-output`` sets the output path ('//' relative to the .blend file; '#' runs the
  zero-padded frame number; without '#', Blender's frame-file naming appends ``####``);
  ``-F/--render-format``, ``-x/--use-extension``, ``-E/--engine``, ``-t/--threads``,
  ``-S/--scene`` and ``-j/--frame-jump`` set the scene's render settings;
- ``-s/-e`` set the range, ``+N``/``-N`` relative as Blender reads them (``-s +N`` = start + N,
  ``-s -N`` = start - N; ``-e +N`` = end + N, ``-e -N`` = end - N);
- ``-f/--render-frame`` renders a frame list: ``N``, ``A..B`` ranges, comma lists (``1,3,5..7``),
  ``+N`` = start + N and ``-N`` = end - N + 1 (``-f -1`` is the last frame), each frame written as
  ``-a`` would write it; ``-a/--render-anim`` renders start..end by the frame step;
- ``--python FILE``, ``--python-text NAME``, ``--python-expr EXPR`` run Python;
  ``--python-exit-code N`` makes a Python error end the run with status N;
- ``-c/--command NAME ARGS...`` runs a registered command with every remaining argument and exits
  with its status (``-c help`` lists them); ``--`` ends Blender's arguments;
- information: ``-v/--version`` (Blender's format: ``Blender X.Y.Z`` and the build lines),
  ``-h/--help``, ``-E help``, ``-F help``, ``-c help``, each exiting 0.

Messages for a bad value are Blender's own (``Error: not a number '-f / --render-frame x'.``) and,
as in Blender, the run goes on. Where tools/blender differs from Blender it is stricter, so a test
cannot pass on a silent failure: a failed render, an unreadable file, a Python error under
``--python-exit-code`` and an unknown argument end the run with status 1 (Blender 4.2-5.3 may go on
or exit 0). ``-b``, ``-y``, ``-Y``, ``--factory-startup``, ``-noaudio``... are accepted and change
nothing (the wheel is always in the background). ``CODIM_PLAIN_BLENDER=1``: Codim is not installed.
"""

import os
import shutil
import sys
import tempfile
import traceback

HOME = tempfile.mkdtemp(prefix="codim-blender-cli-")
"""Blender's user folders for this run (isolated from the user's own), removed at the end."""

MINAFRAME, MAXFRAME = -1048574, 1048574
"""Blender's frame limits (DNA_scene_types.h): -f, -s and -e clamp to them."""

_FORMATS = {"TGA": "TARGA", "RAWTGA": "TARGA_RAW", "JP2": "JPEG2000", "EXR": "OPEN_EXR"}
_FORMATS |= {"MULTILAYER": "OPEN_EXR_MULTILAYER", "IRIZ": "IRIS"}
_FORMAT_NAMES = "TGA RAWTGA JPEG IRIS PNG BMP HDR TIFF OPEN_EXR OPEN_EXR_MULTILAYER FFMPEG CINEON DPX JP2 WEBP".split()
"""What ``-F`` takes (BKE_imtype_from_arg), as Blender's --help lists them."""

_IGNORED = {"-b", "--background", "-y", "--enable-autoexec", "-Y", "--disable-autoexec", "--factory-startup"}
_IGNORED |= {"-noaudio", "--disable-crash-handler", "--quiet", "-q", "-d", "--debug", "--python-use-system-env"}
_IGNORED_WITH_VALUE = {"--log-level", "--log", "--env-system-scripts", "--verbose", "-setaudio", "--addons"}

_HELP = """\
Blender {version}
Usage: blender [args ...] [file] [args ...]

Render Options:
-b, --background
\tRun in background (often used for UI-less rendering).

-a, --render-anim
\tRender frames from start to end (inclusive).

-S, --scene <name>
\tSet the active scene <name> for rendering.

-f, --render-frame <frame>
\tRender frame <frame> and save it.

\t* +<frame> start frame relative, -<frame> end frame relative.
\t* A comma separated list of frames can also be used (no spaces).
\t* A range of frames can be expressed using '..' separator between the first and last frames (inclusive).

-s, --frame-start <frame>
\tSet start to frame <frame>, supports +/- for relative frames too.

-e, --frame-end <frame>
\tSet end to frame <frame>, supports +/- for relative frames too.

-j, --frame-jump <frames>
\tSet number of frames to step forward after each rendered frame.

-o, --render-output <path>
\tSet the render path and file name.
\tUse '//' at the start of the path to render relative to the blend-file.

\tThe '#' characters are replaced by the frame number, and used to define zero padding.

\t* 'animation_##_test.png' becomes 'animation_01_test.png'
\t* 'test-######.png' becomes 'test-000001.png'

\tWhen the filename does not contain '#', the suffix '####' is added to the filename.

-E, --engine <engine>
\tSpecify the render engine.
\tUse '-E help' to list available engines.

-t, --threads <threads>
\tUse amount of <threads> for rendering and other operations
\t[1-1024], 0 to use the systems processor count.

Format Options:
-F, --render-format <format>
\tSet the render format.
\tValid options are:
\t'TGA' 'RAWTGA' 'JPEG' 'IRIS' 'PNG' 'BMP' 'HDR' 'TIFF'.

\tFormats that can be compiled into Blender, not available on all systems:
\t'OPEN_EXR' 'OPEN_EXR_MULTILAYER' 'FFMPEG' 'CINEON' 'DPX' 'JP2' 'WEBP'.

-x, --use-extension <bool>
\tSet option to add the file extension to the end of the file.

Python Options:
-y, --enable-autoexec
\tEnable automatic Python script execution.

-Y, --disable-autoexec
\tDisable automatic Python script execution (Python-drivers & startup scripts).

-P, --python <filepath>
\tRun the given Python script file.

--python-text <name>
\tRun the given Python script text block.

--python-expr <expression>
\tRun the given expression as a Python script.

--python-exit-code <code>
\tSet the exit-code in [0..255] to exit if a Python exception is raised
\t(only for scripts executed from the command line), zero disables.

Misc Options:
-c, --command <command>
\tRun a command which consumes all remaining arguments.
\tUse '-c help' to list all other commands.
\tPass '--help' after the command to see its help text.

\tThis implies '--background' mode.

-h, --help
\tPrint this help text and exit.

-v, --version
\tPrint Blender version and exit.

--
\tEnd option processing, following arguments passed unchanged. Access via Python's 'sys.argv'.
"""


class Fail(Exception):
    """Where tools/blender is stricter than Blender (see the module text): one line, exit 1."""


class Exit(Exception):  # noqa: N818 (a status, not an error)
    """End the run now with ``status`` (an information flag, ``-E`` of an unknown engine...)."""

    def __init__(self, status):
        super().__init__(status)
        self.status = status


def _error(text):
    """Blender's own error output for a bad value: a blank line, then ``Error: ...`` on stderr."""
    print(f"\nError: {text}", file=sys.stderr, flush=True)


def relative(text, pos, neg):
    """Blender's ``parse_int_relative``: ``+N`` is ``pos + N``, ``-N`` is ``neg - N + 1``, else N;
    clamped to Blender's frame limits. Raises ValueError ('not a number')."""
    text = text.strip()
    if text[:1] == "+":
        value = pos + int(text[1:])
    elif text[:1] == "-":
        value = neg - int(text[1:]) + 1
    else:
        value = int(text)
    return min(max(value, MINAFRAME), MAXFRAME)


def frame_ranges(text, start, end):
    """The ranges ``-f`` reads from ``text`` (``parse_int_range_relative_clamp_n``): comma
    separated ``N`` or ``A..B``, each end relative as :func:`relative` with ``pos`` = the scene's
    start and ``neg`` = its end. Returns [(first, last)]; ValueError with Blender's message."""
    ranges = []
    for part in text.split(","):
        if not part:
            raise ValueError("incorrect comma use")
        low, dots, high = part.partition("..")
        try:
            first = relative(low, start, end)
            ranges.append((first, relative(high, start, end) if dots and high else first))
        except ValueError:
            raise ValueError("not a number") from None
    return ranges


def _value(args, i):
    if i + 1 >= len(args):
        raise Exit(_missing(args[i]))
    return args[i + 1]


def _missing(arg):
    _error(f"'{arg}' needs a value.")
    return 1


def version_lines(bpy):
    """``blender --version``: ``Blender X.Y.Z`` (with LTS when it is one) and the build lines."""
    app = bpy.app

    def text(value):
        return value.decode() if isinstance(value, bytes) else str(value)

    lines = [f"Blender {app.version_string}"]
    for label, value in (
        ("build date", app.build_date),
        ("build time", app.build_time),
        ("build commit date", app.build_commit_date),
        ("build commit time", app.build_commit_time),
        ("build hash", app.build_hash),
        ("build branch", app.build_branch),
        ("build platform", app.build_platform),
        ("build type", app.build_type),
    ):
        lines.append(f"\t{label}: {text(value)}")
    return lines


def _short_version(bpy):
    app = bpy.app
    hash_, date, time_ = (v.decode() for v in (app.build_hash, app.build_date, app.build_time))
    return f"Blender {app.version_string} (hash {hash_} built {date} {time_})"


def _set_format(scene, value):
    """``-F``: Blender's names (TGA, JP2, EXR...) for the scene's image format; False if unknown."""
    name = _FORMATS.get(value, value)
    settings = scene.render.image_settings
    media = {"OPEN_EXR_MULTILAYER": "MULTI_LAYER_IMAGE", "FFMPEG": "VIDEO"}.get(name, "IMAGE")
    if value not in _FORMAT_NAMES and value not in _FORMATS:
        return False
    try:
        if hasattr(settings, "media_type"):  # Blender 5: the media type first, then its format
            settings.media_type = media
        settings.file_format = name
    except TypeError:
        return False
    return True


def _engines(bpy):
    names = [item.identifier for item in bpy.types.RenderSettings.bl_rna.properties["engine"].enum_items]
    names += [cls.bl_idname for cls in bpy.types.RenderEngine.__subclasses__() if getattr(cls, "bl_idname", "")]
    names += ["BLENDER_WORKBENCH"]
    return list(dict.fromkeys(names))


def _set_engine(scene, value):
    names = [value] + (["BLENDER_EEVEE"] if value == "BLENDER_EEVEE_NEXT" else [])  # 5.x's compatibility
    for name in names:
        try:
            scene.render.engine = name
        except TypeError:
            continue
        return
    _error(f"engine not found '{value}'")
    raise Exit(1)


def _render(bpy, scene, **options):
    try:
        result = bpy.ops.render.render(scene=scene.name, **options)
    except RuntimeError as error:
        raise Fail(f"render failed: {str(error).strip()}") from None
    if result != {"FINISHED"}:
        raise Fail(f"render failed: {result}")


def render_frame(bpy, scene, frame):
    """What ``-f`` does for one frame (``RE_RenderAnim(frame, frame)``): render ``frame`` and write
    it to the name ``-a`` gives it (``RenderSettings.frame_path``: the '#' run, or ``####``
    appended, and the extension with ``-x 1``), the output pattern kept for the next frame. Works
    for frames before 0 (pre-roll), which the scene's range cannot hold."""
    pattern = scene.render.filepath
    try:
        scene.frame_set(frame)
        scene.render.filepath = scene.render.frame_path(frame=frame)
        _render(bpy, scene, write_still=True)
    finally:
        scene.render.filepath = pattern


def _run_python(source, name, what, exit_code):
    try:
        exec(compile(source, name, "exec"), {"__name__": "__main__", "__file__": name})
    except SystemExit as done:  # sys.exit() in a script ends Blender with that status (a text: 1)
        if done.code is not None and not isinstance(done.code, int):
            print(done.code, file=sys.stderr, flush=True)
        raise Exit(done.code if isinstance(done.code, int) else (0 if done.code is None else 1)) from None
    except Exception:
        traceback.print_exc()
        if exit_code:
            _error(f"script failed, {what}, exiting.")
            raise Exit(exit_code) from None


def _information(args):
    """The flags Blender answers before anything else (--version, --help): the status, or None."""
    values = {"-o", "--render-output", "-F", "--render-format", "-x", "--use-extension", "-E", "--engine"}
    values |= {"-t", "--threads", "-S", "--scene", "-s", "--frame-start", "-e", "--frame-end", "-j", "--frame-jump"}
    values |= {"-f", "--render-frame", "--python-exit-code", "--python-expr", "-P", "--python", "--python-text"}
    values |= _IGNORED_WITH_VALUE
    skip = False
    for arg in args:
        if skip:
            skip = False
            continue
        if arg in {"--", "-c", "--command"}:  # a command's own --help is the command's
            return None
        skip = arg in values
        if arg in {"-v", "--version"}:
            import bpy  # noqa: PLC0415

            print("\n".join(version_lines(bpy)))
            return 0
        if arg in {"-h", "--help", "/?"}:
            import bpy  # noqa: PLC0415

            print(_HELP.format(version=bpy.app.version_string), end="")
            return 0
    return None


def _start():
    """Blender with Codim installed (or not, CODIM_PLAIN_BLENDER=1): the registered commands."""
    if os.environ.get("CODIM_PLAIN_BLENDER") == "1":
        for name in ("EXTENSIONS", "CONFIG", "SCRIPTS"):
            os.environ[f"BLENDER_USER_{name}"] = os.path.join(HOME, name.lower())
        return {}
    import blender_wheel  # noqa: PLC0415

    codim = blender_wheel.start(HOME)
    return {"codim": codim.operators.pipeline.cli.main}


def _command(args, i, commands):
    name = _value(args, i)
    if name == "help":
        print("Blender Command Listing:")
        print("".join(f"\t{known}\n" for known in sorted(commands)) or "\tNone found.\n", end="")
        return 0
    if name not in commands:
        print(f'Unrecognized command: "{name}"', file=sys.stderr)
        known = ", ".join(sorted(commands)) or "none (Codim is not installed)"
        print(f"tools/blender: registered commands: {known}", file=sys.stderr)
        return 1
    return int(commands[name](args[i + 2 :]) or 0)


def run(args):
    """Process Blender's command line ``args`` (without the program name); returns the exit status."""
    status = _information(args)
    if status is not None:
        return status
    commands = _start()
    import bpy  # noqa: PLC0415

    try:
        return _process(bpy, args, commands)
    except Exit as done:
        return done.status


def _process(bpy, args, commands):  # noqa: C901, PLR0912, PLR0915 (one branch per argument, as creator_args.cc)
    python_exit_code = 0
    scene_name = None
    i = 0
    while i < len(args):
        arg = args[i]
        scene = bpy.data.scenes.get(scene_name) if scene_name else None
        scene = scene or bpy.context.scene
        taken = 2
        if arg == "--":
            break
        if arg in _IGNORED:
            if arg in {"-b", "--background"}:
                print(_short_version(bpy), flush=True)
            taken = 1
        elif arg in _IGNORED_WITH_VALUE:
            _value(args, i)
        elif arg in {"-c", "--command"}:
            return _command(args, i, commands)
        elif arg in {"-t", "--threads"}:
            value = _value(args, i)
            if not value.lstrip("-").isdigit() or not 0 <= int(value) <= 1024:
                _error(f"not a number '-t / --threads {value}', expected number in [0..1024].")
            else:
                scene.render.threads_mode = "AUTO" if value == "0" else "FIXED"
                if value != "0":
                    scene.render.threads = int(value)
        elif arg in {"-S", "--scene"}:
            value = _value(args, i)
            if value in bpy.data.scenes:
                scene_name = value
                if bpy.context.window is not None:
                    bpy.context.window.scene = bpy.data.scenes[value]
            else:
                _error(f"no scene '{value}'.")
        elif arg in {"-o", "--render-output"}:
            value = _value(args, i)
            # Blender keeps the text; a relative path (not //) is then relative to the current folder.
            scene.render.filepath = value if value.startswith("//") or os.path.isabs(value) else os.path.abspath(value)
        elif arg in {"-F", "--render-format"}:
            value = _value(args, i)
            if value == "help":
                print("Blender Format Listing:")
                print("".join(f"\t{name}\n" for name in _FORMAT_NAMES), end="")
                return 0
            if not _set_format(scene, value):
                _error("Format from '-F / --render-format' not known or not compiled in this release.")
        elif arg in {"-x", "--use-extension"}:
            value = _value(args, i)
            if value[:1] in {"0", "1"}:
                scene.render.use_file_extension = value[:1] == "1"
            else:
                _error("Use '-x 1 / -x 0' To set the extension option or '--use-extension'")
        elif arg in {"-E", "--engine"}:
            value = _value(args, i)
            if value == "help":
                print("Blender Engine Listing:")
                print("".join(f"\t{name}\n" for name in _engines(bpy)), end="")
                return 0
            _set_engine(scene, value)
        elif arg in {"-s", "--frame-start", "-e", "--frame-end"}:
            value = _value(args, i)
            start = arg in {"-s", "--frame-start"}
            base = scene.frame_start if start else scene.frame_end
            try:
                frame = relative(value, base, base - 1)
            except ValueError:
                _error(f"not a number '{'-s / --frame-start' if start else '-e / --frame-end'} {value}'.")
            else:
                setattr(scene, "frame_start" if start else "frame_end", frame)
        elif arg in {"-j", "--frame-jump"}:
            value = _value(args, i)
            try:
                scene.frame_step = min(max(int(value), 1), MAXFRAME)
            except ValueError:
                _error(f"not a number '-j / --frame-jump {value}'.")
        elif arg in {"-f", "--render-frame"}:
            value = _value(args, i)
            try:
                ranges = frame_ranges(value, scene.frame_start, scene.frame_end)
            except ValueError as error:
                _error(f"{error} '-f / --render-frame {value}'.")
                ranges = []
            for first, last in ranges:
                if first > last:
                    print(f"\nWarning: negative range ignored '-f / --render-frame {value}'.", file=sys.stderr)
                for frame in range(first, last + 1):  # one at a time, as Blender does
                    render_frame(bpy, scene, frame)
        elif arg in {"-a", "--render-anim"}:
            _render(bpy, scene, animation=True)
            taken = 1
        elif arg == "--python-exit-code":
            value = _value(args, i)
            if not value.isdigit() or int(value) > 255:
                _error(f"not a number '--python-exit-code {value}', expected number in [0..255].")
            else:
                python_exit_code = int(value)
        elif arg == "--python-expr":
            value = _value(args, i)
            _run_python(value, "<string>", f"expr: '{value}'", python_exit_code)
        elif arg in {"-P", "--python"}:
            value = _value(args, i)
            try:
                with open(value, encoding="utf-8") as file:
                    source = file.read()
            except OSError as error:
                raise Fail(f"cannot read the script {value!r}: {error.strerror}") from None
            _run_python(source, os.path.abspath(value), f"file: '{value}'", python_exit_code)
        elif arg == "--python-text":
            value = _value(args, i)
            text = bpy.data.texts.get(value)
            if text is None:
                _error(f"text block not found {value}.")
                if python_exit_code:
                    raise Exit(python_exit_code)
            else:
                _run_python(text.as_string(), value, f"text: '{value}'", python_exit_code)
        elif arg.startswith("-"):
            raise Fail(f"unknown argument {arg!r} (tools/blender reads a subset of Blender's command line)")
        else:
            _open(bpy, arg)
            scene_name = None
            taken = 1
        i += taken
    return 0


def _open(bpy, arg):
    path = os.path.abspath(arg)
    if os.path.isdir(path):
        raise Fail(f"cannot read file {path!r}: it is a folder, not a .blend file")
    if not os.path.isfile(path):
        raise Fail(f"cannot read file {path!r}: no such file")
    try:
        bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
    except RuntimeError as error:
        raise Fail(f"cannot read file {path!r}: {str(error).strip()}") from None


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
