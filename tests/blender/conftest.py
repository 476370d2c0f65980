"""Blender tests run against the extension as a user gets it: built into a zip by Blender's own
tool, installed into a temporary user extensions folder and enabled (see tools/blender_wheel.py).
Every test starts from an empty scene; the installed package is the ``codim`` fixture."""

import atexit
import importlib
import os
import pathlib
import shutil
import sys
import tempfile

import blender_wheel
import pytest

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


# The bpy 4.2 wheel crashes while the interpreter shuts down after a glTF export (status 139, even
# with every test passed; a three-line script that exports a cube does it too). There, the session
# ends with its own exit status as soon as pytest is done, skipping the interpreter's teardown.
_status = [0]


def pytest_sessionfinish(session, exitstatus):
    _status[0] = int(exitstatus)


def pytest_unconfigure(config):
    if bpy.app.version < (4, 3, 0):
        sys.stdout.flush()
        sys.stderr.flush()
        shutil.rmtree(HOME, ignore_errors=True)
        os._exit(_status[0])
