"""Re-bake benchmark: the re-bake of Illustration 3's coat (2,408,448 one-segment fur strands,
4,816,896 points, on the bumpy torus, as bench_fur.py builds it, with the paper's furry-torus
material under a sun and a camera) after the sun turns, through the installed extension
(tests/blender_wheel.start()), against its floor.

The floor is what any re-bake must do on that many points: Blender reading the inputs (the
positions, and for fur the root normals and coat depths, by ``foreach_get``) and writing the
colours (``foreach_set`` of ``codim_shading``), plus the engine's ``shading.shade`` alone on the
very arrays the bake passes it (captured from the timed re-bake). The reads and the write are
timed as every re-bake meets the data: right after the depsgraph evaluated the previous bake's
write, when the evaluated copy shares the attribute arrays and Blender copies each one on its
first access through the Python API. The goal is a re-bake <= 1.5x that floor. Also
reported: a strict floor, the positions alone read and the colours written on arrays Blender owns
alone, which no re-bake after a depsgraph update meets. Also
measured: the same re-bake with the re-bake cache emptied first (what every re-bake cost before
the cache), the shading time inside the timed re-bakes, the cache's size, and whether the cached
colours equal an uncached computation bit for bit. Each repetition interleaves all of them (the
machine is shared: medians of ``--repeat``). Prints a table and writes
benchmarks/results/rebake.json (``--quick``: 100,000 strands, rebake_quick.json).

    .venv/bin/python benchmarks/bench_rebake.py [--repeat 7] [--quick]
"""

import argparse
import json
import math
import os
import pathlib
import platform
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
import bench_fur  # noqa: E402
import blender_wheel  # noqa: E402

GOAL = 1.5


class _Capture:
    """Wraps ``shading.shade`` as the bake module sees it: records the arguments of each call and
    the seconds it took."""

    def __init__(self, shade):
        self.shade = shade
        self.calls = []

    def __call__(self, *args, **kwargs):
        t = time.perf_counter()
        out = self.shade(*args, **kwargs)
        self.calls.append((args, kwargs, time.perf_counter() - t))
        return out


def _cache_mib(bake_cache):
    seen, total = set(), 0
    for entry in bake_cache._cache.values():
        g = entry.geometry
        for a in (*entry.inputs, g.points, g.basis, g.outward, *(g.fur or ())):
            if hasattr(a, "nbytes") and id(a) not in seen:
                seen.add(id(a))
                total += a.nbytes
    return total / 2**20


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--quick", action="store_true", help="100,000 strands instead of 2,408,448")
    parser.add_argument(
        "--output", help="results file (default benchmarks/results/rebake.json, rebake_quick.json with --quick)"
    )
    args = parser.parse_args()
    count = 100_000 if args.quick else bench_fur.SEGMENTS
    output = pathlib.Path(
        args.output or ROOT / "benchmarks" / "results" / ("rebake_quick.json" if args.quick else "rebake.json")
    )

    codim = blender_wheel.start()
    import bpy
    import numpy as np

    mods = {name: blender_wheel.module(codim, name) for name in ("fur", "add", "ndstore", "bake", "cache")}
    bake, ndstore = mods["bake"], mods["ndstore"]
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    surface = bench_fur._surface(codim, mods)
    obj = bench_fur._furry(bpy, mods, surface, count)
    sun = bench_fur._lit_scene(bpy, scene)
    bench_fur._paper_material(obj)
    bpy.context.view_layer.update()
    data = obj.data
    points = ndstore.point_count(data)

    def turn():
        sun.rotation_euler.z += math.radians(15)
        bpy.context.view_layer.update()

    capture = _Capture(bake.shading.shade)
    bake.shading.shade = capture  # the module object the bake calls through
    try:
        bake.clear_cache()
        bake.bake_object(obj, scene)  # first bake: the colour attribute, the material, the cache
        turn()
        bake.bake_object(obj, scene)  # warm
        positions = np.empty(points * 3, dtype=np.float32)
        attribute = data.attributes[ndstore.SHADING]
        colours = np.empty(points * 4, dtype=np.float32)
        attribute.data.foreach_get("color", colours)  # the baked colours, written back as the bake does
        normals = np.empty(points * 3, dtype=np.float32)
        depths = np.empty(points, dtype=np.float32)
        keys = (
            "rebake",
            "rebake_shade",
            "rebake_uncached",
            "read",
            "write",
            "read_met",
            "write_met",
            "read_fur_met",
            "shade",
        )
        times = {k: [] for k in keys}

        def timed(key, f, *f_args, **f_kwargs):
            t = time.perf_counter()
            f(*f_args, **f_kwargs)
            times[key].append(time.perf_counter() - t)

        for _ in range(args.repeat):
            turn()
            capture.calls.clear()
            timed("rebake", bake.bake_object, obj, scene)
            shade_args, shade_kwargs, seconds = capture.calls[-1]  # the arrays the cache holds: no extra memory
            times["rebake_shade"].append(seconds)

            # the floor as a re-bake meets the data: the depsgraph has evaluated the last write, so its
            # evaluated copy shares the attribute arrays and Blender copies each on its first access
            data.update_tag()
            turn()
            timed("read_met", data.attributes["position"].data.foreach_get, "vector", positions)
            timed(
                "read_fur_met",
                lambda: (
                    data.attributes[ndstore.ROOT_NORMAL].data.foreach_get("vector", normals),
                    data.attributes[ndstore.COAT_DEPTH].data.foreach_get("value", depths),
                ),
            )
            timed("write_met", attribute.data.foreach_set, "color", colours)
            # the strict floor: the same, on arrays Blender owns alone
            timed("read", data.attributes["position"].data.foreach_get, "vector", positions)
            timed("write", attribute.data.foreach_set, "color", colours)
            timed("shade", capture.shade, *shade_args, **shade_kwargs)
            capture.calls.clear()
            del shade_args, shade_kwargs

            turn()
            bake.clear_cache()
            bake.shading.shade = capture.shade  # nothing kept alive: what a re-bake did before the cache
            timed("rebake_uncached", bake.bake_object, obj, scene)
            bake.shading.shade = capture
        turn()
        bake.bake_object(obj, scene)
        cached, _ = bake.compute(obj, scene)
        stats = dict(bake.cache_stats)
        cache_mib = _cache_mib(mods["cache"])
        bake.clear_cache()
        uncached, _ = bake.compute(obj, scene)
    finally:
        bake.shading.shade = capture.shade

    ms = {k: 1e3 * statistics.median(v) for k, v in times.items()}
    strict = ms["read"] + ms["write"] + ms["shade"]
    floor_positions = ms["read_met"] + ms["write_met"] + ms["shade"]
    floor = floor_positions + ms["read_fur_met"]
    r = {key: round(value, 1) for key, value in ms.items()}
    results = {
        "strands": count,
        "points": points,
        "repeat": args.repeat,
        "machine": f"{platform.machine()} {os.cpu_count()} cpus (shared)",
        "blender": bpy.app.version_string,
        "python": platform.python_version(),
        "rebake_ms": r["rebake"],
        "rebake_shade_ms": r["rebake_shade"],
        "rebake_other_ms": round(ms["rebake"] - ms["rebake_shade"], 1),
        "rebake_uncached_ms": r["rebake_uncached"],
        "floor_read_positions_ms": r["read_met"],
        "floor_read_fur_inputs_ms": r["read_fur_met"],
        "floor_write_colours_ms": r["write_met"],
        "floor_shade_ms": r["shade"],
        "floor_ms": round(floor, 1),
        "ratio_to_floor": round(ms["rebake"] / floor, 3),
        "uncached_ratio_to_floor": round(ms["rebake_uncached"] / floor, 3),
        "floor_positions_only_ms": round(floor_positions, 1),
        "ratio_to_floor_positions_only": round(ms["rebake"] / floor_positions, 3),
        "strict_read_positions_ms": r["read"],
        "strict_write_colours_ms": r["write"],
        "strict_floor_ms": round(strict, 1),
        "ratio_to_strict_floor": round(ms["rebake"] / strict, 3),
        "goal": f"re-bake after a lamp turn <= {GOAL}x the floor (read the inputs + write the colours + shade)",
        "meets_goal": bool(ms["rebake"] / floor <= GOAL),
        "meets_goal_positions_only": bool(ms["rebake"] / floor_positions <= GOAL),
        "meets_goal_strict": bool(ms["rebake"] / strict <= GOAL),
        "cached_equals_uncached": bool(np.array_equal(cached, uncached)),
        "cache_mib": round(cache_mib, 1),
        "cache_stats_last_run": stats,
        "notes": (
            "floor: foreach_get of every input a fur bake reads (positions, root normals, coat depths) and "
            "foreach_set of the colours, right after the depsgraph evaluated the previous bake's write, as "
            "every re-bake finds the data (the evaluated copy shares the arrays and Blender copies each one "
            "on its first RNA access), plus shading.shade alone. positions only: the same without the fur "
            "inputs. strict: positions and colours on arrays Blender owns alone."
        ),
    }
    rows = [
        ("re-bake after a sun turn (cache warm)", "rebake_ms"),
        ("  of which shading.shade", "rebake_shade_ms"),
        ("  everything else (read, check, write)", "rebake_other_ms"),
        ("re-bake, cache emptied first", "rebake_uncached_ms"),
        ("floor: foreach_get positions", "floor_read_positions_ms"),
        ("floor: foreach_get root normals, depths", "floor_read_fur_inputs_ms"),
        ("floor: foreach_set codim_shading", "floor_write_colours_ms"),
        ("floor: shading.shade alone", "floor_shade_ms"),
        ("floor", "floor_ms"),
        ("floor, positions only", "floor_positions_only_ms"),
        ("strict: foreach_get positions", "strict_read_positions_ms"),
        ("strict: foreach_set codim_shading", "strict_write_colours_ms"),
        ("strict floor", "strict_floor_ms"),
    ]
    print(f"\nRe-bake of {count:,} fur strands ({points:,} points), medians of {args.repeat} ({results['machine']})")
    for label, key in rows:
        print(f"{label:42s} {results[key]:9.1f} ms")
    print(
        f"{'ratio to the floor (goal <= ' + str(GOAL) + ')':42s} {results['ratio_to_floor']:9.2f}"
        f"   (cache emptied: {results['uncached_ratio_to_floor']:.2f})"
    )
    print(f"{'ratio to the floor, positions only':42s} {results['ratio_to_floor_positions_only']:9.2f}")
    print(f"{'ratio to the strict floor':42s} {results['ratio_to_strict_floor']:9.2f}")
    print(f"{'cached colours == uncached':42s} {results['cached_equals_uncached']!s:>9s}")
    print(f"{'cache size':42s} {results['cache_mib']:9.1f} MiB")
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {output.relative_to(ROOT) if output.is_relative_to(ROOT) else output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
