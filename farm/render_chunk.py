# Codim's farm task, run by Blender itself: blender -b FILE -o PATTERN --python-exit-code 1
#   --python render_chunk.py -- CHUNK FRAMES STEP FORMAT CODIM
# (--python-expr with this text works the same). farm/openjd/render.yaml embeds it, and
# farm/flamenco/codim_render.js carries it; tests/blender/test_farm.py holds both to this file.
# CHUNK: the task's frames (1-3,7 or 1..3,7; negative frames too: -5--1, -2..0; A-B:S steps).
# FRAMES: the job's frames; its first frame is where STEP counts from. STEP: 0 keeps the file's
# frame step, N renders every N-th. FORMAT: FILE keeps the file's image format, else Blender's name.
# CODIM: "yes" runs Codim's own render command (codim render: bakes every frame; Codim must be
# installed on the worker), "no" renders with Blender and first checks what the file says it
# needs (the scene's codim_needs, written by Codim on save): it stops with one line when the
# worker lacks Codim and the file's baked objects need it.
import json
import re
import sys

import bpy


def frames(text):
    found = []
    for part in text.replace(" ", "").split(","):
        match = re.fullmatch(r"(-?[0-9]+)(?:(?:-|[.][.])(-?[0-9]+)(?::([0-9]+))?)?", part)
        if not match:
            raise SystemExit(f"codim: error: not a frame list: {text!r}")
        first = int(match.group(1))
        last = int(match.group(2)) if match.group(2) else first
        found += range(first, last + 1, int(match.group(3) or 1))
    return sorted(set(found))


def codim_module():
    for name in bpy.context.preferences.addons.keys():
        if name.split(".")[-1] == "codim" and name in sys.modules:
            return sys.modules[name]
    return None


def main(chunk, job, step, image_format, mode):
    scene = bpy.context.scene
    step = int(step) or scene.frame_step
    origin = frames(job)[0]
    todo = [frame for frame in frames(chunk) if (frame - origin) % step == 0]
    codim = codim_module()
    if mode == "yes":
        if codim is None:
            raise SystemExit("codim: error: this job runs codim render, but Codim is not installed on this worker")
        pattern = scene.render.filepath
        if "#" not in pattern.replace(chr(92), "/").rsplit("/", 1)[-1]:
            pattern += "####"  # Blender's naming for a path without a run of #
        argv = ["render", bpy.data.filepath, "--output", pattern, "--scene", scene.name]
        argv += ["--frames", ",".join(map(str, todo))] if todo else []
        argv += [] if image_format == "FILE" else ["--format", image_format]
        if todo:
            status = codim.operators.pipeline.cli.main(argv)
            if status:
                raise SystemExit(status)
        return
    needs = json.loads(scene.get("codim_needs", "{}"))
    if codim is None and needs:
        names = ", ".join(f"{name} ({need['reason']})" for name, need in sorted(needs.items()))
        raise SystemExit(
            f"codim: error: a Blender without Codim renders these objects wrong: {names}; "
            "install Codim on the workers or run the job with codim render"
        )
    unbaked = sorted(name for name, need in needs.items() if need["needs"] == "render")
    if unbaked:
        names = ", ".join(unbaked)
        raise SystemExit(f"codim: error: {names} not baked: bake the file or run the job with codim render")
    settings = scene.render.image_settings
    if image_format != "FILE":
        if hasattr(settings, "media_type"):
            settings.media_type = "MULTI_LAYER_IMAGE" if image_format == "OPEN_EXR_MULTILAYER" else "IMAGE"
        settings.file_format = image_format
    pattern = scene.render.filepath
    for frame in todo:
        scene.frame_set(frame)
        scene.render.filepath = scene.render.frame_path(frame=frame)
        try:
            if bpy.ops.render.render(write_still=True, scene=scene.name) != {"FINISHED"}:
                raise SystemExit(f"codim: error: rendering frame {frame} failed")
        finally:
            scene.render.filepath = pattern


main(*sys.argv[sys.argv.index("--") + 1 :][:5])
