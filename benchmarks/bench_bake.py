"""Bake benchmark: end-to-end bakes through the installed extension (tools/blender_wheel.start()),
split into read (Blender data -> numpy frames), shade (engine) and write (colour attribute and
display material), medians of several runs, for a 1M-vertex mesh, 4.8M hair-curve points
(600k strands x 8) and the re-bake of a 100k-vertex mesh (goal: < 30 ms). One Sun lamp, diffuse and
ambient, lit in 3-space. Prints a table and writes benchmarks/results/bake.json.

    .venv/bin/python benchmarks/bench_bake.py [--repeat 5]
"""

import argparse
import json
import os
import pathlib
import statistics
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
import blender_wheel  # noqa: E402


def grid_mesh(bpy, np, side, name):
    xs = np.linspace(-1.0, 1.0, side, dtype=np.float32)
    x, y = np.meshgrid(xs, xs, indexing="ij")
    z = 0.2 * np.sin(3 * x) * np.cos(3 * y)
    co = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(side - 1), np.arange(side - 1), indexing="ij")
    a = (i * side + j).ravel()
    quads = np.stack([a, a + side, a + side + 1, a + 1], axis=1).astype(np.int32)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(co))
    mesh.vertices.foreach_set("co", co.ravel())
    mesh.loops.add(quads.size)
    mesh.loops.foreach_set("vertex_index", quads.ravel())
    mesh.polygons.add(len(quads))
    mesh.polygons.foreach_set("loop_start", np.arange(0, quads.size, 4, dtype=np.int32))
    mesh.update(calc_edges=True)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def sun_and_camera(bpy):
    """An empty scene (new objects not live) with a Sun and a perspective camera at (0, -6, 3), the
    lamp turned and the camera watched by the live benchmarks. Returns (scene, lamp)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.codim.live_new_objects = False
    lamp = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(lamp)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -6.0, 3.0)
    scene.camera = camera
    return scene, lamp


def hair(bpy, np, strands, segments, name):
    rng = np.random.default_rng(0)
    roots = rng.uniform(-1, 1, size=(strands, 3)).astype(np.float32)
    dirs = rng.normal(size=(strands, 3)).astype(np.float32)
    t = np.linspace(0, 0.1, segments, dtype=np.float32)
    pts = (roots[:, None, :] + t[None, :, None] * dirs[:, None, :]).reshape(-1, 3)
    curves = bpy.data.hair_curves.new(name)
    curves.add_curves([segments] * strands)
    curves.position_data.foreach_set("vector", pts.ravel())
    obj = bpy.data.objects.new(name, curves)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def measure(modules, obj, scene, repeat):
    bake, gather, subject, bake_write = (modules[name] for name in ("bake", "gather", "subject", "write"))
    phases = {"read": [], "shade": [], "write": [], "total": []}
    for _ in range(repeat):
        t0 = time.perf_counter()
        gather.geometry(obj, subject.subject(obj), None)
        t1 = time.perf_counter()
        rgba, messages = bake.compute(obj, scene)
        t2 = time.perf_counter()
        bake_write.write(bake_write.Baked(obj, rgba, messages))
        t3 = time.perf_counter()
        bake.bake_object(obj, scene)
        t4 = time.perf_counter()
        phases["read"].append(t1 - t0)
        phases["shade"].append(max((t2 - t1) - (t1 - t0), 0.0))
        phases["write"].append(t3 - t2)
        phases["total"].append(t4 - t3)
    return {key: statistics.median(values) for key, values in phases.items()}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument(
        "--output",
        default=str(ROOT / "benchmarks" / "results" / "bake.json"),
        help="results file (default benchmarks/results/bake.json)",
    )
    args = parser.parse_args()
    codim = blender_wheel.start()
    import bpy
    import numpy as np

    modules = {name: blender_wheel.module(codim, name) for name in ("bake", "gather", "subject", "write")}
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.rotation_euler = (0.6, 0.2, 0.3)
    scene.collection.objects.link(sun)

    cases = [
        ("mesh 1M vertices", lambda: grid_mesh(bpy, np, 1000, "Mesh1M")),
        ("hair 4.8M points (600k x 8)", lambda: hair(bpy, np, 600_000, 8, "Hair")),
        ("mesh 100k vertices (re-bake)", lambda: grid_mesh(bpy, np, 317, "Mesh100k")),
    ]
    results = []
    for label, make in cases:
        obj = make()
        bpy.context.view_layer.update()
        modules["bake"].bake_object(obj, scene)  # first bake: creates the attribute and material, caches normals
        timing = measure(modules, obj, scene, args.repeat)
        results.append(
            {
                "case": label,
                "points": len(obj.data.attributes["position"].data),
                **{f"{k}_ms": round(v * 1e3, 2) for k, v in timing.items()},
            }
        )
        bpy.data.objects.remove(obj)

    print(f"{'case':32s} {'points':>10s} {'read ms':>9s} {'shade ms':>9s} {'write ms':>9s} {'total ms':>9s}")
    for r in results:
        print(
            f"{r['case']:32s} {r['points']:>10,d} {r['read_ms']:9.1f} {r['shade_ms']:9.1f} "
            f"{r['write_ms']:9.1f} {r['total_ms']:9.1f}"
        )
    out = pathlib.Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        json.dumps(
            {
                "repeat": args.repeat,
                "cpu_count": os.cpu_count(),
                "results": results,
                "goal": "re-bake of a 100k-vertex mesh < 30 ms",
            },
            indent=2,
        )
        + "\n"
    )
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
