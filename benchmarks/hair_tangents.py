"""Hair made by Blender's hair node groups, lit live and baked: how far the two strand tangents
apart (not a speed figure: an accuracy one, kept with the studies).

Live shading lights hair that modifiers make with Blender's own curve tangents (the bisector of
the two unit chords, ``GeometryNodeInputTangent``); the bake, and live on hair drawn as its data,
with the polyline tangents of ``codim_addon.frames.polyline_tangents`` (the chord-length central
difference). The two agree where the points of a strand are evenly spaced and part where they are
not. This script builds a UV sphere with hair from Generate Hair Curves (5,000 strands of 8
control points) followed by Curl Hair Curves, with and without Trim Hair Curves after it, turns
Live on, and compares the live colours with the bake of an applied copy (the same points, no
modifiers); the applied copy's own live colours show that everything but the tangents agrees.
Prints one line per configuration and writes benchmarks/results/hair_tangents.json.

    .venv/bin/python benchmarks/hair_tangents.py
"""

import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
import blender_wheel  # noqa: E402


def _groups(bpy):
    root = pathlib.Path(bpy.utils.system_resource("DATAFILES")) / "assets"
    path = next(root.rglob("procedural_hair_node_assets.blend"))
    with bpy.data.libraries.load(str(path)) as (_source, target):
        target.node_groups = ["Generate Hair Curves", "Curl Hair Curves", "Trim Hair Curves"]
    return {group.name: group for group in target.node_groups}


def _set(modinputs, mod, name, value):
    kind = "NodeSocketObject" if hasattr(value, "matrix_world") else None
    item = next(
        i
        for i in mod.node_group.interface.items_tree
        if i.item_type == "SOCKET"
        and i.in_out == "INPUT"
        and i.name == name
        and (kind is None or i.socket_type == kind)
    )
    if item.socket_type == "NodeSocketVector":  # a field input: read the named attribute
        modinputs.read_attribute(mod, item.identifier, value)
    else:
        modinputs.write(mod, item.identifier, value)


def _colours(bpy, np, obj):
    bpy.context.view_layer.update()
    data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    attribute = data.attributes["codim_shading"]
    values = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", values)
    return values.reshape(-1, 4)


def _bisectors(np, points, counts):
    """Blender's curve tangents of poly curves: the unit bisector of the two unit chords inside a
    strand, the chord at its ends (open strands)."""
    chord = np.diff(points, axis=0)
    chord /= np.maximum(np.linalg.norm(chord, axis=1, keepdims=True), 1e-30)
    start = np.cumsum(counts) - counts
    end = start + counts - 1
    forward = np.vstack([chord, chord[-1:]])  # p[i+1] - p[i], valid except at a strand's end
    backward = np.vstack([chord[:1], chord])  # p[i] - p[i-1], valid except at a strand's start
    forward[end] = backward[end]
    backward[start] = forward[start]
    t = forward + backward
    return t / np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-30)


def measure(bpy, np, mods, engine, trim):
    bpy.ops.wm.read_homefile(use_empty=True)
    groups = _groups(bpy)
    scene = bpy.context.scene
    scene.codim.live_new_objects = False
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.rotation_euler = (0.7, -0.3, 0.2)
    scene.collection.objects.link(sun)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = (4.0, -5.0, 3.0)
    camera.rotation_euler = (1.1, 0.0, 0.68)
    scene.collection.objects.link(camera)
    scene.camera = camera
    bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16)
    surface = bpy.context.active_object
    bpy.ops.object.shade_smooth()
    curves = bpy.data.hair_curves.new("Hair")
    curves.surface, curves.surface_uv_map = surface, "UVMap"
    hair = bpy.data.objects.new("Hair", curves)
    scene.collection.objects.link(hair)
    hair.parent = surface
    stack = [("Generate Hair Curves", {"Surface": surface, "Surface UV Map": "UVMap", "Hair Length": 0.4})]
    stack[0][1].update({"Density": 400.0, "Control Points": 8})
    stack.append(("Curl Hair Curves", {}))
    if trim:
        stack.append(("Trim Hair Curves", {}))
    for name, values in stack:
        mod = hair.modifiers.new(name, "NODES")
        mod.node_group = groups[name]
        for key, value in values.items():
            _set(mods.modifier_inputs, mod, key, value)
    settings = hair.codim
    settings.k_ambient, settings.k_diffuse, settings.k_specular, settings.shininess = 0.1, 0.8, 0.4, 16.0
    hair.codim.live = True
    live = _colours(bpy, np, hair)

    applied = hair.copy()
    applied.data = hair.data.copy()
    scene.collection.objects.link(applied)
    applied.codim.live = False
    bpy.context.view_layer.update()
    with bpy.context.temp_override(object=applied, active_object=applied, selected_objects=[applied]):
        for mod in list(applied.modifiers):
            bpy.ops.object.modifier_apply(modifier=mod.name)
    bpy.context.view_layer.update()
    baked, _ = mods.bake.compute(applied, scene)
    applied.codim.live = True
    applied_live = _colours(bpy, np, applied)
    error = np.abs(live - baked)[:, :3].max(axis=1)
    points = mods.ndstore.read_positions(applied.data).astype(np.float64)
    counts = mods.objects.curve_counts(applied.data)
    polyline, _ = engine.frames.polyline_tangents(points, counts)
    angle = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", polyline[:, 0], _bisectors(np, points, counts)), -1, 1)))
    return {
        "trim": trim,
        "strands": len(applied.data.curves),
        "points": len(baked),
        "live_vs_bake_max_255": round(float(error.max()) * 255, 1),
        "points_over_1_255_percent": round(100.0 * float(np.mean(error > 1.0 / 255)), 2),
        "applied_live_vs_bake_max_255": round(float(np.abs(applied_live - baked).max()) * 255, 2),
        "tangent_angle_max_degrees": round(float(angle.max()), 1),
        "tangent_angle_over_1_degree_percent": round(100.0 * float(np.mean(angle > 1.0)), 2),
    }


def main():
    codim = blender_wheel.start()

    import bpy
    import numpy as np

    class Mods:
        def __getattr__(self, name):
            return blender_wheel.module(codim, name)

    rows = [measure(bpy, np, Mods(), codim.codim_addon, trim) for trim in (True, False)]
    for row in rows:
        print(row)
    out = ROOT / "benchmarks" / "results" / "hair_tangents.json"
    out.write_text(json.dumps({"blender": bpy.app.version_string, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
