"""Reference-versus-bake machinery for ``benchmarks/accuracy.py`` (speed versus accuracy).

A *bake* is what Codim stores: the engine's colour at the vertices (mesh vertices, curve points, fur
strand points), which the viewport and Cycles then interpolate linearly inside each element (point
domain attributes: barycentric over the triangles of a quad split (0,1,2),(0,2,3) as Blender's fan
does, linear along each curve segment). The *reference* is the exact model evaluated in float64,
with analytic positions and frames from the parametric maps of ``codim_addon.geometry``, at dense
sample points inside those elements (a barycentric lattice per triangle, evenly spaced points per
segment). ``error`` returns the RMS and max of |reference - bake| over the RGB channels of all
samples, in units of full brightness (1/255 = 0.0039 is what an 8-bit display can show). Every
scene function returns a :class:`Case`: ``bake()`` (timed: frames + shade at the vertices, the
engine part of a bake) and ``evaluate(colours)`` (untimed: the error of those vertex colours, (rms, max, p99)).
Pure numpy plus codim_addon; no bpy.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass
from typing import Callable

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]

from codim_addon import frames, fur, geometry, model, shading  # noqa: E402

TWO_PI = 2.0 * math.pi
LSB = 1.0 / 255.0
PAPER_LIGHT = (0.7, 0.6, 0.38)
TABLE_1 = {(1, 3): 4.7635, (1, 4): 7.6737, (2, 3): 1.0, (2, 4): 2.0}
ILL1_MATERIAL = shading.Material(color=(1.0, 0.85, 0.55), k_ambient=0.05, k_diffuse=0.95, k_specular=0.0)
SATIN = dict(color=(1.0, 0.25, 0.30), k_ambient=0.1, k_diffuse=0.5, k_specular=1.0)
FUR_MATERIAL = shading.Material(color=(0.9, 0.62, 0.36), k_ambient=0.1, k_diffuse=0.9, k_specular=0.1, shininess=20.0)
WINDING = (20, 1)
CLIFFORD_R = 1.4


def unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def camera(elevation_deg, distance=12.0):
    """(light toward, eye position) in world space for a camera looking along +Y from ``elevation``
    above the XY plane, with the paper's light (0.7, 0.6, 0.38) read in camera coordinates."""
    e = math.radians(elevation_deg)
    z_c = np.array([0.0, -math.cos(e), math.sin(e)])  # toward the viewer
    y_c = np.array([0.0, math.sin(e), math.cos(e)])
    x_c = np.array([1.0, 0.0, 0.0])
    light = unit(PAPER_LIGHT[0] * x_c + PAPER_LIGHT[1] * y_c + PAPER_LIGHT[2] * z_c)
    return light, distance * z_c


def error(ref, bake):
    """(rms, max, p99) of |ref - bake| over RGB, full brightness = 1; p99 is the 99th percentile over
    samples of the largest channel error (what all but 1 % of the object stays under)."""
    d = np.abs(np.asarray(ref, np.float64)[..., :3] - np.asarray(bake, np.float64)[..., :3])
    return float(np.sqrt(np.mean(d * d))), float(d.max()), float(np.percentile(d.max(axis=-1), 99.0))


@dataclass
class Case:
    """One setting of one scene: ``bake()`` -> vertex colours (N, 4); ``evaluate(c)`` -> (rms, max, p99)."""

    points: int
    bake: Callable[[], np.ndarray]
    evaluate: Callable[[np.ndarray], tuple]
    reference_colours: Callable[[], np.ndarray] | None = None


def _lattice(m):
    """Barycentric lattice points i+j+l = m, vertices excluded: (P, 3) weights."""
    w = [(i, j, m - i - j) for i in range(m + 1) for j in range(m + 1 - i)]
    w = [x for x in w if max(x) < m]
    return np.asarray(w, np.float64) / m


# ------------------------------------------------------------------------------------------ surfaces


def surface_case(
    sampled,
    surface_map,
    uv_to_params,
    material,
    lights,
    *,
    exponent=1.0,
    view=None,
    eye=None,
    frame_kind="analytic",
    dtype=np.float64,
    normal_fn=None,
    max_tris=60000,
    lattice=4,
    seed=0,
):
    """A mesh bake of ``sampled`` (a geometry.Sampled surface) against the analytic surface.

    frame_kind 'analytic' = frames.tangent_frame of the analytic derivatives at the vertices (or
    ``normal_fn(points)`` as one normal row when given, e.g. the sphere's exact normal);
    'discrete' = frames.mesh_tangent_frames of the vertex positions (what a bake of an edited or
    imported mesh uses). dtype = float32 runs frames and shading in float32."""
    L = len(sampled.loops)
    tri_loops = frames.triangulate_polygons(np.arange(L, dtype=np.int32), sampled.loop_totals)
    tri_verts = sampled.loops[tri_loops]
    rng = np.random.default_rng(seed)
    if len(tri_loops) > max_tris:  # a seeded subset keeps the reference cost bounded
        pick = np.sort(rng.choice(len(tri_loops), max_tris, replace=False))
        tri_loops_s, tri_verts_s = tri_loops[pick], tri_verts[pick]
    else:
        tri_loops_s, tri_verts_s = tri_loops, tri_verts
    W = _lattice(lattice)
    corner_params = uv_to_params(sampled.uv.astype(np.float64))
    params = np.einsum("pb,tbk->tpk", W, corner_params[tri_loops_s]).reshape(-1, 2)
    pts = sampled.points.astype(dtype)
    derivs = sampled.derivatives.astype(dtype)
    shade_kw = dict(exponent=exponent, view=view, eye=eye)

    def bake():
        if frame_kind == "analytic":
            if normal_fn is not None:
                return shading.shade(
                    pts, normal_fn(pts)[:, None, :], material, lights, frame_is_normal=True, **shade_kw
                )
            fr, _ = frames.tangent_frame(derivs)
        else:
            fr, _ = frames.mesh_tangent_frames(pts, tri_verts)
        return shading.shade(pts, fr, material, lights, **shade_kw)

    cache = {}

    def reference():
        if "ref" not in cache:
            p, d = surface_map(params[:, 0], params[:, 1])
            if normal_fn is not None:
                c = shading.shade(p, normal_fn(p)[:, None, :], material, lights, frame_is_normal=True, **shade_kw)
            else:
                c = shading.shade(p, frames.tangent_frame(d)[0], material, lights, **shade_kw)
            cache["ref"] = c
        return cache["ref"]

    def evaluate(colours):
        c = np.asarray(colours, np.float64)
        interp = np.einsum("pb,tbc->tpc", W, c[tri_verts_s]).reshape(-1, 4)
        return error(reference(), interp)

    return Case(len(sampled.points), bake, evaluate, reference)


def torus_uv(uv):
    return TWO_PI * uv


def sphere_uv(uv):
    return np.stack([TWO_PI * uv[:, 0], math.pi * uv[:, 1] - 0.5 * math.pi], axis=1)


def sphere_normal_any(p):
    return p / np.linalg.norm(p, axis=1, keepdims=True)


# ------------------------------------------------------------------------------------------ curves


def curve_case(
    u_vertices,
    curve_map,
    material,
    lights,
    *,
    cyclic=True,
    exponent=1.0,
    view=None,
    eye=None,
    frame_kind="analytic",
    dtype=np.float64,
    surface_normal_fn=None,
    condition=False,
    per_segment=8,
    strands=None,
):
    """A curve bake: colours at parameter values ``u_vertices`` (S, m) (one row per strand; closed
    when ``cyclic``), linearly interpolated per segment, against the exact model at ``per_segment - 1``
    points inside each segment. frame_kind 'analytic' = tangent_frame of the map's derivatives,
    'discrete' = frames.polyline_tangents of the vertex positions."""
    U = np.atleast_2d(np.asarray(u_vertices, np.float64))
    S, m = U.shape
    if cyclic:
        period = (U[:, -1] - U[:, 0]) * m / (m - 1)
        U_next = np.concatenate([U[:, 1:], (U[:, :1] + period[:, None])], axis=1)
        seg_a = np.arange(m)
    else:
        U_next = U[:, 1:]
        seg_a = np.arange(m - 1)
    U_a = U[:, seg_a]
    t = np.arange(1, per_segment) / per_segment
    params = (U_a[:, :, None] * (1 - t) + U_next[:, :, None] * t).reshape(-1)
    p64, d64 = curve_map(U.reshape(-1))
    pts = p64.astype(dtype)
    derivs = d64.astype(dtype)
    counts = np.full(S, m, dtype=np.int32)
    nrm_v = None if surface_normal_fn is None else surface_normal_fn(p64).astype(dtype)
    kw = dict(exponent=exponent, view=view, eye=eye, condition=condition)

    def bake():
        if frame_kind == "analytic":
            fr, _ = frames.tangent_frame(derivs)
        else:
            fr, _ = frames.polyline_tangents(pts, counts, cyclic=cyclic)
        return shading.shade(pts, fr, material, lights, surface_normal=nrm_v, **kw)

    cache = {}

    def reference():
        if "ref" not in cache:
            p, d = curve_map(params)
            nrm = None if surface_normal_fn is None else surface_normal_fn(p)
            cache["ref"] = shading.shade(p, frames.tangent_frame(d)[0], material, lights, surface_normal=nrm, **kw)
        return cache["ref"]

    idx_a = (np.arange(S)[:, None] * m + seg_a[None, :]).reshape(-1)
    idx_b = (np.arange(S)[:, None] * m + (seg_a[None, :] + 1) % m).reshape(-1)

    def evaluate(colours):
        c = np.asarray(colours, np.float64)
        interp = c[idx_a][:, None, :] * (1 - t)[None, :, None] + c[idx_b][:, None, :] * t[None, :, None]
        return error(reference(), interp.reshape(-1, 4))

    return Case(len(pts), bake, evaluate, reference)


def wound_curve(n, samples, **kw):
    """Illustration 1's curve w = 20 u on the ordinary (n=3) or Clifford (n=4, r1 = r2 = 1.4) torus."""

    def cmap(u):
        return geometry.torus_curve_map(u, dimension=n, winding=WINDING, r1=CLIFFORD_R, r2=CLIFFORD_R)

    u = np.arange(samples) * (TWO_PI / samples)
    return curve_case(u[None, :], cmap, ILL1_MATERIAL, [ill1_light(n)], **kw)


def ill1_light(n):
    d = PAPER_LIGHT + (0.0,) * (n - 3)
    return shading.Light(color=(1.0, 1.0, 1.0), direction=tuple(unit(d)))


# ------------------------------------------------------------------------------------------ fur


def fur_roots(strands, seed=3, length=0.2, randomness=0.3, jitter_deg=12.0):
    """Illustration 3's coat on the bumpy torus: roots at seeded uniform parameters (not area-
    weighted; the error statistic does not need it), analytic outward normals, directions within
    ``jitter_deg`` of the normal, lengths length * (1 - 0.3 U)."""
    rng = np.random.default_rng(seed)
    uv = rng.random((strands, 2)) * TWO_PI
    p, d = geometry.bumpy_torus_map(uv[:, 0], uv[:, 1])
    nrm = np.cross(d[:, 0], d[:, 1])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    direction = fur.strand_directions(nrm, jitter=math.radians(jitter_deg), seed=seed)
    lengths = fur.strand_lengths(strands, length, randomness=randomness, seed=seed)
    return p, nrm, direction, lengths


def fur_case(
    roots,
    segments,
    *,
    density,
    condition=True,
    eye=None,
    light=None,
    dtype=np.float64,
    frame_kind="analytic",
    per_segment=8,
):
    """Straight strands of ``segments`` segments: colours at the strand points (coat depth from
    fur.coat_depth), linearly interpolated, against the exact model (exact h = (1 - t) H) at points
    inside each segment. frame_kind 'discrete' = polyline_tangents of the strand points."""
    p0, nrm, direction, lengths = roots
    S = len(p0)
    pts64 = fur.strand_points(p0, direction, lengths, segments)
    counts = np.full(S, segments + 1, dtype=np.int32)
    h64 = fur.coat_depth(pts64, p0, nrm, counts)
    m = segments + 1
    nrm_v = np.repeat(nrm, m, axis=0)
    tan_v = np.repeat(direction, m, axis=0)[:, None, :]
    pts, h, nrm_d, tan_d = (a.astype(dtype) for a in (pts64, h64, nrm_v, tan_v))
    lights = [shading.Light(color=(1.0, 1.0, 1.0), direction=tuple(light))]
    kw = dict(eye=tuple(eye), condition=condition, density=density)

    def bake():
        if frame_kind == "analytic":
            fr = tan_d
        else:
            fr, _ = frames.polyline_tangents(pts, counts)
        return shading.shade(pts, fr, FUR_MATERIAL, lights, surface_normal=nrm_d, height=h, **kw)

    # reference: t in (0, 1) along the whole strand, between segment points
    fine = segments * per_segment
    tt = np.arange(fine + 1) / fine
    tt = tt[(np.arange(fine + 1) % per_segment) != 0]
    H = lengths * np.einsum("ij,ij->i", direction, nrm)
    ref_p = (p0[:, None, :] + (tt[None, :, None] * lengths[:, None, None]) * direction[:, None, :]).reshape(-1, 3)
    ref_h = np.maximum(((1 - tt)[None, :] * H[:, None]).reshape(-1), 0.0)
    ref_n = np.repeat(nrm, len(tt), axis=0)
    ref_t = np.repeat(direction, len(tt), axis=0)[:, None, :]
    seg = np.floor(tt * segments).astype(np.int64)
    frac = tt * segments - seg
    ia = (np.arange(S)[:, None] * m + seg[None, :]).reshape(-1)
    fr_w = np.tile(frac, S)[:, None]
    cache = {}

    def reference():
        if "ref" not in cache:
            cache["ref"] = shading.shade(ref_p, ref_t, FUR_MATERIAL, lights, surface_normal=ref_n, height=ref_h, **kw)
        return cache["ref"]

    def evaluate(colours):
        c = np.asarray(colours, np.float64)
        interp = c[ia] * (1 - fr_w) + c[ia + 1] * fr_w
        return error(reference(), interp)

    return Case(len(pts), bake, evaluate, reference)


def exponent_table_error(k, n):
    """max |sin^p_solved - sin^p_table| * k_d over sin in [0, 1] (the compensated term's worst
    difference for Illustration 1's material), and the solved p."""
    p = model.compensation_exponent(k, n)
    s = np.linspace(0.0, 1.0, 200001)
    d = np.abs(s**p - s ** TABLE_1[(k, n)]) * ILL1_MATERIAL.k_diffuse * max(ILL1_MATERIAL.color)
    return p, float(d.max())
