"""Fur that moves: live shading of fur against the Geometry Nodes floor and against
Blender's own deformation, in the same run, through the installed extension:

* the coat made the default way (the bumpy torus and its coat, both live): a lamp move against
  the floor (one lamp-dependent colour stored per point, ``bench_live._floor_group``, in place of
  Codim's modifiers);
* the same coat with a pass-through Geometry Nodes modifier after Codim's, then before it: the
  live group keeps its fast path (it decides from the points it receives), against the same floor;
* the coat deformed by a modifier before Codim's (a wave offset, as hair noise moves points):
  against the floor carrying the same deformer;
* fur on an animated character (a sphere whose upper half an Armature bends over frames 1-20, the
  fur made by ``make_fur``, which follows it through "Codim Follow Surface"): a frame change and a
  lamp move with Live on, against the same with Codim's modifier off (Blender's deformation alone);
* with ``--only stages``: what each change of the deformed path saves, a frame change of that fur
  with the scene's sum swapped for variants (Blender's curve tangents, the UV lookup per strand,
  per point as before); with ``--only stages --probes``: what each part of it costs, one cut out at
  a time (:func:`_probe`; the rest comparison, the neighbour tangent, the root normals, the coat
  depth's tip, the lamp sum, the stores), against floors (Codim's modifier off, with a modifier of
  its own storing one colour per point, or passing the coat through), round-robin
  (:func:`_interleaved`).

Each figure is the median of ``--repeat`` updates; the variants of one scene are interleaved over
``--rounds`` rounds and the smallest round median kept (2 shared cores: other engineers' tests run
at the same time, so figures move by tens of percent between runs; ratios are from one run).
Writes benchmarks/results/live_fur.json and, with matplotlib, benchmarks/plots/live_fur.png.

    .venv/bin/python benchmarks/bench_live_fur.py [--strands 100000 500000] [--repeat 5] [--rounds 2]
        [--out FILE]
    .venv/bin/python benchmarks/bench_live_fur.py --only stages --probes --strands 500000 --repeat 2 --rounds 8
        --out benchmarks/results/live_fur_probes.json
    .venv/bin/python benchmarks/bench_live_fur.py --merge A.json B.json  (runs at other sizes: one table, one plot)
"""

import argparse
import json
import os
import pathlib
import statistics
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
import blender_wheel  # noqa: E402
from bench_bake import sun_and_camera  # noqa: E402
from bench_live import _floor_group  # noqa: E402


def _median(bpy, step, repeat):
    """Median seconds of ``step(i)`` followed by one depsgraph evaluation."""
    times = []
    for i in range(repeat):
        t = time.perf_counter()
        step(i)
        bpy.context.view_layer.update()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def _rounds(bpy, variants, rounds, repeat):
    """{name: smallest round median (ms)} of ``variants`` {name: (set up, step, tear down)}."""
    found = {name: [] for name in variants}
    for _ in range(rounds):
        for name, (setup, step, teardown) in variants.items():
            setup()
            bpy.context.view_layer.update()
            step(0)  # warm: the first evaluation after a change builds what the next ones reuse
            bpy.context.view_layer.update()
            found[name].append(_median(bpy, step, repeat))
            teardown()
    return {name: round(min(values) * 1e3, 1) for name, values in found.items()}


def _interleaved(bpy, variants, rounds, repeat, step, reference):
    """Round-robin over ``variants`` {name: (set up, tear down)}, the order reversed every other
    round (so a drift of the shared machine's load falls on all alike): in each round, each is set
    up, evaluated once (what the next evaluations reuse is built), then ``repeat`` timed
    ``step(k)`` + evaluation, ``k`` counting on over the whole run (so no step repeats the one
    before). Returns ({name: median ms of all its samples}, {name: median over rounds of its round
    median minus ``reference``'s in the same round, ms}, {name: its round medians, ms})."""
    samples = {name: [] for name in variants}
    per_round = {name: [] for name in variants}
    round_medians = {name: [] for name in variants}
    names, k = list(variants), 0
    for r in range(rounds):
        medians = {}
        for name in names if r % 2 == 0 else names[::-1]:
            setup, teardown = variants[name]
            setup()
            bpy.context.view_layer.update()
            times = []
            for _ in range(repeat):
                k += 1
                t = time.perf_counter()
                step(k)
                bpy.context.view_layer.update()
                times.append(time.perf_counter() - t)
            teardown()
            samples[name] += times
            medians[name] = statistics.median(times)
            round_medians[name].append(medians[name])
        for name in names:
            per_round[name].append(medians[name] - medians[reference])
    ms = {name: round(statistics.median(values) * 1e3, 1) for name, values in samples.items()}
    difference = {name: round(statistics.median(values) * 1e3, 1) for name, values in per_round.items()}
    rounds_ms = {name: [round(v * 1e3, 1) for v in values] for name, values in round_medians.items()}
    return ms, difference, rounds_ms


def _nodes(bpy, name, offset):
    """A Geometry Nodes group: Set Position, with a wave offset of height ``offset`` (0: none)."""
    tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    group_in, group_out = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    setter = tree.nodes.new("GeometryNodeSetPosition")
    tree.links.new(group_in.outputs[0], setter.inputs["Geometry"])
    if offset:  # a wave along z: offset * sin(8 x) (cheap, so what it costs is Blender's copy)
        separate = tree.nodes.new("ShaderNodeSeparateXYZ")
        tree.links.new(tree.nodes.new("GeometryNodeInputPosition").outputs[0], separate.inputs[0])
        wave = tree.nodes.new("ShaderNodeMath")
        wave.operation = "SINE"
        times = tree.nodes.new("ShaderNodeMath")
        times.operation, times.inputs[1].default_value = "MULTIPLY", 8.0
        tree.links.new(separate.outputs[0], times.inputs[0])
        tree.links.new(times.outputs[0], wave.inputs[0])
        height = tree.nodes.new("ShaderNodeMath")
        height.operation, height.inputs[1].default_value = "MULTIPLY", offset
        tree.links.new(wave.outputs[0], height.inputs[0])
        combine = tree.nodes.new("ShaderNodeCombineXYZ")
        tree.links.new(height.outputs[0], combine.inputs[2])
        tree.links.new(combine.outputs[0], setter.inputs["Offset"])
    tree.links.new(setter.outputs[0], group_out.inputs[0])
    return tree


def _lamp_move(lamp):
    def step(i):
        lamp.rotation_euler[0] = 0.3 + 0.1 * (i % 5)
        lamp.rotation_euler[2] = 0.2 * i

    return step


def _choice(bpy, obj):
    """Whether the live group lit any point of ``obj`` with the frames of what is drawn."""
    data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    attribute = data.attributes.get("codim_drawn_frames")
    if attribute is None:
        return None
    import numpy as np

    values = np.empty(len(attribute.data), dtype=bool)
    attribute.data.foreach_get("value", values)
    return bool(values.any())


def _coat(bpy, module, codim, lamp, strands, args):
    """The standing coat, default way: lamp moves (live, pass-through after, before; a deformer
    before), each against its floor."""
    add, fur = module("add"), module("fur")
    surface = add.add_sampled("Bumpy Torus", codim.codim_addon.geometry.bumpy_torus(nu=256, nv=128))
    coat = fur.make_fur(surface, count=strands, length=0.15, segments=2, radius=0.002, seed=1)
    coat.codim.density, coat.codim.k_specular = 0.5, 0.1
    surface.codim.live = coat.codim.live = True
    bpy.context.view_layer.update()
    floor_group = _floor_group(bpy, lamp)
    pass_group, noise_group = _nodes(bpy, "Pass", 0.0), _nodes(bpy, "Wave", 0.01)
    move = _lamp_move(lamp)
    choices = {}

    def codim(on):
        for obj in (surface, coat):
            module("codim_modifiers").live_modifier(obj).show_viewport = on

    def floor_on(deformer=None):
        def setup():
            codim(False)
            for obj in (surface, coat):
                obj.modifiers.new("Floor", "NODES").node_group = floor_group
            if deformer is not None:
                extra = coat.modifiers.new("Extra", "NODES")
                extra.node_group = deformer
                coat.modifiers.move(len(coat.modifiers) - 1, 0)

        return setup

    def floor_off():
        for obj in (surface, coat):
            for name in ("Floor", "Extra"):
                if name in obj.modifiers:
                    obj.modifiers.remove(obj.modifiers[name])
        codim(True)

    def extra(group, where, label):
        def setup():
            mod = coat.modifiers.new("Extra", "NODES")
            mod.node_group = group
            bpy.context.view_layer.update()  # Codim's Shading goes last again (keep_order)
            coat.modifiers.move(list(coat.modifiers).index(mod), 0 if where == "before" else len(coat.modifiers) - 1)
            bpy.context.view_layer.update()
            choices[label] = _choice(bpy, coat)

        return setup

    def extra_off():
        coat.modifiers.remove(coat.modifiers["Extra"])

    def nothing():
        choices.setdefault("live", _choice(bpy, coat))

    variants = {
        "floor": (floor_on(), move, floor_off),
        "floor_pass": (floor_on(pass_group), move, floor_off),
        "live": (nothing, move, lambda: None),
        "pass_after": (extra(pass_group, "after", "pass_after"), move, extra_off),
        "pass_before": (extra(pass_group, "before", "pass_before"), move, extra_off),
        "floor_deformed": (floor_on(noise_group), move, floor_off),
        "deformed": (extra(noise_group, "before", "deformed"), move, extra_off),
    }
    ms = _rounds(bpy, variants, args.rounds, args.repeat)
    points = len(coat.data.points)
    for obj in (coat, surface):
        bpy.data.objects.remove(obj)
    return {
        "strands": strands,
        "points": points,
        "ms": ms,
        "drawn_frames_chosen": choices,
        "live_over_floor": round(ms["live"] / ms["floor"], 2),
        "pass_after_over_floor": round(ms["pass_after"] / ms["floor"], 2),
        "pass_before_over_floor": round(ms["pass_before"] / ms["floor"], 2),
        "pass_before_over_floor_pass": round(ms["pass_before"] / ms["floor_pass"], 2),
        "pass_after_over_floor_pass": round(ms["pass_after"] / ms["floor_pass"], 2),
        "deformed_over_floor_deformed": round(ms["deformed"] / ms["floor_deformed"], 2),
    }


def _character(bpy, module, lamp, strands, args):
    """Fur on an animated character: frame changes and lamp moves, Live on and Codim's modifier off."""
    fur = module("fur")
    body, coat, rig = _character_scene(bpy, fur, strands)
    scene = bpy.context.scene
    coat.codim.live = True
    bpy.context.view_layer.update()
    shading = module("codim_modifiers").live_modifier(coat)
    return _character_rows(bpy, lamp, scene, body, coat, rig, shading, strands, args)


def _character_scene(bpy, fur, strands):
    """(body, fur, rig): a sphere whose upper half an Armature bends over frames 1-20, and fur
    ``make_fur`` grew on it, which follows it."""
    bpy.ops.mesh.primitive_uv_sphere_add(segments=192, ring_count=96)
    body = bpy.context.active_object
    bpy.ops.object.shade_smooth()
    rig = bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig"))
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    bone = rig.data.edit_bones.new("Bone")
    bone.head, bone.tail = (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    bpy.ops.object.mode_set(mode="OBJECT")
    group = body.vertex_groups.new(name="Bone")
    group.add([v.index for v in body.data.vertices if v.co.z > 0.0], 1.0, "REPLACE")
    body.modifiers.new("Armature", "ARMATURE").object = rig
    pose = rig.pose.bones["Bone"]
    pose.rotation_mode = "XYZ"
    pose.keyframe_insert("rotation_euler", frame=1)
    pose.rotation_euler = (1.0, 0.0, 0.4)
    pose.keyframe_insert("rotation_euler", frame=20)
    scene = bpy.context.scene
    scene.frame_set(1)
    coat = fur.make_fur(body, count=strands, length=0.1, segments=2, radius=0.002, seed=1)
    assert coat.modifiers and coat.modifiers[0].name == "Codim Follow Surface"  # it follows the rig
    coat.codim.density, coat.codim.k_specular = 0.5, 0.1
    return body, coat, rig


def _character_rows(bpy, lamp, scene, body, coat, rig, shading, strands, args):
    """Frame changes and lamp moves of the character's fur, Live on and Codim's modifier off."""

    def frame(i):
        scene.frame_set(5 + (i % 2) * 6 + i % 3)

    def codim(on):
        def setup():
            shading.show_viewport = on

        return setup

    move = _lamp_move(lamp)
    variants = {
        "frame_live": (codim(True), frame, lambda: None),
        "frame_blender_alone": (codim(False), frame, codim(True)),
        "lamp_live": (codim(True), move, lambda: None),
        "lamp_blender_alone": (codim(False), move, codim(True)),
    }
    ms = _rounds(bpy, variants, args.rounds, args.repeat)
    scene.frame_set(12)
    chose = _choice(bpy, coat)
    points = len(coat.data.points)
    for obj in (coat, body, rig):
        bpy.data.objects.remove(obj)
    return {
        "strands": strands,
        "points": points,
        "ms": ms,
        "drawn_frames_chosen": chose,
        "frame_over_blender_alone": round(ms["frame_live"] / ms["frame_blender_alone"], 2),
        "lamp_over_blender_alone": round(ms["lamp_live"] / ms["lamp_blender_alone"], 2),
    }


def _variant(bpy, sum_tree, tangent=None, normals=None):
    """A copy of the scene's "Codim Sum" with the deformed path's parts swapped for what they
    replaced: ``tangent`` 'blender' (Blender's curve tangents for the neighbours by index);
    ``normals`` 'uv per strand' (the UV lookup for the root's triangle and weights) or 'uv per
    point' (the UV lookup on every point, as before)."""
    tree = sum_tree.copy()
    links = tree.links
    if tangent == "blender":
        switch = next(n for n in tree.nodes if n.label == "h_b e_f + h_f e_b")
        unit = [link.to_node for link in switch.outputs[0].links]
        scale = next(n for n in unit if n.bl_idname == "ShaderNodeVectorMath" and n.operation == "SCALE")
        consumers = [link.to_socket for link in scale.outputs[0].links]
        blender = tree.nodes.new("GeometryNodeInputTangent")
        for socket in consumers:
            links.new(blender.outputs[0], socket)
    if normals is not None:
        uv = next(n for n in tree.nodes if n.bl_idname == "GeometryNodeSampleUVSurface")
        value = next(s for s in uv.outputs if s.name == "Value" and s.enabled)
        per_strand = next(link.to_node for link in value.links if link.to_node.bl_idname == "GeometryNodeFieldOnDomain")
        found = next(
            link.to_node for link in per_strand.outputs[0].links if link.to_node.bl_idname == "GeometryNodeSwitch"
        )
        source = per_strand.outputs[0] if normals == "uv per strand" else value
        for link in list(found.outputs[0].links):
            links.new(source, link.to_socket)
    return tree


def _relink(tree, socket, source):
    """Every link out of ``socket`` now comes from ``source``."""
    for link in list(socket.links):
        tree.links.new(source, link.to_socket)


def _labelled(tree, label, frame=None):
    return next(n for n in tree.nodes if n.label == label and (frame is None or (n.parent and n.parent.label == frame)))


def _read(tree, name):
    """A Named Attribute node reading the per-point vector ``name``: a field, as cheap as a read."""
    node = tree.nodes.new("GeometryNodeInputNamedAttribute")
    node.data_type = "FLOAT_VECTOR"
    node.inputs["Name"].default_value = name
    return node.outputs["Attribute"]


_ROOTS_FRAME = "fur: root normal n and coat depth h"


def _probe(bpy, sum_tree, cuts):
    """A copy of the scene's "Codim Sum" with parts cut out, to time what they cost (not correct
    colours). ``cuts``, any of: 'rest' (the rest comparison ``_as_data`` replaced by a constant
    "moved"); 'tangent' (the neighbour tangent, two lookups per point, replaced by a read of the
    kept tangent attribute); 'normals' (the root normal, three vertex lookups per strand and the
    UV switch, replaced by a read of the stored root normal); 'tip' (the coat depth's tip lookup
    replaced by the point itself); 'sum' (the lamp sum replaced by the sum of what it reads, so
    the reads remain); 'colour' (the colour a constant: nothing read but the rest comparison). A
    field replaces a field where one is cut, never a constant, so no arithmetic downstream
    becomes a single value."""
    tree = sum_tree.copy()
    links = tree.links
    if "rest" in cuts:
        moved = tree.nodes.new("FunctionNodeInputBool")
        moved.boolean = False
        _relink(tree, _labelled(tree, "as its data").outputs[0], moved.outputs[0])
    if "tangent" in cuts:
        _relink(tree, _labelled(tree, "h_b e_f + h_f e_b").outputs[0], _read(tree, "codim_tangent_0"))
    if "normals" in cuts:
        uv = next(n for n in tree.nodes if n.bl_idname == "GeometryNodeSampleUVSurface")
        value = next(s for s in uv.outputs if s.name == "Value" and s.enabled)
        per_strand = next(l.to_node for l in value.links if l.to_node.bl_idname == "GeometryNodeFieldOnDomain")
        found = next(l.to_node for l in per_strand.outputs[0].links if l.to_node.bl_idname == "GeometryNodeSwitch")
        _relink(tree, found.outputs[0], _read(tree, "codim_root_normal"))
    if "tip" in cuts:
        tip = next(
            n
            for n in tree.nodes
            if n.bl_idname == "GeometryNodeFieldAtIndex" and n.parent is not None and n.parent.label == _ROOTS_FRAME
        )
        _relink(tree, tip.outputs[0], tip.inputs["Value"].links[0].from_socket)
    output = next(n for n in tree.nodes if n.bl_idname == "NodeGroupOutput")
    colour = output.inputs["Colour"]
    if "sum" in cuts:
        lamps = next(n for n in tree.nodes if n.bl_idname == "GeometryNodeGroup" and n.label.startswith("Lamps"))
        total = None
        for socket in lamps.inputs:
            if not socket.links or socket.type not in {"VECTOR", "VALUE"}:
                continue
            if total is None:
                total = socket.links[0].from_socket
                continue
            add = tree.nodes.new("ShaderNodeVectorMath")
            add.operation = "ADD"
            links.new(total, add.inputs[0])
            links.new(socket.links[0].from_socket, add.inputs[1])
            total = add.outputs[0]
        links.new(total, colour)
    if "colour" in cuts:
        constant = tree.nodes.new("FunctionNodeInputVector")
        constant.vector = (0.5, 0.5, 0.5)
        links.new(constant.outputs[0], colour)
    return tree


def _floor_store(bpy, name, field):
    """A modifier's group storing one colour per point on what it receives (the floor for what
    writing an attribute on the deformed coat costs): a constant, the position (a field), or
    nothing stored (``None``: geometry passed through)."""
    tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    group_in, group_out = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    if field is None:
        tree.links.new(group_in.outputs[0], group_out.inputs[0])
        return tree
    store = tree.nodes.new("GeometryNodeStoreNamedAttribute")
    store.data_type, store.domain = "FLOAT_COLOR", "POINT"
    store.inputs["Name"].default_value = "floor_colour"
    value = next(s for s in store.inputs if s.name == "Value" and s.enabled)
    if field == "position":
        tree.links.new(tree.nodes.new("GeometryNodeInputPosition").outputs[0], value)
    else:
        value.default_value = (0.5, 0.5, 0.5, 1.0)
    tree.links.new(group_in.outputs[0], store.inputs["Geometry"])
    tree.links.new(store.outputs[0], group_out.inputs[0])
    return tree


def _stages(bpy, module, lamp, strands, args):
    """What each part of the deformed path costs: fur on the animated character, a frame change
    with Live on, the scene's sum swapped for variants (:func:`_variant`: what the changes of the
    deformed path replaced; :func:`_probe`: parts cut out), the modifier's stores muted, and
    floors (Codim's modifier off, with a modifier of its own that stores one colour, or passes the
    coat through), all interleaved."""
    fur = module("fur")
    objects = _character_scene(bpy, fur, strands)
    scene, coat = bpy.context.scene, objects[1]
    coat.codim.live = True
    bpy.context.view_layer.update()
    shading = module("codim_modifiers").live_modifier(coat)
    nodes = [n for n in shading.node_group.nodes if n.bl_idname == "GeometryNodeGroup"]
    stores = {
        n.inputs["Name"].default_value: n
        for n in shading.node_group.nodes
        if n.bl_idname == "GeometryNodeStoreNamedAttribute" and n.parent.label.startswith("curve")
    }
    original = nodes[0].node_tree
    floors = {field: _floor_store(bpy, f"Floor {field}", field) for field in (None, "constant", "position")}

    def use(tree=original, mute=(), codim=True, floor="no floor"):
        def setup():
            for node in nodes:
                node.node_tree = tree
            for name in mute:
                stores[name].mute = True
            shading.show_viewport = codim
            if floor != "no floor":
                coat.modifiers.new("Floor", "NODES").node_group = floors[floor]

        return setup

    def reset():
        for node in stores.values():
            node.mute = False
        shading.show_viewport = True
        if "Floor" in coat.modifiers:
            coat.modifiers.remove(coat.modifiers["Floor"])

    def probe(*cuts):
        return use(_probe(bpy, original, cuts))

    plan = {
        "this revision": use(),
        "blender curve tangents": use(_variant(bpy, original, tangent="blender")),
        "uv lookup per strand": use(_variant(bpy, original, normals="uv per strand")),
        "uv lookup per point": use(_variant(bpy, original, normals="uv per point")),
        "before (blender tangents, uv per point)": use(
            _variant(bpy, original, tangent="blender", normals="uv per point")
        ),
    }
    if args.probes:
        plan = {
            "this revision": use(),
            "rest comparison: constant moved": probe("rest"),
            "tangent: kept attribute read (no neighbour lookups)": probe("tangent"),
            "root normals: stored attribute read (no vertex lookups)": probe("normals"),
            "coat depth: no tip lookup": probe("tip"),
            "no lookups (tangent, normals, tip)": probe("tangent", "normals", "tip"),
            "sum: what it reads added (reads remain)": probe("sum"),
            "colour constant (only the rest comparison read)": probe("colour"),
            "no colour store (so no sum: the rest comparison stored)": use(mute=("codim_shading",)),
            "no stores (nothing of the sum evaluated)": use(mute=("codim_shading", "codim_drawn_frames")),
            "floor: Codim off, one constant colour stored": use(codim=False, floor="constant"),
            "floor: Codim off, a pass-through modifier": use(codim=False, floor=None),
            "Codim off (Blender alone)": use(codim=False),
        }

        if args.probe_only:  # a subset (names starting so), with this revision and Blender alone
            keep = ("this revision", "Codim off", *args.probe_only)
            plan = {name: setup for name, setup in plan.items() if name.startswith(keep)}

    def frame(i):
        scene.frame_set(5 + (i % 2) * 6 + i % 3)

    row = {"strands": strands, "points": len(coat.data.points), "probes": bool(args.probes)}
    if args.probes:  # round-robin: the load of the shared machine drifts within a round of 13
        pairs = {name: (setup, reset) for name, setup in plan.items()}
        ms, difference, rounds_ms = _interleaved(bpy, pairs, args.rounds, args.repeat, frame, "this revision")
        row["ms"], row["minus_this_revision_ms"], row["round_medians_ms"] = ms, difference, rounds_ms
        row["rounds"], row["repeat"] = args.rounds, args.repeat
        row["over_blender_alone"] = round(ms["this revision"] / ms["Codim off (Blender alone)"], 2)
    else:
        plan = {name: (setup, frame, reset) for name, setup in plan.items()}
        row["ms"] = _rounds(bpy, plan, args.rounds, args.repeat)
    use()()
    reset()
    for obj in objects:
        bpy.data.objects.remove(obj)
    return row


def _plot(results, path):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    if not results["coat"] or not results["character"]:
        return False
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    coats = results["coat"]
    x = [c["strands"] for c in coats]
    for (live, floor), label in (
        (("live", "floor"), "default scene (surface and coat live)"),
        (("pass_after", "floor_pass"), "pass-through after Codim's (vs floor + pass-through)"),
        (("pass_before", "floor_pass"), "pass-through before Codim's (vs floor + pass-through)"),
        (("deformed", "floor_deformed"), "deformed before Codim's (vs floor + deformer)"),
    ):
        left.plot(x, [c["ms"][live] / c["ms"][floor] for c in coats], "o-", label=label)
    left.axhline(2.0, color="grey", ls="--", lw=0.8)
    left.axhline(3.0, color="grey", ls=":", lw=0.8)
    left.set(xscale="log", xlabel="strands", ylabel="live / floor", title="Standing coat (lamp moves)")
    left.legend(fontsize=7)
    chars = results["character"]
    x = [c["strands"] for c in chars]
    right.plot(x, [c["frame_over_blender_alone"] for c in chars], "o-", label="frame change")
    right.plot(x, [c["lamp_over_blender_alone"] for c in chars], "s-", label="lamp move")
    right.axhline(1.25, color="grey", ls="--", lw=0.8)
    right.set(xscale="log", xlabel="strands", ylabel="Live on / Codim's modifier off", title="Animated character")
    right.legend(fontsize=7)
    fig.suptitle(f"Blender {results['blender']}, {results['cpu_count']} shared cores")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return True


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strands", type=int, nargs="+", default=[100_000, 500_000])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--only", choices=("coat", "character", "stages"), default=None)
    parser.add_argument(
        "--probes", action="store_true", help="with --only stages: cut one part each out (cost probes, not colours)"
    )
    parser.add_argument("--probe-only", nargs="+", default=None, help="with --probes: only variants named so")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "live_fur.json"))
    parser.add_argument("--merge", nargs="+", help="merge these results files (runs at other sizes) and plot; no run")
    args = parser.parse_args()
    if args.merge:
        runs = [json.loads(pathlib.Path(path).read_text()) for path in args.merge]
        results = {**runs[0], "coat": [], "character": [], "stages": [], "runs": len(runs)}
        for run in runs:
            for kind in ("coat", "character", "stages"):
                results[kind] += run.get(kind, [])
        for kind in ("coat", "character", "stages"):
            results[kind].sort(key=lambda row: row["strands"])
        pathlib.Path(args.out).write_text(json.dumps(results, indent=2))
        _plot(results, ROOT / "benchmarks" / "plots" / "live_fur.png")
        return
    codim = blender_wheel.start()
    import bpy

    def module(name):
        return blender_wheel.module(codim, name)

    results = {"blender": bpy.app.version_string, "cpu_count": os.cpu_count(), "repeat": args.repeat}
    results["coat"], results["character"], results["stages"] = [], [], []
    for strands in args.strands:
        for kind, run in (("coat", _coat), ("character", _character), ("stages", _stages)):
            if args.only != kind and (args.only is not None or kind == "stages"):
                continue
            scene, lamp = sun_and_camera(bpy)
            t, load = time.perf_counter(), os.getloadavg()
            row = (
                run(bpy, module, codim, lamp, strands, args)
                if kind == "coat"
                else run(bpy, module, lamp, strands, args)
            )
            row["seconds_total"] = round(time.perf_counter() - t, 1)
            row["load_average"] = {"start": load, "end": os.getloadavg()}  # 1, 5, 15 min
            results[kind].append(row)
            print(kind, json.dumps(row), flush=True)
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2))
    if _plot(results, ROOT / "benchmarks" / "plots" / "live_fur.png"):
        print("plot: benchmarks/plots/live_fur.png")


if __name__ == "__main__":
    main()
