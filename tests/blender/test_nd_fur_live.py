"""n-D fur under the "Codim View" modifier (its fur group, ``view_nodes.FUR``): fur grown on a 4D
Clifford torus whose n-D rotation is keyframed in several planes, played forward and back to
frame 1, perspective and orthographic. At every frame the live colours equal the bake
(``bake.compute``) within 1/255, in 3-space (Self-Shadowing and a coat, so the root normals the
group pushes forward count) and in n-space; the drawn positions equal Codim's projection; the
stored tangents and root normals equal the bake's; nothing is NaN."""

import bpy
import helpers
import numpy as np
import pytest

LEVEL = 1.0 / 255.0
FRAMES = (1, 9, 20, 5, 1)
KEYS = {1: (0.0, 0.0, 0.0), 20: (0.9, -0.6, 0.5)}
"""Frame -> angles in the planes xw, yz and zw (``projection.plane_names(4)`` indices 2, 3, 5)."""
PLANES = (2, 3, 5)


def _scene():
    """A sun and a perspective camera, aimed at the origin."""
    helpers.aim(helpers.lamp("SUN", location=(3.0, -2.0, 4.0), energy=2.0))
    helpers.camera((4.0, -6.0, 3.0))


def _attribute(data, name, width):
    attribute = data.attributes[name]
    key = {"FLOAT_COLOR": "color", "FLOAT_VECTOR": "vector"}[attribute.data_type]
    values = np.empty(len(attribute.data) * width, dtype=np.float32)
    attribute.data.foreach_get(key, values)
    return values.reshape(-1, width), attribute.domain


def _coat(mods, projection="PERSPECTIVE"):
    """A Clifford torus with keyframed n-D rotation and live fur on it (3-space, conditioned, a coat)."""
    _scene()
    assert bpy.ops.codim.add_torus(dimension=4, resolution_u=32, resolution_v=24) == {"FINISHED"}
    torus = bpy.context.active_object
    torus.codim.projection = projection
    fur = mods.fur.make_fur(torus, count=240, length=0.3, segments=3, seed=5, direction_random=0.4)
    s = fur.codim
    s.color, s.specular_color = (0.8, 0.55, 0.3), (1.0, 1.0, 1.0)
    s.k_ambient, s.k_diffuse, s.k_specular, s.shininess = 0.1, 0.8, 0.3, 12.0
    s.condition, s.density, s.space = True, 2.0, "PROJECTED"
    for frame, angles in KEYS.items():
        for index, angle in zip(PLANES, angles):
            torus.codim.rotation[index] = angle
            torus.keyframe_insert("codim.rotation", index=index, frame=frame)
    fur.codim.live = True
    assert fur.codim.live and mods.view_nodes.draws_fibre_tangents(fur), fur.codim.note
    return torus, fur


def _check_frame(mods, scene, fur, frame, space):
    scene.frame_set(frame)
    data = helpers.evaluated(fur).data
    positions = np.empty(len(data.points) * 3, dtype=np.float32)
    data.position_data.foreach_get("vector", positions)
    positions = positions.reshape(-1, 3)
    expected, _ = mods.view_projection.project_object(fur, with_tangents=False)
    assert np.isfinite(positions).all()
    scale = np.abs(expected).max()
    assert np.abs(positions - expected).max() <= 1e-5 * scale, f"frame {frame}: positions"
    live, domain = _attribute(data, mods.ndstore.SHADING, 4)
    assert domain == "POINT" and np.isfinite(live).all()
    baked, _ = mods.bake.compute(fur, scene)
    error = np.abs(live - baked).max()
    assert error <= LEVEL, f"frame {frame}, {space}: live differs from the bake by {error * 255:.2f}/255"
    assert np.ptp(baked[:, :3]) > 0.1  # lit and shaded, not a flat colour
    return positions, data, baked


@pytest.mark.parametrize("projection", ["PERSPECTIVE", "ORTHOGRAPHIC"])
def test_live_fur_equals_the_bake_in_3_space_as_the_view_turns(mods, engine, projection):
    scene = bpy.context.scene
    torus, fur = _coat(mods, projection)
    assert mods.codim_modifiers.view_modifier(fur).node_group.name.startswith("Codim View 4D fur")
    names = [*engine.projection.plane_names(4), mods.view_nodes.ORTHOGRAPHIC, mods.view_nodes.EYE]
    seen = []
    for frame in FRAMES:
        positions, data, baked = _check_frame(mods, scene, fur, frame, "3-space")
        # the surface's view, driven onto the fur's inputs
        driven = [
            mods.view_nodes.read(mods.codim_modifiers.view_modifier(o), name) for o in (fur, torus) for name in names
        ]
        assert np.allclose(driven[: len(names)], driven[len(names) :]), f"frame {frame}: fur's view inputs"
        counts = mods.objects.curve_counts(fur.data)
        tangents, _ = _attribute(data, mods.ndstore.TANGENT.format(0), 3)
        expected, _ = engine.frames.polyline_tangents(positions, counts, False)
        assert np.abs(tangents - expected[:, 0]).max() < 1e-4, f"frame {frame}: tangents"
        normals, domain = _attribute(data, mods.ndstore.ROOT_NORMAL, 3)
        expected = mods.view_projection.fur_root_normals(
            fur, mods.view_projection.project_object(fur, with_tangents=False)[0]
        )
        assert domain == "POINT" and np.abs(normals - expected).max() < 1e-4, f"frame {frame}: root normals"
        seen.append((frame, baked))
    # conditioning and the coat are at work: some strands are shadowed, roots darker than tips
    baked = seen[0][1].reshape(-1, 4, 4)
    ambient = 0.1 * np.array([0.8, 0.55, 0.3])
    assert (np.abs(baked[:, :, :3] - ambient).max(axis=(1, 2)) < 1e-5).sum() > 10
    assert (baked[:, 0, :3].sum(axis=1) < baked[:, -1, :3].sum(axis=1) - 0.02).sum() > 10
    # the view turned between frames, and frame 1 is frame 1 again
    assert np.abs(seen[0][1] - seen[2][1]).max() > 0.1
    assert np.abs(seen[0][1] - seen[-1][1]).max() <= LEVEL


@pytest.mark.parametrize("projection", ["PERSPECTIVE", "ORTHOGRAPHIC"])
def test_live_fur_equals_the_bake_in_n_space_as_the_view_turns(mods, projection):
    scene = bpy.context.scene
    _, fur = _coat(mods, projection)
    fur.codim.space = "AMBIENT"
    assert fur.codim.live, fur.codim.note
    assert mods.view_nodes.read(mods.codim_modifiers.view_modifier(fur), mods.view_nodes.LIT)
    colours = [_check_frame(mods, scene, fur, frame, "n-space")[2] for frame in FRAMES]
    assert np.abs(colours[0] - colours[2]).max() > 0.05  # the n-D view turns the fibres' n-D tangents


def test_bake_reads_the_root_normals_of_the_current_view(mods):
    """The bake of n-D fur drawn by the View modifier conditions by the root normals of the view
    now, not the ones stored in the data when it was grown (gather._read_fur)."""
    scene = bpy.context.scene
    torus, fur = _coat(mods)
    stored = mods.ndstore.read_attribute(fur.data, mods.ndstore.ROOT_NORMAL, 3)
    scene.frame_set(20)
    now = mods.view_projection.fur_root_normals(fur, mods.view_projection.drawn_positions(fur))
    assert np.median(np.abs(np.einsum("ij,ij->i", stored, now))) < 0.99  # the view moved them
    baked, _ = mods.bake.compute(fur, scene)
    live = _attribute(helpers.evaluated(fur).data, mods.ndstore.SHADING, 4)[0]
    assert np.abs(live - baked).max() <= LEVEL


def test_bent_fur_takes_the_bakes_chord_length_tangents(mods, engine):
    """Strands bent in n-space, their points unevenly spaced: the group's tangents are the bake's
    chord-length central differences (not the chord bisectors), and live equals the bake."""
    scene = bpy.context.scene
    torus, fur = _coat(mods)
    points, _ = mods.ndstore.read_nd(fur.data, 4)
    strands = points.reshape(-1, 4, 4)
    s = np.array([0.0, 0.15, 0.55, 1.0])[None, :, None]  # uneven steps along each strand
    grow = strands[:, -1:] - strands[:, :1]
    bend = np.roll(grow, 1, axis=2) * 0.8  # a direction across the strand
    mods.ndstore.write_nd_points(fur.data, (strands[:, :1] + s * grow + s**2 * bend).reshape(-1, 4))
    fur.data.update_tag()
    for frame in (1, 20, 1):
        positions, data, _ = _check_frame(mods, scene, fur, frame, "3-space, bent")
        tangents, _ = _attribute(data, mods.ndstore.TANGENT.format(0), 3)
        expected, _ = engine.frames.polyline_tangents(positions, mods.objects.curve_counts(fur.data), False)
        assert np.abs(tangents - expected[:, 0]).max() < 1e-4
    inner = expected.reshape(-1, 4, 3)[:, 1]
    chords = np.diff(positions.reshape(-1, 4, 3), axis=1)
    plain = chords[:, 0] / np.linalg.norm(chords[:, 0], axis=1, keepdims=True)
    plain += chords[:, 1] / np.linalg.norm(chords[:, 1], axis=1, keepdims=True)
    plain /= np.linalg.norm(plain, axis=1, keepdims=True)
    assert np.abs(inner - plain).max() > 0.05  # the weighting matters on these strands


def test_closed_curve_without_derivatives_is_drawn_and_lit_as_the_bake(mods):
    """Curves that keep n-D points but no derivatives (and no root normals) get the fur group too:
    closed strands (the first point repeated at the end) take their tangents across the seam, the
    3-space tangents are the n-D polyline tangents pushed forward, as the bake lights them, and live
    equals the bake in 3-space and in n-space."""
    scene = bpy.context.scene
    _scene()
    t = np.linspace(0.0, 2.0 * np.pi, 40, endpoint=False) ** 1.1  # uneven spacing
    t = t * (2.0 * np.pi / t[-1]) * 39 / 40
    nd = np.stack([np.cos(t), np.sin(t), 0.6 * np.cos(3 * t), 0.6 * np.sin(2 * t)], axis=1)
    shown, _ = mods.view_projection.project_points(nd, None, np.zeros(6), "PERSPECTIVE", 4.0)
    obj = mods.objects.new_curves_object("Loop", shown, [len(t)], 0.01, nd_points=nd, cyclic=True)
    assert mods.ndstore.DERIVATIVE.format(0, 0) not in obj.data.attributes
    mods.view_attach.mark_projected(obj)
    assert mods.codim_modifiers.view_modifier(obj).node_group.name.startswith("Codim View 4D curve without derivatives")
    obj.codim.k_specular, obj.codim.space = 0.3, "PROJECTED"
    obj.codim.live = True
    assert obj.codim.live, obj.codim.note
    for frame, angle in ((1, 0.0), (10, 0.8)):
        obj.codim.rotation[3] = angle
        obj.keyframe_insert("codim.rotation", index=3, frame=frame)
    for frame in (1, 10, 4, 1):
        scene.frame_set(frame)
        data = helpers.evaluated(obj).data
        positions = np.empty(len(data.points) * 3, dtype=np.float32)
        data.position_data.foreach_get("vector", positions)
        expected, _ = mods.view_projection.project_object(obj, with_tangents=False)
        assert np.abs(positions.reshape(-1, 3) - expected).max() <= 1e-5 * np.abs(expected).max()
        tangents, _ = _attribute(data, mods.ndstore.TANGENT.format(0), 3)
        _, expected = mods.view_projection.projected_frames(obj)
        expected = expected[:, 0] / np.linalg.norm(expected[:, 0], axis=1, keepdims=True)
        tangents = tangents / np.linalg.norm(tangents, axis=1, keepdims=True)
        assert np.abs(tangents - expected).max() < 1e-4, f"frame {frame}: tangents"
        assert np.allclose(tangents[0], tangents[-1], atol=1e-5)  # the seam: one point twice
        _check_frame(mods, scene, obj, frame, "closed curve")
    obj.codim.space = "AMBIENT"
    for frame in (10, 1):
        _check_frame(mods, scene, obj, frame, "closed curve, n-space")


def _curve_types(curves):
    """Each strand's type: 0 Catmull-Rom (Blender's default, no ``curve_type`` attribute), 1 poly."""
    types = np.zeros(len(curves.curves), dtype=np.int8)
    if "curve_type" in curves.attributes:
        curves.attributes["curve_type"].data.foreach_get("value", types)
    return types


def test_fur_is_drawn_as_polylines_in_the_viewport_and_keeps_its_type(mods):
    """n-D fur, straight strands, is drawn as the polylines it is lit as in the viewport (Blender's
    default Catmull-Rom strands are evaluated at 12 points a segment per turn), its data keeps
    its curve type (renders use it); curves without derivatives are drawn as their own type."""
    _, fur = _coat(mods)
    assert (_curve_types(fur.data) == 0).all()  # Catmull-Rom, as made
    assert (_curve_types(helpers.evaluated(fur).data) == 1).all()  # poly, as drawn in the viewport
    t = np.linspace(0.0, 2.0 * np.pi, 12)
    nd = np.stack([np.cos(t), np.sin(t), np.cos(2 * t), np.sin(2 * t)], axis=1)
    shown, _ = mods.view_projection.project_points(nd, None, np.zeros(6), "PERSPECTIVE", 4.0)
    curve = mods.objects.new_curves_object("Open", shown, [len(t)], 0.01, nd_points=nd)
    mods.view_attach.mark_projected(curve)
    assert mods.codim_modifiers.view_modifier(curve) is not None and (_curve_types(curve.data) == 0).all()
    assert (_curve_types(helpers.evaluated(curve).data) == 0).all()


def test_fur_stays_on_a_surface_whose_n_is_set_unlike_its_data(mods):
    """Its surface's Ambient Dimension set to 2 (refused by the bake, Live off), n-D fur is still
    drawn where Codim projects it, through the view its surface is drawn with (the soak: 0.66 off,
    the surface's angles read as none)."""
    torus, fur = _coat(mods)
    bpy.context.scene.frame_set(4)
    torus.codim.ambient_dimension = 2
    data = helpers.evaluated(fur).data
    positions = np.empty(len(data.points) * 3, dtype=np.float32)
    data.position_data.foreach_get("vector", positions)
    expected, _ = mods.view_projection.project_object(fur, with_tangents=False)
    assert np.abs(positions.reshape(-1, 3) - expected).max() <= 1e-5 * np.abs(expected).max()
    assert any(torus.codim.rotation)
