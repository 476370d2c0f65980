"""Image-space error of the quality presets: what Draft, Preview and Final look like in a render.

Run from the repository root: ``.venv/bin/python benchmarks/image_error.py [--samples 64] [--size 240x135]``
(runs in the bpy wheel with the built extension, ``tools/blender_wheel.start()``). For each paper scene
(``sample_scenes/illustration_1/2/3.build``, labels off) it builds the scene at each quality, bakes it
(``codim.bake_all``) and renders it with Cycles (emission only: max bounces 0, fixed seed, no denoising,
view transform Standard, 16-bit PNG), and compares the pixels with a reference render of the same scene
built at about 4x Final sampling (2x along each surface parameter, 4x along curves, fibres and strands):
the densest bake stands in for the exact model. The scene scripts pass explicit resolutions to the add
operators; this script drops them (``common.run_add`` is wrapped) so the scene's ``Scene.codim.quality``
chooses, and passes the reference's explicitly. Illustration 3 keeps its torus resolution (fur roots are
placed per triangle, so another mesh would move every strand) and varies the segments per strand,
``presets.fur_segments(quality, scene density)``; it uses fewer strands than the scene's 60,000. Errors:
RMS and max over pixels and RGB, in 8-bit levels and as a fraction of full brightness; the noise floor
is the reference rendered with another seed. Time = build + bake + render. Writes
``benchmarks/results/image_error.json`` (and the PNGs into a temporary folder, or ``--images DIR``).
"""

from __future__ import annotations

import argparse
import importlib
import json
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
import blender_wheel  # noqa: E402

CODIM = blender_wheel.start()

import bpy  # noqa: E402
import common  # noqa: E402
import illustration_1  # noqa: E402
import illustration_2  # noqa: E402
import illustration_3  # noqa: E402
import numpy as np  # noqa: E402

presets = importlib.import_module(CODIM.__name__ + ".codim_addon.presets")
QUALITIES = presets.QUALITIES
REFERENCE = "REFERENCE"
PRESET_KEYS = {
    "codim.add_torus": ("resolution_u", "resolution_v"),
    "codim.add_torus_curve": ("samples",),
    "codim.add_satin_sphere": ("resolution_u", "resolution_v", "fibre_samples"),
}


def _reference_kwargs(idname, kwargs):
    """Explicit sampling for the reference: 2x Final per surface parameter, 4x along 1-D objects."""
    if idname == "codim.add_torus":
        nu, nv = presets.surface_resolution("clifford" if kwargs.get("dimension", 4) == 4 else "torus3", "FINAL")
        return dict(resolution_u=2 * nu, resolution_v=2 * nv)
    if idname == "codim.add_torus_curve":
        turns = max(abs(kwargs.get("winding_a", 1)), kwargs.get("winding_b", 1), 1)
        return dict(samples=4 * presets.curve_samples("FINAL", turns))
    if idname == "codim.add_satin_sphere":
        nu, nv = presets.surface_resolution("sphere", "FINAL", illustration_2.MATERIAL["shininess"])
        return dict(
            resolution_u=2 * nu, resolution_v=2 * nv, fibre_samples=4 * (presets.fibre_samples("FINAL") - 1) + 1
        )
    return {}


def _patched_run_add(original, mode):
    def run_add(operator, **kwargs):
        idname = operator.idname_py()
        keys = PRESET_KEYS.get(idname, ())
        kwargs = {k: v for k, v in kwargs.items() if k not in keys}
        if mode == REFERENCE:
            kwargs.update(_reference_kwargs(idname, kwargs))
        return original(operator, **kwargs)

    return run_add


def _points(scene):
    total = 0
    for obj in scene.objects:
        if obj.type == "MESH":
            total += len(obj.data.vertices)
        elif obj.type == "CURVES":
            total += len(obj.data.points)
    return total


def _render(scene, path, size, samples, seed):
    common.setup_render(scene, size, samples)
    scene.cycles.seed = seed
    scene.cycles.use_animated_seed = False
    scene.render.image_settings.color_depth = "16"
    scene.render.filepath = str(path)
    if bpy.ops.render.render(write_still=True, scene=scene.name) != {"FINISHED"}:
        raise RuntimeError(f"render of {path} failed")
    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        image.colorspace_settings.name = "Non-Color"  # the display-referred values as written
        w, h = image.size
        px = np.empty(w * h * 4, dtype=np.float32)
        image.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(image)
    return px.reshape(h, w, 4)[..., :3].astype(np.float64)


def build_scene(name, mode, strands):
    """Build one paper scene at ``mode`` (a quality or REFERENCE) on an empty scene; returns the scene."""
    scene = common.fresh_scene()
    scene.codim.quality = "FINAL" if mode == REFERENCE else mode
    original = common.run_add
    common.run_add = _patched_run_add(original, mode)
    try:
        if name == "illustration_1":
            illustration_1.build(labels=False)
        elif name == "illustration_2":
            illustration_2.build(labels=False)
        else:
            density = illustration_3.DENSITY
            segments = (
                4 * presets.fur_segments("FINAL", density) if mode == REFERENCE else presets.fur_segments(mode, density)
            )
            illustration_3.build(strands=strands, segments=segments, labels=False)
    finally:
        common.run_add = original
    return scene


def measure(name, mode, args, outdir, seed=0):
    t0 = time.perf_counter()
    scene = build_scene(name, mode, args.strands)
    t_build = time.perf_counter() - t0
    if bpy.ops.codim.bake_all() != {"FINISHED"}:
        raise RuntimeError(f"bake of {name} {mode} failed")
    t_bake = time.perf_counter() - t0 - t_build
    points = _points(scene)
    pixels = _render(scene, outdir / f"{name}_{mode.lower()}_{seed}.png", args.size, args.samples, seed)
    t_total = time.perf_counter() - t0
    return pixels, dict(
        points=points, build_s=t_build, bake_s=t_bake, render_s=t_total - t_build - t_bake, total_s=t_total
    )


def error(a, b):
    d = np.abs(a - b)
    rms, mx = float(np.sqrt(np.mean(d * d))), float(d.max())
    p99 = float(np.percentile(d.max(axis=-1), 99.0))
    return dict(
        rms=rms,
        max=mx,
        p99=p99,
        rms_levels=255 * rms,
        max_levels=255 * mx,
        p99_levels=255 * p99,
        pixels_over_1_level=float(np.mean(d.max(axis=-1) > 1.0 / 255.0)),
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=64, help="Cycles samples per pixel")
    ap.add_argument("--size", default="240x135", help="render size WxH")
    ap.add_argument("--strands", type=int, default=10_000, help="fur strands per torus in Illustration 3")
    ap.add_argument("--scenes", default="illustration_1,illustration_2,illustration_3")
    ap.add_argument("--images", help="keep the renders in this folder")
    args = ap.parse_args(argv)
    args.size = tuple(int(x) for x in args.size.lower().split("x"))
    outdir = pathlib.Path(args.images).resolve() if args.images else pathlib.Path(tempfile.mkdtemp(prefix="codim-ie-"))
    outdir.mkdir(parents=True, exist_ok=True)
    results = dict(size=list(args.size), samples=args.samples, strands_ill3=args.strands, scenes={})
    for name in args.scenes.split(","):
        ref, ref_info = measure(name, REFERENCE, args, outdir)
        noise, _ = measure(name, REFERENCE, args, outdir, seed=1)
        rows = {REFERENCE: dict(ref_info, noise_floor=error(ref, noise))}
        print(
            f"{name}: reference {ref_info['points']:,} points, {ref_info['total_s']:.1f} s; noise floor "
            f"rms {rows[REFERENCE]['noise_floor']['rms_levels']:.3f} max "
            f"{rows[REFERENCE]['noise_floor']['max_levels']:.2f} levels",
            flush=True,
        )
        for q in QUALITIES:
            px, info = measure(name, q, args, outdir)
            rows[q] = dict(info, **error(ref, px))
            r = rows[q]
            print(
                f"  {q:8s} {r['points']:>10,d} pts  rms {r['rms_levels']:6.3f}  p99 {r['p99_levels']:6.2f}  "
                f"max {r['max_levels']:6.1f} levels  >1 level {100 * r['pixels_over_1_level']:5.2f} % px  "
                f"build {r['build_s']:5.2f} bake {r['bake_s']:5.2f} render {r['render_s']:5.2f} s",
                flush=True,
            )
        results["scenes"][name] = rows
    out = ROOT / "benchmarks" / "results" / "image_error.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(results, indent=1) + "\n")
    print(f"wrote {out.relative_to(ROOT)} (images in {outdir})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
