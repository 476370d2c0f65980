"""Blender tests run against the extension as a user gets it: built into a zip by Blender's own
tool, installed into a temporary user extensions folder and enabled (see tests/blender_wheel.py).
Every test starts from an empty scene; the installed package is the ``codim`` fixture."""

import atexit
import importlib
import pathlib
import shutil
import sys
import tempfile

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
import blender_wheel  # noqa: E402

HOME = pathlib.Path(tempfile.mkdtemp(prefix="codim-tests-"))
atexit.register(shutil.rmtree, HOME, ignore_errors=True)
CODIM = blender_wheel.start(HOME)
ZIP = next((HOME / "dist").glob("codim-*.zip"))

import bpy  # noqa: E402


@pytest.fixture(scope="session")
def codim():
    """The installed extension package (``bl_ext.codim_test.codim``)."""
    return CODIM


@pytest.fixture(scope="session")
def mods(codim):
    """The installed extension's ``operators`` submodules by attribute: ``mods.bake``, ``mods.ndstore``..."""

    class Modules:
        def __getattr__(self, name):
            return importlib.import_module(f"{codim.__name__}.operators.{name}")

    return Modules()


@pytest.fixture(scope="session")
def engine(codim):
    """The engine as installed inside the extension."""
    return codim.codim_addon


@pytest.fixture(scope="session")
def extension_zip():
    return ZIP


@pytest.fixture(autouse=True)
def empty_scene():
    """Each test starts from an empty scene; the extension stays enabled."""
    bpy.ops.wm.read_homefile(use_empty=True)
    yield bpy.context.scene
