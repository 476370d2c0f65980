"""One source of truth: what an object draws and how it is lit lives where Blender
evaluates it, and every way a user changes it counts.

1. The material settings (colour, k_a, k_d, k_s, shininess, specular colour, compensation, exponent,
   self-shadowing, coat density) keyed as users key them (``keyframe_insert("codim.<setting>")``
   with and without an index, the I key over the panel's field, keys edited afterwards as the
   Graph Editor edits them) play live, equal to the bake of the same frame within 1/255, in Codim
   and in a Blender without Codim; they survive Live off and on, saving and undo.
2. Scenes: an object is lit by the scene it is drawn in (the n-D light read through a driver of the
   active scene), after New Scene > Full Copy and Linked Copy and File > Append and Link, or the
   panel names the scene whose lamps light it.
3. The small ones: an n-D light near 1e20, ``keyframe_insert("codim.rotation")`` without an index,
   folds counted without the points behind the eye, n set to k on a surface.
"""

import math
import types

import bpy
import helpers
import numpy as np
import pytest

LEVEL = 1.0 / 255.0


# ------------------------------------------------------------------------------------------------
# helpers


def _lit(rotation=(0.6, 0.2, 0.4)):
    """A Sun of energy 2 turned by ``rotation`` and a camera on -Y, a little above, facing the origin."""
    helpers.sun(rotation=rotation, energy=2.0)
    helpers.camera((0.0, -9.0, 2.0), (math.radians(80), 0.0, 0.0))


def _torus(**settings):
    """A live 4D Clifford torus lit in 4-space."""
    assert bpy.ops.codim.add_torus(dimension=4, resolution_u=32, resolution_v=24) == {"FINISHED"}
    settings.setdefault("space", "AMBIENT")
    return _live(bpy.context.active_object, settings)


def _live(obj, settings):
    """``obj`` with ``settings``, made live."""
    for key, value in settings.items():
        setattr(obj.codim, key, value)
    obj.codim.live = True
    assert obj.codim.live, obj.codim.note
    return obj


def _lit_sphere(**settings):
    """A plain UV sphere, live, lit in 3-space by a Sun, seen by a camera."""
    _lit()
    return _live(helpers.sphere(24, 12), settings)


def _fur(**settings):
    """Live fur on a sphere, lit in 3-space."""
    surface = _lit_sphere()
    surface.codim.live = False
    bpy.ops.codim.add_fur(count=600, length=0.3, segments=3)
    return _live(bpy.context.active_object, settings)


def _colours(drawn, obj):
    colours = drawn.colours(obj)
    assert colours is not None, f"'{obj.name}' draws no codim_shading"
    return colours


def assert_live_is_the_bake(drawn, mods, obj, scene=None):
    live = _colours(drawn, obj)
    reference = helpers.baked(mods, obj, scene)
    assert live.shape == reference.shape and np.isfinite(live).all()
    error = np.abs(live - reference).max()
    assert error <= LEVEL, f"'{obj.name}': live differs from the bake by {error:.4g} (> 1/255)"
    return live


# the settings as (name, value at frame 1, value at frame 9, what lights it, its settings)
SETTINGS = {
    "color": ((0.9, 0.2, 0.1), (0.1, 0.4, 0.9), "torus", {}),
    "k_diffuse": (0.9, 0.2, "torus", {}),
    "k_ambient": (0.0, 0.4, "sphere", {}),
    "k_specular": (0.0, 0.8, "torus", {}),
    "shininess": (2.0, 40.0, "sphere", {"k_specular": 0.7}),
    "specular_color": ((1.0, 1.0, 1.0), (0.2, 0.9, 0.3), "sphere", {"k_specular": 0.7, "shininess": 4.0}),
    "exponent": (1.0, 6.0, "torus", {"compensation": "CUSTOM"}),
    "compensation": ("NONE", "AUTO", "torus", {}),
    "density": (0.0, 0.8, "fur", {}),
    "condition": (True, False, "fur", {}),
}
MAKERS = {"torus": _torus, "sphere": _lit_sphere, "fur": _fur}


def _size(obj, name):
    prop = obj.codim.bl_rna.properties[name]
    return prop.array_length if getattr(prop, "array_length", 0) else 0


def _panel_prop(mods, obj, name):
    """(data, path) the Object panel draws for the setting ``name``: what the I key over it keys."""
    drawn = []

    class Layout:
        def prop(self, data, path, **kwargs):
            drawn.append((data, path, kwargs))

        def label(self, **kwargs):
            pass

        def __getattr__(self, attr):
            if attr.startswith("__"):
                raise AttributeError(attr)
            return lambda *args, **kwargs: Layout()

        def __setattr__(self, attr, value):
            pass

    context = types.SimpleNamespace(object=obj, active_object=obj, scene=bpy.context.scene)
    mods.panel.CODIM_PT_object.draw(types.SimpleNamespace(layout=Layout()), context)
    for data, path, _kwargs in drawn:
        if (data == obj.codim and path == name) or (path.startswith('["') and path.endswith(f'_{name}"]')):
            return data, path
    raise AssertionError(f"the panel draws no field for {name}: {[p for _, p, _ in drawn]}")


def _key(mods, obj, name, how, value, frame):
    """Set ``name`` to ``value`` and key it at ``frame`` as a user would (``how``)."""
    setattr(obj.codim, name, value)
    size = _size(obj, name)
    if how == "index":
        for index in range(size or 1):
            kwargs = {"index": index} if size else {}
            assert obj.keyframe_insert(f"codim.{name}", frame=frame, **kwargs)
    elif how == "whole":
        assert obj.keyframe_insert(f"codim.{name}", frame=frame)
    else:  # the I key over the panel's field keys the property it draws
        data, path = _panel_prop(mods, obj, name)
        owner = data.id_data
        full = path if data == owner else f"{data.path_from_id()}.{path}"
        assert owner.keyframe_insert(full, frame=frame)
    bpy.context.view_layer.update()  # Codim sees the keys (a depsgraph update)


def _between(name, start, end, now):
    if isinstance(start, str) or isinstance(start, bool):
        return True
    start, end, now = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (start, end, now))
    return bool(np.all((now - np.minimum(start, end) > 1e-3) | (start == end)) and np.all(now < np.maximum(start, end)))


# ------------------------------------------------------------------------------------------------
# 1. keyed settings play live, equal to the bake


VECTORS = ("color", "specular_color")
KEYED = [(name, how) for name in SETTINGS for how in ("index", "whole", "panel") if how != "index" or name in VECTORS]


@pytest.mark.parametrize("name, how", KEYED)
def test_a_keyed_setting_plays_live_equal_to_the_bake(mods, drawn, name, how):
    start, end, kind, settings = SETTINGS[name]
    obj = MAKERS[kind](**settings)
    scene = bpy.context.scene
    _key(mods, obj, name, how, start, 1)
    _key(mods, obj, name, how, end, 9)
    scene.frame_set(1)
    first = assert_live_is_the_bake(drawn, mods, obj)
    scene.frame_set(9)
    last = assert_live_is_the_bake(drawn, mods, obj)
    assert np.abs(first - last).max() > 0.05, f"keys on {name} do not change what is drawn"
    scene.frame_set(5)
    value = getattr(obj.codim, name)
    assert _between(name, start, end, value[:] if hasattr(value, "__len__") and not isinstance(value, str) else value)
    middle = assert_live_is_the_bake(drawn, mods, obj)
    if not isinstance(start, (str, bool)):
        assert np.abs(middle - first).max() > LEVEL and np.abs(middle - last).max() > LEVEL
    # keys moved onto the truth: none left on Object.codim's own property
    paths = [f.data_path for fcurves in mods.view_nodes.fcurve_lists(obj.animation_data) for f in fcurves]
    assert f"codim.{name}" not in paths


def test_keys_edited_afterwards_as_the_graph_editor_edits_them_play(mods, drawn):
    obj = _torus()
    scene = bpy.context.scene
    _key(mods, obj, "k_diffuse", "whole", 0.2, 1)
    _key(mods, obj, "k_diffuse", "whole", 0.9, 9)
    curves = [f for fcurves in mods.view_nodes.fcurve_lists(obj.animation_data) for f in fcurves]
    (curve,) = [f for f in curves if "k_diffuse" in f.data_path]
    curve.keyframe_points[1].co[1] = 0.4  # the key at frame 9 dragged to 0.4
    curve.keyframe_points[1].handle_left[1] = curve.keyframe_points[1].handle_right[1] = 0.4
    curve.update()
    scene.frame_set(9)
    assert obj.codim.k_diffuse == pytest.approx(0.4, abs=1e-6)
    assert_live_is_the_bake(drawn, mods, obj)


def test_keyed_settings_play_the_same_without_codim(mods, drawn, played_without_codim, tmp_path):
    scene = bpy.context.scene
    fur = _fur(k_specular=0.2)
    sphere = _lit_sphere(k_specular=0.5)
    torus = _torus(compensation="CUSTOM", k_specular=0.3)
    other = _torus()
    sphere.name, torus.name, other.name, fur.name = "Sphere", "Torus", "Other", "Fur"
    other.location.x = 3.0
    keys = {
        sphere: {"color": ((0.9, 0.2, 0.1), (0.1, 0.4, 0.9)), "k_specular": (0.1, 0.8), "shininess": (3.0, 30.0)},
        torus: {"k_diffuse": (0.9, 0.2), "exponent": (1.0, 6.0), "k_specular": (0.0, 0.6)},
        other: {"compensation": ("NONE", "AUTO")},
        fur: {"density": (0.0, 0.8), "k_diffuse": (0.9, 0.4)},
    }
    for obj, settings in keys.items():
        for name, (start, end) in settings.items():
            _key(mods, obj, name, "whole", start, 1)
            _key(mods, obj, name, "whole", end, 9)
    blend = tmp_path / "keyed.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    plain = played_without_codim(blend, (1, 5, 9), tmp_path)
    for frame in (1, 5, 9):
        scene.frame_set(frame)
        for obj in keys:
            here = assert_live_is_the_bake(drawn, mods, obj)
            there = plain[f"{obj.name}|codim_shading|{frame}"]
            assert np.abs(there - here).max() <= LEVEL, f"{obj.name} at frame {frame} without Codim"
    for obj in keys:  # and they played there: what frame 9 draws is not frame 1's
        assert np.abs(plain[f"{obj.name}|codim_shading|1"] - plain[f"{obj.name}|codim_shading|9"]).max() > 0.05


def _step(name):
    assert bpy.ops.ed.undo_push(message=name) == {"FINISHED"}


def test_settings_survive_live_off_and_on_saving_and_undo(mods, drawn, tmp_path):
    obj = _lit_sphere()
    name = obj.name
    obj.codim.k_diffuse = 0.8
    obj.codim.color = (0.2, 0.7, 0.3)
    obj.codim.compensation = "CUSTOM"
    obj.codim.exponent = 2.5
    live = assert_live_is_the_bake(drawn, mods, obj)
    obj.codim.live = False
    assert mods.codim_modifiers.live_modifier(obj) is None
    obj.codim.k_diffuse = 0.6  # set while baked, not live
    assert obj.codim.k_diffuse == pytest.approx(0.6)
    obj.codim.live = True
    assert tuple(obj.codim.color) == pytest.approx((0.2, 0.7, 0.3))
    assert obj.codim.compensation == "CUSTOM" and obj.codim.exponent == pytest.approx(2.5)
    again = assert_live_is_the_bake(drawn, mods, obj)
    assert np.abs(again - live).max() > 0.02  # the change made while not live shows
    blend = tmp_path / "saved.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    obj = bpy.data.objects[name]
    assert obj.codim.k_diffuse == pytest.approx(0.6) and obj.codim.exponent == pytest.approx(2.5)
    assert np.abs(assert_live_is_the_bake(drawn, mods, obj) - again).max() <= LEVEL
    _step("opened")
    obj.codim.k_diffuse = 0.1
    _step("darker")
    assert_live_is_the_bake(drawn, mods, obj)
    assert bpy.ops.ed.undo() == {"FINISHED"}
    obj = bpy.data.objects[name]
    assert obj.codim.k_diffuse == pytest.approx(0.6)
    assert np.abs(assert_live_is_the_bake(drawn, mods, obj) - again).max() <= LEVEL


def test_a_duplicate_keeps_its_own_settings(mods, drawn):
    obj = _lit_sphere()
    with bpy.context.temp_override(selected_objects=[obj], selected_editable_objects=[obj], active_object=obj):
        assert bpy.ops.object.duplicate() == {"FINISHED"}
    copy = next(o for o in bpy.data.objects if o.type == "MESH" and o is not obj)
    copy.codim.k_diffuse = 0.1
    copy.codim.color = (0.1, 0.9, 0.1)
    assert obj.codim.k_diffuse == pytest.approx(0.5)
    for each in (obj, copy):
        assert_live_is_the_bake(drawn, mods, each)
    assert np.abs(_colours(drawn, obj) - _colours(drawn, copy)).max() > 0.1


def test_a_keyed_colour_plays_after_the_shading_group_was_deleted_and_rebuilt(mods, drawn):
    """Deleting the live group leaves the drivers from the settings without their input for a
    while; Blender stops evaluating such a driver for good, so the rebuilt group would keep the
    colour of the moment (the soak: 72/255 from the bake at a keyed frame)."""
    obj = _lit_sphere()
    bpy.data.node_groups.remove(mods.codim_modifiers.live_modifier(obj).node_group)
    bpy.context.view_layer.update()
    assert mods.codim_modifiers.live_modifier(obj).node_group is not None
    _key(mods, obj, "color", "whole", (0.9, 0.2, 0.1), 1)
    _key(mods, obj, "color", "whole", (0.1, 0.4, 0.9), 9)
    for frame in (1, 5, 9):
        bpy.context.scene.frame_set(frame)
        assert_live_is_the_bake(drawn, mods, obj)
    assert all(curve.driver.is_valid for curve in obj.animation_data.drivers)


# ------------------------------------------------------------------------------------------------
# 2. lit by the scene it is in


def _scene_objects():
    """Scene 1: a Sun, a camera, a live 4D torus lit in 4-space and a live sphere lit in 3-space."""
    sphere = _lit_sphere(k_specular=0.3)
    sphere.name = "Sphere"
    torus = _torus(k_specular=0.3)
    torus.name = "Torus"
    bpy.context.scene.codim.light_direction[:4] = (0.5, -0.3, 0.4, 0.7)
    return torus, sphere


def _in(scene):
    """Evaluate ``scene`` as the window's scene (what is drawn and rendered there)."""
    bpy.context.window.scene = scene
    bpy.context.view_layer.update()


def _relight(scene):
    """Move ``scene``'s n-D light and turn its Sun: what lights its objects differs from scene 1's."""
    scene.codim.light_direction[:4] = (-0.6, 0.2, 0.1, -0.5)
    for lamp in (o for o in scene.objects if o.type == "LIGHT"):
        lamp.rotation_euler = (1.1, -0.5, 2.0)


def test_full_copy_is_lit_by_its_own_scene(mods, drawn):
    torus, sphere = _scene_objects()
    first = bpy.context.scene
    before = {o.name: _colours(drawn, o) for o in (torus, sphere)}
    assert bpy.ops.scene.new(type="FULL_COPY") == {"FINISHED"}
    copy = bpy.context.scene
    assert copy != first
    _relight(copy)
    _in(copy)
    copies = [o for o in copy.objects if o.type == "MESH"]
    assert len(copies) == 2 and not set(copies) & {torus, sphere}
    for obj in copies:
        live = assert_live_is_the_bake(drawn, mods, obj, copy)
        assert np.abs(live - before[obj.name.split(".")[0]]).max() > 0.05  # lit by the copy's lights
        assert not mods.live_problems.problems(obj, copy)
    _in(first)
    for obj in (torus, sphere):
        assert np.abs(assert_live_is_the_bake(drawn, mods, obj, first) - before[obj.name]).max() <= LEVEL


def test_a_full_copy_of_a_linked_copy_with_a_lamp_of_its_own_is_lit_by_its_lamps(mods, drawn):
    """A Full Copy of a Linked Copy that has a lamp the first scene has not: the copied torus is
    bound to the first scene's group, lit by one lamp of the copy's two, and no depsgraph update
    reports it. The frame change the copy makes binds it to the copy's lamps (the soak, seed
    13131: 0.47 from its bake, until the file was saved and opened again)."""
    _lit()
    torus = _torus(space="PROJECTED", k_specular=0.3)
    assert bpy.ops.scene.new(type="LINK_COPY") == {"FINISHED"}
    helpers.sun(rotation=(1.1, -0.5, 2.0), energy=2.0, name="Copy's Sun")
    assert bpy.ops.scene.new(type="FULL_COPY") == {"FINISHED"}
    copy = bpy.context.scene
    (copied,) = [o for o in copy.objects if o.type == "MESH"]
    assert copied != torus
    live = assert_live_is_the_bake(drawn, mods, copied, copy)
    assert np.abs(live - helpers.baked(mods, torus, bpy.data.scenes[0])).max() > 0.05  # two lamps, not one


def test_linked_copy_lights_in_each_scene_by_its_light_or_says_whose_lamps(mods, drawn):
    torus, sphere = _scene_objects()
    first = bpy.context.scene
    assert bpy.ops.scene.new(type="LINK_COPY") == {"FINISHED"}
    copy = bpy.context.scene
    assert set(copy.objects) >= {torus, sphere}
    copy.codim.light_direction[:4] = (-0.6, 0.2, 0.1, -0.5)
    for scene in (copy, first):
        _in(scene)
        assert_live_is_the_bake(drawn, mods, torus, scene)  # its n-D light is the scene's own
        assert not mods.live_problems.problems(torus, scene)
    # the sphere's lamps are one scene's: the panel says whose, in the other scene
    _in(copy)
    notes = mods.live_problems.problems(sphere, copy)
    assert len(notes) == 1 and f"'{first.name}'" in notes[0] and "lamps" in notes[0], notes


def test_an_object_in_two_scenes_whose_lamps_differ_is_lit_by_one_and_the_other_says_so(mods, drawn):
    """A lamp in the Linked Copy only (as Append puts the lamps it brings into the window's scene:
    the soak, seed 303, 48/255 from the copy's bake): the shared torus is lit live by its first
    scene's lamps in both, which the copy's panel says, and in the first scene live is its bake."""
    _lit()
    torus = _torus(space="PROJECTED", k_specular=0.3)
    first = bpy.context.scene
    assert bpy.ops.scene.new(type="LINK_COPY") == {"FINISHED"}
    copy = bpy.context.scene
    helpers.sun(rotation=(1.1, -0.5, 2.0), energy=2.0, name="Copy's Sun")
    _in(copy)
    notes = mods.live_problems.problems(torus, copy)
    assert len(notes) == 1 and f"with the lamps of '{first.name}'" in notes[0], notes
    assert np.abs(_colours(drawn, torus) - helpers.baked(mods, torus, copy)).max() > 0.05  # why it is said
    _in(first)
    assert_live_is_the_bake(drawn, mods, torus, first)


def _save_source(tmp_path):
    torus, sphere = _scene_objects()
    blend = tmp_path / "source.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.read_homefile(use_empty=True)
    _lit(rotation=(1.1, -0.5, 2.0))
    bpy.context.scene.name = "Shot"
    bpy.context.scene.codim.light_direction[:4] = (-0.6, 0.2, 0.1, -0.5)
    return blend


def test_appended_objects_are_lit_by_the_scene_they_are_put_in(mods, drawn, tmp_path):
    blend = _save_source(tmp_path)
    shot = bpy.context.scene
    for name in ("Torus", "Sphere"):
        assert bpy.ops.wm.append(directory=f"{blend}/Object/", filename=name) == {"FINISHED"}
    assert list(bpy.data.scenes) == [shot], "the source's scene came along"
    bpy.context.view_layer.update()
    for name in ("Torus", "Sphere"):
        obj = bpy.data.objects[name]
        assert obj.name in shot.objects
        assert_live_is_the_bake(drawn, mods, obj, shot)
        assert not mods.live_problems.problems(obj, shot)
    assert not [o for o in bpy.data.objects if o.type == "LIGHT" and not o.users_scene]
    brought = [o.name for o in shot.objects if o.type == "LIGHT" and o.name != "Sun"]
    notes = " ".join(bpy.data.objects[name].codim.note for name in ("Torus", "Sphere"))
    for name in brought:  # Blender appends the lamps the source's live group held: never silently
        assert f"'{name}'" in notes and "Appended with the lamps" in notes, (brought, notes)


def test_objects_appended_from_a_scene_named_as_this_one_are_lit_by_this_one(mods, drawn, tmp_path):
    """Every file's first scene is "Scene": a live group appended from one is tagged with this
    scene's name too, and is not taken for this scene's own (the soak: 115/255 from the bake)."""
    blend = _save_source(tmp_path)
    shot = bpy.context.scene
    shot.name = "Scene"
    for name in ("First", "Second"):
        assert bpy.ops.wm.append(directory=f"{blend}/Object/", filename="Sphere") == {"FINISHED"}
        bpy.data.objects["Sphere"].name = name
        bpy.context.view_layer.update()
    spheres = [bpy.data.objects[name] for name in ("First", "Second")]
    for sphere in spheres:
        assert_live_is_the_bake(drawn, mods, sphere, shot)
    assert len({mods.codim_modifiers.live_modifier(sphere).node_group for sphere in spheres}) == 1
    # the second brings a lamp with a group this scene already has one of: said in its note (the
    # first's group, the only one tagged "Scene" then, became the scene's, its lamp the scene's)
    brought = sorted(o.name for o in shot.objects if o.type == "LIGHT" and o.name != "Sun")
    assert len(brought) == 2 and f"'{brought[-1]}'" in spheres[1].codim.note, (brought, spheres[1].codim.note)


def test_a_linked_torus_is_lit_by_the_scene_it_is_linked_into(mods, drawn, tmp_path):
    blend = _save_source(tmp_path)
    shot = bpy.context.scene
    assert bpy.ops.wm.append(directory=f"{blend}/Object/", filename="Torus") == {"FINISHED"}
    local = bpy.data.objects["Torus"]
    local.name = "Local"
    assert bpy.ops.wm.link(directory=f"{blend}/Object/", filename="Torus") == {"FINISHED"}
    linked = next(o for o in bpy.data.objects if o.library is not None and o.name == "Torus")
    assert linked.name in shot.objects
    bpy.context.view_layer.update()
    reference = assert_live_is_the_bake(drawn, mods, local, shot)
    error = np.abs(_colours(drawn, linked) - reference).max()
    assert error <= LEVEL, f"the linked torus differs from the appended one by {error:.3g}"
    shot.codim.light_direction[:4] = (0.3, 0.3, -0.6, 0.4)  # the shot's light moves: both follow
    bpy.context.view_layer.update()
    reference = assert_live_is_the_bake(drawn, mods, local, shot)
    assert np.abs(_colours(drawn, linked) - reference).max() <= LEVEL
    assert not mods.live_problems.problems(linked, shot)  # lit in 4-space: by the shot's n-D light
    assert bpy.ops.wm.link(directory=f"{blend}/Object/", filename="Sphere") == {"FINISHED"}
    sphere = next(o for o in bpy.data.objects if o.library is not None and o.name == "Sphere")
    (note,) = mods.live_problems.problems(sphere, shot)  # lit in 3-space by its file's lamps: said
    assert "lamps of scene 'Scene'" in note and "source.blend" in note and "'Shot'" in note


def test_a_file_whose_nd_light_drivers_name_a_scene_opens_reading_the_evaluated_one(mods, drawn, tmp_path):
    torus = _torus()
    scene = bpy.context.scene
    view = mods.view_nodes
    for i in range(4):  # as Codim drove them before: by the scene they were made in
        source = f'["{mods.ndstore.LIGHT}"][{i}]'
        mods.drivers.plain_driver(torus, view.path(torus, view.light_name(i)), None, "SCENE", scene, source)
    mods.drivers.plain_driver(
        torus, view.path(torus, view.STRENGTH), None, "SCENE", scene, f'["{mods.ndstore.LIGHT_STRENGTH}"]'
    )
    blend, name = tmp_path / "before.blend", torus.name
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    torus = bpy.data.objects[name]
    variables = [v for f in torus.animation_data.drivers for v in f.driver.variables]
    light = [v for v in variables if v.targets[0].data_path.startswith('["codim_light')]
    assert len(light) == 5 and all(v.type == "CONTEXT_PROP" for v in light)
    assert_live_is_the_bake(drawn, mods, torus)


# ------------------------------------------------------------------------------------------------
# 3. the small ones


@pytest.mark.parametrize("scale", [1e20, 1e-20, 1.0])
def test_an_nd_light_of_any_size_lights_as_the_bake(mods, drawn, scale):
    torus = _torus(k_specular=0.3)
    bpy.context.scene.codim.light_direction[:4] = [scale * c for c in (0.5, -0.3, 0.4, 0.7)]
    live = assert_live_is_the_bake(drawn, mods, torus)
    assert np.ptp(live[:, :3]) > 0.05


def test_keying_the_whole_nd_rotation_makes_one_curve_a_plane(mods):
    torus = _torus()
    torus.codim.rotation[0] = 0.5
    assert torus.keyframe_insert("codim.rotation", frame=1)
    bpy.context.scene.frame_set(2)  # the keys move before the frame is evaluated
    view = mods.view_nodes
    keyed = [f for fcurves in view.fcurve_lists(torus.animation_data)[:-1] for f in fcurves]  # not the drivers
    planes = [view.path(torus, name) for name in view.planes(4)]
    assert sorted(f.data_path for f in keyed) == sorted(planes), [f.data_path for f in keyed]
    assert torus.codim.rotation[0] == pytest.approx(0.5)


class _Labels:
    """A layout that keeps what a panel says: (text, icon) of each label."""

    def __init__(self, found):
        object.__setattr__(self, "found", found)

    def label(self, text="", icon="NONE", **_kwargs):
        self.found.append((text, icon))

    def __setattr__(self, name, value):
        pass

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return lambda *args, **kwargs: _Labels(self.found)


def _view_panel(mods, obj):
    found = []
    context = types.SimpleNamespace(
        object=obj,
        active_object=obj,
        scene=bpy.context.scene,
        evaluated_depsgraph_get=bpy.context.evaluated_depsgraph_get,
    )
    mods.panel.CODIM_PT_view.draw(types.SimpleNamespace(layout=_Labels(found)), context)
    return [text for text, _icon in found]


def test_the_folds_the_view_panel_counts_are_not_the_points_behind_the_eye(mods, drawn):
    torus = _torus()
    torus.codim.space = "PROJECTED"
    torus.codim.rotation[1] = 0.5
    torus.codim.eye_distance = 0.8  # the torus reaches w = 1: points at or behind the 4D eye
    behind = drawn.attribute(torus, "codim_behind")[:, 0]
    folded = drawn.attribute(torus, "codim_folded")[:, 0]
    assert behind.any() and (folded & behind).any()  # what the panel must not count
    labels = [text for text in _view_panel(mods, torus) if "folds the surface" in text]
    count = int(np.count_nonzero(folded & ~behind))
    assert labels == ([mods.view_nodes.folded_text(count)] if count else []), (labels, count)


@pytest.mark.parametrize("dimension", [4, 3])
def test_setting_n_to_k_on_a_surface_refuses_with_a_note_and_no_traceback(mods, drawn, capfd, dimension):
    assert bpy.ops.codim.add_torus(dimension=dimension, resolution_u=24, resolution_v=16) == {"FINISHED"}
    torus = bpy.context.active_object
    torus.codim.space = "AMBIENT"
    torus.codim.compensation = "AUTO"  # p(k, n) has no value for k = n
    torus.codim.live = True
    assert torus.codim.live, torus.codim.note
    capfd.readouterr()
    torus.codim.ambient_dimension = 2
    bpy.context.view_layer.update()
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err and "Error" not in out + err, out + err
    assert not torus.codim.live
    assert "n = 2" in torus.codim.note and f"n = {dimension}" in torus.codim.note, torus.codim.note
    torus.codim.ambient_dimension = dimension  # set back: it lights again as before
    torus.codim.live = True
    assert torus.codim.live, torus.codim.note
    assert_live_is_the_bake(drawn, mods, torus)


def test_the_panel_of_an_object_whose_lamp_was_just_deleted_draws(mods, drawn):
    sphere = _lit_sphere()
    bpy.context.view_layer.update()
    assert not mods.live_problems.problems(sphere, bpy.context.scene)
    lamp = next(o for o in bpy.data.objects if o.type == "LIGHT")
    bpy.data.objects.remove(lamp)  # before any depsgraph update rebuilds the group
    assert not mods.live_problems.problems(sphere, bpy.context.scene)
    assert_live_is_the_bake(drawn, mods, sphere)
