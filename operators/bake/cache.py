# SPDX-License-Identifier: GPL-3.0-or-later
"""The re-bake cache: the world-space points and frames a bake computed from the drawn 3-D
positions (meshes, curves, fur; not the analytic frames of Codim's n-D objects, which are
recomputed) are kept in a small module-level cache (:data:`CACHE_POINTS`, least recently used
dropped first) with every input they came from, and reused only when each input read again
(positions, vertex normals or strand offsets and closed flags, fur root normals and depths or the
surface they are sampled on, the object matrix) is bitwise equal to the one kept (:func:`same`),
so a stale entry is never used; :func:`clear_cache` empties it, and so does loading a file
(``bake``'s ``load_post`` handler). Reading and comparing the inputs costs a few memory passes;
the polyline tangents, transforms and normalisations they replace cost many more (the 4.8M-point
fur coat of Illustration 3 re-bakes after a lamp turn in 0.35 s instead of 0.56 s,
benchmarks/bench_rebake.py). A mesh lit in object space ('AMBIENT') has nothing to reuse: it is
lit with its data as read. Numpy only; ``gather`` fills and reads it.
"""

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

CACHE_POINTS = 8_000_000
"""Most points whose geometry the re-bake cache keeps, over all objects (about 70 bytes a fur
point, 48 a mesh vertex): the least recently used entries are dropped first; a larger object is
not cached."""


cache_stats = {"hits": 0, "misses": 0}
"""Re-bake cache look-ups (geometry reused, geometry computed and kept) since :func:`clear_cache`."""


@dataclass
class _Entry:
    inputs: tuple
    geometry: object  # a gather.Geometry
    size: int


_cache = OrderedDict()
"""Cache key -> :class:`_Entry`, least recently used first."""


def clear_cache():
    """Forget every geometry kept for re-bakes and reset :data:`cache_stats`."""
    _cache.clear()
    for key in cache_stats:
        cache_stats[key] = 0


_COMPARE_CHUNK = 1 << 17
"""Words compared at a time by :func:`same` (one small buffer instead of an N-element temporary)."""


def same(a, b):
    """Whether ``a`` and ``b`` are both None or arrays of one shape and dtype with the same bits
    (exact: -0.0 and 0.0 differ, as results computed from them may). One pass over both, in
    chunks, stopping at the first difference."""
    if a is None or b is None:
        return a is None and b is None
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    a, b = np.ascontiguousarray(a).reshape(-1), np.ascontiguousarray(b).reshape(-1)
    if a.dtype.itemsize not in (1, 2, 4, 8):
        return bool(np.array_equal(a, b))
    a, b = a.view(f"u{a.dtype.itemsize}"), b.view(f"u{a.dtype.itemsize}")
    equal = np.empty(min(len(a), _COMPARE_CHUNK), dtype=bool)
    for start in range(0, len(a), _COMPARE_CHUNK):
        stop = min(start + _COMPARE_CHUNK, len(a))
        part = equal[: stop - start]
        np.equal(a[start:stop], b[start:stop], out=part)
        if not part.all():
            return False
    return True


def cached(key, inputs):
    entry = _cache.get(key)
    if entry is None or len(entry.inputs) != len(inputs) or not all(map(same, entry.inputs, inputs)):
        cache_stats["misses"] += 1
        return None
    _cache.move_to_end(key)
    cache_stats["hits"] += 1
    return entry.geometry


def _frozen(array):
    if isinstance(array, np.ndarray):
        array.flags.writeable = False  # what the cache hands out again is never changed in place
    return array


def keep(key, inputs, geometry):
    _cache.pop(key, None)
    size = len(geometry.points)
    if size > CACHE_POINTS:
        return
    while _cache and sum(e.size for e in _cache.values()) + size > CACHE_POINTS:
        _cache.popitem(last=False)
    for array in (*inputs, geometry.points, geometry.basis, geometry.outward, *(geometry.fur or ())):
        _frozen(array)
    _cache[key] = _Entry(tuple(inputs), geometry, size)
