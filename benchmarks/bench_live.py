"""Live shading benchmark: one depsgraph update after a lamp turns, with the "Codim Shading"
Geometry Nodes modifier (``Object.codim.live``) against a re-bake of the same object by the numpy
engine, in the same run, through the installed extension (tests/blender_wheel.start()):

* the paper's largest scene: 2,408,448 fur strands (4,816,896 points) grown by ``make_fur`` on the
  bumpy torus; goal: the live update takes at most 1/3 of the re-bake;
* a 100k-vertex mesh: the live update, in ms, against an update of the same mesh without the
  modifier (the object re-evaluated, nothing shaded);
* what the group's operations cost on the coat's 4.8M points: a chain of ten of each, linked to
  the stored colour, less the chain's input alone (the figures the group's design rests on).

Each figure is the median of ``--repeat`` lamp turns (the re-bake includes the depsgraph update
that shows its colours); the live and re-bake figures are interleaved over ``--rounds`` rounds and
the smallest round median is kept (the machine is shared). Also measured: the re-bake with its
cache emptied, the live update with Blender's own curve tangents instead of the kept ones, and the
Geometry Nodes floor (:func:`_floor_group`) for the same lamp turn. ``--baseline REV`` measures
this checkout and REV each in processes of their own, interleaved, in one run.
Writes benchmarks/results/live.json and, with matplotlib, benchmarks/plots/live.png.

    .venv/bin/python benchmarks/bench_live.py [--repeat 5] [--rounds 3] [--strands 2408448] [--segments 1]
        [--baseline ec07e6e]
"""

import argparse
import json
import os
import pathlib
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
import blender_wheel  # noqa: E402
from bench_bake import grid_mesh, sun_and_camera  # noqa: E402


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


COSTED = [("Math", op) for op in ("MULTIPLY", "DIVIDE", "MAXIMUM", "SQRT", "INVERSE_SQRT", "POWER", "EXPONENT")] + [
    ("VectorMath", op) for op in ("ADD", "MULTIPLY_ADD", "SCALE", "DOT_PRODUCT", "CROSS_PRODUCT", "NORMALIZE")
]


def _node_costs(bpy, obj, modifier, lamp, repeat):
    """ms per node of each operation in :data:`COSTED` on every point of ``obj``: a chain of ten,
    linked to the colour its live modifier stores, less the chain's input alone (in a copy of the
    group, so the live one is left as it was)."""
    tree = modifier.node_group.copy()
    group, modifier.node_group = modifier.node_group, tree
    store = next(
        n
        for n in tree.nodes
        if n.bl_idname == "GeometryNodeStoreNamedAttribute"
        and n.inputs[0].links
        and n.inputs[0].links[0].from_socket.name == "Curve"
    )
    value = next(s for s in store.inputs if s.name == "Value" and s.enabled)
    position = tree.nodes.new("GeometryNodeInputPosition").outputs[0]
    separate = tree.nodes.new("ShaderNodeSeparateXYZ")
    tree.links.new(position, separate.inputs[0])

    def timed(socket):
        tree.links.new(socket, value)
        obj.update_tag()
        bpy.context.view_layer.update()
        return min(_median_update(bpy, lamp, repeat) for _ in range(2))

    def chain(kind, operation):
        socket = position if kind == "VectorMath" else separate.outputs[0]
        for _ in range(10):
            node = tree.nodes.new(f"ShaderNode{kind}")
            node.operation = operation
            tree.links.new(socket, node.inputs[0])
            if operation == "CROSS_PRODUCT":
                tree.links.new(position, node.inputs[1])
            elif kind == "Math":
                node.inputs[1].default_value = 1.01
            else:
                node.inputs[1].default_value = (1.01, 1.0, 0.99)
            socket = node.outputs["Value" if operation == "DOT_PRODUCT" else 0]
            if operation == "DOT_PRODUCT":  # back to a vector for the next link
                combine = tree.nodes.new("ShaderNodeCombineXYZ")
                tree.links.new(socket, combine.inputs[0])
                socket = combine.outputs[0]
        return socket

    base = {"VectorMath": timed(position), "Math": timed(separate.outputs[0])}
    costs = {
        f"{kind} {operation}": round(max(timed(chain(kind, operation)) - base[kind], 0.0) * 1e3 / 10, 2)
        for kind, operation in COSTED
    }
    modifier.node_group = group
    bpy.data.node_groups.remove(tree)
    obj.update_tag()
    return costs


def _floor_group(bpy, lamp):
    """The Geometry Nodes floor: one colour per point stored, depending on the lamp (the point's
    position plus the lamp's rotation, from Object Info), nothing else computed."""
    tree = bpy.data.node_groups.new("Floor", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    group_in, group_out = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    info = tree.nodes.new("GeometryNodeObjectInfo")
    info.inputs["Object"].default_value = lamp
    add = tree.nodes.new("ShaderNodeVectorMath")
    tree.links.new(tree.nodes.new("GeometryNodeInputPosition").outputs[0], add.inputs[0])
    tree.links.new(info.outputs["Rotation"], add.inputs[1])
    store = tree.nodes.new("GeometryNodeStoreNamedAttribute")
    store.data_type, store.domain = "FLOAT_COLOR", "POINT"
    store.inputs["Name"].default_value = "codim_shading"
    tree.links.new(group_in.outputs[0], store.inputs[0])
    tree.links.new(add.outputs[0], next(s for s in store.inputs if s.name == "Value" and s.enabled))
    tree.links.new(store.outputs[0], group_out.inputs[0])
    return tree


def _compare(args):
    """This checkout and ``--baseline`` each measured in a process of its own, in this run."""
    import revisions

    work = pathlib.Path(tempfile.mkdtemp(prefix="codim-bench-live-"))
    zips = {"current": revisions.build_zip(None, work), "baseline": revisions.build_zip(args.baseline, work)}
    passed = ["--repeat", str(args.repeat), "--rounds", "1", "--strands", str(args.strands)]
    passed += ["--segments", str(args.segments)]
    rounds = {"current": [], "baseline": []}
    for _ in range(args.rounds):  # interleaved: the machine is shared
        for label, zip_path in zips.items():
            rounds[label].append(revisions.child(__file__, zip_path, passed))
    best = {label: min(runs, key=lambda r: r["fur"]["live_s"]) for label, runs in rounds.items()}
    results = {"baseline_revision": args.baseline, "command": " ".join(sys.argv[1:]), **best}
    results["live_current_over_baseline"] = round(
        best["current"]["fur"]["live_s"] / best["baseline"]["fur"]["live_s"], 3
    )
    out = pathlib.Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    for label, r in best.items():
        fur_r = r["fur"]
        print(
            f"{label}: live {fur_r['live_s'] * 1e3:.0f} ms, floor {fur_r.get('floor_s', float('nan')) * 1e3:.0f} ms, "
            f"live / floor {fur_r.get('live_over_floor', float('nan')):.2f}, mesh live {r['mesh']['live_update_ms']} ms"
        )
    print(f"live, this checkout / {args.baseline}: {results['live_current_over_baseline']:.3f}; wrote {out}")


def main():
    import revisions

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--strands", type=int, default=2_408_448)
    parser.add_argument("--segments", type=int, default=1, help="segments per strand (Codim's default is 2)")
    revisions.add_arguments(parser, "live", "a git revision to measure too, in processes of their own")
    args = parser.parse_args()
    if args.baseline:
        return _compare(args)
    codim = blender_wheel.start(zip_path=args.zip)
    import bpy

    def module(name):
        return blender_wheel.module(codim, name)

    add, bake, fur = module("add"), module("bake"), module("fur")
    scene, lamp = sun_and_camera(bpy)
    results = {"blender": bpy.app.version_string, "repeat": args.repeat, "cpu_count": os.cpu_count()}

    surface = add.add_sampled("Bumpy Torus", codim.codim_addon.geometry.bumpy_torus(nu=256, nv=128))
    coat = fur.make_fur(surface, count=args.strands, length=0.15, segments=args.segments, radius=0.002, seed=1)
    coat.codim.density = 0.5
    coat.codim.k_specular = 0.1
    surface.hide_viewport = True
    points = len(coat.data.points)
    bake.bake_object(coat, scene)  # the first bake makes the attribute and material

    def rebake():
        bake.bake_object(coat, scene)

    def rebake_cold():
        bake.clear_cache()
        bake.bake_object(coat, scene)

    def kept(modifier, on):
        item = next(
            i
            for i in modifier.node_group.interface.items_tree
            if getattr(i, "name", "") == "Analytic Frame" and i.in_out == "INPUT"
        )
        module("modifier_inputs").write(modifier, item.identifier, on)
        coat.update_tag()
        bpy.context.view_layer.update()

    rounds = {"rebake": [], "rebake_cold": [], "floor": [], "live": [], "live_blender_tangents": []}
    floor_group = _floor_group(bpy, lamp)
    for _ in range(args.rounds):
        coat.codim.live = False  # the re-bake as a user without Live has it
        bpy.context.view_layer.update()
        rounds["rebake"].append(_median_update(bpy, lamp, args.repeat, before=rebake))
        rounds["rebake_cold"].append(_median_update(bpy, lamp, args.repeat, before=rebake_cold))
        floor = coat.modifiers.new("Floor", "NODES")
        floor.node_group = floor_group
        bpy.context.view_layer.update()
        rounds["floor"].append(_median_update(bpy, lamp, args.repeat))
        coat.modifiers.remove(floor)
        coat.codim.live = True
        bpy.context.view_layer.update()
        modifier = module("codim_modifiers").live_modifier(coat)
        rounds["live"].append(_median_update(bpy, lamp, args.repeat))
        kept(modifier, False)
        rounds["live_blender_tangents"].append(_median_update(bpy, lamp, args.repeat))
        kept(modifier, True)
    best = {key: min(values) for key, values in rounds.items()}
    results["fur"] = {
        "strands": args.strands,
        "points": points,
        "rebake_s": round(best["rebake"], 4),
        "rebake_cache_emptied_s": round(best["rebake_cold"], 4),
        "live_s": round(best["live"], 4),
        "live_blender_tangents_s": round(best["live_blender_tangents"], 4),
        "live_over_rebake": round(best["live"] / best["rebake"], 3),
        "floor_s": round(best["floor"], 4),
        "live_over_floor": round(best["live"] / best["floor"], 3),
        "live_over_rebake_cache_emptied": round(best["live"] / best["rebake_cold"], 3),
        "rounds_ms": {key: [round(v * 1e3, 1) for v in values] for key, values in rounds.items()},
        "goal": "live <= 1/3 of the re-bake",
    }
    results["node_costs_ms"] = _node_costs(bpy, coat, module("codim_modifiers").live_modifier(coat), lamp, args.repeat)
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
        f"fur {fur_r['strands']:,} strands ({fur_r['points']:,} points): re-bake {fur_r['rebake_s']:.3f} s "
        f"(cache emptied {fur_r['rebake_cache_emptied_s']:.3f} s), live {fur_r['live_s']:.3f} s "
        f"(Blender's curve tangents {fur_r['live_blender_tangents_s']:.3f} s), "
        f"live / re-bake = {fur_r['live_over_rebake']:.2f} (goal <= 0.33)"
    )
    print("ms per node on every coat point: " + ", ".join(f"{k} {v}" for k, v in results["node_costs_ms"].items()))
    print(
        f"mesh {mesh_r['vertices']:,} vertices: update without the modifier "
        f"{mesh_r['update_without_modifier_ms']:.1f} ms, live update {mesh_r['live_update_ms']:.1f} ms"
    )
    out = pathlib.Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")
    if not args.plot:
        return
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
    left.set_title(f"fur, {fur_r['strands']:,} strands (Blender {results['blender']})", fontsize=10)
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
