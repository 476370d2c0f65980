"""Live off keeps what was shown: turning ``Object.codim.live`` off writes the colours
the live modifier showed into the object's data as a bake (within 1/255), for meshes and fur;
where modifiers change the number of points, the colours that the modifiers then show as Live
showed, the difference in the note when it exceeds an 8-bit level, and never the
all-white attribute Live leaves for Solid mode."""

import bpy
import helpers
import numpy as np

SHADING = "codim_shading"
LEVEL = 1.0 / 255.0


def _shown(obj):
    return helpers.stored_colours(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data)


def test_live_off_keeps_the_colours_of_a_surface():
    helpers.sun(rotation=(0.7, 0.2, 0.4), energy=10.0)
    bpy.ops.codim.add_torus(dimension=3)
    torus = bpy.context.active_object
    assert torus.codim.live
    shown = _shown(torus)
    assert np.ptp(shown[:, :3]) > 0.1
    torus.codim.live = False
    assert "Codim Shading" not in torus.modifiers
    kept = helpers.stored_colours(torus.data)
    assert kept.shape == shown.shape and np.abs(kept - shown).max() <= LEVEL
    assert torus.data.color_attributes.active_color_name == SHADING
    assert np.abs(_shown(torus) - shown).max() <= LEVEL  # what is drawn now: the same colours
    assert torus.codim.note == ""


def test_live_off_keeps_the_colours_of_fur():
    helpers.sun(rotation=(0.7, 0.2, 0.4), energy=10.0)
    helpers.camera((0.0, -8.0, 2.0), (0.0, 0.0, 0.0))
    bpy.ops.codim.add_torus(dimension=3)
    bpy.ops.codim.add_fur(count=300, length=0.3, segments=3, direction_random=0.4)
    fur = bpy.context.active_object
    assert fur.type == "CURVES" and fur.codim.live
    shown = _shown(fur)
    fur.codim.live = False
    kept = helpers.stored_colours(fur.data)
    assert kept.shape == shown.shape and np.abs(kept - shown).max() <= LEVEL
    assert np.ptp(kept[:, :3]) > 0.01


def test_live_off_with_more_points_drawn_keeps_what_they_show_and_says_how_far():
    """Modifiers that change the point count: the colours kept on the data are those
    the modifiers then show as Live showed, the note gives the difference beyond an 8-bit level."""
    helpers.sun(rotation=(0.7, 0.2, 0.4), energy=10.0)
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    cube.modifiers.new("Subdivision", "SUBSURF")
    cube.codim.live = True
    assert np.all(helpers.stored_colours(cube.data) == 1.0)  # the attribute Live leaves for Solid mode
    shown = _shown(cube)
    cube.codim.live = False
    assert [m.name for m in cube.modifiers] == ["Subdivision"]
    assert SHADING in cube.data.attributes and not np.all(helpers.stored_colours(cube.data) == 1.0)
    now = _shown(cube)
    assert now.shape == shown.shape == (26, 4)
    assert np.abs(now[:8] - shown[:8]).max() <= LEVEL  # the cube's own corners show what Live showed
    worst = float(np.abs(now - shown).max())
    note = cube.codim.note
    if worst > LEVEL:
        assert note.startswith("Live off: ") and "'Subdivision'" in note and "(8 to 26)" in note, note
        assert f"{worst * 255:.1f}/255" in note, (note, worst * 255)
    else:
        assert note == ""


def test_live_off_replaces_an_older_bake_with_what_was_shown():
    """A baked mesh made live and turned off again shows the live colours, not the old bake."""
    sun = helpers.sun(rotation=(0.7, 0.2, 0.4), energy=10.0)
    bpy.ops.mesh.primitive_uv_sphere_add()
    sphere = bpy.context.active_object
    bpy.ops.codim.bake()
    old = helpers.stored_colours(sphere.data).copy()
    sphere.codim.live = True
    sun.rotation_euler = (2.0, 0.5, 1.0)  # the live modifier follows the lamp; the old bake does not
    shown = _shown(sphere)
    assert np.abs(shown - old).max() > 0.05
    sphere.codim.live = False
    assert np.abs(helpers.stored_colours(sphere.data) - shown).max() <= LEVEL


def test_live_off_of_an_object_not_drawn_leaves_no_white():
    """Disabled in viewports, the object is not evaluated: the all-white attribute is not kept."""
    helpers.sun(rotation=(0.7, 0.2, 0.4), energy=10.0)
    bpy.ops.mesh.primitive_uv_sphere_add()
    sphere = bpy.context.active_object
    sphere.codim.live = True
    sphere.hide_viewport = True
    bpy.context.view_layer.update()
    sphere.codim.live = False
    assert SHADING not in sphere.data.attributes
    assert "not drawn" in sphere.codim.note
