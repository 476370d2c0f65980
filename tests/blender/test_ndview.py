"""The per-object n-D view: the Codim View modifier draws the stored n-D data through the view
(UI updates, keyframes, drivers made on Object.codim, moved onto its inputs), pushed-forward
tangents are the derivatives of the projection, points behind the 4D eye are flagged and drawn
finite while the bake refuses, fur follows its surface's view, and edited meshes fall back to
discrete frames, which the modifier draws with too."""

import importlib
import math

import bmesh
import bpy
import numpy as np
import pytest


@pytest.fixture(scope="module")
def projection(engine):
    return importlib.import_module(engine.__name__ + ".projection")


def drawn(obj, mods, name="position"):
    """What Blender draws (the evaluated object): its positions, or attribute ``name``."""
    bpy.context.view_layer.update()
    data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    return mods.ndstore.read_attribute(data, name, 3).astype(np.float64)


def torus(nu=48, nv=40, **kw):
    bpy.ops.codim.add_torus(dimension=4, resolution_u=nu, resolution_v=nv, **kw)
    return bpy.context.active_object


def expected_positions(obj, mods, projection, angles, mode="PERSPECTIVE", distance=4.0):
    points, _ = mods.ndstore.read_nd(obj.data, 4)
    rotated = projection.rotate(points, projection.rotation_matrix(4, angles))
    return projection.project(rotated, mode=mode, distance=distance).points


def test_pushed_forward_tangents_are_derivatives_of_the_projection(mods):
    nu, nv = 160, 120
    obj = torus(nu, nv, radius_1=1.2, radius_2=0.8)
    obj.codim.rotation[0] = 0.4  # xw
    obj.codim.rotation[2] = -0.7  # zw
    obj.codim.rotation[4] = 0.3  # xz
    positions, tangents = mods.view_projection.project_object(obj)
    assert tangents.shape == (nu * nv, 2, 3)
    grid = positions.reshape(nu, nv, 3)
    du = (np.roll(grid, -1, axis=0) - np.roll(grid, 1, axis=0)) / (2 * 2 * math.pi / nu)
    dv = (np.roll(grid, -1, axis=1) - np.roll(grid, 1, axis=1)) / (2 * 2 * math.pi / nv)
    t = tangents.reshape(nu, nv, 2, 3)
    scale = np.abs(t).max()
    assert np.abs(t[..., 0, :] - du).max() < 2e-3 * scale
    assert np.abs(t[..., 1, :] - dv).max() < 2e-3 * scale
    assert np.allclose(drawn(obj, mods), positions, atol=1e-5)


def test_changing_a_rotation_angle_reprojects_at_once(mods, projection):
    obj = torus()
    before = drawn(obj, mods)
    obj.codim.rotation[1] = 0.6  # yw: the View modifier's input
    after = drawn(obj, mods)
    assert np.abs(after - before).max() > 0.1
    angles = np.zeros(6)
    angles[1] = 0.6
    assert np.allclose(after, expected_positions(obj, mods, projection, angles), atol=1e-5)
    assert obj.codim.note == ""
    obj.codim.projection = "ORTHOGRAPHIC"
    assert np.allclose(drawn(obj, mods), expected_positions(obj, mods, projection, angles, "ORTHOGRAPHIC"), atol=1e-5)
    view = mods.view_nodes
    assert view.read(mods.codim_modifiers.view_modifier(obj), "yw") == pytest.approx(0.6) and view.read(
        mods.codim_modifiers.view_modifier(obj), "Orthographic"
    )


def test_a_keyframed_angle_reprojects_on_frame_change(mods, projection):
    obj = torus()
    scene = bpy.context.scene
    obj.codim.rotation[3] = 0.0
    obj.keyframe_insert("codim.rotation", index=0, frame=1)
    obj.codim.rotation[0] = 1.2
    obj.keyframe_insert("codim.rotation", index=0, frame=11)
    scene.frame_set(1)
    first = drawn(obj, mods)
    scene.frame_set(11)
    last = drawn(obj, mods)
    assert np.abs(last - first).max() > 0.1
    angles = np.zeros(6)
    assert np.allclose(first, expected_positions(obj, mods, projection, angles), atol=1e-5)
    angles[0] = 1.2
    assert np.allclose(last, expected_positions(obj, mods, projection, angles), atol=1e-5)
    scene.frame_set(6)
    angles[0] = obj.codim.rotation[0]
    assert 0.0 < angles[0] < 1.2
    assert np.allclose(drawn(obj, mods), expected_positions(obj, mods, projection, angles), atol=1e-5)
    paths = [f.data_path for f in mods.view_nodes.fcurve_lists(obj.animation_data)[0]]
    assert paths == [mods.view_nodes.path(obj, "xw")], "the keys were moved onto the View modifier's input"


def test_a_driven_angle_reprojects_on_frame_change(mods, projection):
    obj = torus(16, 12)
    fcurve = obj.driver_add("codim.rotation", 5)  # yz
    fcurve.driver.type = "SCRIPTED"
    fcurve.driver.expression = "frame / 10"
    scene = bpy.context.scene
    scene.frame_set(3)
    at3 = drawn(obj, mods)
    scene.frame_set(8)
    at8 = drawn(obj, mods)
    assert np.abs(at8 - at3).max() > 0.05
    angles = np.zeros(6)
    angles[5] = 0.8
    assert np.allclose(at8, expected_positions(obj, mods, projection, angles), atol=1e-4)


def test_points_behind_the_4d_eye_are_flagged_drawn_finite_and_refused_by_the_bake(mods):
    obj = torus(16, 12)
    before = mods.ndstore.read_positions(obj.data).copy()
    obj.codim.eye_distance = 0.5  # the torus reaches w = 1
    drawn_now = drawn(obj, mods)
    assert np.all(np.isfinite(drawn_now))
    count = mods.view_nodes.behind_count(obj)
    points, _ = mods.ndstore.read_nd(obj.data, 4)
    assert count == np.count_nonzero(points[:, 3] >= 0.5 * (1 - 1e-6)) > 0
    flagged = drawn_now[np.linalg.norm(drawn_now, axis=1) == 0]
    assert len(flagged) >= count, "points behind the eye are drawn at the origin"
    with pytest.raises(ValueError, match="behind the 4D eye .*increase Eye Distance"):
        mods.view_projection.project_object(obj)
    with pytest.raises(ValueError):
        mods.view_attach.reproject(obj)
    assert np.array_equal(mods.ndstore.read_positions(obj.data), before), "the data is left as it was"
    obj.codim.eye_distance = 6.0
    assert mods.view_nodes.behind_count(obj) == 0
    assert not np.allclose(drawn(obj, mods), before, atol=1e-3)


def test_three_dimensional_objects_are_not_projected(mods):
    bpy.ops.codim.add_torus(dimension=3, resolution_u=16, resolution_v=8)
    obj = bpy.context.active_object
    before = drawn(obj, mods)
    obj.codim.rotation[0] = 1.0
    obj.codim.eye_distance = 0.1
    assert np.array_equal(drawn(obj, mods), before)
    positions, tangents = mods.view_projection.project_object(obj)
    points, derivs = mods.ndstore.read_nd(obj.data, 3, 2)
    assert np.allclose(positions, points) and np.allclose(tangents, derivs)


def test_fur_follows_its_surface_view(mods, projection):
    surface = torus(16, 12)
    points, derivs = mods.ndstore.read_nd(surface.data, 4, 2)
    roots = points[::7]
    nd = np.repeat(roots, 2, axis=0)
    nd[1::2] *= 1.1
    fur = mods.objects.new_curves_object(
        "Fur", np.zeros((len(nd), 3)), [2] * len(roots), 0.01, nd_points=nd, kind="FUR"
    )
    fur.codim.surface = surface
    mods.view_attach.attach_view(fur)
    assert fur.codim.kind == "FUR" and fur.codim.ambient_dimension == 4
    surface.codim.rotation[2] = 0.5
    R = projection.rotation_matrix(4, [0, 0, 0.5, 0, 0, 0])
    want = projection.project(projection.rotate(nd, R)).points
    assert np.allclose(drawn(fur, mods), want, atol=1e-5)
    # keyframes on the surface move the fur too
    surface.keyframe_insert("codim.rotation", index=2, frame=1)
    surface.codim.rotation[2] = -0.5
    surface.keyframe_insert("codim.rotation", index=2, frame=5)
    bpy.context.scene.frame_set(5)
    R = projection.rotation_matrix(4, [0, 0, -0.5, 0, 0, 0])
    assert np.allclose(drawn(fur, mods), projection.project(projection.rotate(nd, R)).points, atol=1e-5)


def _drivers(owner):
    anim = owner.animation_data
    return list(anim.drivers) if anim is not None else []


def test_codims_drivers_pass_tiny_and_unit_values_through_exactly(mods, projection, tmp_path):
    """Blender 5 gives a new driver the keys (0, 0) and (1, 1), which return exactly 0 or 1 within
    1e-4 of them: the soak saw fur drawn unturned on a surface turned by 1e-4. Codim's drivers
    (fur's view, the n-D light, lamps in live shading) pass every value through, also those a file
    saved before this repair holds."""
    surface = torus(16, 12)
    surface.codim.live = True
    bpy.context.scene.collection.objects.link(bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", "POINT")))
    fur = mods.fur.make_fur(surface, count=30, length=0.3, segments=2, seed=5)
    mods.view_attach.attach_view(fur)
    bpy.context.view_layer.update()
    owners = [surface, fur, *bpy.data.node_groups]
    made = [f for owner in owners for f in _drivers(owner)]
    assert len(made) > 20 and any(_drivers(tree) for tree in bpy.data.node_groups)  # view, light, lamps
    for fcurve in made:
        assert len(fcurve.keyframe_points) == 0, fcurve.data_path
        for value in (0.0, 3e-5, 1e-4, 0.37, 1.00004, -2.5, 123.0):
            assert fcurve.evaluate(value) == pytest.approx(value, rel=1e-6, abs=1e-9), (fcurve.data_path, value)

    view = mods.view_nodes
    name = view.plane_names(4)[2]

    def turned(angle):
        surface.codim.rotation[2] = angle
        bpy.context.view_layer.update()
        return fur.path_resolve(view.path(fur, name))

    for angle in (0.3, 1e-4, -5e-5, 1.00003, 0.0):
        assert turned(angle) == np.float32(angle)
    points, _ = mods.ndstore.read_nd(fur.data, 4)

    # a file whose drivers still map through the default keys opens repaired
    for fcurve in made:
        for modifier in list(fcurve.modifiers):
            fcurve.modifiers.remove(modifier)
        fcurve.keyframe_points.insert(0.0, 0.0)
        fcurve.keyframe_points.insert(1.0, 1.0)
    assert turned(1e-4) == 0.0  # what such a file drew
    path, names = str(tmp_path / "default_keys.blend"), (surface.name, fur.name)
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    surface, fur = (bpy.data.objects[name] for name in names)
    reopened = [f for owner in (surface, fur, *bpy.data.node_groups) for f in _drivers(owner)]
    assert len(reopened) == len(made) and not any(len(f.keyframe_points) for f in reopened)
    assert turned(-5e-5) == np.float32(-5e-5)
    R = projection.rotation_matrix(4, [0, 0, -5e-5, 0, 0, 0])
    assert np.allclose(drawn(fur, mods), projection.project(projection.rotate(points, R)).points, atol=1e-6)


def test_a_driver_on_a_new_object_in_an_old_ones_memory_moves_onto_the_view(mods):
    """Objects made and freed in a row often take each other's memory (the CI saw it): the cache
    of animation data found without keys on ``codim.`` (here: the last torus, its driver moved)
    must not take a new object for an old one."""
    for attempt in range(30):
        bpy.ops.wm.read_homefile(use_empty=True)
        obj = torus(16, 12)
        bpy.context.view_layer.update()
        bpy.context.scene.frame_set(2)  # the handlers look through the new object
        fcurve = obj.driver_add("codim.rotation", 5)
        fcurve.driver.type = "SCRIPTED"
        fcurve.driver.expression = "frame / 10"
        bpy.context.scene.frame_set(3)
        bpy.context.scene.frame_set(8)  # (a look after the move: the cache knows these counts)
        assert not [f.data_path for f in _drivers(obj) if f.data_path.startswith("codim.")], attempt
        assert obj.codim.rotation[5] == pytest.approx(0.8)


def test_a_driver_swapped_for_one_on_the_view_moves_before_saving(mods, tmp_path):
    """A driver removed and one on ``codim.rotation`` added between two looks leave the counts the
    cache knows: saving looks through everything, so the file plays without Codim."""
    obj = torus(16, 12)
    obj.driver_add("location", 0)
    bpy.context.scene.frame_set(2)  # a look: no keys on codim. yet
    obj.driver_remove("location", 0)
    fcurve = obj.driver_add("codim.rotation", 5)
    fcurve.driver.type = "SCRIPTED"
    fcurve.driver.expression = "frame / 10"
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "swapped.blend"))
    assert not [f.data_path for f in _drivers(obj) if f.data_path.startswith("codim.")]
    assert mods.view_nodes.path(obj, "yz") in [f.data_path for f in _drivers(obj)]


def orthonormal(frame, tol=1e-6):
    gram = np.einsum("pin,pjn->pij", frame, frame)
    return np.abs(gram - np.eye(frame.shape[1])).max() < tol


def test_nd_frames_are_analytic_for_a_fresh_torus(mods):
    obj = torus(24, 20)
    points, frame, degenerate, analytic = mods.lighting_frames.nd_frames(obj)
    assert analytic and not degenerate.any() and frame.shape == (480, 2, 4)
    assert orthonormal(frame)
    _, derivs = mods.ndstore.read_nd(obj.data, 4, 2)
    residual = derivs - np.einsum("pkn,pjn,pjm->pkm", derivs, frame, frame)
    assert np.abs(residual).max() < 1e-9, "the frame spans the analytic derivatives"


def test_subdivided_torus_falls_back_to_discrete_frames(mods):
    obj = torus(24, 20)
    mesh = obj.data
    bm = bmesh.new()
    bm.from_mesh(mesh)
    bmesh.ops.subdivide_edges(bm, edges=bm.edges[:], cuts=1, use_grid_fill=True)
    bm.to_mesh(mesh)
    bm.free()
    mesh.update()
    assert mods.ndstore.edited(mesh)
    points, frame, degenerate, analytic = mods.lighting_frames.nd_frames(obj)
    assert not analytic
    assert obj.codim.note == mods.lighting_frames.EDITED_NOTE
    assert points.shape == (len(mesh.vertices), 4) and frame.shape == (len(mesh.vertices), 2, 4)
    assert np.all(np.isfinite(frame)) and orthonormal(frame, 1e-5)
    assert not degenerate.any()
    bpy.context.view_layer.update()  # the edit is seen: the View modifier draws the discrete frames
    live = drawn(obj, mods, "codim_tangent_0")
    _, pushed = mods.view_projection.project_object(obj, tangents=frame)
    assert np.abs(live - pushed[:, 0]).max() < 1e-5 * np.abs(pushed).max()
    # at the original vertices the discrete plane is close to the analytic tangent plane
    u, w = np.arctan2(points[:, 1], points[:, 0]), np.arctan2(points[:, 3], points[:, 2])
    tangent = np.stack(
        [np.stack([-np.sin(u), np.cos(u), 0 * u, 0 * u], 1), np.stack([0 * u, 0 * u, -np.sin(w), np.cos(w)], 1)], 1
    )
    residual = tangent - np.einsum("pkn,pjn,pjm->pkm", tangent, frame, frame)
    assert np.median(np.linalg.norm(residual, axis=2)) < 0.05
    # the edited mesh still re-projects from its interpolated n-D coordinates
    obj.codim.rotation[0] = 0.3
    positions, tangents = mods.view_projection.project_object(obj)
    assert tangents is None and np.allclose(drawn(obj, mods), positions, atol=1e-5)
    _, pushed = mods.view_projection.project_object(obj, tangents=frame)
    assert pushed.shape == (len(mesh.vertices), 2, 3) and np.all(np.isfinite(pushed))


def test_subdivision_modifier_applied_falls_back_too(mods):
    obj = torus(12, 10)
    modifier = obj.modifiers.new("Subdivision", "SUBSURF")
    modifier.levels = 1
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.modifier_apply(modifier=modifier.name)
    assert len(obj.data.vertices) > 120
    _, frame, _, analytic = mods.lighting_frames.nd_frames(obj)
    assert not analytic and np.all(np.isfinite(frame)) and orthonormal(frame, 1e-5)
    assert "discrete frames" in obj.codim.note


def test_nd_frames_of_curves(mods):
    bpy.ops.codim.add_torus_curve(dimension=4, winding_a=3, winding_b=2)
    obj = bpy.context.active_object
    points, frame, degenerate, analytic = mods.lighting_frames.nd_frames(obj)
    assert analytic and frame.shape == (len(points), 1, 4) and orthonormal(frame)
    # the discrete tangents of the (closed) polyline agree with the analytic ones
    tangents, _ = mods.lighting_frames._discrete(obj, points, 1)
    assert np.abs(np.abs(np.einsum("pn,pn->p", tangents[:, 0], frame[:, 0])) - 1).max() < 1e-3


def test_no_python_runs_to_turn_a_view_on_a_frame_change(mods, codim):
    """Codim's frame handlers never re-project: the View modifier draws every frame itself."""
    names = [getattr(h, "__module__", "") for h in bpy.app.handlers.frame_change_post]
    assert not any(name.startswith(mods.view_handlers.__package__) for name in names)
