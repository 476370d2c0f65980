# SPDX-License-Identifier: GPL-3.0-or-later
"""Growing fur's strands in numpy, on roots already placed on the emitter (``codim_addon.fur``): the
two paths :func:`grow_3d` (strands along the vertex normal or a tangent field lifted toward it, on
any mesh) and :func:`grow_nd` (strands in n-space on a Codim n-D surface, along the normal-space
part of the radial direction, projected with the surface's view), each returning a :class:`Grown`
of the points, per-point normals and coat depths, the roots' UVs and, for n-D fur, its n-D points
and root tangent planes.
"""

from dataclasses import dataclass

import numpy as np

from ...codim_addon import frames
from ...codim_addon import fur as engine
from ..data import ndstore
from ..view import nd_objects, view_projection
from . import emitter as emitters


@dataclass
class Grown:
    """Strands as grown: points (P, 3) float32, per-point root normals (P, 3) and coat depths (P,),
    the roots' UVs (S, 2) or None; for n-D fur the n-D points (P, n) and the surface's orthonormal
    tangent planes at the roots (S, 2, n), else None."""

    points: np.ndarray
    point_normals: np.ndarray
    depth: np.ndarray
    root_uv: np.ndarray = None
    nd_points: np.ndarray = None
    root_frame: np.ndarray = None


def project_like(surface, points):
    """Project n-D points to 3-space with ``surface``'s view (``ndview``), the way the surface
    itself is projected; ValueError when any lies at or behind the n-D eye."""
    angles, mode, distance = nd_objects.view_settings(surface)
    return view_projection.project_points(points, None, angles, mode, distance)[0]


def _nd_strands(surface, tris, index, bary, lengths, segments, direction_random, seed):
    """Strands in n-space on a Codim n-D surface: the root interpolated on the n-D vertices, the
    direction the normal-space part of the radial direction p/|p| (exactly p/|p| on the Clifford
    torus, which lies on a 3-sphere), or the first normal-space axis where that part vanishes.
    Returns (n-D points (P, n), n-D root directions (S, n), n-D roots (S, n), the surface's
    orthonormal tangent planes at the roots (S, 2, n))."""
    n = surface.codim.ambient_dimension
    pts, ders = ndstore.read_nd(surface.data, n, k=2)
    roots = engine.interpolate(pts, tris, index, bary)
    if ders is not None:
        spans = engine.interpolate(ders.reshape(len(pts), -1), tris, index, bary).reshape(-1, 2, n)
    else:
        spans = np.stack([pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]]], axis=1)[index]
    frame, _ = frames.tangent_frame(spans)
    radial = roots - np.einsum("sk,skn->sn", np.einsum("sn,skn->sk", roots, frame), frame)
    length = np.linalg.norm(radial, axis=1)
    bad = length <= 1e-9 * np.maximum(np.linalg.norm(roots, axis=1), 1e-300)
    if np.any(bad):
        radial[bad] = frames.normal_frame(frame[bad])[:, 0]
        length[bad] = 1.0
    normal = radial / length[:, None]
    directions = engine.strand_directions(normal, jitter=direction_random, seed=seed)
    return engine.strand_points(roots, directions, lengths, segments), normal, roots, frame


def grow_nd(surface, emitter, index, bary, lengths, segments, direction_random, seed):
    """Strands in n-space on the Codim n-D surface ``surface`` (read as ``emitter``), from roots
    interpolated on its n-D vertices along the normal-space part of the radial direction (p/|p| for
    the Clifford torus); the 3D points are projected with the surface's current view. COAT_DEPTH is
    measured in n-space along the n-D strand normal, so it does not depend on the view; the point
    normals are left 0 until the object exists (``fur_write.project_root_normals``). Lit in
    'AMBIENT' space the fibres' tangents come from their n-D points and they are neither conditioned
    nor attenuated (an n-D surface of codimension > 1 has no single outward normal; the bake says so)."""
    count, per = len(index), segments + 1
    nd_points, nd_normals, nd_roots, root_frame = _nd_strands(
        surface, emitter.tris, index, bary, lengths, segments, float(direction_random), seed
    )
    points = project_like(surface, nd_points).astype(np.float32)
    depth = engine.coat_depth(nd_points, nd_roots, nd_normals, np.full(count, per)).astype(np.float32)
    del nd_normals, nd_roots
    point_normals = np.zeros_like(points)  # the projected surface's, once the object exists
    uv = emitter.uv
    root_uv = engine.interpolate(uv, emitter.loop_tris, index, bary).astype(np.float32) if uv is not None else None
    return Grown(points, point_normals, depth, root_uv, nd_points, root_frame)


def _field(surface, emitter, direction, direction_attribute):
    """The tangent field the strands follow and where it lives ('CONSTANT', 'TRIANGLE', 'VERTEX')."""
    field = None
    if direction == "UV":
        if emitter.uv is None:
            raise ValueError(f"direction 'UV' needs a UV map on '{surface.name}'")
        field = engine.uv_tangents(emitter.co, emitter.tris, emitter.uv, emitter.loop_tris)
    elif direction == "ATTRIBUTE":
        if not direction_attribute:
            raise ValueError("direction 'ATTRIBUTE' needs the name of a vector attribute")
        field = emitters.vertex_vectors(surface.data, direction_attribute)
    domain = {"MERIDIAN": "CONSTANT", "UV": "TRIANGLE"}.get(direction, "VERTEX")
    if direction == "MERIDIAN":
        field = np.array([0.0, 0.0, 1.0])
    return field, domain


def grow_3d(surface, emitter, index, bary, lengths, segments, *, direction, direction_attribute, blend, jitter, seed):
    """Strands on ``surface`` (read as ``emitter``) along ``direction``'s field (see
    ``fur.make_fur``), made tangent and lifted toward the vertex normal by ``blend``."""
    field, domain = _field(surface, emitter, direction, direction_attribute)
    points, point_normals, depth, root_uv = engine.grow_strands(
        emitter.co,
        emitter.tris,
        emitter.normals,
        index,
        bary,
        lengths,
        segments,
        field=field,
        field_domain=domain,
        blend=float(blend),
        jitter=float(jitter),
        seed=seed,
        uv=emitter.uv,
        uv_triangles=emitter.loop_tris,
    )
    return Grown(points, point_normals, depth, root_uv)
