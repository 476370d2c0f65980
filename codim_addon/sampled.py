"""What a generator returns and the grids it is sampled on (MODEL.md, "Notation and convention" and
"Geometry of the paper's figures"): :class:`Sampled` holds a sampled k-manifold in n-space (positions,
analytic derivatives, parameters and, for surfaces, Blender-style polygon topology with per-corner
UVs, or for curves the points per strand), checked for consistent shapes; :func:`grid`,
:func:`grid_topology` and :func:`grid_surface` turn a u x v parameter grid, closed or open in each
direction, into the quads, corner order and seam UVs every surface generator of ``geometry`` and
``formula_manifolds`` shares (du x dv follows the right-hand rule on the corner order, a closed
direction wraps without duplicating its seam vertices, the corner at a seam gets UV 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TWO_PI", "Sampled", "grid", "grid_surface", "grid_topology"]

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
# parameter grids


def grid(u, v):
    """Every pair (u_i, v_j) of two parameter axes, u-major: (uu, vv) flattened (MODEL.md, "Geometry")."""
    uu, vv = np.meshgrid(np.asarray(u, np.float64), np.asarray(v, np.float64), indexing="ij")
    return uu.ravel(), vv.ravel()


def grid_topology(nu, nv, closed_u, closed_v):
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


def grid_surface(points, derivatives, uu, vv, nu, nv, closed_u=True, closed_v=True, poles=None):
    """A :class:`Sampled` surface on the nu x nv grid of parameters (uu, vv) (:func:`grid`), with
    :func:`grid_topology`'s quads and UVs (MODEL.md, "Geometry")."""
    loops, totals, uv = grid_topology(nu, nv, closed_u, closed_v)
    return Sampled(
        points=points,
        derivatives=derivatives,
        params=np.stack([uu, vv], axis=1),
        loops=loops,
        loop_totals=totals,
        uv=uv,
        poles=poles,
    )
