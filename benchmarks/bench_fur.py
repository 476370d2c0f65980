"""Fur benchmark: Illustration 3's scale, 2,408,448 straight fur segments on the bumpy torus.

Run ``.venv/bin/python benchmarks/bench_fur.py [--quick] [--no-render] [--images DIR]`` from the repository root.
It builds the extension once, then runs every case in a fresh Python process (so peak memory is
that process's own ``ru_maxrss``), prints a table and writes benchmarks/results/fur.json. Cases:

* floor: what Blender itself needs to create that many two-point hair strands from ready numpy
  arrays (``add_curves`` + ``position_data.foreach_set``), the floor for any generator;
* generate: ``operators.fur.make_fur`` on the bumpy torus (2,408,448 strands x 1 segment, roots,
  normals, UVs, ROOT_NORMAL, COAT_DEPTH, radius), median of 3, with the process's peak RSS and
  its growth over the RSS before generating (goals: <= 2 s, <= 2 GiB);
* bake: ``operators.bake.bake_object`` of that coat with the paper's furry-torus material
  (k_a 0.1, k_d 0.9, k_s 0.1, rho 0.02, conditioned) under a sun and a camera, median of 3, and
  the re-bake after moving the light (goals <= 1 s each);
* render: Cycles CPU, 480 x 360, 16 samples, no denoising: time to a finished frame of the baked
  emission, versus the same coat with Cycles' Principled Hair BSDF under the same sun.

Times are wall-clock on a shared 2-core machine: expect noise of tens of percent.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
SEGMENTS = 2_408_448
LENGTH = 0.12
RADIUS = 0.0015


def _rss_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _start(zip_path):
    import blender_wheel

    codim = blender_wheel.start(zip_path=zip_path)

    import bpy

    bpy.ops.wm.read_homefile(use_empty=True)
    mods = {name: blender_wheel.module(codim, name) for name in ("fur", "add", "ndstore")}
    try:
        mods["bake"] = blender_wheel.module(codim, "bake")
    except ImportError:
        mods["bake"] = None
    return codim, bpy, mods


def _surface(codim, mods):
    return mods["add"].add_sampled("Bumpy Torus", codim.codim_addon.geometry.bumpy_torus(nu=256, nv=128))


def case_floor(zip_path, count):
    import numpy as np

    codim, bpy, mods = _start(zip_path)
    rng = np.random.default_rng(0)
    points = rng.random((count * 2, 3), dtype=np.float32)
    times = []
    for _ in range(3):
        t = time.perf_counter()
        curves = bpy.data.hair_curves.new("floor")
        curves.add_curves([2] * count)
        curves.position_data.foreach_set("vector", points.ravel())
        times.append(time.perf_counter() - t)
        bpy.data.hair_curves.remove(curves)
    return {"floor_s": statistics.median(times)}


def _furry(bpy, mods, surface, count):
    return mods["fur"].make_fur(surface, count=count, length=LENGTH, segments=1, radius=RADIUS, seed=1)


def case_generate(zip_path, count):
    codim, bpy, mods = _start(zip_path)
    surface = _surface(codim, mods)
    rss_before = _rss_mib()
    times = []
    for i in range(3):
        t = time.perf_counter()
        obj = _furry(bpy, mods, surface, count)
        times.append(time.perf_counter() - t)
        if i == 0:
            rss_peak = _rss_mib()
            points = len(obj.data.points)
        data = obj.data
        bpy.data.objects.remove(obj)
        bpy.data.hair_curves.remove(data)
    return {
        "generate_s": statistics.median(times),
        "generate_min_s": min(times),
        "points": points,
        "rss_before_mib": rss_before,
        "rss_peak_mib": rss_peak,
        "rss_growth_mib": rss_peak - rss_before,
    }


def _lit_scene(bpy, scene):
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.energy = 3.0
    sun.rotation_euler = (math.radians(40), 0.0, math.radians(30))
    scene.collection.objects.link(sun)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = (0.0, -6.5, 4.5)
    camera.rotation_euler = (math.radians(55), 0.0, 0.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    return sun


def _paper_material(obj):
    s = obj.codim
    s.color = (0.85, 0.55, 0.3)
    s.k_ambient, s.k_diffuse, s.k_specular, s.shininess = 0.1, 0.9, 0.1, 20.0
    s.density = 0.02
    s.condition = True
    s.space = "PROJECTED"


def _render_seconds(bpy, scene, path=None):
    if path:
        scene.render.filepath = path
        scene.render.image_settings.file_format = "PNG"
    t = time.perf_counter()
    bpy.ops.render.render(write_still=bool(path))
    return time.perf_counter() - t


def case_bake(zip_path, count, render, images=None):
    codim, bpy, mods = _start(zip_path)
    if mods["bake"] is None or not hasattr(mods["bake"], "bake_object"):
        return {"bake": "operators/bake.py has no bake_object yet"}
    scene = bpy.context.scene
    surface = _surface(codim, mods)
    obj = _furry(bpy, mods, surface, count)
    sun = _lit_scene(bpy, scene)
    _paper_material(obj)
    bpy.context.view_layer.update()
    bake = mods["bake"].bake_object
    times = []
    for _ in range(3):
        t = time.perf_counter()
        bake(obj, scene)
        times.append(time.perf_counter() - t)
    rebake = []
    for _ in range(3):
        sun.rotation_euler.z += math.radians(15)
        bpy.context.view_layer.update()
        t = time.perf_counter()
        bake(obj, scene)
        rebake.append(time.perf_counter() - t)
    out = {
        "bake_s": statistics.median(times),
        "rebake_after_light_move_s": statistics.median(rebake),
        "bake_rss_peak_mib": _rss_mib(),
    }
    if not render:
        return out
    r = scene.render
    r.engine = "CYCLES"
    r.resolution_x, r.resolution_y, r.resolution_percentage = 480, 360, 100
    scene.cycles.device = "CPU"
    scene.cycles.samples = 16
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    out["render_baked_emission_s"] = _render_seconds(bpy, scene, images and f"{images}/fur_baked.png")
    hair = bpy.data.materials.new("Principled Hair")
    nodes = hair.node_tree.nodes
    nodes.clear()
    bsdf = nodes.new("ShaderNodeBsdfHairPrincipled")
    output = nodes.new("ShaderNodeOutputMaterial")
    hair.node_tree.links.new(bsdf.outputs[0], output.inputs["Surface"])
    obj.data.materials.clear()
    obj.data.materials.append(hair)
    out["render_principled_hair_s"] = _render_seconds(bpy, scene, images and f"{images}/fur_principled_hair.png")
    return out


def _child(args):
    count = args.count
    result = {
        "floor": lambda: case_floor(args.zip, count),
        "generate": lambda: case_generate(args.zip, count),
        "bake": lambda: case_bake(args.zip, count, not args.no_render, args.images),
    }[args.case]()
    print("RESULT " + json.dumps(result), flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100,000 segments instead of 2,408,448")
    parser.add_argument("--no-render", action="store_true", help="skip the two Cycles renders")
    parser.add_argument("--images", help="also save the two renders as PNG into this folder")
    parser.add_argument("--case", choices=("floor", "generate", "bake"), help=argparse.SUPPRESS)
    parser.add_argument("--zip", help=argparse.SUPPRESS)
    parser.add_argument("--count", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.count is None:
        args.count = 100_000 if args.quick else SEGMENTS
    if args.case:
        return _child(args)

    import blender_wheel

    zip_path = blender_wheel.build(tempfile.mkdtemp(prefix="codim-bench-fur-"))
    results = {
        "segments": args.count,
        "strands": args.count,
        "segments_per_strand": 1,
        "machine": f"{platform.machine()} {os.cpu_count()} cpus (shared)",
        "python": platform.python_version(),
    }
    for case in ("floor", "generate", "bake"):
        command = [sys.executable, __file__, "--case", case, "--zip", str(zip_path), "--count", str(args.count)]
        if args.no_render:
            command.append("--no-render")
        if args.images:
            command += ["--images", str(pathlib.Path(args.images).resolve())]
        done = subprocess.run(command, capture_output=True, text=True)
        lines = [line for line in done.stdout.splitlines() if line.startswith("RESULT ")]
        if done.returncode != 0 or not lines:
            results[case] = f"failed: {done.stderr.strip().splitlines()[-1:] or done.returncode}"
            continue
        results.update(json.loads(lines[-1][len("RESULT ") :]))

    rows = [
        ("Blender floor: add_curves + foreach_set", "floor_s", "s", None),
        ("make_fur (median of 3)", "generate_s", "s", 2.0),
        ("make_fur peak RSS of the process", "rss_peak_mib", "MiB", 2048),
        ("make_fur RSS growth", "rss_growth_mib", "MiB", None),
        ("bake_object (median of 3)", "bake_s", "s", 1.0),
        ("re-bake after moving the light", "rebake_after_light_move_s", "s", 1.0),
        ("bake process peak RSS (generate + bake)", "bake_rss_peak_mib", "MiB", None),
        ("Cycles 480x360 16 spp, baked emission", "render_baked_emission_s", "s", None),
        ("Cycles 480x360 16 spp, Principled Hair", "render_principled_hair_s", "s", None),
    ]
    print(f"\nFur at {args.count:,} segments ({results['machine']})")
    print(f"{'case':46s} {'value':>10s}  goal")
    for label, key, unit, goal in rows:
        value = results.get(key)
        text = f"{value:10.3f}" if isinstance(value, float) else f"{str(value):>10s}"
        print(f"{label:46s} {text} {unit:3s} {'<= ' + str(goal) if goal else ''}")
    for key, value in results.items():
        if isinstance(value, str) and value.startswith("failed"):
            print(f"{key}: {value}")
    out = ROOT / "benchmarks" / "results" / ("fur_quick.json" if args.quick else "fur.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
