# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared helpers of the sample scenes: an empty scene, cameras, lamps, a grid layout in front of a
camera, Codim settings in one call, baking through the public operators and a Cycles render that
shows the baked colours exactly (CPU, view transform 'Standard', no denoising).

The scenes build their geometry only with the public operators (``bpy.ops.codim.*``); this module
adds what plain Blender offers around them (cameras, lamps, placement, render settings). Import it
after the extension is enabled (``tools/blender_wheel.py``) or inside Blender.
"""

import contextlib
import os
import pathlib
import sys

import bpy
from mathutils import Vector

ROOT = pathlib.Path(__file__).resolve().parents[1]
BACKGROUND = (0.02, 0.02, 0.025)
"""World colour of every scene: near black, like the paper's plates."""


def fresh_scene():
    """Start from Blender's empty scene (the extension stays enabled); returns the scene."""
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene


@contextlib.contextmanager
def in_scene(scene=None):
    """Run operators against ``scene`` (default: the context scene) and its master collection."""
    scene = scene or bpy.context.scene
    if scene == bpy.context.scene:
        yield scene
        return
    view_layer = scene.view_layers[0]
    with bpy.context.temp_override(scene=scene, view_layer=view_layer, collection=scene.collection):
        yield scene


def set_codim(obj, **settings):
    """Set ``Object.codim`` properties by name, e.g. ``set_codim(obj, k_diffuse=0.9, space='AMBIENT')``."""
    for name, value in settings.items():
        setattr(obj.codim, name, value)
    return obj


def new_objects(before):
    """Objects of the blend file that are not in ``before`` (a set of objects)."""
    return [o for o in bpy.data.objects if o not in before]


def run_add(operator, **kwargs):
    """Run an add operator (e.g. ``bpy.ops.codim.add_torus``) and return the objects it created,
    the active one first. Raises RuntimeError when it does not finish."""
    before = set(bpy.data.objects)
    result = operator(**kwargs)
    if result != {"FINISHED"}:
        raise RuntimeError(f"{operator.idname_py()}({kwargs}) returned {result}")
    created = new_objects(before)
    active = bpy.context.view_layer.objects.active
    created.sort(key=lambda o: o != active)
    return created


def add_fur(surface, **kwargs):
    """``bpy.ops.codim.add_fur`` on ``surface`` (made active and selected); returns the fur object."""
    view_layer = bpy.context.view_layer
    for obj in view_layer.objects:
        obj.select_set(False)
    surface.select_set(True)
    view_layer.objects.active = surface
    return run_add(bpy.ops.codim.add_fur, **kwargs)[0]


def extension_module(name):
    """The installed extension's module ``name`` of ``operators`` (its plain Python API, in
    whichever package holds it), e.g. "bake"."""
    found = [  # the module, not a package of the same name (the package "bake" holds the module "bake")
        module
        for key, module in sys.modules.items()
        if key.startswith("bl_ext.")
        and ".codim.operators." in key
        and key.rsplit(".", 1)[1] == name
        and not hasattr(module, "__path__")
    ]
    if not found:
        raise RuntimeError("the Codim extension is not enabled in this Blender")
    return found[0]


def bake(objects):
    """Bake ``objects`` with ``bpy.ops.codim.bake`` (they become the selection). Raises RuntimeError
    when the operator cancels."""
    objects = list(objects)
    view_layer = bpy.context.view_layer
    with bpy.context.temp_override(
        selected_objects=objects, selected_editable_objects=objects, active_object=objects[0], object=objects[0]
    ):
        result = bpy.ops.codim.bake()
    if result != {"FINISHED"}:
        raise RuntimeError(f"codim.bake failed for {[o.name for o in objects]}")
    view_layer.update()


def look_at(obj, target):
    """Point ``obj`` (camera or lamp: they look along their -Z axis) at ``target``, +Y up."""
    direction = Vector(target) - obj.location
    obj.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()


def add_camera(scene, location, target=(0.0, 0.0, 0.0), *, ortho_scale=None, lens=50.0, name="Camera"):
    """A camera at ``location`` looking at ``target``, orthographic when ``ortho_scale`` is given
    (the width it sees); made the scene camera. Returns the object."""
    data = bpy.data.cameras.new(name)
    if ortho_scale is not None:
        data.type = "ORTHO"
        data.ortho_scale = ortho_scale
    else:
        data.lens = lens
    data.clip_end = 1000.0
    cam = bpy.data.objects.new(name, data)
    scene.collection.objects.link(cam)
    cam.location = location
    look_at(cam, target)
    scene.camera = cam
    return cam


def add_sun(scene, toward_light, strength=1.0, name="Sun"):
    """A Sun lamp whose light comes from the direction ``toward_light`` (world space; a Sun shines
    along its -Z axis, so its +Z axis is set to this direction). Returns the object."""
    data = bpy.data.lights.new(name, "SUN")
    data.energy = strength
    lamp = bpy.data.objects.new(name, data)
    scene.collection.objects.link(lamp)
    lamp.rotation_euler = Vector(toward_light).normalized().to_track_quat("Z", "Y").to_euler()
    return lamp


def add_point(scene, location, power=100.0, color=(1.0, 1.0, 1.0), name="Point"):
    """A Point lamp of ``power`` watts at ``location``. Returns the object."""
    data = bpy.data.lights.new(name, "POINT")
    data.energy = power
    data.color = color
    lamp = bpy.data.objects.new(name, data)
    scene.collection.objects.link(lamp)
    lamp.location = location
    return lamp


def label_material(color=(0.85, 0.85, 0.85)):
    """An Emission material for text labels (shared, made once)."""
    material = bpy.data.materials.get("Sample Label")
    if material is None:
        material = bpy.data.materials.new("Sample Label")
        if bpy.app.version < (5, 0, 0):
            material.use_nodes = True  # always on (and deprecated) from 5.0
        tree = material.node_tree
        tree.nodes.clear()
        emission = tree.nodes.new("ShaderNodeEmission")
        emission.inputs["Color"].default_value = (*color, 1.0)
        output = tree.nodes.new("ShaderNodeOutputMaterial")
        tree.links.new(emission.outputs["Emission"], output.inputs["Surface"])
    return material


def add_label(scene, text, location, camera, size=0.5, align="CENTER"):
    """A flat text object reading ``text`` at ``location``, facing ``camera``. Returns the object."""
    data = bpy.data.curves.new(f"Label {text}", "FONT")
    data.body = text
    data.size = size
    data.align_x = align
    data.align_y = "CENTER"
    data.materials.append(label_material())
    obj = bpy.data.objects.new(f"Label {text}", data)
    scene.collection.objects.link(obj)
    obj.location = location
    obj.rotation_euler = camera.rotation_euler.copy()
    return obj


def camera_axes(cam):
    """(right, up) unit vectors of the camera's image plane in world space."""
    m = cam.rotation_euler.to_matrix()
    return (m @ Vector((1.0, 0.0, 0.0))).normalized(), (m @ Vector((0.0, 1.0, 0.0))).normalized()


def grid_positions(columns, rows, spacing, *, centre=(0.0, 0.0, 0.0), right=(1.0, 0.0, 0.0), up=(0.0, 0.0, 1.0)):
    """World positions of a ``columns`` x ``rows`` grid (row 0 on top, column 0 on the left) with
    cell size ``spacing`` = (dx, dy), in the plane spanned by ``right`` and ``up``. Returns
    ``positions[row][column]``."""
    centre, right, up = Vector(centre), Vector(right), Vector(up)
    dx, dy = spacing
    return [
        [centre + right * dx * (c - (columns - 1) / 2.0) + up * dy * ((rows - 1) / 2.0 - r) for c in range(columns)]
        for r in range(rows)
    ]


def set_background(scene, color=BACKGROUND):
    """A world of one flat colour (it only shows as background: baked objects are emissive)."""
    world = scene.world or bpy.data.worlds.new("World")
    scene.world = world
    world.color = color
    tree = world.node_tree
    if tree is not None:
        for node in tree.nodes:
            if node.bl_idname == "ShaderNodeBackground":
                node.inputs["Color"].default_value = (*color, 1.0)
    return world


def setup_render(scene, resolution=(480, 270), samples=16):
    """Cycles on the CPU, ``samples`` samples without denoising, view transform 'Standard' (so the
    baked Emission colours come out as baked), PNG output at ``resolution``."""
    render = scene.render
    render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = int(samples)
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.max_bounces = 0
    render.resolution_x, render.resolution_y = int(resolution[0]), int(resolution[1])
    render.resolution_percentage = 100
    render.film_transparent = False
    render.image_settings.file_format = "PNG"
    render.image_settings.color_mode = "RGB"
    render.use_file_extension = False
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    set_background(scene)
    return scene


def render(path, samples=16, resolution=(480, 270), scene=None):
    """Render ``scene`` (default: the context scene) with Cycles into the PNG ``path``; returns the
    path. Raises RuntimeError when nothing is written."""
    scene = scene or bpy.context.scene
    if scene.camera is None:
        raise RuntimeError(f"scene {scene.name!r} has no camera")
    setup_render(scene, resolution, samples)
    path = os.path.abspath(str(path))
    os.makedirs(os.path.dirname(path), exist_ok=True)
    scene.render.filepath = path
    result = bpy.ops.render.render(write_still=True, scene=scene.name)
    if result != {"FINISHED"} or not os.path.exists(path):
        raise RuntimeError(f"rendering {path} failed: {result}")
    return path


def image_pixels(path):
    """The RGBA pixels (H, W, 4) float32 of an image file, read with Blender."""
    import numpy as np

    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        width, height = image.size
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)


def main(build, name, *, samples=16, resolution=(480, 270)):
    """Standalone entry of a scene script: inside Blender (a ``bpy`` already imported with the
    extension enabled, and this folder on ``PYTHONPATH`` so the scripts find this module:
    ``PYTHONPATH=sample_scenes blender --python sample_scenes/<name>.py``) or from the
    repository's venv (``.venv/bin/python sample_scenes/<name>.py``, which installs the built
    extension first). Builds on an empty scene, bakes, saves
    ``out/<name>.blend`` and renders ``out/<name>.png``."""
    fresh_scene()
    build()
    bpy.ops.codim.bake_all()
    out = ROOT / "out"
    out.mkdir(exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(out / f"{name}.blend"))
    print(render(out / f"{name}.png", samples, resolution))


__all__ = [
    "fresh_scene",
    "in_scene",
    "set_codim",
    "run_add",
    "add_fur",
    "bake",
    "look_at",
    "add_camera",
    "add_sun",
    "add_point",
    "add_label",
    "label_material",
    "camera_axes",
    "grid_positions",
    "set_background",
    "setup_render",
    "render",
    "image_pixels",
    "main",
]
