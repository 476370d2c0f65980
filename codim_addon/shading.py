"""Shading entry point: colours for many points of a k-manifold in n-space under several lights.

This evaluates MODEL.md's "Putting it together" sum,
``colour = k_a C + sum_i I_i cond_i atten_i (k_d C sin^p(alpha_i) + k_s C_s clamp(S_i)^e)``,
for N points at once. :func:`plan` decides, from the material, the lights and the options, which
terms a scene actually needs (no specular work when k_s = 0, no pow when p = 1, no attenuation
without fur, no view direction unless specular or attenuation uses it), and :func:`shade` evaluates
exactly those terms. Work is done in chunks of points that fit in cache, in structure-of-arrays
scratch buffers preallocated per worker thread, with in-place ufuncs; a ThreadPoolExecutor runs chunks
on both cores (numpy releases the GIL), and the final colour matrix is written straight into the
(N, 4) output. Final RGB is clamped to [0, 1] (these are baked display colours) and alpha is 1.
The engine is numpy only and never imports bpy or mathutils.
"""

from __future__ import annotations

import concurrent.futures
import math
import numbers
import os
import queue
from dataclasses import dataclass

import numpy as np

from . import model
from .arrays import real_number

__all__ = ["Material", "Light", "Plan", "plan", "shade", "DEFAULT_CHUNK_SIZE"]

#: Points per chunk: about 20 scratch rows of this length stay inside a 4 MiB L2 in float32.
DEFAULT_CHUNK_SIZE = 32768

_SIN_FLOOR = model.SIN_FLOOR
_DIST2_FLOOR = 1e-30  # floor on |eye - p|^2, |light - p|^2 so a coincident point gives v = 0, not NaN


def _rgb(x, name: str) -> tuple[float, float, float]:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (3,):
        raise ValueError(f"{name} must be an RGB triple, got shape {a.shape}")
    if not np.isfinite(a).all() or (a < 0).any():
        raise ValueError(f"{name} must be finite and non-negative, got {tuple(a)}")
    return tuple(float(c) for c in a)


def _vec(x, name: str, n: int | None = None) -> tuple[float, ...]:
    a = np.asarray(x)
    if a.dtype.kind not in "biuf" or a.ndim != 1 or a.shape[0] < 2:
        raise ValueError(f"{name} must be a 1-D real vector of length >= 2, got {x!r}")
    a = a.astype(np.float64)
    if n is not None and a.shape[0] != n:
        raise ValueError(f"{name} has length {a.shape[0]} but the ambient dimension is n={n}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} contains non-finite values")
    return tuple(float(c) for c in a)


@dataclass(frozen=True)
class Material:
    """Base colour C, specular colour C_s and the coefficients of the shading sum (MODEL.md)."""

    color: tuple = (1.0, 1.0, 1.0)
    k_ambient: float = 0.1
    k_diffuse: float = 0.9
    k_specular: float = 0.0
    shininess: float = 20.0
    specular_color: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "color", _rgb(self.color, "Material.color"))
        object.__setattr__(self, "specular_color", _rgb(self.specular_color, "Material.specular_color"))
        for f in ("k_ambient", "k_diffuse", "k_specular", "shininess"):
            object.__setattr__(self, f, real_number(getattr(self, f), f"Material.{f}", lo=0.0))


@dataclass(frozen=True)
class Light:
    """A light of RGB ``color`` (intensity folded in): directional (``direction``, toward the light)
    or positional (``position``; per point l = normalize(position - p)). Exactly one is given."""

    color: tuple = (1.0, 1.0, 1.0)
    direction: tuple | None = None
    position: tuple | None = None

    def __post_init__(self):
        object.__setattr__(self, "color", _rgb(self.color, "Light.color"))
        if (self.direction is None) == (self.position is None):
            raise ValueError("Light needs exactly one of direction (directional) or position (positional)")
        if self.direction is not None:
            d = np.asarray(_vec(self.direction, "Light.direction"))
            norm = float(np.linalg.norm(d))
            if not norm > 0:
                raise ValueError("Light.direction must be a non-zero vector")
            object.__setattr__(self, "direction", tuple(float(c) for c in d / norm))
        else:
            object.__setattr__(self, "position", _vec(self.position, "Light.position"))

    @property
    def positional(self) -> bool:
        return self.position is not None

    @property
    def dimension(self) -> int:
        return len(self.direction if self.direction is not None else self.position)


@dataclass(frozen=True)
class Plan:
    """Which terms of the shading sum are evaluated; ``terms`` lists them in evaluation order."""

    k: int
    n: int
    ambient: bool
    diffuse: bool
    specular: bool
    compensation: bool
    condition: bool
    one_sided: bool
    attenuation: bool
    needs_view: bool
    per_point_view: bool
    per_point_light: bool
    exponent: float
    shininess: float
    lights: tuple = ()

    @property
    def terms(self) -> tuple:
        names = ("ambient", "diffuse", "compensation", "specular", "condition", "attenuation")
        return tuple(t for t in names if getattr(self, t))


def plan(
    material, lights, *, k, n, exponent=1.0, view=None, eye=None, condition=False, one_sided=False, fur=False
) -> Plan:
    """Decide which terms of MODEL.md's "Putting it together" sum (eqs. 1, 3, 5, 6, 8) are needed.

    Lights of zero colour are dropped. Specular needs k_s > 0 and a non-black C_s; compensation
    (sin^p, eq. 5) only when p != 1; conditioning (eq. 6) only when requested (``one_sided``: by the
    side of the normal, for a surface conditioned by its own normal); attenuation (eq. 8)
    only for fur (heights and density > 0). A view (``view`` direction or ``eye`` position) is
    required only when specular or attenuation uses it; giving both is an error.
    """
    if not isinstance(material, Material):
        raise ValueError(f"material must be a shading.Material, got {type(material).__name__}")
    k, n = model._check_kn(k, n)
    if isinstance(lights, Light):
        lights = (lights,)
    lights = tuple(lights)
    for i, li in enumerate(lights):
        if not isinstance(li, Light):
            raise ValueError(f"lights[{i}] must be a shading.Light, got {type(li).__name__}")
        if li.dimension != n:
            raise ValueError(f"lights[{i}] has dimension {li.dimension} but the ambient dimension is n={n}")
    p = real_number(exponent, "exponent", lo=0.0, lo_open=True)
    if view is not None and eye is not None:
        raise ValueError("give either view (a direction toward the eye) or eye (a position), not both")
    if view is not None:
        _vec(view, "view", n)
    if eye is not None:
        _vec(eye, "eye", n)
    active = tuple(li for li in lights if any(c > 0 for c in li.color))
    m = material
    diffuse = bool(active) and m.k_diffuse > 0 and any(c > 0 for c in m.color)
    specular = bool(active) and m.k_specular > 0 and any(c > 0 for c in m.specular_color)
    lit = diffuse or specular
    attenuation = bool(fur) and lit
    needs_view = specular or attenuation
    if needs_view and view is None and eye is None:
        needed = "specular" if specular else "fur attenuation"
        raise ValueError(f"{needed} needs a view direction (view=...) or an eye position (eye=...)")
    return Plan(
        k=k,
        n=n,
        ambient=m.k_ambient > 0 and any(c > 0 for c in m.color),
        diffuse=diffuse,
        specular=specular,
        compensation=diffuse and p != 1.0,
        condition=bool(condition) and lit,
        one_sided=bool(condition) and lit and bool(one_sided),
        attenuation=attenuation,
        needs_view=needs_view,
        per_point_view=needs_view and eye is not None,
        per_point_light=lit and any(li.positional for li in active),
        exponent=p,
        shininess=m.shininess,
        lights=active if lit else (),
    )


# ----------------------------------------------------------------------------- chunk kernel


class _Workspace:
    """Scratch buffers of one worker thread, allocated once for the largest chunk."""

    def __init__(self, dtype, size):
        self.dtype = dtype
        self.size = size
        self._bufs = {}

    def get(self, name, shape=()):
        b = self._bufs.get(name)
        if b is None:
            b = np.empty(tuple(shape) + (self.size,), dtype=self.dtype)
            self._bufs[name] = b
        return b

    def nbytes(self):
        return sum(b.nbytes for b in self._bufs.values())


def _dot(a, b, out, T):
    """out = a . b over axis 0 for SoA vectors a, b of shape (n, M) or constant columns (n, 1);
    T is an (n, M) scratch. Two constants give a filled row."""
    if a.shape[-1] == 1 and b.shape[-1] == 1:
        out.fill(float(np.sum(a * b)))
        return out
    np.multiply(a, b, out=T)
    _sum_rows(T, out)
    return out


def _sum_rows(T, out):
    """out = sum over axis 0 of T (n, M); explicit adds for small n are faster than add.reduce."""
    if T.shape[0] <= 4:
        np.add(T[0], T[1], out=out)
        for i in range(2, T.shape[0]):
            np.add(out, T[i], out=out)
    else:
        np.add.reduce(T, axis=0, out=out)
    return out


def _normalize(D, nrm2, T):
    """Normalise the per-point vectors D (n, M) in place: D /= sqrt(max(|D|^2, floor))."""
    _dot(D, D, nrm2, T)
    np.maximum(nrm2, _DIST2_FLOOR, out=nrm2)
    np.sqrt(nrm2, out=nrm2)
    np.divide(1.0, nrm2, out=nrm2)
    np.multiply(D, nrm2, out=D)


def _project(F, x, A, T):
    """A[j] = F[j] . x for each frame row j (F (m, n, M); x (n, M) or constant (n, 1))."""
    for j in range(F.shape[0]):
        _dot(F[j], x, A[j], T)


def _normal_norm2(F, x, A, out, T, T2, is_normal):
    """|x_N|^2 from the projections A = F x (eq. 1): sum_j A_j^2 for normal rows, or the squared norm
    of the explicit residual x - sum_j A_j F_j for tangent rows (never 1 - |x_T|^2); clipped to <= 1.
    T, T2 are (n, M) scratch."""
    if is_normal:
        np.multiply(A[0], A[0], out=out)
        for j in range(1, A.shape[0]):
            np.multiply(A[j], A[j], out=T[0])
            np.add(out, T[0], out=out)
    else:
        np.multiply(F[0], A[0], out=T)
        for j in range(1, F.shape[0]):
            np.multiply(F[j], A[j], out=T2)
            np.add(T, T2, out=T)
        np.subtract(x, T, out=T)
        np.multiply(T, T, out=T)
        _sum_rows(T, out)
    np.minimum(out, 1.0, out=out)
    return out


class _Job:
    """Everything a chunk needs: validated inputs, plan, constants."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


def _chunk(job, ws, s, e):
    """Shade points s..e-1 into job.out[s:e] using the scratch buffers of ``ws``."""
    M = e - s
    dt = job.dtype
    pl = job.plan
    n, m = job.n, job.m
    is_normal = job.frame_is_normal
    one = dt.type(1)

    def buf(name, shape=()):
        return ws.get(name, shape)[..., :M]

    X = buf("X", (job.ncol,))
    X[0].fill(one)
    if pl.diffuse or pl.specular:
        T, T2 = buf("T", (n,)), buf("T2", (n,))
        F = buf("F", (m, n))
        np.copyto(F, job.frame[s:e].transpose(1, 2, 0))
        P = None
        if pl.per_point_light:
            P = buf("P", (n,))
            np.copyto(P, job.points[s:e].T)
        NS = None
        if pl.condition or pl.attenuation:
            NS = buf("NS", (n,))
            np.copyto(NS, job.normal[s:e].T)
        # --- per-chunk view quantities, shared by all lights
        v = None
        if pl.needs_view:
            if pl.per_point_view:
                v = buf("V", (n,))
                # eye - p straight from the (M, n) points: the transpose is fused into the subtraction
                np.subtract(job.eye, job.points[s:e].T if P is None else P, out=v)
                _normalize(v, buf("vnorm"), T)
            else:
                v = job.view
        if pl.specular:
            B = buf("B", (m,))
            _project(F, v, B, T)
            vN2 = _normal_norm2(F, v, B, buf("vN2"), T, T2, is_normal)
        if pl.attenuation:
            hl = buf("H")
            hsrc = job.height[s:e]
            if hsrc.dtype != dt:  # cast first, so the checks see the values actually used
                np.copyto(hl, hsrc)
                hsrc = hl
            hmin, hmax = np.min(hsrc), np.max(hsrc)
            if not (np.isfinite(hmin) and np.isfinite(hmax)):
                raise ValueError(f"height contains non-finite values (NaN or inf) near points {s}..{e - 1}")
            if hmin < 0:
                raise ValueError(f"height must be >= 0 (coat thickness above the point) near points {s}..{e - 1}")
            np.multiply(hsrc, job.log_keep, out=hl)  # h * log(1 - rho) <= 0
            inv_so = _dot(NS, v, buf("inv_so"), T)  # 1 / max(|n . v|, floor)
            np.absolute(inv_so, out=inv_so)
            np.maximum(inv_so, _SIN_FLOOR, out=inv_so)
            np.divide(one, inv_so, out=inv_so)
        A = buf("A", (m,))
        lN2 = buf("lN2")
        w = buf("w")
        weighted = pl.condition or pl.attenuation
        row = 1
        for li, lconst in zip(pl.lights, job.light_cols):
            if li.positional:
                lv = buf("L", (n,))
                np.subtract(lconst, P, out=lv)
                _normalize(lv, buf("lnorm"), T)
            else:
                lv = lconst
            _project(F, lv, A, T)
            _normal_norm2(F, lv, A, lN2, T, T2, is_normal)
            if weighted:
                nl = _dot(NS, lv, w, T)
                if pl.attenuation:  # eq. 8: exp(h log(1 - rho) (1/sin_in + 1/sin_out))
                    att = buf("att")
                    np.absolute(nl, out=att)
                    np.maximum(att, _SIN_FLOOR, out=att)
                    np.divide(one, att, out=att)
                    np.add(att, inv_so, out=att)
                    np.multiply(att, hl, out=att)
                    np.exp(att, out=att)
                if pl.one_sided:  # a surface conditioned by its own normal: its lit side only
                    np.heaviside(nl, 0.0, out=w)
                elif pl.condition:  # eq. 6: clamp(n . l)
                    np.maximum(nl, 0.0, out=w)
                    if pl.attenuation:
                        np.multiply(w, att, out=w)
                else:
                    np.copyto(w, att)
            if pl.diffuse:  # eq. 1, compensated by eq. 5
                D = X[row]
                if pl.compensation:
                    np.log(lN2, out=D)  # lN2 = 0 -> -inf -> exp(-inf) = 0
                    np.multiply(D, dt.type(0.5 * pl.exponent), out=D)
                    np.exp(D, out=D)
                else:
                    np.sqrt(lN2, out=D)
                if weighted:
                    np.multiply(D, w, out=D)
                row += 1
            if pl.specular:  # eq. 3: S = |l_N||v_N| - l_T . v_T, clamp(S)^e
                Sp = X[row]
                ab = T2[0]
                if m == 1:
                    np.multiply(A[0], B[0], out=ab)
                else:
                    np.multiply(A, B, out=T2[:m])
                    ab = _sum_rows(T2[:m], buf("ab"))
                if is_normal:  # l_T . v_T = l . v - l_N . v_N
                    lvdot = _dot(lv, v, buf("lvdot"), T)
                    np.subtract(lvdot, ab, out=ab)
                np.multiply(lN2, vN2, out=Sp)
                np.sqrt(Sp, out=Sp)
                np.subtract(Sp, ab, out=Sp)
                np.maximum(Sp, 0.0, out=Sp)
                np.minimum(Sp, 1.0, out=Sp)
                e_ = pl.shininess
                if e_ == 0.0:
                    Sp.fill(one)
                elif e_ != 1.0:
                    np.log(Sp, out=Sp)
                    np.multiply(Sp, dt.type(e_), out=Sp)
                    np.exp(Sp, out=Sp)
                if weighted:
                    np.multiply(Sp, w, out=Sp)
                row += 1
        # Every input in use reaches X, and NaN/inf propagate through these ufuncs (height was
        # checked above), so one reduction over X detects bad input; then name the culprit.
        if not np.isfinite(np.sum(X[1:])):
            _raise_nonfinite(job, s, e)
    o = job.out[s:e]
    np.matmul(X.T, job.coef, out=o)
    if job.clamp:
        np.minimum(o, one, out=o)
    return M


def _raise_nonfinite(job, s, e):
    pl = job.plan
    checks = [("frame", job.frame)]
    if pl.per_point_view or pl.per_point_light:
        checks.append(("points", job.points))
    if pl.condition or pl.attenuation:
        checks.append(("surface_normal", job.normal))
    for name, arr in checks:
        if not np.isfinite(arr[s:e]).all():
            raise ValueError(f"{name} contains non-finite values (NaN or inf) near points {s}..{e - 1}")
    raise ValueError(f"non-finite shading values near points {s}..{e - 1} (inputs out of float range?)")


def _coefficients(material, pl, dtype):
    """Rows of the (ncol, 4) matrix taking [1, w d_1, w s_1, ...] to RGBA."""
    rows = [list(material.k_ambient * np.asarray(material.color)) + [1.0]] if pl.ambient else [[0.0, 0.0, 0.0, 1.0]]
    C = np.asarray(material.color)
    Cs = np.asarray(material.specular_color)
    for li in pl.lights:
        I = np.asarray(li.color)
        if pl.diffuse:
            rows.append(list(I * material.k_diffuse * C) + [0.0])
        if pl.specular:
            rows.append(list(I * material.k_specular * Cs) + [0.0])
    return np.asarray(rows, dtype=dtype)


def shade(
    points,
    frame,
    material,
    lights,
    *,
    frame_is_normal=False,
    exponent=1.0,
    view=None,
    eye=None,
    surface_normal=None,
    condition=False,
    one_sided=False,
    height=None,
    density=0.0,
    out=None,
    chunk_size=None,
    threads=None,
    progress=None,
) -> np.ndarray:
    """RGBA colours (N, 4) of MODEL.md's "Putting it together" sum (eqs. 1, 3, 5, 6, 8).

    points (N, n); frame (N, k, n) orthonormal tangent rows, or (N, c, n) orthonormal normal rows
    with ``frame_is_normal=True`` (pass the smaller space; a 2-D (N, n) frame is one row). Lights are
    :class:`Light`; ``exponent`` is the diffuse p (eq. 5, e.g. model.compensation_exponent(k, n)).
    ``view`` is one direction toward the eye (orthographic) or ``eye`` a position (per point
    v = normalize(eye - p)); needed only for specular or attenuation. ``surface_normal`` (N, n) is
    the unit outward normal of the underlying surface, required for ``condition`` (eq. 6) and for
    fur attenuation (eq. 8), which runs when ``height`` (N,) (coat thickness h above the point) is
    given and ``density`` rho in [0, 1) is > 0; otherwise height and density are ignored.
    ``one_sided`` (with ``condition``) is for a surface of codimension 1 conditioned by its own
    outward normal: it is lit on the side the normal faces only, so its diffuse term becomes the
    one-sided clamp(n . l) of the paper's self-shadowed sphere (Illustration 2 B) instead of
    clamp(n . l) |n . l|.

    The result has the dtype of ``points`` (float32 or float64; integers give float64); other
    inputs are cast per chunk. RGB is clamped to [0, 1], alpha is 1. ``out`` (N, 4) of that dtype
    is written and returned. Work runs in chunks of ``chunk_size`` points (default
    DEFAULT_CHUNK_SIZE) on ``threads`` worker threads (default min(2, cpu_count));
    ``progress(done_points, total_points)`` is called from the calling thread as chunks complete.
    Finite values and heights >= 0 are checked per chunk: on ValueError ``out`` may be partly written.
    """
    pts = np.asarray(points)
    if pts.dtype.kind not in "biuf":
        raise ValueError(f"points must be a real array, got dtype {pts.dtype}")
    dtype = np.dtype(np.float32) if pts.dtype in (np.float32, np.float16) else np.dtype(np.float64)
    if pts.ndim != 2:
        raise ValueError(f"points must have shape (N, n), got shape {pts.shape}")
    N, n = pts.shape
    fr = np.asarray(frame)
    if fr.dtype.kind not in "biuf":
        raise ValueError(f"frame must be a real array, got dtype {fr.dtype}")
    if fr.ndim == 2:
        fr = fr[:, None, :]
    if fr.ndim != 3 or fr.shape[0] != N or fr.shape[2] != n:
        raise ValueError(f"frame must have shape (N, rows, n) = ({N}, rows, {n}), got shape {np.shape(frame)}")
    m = fr.shape[1]
    if not 1 <= m < n:
        raise ValueError(f"frame must have 1 <= rows < n, got {m} rows in R^{n}")
    k = n - m if frame_is_normal else m
    fur = height is not None and real_number(density, "density", lo=0.0, hi=1.0, hi_open=True) > 0
    pl = plan(
        material,
        lights,
        k=k,
        n=n,
        exponent=exponent,
        view=view,
        eye=eye,
        condition=condition,
        one_sided=one_sided,
        fur=fur,
    )
    nrm = None
    if condition or fur:
        if surface_normal is None:
            raise ValueError("conditioning and fur attenuation need surface_normal (N, n)")
        nrm = np.asarray(surface_normal)
        if nrm.dtype.kind not in "biuf" or nrm.shape != (N, n):
            raise ValueError(f"surface_normal must have shape ({N}, {n}), got shape {nrm.shape}")
    h = None
    log_keep = 0.0
    if fur:
        h = np.asarray(height)
        if h.dtype.kind not in "biuf" or h.shape != (N,):
            raise ValueError(f"height must have shape ({N},), got shape {h.shape}")
        log_keep = dtype.type(math.log1p(-float(density)))
    vdir = None
    if view is not None:
        vv = np.asarray(_vec(view, "view", n))
        nv = float(np.linalg.norm(vv))
        if not nv > 0:
            raise ValueError("view must be a non-zero direction")
        vdir = tuple(float(c) for c in vv / nv)
    eyep = _vec(eye, "eye", n) if eye is not None else None
    if out is None:
        out = np.empty((N, 4), dtype=dtype)
    else:
        if not isinstance(out, np.ndarray) or out.shape != (N, 4) or out.dtype != dtype:
            raise ValueError(f"out must be an ndarray of shape ({N}, 4) and dtype {dtype}")
        if not out.flags.writeable:
            raise ValueError("out must be writeable")
    if chunk_size is None:
        chunk_size = DEFAULT_CHUNK_SIZE
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, numbers.Integral) or chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    if threads is None:
        threads = min(2, os.cpu_count() or 1)
    if isinstance(threads, bool) or not isinstance(threads, numbers.Integral) or threads < 1:
        raise ValueError(f"threads must be a positive integer, got {threads!r}")
    if N == 0:
        return out
    chunk = int(min(chunk_size, N))
    coef = _coefficients(material, pl, dtype)

    def col(x):
        return None if x is None else np.asarray(x, dtype=dtype)[:, None]

    job = _Job(
        dtype=dtype,
        plan=pl,
        n=n,
        m=m,
        frame_is_normal=bool(frame_is_normal),
        points=pts,
        frame=fr,
        normal=nrm,
        height=h,
        log_keep=log_keep,
        view=col(vdir),
        eye=col(eyep),
        out=out,
        coef=coef,
        ncol=coef.shape[0],
        clamp=bool(coef[:, :3].sum(axis=0).max() > 1.0 - 1e-3),
        light_cols=[col(li.position if li.positional else li.direction) for li in pl.lights],
    )
    starts = list(range(0, N, chunk))
    nthreads = int(min(threads, len(starts)))
    pool = queue.SimpleQueue()
    for _ in range(nthreads):
        pool.put(_Workspace(dtype, chunk))

    def run(s):
        ws = pool.get()
        try:
            with np.errstate(all="ignore"):
                return _chunk(job, ws, s, min(s + chunk, N))
        finally:
            pool.put(ws)

    done = 0
    if nthreads == 1:
        for s in starts:
            done += run(s)
            if progress is not None:
                progress(done, N)
        return out
    with concurrent.futures.ThreadPoolExecutor(max_workers=nthreads) as ex:
        futures = [ex.submit(run, s) for s in starts]
        try:
            for f in concurrent.futures.as_completed(futures):
                done += f.result()
                if progress is not None:
                    progress(done, N)
        except BaseException:
            for f in futures:
                f.cancel()
            raise
    return out
