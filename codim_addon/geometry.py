"""Parametric generators for the manifolds of the paper's figures (MODEL.md, "Geometry of the paper's
figures"): the Clifford torus in R^4, the ordinary torus in R^3, curves wound on either torus
(w = A u), the satin-ball sphere with its meridian fibre field (Illustration 2), the bumpy torus
(Illustration 3) and general formula-defined k-manifolds in n-space. Every generator returns a
:class:`Sampled`: positions, ANALYTIC derivatives with respect to the parameters (not normalised;
their rows span the tangent space T that ``model.diffuse``/``model.specular`` need after
orthonormalisation), parameter values and, for surfaces, Blender-style polygon topology
(``loops`` = vertex index per face corner, ``loop_totals`` = corners per face, 3 or 4, faces stored
consecutively) with per-corner UVs in [0, 1] (the corner at a periodic seam gets 1, not 0), or for
curves the points per strand (``counts``). Closed surfaces never duplicate seam vertices and every
edge is shared by exactly two faces; faces are wound so that du x dv (the outward normal for the
surfaces in R^3) follows the right-hand rule on the corner order. The underlying maps
(``*_map`` functions returning points and derivatives at arbitrary parameter arrays) are public so
that callers and tests can evaluate them anywhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from numbers import Integral, Real

import numpy as np

from .arrays import integer, real_number
from .formula import compile_formula
from .frames import triangulate_polygons

__all__ = [
    "Sampled",
    "bumpy_torus",
    "bumpy_torus_map",
    "clifford_torus",
    "clifford_torus_map",
    "meridian_field",
    "parametric",
    "satin_fibres",
    "satin_sphere",
    "sphere_map",
    "sphere_normal",
    "surface_normals",
    "torus3",
    "torus3_map",
    "torus_curve",
    "torus_curve_map",
    "winding_fraction",
]

TWO_PI = 2.0 * np.pi


@dataclass
class Sampled:
    """A sampled k-manifold in n-space (MODEL.md, "Notation and convention").

    points      (N, n) float64   positions
    derivatives (N, k, n) float64 d points / d params, analytic, not normalised
    params      (N, k) float64   parameter values (u[, v])
    loops       (L,) int32 or None       k=2: vertex index of every face corner, faces consecutive
    loop_totals (F,) int32 or None       k=2: corners per face (3 or 4)
    uv          (L, 2) float32 or None   k=2: per-corner UVs in [0, 1], seams get u (or v) = 1
    counts      (S,) int32 or None       k=1: points per strand, strands concatenated in points
    cyclic      bool                     k=1: strands are closed (end point not duplicated)
    poles       (N,) bool or None        parametric singularities (derivatives degenerate there)
    """

    points: np.ndarray
    derivatives: np.ndarray
    params: np.ndarray
    loops: np.ndarray | None = None
    loop_totals: np.ndarray | None = None
    uv: np.ndarray | None = None
    counts: np.ndarray | None = None
    cyclic: bool = False
    poles: np.ndarray | None = None

    def __post_init__(self):
        N, n = self.points.shape
        if self.derivatives.shape[0] != N or self.derivatives.shape[2] != n:
            raise ValueError(f"derivatives shape {self.derivatives.shape} does not match points {self.points.shape}")
        k = self.derivatives.shape[1]
        if self.params.shape != (N, k):
            raise ValueError(f"params shape {self.params.shape} is not ({N}, {k})")
        if self.loops is not None:
            if self.loop_totals is None or int(self.loop_totals.sum()) != len(self.loops):
                raise ValueError("loop_totals do not add up to the number of loops")
            if self.uv is not None and self.uv.shape != (len(self.loops), 2):
                raise ValueError(f"uv shape {self.uv.shape} is not ({len(self.loops)}, 2)")
        if self.counts is not None and int(self.counts.sum()) != N:
            raise ValueError(f"counts add up to {int(self.counts.sum())}, not {N} points")
        if self.poles is not None and self.poles.shape != (N,):
            raise ValueError(f"poles shape {self.poles.shape} is not ({N},)")

    @property
    def k(self) -> int:
        """Manifold dimension (number of parameters)."""
        return self.derivatives.shape[1]

    @property
    def n(self) -> int:
        """Ambient dimension."""
        return self.points.shape[1]

    @property
    def loop_starts(self) -> np.ndarray | None:
        """First loop index of every face (Blender's ``polygons.loop_start``)."""
        if self.loop_totals is None:
            return None
        starts = np.zeros(len(self.loop_totals), dtype=np.int32)
        np.cumsum(self.loop_totals[:-1], out=starts[1:])
        return starts


# ------------------------------------------------------------------------------------------------
# validation helpers


def _grid(u, v):
    uu, vv = np.meshgrid(np.asarray(u, np.float64), np.asarray(v, np.float64), indexing="ij")
    return uu.ravel(), vv.ravel()


def _grid_topology(nu, nv, closed_u, closed_v):
    """Quads of an nu x nv vertex grid (vertex index i * nv + j; MODEL.md, "Geometry"). A closed
    direction wraps (nu quads), an open one has nu - 1. Corner order (i,j), (i+1,j), (i+1,j+1),
    (i,j+1): counter-clockwise in the (u, v) plane, so du x dv is the face normal. UVs use the
    unwrapped corner index, so the corner at a seam gets 1."""
    cu = nu if closed_u else nu - 1
    cv = nv if closed_v else nv - 1
    ii, jj = np.meshgrid(np.arange(cu), np.arange(cv), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    ci = np.stack([ii, ii + 1, ii + 1, ii], axis=1)  # unwrapped corner indices
    cj = np.stack([jj, jj, jj + 1, jj + 1], axis=1)
    loops = ((ci % nu) * nv + (cj % nv)).astype(np.int32).ravel()
    uv = np.stack([ci.ravel() / cu, cj.ravel() / cv], axis=1).astype(np.float32)
    totals = np.full(cu * cv, 4, dtype=np.int32)
    return loops, totals, uv


def _surface(points, derivatives, uu, vv, nu, nv, closed_u=True, closed_v=True, poles=None):
    loops, totals, uv = _grid_topology(nu, nv, closed_u, closed_v)
    return Sampled(
        points=points,
        derivatives=derivatives,
        params=np.stack([uu, vv], axis=1),
        loops=loops,
        loop_totals=totals,
        uv=uv,
        poles=poles,
    )


# ------------------------------------------------------------------------------------------------
# Clifford torus in R^4


def clifford_torus_map(u, w, r1=1.0, r2=1.0):
    """Clifford torus (r1 cos u, r1 sin u, r2 cos w, r2 sin w) and its tangents
    (-r1 sin u, r1 cos u, 0, 0), (0, 0, -r2 sin w, r2 cos w) (MODEL.md, "Geometry").
    Returns points (..., 4) and derivatives (..., 2, 4)."""
    u = np.asarray(u, np.float64)
    w = np.asarray(w, np.float64)
    u, w = np.broadcast_arrays(u, w)
    cu, su, cw, sw = np.cos(u), np.sin(u), np.cos(w), np.sin(w)
    z = np.zeros_like(u)
    points = np.stack([r1 * cu, r1 * su, r2 * cw, r2 * sw], axis=-1)
    du = np.stack([-r1 * su, r1 * cu, z, z], axis=-1)
    dw = np.stack([z, z, -r2 * sw, r2 * cw], axis=-1)
    return points, np.stack([du, dw], axis=-2)


def clifford_torus(*, r1=1.0, r2=1.0, nu=64, nv=64) -> Sampled:
    """Clifford torus surface in R^4 (k=2, n=4) on a closed nu x nv grid (MODEL.md, "Geometry").
    It lies on the 3-sphere of radius sqrt(r1^2 + r2^2)."""
    r1, r2 = real_number(r1, "r1", lo=0.0, lo_open=True), real_number(r2, "r2", lo=0.0, lo_open=True)
    nu, nv = integer(nu, "nu", 3), integer(nv, "nv", 3)
    uu, vv = _grid(np.arange(nu) * (TWO_PI / nu), np.arange(nv) * (TWO_PI / nv))
    points, derivs = clifford_torus_map(uu, vv, r1, r2)
    return _surface(points, derivs, uu, vv, nu, nv)


# ------------------------------------------------------------------------------------------------
# ordinary torus and bumpy torus in R^3


def _check_torus_radii(R, r, amplitude=0.0):
    R, r = real_number(R, "R", lo=0.0, lo_open=True), real_number(r, "r", lo=0.0, lo_open=True)
    if R <= r * (1.0 + abs(amplitude)):
        raise ValueError(
            f"major radius R={R:g} must exceed the largest minor radius {r * (1 + abs(amplitude)):g} "
            "(otherwise the torus intersects itself)"
        )
    return R, r


def bumpy_torus_map(u, v, R=1.5, r=0.75, bumps=(8, 4), amplitude=0.1):
    """Torus with minor radius rho(u, v) = r (1 + amplitude cos(m u) cos(q v)), (m, q) = bumps
    (Illustration 3; MODEL.md, "Geometry"): p = ((R + rho cos v) cos u, (R + rho cos v) sin u,
    rho sin v). u runs around the central circle, v around the tube; du x dv points outward.
    amplitude = 0 gives the ordinary torus. Returns points (..., 3), derivatives (..., 2, 3)."""
    u = np.asarray(u, np.float64)
    v = np.asarray(v, np.float64)
    u, v = np.broadcast_arrays(u, v)
    m, q = bumps
    cu, su, cv, sv = np.cos(u), np.sin(u), np.cos(v), np.sin(v)
    if amplitude:
        cmu, smu, cqv, sqv = np.cos(m * u), np.sin(m * u), np.cos(q * v), np.sin(q * v)
        rho = r * (1.0 + amplitude * cmu * cqv)
        rho_u = -r * amplitude * m * smu * cqv
        rho_v = -r * amplitude * q * cmu * sqv
    else:
        rho = np.full_like(u, r)
        rho_u = rho_v = np.zeros_like(u)
    radial = np.stack([cv * cu, cv * su, sv], axis=-1)  # unit vector from the tube centre
    ring = R + rho * cv
    points = np.stack([ring * cu, ring * su, rho * sv], axis=-1)
    around = np.stack([-su, cu, np.zeros_like(u)], axis=-1)
    dradial_dv = np.stack([-sv * cu, -sv * su, cv], axis=-1)
    du = rho_u[..., None] * radial + ring[..., None] * around
    dv = rho_v[..., None] * radial + rho[..., None] * dradial_dv
    return points, np.stack([du, dv], axis=-2)


def torus3_map(u, v, R=1.5, r=0.75):
    """Ordinary torus ((R + r cos v) cos u, (R + r cos v) sin u, r sin v) and its derivatives
    (MODEL.md, "Geometry"); du x dv is the outward normal."""
    return bumpy_torus_map(u, v, R, r, (0, 0), 0.0)


def torus3(*, R=1.5, r=0.75, nu=64, nv=32) -> Sampled:
    """Ordinary torus in R^3 (k=2, n=3), closed nu x nv grid, faces wound so du x dv (outward)
    is the face normal (MODEL.md, "Geometry"). Defaults are the paper's radii 1.5 and 0.75."""
    R, r = _check_torus_radii(R, r)
    nu, nv = integer(nu, "nu", 3), integer(nv, "nv", 3)
    uu, vv = _grid(np.arange(nu) * (TWO_PI / nu), np.arange(nv) * (TWO_PI / nv))
    points, derivs = torus3_map(uu, vv, R, r)
    return _surface(points, derivs, uu, vv, nu, nv)


def bumpy_torus(*, R=1.5, r=0.75, bumps=(8, 4), amplitude=0.1, nu=128, nv=64) -> Sampled:
    """Illustration 3's bumpy torus (k=2, n=3): see :func:`bumpy_torus_map`. bumps are the
    integer bump counts around u and v (periodic, so the surface closes); |amplitude| < 1 and
    R > r (1 + |amplitude|) (MODEL.md, "Geometry")."""
    if len(tuple(bumps)) != 2 or not all(isinstance(b, Integral) and not isinstance(b, bool) and b >= 0 for b in bumps):
        raise ValueError(f"bumps must be two non-negative integers, got {bumps!r}")
    amplitude = real_number(amplitude, "amplitude", lo=-1.0, lo_open=True, hi=1.0, hi_open=True)
    R, r = _check_torus_radii(R, r, amplitude)
    nu, nv = integer(nu, "nu", 3), integer(nv, "nv", 3)
    uu, vv = _grid(np.arange(nu) * (TWO_PI / nu), np.arange(nv) * (TWO_PI / nv))
    points, derivs = bumpy_torus_map(uu, vv, R, r, tuple(int(b) for b in bumps), float(amplitude))
    return _surface(points, derivs, uu, vv, nu, nv)


# ------------------------------------------------------------------------------------------------
# curves wound on a torus


def winding_fraction(winding) -> Fraction:
    """The slope A = a / b of w = A u as a reduced Fraction with b > 0 (MODEL.md, "Geometry").
    Accepts a pair of integers (a, b), a Fraction, an int or a float; floats (and Fractions with
    large denominators) are converted with ``Fraction(A).limit_denominator(64)``."""
    if isinstance(winding, (tuple, list)):
        if len(winding) != 2 or not all(isinstance(x, Integral) and not isinstance(x, bool) for x in winding):
            raise ValueError(f"winding pair must be two integers (a, b), got {winding!r}")
        a, b = int(winding[0]), int(winding[1])
        if b == 0:
            raise ValueError("winding denominator b must not be 0")
        return Fraction(a, b)
    if isinstance(winding, bool) or not isinstance(winding, (Real, Fraction)):
        raise ValueError(f"winding must be (a, b) integers, a Fraction or a number, got {winding!r}")
    if not np.isfinite(float(winding)):
        raise ValueError(f"winding must be finite, got {winding!r}")
    return Fraction(winding).limit_denominator(64)


def torus_curve(*, dimension=4, winding=(3, 2), samples=None, r1=1.0, r2=1.0, R=1.5, r=0.75) -> Sampled:
    """Closed curve w = A u wound on a torus (k=1; MODEL.md, "Geometry"), A = a/b from
    :func:`winding_fraction`, u in [0, 2 pi b). dimension=4: on the Clifford torus (r1, r2);
    dimension=3: on the ordinary torus (R, r) with w the tube angle. ``samples`` points in total
    (default 64 * max(|a|, b, 1)); cyclic=True and the end point (u = 2 pi b) is not duplicated.
    Derivatives are d/du = T_u + A T_w."""
    if dimension not in (3, 4) or isinstance(dimension, bool):
        raise ValueError(f"dimension must be 3 or 4, got {dimension!r}")
    A = winding_fraction(winding)
    a, b = A.numerator, A.denominator
    if samples is None:
        samples = 64 * max(abs(a), b, 1)
    samples = integer(samples, "samples", 3)
    u = np.arange(samples) * (TWO_PI * b / samples)
    points, derivs = _curve_on_torus(u, float(A), dimension, r1, r2, R, r)
    return Sampled(
        points=points,
        derivatives=derivs,
        params=u[:, None],
        counts=np.array([samples], dtype=np.int32),
        cyclic=True,
    )


def _curve_on_torus(u, A, dimension, r1, r2, R, r):
    u = np.asarray(u, np.float64)
    if dimension == 4:
        r1, r2 = real_number(r1, "r1", lo=0.0, lo_open=True), real_number(r2, "r2", lo=0.0, lo_open=True)
        p, d = clifford_torus_map(u, A * u, r1, r2)
    else:
        R, r = _check_torus_radii(R, r)
        p, d = torus3_map(u, A * u, R, r)
    return p, (d[..., 0, :] + A * d[..., 1, :])[..., None, :]


def torus_curve_map(u, *, dimension=4, winding=(3, 2), r1=1.0, r2=1.0, R=1.5, r=0.75):
    """Points (..., n) and derivatives (..., 1, n) of :func:`torus_curve` at arbitrary u."""
    return _curve_on_torus(u, float(winding_fraction(winding)), dimension, r1, r2, R, r)


# ------------------------------------------------------------------------------------------------
# satin ball: sphere and meridian fibres (Illustration 2)


def sphere_map(u, v, radius=1.0):
    """Sphere radius * (cos v cos u, cos v sin u, sin v): u = longitude, v = latitude in
    [-pi/2, pi/2] (north pole at v = pi/2). du x dv points outward; du vanishes at the poles
    (MODEL.md, "Geometry": the meridian field is singular there)."""
    return bumpy_torus_map(u, v, 0.0, radius, (0, 0), 0.0)


def sphere_normal(points, centre=(0.0, 0.0, 0.0)):
    """Outward unit normals (N, 3) of a sphere centred at ``centre`` (MODEL.md, eq. 6 needs them
    for conditioning fibres). Raises ValueError for a point at the centre."""
    p = np.asarray(points, np.float64) - np.asarray(centre, np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {p.shape}")
    norm = np.linalg.norm(p, axis=1, keepdims=True)
    if np.any(norm == 0) or not np.all(np.isfinite(norm)):
        raise ValueError("sphere_normal: a point lies at the centre or is not finite")
    return p / norm


def satin_sphere(*, radius=1.0, nu=64, nv=32) -> Sampled:
    """The satin ball's sphere (k=2, n=3; Illustration 2, MODEL.md "Geometry"). nu longitudes,
    nv latitude bands: nu * (nv - 1) ring vertices plus a single vertex per pole (index 0 = south
    pole, last = north pole), nu * (nv - 2) quads and 2 nu pole-fan triangles. The poles are
    flagged in ``poles``; their derivatives are those of u = 0 (du = 0 there)."""
    radius = real_number(radius, "radius", lo=0.0, lo_open=True)
    nu, nv = integer(nu, "nu", 3), integer(nv, "nv", 3)
    rings = nv - 1
    lon = np.arange(nu) * (TWO_PI / nu)
    lat = -0.5 * np.pi + np.pi * np.arange(1, nv) / nv
    # ring vertices ordered ring-major: index 1 + ring * nu + i
    vv, uu = _grid(lat, lon)
    uu_all = np.concatenate([[0.0], uu, [0.0]])
    vv_all = np.concatenate([[-0.5 * np.pi], vv, [0.5 * np.pi]])
    points, derivs = sphere_map(uu_all, vv_all, radius)
    points[0] = (0.0, 0.0, -radius)  # exact poles
    points[-1] = (0.0, 0.0, radius)
    derivs[[0, -1], 0, :] = 0.0  # d/du vanishes exactly at the poles
    N = len(points)
    south, north = 0, N - 1

    # quads between ring r and r + 1 (counter-clockwise in (u, v): du x dv outward)
    rr, ii = np.meshgrid(np.arange(rings - 1), np.arange(nu), indexing="ij")
    rr, ii = rr.ravel(), ii.ravel()
    i1 = (ii + 1) % nu
    quad = np.stack([1 + rr * nu + ii, 1 + rr * nu + i1, 1 + (rr + 1) * nu + i1, 1 + (rr + 1) * nu + ii], axis=1)
    quad_uv_u = np.stack([ii, ii + 1, ii + 1, ii], axis=1) / nu
    quad_uv_v = np.stack([rr + 1, rr + 1, rr + 2, rr + 2], axis=1) / nv
    i = np.arange(nu)
    south_tri = np.stack([np.full(nu, south), 1 + (i + 1) % nu, 1 + i], axis=1)
    south_u = np.stack([(i + 0.5) / nu, (i + 1) / nu, i / nu], axis=1)
    south_v = np.tile([0.0, 1.0 / nv, 1.0 / nv], (nu, 1))
    top = 1 + (rings - 1) * nu
    north_tri = np.stack([top + i, top + (i + 1) % nu, np.full(nu, north)], axis=1)
    north_u = np.stack([i / nu, (i + 1) / nu, (i + 0.5) / nu], axis=1)
    north_v = np.tile([(nv - 1) / nv, (nv - 1) / nv, 1.0], (nu, 1))

    loops = np.concatenate([south_tri.ravel(), quad.ravel(), north_tri.ravel()]).astype(np.int32)
    totals = np.concatenate([np.full(nu, 3), np.full(len(quad), 4), np.full(nu, 3)]).astype(np.int32)
    uv = np.stack(
        [
            np.concatenate([south_u.ravel(), quad_uv_u.ravel(), north_u.ravel()]),
            np.concatenate([south_v.ravel(), quad_uv_v.ravel(), north_v.ravel()]),
        ],
        axis=1,
    ).astype(np.float32)
    poles = np.zeros(N, dtype=bool)
    poles[[south, north]] = True
    return Sampled(
        points=points,
        derivatives=derivs,
        params=np.stack([uu_all, vv_all], axis=1),
        loops=loops,
        loop_totals=totals,
        uv=uv,
        poles=poles,
    )


def meridian_field(sphere_or_params, *, tol=1e-9):
    """Unit north-pointing meridian tangent d/dv (= -d/dtheta for the polar angle theta) of the
    satin ball (Illustration 2; MODEL.md "Geometry"), from a :class:`Sampled` sphere or an (N, 2)
    array of (longitude u, latitude v). Returns (field (N, 3), singular (N,) bool): the field is
    singular at the poles (|cos v| <= tol or the sphere's ``poles`` mask), where the returned vector
    is the finite unit limit along the meridian of longitude u. The sign is immaterial to the
    illumination model (it depends on the tangent line only)."""
    poles = None
    if isinstance(sphere_or_params, Sampled):
        params = sphere_or_params.params
        poles = sphere_or_params.poles
    else:
        params = np.asarray(sphere_or_params, np.float64)
    if params.ndim != 2 or params.shape[1] != 2:
        raise ValueError(f"meridian_field needs (N, 2) parameters (longitude, latitude), got {params.shape}")
    u, v = params[:, 0], params[:, 1]
    field = np.stack([-np.sin(v) * np.cos(u), -np.sin(v) * np.sin(u), np.cos(v)], axis=1)
    field /= np.linalg.norm(field, axis=1, keepdims=True)
    singular = np.abs(np.cos(v)) <= tol
    if poles is not None:
        singular = singular | poles
    return field, singular


def satin_fibres(*, radius=1.0, meridians=64, samples=33, pole_gap=0.0) -> Sampled:
    """Satin fibres (k=1, n=3): ``meridians`` strands of ``samples`` points lying on the sphere
    along meridians from south to north (Illustration 2 A/C/D; MODEL.md "Geometry"). pole_gap
    (radians of latitude, in [0, pi/2)) leaves the poles out; with 0 the strands start and end at
    the poles, which are flagged in ``poles``. params (N, 1) hold the latitude; the derivatives
    d/dv are finite everywhere (each strand is a smooth great half-circle). Outward surface
    normals: :func:`sphere_normal`."""
    radius = real_number(radius, "radius", lo=0.0, lo_open=True)
    meridians = integer(meridians, "meridians", 1)
    samples = integer(samples, "samples", 2)
    pole_gap = real_number(pole_gap, "pole_gap", lo=0.0, hi=0.5 * np.pi, hi_open=True)
    lon = np.arange(meridians) * (TWO_PI / meridians)
    lat = np.linspace(-0.5 * np.pi + pole_gap, 0.5 * np.pi - pole_gap, samples)
    uu, vv = _grid(lon, lat)
    points, derivs = sphere_map(uu, vv, radius)
    poles = np.abs(np.cos(vv)) <= 1e-12
    return Sampled(
        points=points,
        derivatives=derivs[:, 1:2, :],
        params=vv[:, None],
        counts=np.full(meridians, samples, dtype=np.int32),
        cyclic=False,
        poles=poles,
    )


# ------------------------------------------------------------------------------------------------
# normals


def surface_normals(sampled: Sampled, *, tol=1e-12):
    """Per-vertex unit normals (N, 3) of a surface in R^3 from du x dv (outward for this module's
    generators; MODEL.md eq. 1 special case and eq. 6). Returns (normals, degenerate): where
    |du x dv| <= tol |du| |dv|, where |du| |dv| is negligible against its largest value, or at
    flagged ``poles``, the analytic normal is undefined; such
    vertices are flagged and get the area-weighted mean of their faces' normals instead (or
    (0, 0, 1) when that vanishes too)."""
    if sampled.k != 2 or sampled.n != 3:
        raise ValueError(f"surface_normals needs a surface in 3-space, got k={sampled.k}, n={sampled.n}")
    du, dv = sampled.derivatives[:, 0, :], sampled.derivatives[:, 1, :]
    cross = np.cross(du, dv)
    norm = np.linalg.norm(cross, axis=1)
    scale = np.linalg.norm(du, axis=1) * np.linalg.norm(dv, axis=1)
    degenerate = ~(norm > tol * scale) | ~(scale > tol * max(float(scale.max(initial=0.0)), 1e-300))
    if sampled.poles is not None:
        degenerate |= sampled.poles
    normals = np.divide(cross, norm[:, None], out=np.zeros_like(cross), where=~degenerate[:, None])
    if np.any(degenerate):
        fallback = np.zeros_like(cross)
        if sampled.loops is not None:
            tri = triangulate_polygons(sampled.loops, sampled.loop_totals)
            p = sampled.points
            face_n = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
            for c in range(3):
                np.add.at(fallback, tri[:, c], face_n)
        fb = fallback[degenerate]
        fb_norm = np.linalg.norm(fb, axis=1, keepdims=True)
        fb = np.where(fb_norm > 0, fb / np.where(fb_norm > 0, fb_norm, 1.0), np.array([0.0, 0.0, 1.0]))
        normals[degenerate] = fb
    return normals, degenerate


# ------------------------------------------------------------------------------------------------
# general formula manifolds


def parametric(formulas, *, k=None, ranges=None, resolution=64, closed=None) -> Sampled:
    """A k-manifold (k = 1 or 2) in n-space, n = len(formulas), 2 <= n <= 8, k < n, from coordinate
    formula strings in u (and v for k = 2) compiled by :mod:`formula` (MODEL.md, "Geometry").
    Derivatives are exact, by forward-mode automatic differentiation in the formula evaluator.
    ranges: k pairs (lo, hi), default (0, 2 pi); resolution: int or k ints (samples per
    parameter); closed: k bools, default False. A closed parameter is sampled without its end
    point and its topology wraps; the formulas must then agree at lo and hi (checked).
    k defaults to 2 when any formula uses v, else 1."""
    if isinstance(formulas, str) or not hasattr(formulas, "__len__"):
        raise ValueError("formulas must be a sequence of formula strings, one per coordinate")
    n = len(formulas)
    if not 2 <= n <= 8:
        raise ValueError(f"parametric needs 2 to 8 coordinate formulas, got {n}")
    compiled = [compile_formula(f, ("u", "v")) for f in formulas]
    k = _formula_k(compiled, k, n)
    ranges, res, closed = _parametric_sampling(k, ranges, resolution, closed)
    axes = [lo + (hi - lo) * np.arange(m) / (m if c else m - 1) for (lo, hi), m, c in zip(ranges, res, closed)]
    uu, vv = (axes[0], np.zeros_like(axes[0])) if k == 1 else _grid(axes[0], axes[1])
    points, derivs = _evaluate_all(compiled, uu, vv, k)
    _check_closed(compiled, k, axes, ranges, closed, float(np.abs(points).max()))
    if k == 1:
        return Sampled(
            points=points,
            derivatives=derivs,
            params=uu[:, None],
            counts=np.array([len(uu)], dtype=np.int32),
            cyclic=closed[0],
        )
    return _surface(points, derivs, uu, vv, res[0], res[1], closed[0], closed[1])


def _formula_k(compiled, k, n):
    """The manifold dimension: 1 or 2, below n; by default 2 when any formula uses v."""
    uses_v = any("v" in f.variables_used for f in compiled)
    if k is None:
        k = 2 if uses_v else 1
    if k not in (1, 2) or isinstance(k, bool):
        raise ValueError(f"k must be 1 or 2, got {k!r}")
    if k >= n:
        raise ValueError(f"k={k} must be less than n={n}")
    if k == 1 and uses_v:
        bad = next(f.text for f in compiled if "v" in f.variables_used)
        raise ValueError(f"formula {bad!r} uses v, but a curve (k=1) has only u")
    return k


def _parametric_sampling(k, ranges, resolution, closed):
    """:func:`parametric`'s ranges, resolution and closed flags, one per parameter, checked."""
    if ranges is None:
        ranges = [(0.0, TWO_PI)] * k
    ranges = [tuple(map(float, r)) for r in ranges]
    if len(ranges) != k or any(len(r) != 2 for r in ranges):
        raise ValueError(f"ranges must be {k} pairs (lo, hi)")
    for lo, hi in ranges:
        if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
            raise ValueError(f"range ({lo}, {hi}) must be finite with hi > lo")
    if isinstance(resolution, Integral):
        resolution = (resolution,) * k
    resolution = tuple(resolution)
    if len(resolution) != k:
        raise ValueError(f"resolution must be an int or {k} ints")
    res = tuple(integer(r, "resolution", 3) for r in resolution)
    if closed is None:
        closed = (False,) * k
    elif isinstance(closed, bool):
        closed = (closed,) * k
    closed = tuple(bool(c) for c in closed)
    if len(closed) != k:
        raise ValueError(f"closed must be a bool or {k} bools")
    return ranges, res, closed


def _check_closed(compiled, k, axes, ranges, closed, largest):
    """A closed parameter's formulas must agree at its lo and hi (within 1e-6 of the largest
    coordinate, at least 1)."""
    for axis, ((lo, hi), c) in enumerate(zip(ranges, closed)):
        if not c:
            continue
        other = axes[1 - axis] if k == 2 else np.zeros(1)
        a_u, a_v = (np.full_like(other, lo), other) if axis == 0 else (other, np.full_like(other, lo))
        b_u, b_v = (np.full_like(other, hi), other) if axis == 0 else (other, np.full_like(other, hi))
        pa, _ = _evaluate_all(compiled, a_u, a_v, k)
        pb, _ = _evaluate_all(compiled, b_u, b_v, k)
        if not np.allclose(pa, pb, rtol=0.0, atol=1e-6 * max(1.0, largest)):
            name = "uv"[axis]
            raise ValueError(f"closed={closed}: the formulas differ at {name}={lo:g} and {name}={hi:g}")


def _evaluate_all(compiled, uu, vv, k):
    values, du, dv = zip(*(f.evaluate(uu, vv) for f in compiled))
    points = np.stack(values, axis=1)
    derivs = np.stack([np.stack(du, axis=1), np.stack(dv, axis=1)][:k], axis=1)
    bad = ~np.all(np.isfinite(points), axis=1) | ~np.all(np.isfinite(derivs), axis=(1, 2))
    if np.any(bad):
        idx = int(np.flatnonzero(bad)[0])
        where = f"u={uu[idx]:g}" + (f", v={vv[idx]:g}" if k == 2 else "")
        raise ValueError(f"the formulas or their derivatives are not finite at {where} ({int(bad.sum())} samples)")
    return points, derivs
