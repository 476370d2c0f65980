"""``./codim bench``: run Codim's benchmarks and print one table of their headline figures.

Default (quick, a few minutes): ``bench_engine.py --quick``, ``bench_frames.py --quick``,
``bench_bake.py --repeat 3``, ``bench_fur.py --quick --no-render`` and ``accuracy.py --quick --no-plots``,
each as a subprocess with this interpreter. Quick runs leave the committed full-size results alone: they
write ``results/*_quick.json``. ``--full`` runs the whole study at full size
(engine, frames, bake with 5 repeats, fur with renders, accuracy with plots, image_error) and updates
``benchmarks/results/*.json``; it installs ``benchmarks/requirements.txt`` (matplotlib, for the accuracy
plots only) into the running venv with pip when matplotlib is missing, and never otherwise.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import pathlib
import subprocess
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results"

QUICK = [
    # (script, args, the results file it writes)
    ("bench_engine.py", ["--quick"], "engine_quick.json"),
    ("bench_frames.py", ["--quick", "--repeat", "5"], "frames_quick.json"),
    ("bench_bake.py", ["--repeat", "3", "--output", str(RESULTS / "bake_quick.json")], "bake_quick.json"),
    ("bench_fur.py", ["--quick", "--no-render"], "fur_quick.json"),
    ("bench_scale.py", ["--quick"], "scale_quick.json"),
    ("accuracy.py", ["--quick", "--no-plots"], "accuracy_quick.json"),
]
FULL = [
    ("bench_engine.py", [], "engine.json"),
    ("bench_frames.py", [], "frames.json"),
    ("bench_bake.py", ["--repeat", "5"], "bake.json"),
    ("bench_fur.py", [], "fur.json"),
    ("bench_scale.py", [], "scale.json"),
    ("accuracy.py", [], "accuracy.json"),
    ("image_error.py", [], "image_error.json"),
]


def ensure_matplotlib():
    """pip-install benchmarks/requirements.txt into this interpreter's environment if matplotlib is missing."""
    if importlib.util.find_spec("matplotlib") is not None:
        return
    print("bench: installing benchmarks/requirements.txt (matplotlib, for the accuracy plots)", flush=True)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--disable-pip-version-check",
            "-q",
            "-r",
            str(HERE / "requirements.txt"),
        ],
        check=True,
    )


def run(script, args, result):
    """Run one benchmark script; returns (seconds, exit code, results dict or None)."""
    print(f"\n=== {script} {' '.join(args)}", flush=True)
    t0 = time.perf_counter()
    code = subprocess.run([sys.executable, str(HERE / script), *args], cwd=ROOT).returncode
    seconds = time.perf_counter() - t0
    path = RESULTS / result
    data = json.loads(path.read_text()) if code == 0 and path.exists() else None
    return seconds, code, data


def _ms(s):
    return f"{1e3 * s:.1f} ms"


def headlines(script, data):
    """[(figure, value)] of one script's results."""
    out = []
    if script == "bench_engine.py":
        f = data["fur_float32"]
        out.append(
            (
                f"shade, fur {f['points']:,} pts f32",
                f"{_ms(f['shade_s'])}, {f['shade_ns_per_point']:.1f} ns/pt, {f['ratio_to_floor']:.1f}x memory floor",
            )
        )
        out.append(("shade vs plain numpy", f"{f['speedup_vs_plain']:.1f}x faster"))
    elif script == "bench_frames.py":
        for r in data["rows"]:
            out.append((f"{r['case']}", f"{r['after_ms']:.1f} ms (x{r['speedup']:.1f} vs general path)"))
    elif script == "bench_bake.py":
        for r in data["results"]:
            out.append((f"bake {r['case']}", f"{r['total_ms']:.1f} ms total"))
    elif script == "bench_fur.py":
        for key, label in (
            ("generate_s", "make_fur"),
            ("bake_s", "bake fur"),
            ("render_baked_emission_s", "render fur (emission)"),
        ):
            if isinstance(data.get(key), (int, float)):
                out.append((f"{label}, {data['segments']:,} segments", f"{data[key]:.2f} s"))
    elif script == "bench_scale.py":
        for r in data["rows"]:
            if r["points"] >= 1_000_000 or r["points"] == max(x["points"] for x in data["rows"]):
                out.append(
                    (
                        f"bake {r['case']} {r['points']:,} pts",
                        f"{1e3 * r['seconds']:.1f} ms, {r['extra_bytes'] / 2**20:.0f} MiB extra",
                    )
                )
    elif script == "accuracy.py":
        for row in data.get("cheapest_p99", []):
            if row["variant"] == "analytic f64":
                out.append(
                    (f"p99 < 1/255: {row['scene']}", f"{row['value']} ({row['points']:,} pts, {row['ms']:.2f} ms)")
                )
    elif script == "image_error.py":
        for scene, rows in data["scenes"].items():
            for q in ("DRAFT", "PREVIEW", "FINAL"):
                r = rows[q]
                out.append(
                    (
                        f"{scene} {q.lower()}",
                        f"rms {r['rms_levels']:.2f} / max {r['max_levels']:.1f} levels, {r['total_s']:.1f} s",
                    )
                )
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="the whole study at full size, with plots and image_error")
    args = ap.parse_args(argv)
    plan = FULL if args.full else QUICK
    if args.full:
        ensure_matplotlib()
    RESULTS.mkdir(exist_ok=True)
    summary, failed = [], []
    t0 = time.perf_counter()
    for script, script_args, result in plan:
        seconds, code, data = run(script, script_args, result)
        if data is None:
            failed.append(script)
            summary.append((script, "FAILED", f"exit {code}"))
            continue
        try:
            rows = headlines(script, data)
        except (KeyError, TypeError) as error:  # a script changed its output: still show the rest
            rows = [("(results not understood)", repr(error))]
        summary.append((script, f"{seconds:.0f} s", f"results/{result}"))
        summary.extend(("  " + figure, value, "") for figure, value in rows)
    print(
        f"\n{'Codim benchmarks (' + ('full' if args.full else 'quick') + ')':60s}"
        f" total {time.perf_counter() - t0:.0f} s"
    )
    width = max(len(r[0]) for r in summary)
    for figure, value, extra in summary:
        print(f"{figure:{width}s}  {value}  {extra}".rstrip())
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
