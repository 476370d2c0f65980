"""The sample scenes (sample_scenes/*.py) build the paper's figures with the public operators: each
``build()`` makes the objects its figure needs with the settings the paper gives, the bake of those
objects shows the effect the figure is about (compensation by Table 1's exponents, conditioning,
attenuation), and one tiny Cycles render per illustration is not blank. Full renders run only in
``./codim demo``."""

import importlib
import math
import pathlib

import bpy
import numpy as np
import pytest

SCENES = pathlib.Path(__file__).resolve().parents[2] / "sample_scenes"


@pytest.fixture(scope="module")
def scenes(codim):
    names = (
        "common",
        "illustration_1",
        "illustration_2",
        "illustration_3",
        "animated_torus",
        "artist_fur",
        "compensation",
    )
    modules = {name: importlib.import_module(name) for name in names}
    for name, module in modules.items():  # a same-named module from elsewhere would shadow a scene
        assert pathlib.Path(module.__file__).parent == SCENES, f"{name} imported from {module.__file__}"
    return modules


def _shading(obj):
    attribute = obj.data.attributes["codim_shading"]
    values = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", values)
    return values.reshape(-1, 4)


def _bake(scenes, objects):
    scenes["common"].bake([o for o in objects if o.type in {"MESH", "CURVES"}])


def _not_blank(scenes, path, min_fraction=0.05):
    pixels = scenes["common"].image_pixels(path)[..., :3]
    background = np.array(scenes["common"].BACKGROUND)
    # the background renders as the world colour through the Standard transform: compare with its corner pixel
    corner = pixels[0, 0]
    differs = np.abs(pixels - corner).max(axis=2) > 0.05
    assert pixels.std() > 0.02, f"{path} is flat"
    assert differs.mean() > min_fraction, f"{path}: only {differs.mean():.1%} of pixels differ from the background"
    assert np.abs(corner - background).max() < 0.25


def _render(scenes, tmp_path, name):
    return scenes["common"].render(tmp_path / f"{name}.png", samples=1, resolution=(64, 36))


# ------------------------------------------------------------------------------------------------
# Illustration 1


def test_illustration_1_objects_and_settings(scenes):
    ill = scenes["illustration_1"]
    created = ill.build()
    scene = bpy.context.scene
    assert tuple(round(c, 6) for c in scene.codim.light_direction[:4]) == (0.7, 0.6, 0.38, 0.0)
    assert created["camera"].data.type == "ORTHO" and scene.camera == created["camera"]
    for row in ill.ROWS:
        for k, n in ill.COLUMNS:
            obj = created[ill.name(k, n, row)]
            settings = obj.codim
            assert (settings.manifold_dimension, settings.ambient_dimension) == (k, n)
            assert settings.kind == ("CURVE" if k == 1 else "SURFACE")
            assert obj.type == ("CURVES" if k == 1 else "MESH")
            assert settings.compensation == ("NONE" if row == "plain" else "AUTO")
            assert settings.space == "AMBIENT"
            assert settings.k_specular == 0.0
    # laid out as a grid: 4 distinct columns, 2 distinct rows, all in front of the camera
    xs = {round(created[ill.name(k, n, "plain")].location.x, 3) for k, n in ill.COLUMNS}
    zs = {round(created[ill.name(1, 3, row)].location.z, 3) for row in ill.ROWS}
    assert len(xs) == 4 and len(zs) == 2


def test_illustration_1_bottom_row_uses_table_1(scenes):
    """Same geometry, same light: the compensated diffuse term is the plain one to the power p of
    Table 1, point by point; and compensation darkens exactly the objects of codimension > 1."""
    ill = scenes["illustration_1"]
    created = ill.build()
    _bake(scenes, created.values())
    ka, kd = ill.MATERIAL["k_ambient"], ill.MATERIAL["k_diffuse"]
    for k, n in ill.COLUMNS:
        plain = (_shading(created[ill.name(k, n, "plain")])[:, 0] - ka) / kd
        comp = (_shading(created[ill.name(k, n, "compensated")])[:, 0] - ka) / kd
        p = ill.TABLE_1[(k, n)]
        np.testing.assert_allclose(comp, np.clip(plain, 0, 1) ** p, atol=2e-3)
        if n - k > 1:
            assert comp.mean() < plain.mean() - 0.05
        else:
            np.testing.assert_allclose(comp, plain, atol=1e-5)


def test_illustration_1_renders(scenes, tmp_path):
    ill = scenes["illustration_1"]
    created = ill.build()
    _bake(scenes, created.values())
    _not_blank(scenes, _render(scenes, tmp_path, "ill1"))


# ------------------------------------------------------------------------------------------------
# Illustration 2


def test_illustration_2_objects_and_settings(scenes):
    ill = scenes["illustration_2"]
    created = ill.build(meridians=40, sparse_meridians=12)
    assert set(created) == {
        "A_sphere",
        "A_fibres",
        "B_sphere",
        "C_sphere",
        "C_fibres",
        "D_sphere",
        "D_fibres",
        "camera",
        "sun",
    }
    assert created["A_sphere"].is_holdout and not created["B_sphere"].is_holdout
    assert created["sun"].data.type == "SUN"
    for key, obj in created.items():
        if key.endswith("fibres"):
            assert obj.type == "CURVES" and obj.codim.kind == "FUR" and obj.codim.manifold_dimension == 1
            assert obj.codim.surface == created[key[0] + "_sphere"]
            assert obj.codim.condition == (key == "D_fibres")
            assert obj.codim.density == 0.0
        elif key.endswith("sphere"):
            assert obj.type == "MESH" and obj.codim.manifold_dimension == 2
        else:
            continue
        settings = obj.codim
        assert (settings.k_ambient, settings.k_diffuse, settings.k_specular) == pytest.approx((0.1, 0.5, 1.0))
        assert tuple(settings.color) == pytest.approx((1.0, 0.25, 0.30))
    assert len(created["C_fibres"].data.curves) == 40 and len(created["A_fibres"].data.curves) == 12


def test_illustration_2_conditioning_darkens_the_far_side(scenes):
    ill = scenes["illustration_2"]
    created = ill.build(meridians=40, sparse_meridians=12)
    _bake(scenes, created.values())
    c, d = _shading(created["C_fibres"])[:, :3], _shading(created["D_fibres"])[:, :3]
    assert np.all(d <= c + 1e-5)
    assert (c - d).max(axis=1).mean() > 0.05
    # the ambient term is not conditioned: no fibre point goes below k_a * C
    ambient = 0.1 * np.array(ill.MATERIAL["color"])
    assert np.all(d >= ambient - 1e-4)


def test_illustration_2_renders(scenes, tmp_path):
    created = scenes["illustration_2"].build(meridians=60, sparse_meridians=12)
    _bake(scenes, created.values())
    _not_blank(scenes, _render(scenes, tmp_path, "ill2"))


# ------------------------------------------------------------------------------------------------
# Illustration 3


def test_illustration_3_objects_and_settings(scenes):
    ill = scenes["illustration_3"]
    created = ill.build(strands=500, segments=2)
    for panel in ill.PANELS:
        torus, fur = created[f"{panel}_torus"], created[f"{panel}_fur"]
        assert torus.type == "MESH" and torus.codim.kind == "SURFACE"
        # radii 1.5 and 0.75 (bumps of 10 % of the tube): the torus reaches about R + r = 2.25
        extent = max(torus.dimensions.x, torus.dimensions.y) / 2
        assert 2.25 * 0.95 < extent < 2.25 * 1.15
        assert fur.type == "CURVES" and fur.codim.kind == "FUR" and fur.codim.surface == torus
        assert len(fur.data.curves) == 500 and len(fur.data.points) == 500 * 3
        s = fur.codim
        assert (s.k_ambient, s.k_diffuse, s.k_specular) == pytest.approx((0.1, 0.9, 0.1))
        assert s.condition == (panel != "A")
        assert (s.density > 0) == (panel == "C")
    assert created["C_fur"].codim.density == pytest.approx(ill.DENSITY)
    assert ill.build(strands=10, density=ill.PAPER_DENSITY)["C_fur"].codim.density == pytest.approx(0.02)


def test_illustration_3_conditioning_then_attenuation_darken(scenes):
    ill = scenes["illustration_3"]
    created = ill.build(strands=800, segments=2)
    _bake(scenes, created.values())
    a, b, c = (_shading(created[f"{p}_fur"])[:, :3] for p in ill.PANELS)  # same seed: the same fibres
    assert np.all(b <= a + 1e-5) and (a - b).max(axis=1).mean() > 0.02
    assert np.all(c <= b + 1e-5)
    depth = created["C_fur"].data.attributes["codim_depth"]
    h = np.empty(len(depth.data), dtype=np.float32)
    depth.data.foreach_get("value", h)
    roots, tips = h > 0.5 * h.max(), h < 1e-6
    lit = b.max(axis=1) > 0.2
    # tips (h = 0) are conditioned only; roots are attenuated too
    np.testing.assert_allclose(c[tips], b[tips], atol=1e-5)
    assert (b - c)[roots & lit].max(axis=1).mean() > 0.02


def test_illustration_3_renders(scenes, tmp_path):
    created = scenes["illustration_3"].build(strands=3000, segments=1)
    _bake(scenes, created.values())
    _not_blank(scenes, _render(scenes, tmp_path, "ill3"))


# ------------------------------------------------------------------------------------------------
# the other scenes


def test_animated_torus_turns_in_xw_and_zw(scenes, drawn):
    anim = scenes["animated_torus"]
    created = anim.build(frames=24)
    scene = bpy.context.scene
    torus, curve = created["torus"], created["curve"]
    assert (torus.codim.ambient_dimension, torus.codim.manifold_dimension) == (4, 2)
    assert (curve.codim.ambient_dimension, curve.codim.manifold_dimension) == (4, 1)
    scene.frame_set(1)
    first = np.array(torus.codim.rotation[:6])
    before = drawn.positions(torus)
    scene.frame_set(7)
    quarter = np.array(torus.codim.rotation[:6])
    after = drawn.positions(torus)
    turned = quarter - first
    assert turned[anim.PLANES["xw"]] == pytest.approx(2 * math.pi * anim.TURNS["xw"] * 6 / 24, rel=1e-3)
    assert turned[anim.PLANES["zw"]] == pytest.approx(2 * math.pi * anim.TURNS["zw"] * 6 / 24, rel=1e-3)
    assert np.allclose(np.delete(turned, [0, 2]), 0.0)
    assert np.abs(after - before).max() > 0.05  # the View modifier draws the frame's view
    assert bpy.ops.codim.bake_all() == {"FINISHED"}
    assert "codim_shading" in curve.data.attributes


def test_artist_fur_scene(scenes):
    art = scenes["artist_fur"]
    created = art.build(strands=300)
    assert created["head"].type == "MESH" and created["head"].codim.kind == "NONE"
    fur = created["fur"]
    assert fur.codim.kind == "FUR" and fur.codim.surface == created["head"] and len(fur.data.curves) == 300
    assert {created["sun"].data.type, created["point"].data.type} == {"SUN", "POINT"}
    art.bake(created)
    head, hair = _shading(created["head"]), _shading(fur)
    assert head[:, :3].std() > 0.01 and hair[:, :3].std() > 0.01


# ------------------------------------------------------------------------------------------------
# the compensation measurement of ./codim demo


def test_measure_weights_are_the_n_d_length_and_area(scenes):
    """The weights the measurement averages with add up to the manifolds' n-D length and area."""
    ill, comp = scenes["illustration_1"], scenes["compensation"]
    created = ill.build(labels=False)
    r, (a, b) = ill.CLIFFORD_RADIUS, ill.WINDING
    total = {key: comp.point_measure(obj).sum() for key, obj in created.items() if key != "camera"}
    assert total["k2_n4_plain"] == pytest.approx(4 * math.pi**2 * r * r, rel=2e-3)  # flat Clifford torus
    assert total["k2_n3_plain"] == pytest.approx(4 * math.pi**2 * 1.5 * 0.75, rel=2e-3)
    assert total["k1_n4_plain"] == pytest.approx(2 * math.pi * b * math.hypot(r, a / b * r), rel=2e-3)


def test_measure_compensation_reproduces_the_closed_form(scenes):
    """A handful of random lights: plain means ordered by codimension, compensated ones near 1/2."""
    comp = scenes["compensation"]
    rows = comp.measure_compensation(lights=12)
    by_kn = {(r[0], r[1]): r for r in rows}
    for (k, n), row in by_kn.items():
        assert row[3] >= 0 and row[4] <= row[3] + 1e-6  # compensation never brightens
        if (k, n) == (2, 3):
            assert row[4] == pytest.approx(row[3], abs=1e-6)
    plain = {kn: row[5][0] for kn, row in by_kn.items()}
    assert plain[(1, 4)] > plain[(1, 3)] > plain[(2, 3)] and plain[(2, 4)] > plain[(2, 3)]
    for row in rows:
        assert row[6][0] == pytest.approx(0.5, abs=0.08)
    table = comp.compensation_markdown(rows, 12)
    assert table.count("\n| ") == 4 and "4.7635" in table and "7.6737" in table


def test_build_into_a_scene_that_is_not_the_context_scene(scenes):
    """``build(scene)`` puts everything into the scene it is given."""
    other = bpy.data.scenes.new("Other")
    created = scenes["illustration_2"].build(other, meridians=8, sparse_meridians=4, labels=False)
    assert all(obj.name in other.objects for obj in created.values())
    assert not any(obj.name in bpy.context.scene.objects for obj in created.values())
    assert other.camera == created["camera"]
