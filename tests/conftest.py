"""The test suite's shared configuration. The repository root holds the extension's ``__init__.py``,
so pytest would collect the root folder as a package named after the folder and import that file: in
a folder whose name is not a Python identifier (``codim-main`` from Download ZIP) the import fails,
and in any other it imports the extension, and bpy, before the Blender tests have set Blender up.
The root is collected as a plain folder instead."""

import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


class _RootAsFolder:
    """Collects the repository root as a plain folder. A plugin, not a conftest hook: pytest asks
    the hooks of a folder's parent how to collect it. (This file is not at the root: pytest would
    import a root conftest.py as a module of the root package, and so the extension with it.)"""

    @pytest.hookimpl(tryfirst=True)
    def pytest_collect_directory(self, path, parent):
        if path == ROOT:
            return pytest.Dir.from_parent(parent, path=path)
        return None


def pytest_configure(config):
    config.pluginmanager.register(_RootAsFolder(), "codim-root-as-folder")
