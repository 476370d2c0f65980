// SPDX-License-Identifier: GPL-3.0-or-later
//
// Codim Render: a Flamenco 3 custom job type. Copy this file into the `scripts/` folder next to the
// Flamenco Manager executable and restart the Manager; Blender's Flamenco add-on then offers
// "Codim Render" as a job type. Each task renders one chunk of frames with plain Blender
// (`blender -b -y FILE --render-output PATTERN --render-format FORMAT --render-frame A..B`), so a
// worker needs Blender only: files whose Codim objects are baked or live render without Codim.
// Files whose colours change from frame to frame through Codim itself (animated n-D views, baked
// objects under animated lamps) need Codim installed on the workers: its frame handler re-projects
// and re-bakes them on every frame. Tested in tests/blender/test_farm.py (node runs compileJob on a
// recorded job with stand-ins for Flamenco's author API; the authored commands are then run).

const JOB_TYPE = {
    label: "Codim Render",
    description: "Render the frames of a Blender file with Codim objects, in chunks of frames",
    settings: [
        { key: "frames", type: "string", required: true,
          eval: "f'{C.scene.frame_start}-{C.scene.frame_end}'",
          evalInfo: { showLinkButton: true, description: "Scene frame range" },
          description: "Frames to render, e.g. '1-250' or '1-10, 20-30'" },
        { key: "chunk_size", type: "int32", default: 10, propargs: { min: 1 }, visible: "submission",
          description: "Frames one task renders (one Blender start per chunk)" },
        { key: "render_output_path", type: "string", subtype: "file_path", required: true, visible: "submission",
          eval: "str(Path(abspath(C.scene.render.filepath or '//render/'), 'frame_####'))",
          evalInfo: { showLinkButton: true, description: "The scene's output folder" },
          description: "Where frames go; the run of # becomes the frame number, e.g. /renders/shot/frame_####" },
        { key: "blendfile", type: "string", required: true, visible: "web",
          description: "The .blend file to render" },
        { key: "format", type: "string", required: true, visible: "web",
          eval: "C.scene.render.image_settings.file_format",
          description: "Image format, as Blender's --render-format takes it" },
    ],
};

// Formats that write a movie: every chunk would write its own, so they are refused.
const MOVIE_FORMATS = new Set(["FFMPEG", "AVI_RAW", "AVI_JPEG"]);

function compileJob(job) {
    const settings = job.settings;
    if (MOVIE_FORMATS.has(settings.format)) {
        throw `Codim Render writes image sequences, not ${settings.format}: pick an image format in Output Properties`;
    }
    const output = settings.render_output_path;
    if (!output || output.indexOf("#") < 0) {
        throw `render_output_path must contain a run of # for the frame number, not "${output}"`;
    }
    const chunkSize = Number(settings.chunk_size) || 1;
    for (const chunk of frameChunker(settings.frames, chunkSize)) {
        const task = author.Task(`render-${chunk}`, "blender");
        task.addCommand(author.Command("blender-render", {
            exe: "{blender}",
            exeArgs: "{blenderArgs}",
            argsBefore: [],
            blendfile: settings.blendfile,
            args: [
                "--render-output", output,
                "--render-format", settings.format,
                // Flamenco's chunks are "A-B" (or lists of them); Blender's --render-frame reads "A..B".
                "--render-frame", chunk.replaceAll("-", ".."),
            ],
        }));
        job.addTask(task);
    }
}
