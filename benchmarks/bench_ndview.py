"""n-D view benchmark: one turn in 4-space of an object lit in 4-space, with the "Codim
View" Geometry Nodes modifier (Live on: set one n-D rotation angle, then one depsgraph update)
against the path before it (``--baseline b75550d``: the property update re-projects the object in
Python, then the object is re-baked by the numpy engine, then the update that shows both), each
build in processes of its own, in the same run (``revisions.build_zip``, ``revisions.child``):

* a 262,144-vertex Clifford torus (``codim.add_torus``, 512 x 512), lit in 4-space with specular
  (k_s 0.3); goal: the live turn takes at most 1/4 of the old path's;
* fur on a Clifford torus, 1,000,000 strands (``codim.add_fur``, 2 segments: 3,000,000 points),
  lit in 4-space with specular, turned by its surface's rotation (the fur follows it: re-projected
  with it before, driven by its surface's View inputs now), re-baking the fur;
* the cost per n (4, 5, 6, 8): a formula surface of ``codim.add_parametric`` with the same point
  count in each n, lit in n-space: one live turn, the same turn with the view alone (Live off), the
  old path, and the nodes of its View group (with the groups it uses).

Cold is the first turn after the object was made (and, new: made Live; old: baked once) and shown;
warm is the median of the ``--repeat`` turns after it (``--fur-repeat`` for the fur), each in the
next coordinate plane. New builds are timed through the scripting API (``obj.codim.rotation[i] =
a``, whose proxy writes the View modifier's input) and through the modifier input itself (what a
keyframe or driver sets); the Python part of each is reported apart from the depsgraph update. New
builds also time the view alone (Live off) and the Geometry Nodes floor (:func:`_floor_group`: Set
Position from three stored coordinates times an input, on the same object, its own modifiers
hidden; for the fur also with its curves drawn as polylines, as its View draws them in the
viewport). The measured processes run numpy with one BLAS thread (``--blas-threads``): on the
shared machine the old re-projection's matrix products took several times longer with BLAS's
default threads, which would flatter the new path. Writes
benchmarks/results/ndview.json and, with matplotlib, benchmarks/plots/ndview.png.

    .venv/bin/python benchmarks/bench_ndview.py --baseline b75550d [--repeat 7] [--resolution 512]
        [--strands 1000000] [--fur-repeat 3] [--dimensions 4 5 6 8] [--nd-resolution 512] [--rounds 1]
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
from bench_bake import sun_and_camera  # noqa: E402

K_SPECULAR = 0.3
FORMULAS = ("cos(u)", "sin(u)", "cos(v)", "sin(v)", "0.5*cos(u+v)", "0.5*sin(u+v)", "0.5*cos(u-v)", "0.5*sin(u-v)")
"""x1..x8 of the formula surfaces: a torus of circles in (x1, x2), (x3, x4), then the diagonals
u + v and u - v; n = 5 takes x5 = 0.5 sin(u + 2v) (a graph over the torus, immersed in 5-space)."""


def formulas(n):
    out = list(FORMULAS[:n])
    if n == 5:
        out[4] = "0.5*sin(u+2*v)"
    return out


def _ms(seconds):
    return round(seconds * 1e3, 2)


class Session:
    """The bpy of one extension build: which path it has (the View modifier or the old
    re-projection) and the turns of that path, each returning its parts in seconds."""

    def __init__(self, codim, bpy, space="AMBIENT"):
        self.codim, self.bpy, self.space = codim, bpy, space
        try:
            self.view_nodes = self.module("view_nodes")
        except ModuleNotFoundError:  # a revision before the View modifier
            self.view_nodes = None
        self.new = self.view_nodes is not None
        self.bake = self.module("bake")
        self.modifier_inputs = self.module("modifier_inputs") if self.new else None

    def module(self, name):
        return blender_wheel.module(self.codim, name)

    def update(self):
        self.bpy.context.view_layer.update()

    def prepare(self, obj, live=True):
        """Lit in n-space (``--space PROJECTED``: in 3-space) with specular; new builds: Live on
        (the View modifier lights it in n-space, the live modifier in 3-space) unless ``live`` is
        False (the view alone); old builds: baked once. Returns the seconds it took, with the
        update that shows it."""
        obj.codim.space = self.space
        obj.codim.k_specular = K_SPECULAR
        self.update()
        started = time.perf_counter()
        if self.new and live:
            obj.codim.live = True
            lit = self.view_nodes.read(self.module("codim_modifiers").view_modifier(obj), self.view_nodes.LIT, False)
            if lit != (self.space == "AMBIENT") or not obj.codim.live:
                raise RuntimeError(f"{obj.name}: Live on but not lit in {self.space} ({obj.codim.note!r})")
        elif not self.new:
            self.bake.bake_object(obj, self.bpy.context.scene)
        self.update()
        return time.perf_counter() - started

    def turn(self, owner, baked, i, angle, direct=False):
        """Turn ``owner`` in plane ``i`` to ``angle``; returns {part: seconds}. New builds: the
        angle written (``owner.codim.rotation[i]``, or with ``direct`` the modifier input), one
        update. Old builds: the property update's re-projection, the re-bake of ``baked``, the
        update that shows them."""
        parts = {}
        t0 = time.perf_counter()
        if direct:
            mod = self.module("codim_modifiers").view_modifier(owner)
            name = list(self.view_nodes.identifiers(mod))[i]  # the planes come first
            self.modifier_inputs.write(mod, self.view_nodes.identifiers(mod)[name], angle)
            owner.update_tag()  # as an F-curve's or driver's write tags it
        else:
            owner.codim.rotation[i] = angle
        t1 = time.perf_counter()
        parts["set_s" if self.new else "reproject_s"] = t1 - t0
        if not self.new:
            self.bake.bake_object(baked, self.bpy.context.scene)
            t2 = time.perf_counter()
            parts["rebake_s"] = t2 - t1
            t1 = t2
        self.update()
        parts["update_s"] = time.perf_counter() - t1
        parts["total_s"] = time.perf_counter() - t0
        return parts

    def turns(self, owner, baked, planes, repeat, start=0.0, direct=False):
        """Cold (the first turn) and warm (medians of ``repeat`` more), in ms, each part."""
        runs = [self.turn(owner, baked, t % planes, start + 0.1 * (t + 1), direct=direct) for t in range(repeat + 1)]
        cold = {key.replace("_s", "_ms"): _ms(value) for key, value in runs[0].items()}
        warm = {key.replace("_s", "_ms"): _ms(statistics.median(r[key] for r in runs[1:])) for key in runs[0]}
        return {"cold": cold, "warm": warm, "turns_ms": [_ms(r["total_s"]) for r in runs]}

    def nodes(self, obj):
        """Nodes of ``obj``'s View group and of the groups it uses (each counted once)."""
        if not self.new:
            return None
        seen, stack, count = set(), [self.module("codim_modifiers").view_modifier(obj).node_group], 0
        while stack:
            tree = stack.pop()
            if tree is None or tree.name in seen:
                continue
            seen.add(tree.name)
            count += len(tree.nodes)
            stack.extend(n.node_tree for n in tree.nodes if n.bl_idname == "GeometryNodeGroup")
        return {
            "group": len(self.module("codim_modifiers").view_modifier(obj).node_group.nodes),
            "with_subgroups": count,
        }


def _floor_group(bpy, poly=False):
    """The Geometry Nodes floor of an n-D turn: the positions set from three stored n-D coordinates
    times one input (the angle's stand-in), nothing else computed (``Floor`` input "Scale"); with
    ``poly``, curves then drawn as polylines (Set Spline Type), as the fur's View draws them in the
    viewport (Blender evaluates its default Catmull-Rom curves at 12 points a segment)."""
    tree = bpy.data.node_groups.new("Floor", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Scale", in_out="INPUT", socket_type="NodeSocketFloat")
    group_in, group_out = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    combine = tree.nodes.new("ShaderNodeCombineXYZ")
    for i in range(3):
        read = tree.nodes.new("GeometryNodeInputNamedAttribute")
        read.data_type = "FLOAT"
        read.inputs["Name"].default_value = f"codim_p{i}"
        scale = tree.nodes.new("ShaderNodeMath")
        scale.operation = "MULTIPLY"
        tree.links.new(read.outputs["Attribute"], scale.inputs[0])
        tree.links.new(group_in.outputs["Scale"], scale.inputs[1])
        tree.links.new(scale.outputs[0], combine.inputs[i])
    position = tree.nodes.new("GeometryNodeSetPosition")
    tree.links.new(group_in.outputs["Geometry"], position.inputs["Geometry"])
    tree.links.new(combine.outputs[0], position.inputs["Position"])
    drawn = position.outputs[0]
    if poly:
        spline_type = tree.nodes.new("GeometryNodeCurveSplineType")
        spline_type.spline_type = "POLY"
        tree.links.new(drawn, spline_type.inputs["Curve"])
        drawn = spline_type.outputs[0]
    tree.links.new(drawn, group_out.inputs[0])
    return tree


def _floor(s, obj, repeat, poly=False):
    """Median ms of one update after the floor group's input changes, on ``obj`` with its own
    modifiers hidden (``poly``: :func:`_floor_group`'s)."""
    bpy = s.bpy
    shown = [m for m in obj.modifiers if m.show_viewport]
    for m in shown:
        m.show_viewport = False
    mod = obj.modifiers.new("Floor", "NODES")
    mod.node_group = _floor_group(bpy, poly)
    identifier = next(i.identifier for i in mod.node_group.interface.items_tree if getattr(i, "name", "") == "Scale")
    s.update()
    times = []
    for t in range(repeat):
        started = time.perf_counter()
        s.modifier_inputs.write(mod, identifier, 1.0 + 0.01 * (t + 1))
        obj.update_tag()
        s.update()
        times.append(time.perf_counter() - started)
    tree = mod.node_group
    obj.modifiers.remove(mod)
    bpy.data.node_groups.remove(tree)
    for m in shown:
        m.show_viewport = True
    s.update()
    return _ms(statistics.median(times))


def _torus(s, args):
    bpy = s.bpy
    sun_and_camera(bpy)
    started = time.perf_counter()
    bpy.ops.codim.add_torus(dimension=4, resolution_u=args.resolution, resolution_v=args.resolution)
    obj = bpy.context.active_object
    made = time.perf_counter() - started
    prepared = s.prepare(obj)
    row = {"vertices": len(obj.data.vertices), "add_s": round(made, 3), "prepare_s": round(prepared, 3)}
    row.update(s.turns(obj, obj, 6, args.repeat))
    if s.new:
        row["direct"] = s.turns(obj, obj, 6, args.repeat, start=1.0, direct=True)
        obj.codim.live = False  # the view alone: positions and tangents, nothing lit
        s.update()
        row["view_only"] = s.turns(obj, obj, 6, args.repeat, start=2.0)
        row["nodes"] = s.nodes(obj)
        row["floor_ms"] = _floor(s, obj, args.repeat)
    print(f"torus: {json.dumps(row)}", file=sys.stderr, flush=True)
    return row


def _fur(s, args):
    bpy = s.bpy
    sun_and_camera(bpy)
    bpy.ops.codim.add_torus(dimension=4)
    surface = bpy.context.active_object
    started = time.perf_counter()
    if bpy.ops.codim.add_fur(count=args.strands) != {"FINISHED"}:
        raise RuntimeError("add_fur failed")
    fur = bpy.context.active_object
    made = time.perf_counter() - started
    prepared = s.prepare(fur)
    row = {
        "strands": args.strands,
        "points": len(fur.data.points),
        "surface_vertices": len(surface.data.vertices),
        "add_fur_s": round(made, 3),
        "prepare_s": round(prepared, 3),
    }
    row.update(s.turns(surface, fur, 6, args.fur_repeat))
    if s.new:
        row["fur_group"] = s.module("codim_modifiers").view_modifier(fur).node_group.name
        row["nodes"] = s.nodes(fur)
        row["floor_ms"] = _floor(s, fur, args.fur_repeat)
        row["floor_poly_ms"] = _floor(s, fur, args.fur_repeat, poly=True)
        fur.codim.live = False  # the view alone: positions and tangents, nothing lit
        s.update()
        row["view_only"] = s.turns(surface, fur, 6, args.fur_repeat, start=2.0)
    print(f"fur: {json.dumps(row)}", file=sys.stderr, flush=True)
    return row


def _per_n(s, args):
    bpy = s.bpy
    rows = []
    for n in args.dimensions:
        sun_and_camera(bpy)
        values = {f"x{i + 1}": f for i, f in enumerate(formulas(n))}
        r = args.nd_resolution
        started = time.perf_counter()
        if bpy.ops.codim.add_parametric(dimension=n, resolution_u=r, resolution_v=r, **values) != {"FINISHED"}:
            raise RuntimeError(f"add_parametric n={n} failed")
        obj = bpy.context.active_object
        made = time.perf_counter() - started
        if obj.codim.ambient_dimension != n:
            raise RuntimeError(f"asked for n = {n}, got {obj.codim.ambient_dimension}")
        prepared = s.prepare(obj)
        planes = n * (n - 1) // 2
        row = {"n": n, "vertices": len(obj.data.vertices), "add_s": round(made, 3), "prepare_s": round(prepared, 3)}
        row.update(s.turns(obj, obj, planes, args.repeat))
        if s.new:
            obj.codim.live = False
            s.update()
            row["view_only"] = s.turns(obj, obj, planes, args.repeat, start=2.0)
            row["nodes"] = s.nodes(obj)
        rows.append(row)
        print(f"n = {n}: {json.dumps(row)}", file=sys.stderr, flush=True)
        bpy.data.objects.remove(obj)
    return rows


def measure(args):
    codim = blender_wheel.start(zip_path=args.zip)
    import bpy

    s = Session(codim, bpy, args.space)
    results = {"blender": bpy.app.version_string, "path": "view modifier" if s.new else "re-projection + re-bake"}
    results["cpu_count"] = os.cpu_count()
    results["openblas_num_threads"] = os.environ.get("OPENBLAS_NUM_THREADS")
    results["load_average_at_start"] = os.getloadavg()
    if "torus" in args.cases:
        results["torus"] = _torus(s, args)
    if "fur" in args.cases:
        results["fur"] = _fur(s, args)
    if "n" in args.cases:
        results["per_n"] = _per_n(s, args)
    results["load_average_at_end"] = os.getloadavg()
    return results


def _ratio(new, old, key="total_ms"):
    return round(new[key] / old[key], 3)


def _compare(args):
    import revisions

    if args.blas_threads:  # the children's numpy: see --blas-threads
        os.environ["OPENBLAS_NUM_THREADS"] = str(args.blas_threads)
    work = pathlib.Path(tempfile.mkdtemp(prefix="codim-bench-ndview-"))
    zips = {"current": revisions.build_zip(None, work), "baseline": revisions.build_zip(args.baseline, work)}
    passed = [
        "--repeat",
        str(args.repeat),
        "--fur-repeat",
        str(args.fur_repeat),
        "--resolution",
        str(args.resolution),
        "--strands",
        str(args.strands),
    ]
    passed += ["--nd-resolution", str(args.nd_resolution), "--dimensions", *map(str, args.dimensions)]
    passed += ["--cases", *args.cases, "--space", args.space]
    rounds = {"current": [], "baseline": []}
    for _ in range(args.rounds):  # interleaved: the machine is shared
        for label, zip_path in zips.items():
            rounds[label].append(revisions.child(__file__, zip_path, passed))
    first = next(iter(args.cases))
    key = {"torus": lambda r: r["torus"]["warm"]["total_ms"], "fur": lambda r: r["fur"]["warm"]["total_ms"]}.get(
        first, lambda r: sum(row["warm"]["total_ms"] for row in r["per_n"])
    )
    best = {label: min(runs, key=key) for label, runs in rounds.items()}
    results = {"baseline_revision": args.baseline, "command": " ".join(sys.argv[1:]), "rounds": args.rounds, **best}
    new, old = best["current"], best["baseline"]
    ratios = {}
    for case in ("torus", "fur"):
        if case in new and case in old:
            ratios[case] = {when: _ratio(new[case][when], old[case][when]) for when in ("cold", "warm")}
    if "per_n" in new and "per_n" in old:
        ratios["per_n"] = {
            str(a["n"]): {when: _ratio(a[when], b[when]) for when in ("cold", "warm")}
            for a, b in zip(new["per_n"], old["per_n"])
        }
    results["new_over_old"] = ratios
    results["goal"] = "the live turn <= 1/4 of re-projection + re-bake (torus, warm)"
    revisions.write_results(args.output, results)
    _print(results)
    if args.plot:
        _plot(results, args.plot)


def _print(results):
    new, old = results["current"], results["baseline"]
    for case in ("torus", "fur"):
        if case not in new:
            continue
        for when in ("cold", "warm"):
            a, b = new[case][when], old[case][when]
            if "reproject_ms" in b:
                parts = f"re-projection {b['reproject_ms']:.1f} + re-bake {b['rebake_ms']:.1f}"
            else:  # a baseline with the View modifier too
                parts = f"set {b['set_ms']:.1f}"
            print(
                f"{case} {when}: live {a['total_ms']:.1f} ms (set {a['set_ms']:.1f} + update {a['update_ms']:.1f}); "
                f"before {b['total_ms']:.1f} ms ({parts} + update {b['update_ms']:.1f}); "
                f"live / before {results['new_over_old'][case][when]:.3f}"
            )
        print(
            f"{case}: view alone (Live off) {new[case]['view_only']['warm']['total_ms']:.1f} ms, Geometry Nodes "
            f"floor {new[case]['floor_ms']:.1f} ms, live warm / floor "
            f"{new[case]['warm']['total_ms'] / new[case]['floor_ms']:.1f}"
        )
        if "floor_poly_ms" in new[case]:
            print(
                f"{case}: floor drawn as polylines {new[case]['floor_poly_ms']:.1f} ms, live warm / that floor "
                f"{new[case]['warm']['total_ms'] / new[case]['floor_poly_ms']:.1f}"
            )
    for a, b in zip(new.get("per_n", []), old.get("per_n", [])):
        print(
            f"n = {a['n']} ({a['vertices']:,} vertices, {a['nodes']['with_subgroups']} nodes): live warm "
            f"{a['warm']['total_ms']:.1f} ms (view alone {a['view_only']['warm']['total_ms']:.1f} ms), before "
            f"{b['warm']['total_ms']:.1f} ms; cold {a['cold']['total_ms']:.1f} / {b['cold']['total_ms']:.1f} ms"
        )


def _merged(paths):
    """One comparison from saved ones: each later file's cases (torus, fur, per_n) replace an earlier's."""
    merged = None
    for path in paths:
        results = json.loads(pathlib.Path(path).read_text())
        if merged is None:
            merged = results
            continue
        for side in ("current", "baseline"):
            merged[side].update(
                {case: results[side][case] for case in ("torus", "fur", "per_n") if case in results[side]}
            )
    return merged


def _plot(results, path):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no plot (pip install -r benchmarks/requirements.txt)")
        return
    new, old = results["current"], results["baseline"]
    cases = [c for c in ("torus", "fur") if c in new and c in old]
    panels = len(cases) + (1 if "per_n" in new else 0)
    figure, axes = plt.subplots(1, panels, figsize=(4.2 * panels, 3.6), squeeze=False)
    axes = list(axes[0])
    parts_old = (("reproject_ms", "re-projection (Python)", "#bbbbbb"), ("rebake_ms", "re-bake (numpy)", "#888888"))
    parts_old += (("update_ms", "depsgraph update", "#555555"),)
    parts_new = (("set_ms", "angle set (Python)", "#f0a0a8"), ("update_ms", "depsgraph update", "#d04050"))
    for ax, case in zip(axes, cases):
        x, labels = 0, []
        for when in ("cold", "warm"):
            for label, row, parts in ((f"before\n{when}", old, parts_old), (f"live\n{when}", new, parts_new)):
                bottom = 0.0
                for key, name, colour in parts:
                    value = row[case][when][key]
                    ax.bar(x, value, bottom=bottom, color=colour, label=name if when == "cold" else None)
                    bottom += value
                labels.append(label)
                x += 1
            warm_old = old[case][when]["total_ms"]
            ax.hlines(warm_old / 4, x - 2.4, x - 0.6, colors="k", linestyles="--", lw=1)
            ax.hlines(new[case]["floor_ms"], x - 1.4, x - 0.6, colors="#2060c0", linestyles=":", lw=1.5)
        ax.set_xticks(range(len(labels)), labels, fontsize=8)
        ax.set_ylabel("ms per n-D turn")
        size = f"{new['torus']['vertices']:,} vertices" if case == "torus" else f"{new['fur']['strands']:,} strands"
        ax.set_title(f"{'Clifford torus' if case == 'torus' else 'fur on it'}, {size}", fontsize=10)
        ax.set_ylim(
            0, 1.45 * max(old[case]["cold"]["total_ms"], old[case]["warm"]["total_ms"], new[case]["cold"]["total_ms"])
        )
        ax.legend(
            fontsize=6,
            ncol=2,
            loc="upper center",
            title="dashed: 1/4 of before; dotted: Geometry Nodes floor",
            title_fontsize=6,
        )
    if "per_n" in new:
        ax = axes[-1]
        ns = [r["n"] for r in new["per_n"]]
        ax.plot(ns, [r["warm"]["total_ms"] for r in new["per_n"]], "o-", color="#d04050", label="live (lit in n-space)")
        ax.plot(
            ns, [r["view_only"]["warm"]["total_ms"] for r in new["per_n"]], "^-", color="#f0a0a8", label="view alone"
        )
        if "per_n" in old:
            ax.plot(ns, [r["warm"]["total_ms"] for r in old["per_n"]], "s--", color="#888888", label="before")
        ax.set_xlabel("n")
        ax.set_ylabel("ms per turn (warm)")
        ax.set_xticks(ns)
        ax.set_title(f"formula surface, {new['per_n'][0]['vertices']:,} vertices", fontsize=10)
        twin = ax.twinx()
        twin.plot(ns, [r["nodes"]["with_subgroups"] for r in new["per_n"]], "x:", color="k", label="nodes")
        twin.set_ylabel("nodes of the View group")
        handles = ax.get_legend_handles_labels()
        extra = twin.get_legend_handles_labels()
        ax.legend(handles[0] + extra[0], handles[1] + extra[1], fontsize=7)
    figure.suptitle(
        f"n-D turn, lit in n-space: live against {results['baseline_revision']} (Blender {new['blender']}, "
        "shared 2-core machine)",
        fontsize=10,
    )
    figure.tight_layout()
    plot = pathlib.Path(path)
    plot.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(plot, dpi=110)
    print(f"wrote {plot}")


def main():
    import revisions

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="warm turns after the cold one")
    parser.add_argument("--rounds", type=int, default=1, help="interleaved rounds of both builds; the best is kept")
    parser.add_argument("--resolution", type=int, default=512, help="the Clifford torus: resolution x resolution")
    parser.add_argument("--strands", type=int, default=1_000_000)
    parser.add_argument("--fur-repeat", type=int, default=3, help="warm turns of the fur (seconds each)")
    parser.add_argument("--dimensions", type=int, nargs="+", default=[4, 5, 6, 8])
    parser.add_argument("--nd-resolution", type=int, default=512, help="the formula surfaces per n")
    parser.add_argument("--cases", nargs="+", default=["torus", "fur", "n"], choices=["torus", "fur", "n"])
    parser.add_argument(
        "--space",
        default="AMBIENT",
        choices=["AMBIENT", "PROJECTED"],
        help="lit in n-space (the case the goal is set for) or in 3-space (the live modifier's sum, e.g. against a "
        "revision before MODEL.md eq. 6b: --baseline 101eb4e)",
    )
    parser.add_argument(
        "--blas-threads",
        type=int,
        default=1,
        help="OPENBLAS_NUM_THREADS of the measured processes (0: numpy's default). The old path's matrix "
        "products are BLAS calls, and BLAS threads on a loaded machine slow them down several times",
    )
    parser.add_argument(
        "--plot-from",
        nargs="+",
        metavar="RESULTS",
        help="measure nothing: draw --plot from saved comparisons (results/ndview.json, then results/ndview_fur.json: "
        "a later file's cases replace an earlier's)",
    )
    revisions.add_arguments(parser, "ndview", "a git revision to measure too, in a process of its own (b75550d)")
    args = parser.parse_args()
    if args.plot_from:
        return _plot(_merged(args.plot_from), args.plot)
    if args.baseline:
        return _compare(args)
    results = measure(args)
    revisions.write_results(args.output, results)


if __name__ == "__main__":
    main()
