"""The quality presets are the measurement: every number in codim_addon.presets is re-derived here
from benchmarks/results/accuracy.json (cheapest measured setting meeting the preset's criterion,
strictest over the variants of a knob), so re-running the study and moving the front fails this
test. Also: presets are ordered Draft <= Preview <= Final, and the lookup functions behave."""

import json
import pathlib

import pytest

from codim_addon import presets

RESULTS = pathlib.Path(__file__).resolve().parents[2] / "benchmarks" / "results" / "accuracy.json"
RECORDS = [r for r in json.loads(RESULTS.read_text())["records"] if r["variant"] == "analytic f64"]
LSB = 1.0 / 255.0
METRIC = {"DRAFT": "rms", "PREVIEW": "p99"}

CURVES = [
    "ill1 curve k=1 n=3 plain",
    "ill1 curve k=1 n=3 compensated",
    "ill1 curve k=1 n=4 plain",
    "ill1 curve k=1 n=4 compensated",
]
TORUS3 = ["ill1 torus k=2 n=3 plain"]
CLIFFORD = ["ill1 torus k=2 n=4 plain", "ill1 torus k=2 n=4 compensated"]
BUMPY = ["ill3 bumpy torus"]
FIBRES = ["ill2 fibres D conditioned"]


def sphere(e):
    return [f"ill2 satin sphere e={e:g}"]


def fur(rho):
    return [f"ill3 fur C rho={rho:g}"]


def _key(value):
    return tuple(int(x) for x in value.split("x")) if isinstance(value, str) else int(value)


def _measured(scene):
    rs = [r for r in RECORDS if r["scene"] == scene]
    assert rs, f"{scene!r} is not in {RESULTS.name}"
    return sorted(rs, key=lambda r: r["points"])


def cheapest(scenes, metric):
    """Strictest over ``scenes`` of the fewest-points setting with ``metric`` < 1/255; None if any
    scene never reaches it."""
    best = None
    for scene in scenes:
        hit = next((r for r in _measured(scene) if r[metric] < LSB), None)
        if hit is None:
            return None
        value = _key(hit["value"])
        best = (
            value if best is None else (tuple(map(max, best, value)) if isinstance(value, tuple) else max(best, value))
        )
    return best


def doubled(value, scenes, per_segment=False):
    """Preview doubled along each parameter, checked to be a measured point of every scene."""
    if isinstance(value, tuple):
        out = tuple(2 * v for v in value)
    else:
        out = 2 * (value - 1) + 1 if per_segment else 2 * value
    for scene in scenes:
        assert out in {_key(r["value"]) for r in _measured(scene)}, f"{out} not measured in {scene}"
    return out


def expected(scenes, quality, per_segment=False):
    if quality in METRIC:
        return cheapest(scenes, METRIC[quality])
    reached = cheapest(scenes, "max")
    return reached if reached is not None else doubled(expected(scenes, "PREVIEW"), scenes, per_segment)


@pytest.mark.parametrize("quality", presets.QUALITIES)
def test_presets_are_the_cheapest_measured_settings(quality):
    p = presets.preset(quality)
    assert p.torus3 == expected(TORUS3, quality)
    assert p.clifford == expected(CLIFFORD, quality)
    assert p.bumpy_torus == expected(BUMPY, quality)
    for e, res in p.sphere:
        assert res == expected(sphere(e), quality), f"sphere e={e}"
    assert p.curve_per_turn * presets.CURVE_TURNS_MEASURED == expected(CURVES, quality)
    assert p.fibre_samples == expected(FIBRES, quality, per_segment=True)
    for rho, seg in p.fur_segments:
        assert seg == expected(fur(rho), quality), f"fur rho={rho}"


def test_the_measured_variants_are_all_covered():
    scenes = {r["scene"] for r in RECORDS}
    covered = set(CURVES + TORUS3 + CLIFFORD + BUMPY + FIBRES)
    covered |= {s for e, _ in presets.DRAFT.sphere for s in sphere(e)}
    covered |= {s for rho, _ in presets.DRAFT.fur_segments for s in fur(rho)}
    assert scenes == covered
    for p in presets.PRESETS.values():
        assert [e for e, _ in p.sphere] == [e for e, _ in presets.DRAFT.sphere]
        assert [d for d, _ in p.fur_segments] == [d for d, _ in presets.DRAFT.fur_segments]


def _leq(a, b):
    return all(x <= y for x, y in zip(a, b)) if isinstance(a, tuple) else a <= b


@pytest.mark.parametrize("lower,higher", [("DRAFT", "PREVIEW"), ("PREVIEW", "FINAL")])
def test_presets_are_ordered(lower, higher):
    for surface in presets.SURFACES:
        for e in (0.0, 20.0, 50.0, 100.0, 200.0, 500.0, 2000.0):
            a = presets.surface_resolution(surface, lower, e)
            b = presets.surface_resolution(surface, higher, e)
            assert _leq(a, b), (surface, e, a, b)
            assert presets.required_vertices(surface, lower, e) <= presets.required_vertices(surface, higher, e)
    for turns in (1, 3, 20):
        assert presets.curve_samples(lower, turns) <= presets.curve_samples(higher, turns)
    assert presets.fibre_samples(lower) <= presets.fibre_samples(higher)
    for rho in (0.0, 0.02, 0.05, 0.5, 0.9, 0.99):
        assert presets.fur_segments(lower, rho) <= presets.fur_segments(higher, rho)


def test_between_measured_values_the_stricter_setting_is_used():
    for q in presets.QUALITIES:
        tiers = dict(presets.preset(q).sphere)
        assert presets.surface_resolution("sphere", q, 20.0) == tiers[20.0]
        assert presets.surface_resolution("sphere", q, 100.0) == tiers[100.0]
        assert presets.surface_resolution("sphere", q, 0.0) == tiers[20.0]
        assert presets.surface_resolution("sphere", q, 1e4) == tiers[500.0]
        mid = presets.surface_resolution("sphere", q, 50.0)
        assert mid == tuple(map(max, tiers[20.0], tiers[100.0]))
        segs = dict(presets.preset(q).fur_segments)
        assert presets.fur_segments(q, 0.0) == segs[0.02]
        assert presets.fur_segments(q, 0.3) == max(segs[0.02], segs[0.9])
        assert presets.fur_segments(q, 0.97) == segs[0.9]


def test_lookups():
    assert presets.curve_samples("preview", 20) == 20 * presets.PREVIEW.curve_per_turn
    assert presets.curve_samples("DRAFT", 0) == presets.DRAFT.curve_per_turn
    assert presets.vertex_count("sphere", (8, 4)) == 8 * 3 + 2
    assert presets.required_vertices("clifford", "FINAL") == 512 * 512
    assert presets.surface_resolution("bumpy_torus", "DRAFT") == presets.DRAFT.bumpy_torus
    assert presets.coarser((48, 24), (192, 96)) and not presets.coarser((192, 96), (192, 96))
    with pytest.raises(ValueError):
        presets.preset("ULTRA")
    with pytest.raises(ValueError):
        presets.surface_resolution("klein_bottle", "DRAFT")
