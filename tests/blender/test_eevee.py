"""EEVEE: Material Preview, Rendered view and EEVEE renders show Codim's live and baked
colours as Cycles renders them. One small EEVEE render per release (160 x 120, 8 samples; the first
EEVEE render of a process compiles its shaders, about 30 s on Mesa's software EGL) of a live torus
and a baked sphere is held to the Cycles render of the same file: over the whole image the median
pixel difference is at most 1/255 and 90 % of the pixels are within 2/255 (the rest are edges,
anti-aliased differently by the two engines). Both run as a worker runs Blender, through
tools/blender (-b FILE -E ENGINE -o PATH -f 1). Skipped only where EGL is missing (./codim
installs it with apt-get when run as root)."""

import ctypes.util
import math

import bpy
import numpy as np
import pytest

LEVEL = 1.0 / 255.0


def _eevee():
    items = {item.identifier for item in bpy.types.RenderSettings.bl_rna.properties["engine"].enum_items}
    return "BLENDER_EEVEE_NEXT" if "BLENDER_EEVEE_NEXT" in items else "BLENDER_EEVEE"  # 4.x: EEVEE Next


def _pixels(path):
    image = bpy.data.images.load(str(path))
    try:
        return np.array(image.pixels[:], dtype=np.float32).reshape(image.size[1], image.size[0], -1)[..., :3]
    finally:
        bpy.data.images.remove(image)


@pytest.mark.skipif(
    ctypes.util.find_library("EGL") is None,
    reason="EGL is missing: headless EEVEE needs libEGL (apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri)",
)
def test_eevee_renders_live_and_baked_colours_as_cycles(tmp_path, blender_tool):
    scene = bpy.context.scene
    scene.world = None  # black behind the objects in both engines
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(sun)
    sun.rotation_euler = (0.7, 0.2, 0.5)
    bpy.ops.codim.add_torus(dimension=3)
    torus = bpy.context.active_object
    torus.location = (-1.6, 0.0, 0.0)
    assert torus.codim.live
    bpy.ops.mesh.primitive_uv_sphere_add(location=(2.0, 0.0, 0.0))
    bpy.ops.object.shade_smooth()
    bpy.ops.codim.bake()
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -10.0, 1.5)
    camera.rotation_euler = (math.radians(82), 0.0, 0.0)
    scene.camera = camera
    scene.render.resolution_x, scene.render.resolution_y = 160, 120
    scene.render.resolution_percentage = 100
    scene.cycles.samples = 8
    scene.eevee.taa_render_samples = 8
    path = tmp_path / "shot.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))

    images = {}
    for engine in (_eevee(), "CYCLES"):
        done = blender_tool("-b", path.name, "-E", engine, "-o", f"//{engine}_#", "-f", "1", cwd=tmp_path)
        assert done.returncode == 0, done.stdout + done.stderr
        images[engine] = _pixels(tmp_path / f"{engine}_1.png")
    eevee, cycles = images[_eevee()], images["CYCLES"]
    assert eevee.shape == cycles.shape == (120, 160, 3)
    drawn = cycles.max(axis=-1) > 0.02
    left, right = drawn[:, :80].mean(), drawn[:, 80:].mean()
    assert left > 0.1 and right > 0.05  # the torus and the sphere are both in the picture
    difference = np.abs(eevee - cycles).max(axis=-1)
    assert np.median(difference[drawn]) <= LEVEL
    assert np.percentile(difference, 90) <= 2 * LEVEL
