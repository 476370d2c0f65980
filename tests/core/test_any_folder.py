"""The suite runs whatever the checkout's folder is called: Download ZIP unpacks into
``codim-main``, which is not a Python identifier, and the root ``__init__.py`` (the extension's)
must not be imported as a package named after the folder (see the root conftest.py)."""

import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
SUBSET = ["tests/core", "tests/blender/test_install.py", "tests/blender/test_bake.py"]
"""What runs in the copy: the engine tests and two Blender test files (built, installed, baked)."""


def tracked_files(root):
    """The checkout's files: git's list when it is a clone, else everything but the ignored folders."""
    listing = ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"]
    done = subprocess.run(listing, cwd=root, capture_output=True, text=True)
    if done.returncode == 0 and done.stdout:
        return [root / name for name in done.stdout.split("\0") if name]
    skip = {".git", "dist", "out", "node_modules", "__pycache__", ".pytest_cache", ".hypothesis", ".ruff_cache"}
    return [
        p
        for p in root.rglob("*")
        if p.is_file()
        and not (set(p.relative_to(root).parts) & skip)
        and not any(part.startswith(".venv") for part in p.relative_to(root).parts)
    ]


def copy_tree(root, target):
    for path in tracked_files(root):
        if path.is_file():
            (target / path.relative_to(root)).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, target / path.relative_to(root))
    return target


def test_the_suite_passes_in_a_folder_whose_name_is_not_an_identifier(tmp_path):
    tree = copy_tree(ROOT, tmp_path / "codim-main")
    here = pathlib.Path(__file__).relative_to(ROOT).as_posix()
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *SUBSET, "--deselect", here],
        cwd=tree,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
    assert " passed" in done.stdout and " error" not in done.stdout
    assert "codim-main" not in done.stdout  # no test was collected as a module of the folder's package
