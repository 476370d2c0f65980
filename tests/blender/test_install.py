"""The extension installs, validates and registers like any extension from the platform."""

import sys
import zipfile

import addon_utils
import blender_wheel
import bpy

MODULE = f"bl_ext.{blender_wheel.REPO}.codim"
MENUS = ("VIEW3D_MT_add", "VIEW3D_MT_curve_add", "VIEW3D_MT_object", "TOPBAR_MT_file_export")
"""Blender's menus Codim may add entries to (Add, Add > Curve where the fur entry lives, ...)."""


def codim_classes():
    """Every class the installed extension registers, from each submodule's classes tuple."""
    package = sys.modules[MODULE]
    return {cls for module in vars(package.operators).values() for cls in getattr(module, "classes", ())}


def codim_state(classes):
    """Everything Codim can leave registered in Blender, as comparable sets."""
    classes = {cls.__name__ for cls in classes if cls.is_registered}
    handlers = {
        (kind, getattr(fn, "__module__", ""), getattr(fn, "__name__", ""))
        for kind in dir(bpy.app.handlers)
        if not kind.startswith("_")
        for fn in (getattr(bpy.app.handlers, kind) if isinstance(getattr(bpy.app.handlers, kind), list) else ())
        if "codim" in getattr(fn, "__module__", "")
    }
    menus = set()
    for menu_name in MENUS:
        menu = getattr(bpy.types, menu_name)
        draw = getattr(menu.draw, "_draw_funcs", [])
        menus |= {(menu_name, fn.__module__, fn.__name__) for fn in draw if "codim" in fn.__module__}
    props = {(owner.__name__, "codim") for owner in (bpy.types.Object, bpy.types.Scene) if hasattr(owner, "codim")}
    modules = {name for name in sys.modules if name.startswith(MODULE + ".")}
    return classes, handlers, menus, props, bool(modules) and MODULE in bpy.context.preferences.addons


def test_installed_from_the_zip_not_the_source(codim):
    assert codim.__name__ == MODULE
    repo = bpy.context.preferences.extensions.repos[blender_wheel.REPO]
    assert codim.__file__.startswith(repo.custom_directory)
    assert str(blender_wheel.ROOT) not in codim.__file__
    assert hasattr(bpy.types.Object, "codim") and hasattr(bpy.types.Scene, "codim")


def test_disable_then_enable_leaves_nothing_behind_and_restores_everything(codim):
    classes = codim_classes()
    enabled = codim_state(classes)
    assert enabled[0] == {cls.__name__ for cls in classes} and enabled[0], "classes not registered"
    assert enabled[3] == {("Object", "codim"), ("Scene", "codim")} and enabled[4]
    assert {menu for menu, _module, _name in enabled[2]} >= {"VIEW3D_MT_add", "VIEW3D_MT_curve_add"}
    addon_utils.disable(MODULE, default_set=True)
    assert codim_state(classes) == (set(), set(), set(), set(), False)
    addon_utils.enable(MODULE, default_set=True)
    assert codim_state(codim_classes()) == enabled
    # and once more, to catch state a second registration would duplicate
    addon_utils.disable(MODULE, default_set=True)
    addon_utils.enable(MODULE, default_set=True)
    assert codim_state(codim_classes()) == enabled


def test_manifest_and_zip_validate(extension_zip):
    for target in (str(blender_wheel.ROOT), str(extension_zip)):
        done = blender_wheel.blender_ext("validate", target)
        assert done.returncode == 0, done.stdout + done.stderr


def test_zip_holds_exactly_the_runtime_files(extension_zip):
    root = blender_wheel.ROOT
    expected = {"blender_manifest.toml", "__init__.py", "LICENSE"}
    for package in ("codim_addon", "operators"):
        expected |= {
            p.relative_to(root).as_posix() for p in (root / package).rglob("*.py") if "__pycache__" not in p.parts
        }
    with zipfile.ZipFile(extension_zip) as archive:
        names = {n for n in archive.namelist() if not n.endswith("/")}
    assert names == expected
