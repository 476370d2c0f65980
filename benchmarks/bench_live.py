"""Live shading benchmark: one depsgraph update after a lamp turns, with the "Codim Shading"
Geometry Nodes modifier (``Object.codim.live``) against a re-bake of the same object by the numpy
engine, in the same run, through the installed extension (tools/blender_wheel.start()):

* the paper's largest scene: 2,408,448 fur strands (4,816,896 points) grown by ``make_fur`` on the
  bumpy torus; goal: the live update takes at most 1/3 of the re-bake;
* a 100k-vertex mesh: the live update, in ms, against an update of the same mesh without the
  modifier (the object re-evaluated, nothing shaded).

Each figure is the median of ``--repeat`` lamp turns (the re-bake includes the depsgraph update
that shows its colours). Writes benchmarks/results/live.json and, with matplotlib,
benchmarks/plots/live.png.

    .venv/bin/python benchmarks/bench_live.py [--repeat 5] [--strands 2408448]
"""

import argparse
import importlib
import json
import os
import pathlib
import statistics
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
import blender_wheel  # noqa: E402
from bench_bake import grid_mesh  # noqa: E402


def _median_update(bpy, lamp, repeat, before=None, after=None):
    """Median seconds of: turn the lamp, (``before``), evaluate the depsgraph, (``after``)."""
    times = []
    for i in range(repeat):
        lamp.rotation_euler[0] = 0.3 + 0.1 * (i % 5)
        lamp.rotation_euler[2] = 0.2 * i
        t = time.perf_counter()
        if before is not None:
            before()
        bpy.context.view_layer.update()
        if after is not None:
            after()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--strands", type=int, default=2_408_448)
    parser.add_argument("--output", default=str(ROOT / "benchmarks" / "results" / "live.json"))
    parser.add_argument("--plot", default=str(ROOT / "benchmarks" / "plots" / "live.png"))
    args = parser.parse_args()
    codim = blender_wheel.start()
    import bpy

    def module(name):
        return importlib.import_module(f"{codim.__name__}.operators.{name}")

    add, bake, fur = module("add"), module("bake"), module("fur")
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.codim.live_new_objects = False
    lamp = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(lamp)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -6.0, 3.0)
    scene.camera = camera
    results = {"repeat": args.repeat, "cpu_count": os.cpu_count()}

    surface = add.add_sampled("Bumpy Torus", codim.codim_addon.geometry.bumpy_torus(nu=256, nv=128))
    coat = fur.make_fur(surface, count=args.strands, length=0.15, segments=1, radius=0.002, seed=1)
    coat.codim.density = 0.5
    coat.codim.k_specular = 0.1
    surface.hide_viewport = True
    points = len(coat.data.points)
    bake.bake_object(coat, scene)  # the first bake makes the attribute and material

    def rebake():
        bake.bake_object(coat, scene)

    rebake_s = _median_update(bpy, lamp, args.repeat, before=rebake)
    coat.codim.live = True
    bpy.context.view_layer.update()
    live_s = _median_update(bpy, lamp, args.repeat)
    results["fur"] = {
        "strands": args.strands,
        "points": points,
        "rebake_s": round(rebake_s, 4),
        "live_s": round(live_s, 4),
        "live_over_rebake": round(live_s / rebake_s, 3),
        "goal": "live <= 1/3 of the re-bake",
    }
    bpy.data.objects.remove(coat)
    bpy.data.objects.remove(surface)

    mesh = grid_mesh(bpy, __import__("numpy"), 317, "Mesh100k")
    bpy.context.view_layer.update()
    plain_s = _median_update(bpy, lamp, args.repeat, before=mesh.data.update_tag)
    mesh.codim.live = True
    bpy.context.view_layer.update()
    mesh_live_s = _median_update(bpy, lamp, args.repeat)
    results["mesh"] = {
        "vertices": len(mesh.data.vertices),
        "update_without_modifier_ms": round(plain_s * 1e3, 2),
        "live_update_ms": round(mesh_live_s * 1e3, 2),
    }

    fur_r, mesh_r = results["fur"], results["mesh"]
    print(
        f"fur {fur_r['strands']:,} strands ({fur_r['points']:,} points): re-bake {fur_r['rebake_s']:.3f} s, "
        f"live {fur_r['live_s']:.3f} s, live / re-bake = {fur_r['live_over_rebake']:.2f} (goal <= 0.33)"
    )
    print(
        f"mesh {mesh_r['vertices']:,} vertices: update without the modifier "
        f"{mesh_r['update_without_modifier_ms']:.1f} ms, live update {mesh_r['live_update_ms']:.1f} ms"
    )
    out = pathlib.Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no plot (pip install -r benchmarks/requirements.txt)")
        return
    figure, (left, right) = plt.subplots(1, 2, figsize=(8, 3.2))
    left.bar(
        ["re-bake (numpy)", "live (Geometry Nodes)"], [fur_r["rebake_s"], fur_r["live_s"]], color=["#888888", "#d04050"]
    )
    left.axhline(fur_r["rebake_s"] / 3, color="k", ls="--", lw=1, label="goal: 1/3 of the re-bake")
    left.set_ylabel("seconds per lamp turn")
    left.set_title(f"fur, {fur_r['strands']:,} strands", fontsize=10)
    left.legend(fontsize=8)
    right.bar(
        ["no modifier", "live"],
        [mesh_r["update_without_modifier_ms"], mesh_r["live_update_ms"]],
        color=["#888888", "#d04050"],
    )
    right.set_ylabel("ms per update")
    right.set_title(f"mesh, {mesh_r['vertices']:,} vertices", fontsize=10)
    figure.tight_layout()
    plot = pathlib.Path(args.plot)
    plot.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(plot, dpi=110)
    print(f"wrote {plot}")


if __name__ == "__main__":
    main()
