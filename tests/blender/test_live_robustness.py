"""Live shading survives what users do (``Object.codim.live`` is the contract): renaming the
"Codim Shading" modifier, a modifier of their own with that name, deleting the node group,
applying the modifier, an object in two scenes, switching the active camera; and the lamps that
light an object, in bake and live alike, are the ones Cycles lights it with (excluded collections,
collections disabled for renders, hidden ones, lamp rigs brought in as collection instances)."""

import bpy
import helpers
import numpy as np
import pytest


def _labels(mods, obj):
    """What the Bake panel's live box says about ``obj``."""
    layout = helpers.Recorder()
    mods.panel.draw_live(layout, obj, bpy.context.scene)
    return layout.log.labels


def _ours(obj):
    return [
        m
        for m in obj.modifiers
        if m.type == "NODES" and m.node_group is not None and "codim_live_scene" in m.node_group
    ]


# ------------------------------------------------------------------------------------------------
# the modifier and the group are known by what they are, not by their names


def test_a_renamed_modifier_stays_connected(mods):
    helpers.lamp()
    obj = helpers.sphere(24, 12)
    obj.codim.live = True
    mod = obj.modifiers["Codim Shading"]
    mod.name = "My Shading"
    assert mods.codim_modifiers.live_modifier(obj) == mod and mods.codim_modifiers.is_live(obj)
    obj.codim.color = (0.1, 0.9, 0.2)  # the settings still reach it
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))
    obj.codim.live = False
    assert len(obj.modifiers) == 0  # Live off takes it, whatever its name
    obj.codim.live = True
    obj.modifiers[0].name = "Renamed Again"
    obj.codim.live = False
    obj.codim.live = True
    assert len(_ours(obj)) == 1  # never a second one


def test_a_renamed_modifier_keeps_a_codim_objects_analytic_frames(mods):
    helpers.lamp()
    helpers.camera()
    bpy.ops.codim.add_torus(dimension=4, resolution_u=24, resolution_v=16)
    torus = bpy.context.active_object
    torus.codim.live = True
    mods.codim_modifiers.live_modifier(torus).name = "My Shading"
    helpers.assert_close(helpers.live_colours(torus), helpers.baked(mods, torus))


def test_a_users_own_modifier_named_codim_shading_is_not_taken_for_it(mods):
    helpers.lamp()
    obj = helpers.sphere(24, 12)
    theirs = obj.modifiers.new("Codim Shading", "SUBSURF")
    theirs.levels = 1
    obj.codim.live = True
    ours = mods.codim_modifiers.live_modifier(obj)
    assert ours is not None and ours != theirs and ours.type == "NODES" and obj.modifiers[-1] == ours
    assert obj.modifiers[0] == theirs  # kept, with its name
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, helpers.applied_copy(obj)))
    obj.codim.live = False
    assert list(obj.modifiers) == [theirs]


def test_a_users_nodes_modifier_named_codim_shading_is_not_taken_for_it(mods):
    helpers.lamp()
    obj = helpers.sphere(24, 12)
    theirs = obj.modifiers.new("Codim Shading", "NODES")
    tree = bpy.data.node_groups.new("Mine", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    tree.links.new(tree.nodes.new("NodeGroupInput").outputs[0], tree.nodes.new("NodeGroupOutput").inputs[0])
    theirs.node_group = tree
    assert mods.codim_modifiers.live_modifier(obj) is None and not mods.codim_modifiers.is_live(obj)
    obj.codim.live = True
    ours = mods.codim_modifiers.live_modifier(obj)
    assert ours != theirs and theirs.node_group == tree
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))
    obj.codim.live = False
    assert list(obj.modifiers) == [theirs]


def test_deleting_the_node_group_restores_it_while_live_is_on(mods):
    helpers.lamp()
    obj = helpers.sphere(24, 12)
    obj.codim.live = True
    bpy.data.node_groups.remove(mods.codim_modifiers.live_modifier(obj).node_group)
    bpy.context.view_layer.update()
    assert obj.codim.live and mods.codim_modifiers.is_live(obj)
    assert mods.codim_modifiers.live_modifier(obj).node_group is not None
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))
    obj.codim.live = False
    assert len(obj.modifiers) == 0


@pytest.mark.parametrize("how", ["apply", "remove"])
def test_applying_or_removing_the_modifier_turns_live_off_and_says_so(mods, how):
    helpers.lamp()
    obj = helpers.sphere(24, 12)
    obj.codim.live = True
    if how == "apply":
        with bpy.context.temp_override(object=obj, active_object=obj):
            assert bpy.ops.object.modifier_apply(modifier="Codim Shading") == {"FINISHED"}
    else:
        obj.modifiers.remove(obj.modifiers["Codim Shading"])
    bpy.context.view_layer.update()
    assert not obj.codim.live
    assert obj.codim.note.startswith("Live off") and "no longer follow" in obj.codim.note
    obj.codim.live = True  # on again: one modifier, lit
    assert len(_ours(obj)) == 1
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))


def test_an_object_that_can_no_longer_be_live_is_unticked_with_its_reason(mods):
    bpy.ops.mesh.primitive_torus_add()
    torus = bpy.context.active_object
    torus.codim.live = True
    assert mods.codim_modifiers.is_live(torus)
    torus.codim.space = "AMBIENT"  # an ordinary mesh in its own space: the bake lights it
    bpy.context.view_layer.update()
    assert not torus.codim.live and not torus.modifiers
    assert torus.codim.note == f"Live off: {mods.live_problems.AMBIENT_NOTE}"


# ------------------------------------------------------------------------------------------------
# scenes and cameras


def test_an_object_in_two_scenes_is_lit_by_one_and_the_panel_says_which(mods):
    helpers.lamp()
    obj = helpers.sphere(24, 12)
    obj.codim.live = True
    here = bpy.context.scene
    other = bpy.data.scenes.new("Other")
    other.collection.objects.link(obj)
    labels = _labels(mods, obj)
    assert any("Other" in label and here.name in label for label in labels), labels
    bpy.data.scenes.remove(other)
    assert not any("Other" in label for label in _labels(mods, obj))


def test_switching_the_active_camera_between_perspective_and_orthographic(mods):
    helpers.lamp()
    persp = helpers.camera(kind="PERSP")
    ortho = helpers.camera(kind="ORTHO", location=(-4.0, -5.0, 3.0))
    obj = helpers.sphere(24, 12, k_specular=0.8, shininess=8.0)
    scene = bpy.context.scene
    scene.camera = persp
    obj.codim.live = True
    first = helpers.live_colours(obj)
    helpers.assert_close(first, helpers.baked(mods, obj))
    scene.camera = ortho
    second = helpers.live_colours(obj)
    assert np.abs(second - first).max() > 0.01
    helpers.assert_close(second, helpers.baked(mods, obj))
    scene.camera = persp
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))


def test_camera_markers_switching_perspective_and_orthographic(mods):
    helpers.lamp()
    persp = helpers.camera(kind="PERSP")
    ortho = helpers.camera(kind="ORTHO", location=(-4.0, -5.0, 3.0))
    scene = bpy.context.scene
    scene.timeline_markers.new("P", frame=1).camera = persp
    scene.timeline_markers.new("O", frame=5).camera = ortho
    obj = helpers.sphere(24, 12, k_specular=0.8, shininess=8.0)
    scene.frame_set(1)
    obj.codim.live = True
    first = helpers.live_colours(obj)
    scene.frame_set(6)
    assert scene.camera == ortho
    second = helpers.live_colours(obj)
    assert np.abs(second - first).max() > 0.01
    helpers.assert_close(second, helpers.baked(mods, obj))


def test_specular_without_a_camera_says_what_the_bake_says(mods):
    helpers.lamp()
    obj = helpers.sphere(24, 12, k_specular=0.5)
    obj.codim.live = True
    with pytest.raises(mods.bake.BakeError, match="needs a view") as refused:
        helpers.baked(mods, obj)
    assert any("needs a view" in label for label in _labels(mods, obj))
    assert str(refused.value).split(": ", 1)[1] in " ".join(_labels(mods, obj))
    helpers.camera()
    assert not any("needs a view" in label for label in _labels(mods, obj))


# ------------------------------------------------------------------------------------------------
# the lamps Cycles lights with


def _collection(name, parent=None):
    collection = bpy.data.collections.new(name)
    (parent or bpy.context.scene.collection).children.link(collection)
    return collection


def _into(lamp, collection):
    for other in list(lamp.users_collection):
        other.objects.unlink(lamp)
    collection.objects.link(lamp)
    return lamp


def _layer(collection):
    def find(layer):
        if layer.collection == collection:
            return layer
        return next((found for child in layer.children if (found := find(child)) is not None), None)

    return find(bpy.context.view_layer.layer_collection)


def _cycles(tmp_path, name):
    """A tiny Cycles render of the scene, as pixels."""
    scene = bpy.context.scene
    helpers.tiny_render(scene, tmp_path / f"{name}.png")
    scene.cycles.samples = 4
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(str(tmp_path / f"{name}.png"))
    pixels = np.array(image.pixels[:], dtype=np.float32)
    bpy.data.images.remove(image)
    return pixels


HIDINGS = {
    "excluded": lambda c: setattr(_layer(c), "exclude", True),
    "disabled in renders": lambda c: setattr(c, "hide_render", True),
    "hidden in the view layer": lambda c: setattr(_layer(c), "hide_viewport", True),
    "disabled in viewports": lambda c: setattr(c, "hide_viewport", True),
}


@pytest.mark.parametrize("hiding", list(HIDINGS))
def test_a_lamp_in_a_hidden_collection_lights_neither_bake_nor_live(mods, hiding, tmp_path):
    helpers.camera()
    key = helpers.lamp("SUN", color=(0.2, 0.4, 1.0))
    obj = helpers.sphere(24, 12)
    obj.codim.live = True
    rig = _collection("Rig")
    extra = _into(helpers.lamp("POINT", location=(0.0, -3.0, 1.0), color=(1.0, 0.3, 0.1), energy=1500.0), rig)
    lit = helpers.live_colours(obj)
    helpers.assert_close(lit, helpers.baked(mods, obj))
    render_lit = _cycles(tmp_path, "lit") if hiding in {"excluded", "disabled in renders"} else None
    HIDINGS[hiding](rig)
    bpy.context.view_layer.update()
    assert mods.scene_data.lamps(bpy.context.scene) == [key]
    live = helpers.live_colours(obj)
    assert np.abs(live - lit).max() > 0.1
    helpers.assert_close(live, helpers.baked(mods, obj))
    if render_lit is not None:  # Cycles does not light with it either
        render_hidden = _cycles(tmp_path, "hidden")
        bpy.data.objects.remove(extra)
        assert np.abs(_cycles(tmp_path, "without") - render_hidden).max() <= 2 * helpers.LEVEL
        assert np.abs(render_lit - render_hidden).max() > 0.1


def test_a_nested_collection_inherits_its_parents_exclusion(mods):
    key = helpers.lamp("SUN")
    outer = _collection("Outer")
    inner = _collection("Inner", outer)
    _into(helpers.lamp("POINT"), inner)
    assert len(mods.scene_data.lamps(bpy.context.scene)) == 2
    outer.hide_render = True
    assert mods.scene_data.lamps(bpy.context.scene) == [key]
    outer.hide_render = False
    _layer(outer).exclude = True
    assert mods.scene_data.lamps(bpy.context.scene) == [key]


def _rig_instance(lamps, offset=(0.0, 0.0, 0.0)):
    """A lamp rig (a collection of ``lamps``, excluded from the view layer as rigs usually are)
    brought in as a collection instance, moved and turned."""
    rig = _collection("Rig")
    for lamp in lamps:
        _into(lamp, rig)
    rig.instance_offset = offset
    _layer(rig).exclude = True
    instance = helpers.link(bpy.data.objects.new("Rig Instance", None))
    instance.instance_type = "COLLECTION"
    instance.instance_collection = rig
    instance.location = (1.0, -1.0, 0.5)
    instance.rotation_euler = (0.0, 0.0, 0.7)
    bpy.context.view_layer.update()
    return instance


def test_a_lamp_rig_instance_lights_the_bake_where_it_stands(mods, tmp_path):
    helpers.camera()
    obj = helpers.sphere(24, 12, k_specular=0.3)
    sun = helpers.lamp("SUN", color=(0.2, 0.4, 1.0))
    point = helpers.lamp("POINT", location=(0.0, -3.0, 1.0), color=(1.0, 0.3, 0.1), energy=1500.0)
    instance = _rig_instance([sun, point], offset=(0.5, 0.0, 0.0))
    assert mods.scene_data.lamps(bpy.context.scene) == []
    rgba, messages = mods.bake.compute(obj, bpy.context.scene)
    assert mods.scene_data.DEFAULT_LIGHT not in messages
    render_rig = _cycles(tmp_path, "rig")

    # the same lamps, made real where the instance puts them, light it the same
    bpy.context.view_layer.objects.active = instance
    instance.select_set(True)
    assert bpy.ops.object.duplicates_make_real() == {"FINISHED"}
    bpy.data.objects.remove(instance)
    bpy.context.view_layer.update()
    assert len(mods.scene_data.lamps(bpy.context.scene)) == 2
    real, _ = mods.bake.compute(obj, bpy.context.scene)
    assert np.abs(rgba - real).max() <= 1e-6
    assert np.ptp(real[:, :3]) > 0.05
    assert np.abs(_cycles(tmp_path, "real") - render_rig).max() <= 2 * helpers.LEVEL  # and so does Cycles


def test_live_says_it_does_not_see_lamps_of_collection_instances(mods):
    obj = helpers.sphere(24, 12)
    helpers.camera()
    obj.codim.live = True
    _rig_instance([helpers.lamp("SUN")])
    labels = _labels(mods, obj)
    assert any("Rig Instance" in label and "Make Instances Real" in label for label in labels), labels
    near = helpers.lamp("SUN", rotation=(0.1, 0.2, 0.3))
    bpy.context.view_layer.update()
    assert any("Rig Instance" in label for label in _labels(mods, obj))
    helpers.assert_close(helpers.live_colours(obj), _bake_with_only(mods, obj, [near]))


def _bake_with_only(mods, obj, lamps):
    """The bake of ``obj`` lit by ``lamps`` alone: the other lamps' instancers hidden for it."""
    hidden = [o for o in bpy.context.scene.objects if o.instance_type == "COLLECTION"]
    for o in hidden:
        o.hide_render = True
    try:
        return helpers.baked(mods, obj)
    finally:
        for o in hidden:
            o.hide_render = False


def test_lamps_in_the_viewport_only_or_renders_only_do_not_light(mods):
    key = helpers.lamp("SUN")
    hidden = helpers.lamp("POINT")
    hidden.hide_set(True)
    unrendered = helpers.lamp("POINT")
    unrendered.hide_render = True
    assert mods.scene_data.lamps(bpy.context.scene) == [key]
