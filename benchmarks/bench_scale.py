"""Scale curves of the end-to-end bake: time and peak extra memory of ``bake_object`` through the
installed extension for a mesh (k = 2, diffuse + specular), hair curves (8 points per strand,
diffuse + specular) and fur (2 points per strand, root normals and coat depth: conditioned and
attenuated), from 1,000 to 5,000,000 points. Each (case, size) runs in a fresh Blender process:
the object is built, baked once to warm up, then baked ``--repeat`` times (median). Peak extra
memory is the process's resident-set high-water mark during the timed bakes (reset with
/proc/self/clear_refs just before them) minus the resident set at that moment, so it counts
Blender's own allocations (the colour attribute) as well as numpy's. Prints a table, writes
benchmarks/results/scale.json and, with matplotlib, benchmarks/plots/bake_scale.png.

    .venv/bin/python benchmarks/bench_scale.py [--repeat 3] [--quick]
"""

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
HERE = ROOT / "benchmarks"
SIZES = (1_000, 3_000, 10_000, 30_000, 100_000, 300_000, 1_000_000, 3_000_000, 5_000_000)
QUICK_SIZES = (1_000, 10_000, 100_000, 1_000_000)
CASES = ("mesh", "curves", "fur")


def _status(key):
    for line in pathlib.Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024  # kB
    return 0


def _build(case, points, bpy, np, codim):
    """The object to bake, with about ``points`` points."""
    import bench_bake

    scene = bpy.context.scene
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.rotation_euler = (0.6, 0.2, 0.3)
    scene.collection.objects.link(sun)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = (0.0, -6.0, 2.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    if case == "mesh":
        obj = bench_bake.grid_mesh(bpy, np, max(int(round(points**0.5)), 2), "Mesh")
    else:
        per = 8 if case == "curves" else 2
        obj = bench_bake.hair(bpy, np, max(points // per, 1), per, case)
    obj.codim.k_specular, obj.codim.shininess = 0.3, 20.0
    if case == "fur":
        import blender_wheel

        nd = blender_wheel.module(codim, "ndstore")
        count = nd.point_count(obj.data)
        normal = np.tile(np.float32([0.0, 0.0, 1.0]), (count, 1))
        depth = np.tile(np.float32([0.1, 0.0]), count // 2)
        nd.write_attribute(obj.data, nd.ROOT_NORMAL, normal, kind="FLOAT_VECTOR")
        nd.write_attribute(obj.data, nd.COAT_DEPTH, depth)
        obj.codim.density, obj.codim.condition = 0.3, True
    bpy.context.view_layer.update()
    return obj


def run_case(case, points, repeat):
    """In this (fresh) process: build, bake, print one JSON line."""
    import blender_wheel

    codim = blender_wheel.start()

    import bpy
    import numpy as np

    bake = blender_wheel.module(codim, "bake")
    bpy.ops.wm.read_homefile(use_empty=True)
    obj = _build(case, points, bpy, np, codim)
    scene = bpy.context.scene
    bake.bake_object(obj, scene)  # warm up: attribute, material, caches
    before = _status("VmRSS")
    pathlib.Path("/proc/self/clear_refs").write_text("5")  # reset the high-water mark to now
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        done = bake.bake_object(obj, scene)
        times.append(time.perf_counter() - t0)
    peak = _status("VmHWM")
    print(
        json.dumps(
            {
                "case": case,
                "points": int(done),
                "seconds": statistics.median(times),
                "extra_bytes": max(peak - before, 0),
                "rss_bytes": before,
            }
        )
    )


def plot(rows, path):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plot (pip install -r benchmarks/requirements.txt)")
        return
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    for case in CASES:
        mine = sorted((r for r in rows if r["case"] == case), key=lambda r: r["points"])
        n = [r["points"] for r in mine]
        left.loglog(n, [1e9 * r["seconds"] / r["points"] for r in mine], "o-", label=case)
        grown = [r for r in mine if r["extra_bytes"] > 0]  # small bakes reuse freed memory: nothing new
        right.loglog([r["points"] for r in grown], [r["extra_bytes"] / 2**20 for r in grown], "o-", label=case)
    left.set(xlabel="points", ylabel="bake time per point (ns)", title="bake_object, median")
    right.set(xlabel="points", ylabel="peak extra memory (MiB)", title="during the bake (0 not shown)")
    for axis in (left, right):
        axis.grid(True, which="both", alpha=0.3)
        axis.legend()
    fig.tight_layout()
    path.parent.mkdir(exist_ok=True)
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help=f"sizes {QUICK_SIZES} only")
    ap.add_argument("--case", nargs=2, metavar=("CASE", "POINTS"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.case:
        run_case(args.case[0], int(args.case[1]), args.repeat)
        return 0
    rows = []
    print(f"{'case':8s} {'points':>10s} {'ms':>9s} {'ns/pt':>8s} {'extra MiB':>10s} {'B/pt':>6s}")
    for case in CASES:
        for size in QUICK_SIZES if args.quick else SIZES:
            done = subprocess.run(
                [sys.executable, __file__, "--repeat", str(args.repeat), "--case", case, str(size)],
                capture_output=True,
                text=True,
                cwd=ROOT,
            )
            lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
            if done.returncode != 0 or not lines:
                print(f"{case} {size}: failed\n{done.stdout[-2000:]}{done.stderr[-2000:]}")
                return 1
            row = json.loads(lines[-1])
            rows.append(row)
            per_point = 1e9 * row["seconds"] / row["points"]
            print(
                f"{case:8s} {row['points']:10,d} {1e3 * row['seconds']:9.2f} {per_point:8.1f}"
                f" {row['extra_bytes'] / 2**20:10.1f} {row['extra_bytes'] / row['points']:6.1f}",
                flush=True,
            )
    name = "scale_quick.json" if args.quick else "scale.json"
    out = HERE / "results" / name
    out.write_text(json.dumps({"repeat": args.repeat, "cpu_count": os.cpu_count(), "rows": rows}, indent=2) + "\n")
    print(f"wrote {out}")
    if not args.quick:
        plot(rows, HERE / "plots" / "bake_scale.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
