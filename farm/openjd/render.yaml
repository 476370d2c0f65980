# Open Job Description job template: render a Blender file's frames in chunks, one Blender per chunk.
# Each task runs Blender itself (blender -b FILE -o PATTERN --python render_chunk.py -- ...): the
# embedded script (farm/render_chunk.py, held equal to it by tests/blender/test_farm.py) renders the
# task's frames, pre-roll (negative frames) and lists included, each to the name Blender gives it.
# Files whose Codim objects are live or baked under a still light render on a worker with Blender
# only; the script stops with one line when the file says it needs Codim and the worker has none
# (README.md, "Render farms"). Tested with the reference runner, openjd-cli:
#   openjd check farm/openjd/render.yaml
#   openjd run farm/openjd/render.yaml -p BlendFile=/shots/torus.blend -p Frames=1-250 \
#     -p ChunkSize=10 -p OutputPattern=/renders/torus/frame_####
specificationVersion: jobtemplate-2023-09
extensions:
  - TASK_CHUNKING
  - FEATURE_BUNDLE_1
name: "Codim render: {{RawParam.BlendFile}}"
description: >-
  Renders the frames of a .blend file (Codim objects baked or live) in chunks of frames with
  Blender's own command line.
parameterDefinitions:
  - name: BlendFile
    type: PATH
    objectType: FILE
    dataFlow: IN
    description: The .blend file to render (never written).
  - name: Frames
    type: STRING
    default: "1-250"
    description: >-
      The frames to render: 1-250, lists 1-10,20-30, steps 1-99:2, pre-roll -5-100 or -10--1.
  - name: FrameStep
    type: INT
    default: 0
    minValue: 0
    description: >-
      Render every N-th frame of Frames, counted from its first; 0 keeps the file's own frame step.
  - name: ChunkSize
    type: INT
    default: 10
    minValue: 1
    description: How many frames one task renders (one Blender start per chunk); any size.
  - name: OutputPattern
    type: PATH
    objectType: FILE
    dataFlow: OUT
    description: >-
      Where frames go: the run of # becomes the zero-padded frame number, e.g. /renders/shot/frame_####
      (frame -1: frame_-0001); without # Blender appends ####; without an extension Blender adds the
      output format's (frame_0001.png).
  - name: OutputFormat
    type: STRING
    default: FILE
    allowedValues: [FILE, PNG, JPEG, OPEN_EXR, OPEN_EXR_MULTILAYER, TIFF, WEBP, BMP, TARGA, HDR, JPEG2000]
    description: The image format (Blender's names); FILE keeps the file's own.
  - name: RunCodim
    type: STRING
    default: "no"
    allowedValues: ["no", "yes"]
    description: >-
      yes: the worker runs Codim's render command (codim render: bakes every frame, needed for baked
      objects under animated lamps, cameras or n-D views; Codim must be installed on the workers).
      no: plain Blender renders; a task stops with one line if the file needs Codim and the worker has none.
  - name: TaskTimeout
    type: INT
    default: 3600
    minValue: 1
    description: Seconds a task may run before it is canceled (Blender is asked to stop, then ended).
  - name: BlenderExecutable
    type: STRING
    default: blender
    description: The Blender executable on the worker (a name on its PATH, or a full path).
steps:
  - name: Render
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: CHUNK[INT]
          range: "{{Param.Frames}}"
          chunks:
            defaultTaskCount: "{{Param.ChunkSize}}"
            rangeConstraint: NONCONTIGUOUS
    script:
      actions:
        onRun:
          command: "{{Param.BlenderExecutable}}"
          args:
            - "-b"
            - "{{Param.BlendFile}}"
            - "-o"
            - "{{Param.OutputPattern}}"
            - "--python-exit-code"
            - "1"
            - "--python"
            - "{{Task.File.RenderChunk}}"
            - "--"
            - "{{Task.Param.Frame}}"
            - "{{Param.Frames}}"
            - "{{Param.FrameStep}}"
            - "{{Param.OutputFormat}}"
            - "{{Param.RunCodim}}"
          timeout: "{{Param.TaskTimeout}}"
          cancelation:
            mode: NOTIFY_THEN_TERMINATE
            notifyPeriodInSeconds: 30
      embeddedFiles:
        - name: RenderChunk
          type: TEXT
          filename: render_chunk.py
          data: |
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
