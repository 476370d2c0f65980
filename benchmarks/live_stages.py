"""Where the live update's time goes: the coat of bench_live (2,408,448 strands at ``--segments``,
one Sun, every term on) lit by variants of ``codim_addon.equations`` (parts of the sum cut off, in
this process only), each timed as bench_live times the live update (median of ``--repeat`` lamp
turns), each next to a Geometry Nodes floor of its own (bench_live's one-node modifier, timed just
before: the shared machine's load drifts), over ``--rounds`` rounds; reported: the median over
rounds of variant / floor. The difference between two variants is what the cut part costs.
Writes benchmarks/results/live_stages.json.

    .venv/bin/python benchmarks/live_stages.py [--segments 2] [--repeat 5] [--rounds 2]
"""

import argparse
import dataclasses
import json
import pathlib
import statistics
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
import blender_wheel  # noqa: E402
from bench_bake import sun_and_camera  # noqa: E402
from bench_live import _floor_group, _median_update  # noqa: E402


def variants(eq, node_builder):
    """name -> a function patching the ``equations`` module ``eq`` (cumulative cuts, then others)
    or ``node_builder``'s NodeBuilder (what the tree reads from Blender)."""
    names = ("highlight", "attenuation", "conditioning", "shade", "diffuse", "power")
    original = {name: getattr(eq, name) for name in names}
    term = eq.LAMP_TERM
    builder = node_builder.NodeBuilder
    unit, vmaximum, vminimum = builder.unit, builder.vmaximum, builder.vminimum

    def restore():
        for name, value in original.items():
            setattr(eq, name, value)
        eq.LAMP_TERM = term
        builder.unit, builder.vmaximum, builder.vminimum = unit, vmaximum, vminimum

    def root_normals_as_stored():
        """The stored root normals not normalised again (they are unit as fur.make_fur writes them)."""

        def patched(self, a):
            node = getattr(a, "node", None)
            if node is not None and node.bl_idname == "GeometryNodeInputNamedAttribute":
                if node.inputs["Name"].default_value == "codim_root_normal":
                    return a
            return unit(self, a)

        builder.unit = patched

    def no_final_clamp():
        """The sum stored without its clamp to [0, 1] (what the two vector nodes cost)."""

        def without(original, bound):
            return lambda self, a, b: a if b == bound and not isinstance(a, tuple) else original(self, a, b)

        builder.vmaximum = without(vmaximum, (0.0, 0.0, 0.0))  # (also I_source's, a single value)
        builder.vminimum = without(vminimum, (1.0, 1.0, 1.0))

    def power_node():
        eq.highlight = lambda b, S, e: b.power(b.clamp01(S), e)

    def power_inline():
        eq.power = lambda b, x, e: eq._power(b, x, e)["x^e"]

    def no_power():
        eq.highlight = lambda b, S, e: b.clamp01(S)

    def no_attenuation():
        no_power()
        eq.attenuation = lambda b, h_log, i, o: 1.0

    def no_conditioning():
        no_attenuation()
        eq.conditioning = lambda b, nl: 1.0

    def diffuse_only():
        no_conditioning()

        def lamp_term(b, **i):
            l, intensity = eq.lamp(
                b, i["Type"], i["Colour"], i["Power"], i["Lamp"], i["Axis"], i["Spot Size"], i["Spot Blend"],
                i["Centre"], i["P"], i["To Space"],
            )  # fmt: skip
            _al, l_N2 = eq.split(b, i["f"], l, i["Fibre"])
            sin_p = eq.diffuse(b, l_N2, b.sqrt(l_N2), i["p"])
            return {"Colour Out": b.vmul_add(b.vmul(intensity, i["k_d C"]), sin_p, i["Colour In"])}

        eq.LAMP_TERM = dataclasses.replace(term, function=lamp_term)

    def lamp_only():
        """Each point's P plus the lamp's l: what reading the points and the lamp costs."""

        def lamp_term(b, **i):
            l, _ = eq.lamp(
                b, i["Type"], i["Colour"], i["Power"], i["Lamp"], i["Axis"], i["Spot Size"], i["Spot Blend"],
                i["Centre"], i["P"], i["To Space"],
            )  # fmt: skip
            return {"Colour Out": b.vmul_add(l, 1e-3, i["P"])}

        eq.LAMP_TERM = dataclasses.replace(term, function=lamp_term)

    return restore, {
        "full": lambda: None,
        "full, clamp(S)^e by one Power node": power_node,
        "full, Codim Power's nodes inline": power_inline,
        "no POWER (clamp(S))": no_power,
        "no POWER, no attenuation": no_attenuation,
        "no POWER, attenuation, conditioning": no_conditioning,
        "diffuse only": diffuse_only,
        "P + l only": lamp_only,
        "full, root normals as stored": root_normals_as_stored,
        "full, no final clamp": no_final_clamp,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--strands", type=int, default=2_408_448)
    parser.add_argument("--segments", type=int, default=2)
    parser.add_argument("--only", nargs="*", help="variant names to time (default: all)")
    parser.add_argument("--output", default=str(ROOT / "benchmarks" / "results" / "live_stages.json"))
    args = parser.parse_args()
    codim = blender_wheel.start()
    import bpy

    def module(name):
        return blender_wheel.module(codim, name)

    eq = codim.codim_addon.equations
    add, bake, fur = module("add"), module("bake"), module("fur")
    shading_nodes, node_builder = module("shading_nodes"), module("node_builder")
    scene_data = module("scene_data")
    scene, lamp = sun_and_camera(bpy)
    surface = add.add_sampled("Bumpy Torus", codim.codim_addon.geometry.bumpy_torus(nu=256, nv=128))
    coat = fur.make_fur(surface, count=args.strands, length=0.15, segments=args.segments, radius=0.002, seed=1)
    coat.codim.density = 0.5
    coat.codim.k_specular = 0.1
    surface.hide_viewport = True
    bake.bake_object(coat, scene)
    coat.codim.live = True
    bpy.context.view_layer.update()
    floor_group = _floor_group(bpy, lamp)
    restore, table = variants(eq, node_builder)
    names = [n for n in table if not args.only or n in args.only]
    rounds = {name: [] for name in names}
    floors = {name: [] for name in names}

    def floor_time():
        modifier = module("codim_modifiers").live_modifier(coat)
        modifier.show_viewport = False
        floor = coat.modifiers.new("Floor", "NODES")
        floor.node_group = floor_group
        bpy.context.view_layer.update()
        seconds = _median_update(bpy, lamp, args.repeat)
        coat.modifiers.remove(floor)
        modifier.show_viewport = True
        return seconds

    for _ in range(args.rounds):
        for name in names:  # each variant next to a floor of its own: the machine's load drifts
            restore()
            table[name]()
            node_builder._digests.clear()
            shading_nodes.build(scene, scene_data.lamps(scene))
            floors[name].append(floor_time())
            coat.update_tag()
            bpy.context.view_layer.update()
            rounds[name].append(_median_update(bpy, lamp, args.repeat))
            print(f"{name}: {rounds[name][-1] * 1e3:.1f} ms, floor {floors[name][-1] * 1e3:.1f} ms", flush=True)
    restore()
    ratios = {name: [v / f for v, f in zip(rounds[name], floors[name])] for name in names}
    results = {
        "blender": bpy.app.version_string,
        "points": len(coat.data.points),
        "command": " ".join(sys.argv[1:]),
        "over_floor_median": {name: round(statistics.median(r), 3) for name, r in ratios.items()},
        "over_floor_rounds": {name: [round(x, 3) for x in r] for name, r in ratios.items()},
        "rounds_ms": {name: [round(v * 1e3, 1) for v in values] for name, values in rounds.items()},
        "floor_rounds_ms": {name: [round(v * 1e3, 1) for v in values] for name, values in floors.items()},
    }
    for name in names:
        print(
            f"{name:40s} {min(rounds[name]) * 1e3:7.1f} ms (floor {min(floors[name]) * 1e3:6.1f} ms), "
            f"median over rounds of live / floor {results['over_floor_median'][name]:.2f}"
        )
    out = pathlib.Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
