"""A live mesh's update after a lamp turns: a 100,489-vertex grid, live, a Sun turned ``--turns``
times (medians, in ms), without and with specular. With ``--baseline REV`` this checkout and REV
are each measured in processes of their own, alternated ``--rounds`` times, in one run (the
small per-update costs a tree adds show there). Writes benchmarks/results/live_mesh.json.

    .venv/bin/python benchmarks/live_mesh.py --baseline ec07e6e [--rounds 2] [--turns 60]
"""

import argparse
import json
import pathlib
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _measure(zip_path, turns):
    import blender_wheel

    blender_wheel.start(zip_path=zip_path)
    import bpy
    import numpy as np
    from bench_bake import grid_mesh, sun_and_camera

    scene, lamp = sun_and_camera(bpy)
    mesh = grid_mesh(bpy, np, 317, "Mesh100k")
    mesh.codim.live = True
    result = {"blender": bpy.app.version_string, "vertices": len(mesh.data.vertices)}
    for k_s in (0.0, 0.5):
        mesh.codim.k_specular = k_s
        bpy.context.view_layer.update()
        times = []
        for i in range(turns):
            lamp.rotation_euler[0] = 0.3 + 0.01 * i
            t = time.perf_counter()
            bpy.context.view_layer.update()
            times.append(time.perf_counter() - t)
        result[f"k_s {k_s}: median ms"] = round(statistics.median(times) * 1e3, 3)
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--turns", type=int, default=60)
    parser.add_argument("--zip", help=argparse.SUPPRESS)
    parser.add_argument("--plot", help=argparse.SUPPRESS)
    parser.add_argument("--output", default=str(ROOT / "benchmarks" / "results" / "live_mesh.json"))
    args = parser.parse_args()
    if args.zip:
        pathlib.Path(args.output).write_text(json.dumps(_measure(args.zip, args.turns)))
        return
    import revisions

    work = pathlib.Path(tempfile.mkdtemp(prefix="codim-live-mesh-"))
    zips = {"current": revisions.build_zip(None, work)}
    if args.baseline:
        zips["baseline"] = revisions.build_zip(args.baseline, work)
    runs = {label: [] for label in zips}
    for _ in range(args.rounds):
        for label, zip_path in zips.items():
            runs[label].append(revisions.child(__file__, zip_path, ["--turns", str(args.turns)]))
            print(label, runs[label][-1], flush=True)
    results = {"command": " ".join(sys.argv[1:]), "baseline_revision": args.baseline, "rounds": runs}
    revisions.write_results(args.output, results)


if __name__ == "__main__":
    main()
