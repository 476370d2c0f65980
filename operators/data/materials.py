# SPDX-License-Identifier: GPL-3.0-or-later
"""The display material that shows a bake as it is, and the viewport and colour settings around it.

One material, "Codim Shading", is shared by every baked object and made once per blend file (it is
found again by its ``codim_display`` tag, so renaming it does not make a second one): its node tree
feeds Attribute('codim_shading') into an Emission shader of strength 1 and the Material Output, so
Cycles and EEVEE show exactly the baked light instead of relighting it. Assignment rule, so a bake
is visible but never loses the user's materials: an object without materials (or with empty slots)
gets the Codim material in its data's slots; an object whose slots hold the user's materials keeps
them in its data (mesh or curves), and each of its slots is switched to an object-level link
showing the Codim material (``slot.link = 'OBJECT'``). Setting a slot's link back to Data in the
Material Properties restores the user's material; nothing is deleted or replaced in the data.
Solid mode shows a mesh's bake as its active colour attribute (with the 3D View's colour type
'Attribute', set by the bake operator when there is a screen); it cannot show attributes of hair
curves, so a baked Curves object gets its mean baked colour as its viewport display colour
(``Object.color``), and the shared material's viewport colour follows the last baked Curves object.
Cycles reproduces emission colours only with the 'Standard' view transform: :func:`use_standard_view`.
"""

import bpy

from . import ndstore

MATERIAL_NAME = "Codim Shading"


def _is_display(material):
    return material is not None and bool(material.get(ndstore.MATERIAL_TAG))


def _build_tree(material):
    tree = material.node_tree
    tree.nodes.clear()
    attribute = tree.nodes.new("ShaderNodeAttribute")
    attribute.attribute_type = "GEOMETRY"
    attribute.attribute_name = ndstore.SHADING
    attribute.location = (-400, 0)
    emission = tree.nodes.new("ShaderNodeEmission")
    emission.inputs["Strength"].default_value = 1.0
    emission.location = (-150, 0)
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    output.location = (100, 0)
    tree.links.new(attribute.outputs["Color"], emission.inputs["Color"])
    tree.links.new(emission.outputs["Emission"], output.inputs["Surface"])


def _tree_ok(material):
    tree = material.node_tree
    if tree is None:
        return False
    return any(
        node.bl_idname == "ShaderNodeAttribute"
        and node.attribute_name == ndstore.SHADING
        and node.outputs["Color"].is_linked
        for node in tree.nodes
    )


def display_material():
    """The shared "Codim Shading" material, created (once per blend file) when missing and its node
    tree rebuilt if it was broken."""
    material = next((m for m in bpy.data.materials if _is_display(m)), None)
    if material is None:
        material = bpy.data.materials.new(MATERIAL_NAME)
        material[ndstore.MATERIAL_TAG] = 1
    if bpy.app.version < (5, 0, 0) and not material.use_nodes:  # always on (and deprecated) from 5.0
        material.use_nodes = True
    if not _tree_ok(material):
        _build_tree(material)
    return material


def ensure_display_material(obj):
    """Make ``obj`` show its bake through the display material (rule in the module docstring),
    without removing or replacing any of the user's materials. Returns the material."""
    material = display_material()
    slots = obj.material_slots
    if len(slots) == 0:
        obj.data.materials.append(material)
        return material
    for slot in slots:
        if slot.material is material:
            continue
        if slot.link == "DATA" and slot.material is None:
            slot.material = material  # an empty data slot: nothing of the user's to keep
        else:
            slot.link = "OBJECT"
            slot.material = material
    return material


def has_display_material(obj):
    """Whether every material slot of ``obj`` shows the display material."""
    slots = obj.material_slots
    return len(slots) > 0 and all(_is_display(slot.material) for slot in slots)


def make_active(data):
    """Make ``codim_shading`` the active and render colour attribute of a mesh (Solid mode shows
    the active one; hair curves have none)."""
    colors = getattr(data, "color_attributes", None)
    if colors is None or not hasattr(colors, "active_color_name"):
        return
    if colors.active_color_name != ndstore.SHADING:
        colors.active_color_name = ndstore.SHADING
    index = colors.find(ndstore.SHADING)
    if colors.render_color_index != index:
        colors.render_color_index = index


def set_viewport_color(obj, rgb):
    """Viewport display colour for an object Solid mode cannot show attributes of (hair curves):
    ``Object.color`` and the display material's viewport colour."""
    rgba = (float(rgb[0]), float(rgb[1]), float(rgb[2]), 1.0)
    obj.color = rgba
    material = display_material()
    material.diffuse_color = rgba


def use_standard_view(scene):
    """With ``Scene.codim.set_standard_view`` set the view transform to 'Standard' (so renders show
    the baked colours exactly). Returns a warning when the option is off and another transform is
    active, else None."""
    settings = scene.view_settings
    if settings.view_transform == "Standard":
        return None
    if scene.codim.set_standard_view:
        settings.view_transform = "Standard"
        return None
    return (
        f"view transform is {settings.view_transform}: renders will not show the baked colours exactly "
        "(set Color Management > View Transform to Standard)"
    )


def show_attribute_colors(screen, flat=True, scene=None):
    """Switch every 3D View of ``screen`` (None when headless) to show attribute colours in Solid
    mode, with Flat lighting when ``flat`` (Studio lighting would light the baked light a second
    time); the same for ``scene``'s Workbench render settings, so a Workbench render shows what
    Solid mode shows. Returns the number of views changed."""
    shadings = [
        space.shading
        for area in (screen.areas if screen is not None else ())
        if area.type == "VIEW_3D"
        for space in area.spaces
        if space.type == "VIEW_3D"
    ]
    views = len(shadings)
    if scene is not None:
        shadings.append(scene.display.shading)
    changed = 0
    for i, shading in enumerate(shadings):
        if shading.color_type != "VERTEX" or (flat and shading.light != "FLAT"):
            shading.color_type = "VERTEX"
            if flat:
                shading.light = "FLAT"
            changed += i < views
    return changed
