# Open Job Description job template: render a Blender file's frames in chunks, one Blender per chunk.
# Plain Blender arguments (-b FILE -o PATTERN ... -a), so a worker needs Blender only: files with
# baked or live Codim objects render without Codim (README.md, "Render farms"). Tested with the
# reference runner, openjd-cli (tests/blender/test_farm.py):
#   openjd check farm/openjd/render.yaml
#   openjd run farm/openjd/render.yaml -p BlendFile=/shots/torus.blend -p Frames=1-250 \
#     -p ChunkSize=10 -p OutputPattern=/renders/torus/frame_####
specificationVersion: jobtemplate-2023-09
extensions:
  - TASK_CHUNKING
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
    description: "The frames to render, e.g. 1-250, or 1-10,20-30."
  - name: ChunkSize
    type: INT
    default: 10
    minValue: 1
    description: How many consecutive frames one task renders (one Blender start per chunk).
  - name: OutputPattern
    type: PATH
    objectType: FILE
    dataFlow: OUT
    description: >-
      Where frames go: the run of # becomes the zero-padded frame number, e.g. /renders/shot/frame_####;
      without an extension Blender adds the file's output format's (frame_0001.png).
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
            rangeConstraint: CONTIGUOUS
    script:
      actions:
        onRun:
          command: "{{Param.BlenderExecutable}}"
          # A chunk is "A-B" (or "A"): the Python expression sets the scene's range to it, as -s and
          # -e would, in Blender itself (no shell, so Windows workers run it too); -a then renders it.
          args:
            - "-b"
            - "{{Param.BlendFile}}"
            - "-o"
            - "{{Param.OutputPattern}}"
            - "--python-exit-code"
            - "1"
            - "--python-expr"
            - >-
              import bpy; first, _, last = '{{Task.Param.Frame}}'.partition('-');
              scene = bpy.context.scene; scene.frame_end = int(last or first);
              scene.frame_start = int(first); scene.frame_step = 1
            - "-a"
