"""What "Codim Power" (clamp(S)^e by squaring for a whole e) costs where it helps least: a
20,000-vertex UV sphere lit by 64 Sun lamps, specular on (k_s 0.5, shininess 20), one update after
a lamp turns (median of 7), with the group as built against the same group with one Power node
for clamp(S)^e (``equations.highlight`` patched in this process), interleaved over 4 rounds.
Writes benchmarks/results/power_lamps.json.

    .venv/bin/python benchmarks/power_lamps.py
"""

import json
import pathlib
import statistics

ROOT = pathlib.Path(__file__).resolve().parents[1]
import blender_wheel  # noqa: E402
from bench_live import _median_update  # noqa: E402


def main():
    codim = blender_wheel.start()
    import bpy

    eq = codim.codim_addon.equations

    def module(name):
        return blender_wheel.module(codim, name)

    shading_nodes, node_builder, scene_data = module("shading_nodes"), module("node_builder"), module("scene_data")
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.codim.live_new_objects = False
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -6.0, 3.0)
    scene.camera = camera
    lamps = []
    for i in range(64):
        lamp = bpy.data.objects.new(f"Sun {i}", bpy.data.lights.new(f"Sun {i}", "SUN"))
        scene.collection.objects.link(lamp)
        lamp.rotation_euler = (0.3, 0.1 * i, 0.0)
        lamp.data.energy = 0.05
        lamps.append(lamp)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=200, ring_count=100)
    sphere = bpy.context.active_object
    sphere.codim.k_specular, sphere.codim.shininess = 0.5, 20.0
    sphere.codim.live = True
    bpy.context.view_layer.update()
    variants = {"Codim Power": eq.highlight, "one Power node": lambda b, S, e: b.power(b.clamp01(S), e)}
    rounds = {name: [] for name in variants}
    for _ in range(4):
        for name, highlight in variants.items():
            eq.highlight = highlight
            node_builder._digests.clear()
            shading_nodes.build(scene, scene_data.lamps(scene))
            sphere.update_tag()
            bpy.context.view_layer.update()
            rounds[name].append(_median_update(bpy, lamps[0], 7))
    eq.highlight = variants["Codim Power"]
    results = {
        "blender": bpy.app.version_string,
        "vertices": len(sphere.data.vertices),
        "lamps": len(lamps),
        "update_ms_median_of_rounds": {k: round(statistics.median(v) * 1e3, 2) for k, v in rounds.items()},
        "rounds_ms": {k: [round(x * 1e3, 2) for x in v] for k, v in rounds.items()},
    }
    print(json.dumps(results["update_ms_median_of_rounds"]))
    out = ROOT / "benchmarks" / "results" / "power_lamps.json"
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
