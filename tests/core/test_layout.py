"""The engine's layout rules: numpy only (never Blender's modules), relative imports inside the
package (it loads as ``bl_ext.<repo>.codim.codim_addon`` in Blender), a docstring per module."""

import ast
import pathlib

import pytest

ENGINE = pathlib.Path(__file__).resolve().parents[2] / "codim_addon"
BLENDER_MODULES = {"bpy", "mathutils", "bmesh", "gpu", "bpy_extras", "bl_math"}
MODULES = sorted(ENGINE.glob("*.py"))


def imported_names(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, 0
        elif isinstance(node, ast.ImportFrom):
            yield node.module or "", node.level
        elif isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", "")) in {
            "__import__",
            "import_module",
        }:
            for arg in node.args[:1]:
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    yield arg.value, 0


@pytest.mark.parametrize("path", MODULES, ids=lambda p: p.name)
def test_engine_module_imports_no_blender_and_only_relative_codim(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for name, level in imported_names(tree):
        top = name.split(".")[0]
        assert level or top not in BLENDER_MODULES, f"{path.name} imports {name}: the engine is numpy only"
        assert level or top != "codim_addon", f"{path.name} imports {name} absolutely; use a relative import"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: p.name)
def test_engine_module_has_docstring(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    doc = ast.get_docstring(tree)
    assert doc and len(doc.split()) >= 8, f"{path.name} needs a one-paragraph docstring"


def test_layout_check_sees_a_blender_import(tmp_path):
    bad = ast.parse("import numpy\nfrom mathutils import Vector\n")
    assert ("mathutils", 0) in set(imported_names(bad))


def test_no_file_points_outside_the_repository():
    root = ENGINE.parent
    texts = [
        p
        for pattern in ("*.py", "*.md", "*.toml")
        for p in root.rglob(pattern)
        if not {".git", "node_modules"} & set(p.relative_to(root).parts)
        and not any(part.startswith(".venv") for part in p.relative_to(root).parts)
    ]
    texts += [root / "codim", root / ".ci" / "run"]
    needles = ["shared" + "/", "/" + "work/", "](" + "../"]  # spelt in pieces so this file does not match
    outside = [
        f"{p.relative_to(root)}: {needle}"
        for p in texts
        for needle in needles
        if needle in p.read_text(errors="replace")
    ]
    assert not outside, outside
