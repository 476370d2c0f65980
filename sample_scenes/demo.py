# SPDX-License-Identifier: GPL-3.0-or-later
"""``./codim demo``: build every sample scene with the installed extension, bake it, save
``out/<scene>.blend`` and render ``out/<scene>.png`` with Cycles (CPU, 480 x 270, 32 samples, no
denoising: about a minute on two cores), plus a few frames of the animated torus; then measure the
paper's compensation claim on Illustration 1 (``compensation.py``), print the table and write
``out/compensation.md``. Exits non-zero when anything fails.

Options: ``--docs`` renders at 1280 x 720 (DOCS_RESOLUTION) and copies the renders into
docs/images (the README gallery);
``--lights N`` random lights for the measurement (default 1024); ``--strands N`` fibres per torus
in Illustration 3; ``--samples N`` Cycles samples.
"""

import argparse
import pathlib
import shutil
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
import blender_wheel  # noqa: E402

CODIM = blender_wheel.start()

import animated_torus  # noqa: E402
import artist_fur  # noqa: E402
import bpy  # noqa: E402
import common  # noqa: E402
import compensation  # noqa: E402
import illustration_1  # noqa: E402
import illustration_2  # noqa: E402
import illustration_3  # noqa: E402

RESOLUTION = (480, 270)
DOCS_RESOLUTION = (1280, 720)
"""``--docs`` renders at this size, large enough to show single strands in the README gallery."""
SAMPLES = 32
ANIMATION_FRAMES = (1, 9, 17, 25, 33, 41)
DOC_IMAGES = {"illustration_1", "illustration_2", "illustration_3", "artist_fur", "animated_torus_009"}
"""The renders ``--docs`` copies into docs/images for the README gallery."""


def _save_and_render(name, out, samples, resolution):
    blend = out / f"{name}.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    print(blend, flush=True)
    png = common.render(out / f"{name}.png", samples, resolution)
    print(png, flush=True)
    return pathlib.Path(png)


def run(out, *, docs=False, lights=1024, strands=illustration_3.STRANDS, samples=SAMPLES, resolution=RESOLUTION):
    """The whole demo; returns the PNG paths written."""
    out.mkdir(parents=True, exist_ok=True)
    pngs = []
    scenes = (
        ("illustration_1", illustration_1.build),
        ("illustration_2", illustration_2.build),
        ("illustration_3", lambda: illustration_3.build(strands=strands)),
        ("artist_fur", artist_fur.build),
        ("animated_torus", animated_torus.build),
    )
    for name, build in scenes:
        started = time.perf_counter()
        common.fresh_scene()
        created = build()
        if name == "artist_fur":
            artist_fur.bake(created)
        else:
            if bpy.ops.codim.bake_all() != {"FINISHED"}:
                raise RuntimeError(f"baking {name} failed")
        pngs.append(_save_and_render(name, out, samples, resolution))
        if name == "animated_torus":
            pngs += [pathlib.Path(p) for p in animated_torus.render_frames(out, ANIMATION_FRAMES, 8, resolution)]
            for p in pngs[-len(ANIMATION_FRAMES) :]:
                print(p, flush=True)
        print(f"{name}: {time.perf_counter() - started:.1f} s", flush=True)
    started = time.perf_counter()
    rows = compensation.measure_compensation(lights)
    table = compensation.compensation_markdown(rows, lights)
    (out / "compensation.md").write_text(table)
    print(table)
    print(out / "compensation.md")
    print(f"compensation measurement: {time.perf_counter() - started:.1f} s", flush=True)
    if docs:
        images = ROOT / "docs" / "images"
        images.mkdir(parents=True, exist_ok=True)
        for png in pngs:
            if png.stem not in DOC_IMAGES:
                continue
            shutil.copy(png, images / png.name)
            print(images / png.name)
    return pngs


def main(argv=None):
    parser = argparse.ArgumentParser(prog="./codim demo", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(ROOT / "out"), help="folder for the .blend and .png files")
    parser.add_argument("--docs", action="store_true", help="also copy the renders into docs/images")
    parser.add_argument("--lights", type=int, default=1024, help="random lights for the compensation measurement")
    parser.add_argument("--strands", type=int, default=illustration_3.STRANDS, help="fibres per torus (Illustration 3)")
    parser.add_argument("--samples", type=int, default=SAMPLES, help="Cycles samples per pixel")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    try:
        run(
            pathlib.Path(args.out),
            docs=args.docs,
            lights=args.lights,
            strands=args.strands,
            samples=args.samples,
            resolution=DOCS_RESOLUTION if args.docs else RESOLUTION,
        )
    except Exception as error:  # a demo that fails must say so and exit non-zero
        import traceback

        traceback.print_exc()
        print(f"codim demo failed: {error}", file=sys.stderr)
        return 1
    print(f"codim demo: done in {time.perf_counter() - started:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
