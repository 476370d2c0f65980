"""Live re-bake and animation: moving a lamp or changing a Codim setting queues the affected objects,
one batch bakes them however many changes came in between, our own bakes do not queue anything,
large objects are skipped with a note, and a keyframed n-D rotation is re-baked on every frame of
``frame_set`` and of an animation render.

Headless Blender (the bpy wheel) runs no ``bpy.app.timers`` callbacks (there is no event loop), so
the throttle is driven through ``live.mark_dirty`` / ``live.flush`` / ``live._tick`` instead of real time.
"""

import hashlib
import math

import bpy
import helpers
import numpy as np
import pytest

SHADING = "codim_shading"


@pytest.fixture(autouse=True)
def not_live_shaded(empty_scene):
    """These objects are re-baked by Python; objects shaded live (test_live_shading) are not."""
    empty_scene.codim.live_new_objects = False


@pytest.fixture
def live(mods):
    module = mods.auto_rebake
    module.clear()
    module.reset_stats()
    yield module
    module.clear()


def _torus(dimension=3):
    bpy.ops.codim.add_torus(dimension=dimension)
    obj = bpy.context.active_object
    assert obj.codim.kind == "SURFACE"
    return obj


def _update():
    bpy.context.view_layer.update()


def _baked_scene(live, dimension=3):
    lamp = helpers.sun(rotation=(0.3, 0.2, 0.0), energy=10.0)
    obj = _torus(dimension)
    assert bpy.ops.codim.bake() == {"FINISHED"}
    _update()
    bpy.context.scene.codim.auto_bake = True
    live.clear()
    live.reset_stats()
    return lamp, obj


def test_moving_a_lamp_rebakes_once_per_batch(live):
    lamp, obj = _baked_scene(live)
    before = helpers.stored_colours(obj.data)

    lamp.rotation_euler.x += 0.6
    _update()
    assert live.pending() == [obj.name]
    lamp.rotation_euler.y += 0.4  # a second move within the same interval
    _update()
    assert live.pending() == [obj.name]
    assert np.array_equal(helpers.stored_colours(obj.data), before)  # nothing baked before the batch runs

    assert live.flush() == [obj.name]
    assert live.stats["batches"] == 1 and live.stats["bakes"] == 1
    assert not np.allclose(helpers.stored_colours(obj.data), before, atol=1e-4)

    _update()  # the depsgraph update our own bake caused queues nothing
    assert live.pending() == []
    assert live.flush() == []
    assert live.stats["bakes"] == 1


def test_the_timer_runs_one_batch(live):
    lamp, obj = _baked_scene(live)
    lamp.rotation_euler.x += 0.6
    _update()
    assert bpy.app.timers.is_registered(live._tick)
    assert live._tick() is None  # one batch, then the timer ends until the next change
    assert live.stats["batches"] == 1 and live.pending() == []
    if bpy.app.timers.is_registered(live._tick):  # called by hand above, so still scheduled
        bpy.app.timers.unregister(live._tick)


def test_nothing_happens_without_auto_bake(live):
    lamp, obj = _baked_scene(live)
    bpy.context.scene.codim.auto_bake = False
    lamp.rotation_euler.x += 0.6
    obj.codim.k_diffuse = 0.9
    _update()
    assert live.pending() == []


def test_settings_queue_their_object(live):
    lamp, obj = _baked_scene(live)
    other = _torus(3)
    bpy.ops.codim.bake()
    _update()
    live.clear()
    before = helpers.stored_colours(obj.data)
    obj.codim.k_diffuse = 0.95
    obj.codim.k_ambient = 0.3
    assert live.pending() == [obj.name]
    assert live.flush() == [obj.name]
    assert not np.allclose(helpers.stored_colours(obj.data), before)
    assert other.name not in live.pending()

    obj.codim.space = "AMBIENT"
    live.clear()
    bpy.context.scene.codim.light_direction[1] = 0.9  # the n-D light: only objects lit in n-space
    assert live.pending() == [obj.name]


def test_moving_a_surface_queues_its_fur(live):
    lamp, obj = _baked_scene(live)
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.codim.add_fur(count=50, length=0.1) == {"FINISHED"}
    fur = bpy.context.active_object
    assert fur.codim.surface == obj
    _update()
    live.clear()
    obj.location.x += 1.0
    _update()
    assert live.pending() == sorted([obj.name, fur.name])
    assert set(live.flush()) == {obj.name, fur.name}
    assert SHADING in fur.data.attributes


def test_large_objects_are_skipped_with_a_note(live, monkeypatch):
    lamp, obj = _baked_scene(live)
    before = helpers.stored_colours(obj.data)
    monkeypatch.setattr(live, "POINT_BUDGET", 10)
    lamp.rotation_euler.x += 0.6
    _update()
    assert live.flush() == []
    assert live.stats["skipped"] == 1
    assert obj.codim.note == live.TOO_LARGE
    assert np.array_equal(helpers.stored_colours(obj.data), before)


def _animated_torus():
    """A 4D torus whose xw rotation is keyframed at frames 1 and 2, lit by a sun, seen by a camera."""
    scene = bpy.context.scene
    helpers.sun(rotation=(0.8, 0.3, 0.0), energy=10.0)
    obj = _torus(4)
    obj.codim.rotation[0] = 0.0
    obj.keyframe_insert("codim.rotation", index=0, frame=1)
    obj.codim.rotation[0] = math.radians(60)
    obj.keyframe_insert("codim.rotation", index=0, frame=2)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -9.0, 0.0)
    camera.rotation_euler = (math.pi / 2, 0.0, 0.0)
    scene.camera = camera
    scene.frame_start, scene.frame_end = 1, 2
    return obj


def test_keyframed_rotation_changes_colours_per_frame(live):
    obj = _animated_torus()
    scene = bpy.context.scene
    scene.frame_set(1)
    first = helpers.stored_colours(obj.data).copy()
    scene.frame_set(2)
    second = helpers.stored_colours(obj.data).copy()
    assert not np.allclose(first, second, atol=1e-3)
    assert live.stats["frame_bakes"] >= 2
    scene.frame_set(1)
    assert np.allclose(helpers.stored_colours(obj.data), first, atol=1e-6)

    scene.codim.auto_bake = True  # playback with auto-bake: the frame bakes queue no second bake
    live.clear()
    scene.frame_set(2)
    _update()
    assert live.pending() == []
    assert np.allclose(helpers.stored_colours(obj.data), second, atol=1e-6)


def test_animation_render_bakes_every_frame(live, tmp_path):
    obj = _animated_torus()
    scene = bpy.context.scene
    scene.frame_set(1)
    expected = {1: helpers.stored_colours(obj.data).copy()}
    scene.frame_set(2)
    expected[2] = helpers.stored_colours(obj.data).copy()

    scene.render.engine = "CYCLES"
    scene.cycles.samples = 1
    scene.cycles.device = "CPU"
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = str(tmp_path / "frame_####")
    seen = {}

    def record(scene, depsgraph=None):  # runs after Codim's handlers (appended last)
        colours = helpers.stored_colours(bpy.data.objects[obj.name].data)
        seen[scene.frame_current] = hashlib.sha1(colours.tobytes()).hexdigest()

    bpy.app.handlers.frame_change_post.append(record)
    try:
        bpy.ops.render.render(animation=True)
    finally:
        bpy.app.handlers.frame_change_post.remove(record)
    for frame in (1, 2):
        assert seen[frame] == hashlib.sha1(expected[frame].tobytes()).hexdigest()
        assert (tmp_path / f"frame_{frame:04d}.png").exists()
    images = [bpy.data.images.load(str(tmp_path / f"frame_{frame:04d}.png")) for frame in (1, 2)]
    pixels = [np.array(image.pixels[:]) for image in images]
    assert not np.allclose(pixels[0], pixels[1])


def test_handlers_unregister_cleanly(live, codim):
    names = [(getattr(h, "__module__", ""), h.__name__) for h in bpy.app.handlers.frame_change_post]
    assert (live.__name__, "_on_frame_change") in names

    obj = _torus(3)
    live.mark_dirty([obj], bpy.context.scene)
    assert bpy.app.timers.is_registered(live._tick)
    live.unregister()
    try:
        assert not bpy.app.timers.is_registered(live._tick)
        assert live.pending() == []
        for handlers in (
            bpy.app.handlers.frame_change_post,
            bpy.app.handlers.depsgraph_update_post,
            bpy.app.handlers.load_post,
        ):
            assert not any(getattr(h, "__module__", "") == live.__name__ for h in handlers)
    finally:
        live.register()


def test_objects_shaded_live_are_left_to_their_modifier(live):
    lamp = helpers.sun(rotation=(0.3, 0.2, 0.0), energy=10.0)
    obj = _torus()
    obj.codim.live = True
    bpy.context.scene.codim.auto_bake = True
    lamp.rotation_euler = (1.0, 0.0, 0.0)
    _update()
    assert live.pending() == []
    assert not live.looked_after(obj)
