"""Engine benchmark: codim_addon.shading.shade against a memory floor and a plain numpy baseline.

Run ``.venv/bin/python benchmarks/bench_engine.py [--quick]`` from the repository root. It prints a
table and writes benchmarks/results/engine.json. Cases:

* fur: 4,816,896 fibre points (the paper's 2,408,448 segments x 2 ends), k=1, n=3, float32,
  diffuse + specular + conditioning + attenuation, one directional light, per-point view (eye).
  Compared with (a) the memory floor measured in the same run: read every input once (np.sum over
  points, frame, surface_normal, height) and write the (N, 4) output once (out.fill); also a
  copy floor (np.copyto of each input into a same-sized scratch, plus the output fill), and
  (b) a plain unchunked numpy implementation of the same formula.
* the same in float64, and with 1 thread;
* peak extra memory of shade (tracemalloc, which sees numpy allocations), output excluded;
* Clifford torus, k=2, n=4, 1M points, frame as 2 tangent rows and as 2 normal rows.

Times are medians over repeats (>= 5; --quick uses fewer points and 3 repeats).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import statistics
import time
import tracemalloc

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]

from codim_addon import shading  # noqa: E402

FUR_POINTS = 4_816_896
RHO = 0.02


def median_time(fn, repeats):
    fn()  # warm-up (page faults, workspace allocation)
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), ts


def fur_data(N, dtype, seed=0):
    """Fibres on a torus (radii 1.5, 0.75): root points, fibre tangents, surface normals, heights."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(0, 2 * np.pi, N)
    w = rng.uniform(0, 2 * np.pi, N)
    R, r = 1.5, 0.75
    nrm = np.stack([np.cos(w) * np.cos(u), np.cos(w) * np.sin(u), np.sin(w)], axis=1)
    y = rng.uniform(0, 0.2, N)  # height along the fibre
    pts = np.stack([(R + r * np.cos(w)) * np.cos(u), (R + r * np.cos(w)) * np.sin(u), r * np.sin(w)], axis=1)
    t = nrm + 0.3 * rng.normal(size=(N, 3))
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    pts += y[:, None] * t
    height = 0.2 - y
    return (pts.astype(dtype), t[:, None, :].astype(dtype), nrm.astype(dtype), height.astype(dtype))


def plain_numpy(points, frame, normal, height, mat, light_dir, eye, rho):
    """The same formula without chunking: whole-array numpy temporaries."""
    dt = points.dtype
    t = frame[:, 0, :]
    l = np.asarray(light_dir, dtype=dt)
    v = np.asarray(eye, dtype=dt) - points
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    lt = t @ l
    lN = np.linalg.norm(l - lt[:, None] * t, axis=1)
    vt = np.einsum("ij,ij->i", t, v)
    vN = np.linalg.norm(v - vt[:, None] * t, axis=1)
    S = np.clip(lN * vN - lt * vt, 0, 1)
    nl = normal @ l
    nv = np.einsum("ij,ij->i", normal, v)
    with np.errstate(divide="ignore", over="ignore"):
        d = height / np.maximum(np.abs(nl), 1e-30) + height / np.maximum(np.abs(nv), 1e-30)
        att = np.exp(d * np.log1p(-rho).astype(dt))
    wgt = np.clip(nl, 0, 1) * att
    C = np.asarray(mat.color, dtype=dt)
    rgb = mat.k_ambient * C + wgt[:, None] * (
        mat.k_diffuse * C * lN[:, None]
        + mat.k_specular * np.asarray(mat.specular_color, dtype=dt) * (S ** dt.type(mat.shininess))[:, None]
    )
    out = np.empty((len(points), 4), dtype=dt)
    out[:, :3] = np.clip(rgb, 0, 1)
    out[:, 3] = 1
    return out


def floors(arrays, out, repeats):
    def read_write():
        for a in arrays:
            np.sum(a)
        out.fill(1.0)

    scratch = [np.empty_like(a) for a in arrays]

    def copy_write():
        for a, s in zip(arrays, scratch):
            np.copyto(s, a)
        out.fill(1.0)

    t_read, _ = median_time(read_write, repeats)
    t_copy, _ = median_time(copy_write, repeats)
    return t_read, t_copy


def fur_case(N, dtype, repeats, threads=None, with_baselines=True):
    pts, frame, nrm, height = fur_data(N, dtype)
    mat = shading.Material(color=(1.0, 0.8, 0.6), k_ambient=0.1, k_diffuse=0.9, k_specular=0.1, shininess=20.0)
    light_dir = (0.3, 0.5, 0.8)
    lights = [shading.Light(direction=light_dir)]
    eye = (6.0, -4.0, 5.0)
    out = np.empty((N, 4), dtype=dtype)
    kw = dict(eye=eye, surface_normal=nrm, condition=True, height=height, density=RHO, out=out, threads=threads)

    def run():
        shading.shade(pts, frame, mat, lights, **kw)

    res = {"points": N, "dtype": np.dtype(dtype).name, "threads": threads or min(2, os.cpu_count() or 1)}
    t, ts = median_time(run, repeats)
    res["shade_s"] = t
    res["shade_ns_per_point"] = t / N * 1e9
    res["shade_all_s"] = ts
    if with_baselines:
        t_read, t_copy = floors([pts, frame, nrm, height], np.empty_like(out), repeats)
        res["floor_read_write_s"] = t_read
        res["floor_copy_write_s"] = t_copy
        res["floor_ns_per_point"] = t_read / N * 1e9
        res["ratio_to_floor"] = t / t_read
        res["ratio_to_copy_floor"] = t / t_copy
        ldir = np.asarray(light_dir) / np.linalg.norm(light_dir)
        ref = plain_numpy(pts, frame, nrm, height, mat, ldir, eye, RHO)
        res["max_abs_diff_vs_plain"] = float(np.abs(ref - out).max())
        del ref
        tp, _ = median_time(lambda: plain_numpy(pts, frame, nrm, height, mat, ldir, eye, RHO), max(3, repeats - 2))
        res["plain_s"] = tp
        res["plain_ns_per_point"] = tp / N * 1e9
        res["plain_ratio_to_floor"] = tp / t_read
        res["speedup_vs_plain"] = tp / t
    # peak extra memory with the output preallocated (tracemalloc sees numpy's allocations)
    tracemalloc.start()
    shading.shade(pts, frame, mat, lights, **kw)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    res["peak_extra_bytes_out_preallocated"] = peak
    kw2 = dict(kw)
    kw2.pop("out")
    tracemalloc.start()
    o2 = shading.shade(pts, frame, mat, lights, **kw2)
    _, peak2 = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    res["peak_bytes_with_output"] = peak2
    res["output_bytes"] = o2.nbytes
    input_bytes = sum(a.nbytes for a in (pts, frame, nrm, height))
    res["input_bytes"] = input_bytes
    return res


def clifford_data(N, dtype, seed=1):
    rng = np.random.default_rng(seed)
    r1 = r2 = 1 / np.sqrt(2)
    u = rng.uniform(0, 2 * np.pi, N)
    w = rng.uniform(0, 2 * np.pi, N)
    z = np.zeros(N)
    pts = np.stack([r1 * np.cos(u), r1 * np.sin(u), r2 * np.cos(w), r2 * np.sin(w)], axis=1)
    T = np.stack([np.stack([-np.sin(u), np.cos(u), z, z], 1), np.stack([z, z, -np.sin(w), np.cos(w)], 1)], 1)
    Nf = np.stack([np.stack([np.cos(u), np.sin(u), z, z], 1), np.stack([z, z, np.cos(w), np.sin(w)], 1)], 1)
    return pts.astype(dtype), T.astype(dtype), Nf.astype(dtype)


def clifford_case(N, repeats):
    pts, T, Nf = clifford_data(N, np.float32)
    mat = shading.Material(k_specular=0.5, shininess=30.0)
    lights = [shading.Light(direction=(0.2, 0.4, 0.6, 0.7))]
    eye = (3.0, 2.0, 1.0, 4.0)
    out = np.empty((N, 4), np.float32)
    res = {"points": N, "dtype": "float32"}
    for name, frame, is_normal in (("tangent_rows", T, False), ("normal_rows", Nf, True)):

        def run(frame=frame, is_normal=is_normal):
            shading.shade(pts, frame, mat, lights, frame_is_normal=is_normal, exponent=2.0, eye=eye, out=out)

        t, _ = median_time(run, repeats)
        res[name + "_s"] = t
        res[name + "_ns_per_point"] = t / N * 1e9
    t_read, _ = floors([pts, T], np.empty_like(out), repeats)
    res["floor_read_write_s"] = t_read
    res["ratio_to_floor_tangent_rows"] = res["tangent_rows_s"] / t_read
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1/8 of the points, 3 repeats")
    ap.add_argument("--repeats", type=int, default=None)
    args = ap.parse_args(argv)
    scale = 8 if args.quick else 1
    repeats = args.repeats or (3 if args.quick else 7)
    N = FUR_POINTS // scale
    results = {
        "machine": {
            "cpus": os.cpu_count(),
            "platform": platform.platform(),
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "quick": args.quick,
        "repeats": repeats,
        "chunk_size": shading.DEFAULT_CHUNK_SIZE,
    }
    results["fur_float32"] = fur_case(N, np.float32, repeats)
    results["fur_float32_1thread"] = fur_case(N, np.float32, repeats, threads=1, with_baselines=False)
    results["fur_float64"] = fur_case(N, np.float64, repeats)
    results["clifford_k2_n4"] = clifford_case(1_000_000 // scale, repeats)

    f32, f1, f64, cl = (results[k] for k in ("fur_float32", "fur_float32_1thread", "fur_float64", "clifford_k2_n4"))
    MB = 1 / 2**20
    print(f"Engine benchmark ({'quick' if args.quick else 'full'}; medians of {repeats}; {os.cpu_count()} CPUs)")
    print(f"{'case':44s} {'ms':>9s} {'ns/pt':>8s} {'x floor':>8s}")
    fl32, fl64, flc = f32["floor_read_write_s"], f64["floor_read_write_s"], cl["floor_read_write_s"]
    rows = [
        ("fur k=1 n=3 f32: memory floor (read+write)", fl32, f32["floor_ns_per_point"], 1.0),
        ("fur k=1 n=3 f32: copy floor (copy+write)", f32["floor_copy_write_s"], None, f32["floor_copy_write_s"] / fl32),
        ("fur k=1 n=3 f32: shade, 2 threads", f32["shade_s"], f32["shade_ns_per_point"], f32["ratio_to_floor"]),
        ("fur k=1 n=3 f32: shade, 1 thread", f1["shade_s"], f1["shade_ns_per_point"], f1["shade_s"] / fl32),
        (
            "fur k=1 n=3 f32: plain numpy (unchunked)",
            f32["plain_s"],
            f32["plain_ns_per_point"],
            f32["plain_ratio_to_floor"],
        ),
        ("fur k=1 n=3 f64: memory floor", fl64, f64["floor_ns_per_point"], 1.0),
        ("fur k=1 n=3 f64: shade, 2 threads", f64["shade_s"], f64["shade_ns_per_point"], f64["ratio_to_floor"]),
        (
            "fur k=1 n=3 f64: plain numpy (unchunked)",
            f64["plain_s"],
            f64["plain_ns_per_point"],
            f64["plain_ratio_to_floor"],
        ),
        (
            "clifford k=2 n=4 f32: 2 tangent rows",
            cl["tangent_rows_s"],
            cl["tangent_rows_ns_per_point"],
            cl["tangent_rows_s"] / flc,
        ),
        (
            "clifford k=2 n=4 f32: 2 normal rows",
            cl["normal_rows_s"],
            cl["normal_rows_ns_per_point"],
            cl["normal_rows_s"] / flc,
        ),
    ]
    for name, t, ns, ratio in rows:
        ns_s = f"{ns:8.2f}" if ns is not None else f"{'':8s}"
        print(f"{name:44s} {t * 1e3:9.1f} {ns_s} {ratio:8.2f}")
    print(
        f"fur f32: {f32['points']:,} points, inputs {f32['input_bytes'] * MB:.0f} MiB,"
        f" output {f32['output_bytes'] * MB:.0f} MiB;"
        f" peak extra memory of shade with out given {f32['peak_extra_bytes_out_preallocated'] * MB:.2f} MiB,"
        f" without {f32['peak_bytes_with_output'] * MB:.1f} MiB; speed-up vs plain {f32['speedup_vs_plain']:.1f}x;"
        f" max |diff| vs plain {f32['max_abs_diff_vs_plain']:.2e}"
    )
    print(f"fur f64: peak extra memory with out given {f64['peak_extra_bytes_out_preallocated'] * MB:.2f} MiB")
    outdir = ROOT / "benchmarks" / "results"
    outdir.mkdir(parents=True, exist_ok=True)
    name = "engine_quick.json" if args.quick else "engine.json"  # a quick run leaves the full figures alone
    (outdir / name).write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {outdir / name}")


if __name__ == "__main__":
    main()
