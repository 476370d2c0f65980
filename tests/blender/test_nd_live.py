"""The n-D view of surfaces and curves: the "Codim View" modifier draws Codim's
projection of the n-D data (within 1e-5 relative) and, lit in n-space and Live, the numpy bake's
colours (within 1/255), for the Clifford torus and the curve wound on it turned in several planes,
perspective and orthographic, compensated (AUTO and CUSTOM), with specular; lit in 3-space after
a turn; a formula surface in 5-space; Illustration 1's eight objects. A file with a keyframed
n-D rotation and n-D light plays and renders the same in a Blender without Codim; an n-D turn
undoes and redoes; points at or behind the eye are flagged, never NaN; a file saved by the
previous version (tests/blender/data/nd_view_b75550d.blend, made by data/make_nd_view_b75550d.py)
opens upgraded."""

import importlib
import math
import pathlib
import types

import bpy
import helpers
import numpy as np
import pytest

LEVEL = 1.0 / 255.0
RELATIVE = 1e-5
DATA = pathlib.Path(__file__).resolve().parent / "data"


# ------------------------------------------------------------------------------------------------
# helpers


def _torus(**kw):
    kw.setdefault("resolution_u", 48)
    kw.setdefault("resolution_v", 40)
    assert bpy.ops.codim.add_torus(dimension=4, **kw) == {"FINISHED"}
    return bpy.context.active_object


def _curve(**kw):
    assert bpy.ops.codim.add_torus_curve(dimension=4, winding_a=5, winding_b=2, **kw) == {"FINISHED"}
    return bpy.context.active_object


def _live_in_n_space(obj, **settings):
    settings.setdefault("space", "AMBIENT")
    for key, value in settings.items():
        setattr(obj.codim, key, value)
    obj.codim.live = True
    assert obj.codim.live, obj.codim.note
    return obj


def _turn(obj, angles):
    for index, angle in angles.items():
        obj.codim.rotation[index] = angle


def _sun_and_camera():
    helpers.sun(rotation=(0.6, 0.2, 0.4), energy=10.0)
    helpers.camera((0.0, -9.0, 2.0), (math.radians(80), 0.0, 0.0))


def assert_positions(drawn, mods, obj):
    """What Blender draws of ``obj`` is Codim's projection of its n-D data (1e-5 relative)."""
    live = drawn.positions(obj).astype(np.float64)
    reference, _ = mods.view_projection.project_object(obj, with_tangents=False)
    assert live.shape == reference.shape
    assert np.isfinite(live).all()
    error = np.abs(live - reference).max() / np.abs(reference).max()
    assert error <= RELATIVE, f"drawn positions differ from Codim's projection by {error:.3g} relative"
    return live


def assert_colours(drawn, mods, obj, spread=0.05):
    """Live colours of ``obj`` equal the numpy bake's within 1/255, and are shaded (not flat)."""
    live = drawn.colours(obj)
    assert live is not None, f"'{obj.name}' draws no codim_shading"
    bpy.context.view_layer.update()
    reference, _ = mods.bake.compute(obj, bpy.context.scene)
    assert live.shape == reference.shape and np.isfinite(live).all()
    error = np.abs(live - reference).max()
    assert error <= LEVEL, f"'{obj.name}': live differs from the bake by {error:.4g} (> 1/255)"
    assert np.ptp(reference[:, :3]) > spread
    return live


# ------------------------------------------------------------------------------------------------
# 1. live equals the bake, drawn equals Codim's projection

TURNS = {
    "none": {},
    "xw": {0: 0.7},
    "xw yw zw": {0: 0.4, 1: -0.9, 2: 1.3},
    "all planes": {0: 0.3, 1: 0.5, 2: -0.6, 3: 0.8, 4: -1.1, 5: 0.2},
}


@pytest.mark.parametrize("kind", ["surface", "curve"])
@pytest.mark.parametrize("turn", list(TURNS))
@pytest.mark.parametrize("mode", ["PERSPECTIVE", "ORTHOGRAPHIC"])
def test_lit_in_4_space_live_equals_the_bake(mods, drawn, kind, turn, mode):
    scene = bpy.context.scene
    scene.codim.light_direction[:4] = (0.5, -0.3, 0.4, 0.7)
    obj = _torus() if kind == "surface" else _curve()
    _live_in_n_space(obj, compensation="AUTO", k_specular=0.4, shininess=12.0, k_ambient=0.05, k_diffuse=0.8)
    obj.codim.projection = mode
    obj.codim.eye_distance = 3.5
    _turn(obj, TURNS[turn])
    assert_positions(drawn, mods, obj)
    assert_colours(drawn, mods, obj)


@pytest.mark.parametrize("kind", ["surface", "curve"])
def test_custom_compensation_and_moved_light_follow(mods, drawn, kind):
    scene = bpy.context.scene
    obj = _torus() if kind == "surface" else _curve()
    _live_in_n_space(obj, compensation="CUSTOM", exponent=3.3, k_specular=0.3, shininess=7.5)
    _turn(obj, {1: 0.6, 4: -0.4})
    first = assert_colours(drawn, mods, obj)
    scene.codim.light_direction[:4] = (-0.2, 0.5, 0.1, -0.8)
    scene.codim.light_intensity = 1.4
    second = assert_colours(drawn, mods, obj)
    assert np.abs(second - first).max() > 0.05  # the n-D light moved the live colours
    obj.codim.exponent = 1.2
    third = assert_colours(drawn, mods, obj)
    assert np.abs(third - second).max() > 0.02
    assert_positions(drawn, mods, obj)


@pytest.mark.parametrize("kind", ["surface", "curve"])
def test_lit_in_3_space_after_a_turn(mods, drawn, kind):
    _sun_and_camera()
    obj = _torus() if kind == "surface" else _curve()
    _live_in_n_space(obj, space="PROJECTED", k_specular=0.3)
    before = drawn.colours(obj)
    _turn(obj, {0: 0.9, 2: -0.5})
    assert_positions(drawn, mods, obj)
    after = assert_colours(drawn, mods, obj)
    assert np.abs(after - before).max() > 0.05  # the turn re-lit it in 3-space


def test_a_formula_surface_in_5_space(mods, drawn):
    scene = bpy.context.scene
    scene.codim.light_direction[:5] = (0.4, 0.3, -0.5, 0.6, 0.35)
    formulas = dict(
        x1="cos(u)", x2="sin(u)", x3="0.8*cos(v)", x4="0.8*sin(v)", x5="0.3*sin(u + 2*v)", x6="0", x7="0", x8="0"
    )
    result = bpy.ops.codim.add_parametric(
        dimension=5, manifold_dimension=2, resolution_u=40, resolution_v=32, **formulas
    )
    assert result == {"FINISHED"}
    obj = bpy.context.active_object
    assert (obj.codim.ambient_dimension, obj.codim.manifold_dimension) == (5, 2)
    assert mods.codim_modifiers.view_modifier(obj) is not None
    _live_in_n_space(obj, compensation="AUTO", k_specular=0.3, shininess=10.0)
    _turn(obj, {0: 0.4, 3: -0.7, 9: 0.5})  # x-v, x1-x4... and the last plane of 5-space
    assert_positions(drawn, mods, obj)
    assert_colours(drawn, mods, obj)
    obj.codim.projection = "ORTHOGRAPHIC"
    assert_positions(drawn, mods, obj)
    assert_colours(drawn, mods, obj)


def test_degenerate_points_are_lit_with_the_bakes_frames(mods, drawn, engine):
    """x_i = cos(u + i v) / (1 + 0.3 i): at u = v = 0 both derivatives vanish (a degenerate point,
    as at a pole); the bake lights it with its discrete frame, and so does the View modifier."""
    formulas = {f"x{i + 1}": f"cos(u + {i}*v)/{1 + 0.3 * i:g}" for i in range(8)}
    assert bpy.ops.codim.add_parametric(dimension=6, manifold_dimension=2, resolution_u=24, resolution_v=24,
                                        **formulas) == {"FINISHED"}  # fmt: skip
    obj = bpy.context.active_object
    sampled = engine.geometry.parametric(
        [formulas[f"x{i + 1}"] for i in range(6)], k=2, ranges=[(0.0, 2.0 * math.pi)] * 2, resolution=[24, 24],
        closed=[True, True],
    )  # fmt: skip
    assert engine.frames.tangent_frame(sampled.derivatives)[1].any(), "the surface has degenerate points"
    _live_in_n_space(obj, compensation="AUTO", k_specular=0.3)
    _turn(obj, {0: 0.3, 7: -0.4})
    assert_positions(drawn, mods, obj)
    assert_colours(drawn, mods, obj)


def test_keys_on_the_scenes_nd_light_move_onto_its_custom_property(mods):
    scene = bpy.context.scene
    scene.codim.light_direction[3] = 0.5
    scene.keyframe_insert("codim.light_direction", index=3, frame=1)
    scene.codim.light_direction[3] = -0.5
    scene.keyframe_insert("codim.light_direction", index=3, frame=9)
    scene.frame_set(5)  # the keys move before the frame is evaluated
    paths = [(f.data_path, f.array_index) for fcurves in mods.view_nodes.fcurve_lists(scene.animation_data)
             for f in fcurves]  # fmt: skip
    assert paths == [(f'["{mods.ndstore.LIGHT}"]', 3)]
    assert scene[mods.ndstore.LIGHT][3] == pytest.approx(0.0, abs=1e-6)
    scene.frame_set(9)
    assert scene.codim.light_direction[3] == pytest.approx(-0.5)


@pytest.fixture(scope="module")
def illustration_1(codim):
    module = importlib.import_module("illustration_1")
    assert pathlib.Path(module.__file__).parent.name == "sample_scenes"
    return module


ILLUSTRATION_1 = [(k, n, row) for row in ("plain", "compensated") for k, n in ((1, 3), (1, 4), (2, 3), (2, 4))]


@pytest.mark.parametrize("k, n, row", ILLUSTRATION_1)
def test_illustration_1_objects_live(mods, drawn, illustration_1, k, n, row):
    created = illustration_1.build(labels=False)
    objects = [created[illustration_1.name(*key)] for key in ILLUSTRATION_1]
    assert len(objects) == 8 and all(o.codim.space == "AMBIENT" for o in objects)
    obj = created[illustration_1.name(k, n, row)]
    obj.codim.live = True
    assert obj.codim.live, obj.codim.note
    assert mods.codim_modifiers.view_modifier(obj) is not None  # n = 3: it lights the object as drawn
    if n == 4:
        assert_positions(drawn, mods, obj)
    assert_colours(drawn, mods, obj)


# ------------------------------------------------------------------------------------------------
# 2. self-contained animation: a file plays and renders the same without Codim


def _keyed_light(scene, frames):
    """Keyframe the scene's n-D light (``codim_light``, a plain custom property) at ``frames``."""
    for frame, light in frames.items():
        scene.codim.light_direction[:4] = light
        scene.keyframe_insert(data_path='["codim_light"]', frame=frame)


def test_an_animated_4d_rotation_and_light_play_the_same_without_codim(mods, drawn, played_without_codim, tmp_path):
    scene = bpy.context.scene
    torus = _live_in_n_space(_torus(), compensation="AUTO", k_specular=0.3, shininess=9.0)
    curve = _live_in_n_space(_curve(), compensation="CUSTOM", exponent=5.0, k_specular=0.2)
    torus.name, curve.name = "Torus", "Curve"
    # the torus keyed as scripts key it (sample_scenes/animated_torus.py) ...
    for index, angles in ((0, (0.0, 1.6)), (2, (0.3, -0.9))):
        for frame, angle in zip((1, 21), angles):
            torus.codim.rotation[index] = angle
            torus.keyframe_insert("codim.rotation", index=index, frame=frame)
    # ... the curve as the I key over the panel's fields keys them: the View modifier's inputs
    for name, angles in (("xw", (0.2, -1.1)), ("yz", (0.0, 0.8))):
        target = mods.view_nodes.path(curve, name)
        assert target is not None and target.startswith("modifiers[")
        for frame, angle in zip((1, 21), angles):
            mods.view_nodes.write(mods.codim_modifiers.view_modifier(curve), name, angle)
            assert curve.keyframe_insert(data_path=target, frame=frame)
    _keyed_light(scene, {1: (0.7, 0.6, 0.38, 0.0), 21: (-0.3, 0.2, 0.5, 0.8)})
    scene.frame_start, scene.frame_end = 1, 21
    blend = tmp_path / "animated.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    plain = played_without_codim(blend, (1, 8), tmp_path)

    scene.frame_set(8)  # in between: every key interpolated
    assert 0.0 < torus.codim.rotation[0] < 1.6 and -1.1 < curve.codim.rotation[0] < 0.2
    assert -0.3 < scene.codim.light_direction[0] < 0.7
    for obj in (torus, curve):
        here = assert_positions(drawn, mods, obj)
        colours = assert_colours(drawn, mods, obj)
        there = plain[f"{obj.name}|position|8"]
        assert np.abs(there - here).max() <= RELATIVE * np.abs(here).max()
        assert np.abs(plain[f"{obj.name}|codim_shading|8"] - colours).max() <= LEVEL
        # and it did move and re-light between the frames there
        assert np.abs(plain[f"{obj.name}|position|1"] - there).max() > 0.05
        assert np.abs(plain[f"{obj.name}|codim_shading|1"] - plain[f"{obj.name}|codim_shading|8"]).max() > 0.05


_RENDER_WITHOUT_CODIM = r"""
import sys
import bpy

bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
assert not hasattr(bpy.types.Object, "codim"), "Codim is installed in this Blender"
scene = bpy.context.scene
scene.frame_set(int(sys.argv[3]))
scene.render.filepath = sys.argv[2]
assert bpy.ops.render.render(write_still=True) == {"FINISHED"}
"""


def test_the_animated_torus_renders_the_same_in_cycles_without_codim(mods, drawn, without_codim, tmp_path):
    common = importlib.import_module("common")
    scene_module = importlib.import_module("animated_torus")
    created = scene_module.build(frames=24)
    scene = bpy.context.scene
    common.setup_render(scene, (64, 36), 2)
    scene.cycles.device = "CPU"
    frame = 7  # in between the keys
    scene.frame_set(frame)
    for key in ("torus", "curve"):
        obj = created[key]
        assert obj.codim.live and obj.codim.space == "AMBIENT"
        assert 0.0 < obj.codim.rotation[0] < 2.0 * math.pi  # turning
        assert_positions(drawn, mods, obj)
        assert_colours(drawn, mods, obj)
    codim_render = common.render(tmp_path / "codim.png", 2, (64, 36), scene)
    blend = tmp_path / "animated_torus.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    without_codim(_RENDER_WITHOUT_CODIM, blend, tmp_path / "plain.png", frame, home=tmp_path / "home")
    here, there = common.image_pixels(codim_render), common.image_pixels(tmp_path / "plain.png")
    assert here.shape == there.shape
    assert here[..., :3].max() > 0.2 and here[..., :3].std() > 0.02  # the torus is in the picture
    assert np.abs(here - there).max() <= 2 * LEVEL
    scene.frame_set(1)  # and the frame matters: the picture there is the one of frame 7
    other = common.image_pixels(common.render(tmp_path / "first.png", 2, (64, 36), scene))
    assert np.abs(other - there).max() > 0.1


# ------------------------------------------------------------------------------------------------
# 3. undo and redo of an n-D turn (headless: one undo step pushed per change, as in test_undo)


def _step(name):
    assert bpy.ops.ed.undo_push(message=name) == {"FINISHED"}


def _undo_to(item):
    assert bpy.ops.ed.undo_history(item=item) == {"FINISHED"}


@pytest.mark.parametrize("kind", ["surface", "curve"])
def test_undo_and_redo_of_an_nd_turn(mods, drawn, kind):
    _step("empty")  # 0
    obj = _live_in_n_space(_torus(resolution_u=24, resolution_v=20) if kind == "surface" else _curve(), k_specular=0.3)
    name = obj.name
    _step("added")  # 1
    added = drawn.positions(obj), drawn.colours(obj)
    obj.codim.rotation[0] = 0.8
    _step("turned xw")  # 2
    obj.codim.rotation[4] = -0.6
    obj.codim.projection = "ORTHOGRAPHIC"
    _step("turned xz, orthographic")  # 3
    turned = drawn.positions(obj), drawn.colours(obj)
    assert np.abs(turned[0] - added[0]).max() > 0.05

    _undo_to(1)
    obj = bpy.data.objects[name]
    assert tuple(obj.codim.rotation[:6]) == (0.0,) * 6 and obj.codim.projection == "PERSPECTIVE"
    assert np.abs(drawn.positions(obj) - added[0]).max() <= 1e-6
    assert np.abs(drawn.colours(obj) - added[1]).max() <= LEVEL
    assert_positions(drawn, mods, obj)
    assert_colours(drawn, mods, obj)
    _undo_to(2)
    obj = bpy.data.objects[name]
    assert obj.codim.rotation[0] == pytest.approx(0.8) and obj.codim.rotation[4] == 0.0
    assert_positions(drawn, mods, obj)
    _undo_to(3)  # redo all of it
    obj = bpy.data.objects[name]
    assert obj.codim.rotation[4] == pytest.approx(-0.6) and obj.codim.projection == "ORTHOGRAPHIC"
    assert np.abs(drawn.positions(obj) - turned[0]).max() <= 1e-6
    assert np.abs(drawn.colours(obj) - turned[1]).max() <= LEVEL
    assert_colours(drawn, mods, obj)
    obj.codim.rotation[0] = 0.0  # and it still turns after the redo
    assert_positions(drawn, mods, obj)


def _surface_in_5_space():
    assert bpy.ops.codim.add_parametric(dimension=5, manifold_dimension=2, resolution_u=12, resolution_v=10) == {
        "FINISHED"
    }
    return bpy.context.active_object


@pytest.mark.parametrize(
    ("make", "setting", "value", "space"),
    [
        (_torus, "ambient_dimension", 3, "AMBIENT"),
        (_torus, "ambient_dimension", 3, "PROJECTED"),
        (_torus, "manifold_dimension", 1, "AMBIENT"),
        (_surface_in_5_space, "ambient_dimension", 4, "PROJECTED"),
    ],
    ids=["n=3, lit in n-space", "n=3, lit in 3-space", "k=1", "n=4 of 5"],
)
def test_dimensions_set_unlike_the_data_draw_the_same_after_a_reopen(
    mods, drawn, tmp_path, make, setting, value, space
):
    """k or n set unlike the data Codim made turns Live off at once, saying why; the bake refuses
    it and changes nothing (a random session once found the refused bake's update turning Live off); the object
    is drawn as it was, also once saved and reopened (the soak: a reopen rebuilt its View for the
    new n or k, up to 0.97 apart)."""
    obj = make(resolution_u=12, resolution_v=10) if make is _torus else make()
    obj = _live_in_n_space(obj, space=space, k_specular=0.3)
    name = obj.name
    _turn(obj, {0: 0.4, 4: 0.9})
    turned = tuple(obj.codim.rotation)
    setattr(obj.codim, setting, value)
    assert tuple(obj.codim.rotation) == turned  # the view's angles, as drawn
    assert not obj.codim.live and "set it back" in obj.codim.note  # Live goes off at once, and says why
    shown = drawn.positions(obj), drawn.colours(obj)
    stack = [m.name for m in obj.modifiers]
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    with pytest.raises(RuntimeError, match="set it back"):  # refused, and nothing changed
        bpy.ops.codim.bake()
    assert [m.name for m in obj.modifiers] == stack and "set it back" in obj.codim.note
    path = str(tmp_path / "unlike.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    assert bpy.ops.wm.open_mainfile(filepath=path) == {"FINISHED"}
    obj = bpy.data.objects[name]
    assert np.array_equal(drawn.positions(obj), shown[0])
    assert np.abs(drawn.colours(obj) - shown[1]).max() <= 1e-5


# ------------------------------------------------------------------------------------------------
# 4. points at or behind the n-D eye


class _Layout:
    """A layout that records the labels a panel draws (test_panel checks the rest of its calls)."""

    def __init__(self, labels):
        self.labels = labels

    def label(self, text="", icon="NONE", **_):
        self.labels.append((text, icon))

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return lambda *args, **kwargs: _Layout(self.labels)

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)


def _panel_labels(mods, obj):
    labels = []
    context = types.SimpleNamespace(
        object=obj,
        active_object=obj,
        scene=bpy.context.scene,
        evaluated_depsgraph_get=bpy.context.evaluated_depsgraph_get,
    )
    assert mods.panel.CODIM_PT_view.poll(context)
    mods.panel.CODIM_PT_view.draw(types.SimpleNamespace(layout=_Layout(labels)), context)
    return labels


@pytest.mark.parametrize("kind", ["surface", "curve"])
def test_points_at_or_behind_the_eye_are_flagged_never_nan(mods, drawn, engine, kind):
    projection = importlib.import_module(engine.__name__ + ".projection")
    obj = _live_in_n_space(_torus(resolution_u=24, resolution_v=20) if kind == "surface" else _curve())
    assert not drawn.attribute(obj, "codim_behind").any()
    assert not [text for text, icon in _panel_labels(mods, obj) if icon == "ERROR"]
    obj.codim.rotation[1] = 0.5
    obj.codim.eye_distance = 0.8  # the torus reaches w = 1: some points at or behind the 4D eye
    points, _ = mods.ndstore.read_nd(obj.data, 4)
    rotated = projection.rotate(points, projection.rotation_matrix(4, obj.codim.rotation[:6]))
    expected = rotated[:, 3] >= 0.8 * (1.0 - 1e-6)
    assert 0 < expected.sum() < len(expected)

    positions = drawn.positions(obj)
    assert np.isfinite(positions).all()
    flagged = drawn.attribute(obj, "codim_behind")[:, 0]
    near = np.abs(rotated[:, 3] - 0.8) < 1e-4  # exactly at the eye: either way
    assert np.array_equal(flagged[~near], expected[~near])
    assert np.abs(positions[flagged]).max() == 0.0  # drawn at the origin
    colours = drawn.colours(obj)
    assert colours is None or np.isfinite(colours).all()
    count = int(flagged.sum())
    assert mods.view_nodes.behind_count(obj) == count

    with pytest.raises(mods.bake.BakeError, match="behind the 4D eye.*increase Eye Distance"):
        mods.bake.compute(obj, bpy.context.scene)
    warnings = [text for text, icon in _panel_labels(mods, obj) if icon == "ERROR"]
    assert warnings == [mods.view_nodes.behind_text(count, 4, 0.8)]
    assert f"{count:,} point" in warnings[0] and "increase Eye Distance" in warnings[0]

    obj.codim.eye_distance = 4.0  # far enough again: nothing flagged, the warning gone, live equals the bake
    assert not drawn.attribute(obj, "codim_behind").any()
    assert not [text for text, icon in _panel_labels(mods, obj) if icon == "ERROR"]
    assert_positions(drawn, mods, obj)
    assert_colours(drawn, mods, obj)


@pytest.mark.parametrize("space", ["AMBIENT", "PROJECTED"])
def test_linked_duplicates_each_draw_and_light_their_own_view(mods, drawn, space):
    obj = _live_in_n_space(_torus(resolution_u=24, resolution_v=20), space=space, k_specular=0.3 * (space == "AMBIENT"))
    with bpy.context.temp_override(selected_objects=[obj], selected_editable_objects=[obj], active_object=obj):
        assert bpy.ops.object.duplicate(linked=True) == {"FINISHED"}
    twin = next(o for o in bpy.data.objects if o is not obj and o.data is obj.data)
    twin.location.x += 3.0
    _turn(twin, {0: 0.9, 4: -0.4})
    assert tuple(obj.codim.rotation[:6]) == (0.0,) * 6  # the turn is the twin's own
    assert mods.codim_modifiers.view_modifier(twin) is not mods.codim_modifiers.view_modifier(obj)
    for each in (obj, twin):
        assert_positions(drawn, mods, each)
    assert np.abs(drawn.positions(obj) - drawn.positions(twin)).max() > 0.05
    for each in (obj, twin):
        assert_colours(drawn, mods, each)
    assert np.abs(drawn.colours(obj) - drawn.colours(twin)).max() > 0.05


def test_a_view_that_folds_the_surface_is_flagged_and_said(mods, drawn, engine):
    """Seen orthographically the Clifford torus folds (its rows v = 0 and v = pi): no normal there,
    so the panel says it is lit by the normals Blender draws there."""
    obj = _torus(resolution_u=24, resolution_v=20)
    obj.codim.space = "PROJECTED"
    obj.codim.projection = "ORTHOGRAPHIC"
    _, tangents = mods.view_projection.projected_frames(obj)
    cross = np.linalg.norm(np.cross(tangents[:, 0], tangents[:, 1]), axis=1)
    lengths = np.linalg.norm(tangents, axis=2).max(axis=1) ** 2
    expected = cross <= engine.frames.FOLD * lengths
    assert 0 < expected.sum() < len(expected)
    flagged = drawn.attribute(obj, "codim_folded")[:, 0]
    ratio = np.divide(cross, lengths, out=np.zeros_like(cross), where=lengths > 0)
    clear = np.abs(ratio - engine.frames.FOLD) > 1e-5  # not at the threshold itself
    assert np.array_equal(flagged[clear], expected[clear])
    notes = [text for text, icon in _panel_labels(mods, obj) if icon == "INFO"]
    assert mods.view_nodes.folded_text(int(flagged.sum())) in notes
    obj.codim.projection = "PERSPECTIVE"  # the eye's perspective unfolds it
    assert not drawn.attribute(obj, "codim_folded").any()
    assert not [text for text, icon in _panel_labels(mods, obj) if "folds" in text]


@pytest.mark.parametrize("condition", [True, False], ids=["self-shadowing", "two-sided"])
def test_a_folded_surface_is_lit_live_as_the_bake_lights_it(mods, drawn, engine, condition):
    """Folded by orthographic views, the soak's coarse Clifford torus (12 x 10) is lit live as the
    bake lights it, in 3-space (MODEL.md eq. 6b): at the folds by Blender's drawn normals, and
    turned outward as most of the surface is where faces of both sheets meet at a vertex, among
    them vertices whose drawn normal is zero (a random session found them 247/255 apart there)."""
    _sun_and_camera()
    obj = _torus(resolution_u=12, resolution_v=10)
    obj.codim.space = "PROJECTED"
    obj.codim.projection = "ORTHOGRAPHIC"
    obj.codim.condition = condition
    obj.codim.k_specular = 0.5
    obj.codim.live = True
    folds = unclear = collapsed = 0
    for angles in ({}, {4: 0.3}, {3: math.pi / 4, 4: math.pi / 4}, {2: 0.3, 3: 1.0}, {2: 1.0, 3: math.pi / 2}):
        _turn(obj, {i: angles.get(i, 0.0) for i in range(6)})
        _, tangents = mods.view_projection.projected_frames(obj)
        winding = drawn.normals(obj)
        _, fold = engine.frames.outward_normals(tangents, winding)
        folds += int(fold.sum())
        c = np.cross(tangents[:, 0], tangents[:, 1])
        agree = np.einsum("ij,ij->i", c, winding) / np.maximum(np.linalg.norm(c, axis=1), 1e-300)
        unclear += int((~fold & (np.abs(agree) < engine.frames.CLEAR)).sum())
        collapsed += int((~fold & (np.linalg.norm(winding, axis=1) < 1e-3)).sum())
        assert_colours(drawn, mods, obj)
    assert folds > 0 and unclear > 0 and collapsed > 0, (folds, unclear, collapsed)  # every case met


# ------------------------------------------------------------------------------------------------
# 5. a file saved by the previous version opens upgraded


def test_a_file_saved_by_the_previous_version_opens_upgraded(mods, drawn, engine, tmp_path):
    """data/nd_view_b75550d.blend (made by data/make_nd_view_b75550d.py with Blender 5.3.1 and Codim
    at b75550d, before the View modifier): a 4D torus whose xw and zw angles are keyframed on
    ``codim.rotation``."""
    if bpy.app.version < (5, 3, 0):
        pytest.skip("the file was saved by Blender 5.3, which older releases do not read")
    projection = importlib.import_module(engine.__name__ + ".projection")
    source = DATA / "nd_view_b75550d.blend"
    path = tmp_path / source.name
    path.write_bytes(source.read_bytes())
    path = str(path)
    with bpy.data.libraries.load(path, link=True) as (source, target):  # as saved: no View modifier yet
        target.objects = ["Old Torus"]
    assert target.objects[0].modifiers.keys() == [] and target.objects[0].data.attributes.get("codim_p3")
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.wm.open_mainfile(filepath=path) == {"FINISHED"}
    obj = bpy.data.objects["Old Torus"]
    view = mods.view_nodes
    mod = mods.codim_modifiers.view_modifier(obj)
    assert mod is not None and obj.modifiers[0] == mod
    names = projection.plane_names(4)
    saved = {"xw": 0.0, "yw": 0.0, "zw": 0.4, "xy": 0.0, "xz": 0.0, "yz": 0.3}
    assert {name: pytest.approx(view.read(mod, name), abs=1e-6) for name in names} == saved
    assert view.read(mod, view.EYE) == pytest.approx(5.0) and not view.read(mod, view.ORTHOGRAPHIC)
    assert obj.codim.eye_distance == pytest.approx(5.0) and obj.codim.space == "AMBIENT"

    fcurves = [f for fcurves in view.fcurve_lists(obj.animation_data) for f in fcurves]
    assert not [f.data_path for f in fcurves if f.data_path.startswith("codim.")]
    keyed = {f.data_path: f for f in fcurves}
    for name, values in (("xw", (0.0, 1.2)), ("zw", (0.4, -0.6))):
        fcurve = keyed[view.path(obj, name)]
        assert [tuple(p.co) for p in fcurve.keyframe_points] == [
            pytest.approx((1.0, values[0])),
            pytest.approx((21.0, values[1])),
        ]
        assert {p.interpolation for p in fcurve.keyframe_points} == {"LINEAR"}

    bpy.context.scene.frame_set(11)  # the middle: xw 0.6, zw -0.1
    assert obj.codim.rotation[0] == pytest.approx(0.6, abs=1e-5)
    assert obj.codim.rotation[2] == pytest.approx(-0.1, abs=1e-5)
    live = assert_positions(drawn, mods, obj)
    points, _ = mods.ndstore.read_nd(obj.data, 4)
    angles = [saved[name] for name in names]
    angles[0], angles[2] = 0.6, -0.1
    want = projection.project(projection.rotate(points, projection.rotation_matrix(4, angles)), distance=5.0).points
    assert np.abs(live - want).max() <= RELATIVE * np.abs(want).max()
    obj.codim.live = True  # and it lights live in 4-space like a new one
    assert_colours(drawn, mods, obj)
