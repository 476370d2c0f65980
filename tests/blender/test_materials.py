"""The display material (operators/data/materials.py) on the installed extension: its node tree, one
shared material per file, the slot rule that keeps the user's materials, the view transform, and
tiny Cycles renders showing the baked colour on a mesh and on hair curves."""

import math
import pathlib

import bpy
import numpy as np
import pytest


def _plane(size=2.0):
    bpy.ops.mesh.primitive_plane_add(size=size)
    return bpy.context.object


def _bake(mods, *objs):
    return mods.bake.bake_objects(list(objs), bpy.context.scene)


def test_node_tree_feeds_the_attribute_into_emission(mods):
    obj = _plane()
    _bake(mods, obj)
    material = obj.material_slots[0].material
    assert material.name == "Codim Shading"
    tree = material.node_tree
    (output,) = [n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial"]
    emission = output.inputs["Surface"].links[0].from_node
    assert emission.bl_idname == "ShaderNodeEmission"
    assert emission.inputs["Strength"].default_value == 1.0
    attribute = emission.inputs["Color"].links[0].from_node
    assert attribute.bl_idname == "ShaderNodeAttribute" and attribute.attribute_name == mods.ndstore.SHADING


def test_one_shared_material_even_when_renamed_and_rebaked(mods):
    a, b = _plane(), _plane()
    _bake(mods, a)
    a.material_slots[0].material.name = "Renamed"
    for _ in range(2):
        _bake(mods, a, b)
    assert len(bpy.data.materials) == 1
    assert a.material_slots[0].material is b.material_slots[0].material
    assert len(a.material_slots) == 1 and len(b.material_slots) == 1


def test_user_materials_are_kept_in_the_data(mods):
    obj = _plane()
    first, second = bpy.data.materials.new("First"), bpy.data.materials.new("Second")
    obj.data.materials.append(first)
    obj.data.materials.append(second)
    _bake(mods, obj)
    assert list(obj.data.materials) == [first, second]
    assert all(s.link == "OBJECT" and s.material.name == "Codim Shading" for s in obj.material_slots)
    obj.material_slots[1].link = "DATA"  # how the user gets theirs back
    assert obj.material_slots[1].material is second


def test_view_transform_standard_or_warned(mods):
    scene = bpy.context.scene
    scene.view_settings.view_transform = "AgX"
    scene.codim.set_standard_view = False
    summary = _bake(mods, _plane())
    assert scene.view_settings.view_transform == "AgX"
    assert any("AgX" in m for m in summary.messages)
    scene.codim.set_standard_view = True
    summary = _bake(mods, _plane())
    assert scene.view_settings.view_transform == "Standard"
    assert not any("View Transform" in m for m in summary.messages)


def _srgb(c):
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def _render(tmp_path, name):
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 2
    scene.cycles.use_denoising = False
    scene.render.dither_intensity = 0.0
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    path = pathlib.Path(tmp_path) / f"{name}.png"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(str(path))
    pixels = np.array(image.pixels[:], dtype=np.float64).reshape(-1, 4)
    bpy.data.images.remove(image)
    return pixels


def _ortho_camera(scale):
    data = bpy.data.cameras.new("Camera")
    data.type = "ORTHO"
    data.ortho_scale = scale
    cam = bpy.data.objects.new("Camera", data)
    cam.location = (0.0, 0.0, 5.0)
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.scene.camera = cam


def _uniform(obj, color):
    # ambient only: the bake is one colour everywhere, whatever the lights
    obj.codim.k_ambient, obj.codim.k_diffuse, obj.codim.k_specular = 1.0, 0.0, 0.0
    obj.codim.color = color


@pytest.mark.parametrize("kind", ["mesh", "curves"])
def test_cycles_shows_the_baked_colour(mods, tmp_path, kind):
    color = (0.8, 0.35, 0.1)
    _ortho_camera(2.0)
    if kind == "mesh":
        obj = _plane(4.0)
    else:
        xs = np.linspace(-1.2, 1.2, 60)
        pts = np.stack([np.repeat(xs, 2), np.tile([-1.2, 1.2], 60), np.zeros(120)], axis=1)
        obj = mods.objects.new_curves_object("Strands", pts, [2] * 60, 0.03, kind="NONE")
    _uniform(obj, color)
    _bake(mods, obj)
    baked = mods.ndstore.read_attribute(obj.data, mods.ndstore.SHADING, 4)[:, :3]
    np.testing.assert_allclose(baked, np.tile(color, (len(baked), 1)), atol=1e-6)
    pixels = _render(tmp_path, kind)
    covered = pixels[pixels[:, 3] > 0.999]
    assert len(covered) > (0.9 if kind == "mesh" else 0.3) * len(pixels)
    np.testing.assert_allclose(covered[:, :3], np.tile(_srgb(color), (len(covered), 1)), atol=1.5 / 255)
    assert not math.isclose(_srgb(color)[0], color[0], abs_tol=0.02)  # the comparison is in display space
