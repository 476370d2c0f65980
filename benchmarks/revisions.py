"""Measure another revision of Codim beside this checkout, in the same run: :func:`build_zip`
builds the extension zip of a git revision (from a temporary ``git worktree``), and :func:`child`
runs a benchmark script in a process of its own against a given zip (the bpy wheel holds one
extension per process) and returns the JSON it wrote."""

import json
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]


def build_zip(revision=None, work=None):
    """The extension zip of ``revision`` (None: this checkout), built into ``work``."""
    import blender_wheel

    work = pathlib.Path(work or tempfile.mkdtemp(prefix="codim-revision-"))
    if revision is None:
        return blender_wheel.build(work / "current")
    tree = work / f"tree-{revision}"
    subprocess.run(["git", "worktree", "add", "--detach", str(tree), revision], cwd=ROOT, check=True)
    try:
        return blender_wheel.build(work / f"dist-{revision}", source=tree)
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, check=False)


def child(script, zip_path, args):
    """Run ``script --zip ZIP --output JSON ARGS`` in a new process; returns the JSON it wrote."""
    result = pathlib.Path(zip_path).with_suffix(f".{pathlib.Path(script).stem}.json")
    command = [sys.executable, str(script), "--zip", str(zip_path), "--output", str(result), "--plot", "", *args]
    done = subprocess.run(command, cwd=ROOT)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed (exit status {done.returncode})")
    return json.loads(result.read_text())


def write_results(path, results):
    """Write a benchmark's ``results`` as JSON to ``path`` (its folder made) and say so."""
    out = pathlib.Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")
    return out


def add_arguments(parser, name, baseline_help="a git revision to measure too, in a process of its own"):
    """The options every comparison benchmark takes: ``--zip`` (measure that extension zip, as
    :func:`child` passes it), ``--baseline`` (a revision beside this checkout), ``--output`` and
    ``--plot`` (benchmarks/results/NAME.json and benchmarks/plots/NAME.png)."""
    parser.add_argument("--zip", help="measure this extension zip instead of this checkout's")
    parser.add_argument("--baseline", help=baseline_help)
    parser.add_argument("--output", default=str(ROOT / "benchmarks" / "results" / f"{name}.json"))
    parser.add_argument("--plot", default=str(ROOT / "benchmarks" / "plots" / f"{name}.png"))
