"""Parametric generators for the manifolds of the paper's figures (MODEL.md, "Geometry of the paper's
figures"): the Clifford torus in R^4, the ordinary torus in R^3, curves wound on either torus
(w = A u), the satin-ball sphere with its meridian fibre field (Illustration 2), the bumpy torus
(Illustration 3), and the vertex normals of a surface in R^3; general formula-defined k-manifolds
in n-space are :mod:`formula_manifolds`' :func:`parametric`, re-exported here. Every generator
returns a :class:`sampled.Sampled` (also re-exported): positions, ANALYTIC derivatives with respect
to the parameters (not normalised; their rows span the tangent space T that
``model.diffuse``/``model.specular`` need after orthonormalisation), parameter values and, for
surfaces, Blender-style polygon topology (``loops`` = vertex index per face corner, ``loop_totals``
= corners per face, 3 or 4, faces stored consecutively) with per-corner UVs in [0, 1] (the corner at
a periodic seam gets 1, not 0), or for curves the points per strand (``counts``). Closed surfaces
never duplicate seam vertices and every edge is shared by exactly two faces; faces are wound so that
du x dv (the outward normal for the surfaces in R^3) follows the right-hand rule on the corner
order. The underlying maps (``*_map`` functions returning points and derivatives at arbitrary
parameter arrays) are public so that callers and tests can evaluate them anywhere.
"""

from __future__ import annotations

from fractions import Fraction
from numbers import Integral, Real

import numpy as np

from .arrays import integer, real_number
from .formula_manifolds import parametric
from .frames import triangulate_polygons
from .sampled import TWO_PI, Sampled, grid, grid_surface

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
    uu, vv = grid(np.arange(nu) * (TWO_PI / nu), np.arange(nv) * (TWO_PI / nv))
    points, derivs = clifford_torus_map(uu, vv, r1, r2)
    return grid_surface(points, derivs, uu, vv, nu, nv)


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
    uu, vv = grid(np.arange(nu) * (TWO_PI / nu), np.arange(nv) * (TWO_PI / nv))
    points, derivs = torus3_map(uu, vv, R, r)
    return grid_surface(points, derivs, uu, vv, nu, nv)


def bumpy_torus(*, R=1.5, r=0.75, bumps=(8, 4), amplitude=0.1, nu=128, nv=64) -> Sampled:
    """Illustration 3's bumpy torus (k=2, n=3): see :func:`bumpy_torus_map`. bumps are the
    integer bump counts around u and v (periodic, so the surface closes); |amplitude| < 1 and
    R > r (1 + |amplitude|) (MODEL.md, "Geometry")."""
    if len(tuple(bumps)) != 2 or not all(isinstance(b, Integral) and not isinstance(b, bool) and b >= 0 for b in bumps):
        raise ValueError(f"bumps must be two non-negative integers, got {bumps!r}")
    amplitude = real_number(amplitude, "amplitude", lo=-1.0, lo_open=True, hi=1.0, hi_open=True)
    R, r = _check_torus_radii(R, r, amplitude)
    nu, nv = integer(nu, "nu", 3), integer(nv, "nv", 3)
    uu, vv = grid(np.arange(nu) * (TWO_PI / nu), np.arange(nv) * (TWO_PI / nv))
    points, derivs = bumpy_torus_map(uu, vv, R, r, tuple(int(b) for b in bumps), float(amplitude))
    return grid_surface(points, derivs, uu, vv, nu, nv)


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
    vv, uu = grid(lat, lon)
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
    uu, vv = grid(lon, lat)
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
