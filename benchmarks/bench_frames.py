"""Frames benchmark: codim_addon.frames builders, fast paths against the general (reference) paths.

Run ``.venv/bin/python benchmarks/bench_frames.py [--quick] [--repeat R]`` from the repository root.
It prints a table and writes benchmarks/results/frames.json. Cases (float32, 3-space):

* polyline_tangents on hair, 600,000 strands x 8 points (4.8M points), open;
* the paper's fur, 2,408,448 two-point strands (one segment each, 4.8M points);
* unequal counts, 600,000 strands of 2..14 points, 10 % closed, 0.1 % with a duplicate point;
* tangent_frame, 1M points, k = 1 and k = 2.

"before" is the general path that every call took before the fast paths were added
(``polylines._polyline_tangents_general``, ``frames._tangent_frame_general``), "after" the public
function; both run interleaved in the same process and the results are checked to be equal.
Times are medians over repeats on a shared, noisy 2-core machine; peak extra memory by tracemalloc
(numpy allocations, output included) from one separate run.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import platform
import statistics
import time
import tracemalloc

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]

from codim_addon import frames, polylines  # noqa: E402


def hair(counts, seed=0):
    """Random curly strands on a unit sphere, concatenated (P, 3) float32."""
    rng = np.random.default_rng(seed)
    strand = np.repeat(np.arange(counts.size), counts)
    roots = rng.normal(size=(counts.size, 3))
    roots /= np.linalg.norm(roots, axis=1, keepdims=True)
    steps = 0.01 * (roots[strand] + 0.3 * rng.normal(size=(strand.size, 3)))
    first = np.cumsum(counts) - counts
    steps[first] = roots
    pos = np.cumsum(steps, axis=0)
    pos -= np.repeat(pos[first] - roots, counts, axis=0)  # restart each strand at its root
    return pos.astype(np.float32)


def cases(quick):
    scale = 10 if quick else 1
    rng = np.random.default_rng(1)
    out = []
    c = np.full(600_000 // scale, 8)
    out.append(("polyline hair 600k x 8", "polyline", (hair(c), c, np.zeros(c.size, bool))))
    c = np.full(2_408_448 // scale, 2)
    out.append(("polyline fur 2.4M x 2", "polyline", (hair(c), c, np.zeros(c.size, bool))))
    c = rng.integers(2, 15, 600_000 // scale)
    p = hair(c)
    dup = np.flatnonzero(rng.random(c.size) < 0.001)
    first = np.cumsum(c) - c
    p[first[dup] + 1] = p[first[dup]]
    out.append(("polyline mixed 2..14, 10% closed", "polyline", (p, c, rng.random(c.size) < 0.1)))
    for k in (1, 2):
        d = rng.normal(size=(1_000_000 // scale, k, 3)).astype(np.float32)
        out.append((f"tangent_frame 1M k={k}", "tangent", (d,)))
    return out


FUNCS = {
    "polyline": (polylines._polyline_tangents_general, frames.polyline_tangents),
    "tangent": (frames._tangent_frame_general, frames.tangent_frame),
}


def peak_mib(fn, args):
    tracemalloc.start()
    fn(*args)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1/10 of the points")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    rows = []
    for name, kind, data in cases(args.quick):
        before, after = FUNCS[kind]
        ref, new = before(*data), after(*data)
        same = all(np.array_equal(a, b) for a, b in zip(ref, new))
        close = same or all(np.allclose(a, b, atol=1e-5) for a, b in zip(ref, new))
        del ref, new
        tb, ta = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            before(*data)
            tb.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            after(*data)
            ta.append(time.perf_counter() - t0)
        row = {
            "case": name,
            "points": int(len(data[0])),
            "before_ms": 1e3 * statistics.median(tb),
            "after_ms": 1e3 * statistics.median(ta),
            "before_peak_mib": peak_mib(before, data),
            "after_peak_mib": peak_mib(after, data),
            "identical": bool(same),
            "close": bool(close),
        }
        row["speedup"] = row["before_ms"] / row["after_ms"]
        rows.append(row)
        print(
            f"{name:34s} {row['points']:>10,d}  before {row['before_ms']:8.1f} ms  "
            f"after {row['after_ms']:7.1f} ms  x{row['speedup']:4.1f}  peak MiB "
            f"{row['before_peak_mib']:6.0f} -> {row['after_peak_mib']:5.0f}  "
            f"{'identical' if same else ('close' if close else 'DIFFERENT')}",
            flush=True,
        )
    res = ROOT / "benchmarks" / "results"
    res.mkdir(exist_ok=True)
    out = res / ("frames_quick.json" if args.quick else "frames.json")
    out.write_text(
        json.dumps(
            {"machine": platform.platform(), "numpy": np.__version__, "repeat": args.repeat, "rows": rows}, indent=1
        )
    )
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
