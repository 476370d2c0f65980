"""Speed versus accuracy of Codim's bakes, measured: what each quality knob costs and buys.

Run from the repository root: ``.venv/bin/python benchmarks/accuracy.py [--quick] [--no-plots]``.
For every paper scene (Illustration 1: curves and tori, k = 1, 2 x n = 3, 4, plain and compensated;
Illustration 2: the satin sphere at shininess 20/100/500 and its conditioned meridian fibres;
Illustration 3: straight fur on the bumpy torus, conditioned and attenuated) it sweeps the knobs
(mesh resolution, points per curve, segments per strand, analytic versus discrete frames, float32
versus float64), times the engine part of the bake (frames + ``shading.shade`` at the vertices;
median of repeats) and measures the colour error of the interpolated bake against the exact
float64 model at dense points inside the elements (``accuracy_scenes``). It also measures the
compensation exponent (solved versus Table 1's 4 decimals), leaving out conditioning, engine time
and peak memory versus point count (1e3 .. 5e6) and a per-point Python loop baseline. Writes
``benchmarks/results/accuracy.json`` (``accuracy_quick.json`` with --quick) and, unless
--no-plots, ``benchmarks/plots/accuracy_*.png`` (matplotlib, only needed for plots).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import pathlib
import platform
import statistics
import sys
import time
import tracemalloc

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
import accuracy_scenes as A  # noqa: E402
from accuracy_scenes import frames, geometry, model, shading  # noqa: E402

LSB = A.LSB


def timed(fn, repeats):
    """Median wall time (s) of ``repeats`` calls after one warm-up call, and the last result."""
    out = fn()
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def run_case(records, scene, knob, value, variant, case, repeats, **extra):
    t, colours = timed(case.bake, repeats)
    rms, mx, p99 = case.evaluate(colours)
    rec = dict(
        scene=scene,
        knob=knob,
        value=value,
        variant=variant,
        points=case.points,
        ms=1e3 * t,
        rms=rms,
        max=mx,
        p99=p99,
        **extra,
    )
    records.append(rec)
    print(
        f"  {scene:28s} {knob}={value!s:>10} {variant:14s} N={case.points:>8d} {1e3 * t:8.2f} ms "
        f"rms {rms:.2e} p99 {p99:.2e} max {mx:.2e}",
        flush=True,
    )
    return rec


# ----------------------------------------------------------------------------------------- sweeps


def sweep_ill1(records, quick, repeats):
    samples = (
        [160, 320, 640, 1280, 2560, 5120, 10240]
        if quick
        else [160, 320, 640, 1280, 2560, 3840, 5120, 7680, 10240, 20480, 40960]
    )
    res = [16, 32, 48, 64, 96, 128, 192] if quick else [16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512]
    variant_at = set(samples[1::2] + res[1::2]) if quick else None
    for n in (3, 4):
        for row in ("plain", "compensated"):
            p = model.compensation_exponent(1, n) if row == "compensated" else 1.0
            scene = f"ill1 curve k=1 n={n} {row}"
            for s in samples:
                run_case(
                    records, scene, "points per curve", s, "analytic f64", A.wound_curve(n, s, exponent=p), repeats
                )
                if variant_at is None or s in variant_at:
                    run_case(
                        records,
                        scene,
                        "points per curve",
                        s,
                        "discrete f64",
                        A.wound_curve(n, s, exponent=p, frame_kind="discrete"),
                        repeats,
                    )
                    run_case(
                        records,
                        scene,
                        "points per curve",
                        s,
                        "analytic f32",
                        A.wound_curve(n, s, exponent=p, dtype=np.float32),
                        repeats,
                    )
    for n in (3, 4):
        for row in ("plain", "compensated") if n == 4 else ("plain",):  # p(2, 3) = 1: compensated == plain
            p = model.compensation_exponent(2, n) if row == "compensated" else 1.0
            scene = f"ill1 torus k=2 n={n} {row}"
            for r in res:
                if n == 3:
                    s = geometry.torus3(nu=2 * r, nv=r)
                    args = (s, geometry.torus3_map, A.torus_uv)
                else:
                    s = geometry.clifford_torus(r1=A.CLIFFORD_R, r2=A.CLIFFORD_R, nu=r, nv=r)
                    args = (s, lambda u, w: geometry.clifford_torus_map(u, w, A.CLIFFORD_R, A.CLIFFORD_R), A.torus_uv)
                kw = dict(exponent=p)
                lights = [A.ill1_light(n)]
                value = f"{s.points.shape[0] // r}x{r}"
                run_case(
                    records,
                    scene,
                    "mesh resolution",
                    value,
                    "analytic f64",
                    A.surface_case(*args, A.ILL1_MATERIAL, lights, **kw),
                    repeats,
                )
                if variant_at is None or r in variant_at:
                    run_case(
                        records,
                        scene,
                        "mesh resolution",
                        value,
                        "discrete f64",
                        A.surface_case(*args, A.ILL1_MATERIAL, lights, frame_kind="discrete", **kw),
                        repeats,
                    )
                    run_case(
                        records,
                        scene,
                        "mesh resolution",
                        value,
                        "analytic f32",
                        A.surface_case(*args, A.ILL1_MATERIAL, lights, dtype=np.float32, **kw),
                        repeats,
                    )


def sweep_ill2(records, quick, repeats):
    light, eye = A.camera(0.0, 10.0)
    lights = [shading.Light(direction=tuple(light))]
    res = [16, 32, 64, 96, 128, 192, 256] if quick else [16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512]
    variant_at = set(res[1::2]) if quick else None
    for e in (20.0, 100.0, 500.0):
        mat = shading.Material(shininess=e, **A.SATIN)
        scene = f"ill2 satin sphere e={e:g}"
        for r in res:
            s = geometry.satin_sphere(nu=2 * r, nv=r)
            args = (s, geometry.sphere_map, A.sphere_uv, mat, lights)
            value = f"{2 * r}x{r}"
            run_case(
                records,
                scene,
                "mesh resolution",
                value,
                "analytic f64",
                A.surface_case(*args, eye=tuple(eye), normal_fn=A.sphere_normal_any),
                repeats,
            )
            if variant_at is None or r in variant_at:
                run_case(
                    records,
                    scene,
                    "mesh resolution",
                    value,
                    "discrete f64",
                    A.surface_case(*args, eye=tuple(eye), frame_kind="discrete"),
                    repeats,
                )
                run_case(
                    records,
                    scene,
                    "mesh resolution",
                    value,
                    "analytic f32",
                    A.surface_case(*args, eye=tuple(eye), normal_fn=A.sphere_normal_any, dtype=np.float32),
                    repeats,
                )
    # panel D: meridian fibres on the sphere, conditioned (eq. 6)
    mat = shading.Material(shininess=20.0, **A.SATIN)
    meridians = 96 if quick else 360
    lon = np.arange(meridians) * (A.TWO_PI / meridians)

    def fibre_map_for(lon_all):
        def fmap(v):
            p, d = geometry.sphere_map(lon_all, v)
            return p, d[..., 1:2, :]

        return fmap

    for samples in [9, 17, 33, 65, 129] if quick else [9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257]:
        lat = np.linspace(-0.5 * math.pi, 0.5 * math.pi, samples)
        V = np.tile(lat, (meridians, 1))
        t = np.arange(1, 8) / 8
        lon_v = np.repeat(lon, samples)
        lon_ref = np.repeat(lon, (samples - 1) * 7)
        for variant, cond in (("analytic f64", True), ("no conditioning", False)):
            # the fibre map depends on which points are asked: vertices or reference samples
            case = _fibre_case(V, lon_v, lon_ref, fibre_map_for, mat, lights, eye, t, cond)
            run_case(records, "ill2 fibres D conditioned", "points per fibre", samples, variant, case, repeats)


def _fibre_case(V, lon_v, lon_ref, fibre_map_for, mat, lights, eye, t, cond):
    """Meridian fibres: the bake may leave conditioning out (``cond``); the reference keeps it."""
    maps = {len(lon_v): fibre_map_for(lon_v), len(lon_ref): fibre_map_for(lon_ref)}

    def cmap(v):
        return maps[len(v)](v)

    ref_case = A.curve_case(
        V,
        cmap,
        mat,
        lights,
        cyclic=False,
        eye=tuple(eye),
        surface_normal_fn=A.sphere_normal_any,
        condition=True,
        per_segment=len(t) + 1,
    )
    if cond:
        return ref_case
    bake_case = A.curve_case(
        V,
        cmap,
        mat,
        lights,
        cyclic=False,
        eye=tuple(eye),
        surface_normal_fn=A.sphere_normal_any,
        condition=False,
        per_segment=len(t) + 1,
    )
    return A.Case(bake_case.points, bake_case.bake, ref_case.evaluate)


def sweep_ill3(records, quick, repeats):
    light, eye = A.camera(50.0, 12.0)
    # the bumpy torus the fur grows on: diffuse under the figure's light, its own mesh resolution
    res = [16, 32, 48, 64, 96, 128, 192] if quick else [16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512]
    for r in res:
        s = geometry.bumpy_torus(nu=2 * r, nv=r)
        case = A.surface_case(
            s, geometry.bumpy_torus_map, A.torus_uv, A.ILL1_MATERIAL, [shading.Light(direction=tuple(light))]
        )
        run_case(records, "ill3 bumpy torus", "mesh resolution", f"{2 * r}x{r}", "analytic f64", case, repeats)
    roots = A.fur_roots(4000 if quick else 20000)
    for density in (0.9, 0.02):
        scene = f"ill3 fur C rho={density:g}"
        for seg in [1, 2, 3, 4, 8, 16] if quick else [1, 2, 3, 4, 6, 8, 12, 16, 24, 32]:
            kw = dict(density=density, eye=eye, light=light)
            run_case(
                records,
                scene,
                "segments per strand",
                seg,
                "analytic f64",
                A.fur_case(roots, seg, **kw),
                repeats,
                strands=len(roots[0]),
            )
            if seg in (1, 3, 8):
                run_case(
                    records,
                    scene,
                    "segments per strand",
                    seg,
                    "discrete f64",
                    A.fur_case(roots, seg, frame_kind="discrete", **kw),
                    repeats,
                    strands=len(roots[0]),
                )
                run_case(
                    records,
                    scene,
                    "segments per strand",
                    seg,
                    "analytic f32",
                    A.fur_case(roots, seg, dtype=np.float32, **kw),
                    repeats,
                    strands=len(roots[0]),
                )
                # leaving conditioning out (panel C without eq. 6): error against the conditioned reference
                ref = A.fur_case(roots, seg, **kw)
                nocond = A.fur_case(roots, seg, condition=False, **kw)
                run_case(
                    records,
                    scene,
                    "segments per strand",
                    seg,
                    "no conditioning",
                    A.Case(nocond.points, nocond.bake, ref.evaluate),
                    repeats,
                    strands=len(roots[0]),
                )


def exponent_study():
    out = []
    for (k, n), tab in A.TABLE_1.items():
        p, err = A.exponent_table_error(k, n)
        out.append(dict(k=k, n=n, solved=p, table=tab, max_colour_difference=err))
    return out


# ----------------------------------------------------------------------------------------- scale


def _scale_inputs(kind, N, rng):
    pts = rng.standard_normal((N, 3)).astype(np.float32)
    if kind == "mesh k=2 n=3":
        a = rng.standard_normal((N, 2, 3)).astype(np.float32)
        fr, _ = frames.tangent_frame(a)
        mat = shading.Material(shininess=20.0, **A.SATIN)
        return dict(points=pts, frame=fr, material=mat, lights=[A.ill1_light(3)], view=(0.0, -1.0, 0.0))
    t = rng.standard_normal((N, 1, 3)).astype(np.float32)
    t /= np.linalg.norm(t, axis=2, keepdims=True)
    if kind == "curve k=1 n=3":
        return dict(
            points=pts,
            frame=t,
            material=A.ILL1_MATERIAL,
            lights=[A.ill1_light(3)],
            exponent=model.compensation_exponent(1, 3),
        )
    nrm = rng.standard_normal((N, 3)).astype(np.float32)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    h = (rng.random(N) * 0.2).astype(np.float32)
    light, eye = A.camera(50.0)
    return dict(
        points=pts,
        frame=t,
        material=A.FUR_MATERIAL,
        lights=[shading.Light(direction=tuple(light))],
        eye=tuple(eye),
        surface_normal=nrm,
        condition=True,
        height=h,
        density=0.9,
    )


def scale_study(quick):
    Ns = [1000, 3000, 10000, 30000, 100000, 300000, 1000000] + ([] if quick else [3000000, 5000000])
    rng = np.random.default_rng(1)
    rows = []
    for kind in ("mesh k=2 n=3", "curve k=1 n=3", "fur k=1 cond+atten"):
        for N in Ns:
            kw = _scale_inputs(kind, N, rng)
            repeats = max(3, min(25, int(3e6 // N))) if not quick else max(2, min(9, int(1e6 // N)))
            t, _ = timed(functools.partial(shading.shade, **kw), repeats)
            tracemalloc.start()
            shading.shade(**kw)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            rows.append(
                dict(
                    case=kind,
                    points=N,
                    ms=1e3 * t,
                    ns_per_point=1e9 * t / N,
                    peak_mib=peak / 2**20,
                    output_mib=N * 16 / 2**20,
                )
            )
            print(
                f"  scale {kind:20s} N={N:>8d} {1e3 * t:9.3f} ms {1e9 * t / N:7.1f} ns/pt peak {peak / 2**20:7.1f} MiB",
                flush=True,
            )
    return rows


# ----------------------------------------------------------------------------------------- baseline


def python_loop_fur(points, tangents, normals, heights, light, eye, mat, rho):
    """How most add-ons would write it: one Python iteration per point, math module only."""
    lx, ly, lz = light
    C = mat.color
    ka, kd, ks, e = mat.k_ambient, mat.k_diffuse, mat.k_specular, mat.shininess
    log_keep = math.log1p(-rho)
    out = []
    for (px, py, pz), (tx, ty, tz), (nx, ny, nz), h in zip(points, tangents, normals, heights):
        vx, vy, vz = eye[0] - px, eye[1] - py, eye[2] - pz
        vl = math.sqrt(vx * vx + vy * vy + vz * vz)
        vx, vy, vz = vx / vl, vy / vl, vz / vl
        lt = lx * tx + ly * ty + lz * tz
        vt = vx * tx + vy * ty + vz * tz
        ln = math.sqrt((lx - lt * tx) ** 2 + (ly - lt * ty) ** 2 + (lz - lt * tz) ** 2)
        vn = math.sqrt((vx - vt * tx) ** 2 + (vy - vt * ty) ** 2 + (vz - vt * tz) ** 2)
        s = ln * vn - lt * vt
        spec = ks * max(s, 0.0) ** e
        nl = nx * lx + ny * ly + nz * lz
        nv = nx * vx + ny * vy + nz * vz
        cond = max(nl, 0.0)
        d = h / max(abs(nl), 1e-30) + h / max(abs(nv), 1e-30)
        w = cond * math.exp(d * log_keep)
        out.append(
            (
                min(ka * C[0] + w * (kd * C[0] * ln + spec), 1.0),
                min(ka * C[1] + w * (kd * C[1] * ln + spec), 1.0),
                min(ka * C[2] + w * (kd * C[2] * ln + spec), 1.0),
                1.0,
            )
        )
    return out


def baseline_study(quick):
    N = 5000 if quick else 20000
    kw = _scale_inputs("fur k=1 cond+atten", N, np.random.default_rng(2))
    kw64 = {k: (v.astype(np.float64) if isinstance(v, np.ndarray) else v) for k, v in kw.items()}
    light = kw["lights"][0].direction
    args = (
        kw64["points"].tolist(),
        kw64["frame"][:, 0, :].tolist(),
        kw64["surface_normal"].tolist(),
        kw64["height"].tolist(),
        light,
        kw["eye"],
        kw["material"],
        kw["density"],
    )
    t_py, res = timed(lambda: python_loop_fur(*args), 1 if quick else 3)
    t_np32, c32 = timed(lambda: shading.shade(**kw), 9)
    t_np64, c64 = timed(lambda: shading.shade(**kw64), 9)
    diff = float(np.abs(np.asarray(res) - c64).max())
    row = dict(
        points=N,
        python_ns=1e9 * t_py / N,
        engine_f32_ns=1e9 * t_np32 / N,
        engine_f64_ns=1e9 * t_np64 / N,
        speedup_f32=t_py / t_np32,
        speedup_f64=t_py / t_np64,
        max_abs_diff_vs_f64=diff,
    )
    print(
        f"  baseline fur N={N}: python {row['python_ns']:.0f} ns/pt, engine f32 {row['engine_f32_ns']:.1f}, "
        f"f64 {row['engine_f64_ns']:.1f} ns/pt; x{row['speedup_f32']:.0f}; |diff| {diff:.1e}",
        flush=True,
    )
    return row


# ----------------------------------------------------------------------------------------- summary


def cheapest(records, metric):
    """Per scene and variant: the cheapest setting (fewest points: timings on the shared machine are
    too noisy to rank close settings) whose ``metric`` error is < 1/255."""
    best = {}
    for r in records:
        if r[metric] < LSB:
            key = (r["scene"], r["variant"])
            if key not in best or (r["points"], r["ms"]) < (best[key]["points"], best[key]["ms"]):
                best[key] = r
    return best


def pareto(points):
    """Indices of the (time, error) Pareto front, sorted by time."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def plots(records, scale_rows, outdir):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    groups = {
        "ill1_curves": [s for s in dict.fromkeys(r["scene"] for r in records) if "curve" in s],
        "ill1_tori": [s for s in dict.fromkeys(r["scene"] for r in records) if "ill1 torus" in s],
        "ill2": [s for s in dict.fromkeys(r["scene"] for r in records) if s.startswith("ill2")],
        "ill3": [s for s in dict.fromkeys(r["scene"] for r in records) if s.startswith("ill3")],
    }
    written = []
    for name, scenes in groups.items():
        fig, axes = plt.subplots(1, len(scenes), figsize=(4.2 * len(scenes), 3.8), squeeze=False)
        for ax, scene in zip(axes[0], scenes):
            rs = [r for r in records if r["scene"] == scene]
            for variant, marker in (
                ("analytic f64", "o"),
                ("discrete f64", "s"),
                ("analytic f32", "^"),
                ("no conditioning", "x"),
            ):
                vs = [r for r in rs if r["variant"] == variant]
                if vs:
                    ax.loglog(
                        [r["ms"] for r in vs], [r["max"] for r in vs], marker, ms=4, label=f"{variant} max", alpha=0.8
                    )
            main = [r for r in rs if r["variant"] == "analytic f64"]
            ax.loglog([r["ms"] for r in main], [r["rms"] for r in main], ".:", color="gray", label="analytic f64 rms")
            cand = [r for r in rs if r["variant"] != "no conditioning"]
            pts = [(r["ms"], r["max"]) for r in cand]
            front = [cand[i] for i in pareto(pts)]
            ax.loglog(
                [r["ms"] for r in front],
                [r["max"] for r in front],
                "-",
                color="red",
                lw=1.2,
                label="Pareto front (max)",
            )
            for r in main[:: max(1, len(main) // 5)]:
                ax.annotate(str(r["value"]), (r["ms"], r["max"]), fontsize=6, xytext=(2, 3), textcoords="offset points")
            ax.axhline(LSB, color="k", lw=0.8, ls="--")
            ax.text(ax.get_xlim()[0], LSB * 1.1, " 1/255", fontsize=7)
            ax.set_title(scene, fontsize=8)
            ax.set_xlabel("bake time, engine (ms)", fontsize=8)
            ax.set_ylabel("colour error (full brightness = 1)", fontsize=8)
            ax.tick_params(labelsize=7)
        axes[0][0].legend(fontsize=6)
        fig.tight_layout()
        path = outdir / f"accuracy_{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    if scale_rows:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.8))
        for case in dict.fromkeys(r["case"] for r in scale_rows):
            rs = [r for r in scale_rows if r["case"] == case]
            a1.loglog([r["points"] for r in rs], [r["ns_per_point"] for r in rs], "o-", ms=3, label=case)
            a2.loglog([r["points"] for r in rs], [r["peak_mib"] for r in rs], "o-", ms=3, label=case)
        rs = [r for r in scale_rows if r["case"] == scale_rows[0]["case"]]
        a2.loglog([r["points"] for r in rs], [r["output_mib"] for r in rs], "k--", lw=0.8, label="output (N,4) f32")
        a1.set_xlabel("points")
        a1.set_ylabel("shade time per point (ns)")
        a2.set_xlabel("points")
        a2.set_ylabel("peak traced memory (MiB)")
        a1.legend(fontsize=7)
        a2.legend(fontsize=7)
        fig.tight_layout()
        path = outdir / "accuracy_scale.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer settings and repeats (< 2 minutes)")
    ap.add_argument("--no-plots", action="store_true")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    repeats = 3 if args.quick else 5
    records = []
    print("Illustration 1", flush=True)
    sweep_ill1(records, args.quick, repeats)
    print("Illustration 2", flush=True)
    sweep_ill2(records, args.quick, repeats)
    print("Illustration 3", flush=True)
    sweep_ill3(records, args.quick, repeats)
    exps = exponent_study()
    print("scale", flush=True)
    scale_rows = scale_study(args.quick)
    base = baseline_study(args.quick)
    results = dict(
        machine=dict(platform=platform.platform(), cpus=os.cpu_count(), numpy=np.__version__),
        quick=args.quick,
        repeats=repeats,
        records=records,
        exponent=exps,
        scale=scale_rows,
        baseline=base,
    )
    for metric in ("max", "p99", "rms"):
        best = cheapest(records, metric)
        results[f"cheapest_{metric}"] = [
            dict(scene=k[0], variant=k[1], **{x: v[x] for x in ("knob", "value", "points", "ms", "rms", "p99", "max")})
            for k, v in best.items()
        ]
    print(f"\ncheapest setting with error < 1/255 (analytic f64 frames); total {time.perf_counter() - t0:.0f} s")
    best = {m: cheapest(records, m) for m in ("max", "p99", "rms")}
    print(f"{'scene':32s}" + "".join(f" | {m + ' < 1/255':>22s} {'ms':>7s}" for m in best))
    for scene in dict.fromkeys(r["scene"] for r in records):
        line = f"{scene:32s}"
        for m in best:
            a = best[m].get((scene, "analytic f64"))
            line += (
                f" | {a['knob'].split()[0] + ' ' + str(a['value']) if a else 'none measured':>22s} "
                f"{a['ms'] if a else float('nan'):7.2f}"
            )
        print(line)
    for e in exps:
        print(
            f"exponent k={e['k']} n={e['n']}: solved {e['solved']:.7f} table {e['table']} "
            f"max colour diff {e['max_colour_difference']:.1e}"
        )
    results["total_s"] = time.perf_counter() - t0
    out = HERE / "results" / ("accuracy_quick.json" if args.quick else "accuracy.json")
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(results, indent=1))
    print(f"wrote {out.relative_to(HERE.parent)}")
    if not args.no_plots:
        try:
            for p in plots(records, scale_rows, HERE / "plots"):
                print(f"wrote {p.relative_to(HERE.parent)}")
        except ImportError:
            print("matplotlib not installed: no plots (pip install -r benchmarks/requirements.txt)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
