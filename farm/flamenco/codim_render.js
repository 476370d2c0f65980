// SPDX-License-Identifier: GPL-3.0-or-later
//
// Codim Render: a Flamenco 3 custom job type. Copy this file into the `scripts/` folder next to the
// Flamenco Manager executable and restart the Manager; Blender's Flamenco add-on then offers
// "Codim Render" as a job type. Each task runs Blender itself on one chunk of frames
// (`blender -b -y FILE --render-output PATTERN --python-expr RENDER_CHUNK -- CHUNK FRAMES STEP
// FORMAT CODIM`): RENDER_CHUNK (below, farm/render_chunk.py, held equal to it by
// tests/blender/test_farm.py) renders the chunk's frames, pre-roll (negative frames) and lists
// included, each to the name Blender gives it, so a worker needs Blender only for files whose Codim
// objects are live or baked under a still light. Files whose colours change from frame to frame
// through Codim itself (baked objects under animated lamps or n-D views) need Codim on the workers
// (its frame handler re-bakes them) or `run_codim` (Codim's own render, which bakes every frame); a
// task on a worker without Codim stops with one line naming such objects instead of rendering them
// wrong. Frames are chunked here, not by Manager's frameChunker, so negative frames and steps work.
// Tested in tests/blender/test_farm.py (node runs compileJob on a recorded job with stand-ins for
// Flamenco's author API; the authored commands are then run as Flamenco's Worker runs them).

const JOB_TYPE = {
    label: "Codim Render",
    description: "Render the frames of a Blender file with Codim objects, in chunks of frames",
    settings: [
        { key: "frames", type: "string", required: true,
          eval: "f'{C.scene.frame_start}-{C.scene.frame_end}'",
          evalInfo: { showLinkButton: true, description: "Scene frame range" },
          description: "Frames to render, e.g. '1-250', '1-10, 20-30', '1-99:2', pre-roll '-10-100'" },
        { key: "frame_step", type: "int32", default: 0, propargs: { min: 0 }, visible: "submission",
          eval: "C.scene.frame_step",
          evalInfo: { showLinkButton: true, description: "Scene frame step" },
          description: "Render every N-th frame of the frames, counted from the first; 0: the file's own frame step" },
        { key: "chunk_size", type: "int32", default: 10, propargs: { min: 1 }, visible: "submission",
          description: "Frames one task renders (one Blender start per chunk)" },
        // As Blender reads its output path: the run of # is the frame number; without one Blender
        // appends ####, so '//render/frame_' is a prefix (frame_0001.png), '//render/' a folder.
        { key: "render_output_path", type: "string", subtype: "file_path", required: true, visible: "submission",
          eval: "abspath(C.scene.render.filepath or '//render/')",
          evalInfo: { showLinkButton: true, description: "The scene's output path" },
          description: "Where frames go, as Blender's output path: /renders/shot/frame_#### or the prefix /renders/shot/frame_" },
        { key: "run_codim", type: "bool", default: false, visible: "submission",
          description: "Run Codim's own render on the workers (bakes every frame; Codim must be installed there)" },
        { key: "blendfile", type: "string", required: true, visible: "web",
          description: "The .blend file to render" },
        { key: "format", type: "string", required: true, visible: "web",
          eval: "C.scene.render.image_settings.file_format",
          description: "Image format, as Blender names it" },
    ],
};

// Formats that write a movie: every chunk would write its own, so they are refused.
const MOVIE_FORMATS = new Set(["FFMPEG", "AVI_RAW", "AVI_JPEG"]);

// What Blender writes for an output path: a run of # stays, else #### is appended to the name.
function outputPattern(path) {
    const name = path.split(/[\\/]/).pop();
    return name.indexOf("#") >= 0 ? path : `${path}####`;
}

// The frames of "1-10, 20-30:2, -5--1, 3..7": sorted, each once.
function explodeFrames(text) {
    const frames = new Set();
    for (const part of String(text).replaceAll(" ", "").split(",")) {
        const match = /^(-?\d+)(?:(?:-|\.\.)(-?\d+)(?::(\d+))?)?$/.exec(part);
        if (!match) throw `frames must be like 1-10, 1,3,5-7, 1-99:2 or -5--1, not "${text}"`;
        const first = parseInt(match[1], 10);
        const last = match[2] === undefined ? first : parseInt(match[2], 10);
        const step = match[3] === undefined ? 1 : parseInt(match[3], 10);
        if (last < first || step < 1) throw `the frames "${part}" are empty`;
        for (let frame = first; frame <= last; frame += step) frames.add(frame);
    }
    return [...frames].sort((a, b) => a - b);
}

// A chunk written for Blender's -f and render_chunk.py: runs as A..B, others single ("1..3,7").
function chunkText(frames) {
    const parts = [];
    let start = 0;
    for (let i = 1; i <= frames.length; i++) {
        if (i < frames.length && frames[i] === frames[i - 1] + 1) continue;
        parts.push(i - 1 > start ? `${frames[start]}..${frames[i - 1]}` : `${frames[start]}`);
        start = i;
    }
    return parts.join(",");
}

function compileJob(job) {
    const settings = job.settings;
    if (MOVIE_FORMATS.has(settings.format)) {
        throw `Codim Render writes image sequences, not ${settings.format}: pick an image format in Output Properties`;
    }
    const output = outputPattern(settings.render_output_path || "");
    if (!settings.render_output_path) throw "render_output_path is empty";
    const all = explodeFrames(settings.frames);
    // A step set here is applied here (chunks hold only frames to render); 0 leaves it to the
    // file's own frame step, counted from the first frame, on the worker.
    const step = Number(settings.frame_step) || 0;
    const frames = step ? all.filter((frame) => (frame - all[0]) % step === 0) : all;
    const chunkSize = Number(settings.chunk_size) || 1;
    for (let i = 0; i < frames.length; i += chunkSize) {
        const chunk = chunkText(frames.slice(i, i + chunkSize));
        const task = author.Task(`render-${chunk}`, "blender");
        task.addCommand(author.Command("blender-render", {
            exe: "{blender}",
            exeArgs: "{blenderArgs}",
            argsBefore: [],
            blendfile: settings.blendfile,
            args: [
                "--render-output", output,
                "--python-exit-code", "1",
                "--python-expr", RENDER_CHUNK,
                "--", chunk, chunkText(all), step ? "1" : "0", settings.format, settings.run_codim ? "yes" : "no",
            ],
        }));
        job.addTask(task);
    }
}

// farm/render_chunk.py, run by Blender on the worker.
const RENDER_CHUNK = String.raw`# Codim's farm task, run by Blender itself: blender -b FILE -o PATTERN --python-exit-code 1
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
`;
