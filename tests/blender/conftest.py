"""Blender tests run against the extension as a user gets it: built into a zip by Blender's own
tool, installed into a temporary user extensions folder and enabled (see tools/blender_wheel.py).
Every test starts from an empty scene; the installed package is the ``codim`` fixture."""

import atexit
import os
import pathlib
import shutil
import sys
import tempfile

import blender_wheel
import numpy as np
import pytest

HOME = pathlib.Path(tempfile.mkdtemp(prefix="codim-tests-"))
atexit.register(shutil.rmtree, HOME, ignore_errors=True)
CODIM = blender_wheel.start(HOME)
ZIP = next((HOME / "dist").glob("codim-*.zip"))

import bpy  # noqa: E402
import helpers  # noqa: E402  (it imports bpy)


@pytest.fixture(scope="session")
def codim():
    """The installed extension package (``bl_ext.codim_test.codim``)."""
    return CODIM


@pytest.fixture(scope="session")
def mods(codim):
    """The installed extension's ``operators`` submodules by attribute: ``mods.bake``, ``mods.ndstore``..."""

    class Modules:
        def __getattr__(self, name):
            try:
                return blender_wheel.module(codim, name)
            except ModuleNotFoundError as error:  # hasattr() probes (hypothesis does) get False
                raise AttributeError(name) from error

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


# The 4.x bpy wheels do not shut down cleanly: 4.2 crashes while the interpreter shuts down after a
# glTF export (status 139, even with every test passed; a three-line script that exports a cube
# does it too), and 4.5 hangs after the whole Blender suite (Blender's own exit has run: its
# leak report is printed; seen in .ci/run, not with any half of the suite). There, the session ends
# with its own exit status as soon as pytest is done, skipping the interpreter's teardown.
_status = [0]


def pytest_sessionfinish(session, exitstatus):
    _status[0] = int(exitstatus)


def pytest_unconfigure(config):
    if bpy.app.version < (5, 0, 0):
        sys.stdout.flush()
        sys.stderr.flush()
        shutil.rmtree(HOME, ignore_errors=True)
        os._exit(_status[0])


def _state(obj):
    """Everything of ``obj`` a bake could change, as bytes: each attribute of its data (name, type,
    domain, values), its materials and modifiers, its Codim note and its world matrix."""
    data = obj.data
    attributes = []
    for attribute in sorted(data.attributes, key=lambda a: a.name):
        key = {
            "FLOAT_COLOR": "color",
            "BYTE_COLOR": "color",
            "FLOAT_VECTOR": "vector",
            "FLOAT2": "vector",
            "FLOAT": "value",
            "INT": "value",
            "BOOLEAN": "value",
            "INT8": "value",
        }.get(attribute.data_type)
        values = b""
        if key is not None and len(attribute.data):
            width = {"color": 4, "vector": 3 if attribute.data_type == "FLOAT_VECTOR" else 2}.get(key, 1)
            dtype = {"INT": np.int32, "BOOLEAN": bool, "INT8": np.int32}.get(attribute.data_type, np.float32)
            array = np.empty(len(attribute.data) * width, dtype=dtype)
            attribute.data.foreach_get(key, array)
            values = array.tobytes()
        attributes.append((attribute.name, attribute.data_type, attribute.domain, values))
    materials = [slot.material.name if slot.material else None for slot in obj.material_slots]
    return {
        "data": data.name_full,
        "attributes": attributes,
        "materials": materials,
        "modifiers": [(m.name, m.type) for m in obj.modifiers],
        "note": obj.codim.note,
        "matrix": np.array(obj.matrix_world).tobytes(),
        "active_colour": getattr(getattr(data, "color_attributes", None), "active_color_name", None),
    }


@pytest.fixture(scope="session")
def snapshot():
    """``snapshot(obj)``: the state of ``obj`` a refusal must leave byte for byte as it was."""
    return _state


@pytest.fixture(scope="session")
def blender_tool():
    """``blender_tool(*args, cwd=...)``: ``tools/blender`` (Blender's own command line in this
    Python's bpy wheel, Codim installed as a user installs it) run as a worker runs ``blender``;
    ``plain=True`` without Codim. Returns the completed process (text output)."""
    import subprocess

    tool = pathlib.Path(__file__).resolve().parents[2] / "tools" / "blender"

    def run(*args, cwd, plain=False, timeout=300):
        env = dict(os.environ, CODIM_PYTHON=sys.executable)
        env.pop("CODIM_CALLER_CWD", None)
        if plain:
            env["CODIM_PLAIN_BLENDER"] = "1"
        return subprocess.run(
            [str(tool), *map(str, args)], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
        )

    run.path = tool
    return run


# ------------------------------------------------------------------------------------------------
# what Blender draws: the evaluated geometry, and a fresh process without Codim


def _evaluated_attribute(obj, name):
    """``name`` of ``obj``'s evaluated geometry as an (N, width) array (None when it has none)."""
    data = helpers.evaluated(obj).data
    attribute = data.attributes.get(name)
    if attribute is None:
        return None
    key, width, dtype = {
        "FLOAT_COLOR": ("color", 4, np.float32),
        "FLOAT_VECTOR": ("vector", 3, np.float32),
        "BOOLEAN": ("value", 1, bool),
        "FLOAT": ("value", 1, np.float32),
    }[attribute.data_type]
    values = np.empty(len(attribute.data) * width, dtype=dtype)
    attribute.data.foreach_get(key, values)
    return values.reshape(-1, width)


def _evaluated_normals(obj):
    """The vertex normals (N, 3) of ``obj``'s evaluated mesh."""
    mesh = helpers.evaluated(obj).data
    values = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertex_normals.foreach_get("vector", values)
    return values.reshape(-1, 3)


@pytest.fixture(scope="session")
def drawn():
    """``drawn.positions(obj)`` (N, 3), ``drawn.colours(obj)`` (N, 4) (``codim_shading``),
    ``drawn.normals(obj)`` (N, 3) (vertex normals) and ``drawn.attribute(obj, name)`` of what
    Blender draws of ``obj``: its evaluated geometry."""
    import types

    return types.SimpleNamespace(
        positions=lambda obj: _evaluated_attribute(obj, "position"),
        normals=_evaluated_normals,
        colours=lambda obj: _evaluated_attribute(obj, "codim_shading"),
        attribute=_evaluated_attribute,
        evaluated=helpers.evaluated,
    )


@pytest.fixture(scope="session")
def without_codim():
    """``without_codim(script, *args, home=...)``: run the Python ``script`` (``sys.argv[1:]`` =
    ``args``) in a fresh process of this venv's bpy with no extension installed (its user folders
    under ``home``); fails the test when it fails. Returns the completed process."""
    import subprocess

    def run(script, *args, home, timeout=600):
        home = pathlib.Path(home)
        env = dict(
            os.environ, **{f"BLENDER_USER_{k}": str(home / k.lower()) for k in ("EXTENSIONS", "CONFIG", "SCRIPTS")}
        )
        done = subprocess.run(
            [sys.executable, "-c", script, *map(str, args)], env=env, capture_output=True, text=True, timeout=timeout
        )
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
        return done

    return run


_PLAY_WITHOUT_CODIM = r"""
import sys
import bpy
import numpy as np

bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
assert not hasattr(bpy.types.Object, "codim"), "Codim is installed in this Blender"
scene = bpy.context.scene
out = {}
for frame in map(int, sys.argv[3].split(",")):
    scene.frame_set(frame)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    for obj in scene.objects:
        if obj.type not in {"MESH", "CURVES"}:
            continue
        data = obj.evaluated_get(depsgraph).data
        for name, key, width in (("position", "vector", 3), ("codim_shading", "color", 4)):
            attribute = data.attributes.get(name)
            if attribute is not None:
                values = np.empty(len(attribute.data) * width, dtype=np.float32)
                attribute.data.foreach_get(key, values)
                out[f"{obj.name}|{name}|{frame}"] = values.reshape(-1, width)
np.savez(sys.argv[2], **out)
"""


@pytest.fixture(scope="session")
def played_without_codim(without_codim):
    """``played_without_codim(blend, frames, tmp_path)``: open the saved ``blend`` in a process
    without Codim and play ``frames``; returns what it drew, ``{"<object>|<attribute>|<frame>":
    (N, width) array}`` for ``position`` and ``codim_shading`` of every mesh and curves object."""

    def play(blend, frames, tmp_path):
        out = pathlib.Path(tmp_path) / "played.npz"
        without_codim(_PLAY_WITHOUT_CODIM, blend, out, ",".join(map(str, frames)), home=pathlib.Path(tmp_path) / "home")
        return dict(np.load(out))

    return play
