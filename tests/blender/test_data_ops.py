"""Blender's data operations on Codim's n-D objects: Join and Separate, Apply and Remove
of the View modifier, deleting its node group, Edit Mode, Live off after modifiers that change the
point count and on linked duplicates. Each either gives the right result (drawn where it was, the
n-D rotation kept, the group rebuilt, an edit that stays) or says clearly what happened; positions
are compared with Codim's projection (1e-5 relative), colours with a bake (1/255)."""

import bpy
import helpers
import numpy as np
import pytest

PRECISION = 1e-5
LEVEL = 1.0 / 255.0


def _world(obj, positions):
    matrix = np.array(obj.matrix_world, dtype=np.float64)
    return positions.astype(np.float64) @ matrix[:3, :3].T + matrix[:3, 3]


def _close(a, b, what):
    scale = np.maximum(np.abs(b), 1.0)
    worst = float((np.abs(a - b) / scale).max())
    assert worst <= PRECISION, f"{what}: {worst:.3g} (relative) away"


def _torus(location=(0.0, 0.0, 0.0), turn=None, **kw):
    bpy.ops.codim.add_torus(dimension=4, resolution_u=12, resolution_v=10, **kw)
    obj = bpy.context.active_object
    obj.location = location
    for index, angle in (turn or {}).items():
        obj.codim.rotation[index] = angle
    bpy.context.view_layer.update()
    return obj


def _projected(obj, mods):
    return mods.view_projection.project_object(obj, with_tangents=False)[0]


def _joined(into, part, drawn, what_into, what_part):
    """Join ``part`` into ``into`` and hold both to where they were drawn (world positions); the
    joined object's drawn world positions."""
    before_into, before_part = _world(into, drawn.positions(into)), _world(part, drawn.positions(part))
    helpers.select(into, part)
    assert bpy.ops.object.join() == {"FINISHED"}
    after = _world(into, drawn.positions(into))
    assert len(after) == len(before_into) + len(before_part)
    _close(after[: len(before_into)], before_into, what_into)
    _close(after[len(before_into) :], before_part, what_part)
    return after


# ------------------------------------------------------------------------------------------------
# Join and Separate


def test_join_draws_the_second_torus_where_it_was(mods, drawn):
    a = _torus(turn={2: 0.7})
    b = _torus(location=(3.0, 0.5, 0.0), turn={1: 0.4, 4: -0.3})
    before_a, before_b = _world(a, drawn.positions(a)), _world(b, drawn.positions(b))
    helpers.select(a, b)
    assert bpy.ops.object.join() == {"FINISHED"}
    bpy.context.view_layer.update()
    after = _world(a, drawn.positions(a))
    assert len(after) == len(before_a) + len(before_b)
    _close(after[: len(before_a)], before_a, "the first torus")
    _close(after[len(before_a) :], before_b, "the joined torus")
    _close(drawn.positions(a), _projected(a, mods), "the joined object against Codim's projection")
    note = a.codim.note
    assert "joined" in note and "'Clifford Torus.001'" in note, note
    a.codim.rotation[3] = 0.5  # a turn turns both parts through the joined object's view
    bpy.context.view_layer.update()
    _close(drawn.positions(a), _projected(a, mods), "after a turn")
    assert np.abs(drawn.positions(a)[len(before_a) :] - (after[len(before_a) :] - 0)).max() > 1e-3


def test_join_at_a_frame_of_keyed_views_and_locations_draws_where_it_was(mods, drawn):
    a = _torus(turn={2: 0.7})
    b = _torus(location=(3.0, 0.0, 0.0))
    for frame, angle, x in ((1, 0.0, 3.0), (11, 1.5, 5.0)):
        b.codim.rotation[2] = angle
        b.keyframe_insert("codim.rotation", index=2, frame=frame)
        b.location.x = x
        b.keyframe_insert("location", frame=frame)
    bpy.context.view_layer.update()  # b is last seen at frame 1's values
    bpy.context.scene.frame_set(6)
    before_a, before_b = _world(a, drawn.positions(a)), _world(b, drawn.positions(b))
    helpers.select(a, b)
    assert bpy.ops.object.join() == {"FINISHED"}
    after = _world(a, drawn.positions(a))
    _close(after[len(before_a) :], before_b, "the joined torus at frame 6")


def test_a_torus_with_fur_joined_into_another_is_drawn_where_it_was(drawn):
    """The fur keeps pointing at its surface, so Join only unlinks the torus it joins."""
    a = _torus(turn={2: 0.7})
    b = _torus(location=(3.0, 0.0, 0.0), turn={4: 0.5})
    bpy.ops.codim.add_fur(count=30, length=0.1)
    bpy.context.view_layer.update()
    _joined(a, b, drawn, "the first torus", "the torus with fur joined into it")
    assert b.name in bpy.data.objects and not bpy.data.objects[b.name].users_scene


def test_a_torus_of_3_space_joined_into_an_nd_torus_is_drawn_where_it_was(mods, drawn):
    a = _torus(turn={2: 0.7})
    bpy.ops.codim.add_torus(dimension=3, resolution_u=12, resolution_v=10)
    b = bpy.context.active_object
    b.location = (2.5, 0.0, 0.5)
    b.rotation_euler = (0.3, 0.0, 0.8)
    bpy.context.view_layer.update()
    _joined(a, b, drawn, "the n-D torus", "the torus of 3-space joined into it")
    _close(drawn.positions(a), _projected(a, mods), "against Codim's projection")


def test_a_torus_joined_into_a_plain_mesh_is_drawn_where_it_was(drawn):
    bpy.ops.mesh.primitive_cube_add(size=0.5, location=(-2.0, 0.0, 0.0))
    cube = bpy.context.active_object
    b = _torus(location=(1.0, 1.0, 0.0), turn={2: 0.7})
    _joined(cube, b, drawn, "the cube", "the torus joined into it")
    assert "no n-D view" in cube.codim.note, cube.codim.note


@pytest.mark.parametrize("part", [4, 3], ids=["4-D torus", "torus of 3-space"])
@pytest.mark.parametrize("into", ["a Codim torus of 3-space", "a plain mesh"])
def test_what_a_torus_was_joined_into_joined_into_another_torus_is_drawn_where_it_was(mods, drawn, into, part):
    """A torus of 4-space or 3-space joined into an object without an n-D view is drawn as its
    positions; joined on into a turned 4-D torus, its points are placed where they were drawn, not
    where the coordinates Join brought along put them (2.47 away before; 0.47 in the soak, seed
    12121; a torus of 3-space in a plain mesh, 0.92 in the soak, seed 35353)."""
    if into == "a plain mesh":
        bpy.ops.mesh.primitive_cube_add(size=0.5, location=(-2.0, 0.0, 0.0))
    else:
        bpy.ops.codim.add_torus(dimension=3, resolution_u=12, resolution_v=10)
    holder = bpy.context.active_object
    if part == 4:
        joined = _torus(location=(1.0, 1.0, 0.0), turn={2: 0.7})
    else:
        bpy.ops.codim.add_torus(dimension=3, resolution_u=12, resolution_v=10)
        joined = bpy.context.active_object
        joined.location = (1.0, 1.0, 0.0)  # Join moves its points into the holder's space, not its x, y, z
    _joined(holder, joined, drawn, into, "the torus joined into it")
    assert mods.ndstore.stored_dimension(holder.data) == (3 if holder.codim.kind != "NONE" else 0)
    last = _torus(location=(0.5, -1.0, 0.0), turn={1: 0.4, 4: -0.3})
    _joined(last, holder, drawn, "the turned torus", f"{into} holding a torus")


@pytest.mark.parametrize("into", ["a Codim torus of 3-space", "an n-D torus"])
def test_a_torus_also_in_another_scene_joined_into_another_is_drawn_where_it_was(drawn, into):
    """After New Scene > Linked Copy the torus is in two scenes: a Join in one removes it from that
    scene alone, and its points are placed where they were drawn (0.53 away before; the soak,
    seed 51515)."""
    if into == "an n-D torus":
        holder = _torus(turn={2: 0.7})
    else:
        bpy.ops.codim.add_torus(dimension=3, resolution_u=12, resolution_v=10)
        holder = bpy.context.active_object
    part = _torus(location=(1.0, 1.0, 0.0), turn={1: 0.4, 4: -0.3})
    scene = bpy.context.scene
    assert bpy.ops.scene.new(type="LINK_COPY") == {"FINISHED"}
    bpy.context.window.scene = scene
    bpy.context.view_layer.update()
    _joined(holder, part, drawn, into, "the torus also in the other scene")


def test_a_torus_whose_n_was_set_otherwise_joined_into_a_3_space_torus_is_drawn_where_it_was(drawn, tmp_path):
    """A 4-D torus set to n = 3 is drawn by its View as it was (in 4-space); joined into a Codim
    torus of 3-space, in a file opened so (the soak: an appended one), it stays where it was drawn
    (0.38 away before, at its data's positions)."""
    bpy.ops.codim.add_torus(dimension=3, resolution_u=12, resolution_v=10)
    plain = bpy.context.active_object.name
    b = _torus(location=(1.0, 1.0, 0.0), turn={2: 0.7})
    b.codim.ambient_dimension = 3
    names, path = (plain, b.name), str(tmp_path / "set.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    plain, b = (bpy.data.objects[name] for name in names)
    bpy.context.view_layer.update()
    assert b.modifiers.get("Codim View") is not None
    _joined(plain, b, drawn, "the torus of 3-space", "the torus joined into it")


def test_a_second_like_torus_joined_into_a_plain_mesh_is_drawn_where_it_was(drawn):
    """The mesh already holds a torus with the same first n-D point (turned otherwise): the one joined
    now is the last part."""
    bpy.ops.mesh.primitive_cube_add(size=0.5, location=(-2.0, 0.0, 0.0))
    cube = bpy.context.active_object
    for location, turn in (((1.0, 1.0, 0.0), {}), ((2.5, -1.0, 0.5), {2: 0.7, 4: -0.3})):
        b = _torus(location=location, turn=turn)
        _joined(cube, b, drawn, "what the mesh held", f"the torus joined from {location}")


def test_separate_keeps_both_parts_where_they_were(mods, drawn):
    a = _torus(location=(1.0, 0.0, 0.0), turn={2: 0.7, 5: 0.2})
    before = _world(a, drawn.positions(a))
    helpers.separate_half(a)
    parts = [o for o in bpy.context.scene.objects if o.type == "MESH"]
    assert len(parts) == 2
    shown = np.concatenate([_world(o, drawn.positions(o)) for o in parts])
    for obj in parts:
        _close(drawn.positions(obj), _projected(obj, mods), f"'{obj.name}' against Codim's projection")
        assert abs(obj.codim.rotation[2] - 0.7) < 1e-6
    # every point is drawn where one was (vertices on the cut are in both parts)
    nearest = np.abs(shown[:, None, :] - before[None, :, :]).max(axis=2).min(axis=1)
    assert nearest.max() <= PRECISION * max(1.0, np.abs(before).max()), nearest.max()


# ------------------------------------------------------------------------------------------------
# Apply and Remove of the View modifier, its group deleted


def _live_equals_bake(obj, mods, drawn):
    baked, _ = mods.bake.compute(obj, bpy.context.scene)
    worst = float(np.abs(drawn.colours(obj) - baked).max())
    assert worst <= LEVEL, f"live is {worst * 255:.1f}/255 from the bake"


@pytest.mark.parametrize("how", ["remove", "apply"])
def test_the_view_modifier_applied_or_removed_comes_back_with_its_rotation(mods, drawn, capfd, how):
    helpers.sun(rotation=(0.7, 0.2, 0.4), energy=10.0)
    bpy.context.scene.codim.live_new_objects = True
    torus = _torus(turn={2: 0.7})
    before = drawn.positions(torus)
    capfd.readouterr()
    if how == "remove":
        torus.modifiers.remove(torus.modifiers["Codim View"])
    else:
        helpers.select(torus)
        assert bpy.ops.object.modifier_apply(modifier="Codim View") == {"FINISHED"}
    bpy.context.view_layer.update()
    assert mods.codim_modifiers.view_modifier(torus) is not None and torus.modifiers[0].name == "Codim View"
    assert abs(torus.codim.rotation[2] - 0.7) < 1e-6, list(torus.codim.rotation)[:6]
    _close(drawn.positions(torus), before, "drawn after the modifier came back")
    note = torus.codim.note
    assert "Codim View modifier was " + ("removed" if how == "remove" else "applied") in note, note
    torus.codim.rotation[3] = 0.5  # the next turn keeps the earlier one
    bpy.context.view_layer.update()
    assert abs(torus.codim.rotation[2] - 0.7) < 1e-6
    _close(drawn.positions(torus), _projected(torus, mods), "after the next turn")
    angles, _, _ = mods.nd_objects.view_settings(torus)
    assert abs(angles[2] - 0.7) < 1e-6 and abs(angles[3] - 0.5) < 1e-6
    _live_equals_bake(torus, mods, drawn)
    printed = "".join(capfd.readouterr())
    assert "Invalid driver" not in printed, printed[-2000:]


@pytest.mark.parametrize("how", ["remove", "apply"])
@pytest.mark.parametrize("kind", ["torus", "curve"])
def test_the_view_modifier_of_a_full_copy_comes_back_with_its_rotation(mods, drawn, how, kind):
    """New Scene > Full Copy makes its objects without an update Codim sees: the copy's View
    modifier removed or applied first thing comes back all the same, with the copy's view."""
    if kind == "torus":
        original = _torus(turn={2: 0.7})
    else:
        assert bpy.ops.codim.add_torus_curve(dimension=4, samples=48) == {"FINISHED"}
        original = bpy.context.active_object
        original.codim.rotation[2] = 0.7
    original.codim.projection = "ORTHOGRAPHIC"
    original.codim.eye_distance = 2.0
    bpy.context.view_layer.update()
    before = _world(original, drawn.positions(original))
    assert bpy.ops.scene.new(type="FULL_COPY") == {"FINISHED"}
    copy = next(o for o in bpy.context.scene.objects if o.type == original.type)
    assert copy != original
    if how == "remove":
        copy.modifiers.remove(copy.modifiers["Codim View"])
    else:
        helpers.select(copy)
        assert bpy.ops.object.modifier_apply(modifier="Codim View") == {"FINISHED"}
    bpy.context.view_layer.update()
    assert mods.codim_modifiers.view_modifier(copy) is not None, f"'{copy.name}' lost its View modifier"
    assert abs(copy.codim.rotation[2] - 0.7) < 1e-6, list(copy.codim.rotation)[:6]
    assert copy.codim.projection == "ORTHOGRAPHIC" and abs(copy.codim.eye_distance - 2.0) < 1e-6
    _close(_world(copy, drawn.positions(copy)), before, "the copy drawn after its modifier came back")


def test_a_deleted_view_group_is_rebuilt_drawn_and_lit_as_before(mods, drawn, capfd):
    helpers.sun(rotation=(0.7, 0.2, 0.4), energy=10.0)
    bpy.context.scene.codim.live_new_objects = True
    torus = _torus(turn={2: 0.7})
    torus.codim.space = "AMBIENT"
    bpy.context.view_layer.update()
    before, colours = drawn.positions(torus), drawn.colours(torus)
    capfd.readouterr()
    bpy.data.node_groups.remove(mods.codim_modifiers.view_modifier(torus).node_group)
    bpy.context.view_layer.update()
    mod = mods.codim_modifiers.view_modifier(torus)
    assert mod is not None and mods.codim_modifiers.is_view_group(mod.node_group)
    assert abs(torus.codim.rotation[2] - 0.7) < 1e-6
    _close(drawn.positions(torus), before, "drawn after the group was rebuilt")
    assert np.abs(drawn.colours(torus) - colours).max() <= LEVEL
    torus.codim.rotation[0] = 0.3  # turning it still turns it
    bpy.context.view_layer.update()
    _close(drawn.positions(torus), _projected(torus, mods), "after a turn")
    assert np.abs(drawn.positions(torus) - before).max() > 1e-3
    _live_equals_bake(torus, mods, drawn)
    printed = "".join(capfd.readouterr())
    assert "Invalid driver" not in printed, printed[-2000:]


def test_the_view_group_of_a_furred_surface_joined_away_is_rebuilt_for_its_fur(mods, drawn):
    """A 4D torus with fur joined into another: Join takes it out of the scene but keeps it, as its
    fur's surface, and the fur is seen through its view. Its View group deleted then came back
    for no one: the fur's drivers read nothing, and every strand was drawn behind the eye (the
    soak, seed 24242)."""
    surface = _torus(turn={2: 0.7})
    helpers.select(surface)
    assert bpy.ops.codim.add_fur(count=30, length=0.1) == {"FINISHED"}
    fur = bpy.context.active_object
    other = _torus(location=(3.0, 0.0, 0.0))
    bpy.context.view_layer.update()
    before = drawn.positions(fur)
    helpers.select(other, surface)
    assert bpy.ops.object.join() == {"FINISHED"}
    bpy.context.view_layer.update()
    assert not surface.users_scene and fur.codim.surface == surface
    bpy.data.node_groups.remove(mods.codim_modifiers.view_modifier(surface).node_group)
    bpy.context.view_layer.update()
    assert mods.codim_modifiers.is_view_group(mods.codim_modifiers.view_modifier(surface).node_group)
    behind = drawn.attribute(fur, "codim_behind")
    assert behind is None or not behind.any(), "the fur is drawn behind the eye"
    _close(drawn.positions(fur), before, "the fur drawn after its surface's group was rebuilt")


# ------------------------------------------------------------------------------------------------
# Edit Mode


def _move_in_edit_mode(obj, moved, offset):
    """Enter Edit Mode, move the points ``moved`` (bool mask) by ``offset`` in the object's space as
    the Move tool does (on what is drawn), and leave it."""
    helpers.select(obj)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.context.view_layer.update()  # as the interface does after switching modes
    if obj.type == "MESH":
        import bmesh

        mesh = bmesh.from_edit_mesh(obj.data)
        mesh.verts.ensure_lookup_table()
        for index in np.flatnonzero(moved):
            mesh.verts[int(index)].co += __import__("mathutils").Vector(offset)
        bmesh.update_edit_mesh(obj.data)
    else:
        attribute = obj.data.attributes["position"]
        values = np.empty(len(attribute.data) * 3, np.float32)
        attribute.data.foreach_get("vector", values)
        values = values.reshape(-1, 3)
        values[moved] += offset
        attribute.data.foreach_set("vector", values.ravel())
        obj.data.update_tag()
    bpy.ops.object.mode_set(mode="OBJECT")
    bpy.context.view_layer.update()


@pytest.mark.parametrize("kind", ["surface", "curve"])
def test_points_moved_in_edit_mode_stay_moved(mods, drawn, kind):
    if kind == "surface":
        obj = _torus(turn={2: 0.7, 4: 0.3})
    else:
        bpy.ops.codim.add_torus_curve(dimension=4, samples=96)
        obj = bpy.context.active_object
        obj.codim.rotation[2] = 0.7
        bpy.context.view_layer.update()
    before = drawn.positions(obj).astype(np.float64)
    moved = np.zeros(len(before), dtype=bool)
    moved[np.random.default_rng(1).permutation(len(before))[:64]] = True
    offset = np.array([0.1, -0.05, 0.2])
    _move_in_edit_mode(obj, moved, offset)
    after = drawn.positions(obj).astype(np.float64)
    stayed = int(np.count_nonzero(np.abs(after[moved] - (before[moved] + offset)).max(axis=1) <= 1e-4))
    bad = np.abs(after[moved] - (before[moved] + offset)).max(axis=1)
    assert stayed == 64, f"{stayed} of 64 stayed moved {bad[bad > 1e-4]} {obj.codim.note}"
    _close(after[moved], before[moved] + offset, "the moved points")
    _close(after[~moved], before[~moved], "the points not moved")
    _close(after, _projected(obj, mods), "against Codim's projection")
    assert "moved in Edit Mode" in obj.codim.note, obj.codim.note
    obj.codim.rotation[3] = 0.4  # a turn turns the moved points with the object
    bpy.context.view_layer.update()
    _close(drawn.positions(obj), _projected(obj, mods), "after a turn")


@pytest.mark.parametrize("deformed", [False, True], ids=["as data", "deformed"])
@pytest.mark.parametrize("kind", ["surface", "curve"])
def test_points_of_a_3_space_codim_object_moved_in_edit_mode_are_lit_where_they_are(mods, drawn, kind, deformed):
    """A Codim object of 3-space draws its data's positions: points moved in Edit Mode (every third,
    the closed curve's first among them, which opens its seam) become its stored coordinates, and
    it is lit as any mesh or hair of that shape, live as baked, also given a deformer. (The bake
    lit the shape it was made with, 229/255 and 208/255 off; a curve's opened seam was wrapped.)"""
    helpers.lamp("SUN", rotation=(0.7, 0.3, 0.2))
    helpers.camera()
    if kind == "surface":
        bpy.ops.codim.add_torus(dimension=3, resolution_u=24, resolution_v=16)
    else:
        bpy.ops.codim.add_torus_curve(dimension=3, samples=100)  # its last point, 100, stays
    obj = bpy.context.active_object
    obj.codim.k_specular = 0.3
    obj.codim.live = True
    if kind == "curve":
        assert mods.objects.curve_cyclic(obj.data).all()  # closed by its repeated first point
    moved = np.zeros(mods.ndstore.point_count(obj.data), dtype=bool)
    moved[::3] = True
    _move_in_edit_mode(obj, moved, (0.1, 0.0, 0.05))
    positions = mods.ndstore.read_positions(obj.data)
    assert np.array_equal(mods.ndstore.read_nd(obj.data, 3)[0], positions), "the edit is its n-D points"
    if kind == "curve":
        assert not mods.objects.curve_cyclic(obj.data).any(), "its first point moved: open"
    plain = helpers.plain_object(obj, obj.data.copy())
    for deformed_one in [obj, plain] if deformed else []:
        helpers.nodes_modifier(deformed_one, helpers.offset)
    mods.live_stack.move_last(obj)
    reference = helpers.baked(mods, plain)
    assert np.abs(helpers.baked(mods, obj) - reference).max() <= LEVEL, "baked as any object of its shape"
    helpers.assert_close(helpers.live_colours(obj), reference)
    assert "edited" in obj.codim.note, obj.codim.note


def test_a_small_move_stays_moved_on_an_object_drawn_large_near_its_eye(mods, drawn):
    """A move is told from float32's rounding at each point by that point's size, not the largest
    drawn point's: a point drawn 20 times larger near the eye hid a move of 1e-3 elsewhere (the
    soak: 6e-4 off)."""
    obj = _torus()
    obj.codim.projection, obj.codim.eye_distance = "PERSPECTIVE", 1.0
    bpy.context.view_layer.update()
    first = np.zeros(len(obj.data.vertices), dtype=bool)
    first[1] = True
    _move_in_edit_mode(obj, first, (0.1, 0.0, 0.0))  # the data's positions then show this view
    before = drawn.positions(obj).astype(np.float64)
    assert np.abs(before).max() > 10.0 and not drawn.attribute(obj, "codim_behind").any()  # drawn large near the eye
    moved = np.zeros(len(before), dtype=bool)
    moved[::3] = True
    offset = np.array([1e-3, 1e-3, 0.0])
    _move_in_edit_mode(obj, moved, offset)
    after = drawn.positions(obj).astype(np.float64)
    expected = before + np.where(moved[:, None], offset, 0.0)
    worst = float((np.abs(after - expected) / np.maximum(np.abs(expected), 1.0)).max())
    assert worst <= 1e-4, f"points moved in Edit Mode drawn {worst:.3g} from where they were moved"
    assert obj.codim.note.startswith(f"{int(moved.sum())} points moved"), obj.codim.note  # and only those


@pytest.mark.parametrize("kind", ["surface", "curve"])
def test_points_moved_in_edit_mode_on_a_linked_duplicate_stay_moved_in_its_view(mods, drawn, kind):
    """Twins share their data, each seen through its own view: a move is placed in n-space through
    the view of the one edited (the active object), not the first twin the depsgraph reports (the
    soak, seed 505: 0.092 off)."""
    if kind == "surface":
        first = _torus(turn={2: 0.7})
    else:
        assert bpy.ops.codim.add_torus_curve(dimension=4, samples=48) == {"FINISHED"}
        first = bpy.context.active_object
    helpers.select(first)
    assert bpy.ops.object.duplicate_move_linked() == {"FINISHED"}
    twin = bpy.context.active_object
    assert twin != first and twin.data == first.data
    twin.codim.rotation[3] = 1.2  # its own view
    bpy.context.view_layer.update()
    before = drawn.positions(twin).astype(np.float64)
    moved = np.zeros(len(before), dtype=bool)
    moved[::3] = True
    offset = np.array([0.1, 0.0, 0.0])
    _move_in_edit_mode(twin, moved, offset)
    after = drawn.positions(twin).astype(np.float64)
    _close(after, before + np.where(moved[:, None], offset, 0.0), "the twin edited")
    _close(drawn.positions(first), _projected(first, mods), "the other twin against Codim's projection")


# ------------------------------------------------------------------------------------------------
# Live off keeps the look: modifiers that change the point count, linked duplicates


def _difference(note):
    """The difference a Live-off note reports, in levels of 255 (None when it reports none)."""
    import re

    found = re.search(r"([\d.]+)/255", note)
    return float(found.group(1)) if found else None


@pytest.mark.parametrize("dimension", [3, 4])
@pytest.mark.parametrize("before_live", [True, False])
def test_live_off_with_a_subdivision_keeps_what_live_showed(mods, drawn, dimension, before_live):
    helpers.sun(rotation=(0.7, 0.2, 0.4), energy=10.0)
    bpy.context.scene.codim.live_new_objects = True
    bpy.ops.codim.add_torus(dimension=dimension, resolution_u=24, resolution_v=16)
    torus = bpy.context.active_object
    assert torus.codim.live
    subdivision = torus.modifiers.new("Subdivision", "SUBSURF")
    subdivision.levels = 1
    if before_live:  # the live modifier last: it lights what the Subdivision draws
        mods.live_stack.move_last(torus)
    bpy.context.view_layer.update()
    shown = drawn.colours(torus)
    assert len(shown) > ndstore_points(torus) and np.ptp(shown[:, :3]) > 0.1
    torus.codim.live = False
    assert not mods.codim_modifiers.is_live(torus)
    now = drawn.colours(torus)
    assert now is not None and now.shape == shown.shape, "the colours are gone"
    worst = float(np.abs(now - shown).max())
    note = torus.codim.note
    if worst > LEVEL:
        reported = _difference(note)
        assert reported is not None and abs(reported - worst * 255) <= 0.05 + 1e-3 * worst * 255, (note, worst * 255)
    else:
        assert "cannot" not in note, note
    # the Subdivision keeps the data's points first, with their colours: there, what Live showed
    count = ndstore_points(torus)
    assert np.abs(now[:count] - shown[:count]).max() <= LEVEL
    assert np.isfinite(now).all() and now.min() >= 0.0 and now.max() <= 1.0


def ndstore_points(obj):
    return len(obj.data.attributes["position"].data)


def _twins(space):
    helpers.sun(rotation=(0.7, 0.2, 0.4), energy=10.0)
    bpy.context.scene.codim.live_new_objects = True
    a = _torus(turn={2: 0.7})
    a.codim.space = space
    helpers.select(a)
    twins = [a]
    for i in range(2):
        bpy.ops.object.duplicate_move_linked()
        twin = bpy.context.active_object
        twin.location.x += 3.0
        twin.rotation_euler.z = 1.1 * (i + 1)
        twin.codim.rotation[4] = 0.6 * (i + 1)
        twins.append(twin)
    bpy.context.view_layer.update()
    assert all(t.data == a.data and t.codim.live for t in twins)
    return twins


@pytest.mark.parametrize("space", ["AMBIENT", "PROJECTED"])
def test_live_off_on_linked_duplicates_never_shows_a_twin_another_ones_colours(mods, drawn, space):
    _, b, c = twins = _twins(space)
    scene = bpy.context.scene
    own = {t.name: drawn.colours(t) for t in twins}
    assert np.abs(own[b.name] - own[c.name]).max() > 0.05  # they are lit differently
    b.codim.live = False
    c.codim.live = False
    for twin in twins:  # every twin shows its own look: live, or its own colours kept in the data
        shows = drawn.colours(twin)
        assert np.abs(shows - own[twin.name]).max() <= LEVEL, f"'{twin.name}' shows colours that are not its own"
        if not mods.codim_modifiers.is_live(twin):
            baked, _ = mods.bake.compute(twin, scene)
            assert np.abs(shows - baked).max() <= LEVEL, f"'{twin.name}' against its own bake"
    assert "shares its mesh" in c.codim.note, c.codim.note


def test_points_moved_in_edit_mode_at_a_keyed_frame_stay_moved(mods, drawn):
    torus = _torus()
    torus.codim.rotation[2] = 0.0
    torus.keyframe_insert("codim.rotation", index=2, frame=1)
    torus.codim.rotation[2] = 1.2
    torus.keyframe_insert("codim.rotation", index=2, frame=11)
    bpy.context.view_layer.update()
    bpy.context.scene.frame_set(6)
    before = drawn.positions(torus).astype(np.float64)
    moved = np.zeros(len(before), dtype=bool)
    moved[:10] = True
    _move_in_edit_mode(torus, moved, np.array([0.0, 0.2, 0.0]))
    _close(drawn.positions(torus)[moved], before[moved] + [0.0, 0.2, 0.0], "the moved points at frame 6")
    _close(drawn.positions(torus)[~moved], before[~moved], "the others")


def test_a_turn_projects_nothing_in_python(mods, monkeypatch):
    """The handlers that keep joins and edits look at the data only when it changed, not on a turn."""
    torus = _torus()
    bpy.context.scene.codim.live_new_objects = True
    calls = []
    original = mods.view_projection.project_points
    for module in (mods.view_projection, mods.edit_moves):  # the modules that project points, each by its own name
        monkeypatch.setattr(module, "project_points", lambda *a, **k: calls.append(1) or original(*a, **k))
    for angle in (0.1, 0.2, 0.3):
        torus.codim.rotation[2] = angle
        bpy.context.view_layer.update()
    assert not calls


def test_a_deleted_view_group_is_rebuilt_for_a_torus_without_points(mods, tmp_path):
    """Every vertex separated or deleted, the file saved and opened again: the object still gets
    its View group back (the soak)."""
    torus = _torus(turn={2: 0.7})
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.mesh.delete(type="VERT")
    bpy.ops.object.mode_set(mode="OBJECT")
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "empty.blend"))
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "empty.blend"))
    torus = bpy.data.objects["Clifford Torus"]
    bpy.context.view_layer.update()
    bpy.data.node_groups.remove(mods.codim_modifiers.view_modifier(torus).node_group)
    bpy.context.view_layer.update()
    mod = mods.codim_modifiers.view_modifier(torus)
    assert mod is not None and mods.codim_modifiers.is_view_group(mod.node_group)
    assert abs(torus.codim.rotation[2] - 0.7) < 1e-6


def test_a_modifier_put_before_the_view_stays_there_after_reopening(mods, drawn, tmp_path):
    """A modifier the user adds goes after the View (which draws the n-D data: before it a deformer
    moves nothing) on the next update; a saved stack is never reordered on reopening, so a file
    draws the same with and without Codim (the soak)."""
    torus = _torus(turn={2: 0.7})
    deform = torus.modifiers.new("Deform", "SIMPLE_DEFORM")
    torus.modifiers.move(len(torus.modifiers) - 1, 0)
    bpy.context.view_layer.update()
    assert [m.name for m in torus.modifiers] == ["Codim View", deform.name, "Codim Shading"]
    torus.modifiers.move(1, 0)  # reordered by hand: left as it is
    bpy.context.view_layer.update()
    order = [m.name for m in torus.modifiers]
    assert order[0] == deform.name
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "order.blend"))
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "order.blend"))
    assert [m.name for m in bpy.data.objects["Clifford Torus"].modifiers] == order


def test_a_part_joined_into_an_object_of_zero_scale_is_left_as_it_is(mods):
    """The soak: joined into an object scaled to 0 whose Join transform cannot be read back from
    the removed object's data, the part cannot be placed (that space holds no drawn place): left
    as Blender joined it, never an exception in the handler."""
    a = _torus()
    a.scale = (1.0, 0.0, 1.0)
    b = _torus(location=(3.0, 0.0, 0.0), turn={2: 0.4})
    bpy.context.view_layer.update()
    seen = mods.joins._seen[b.session_uid]._replace(data="")
    points, _ = mods.ndstore.read_nd(b.data, 4)
    assert mods.joins._drawn_there(a, points, seen, slice(0, len(points))) == (None, None)


def test_points_moved_after_points_were_added_in_the_same_edit_mode_say_so(mods, drawn):
    """A move cannot be told from Blender's interpolation once points are added: a clear note."""
    import bmesh
    from mathutils import Vector

    torus = _torus(turn={2: 0.7})
    subdivided = _torus(location=(4.0, 0.0, 0.0), turn={2: 0.7})
    for obj, move in ((torus, True), (subdivided, False)):
        helpers.select(obj)
        bpy.ops.object.mode_set(mode="EDIT")
        bpy.context.view_layer.update()
        mesh = bmesh.from_edit_mesh(obj.data)
        bmesh.ops.subdivide_edges(mesh, edges=mesh.edges[:], cuts=1, use_grid_fill=True)
        if move:
            mesh.verts.ensure_lookup_table()
            for vertex in mesh.verts[:20]:
                vertex.co += Vector((0.0, 0.0, 0.3))
        bmesh.update_edit_mesh(obj.data)
        bpy.ops.object.mode_set(mode="OBJECT")
        bpy.context.view_layer.update()
    assert torus.codim.note == mods.edit_moves.COUNT_NOTE
    assert subdivided.codim.note != mods.edit_moves.COUNT_NOTE, "a subdivision alone is no move"
    _close(drawn.positions(torus), _projected(torus, mods), "against Codim's projection")
