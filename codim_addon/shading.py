"""Shading entry point: colours for many points of a k-manifold in n-space under several lights.

This evaluates MODEL.md's "Putting it together" sum,
``colour = k_a C + sum_i I_i cond_i atten_i (k_d C sin^p(alpha_i) + k_s C_s clamp(S_i)^e)``,
for N points at once. :func:`plan` decides, from the material, the lights and the options, which
terms a scene actually needs (no specular work when k_s = 0, no pow when p = 1, no attenuation
without fur, no view direction unless specular or attenuation uses it), and :func:`shade` evaluates
exactly those terms after checking its inputs; ``kernel`` does the work, in chunks on both
cores, written straight into the (N, 4) output. Final RGB is clamped to [0, 1] (these are baked
display colours) and alpha is 1. The engine is numpy only and never imports bpy or mathutils.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from . import kernel, model
from .arrays import integer, real_number

__all__ = ["Material", "Light", "Plan", "plan", "shade", "DEFAULT_CHUNK_SIZE"]

#: Points per chunk: about 20 scratch rows of this length stay inside a 4 MiB L2 in float32.
DEFAULT_CHUNK_SIZE = 32768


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
    pts, fr = _points_and_frame(points, frame)
    N, n = pts.shape
    m = fr.shape[1]
    fur = height is not None and real_number(density, "density", lo=0.0, hi=1.0, hi_open=True) > 0
    k = n - m if frame_is_normal else m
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
    dtype = np.dtype(np.float32) if pts.dtype in (np.float32, np.float16) else np.dtype(np.float64)
    inputs = {
        "frame_is_normal": bool(frame_is_normal),
        "normal": _surface_normal(surface_normal, N, n) if condition or fur else None,
        "height": _height(height, N) if fur else None,
        "log_keep": dtype.type(math.log1p(-float(density))) if fur else 0.0,
    }
    view = _unit_view(view, n)
    eye = None if eye is None else _vec(eye, "eye", n)
    out = _output(out, N, dtype)
    chunk_size = integer(DEFAULT_CHUNK_SIZE if chunk_size is None else chunk_size, "chunk_size", 1)
    threads = integer(min(2, os.cpu_count() or 1) if threads is None else threads, "threads", 1)
    if N == 0:
        return out
    job = kernel.job(material, pl, pts, fr, dtype, out, view=view, eye=eye, **inputs)
    kernel.run(job, N, int(min(chunk_size, N)), threads, progress)
    return out


def _points_and_frame(points, frame):
    """``points`` (N, n) and ``frame`` as (N, rows, n) with 1 <= rows < n, checked (their values
    are checked per chunk, where they are read)."""
    pts, fr = np.asarray(points), np.asarray(frame)
    for name, a in (("points", pts), ("frame", fr)):
        if a.dtype.kind not in "biuf":
            raise ValueError(f"{name} must be a real array, got dtype {a.dtype}")
    if pts.ndim != 2:
        raise ValueError(f"points must have shape (N, n), got shape {pts.shape}")
    N, n = pts.shape
    if fr.ndim == 2:
        fr = fr[:, None, :]
    if fr.ndim != 3 or fr.shape[0] != N or fr.shape[2] != n:
        raise ValueError(f"frame must have shape (N, rows, n) = ({N}, rows, {n}), got shape {np.shape(frame)}")
    if not 1 <= fr.shape[1] < n:
        raise ValueError(f"frame must have 1 <= rows < n, got {fr.shape[1]} rows in R^{n}")
    return pts, fr


def _surface_normal(surface_normal, N, n):
    if surface_normal is None:
        raise ValueError("conditioning and fur attenuation need surface_normal (N, n)")
    nrm = np.asarray(surface_normal)
    if nrm.dtype.kind not in "biuf" or nrm.shape != (N, n):
        raise ValueError(f"surface_normal must have shape ({N}, {n}), got shape {nrm.shape}")
    return nrm


def _height(height, N):
    h = np.asarray(height)
    if h.dtype.kind not in "biuf" or h.shape != (N,):
        raise ValueError(f"height must have shape ({N},), got shape {h.shape}")
    return h


def _unit_view(view, n):
    """The one direction toward the eye, made unit, or None."""
    if view is None:
        return None
    vv = np.asarray(_vec(view, "view", n))
    nv = float(np.linalg.norm(vv))
    if not nv > 0:
        raise ValueError("view must be a non-zero direction")
    return tuple(float(c) for c in vv / nv)


def _output(out, N, dtype):
    """The (N, 4) colour array to write: ``out`` when given and fit, else a new one."""
    if out is None:
        return np.empty((N, 4), dtype=dtype)
    if not isinstance(out, np.ndarray) or out.shape != (N, 4) or out.dtype != dtype:
        raise ValueError(f"out must be an ndarray of shape ({N}, 4) and dtype {dtype}")
    if not out.flags.writeable:
        raise ValueError("out must be writeable")
    return out
