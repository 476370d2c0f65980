"""Live shading with many lamps: for 1, 4, 16 and 64 lamps (Sun and Point in turn) lighting a UV
sphere, what turning Live on costs (building the groups and the first evaluation), what the rebuild
after one more lamp is added costs, one update after one lamp turns (median of ``--repeat``), and
the size of what was built (nodes in all Codim node groups, links, drivers). Each extension build
runs in a process of its own (the bpy wheel holds one): this checkout, and with ``--baseline REV``
the same measurements of another revision (``revisions.build_zip``), in the same run, for
``--baseline-lamps`` (the old group was quadratic in the lamps: 64 took about an hour).
Writes benchmarks/results/lamps.json and, with matplotlib, benchmarks/plots/lamps.png.

    .venv/bin/python benchmarks/bench_lamps.py [--lamps 1 4 16 64] [--vertices 200000]
        [--baseline ec07e6e --baseline-lamps 1 4 16] [--repeat 7]
"""

import argparse
import json
import math
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _measure(zip_path, lamp_counts, vertices, repeat):
    import blender_wheel

    blender_wheel.start(zip_path=zip_path)
    import bpy

    rows = []
    for count in lamp_counts:
        bpy.ops.wm.read_homefile(use_empty=True)
        scene = bpy.context.scene
        scene.codim.live_new_objects = False
        camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
        scene.collection.objects.link(camera)
        camera.location = (0.0, -6.0, 3.0)
        scene.camera = camera
        lamps = []
        for i in range(count):
            kind = "SUN" if i % 2 == 0 else "POINT"
            lamp = bpy.data.objects.new(f"Lamp {i}", bpy.data.lights.new(f"Lamp {i}", kind))
            scene.collection.objects.link(lamp)
            angle = 2 * math.pi * i / count
            lamp.location = (4 * math.cos(angle), 4 * math.sin(angle), 2.0)
            lamp.data.energy = 2.0 if kind == "SUN" else 500.0
            lamps.append(lamp)
        rings = max(8, int(math.sqrt(vertices / 2)))
        bpy.ops.mesh.primitive_uv_sphere_add(segments=2 * rings, ring_count=rings)
        sphere = bpy.context.active_object
        bpy.context.view_layer.update()
        started = time.perf_counter()
        sphere.codim.live = True
        bpy.context.view_layer.update()
        live_on = time.perf_counter() - started
        times = []
        for i in range(repeat):
            lamps[0].rotation_euler[0] = 0.2 + 0.1 * (i % 5)
            t = time.perf_counter()
            bpy.context.view_layer.update()
            times.append(time.perf_counter() - t)
        groups = [t for t in bpy.data.node_groups if t.users and ("codim_group" in t or "codim_live_scene" in t)]
        groups = groups or [t for t in bpy.data.node_groups if t.name.startswith("Codim")]
        nodes = sum(len(t.nodes) for t in groups)
        links = sum(len(t.links) for t in groups)
        drivers = sum(len(t.animation_data.drivers) for t in groups if t.animation_data)
        extra = bpy.data.objects.new("Extra", bpy.data.lights.new("Extra", "POINT"))
        t = time.perf_counter()
        scene.collection.objects.link(extra)
        bpy.context.view_layer.update()
        rebuild = time.perf_counter() - t
        rows.append(
            {
                "lamps": count,
                "vertices": len(sphere.data.vertices),
                "live_on_s": round(live_on, 4),
                "rebuild_after_adding_a_lamp_s": round(rebuild, 4),
                "update_after_a_lamp_turns_ms": round(statistics.median(times) * 1e3, 2),
                "nodes": nodes,
                "links": links,
                "drivers": drivers,
            }
        )
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return {"blender": bpy.app.version_string, "rows": rows}


def _child(zip_path, lamps, vertices, repeat):
    """Run :func:`_measure` in a new process (one extension per bpy); returns its result."""
    result = pathlib.Path(zip_path).with_suffix(".json")
    command = [sys.executable, __file__, "--child", str(zip_path), "--vertices", str(vertices), "--repeat", str(repeat)]
    command += ["--result", str(result), "--lamps", *map(str, lamps)]
    done = subprocess.run(command, stdout=subprocess.DEVNULL, cwd=ROOT)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed")
    return json.loads(result.read_text())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lamps", type=int, nargs="+", default=[1, 4, 16, 64])
    parser.add_argument("--vertices", type=int, default=200_000)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--baseline", help="a git revision to measure too, e.g. ec07e6e")
    parser.add_argument("--baseline-lamps", type=int, nargs="+", default=[1, 4, 16])
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--result", help=argparse.SUPPRESS)
    parser.add_argument("--output", default=str(ROOT / "benchmarks" / "results" / "lamps.json"))
    parser.add_argument("--plot", default=str(ROOT / "benchmarks" / "plots" / "lamps.png"))
    args = parser.parse_args()
    if args.child:
        pathlib.Path(args.result).write_text(json.dumps(_measure(args.child, args.lamps, args.vertices, args.repeat)))
        return
    import revisions

    work = pathlib.Path(tempfile.mkdtemp(prefix="codim-bench-lamps-"))
    results = {"cpu_count": os.cpu_count(), "command": " ".join(sys.argv[1:])}
    results["current"] = _child(revisions.build_zip(None, work), args.lamps, args.vertices, args.repeat)
    if args.baseline:
        old = revisions.build_zip(args.baseline, work)
        results["baseline"] = {"revision": args.baseline}
        results["baseline"].update(_child(old, args.baseline_lamps, args.vertices, args.repeat))
    revisions.write_results(args.output, results)
    for label in ("current", "baseline"):
        for row in results.get(label, {}).get("rows", []):
            print(
                f"{label:8} {row['lamps']:3} lamps: Live on {row['live_on_s']:.2f} s, rebuild after a lamp "
                f"{row['rebuild_after_adding_a_lamp_s']:.2f} s, update {row['update_after_a_lamp_turns_ms']:.1f} ms, "
                f"{row['nodes']} nodes, {row['links']} links, {row['drivers']} drivers"
            )
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no plot (pip install -r benchmarks/requirements.txt)")
        return
    figure, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    for label, style in (("current", "o-"), ("baseline", "s--")):
        rows = results.get(label, {}).get("rows", [])
        if not rows:
            continue
        name = "this version" if label == "current" else f"before ({args.baseline})"
        x = [r["lamps"] for r in rows]
        axes[0].plot(x, [r["live_on_s"] for r in rows], style, label=name)
        axes[1].plot(x, [r["update_after_a_lamp_turns_ms"] for r in rows], style, label=name)
        axes[2].plot(x, [r["nodes"] for r in rows], style, label=name)
    for ax, title in zip(axes, ("turning Live on (s)", "update after a lamp turns (ms)", "nodes built")):
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel("lamps")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=8)
    blender = results["current"]["blender"]
    figure.suptitle(
        f"Live shading and lamps, {results['current']['rows'][0]['vertices']:,}-vertex sphere, Blender {blender}",
        fontsize=10,
    )
    figure.tight_layout()
    plot = pathlib.Path(args.plot)
    plot.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(plot, dpi=110)
    print(f"wrote {plot}")


if __name__ == "__main__":
    main()
