"""Quality presets (Draft, Preview, Final): how finely to sample each kind of Codim object, taken from
the measured speed-versus-accuracy study ``benchmarks/accuracy.py`` (results in
``benchmarks/results/accuracy.json``, discussion in benchmarks/README.md, "Speed versus accuracy";
tests/core/test_presets.py re-derives every number below from that file). The study bakes each paper
scene at a range of resolutions and compares the interpolated bake with the exact model inside the
elements; errors are in units of full brightness, 1/255 being one 8-bit level. Draft is the cheapest
measured setting with RMS error < 1/255; Preview the cheapest with p99 < 1/255 (99 % of the object
within one level); Final the cheapest with max < 1/255 where any measured setting reaches it, else
Preview doubled along each parameter (interpolation error falls as h^2 away from kinks, so about 4x
lower). Where the study measured several variants of one knob (plain and compensated, n = 3 and 4)
the preset takes the strictest. Shininess (sphere) and coat density (fur) were measured at a few
values; between two measured values the stricter setting is used, outside them the nearest. Pure
data and small functions; no numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

QUALITIES = ("DRAFT", "PREVIEW", "FINAL")
SURFACES = ("torus3", "clifford", "sphere", "bumpy_torus")
LSB = 1.0 / 255.0
CURVE_TURNS_MEASURED = 20
"""Illustration 1's curve w = 20 u winds 20 times around the tube: points per curve / 20 = per turn."""
STRAND_LENGTH_MEASURED = 0.2
"""Fur was measured with strands of length 0.2 (+- 30 %) on the 1.5 / 0.75 bumpy torus."""


@dataclass(frozen=True)
class Preset:
    """One quality level. Resolutions are (nu, nv) as the geometry generators take them;
    ``sphere`` and ``fur_segments`` are tuples of (measured shininess or density, setting)."""

    name: str
    label: str
    criterion: str
    torus3: tuple
    clifford: tuple
    bumpy_torus: tuple
    sphere: tuple
    curve_per_turn: int
    fibre_samples: int
    fur_segments: tuple


DRAFT = Preset(
    name="DRAFT",
    label="Draft",
    criterion="RMS < 1/255",
    torus3=(96, 48),
    clifford=(48, 48),
    bumpy_torus=(192, 96),
    sphere=((20.0, (96, 48)), (100.0, (128, 64)), (500.0, (192, 96))),
    curve_per_turn=64,
    fibre_samples=49,
    fur_segments=((0.02, 2), (0.9, 8)),
)
PREVIEW = Preset(
    name="PREVIEW",
    label="Preview",
    criterion="p99 < 1/255",
    torus3=(256, 128),
    clifford=(96, 96),
    bumpy_torus=(512, 256),
    sphere=((20.0, (256, 128)), (100.0, (192, 96)), (500.0, (192, 96))),
    curve_per_turn=128,
    fibre_samples=129,
    fur_segments=((0.02, 2), (0.9, 12)),
)
FINAL = Preset(
    name="FINAL",
    label="Final",
    criterion="max < 1/255 where reached, else Preview x 2",
    torus3=(512, 256),
    clifford=(512, 512),
    bumpy_torus=(1024, 512),
    sphere=((20.0, (512, 256)), (100.0, (384, 192)), (500.0, (384, 192))),
    curve_per_turn=256,
    fibre_samples=257,
    fur_segments=((0.02, 4), (0.9, 24)),
)
PRESETS = {p.name: p for p in (DRAFT, PREVIEW, FINAL)}


def preset(quality) -> Preset:
    """The :class:`Preset` of ``quality`` ('DRAFT', 'PREVIEW' or 'FINAL', any case)."""
    try:
        return PRESETS[str(quality).upper()]
    except KeyError:
        raise ValueError(f"quality must be one of {', '.join(QUALITIES)}, got {quality!r}") from None


def _stricter(a, b):
    if isinstance(a, tuple):
        return tuple(max(x, y) for x, y in zip(a, b))
    return max(a, b)


def _tiered(tiers, value):
    """The setting for ``value`` from measured (value, setting) tiers: a measured value's own, the
    stricter of the two around an unmeasured one, the nearest end outside the measured range."""
    value = float(value)
    if value <= tiers[0][0]:
        return tiers[0][1]
    for (lo, a), (hi, b) in zip(tiers, tiers[1:]):
        if value == hi:
            return b
        if lo < value < hi:
            return _stricter(a, b)
    return tiers[-1][1]


def surface_resolution(surface, quality, shininess=0.0) -> tuple:
    """(nu, nv) for ``surface`` in :data:`SURFACES` at ``quality``. ``shininess`` matters for the
    sphere only (pass 0, or anything <= 20, when it has no specular term). The bumpy torus is
    Illustration 3's, measured with its default bumps ((8, 4), amplitude 0.1)."""
    p = preset(quality)
    if surface == "torus3":
        return p.torus3
    if surface == "bumpy_torus":
        return p.bumpy_torus
    if surface == "clifford":
        return p.clifford
    if surface == "sphere":
        return _tiered(p.sphere, shininess)
    raise ValueError(f"surface must be one of {', '.join(SURFACES)}, got {surface!r}")


def curve_samples(quality, turns) -> int:
    """Points on a curve wound ``turns`` times around a torus (``geometry.torus_curve`` counts
    turns as max(|a|, b, 1) for w = (a/b) u)."""
    return preset(quality).curve_per_turn * max(1, int(abs(turns)))


def fibre_samples(quality) -> int:
    """Points per meridian fibre of the satin sphere (pole to pole)."""
    return preset(quality).fibre_samples


def fur_segments(quality, density=0.0) -> int:
    """Straight segments per fur strand for coat density ``density`` (rho per unit length; measured
    with strands of length :data:`STRAND_LENGTH_MEASURED` at rho = 0.02 and 0.9). rho = 0 (no
    attenuation, not measured: a straight strand's colour then hardly changes along it) gets the
    rho = 0.02 setting, so a new coat is ready for the paper's density."""
    return _tiered(preset(quality).fur_segments, density)


def vertex_count(surface, resolution) -> int:
    """Vertices of ``surface`` sampled at ``resolution`` = (nu, nv) by the geometry generators (the
    sphere has nu (nv - 1) ring vertices plus one per pole)."""
    nu, nv = resolution
    if surface == "sphere":
        return nu * (nv - 1) + 2
    return nu * nv


def required_vertices(surface, quality, shininess=0.0) -> int:
    """Vertices of the preset's mesh for ``surface``: what a bake check compares a mesh against."""
    return vertex_count(surface, surface_resolution(surface, quality, shininess))


def coarser(resolution, required) -> bool:
    """True when ``resolution`` is below ``required`` along either parameter."""
    return any(int(a) < int(b) for a, b in zip(resolution, required))
