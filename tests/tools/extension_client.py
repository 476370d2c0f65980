"""A clean Blender (the bpy wheel with its own user folders, ``BLENDER_USER_*`` set by the caller)
doing what a user does in Preferences > Get Extensions: ``install URL`` adds the remote repository
URL (``.../index.json``), refreshes it, installs Codim from it and saves the preferences;
``update`` (a later start, the same user folders) refreshes the repository and updates every
extension. Prints one JSON line: what is installed and enabled afterwards."""

import json
import pathlib
import sys
import tomllib

import bpy

REPO_MODULE = "codim_remote"


def _state(repo):
    manifest = pathlib.Path(repo.directory) / "codim" / "blender_manifest.toml"
    version = tomllib.loads(manifest.read_text())["version"] if manifest.is_file() else None
    enabled = f"bl_ext.{REPO_MODULE}.codim" in bpy.context.preferences.addons
    return {"version": version, "enabled": enabled, "registered": hasattr(bpy.types.Object, "codim")}


def main(argv):
    prefs = bpy.context.preferences
    prefs.system.use_online_access = True  # Blender asks the user once; file:// needs it to install
    if argv[0] == "install":
        repo = prefs.extensions.repos.new(name="Codim", module=REPO_MODULE, remote_url=argv[1], source="USER")
    else:
        bpy.ops.wm.read_userpref()  # the bpy wheel starts with factory preferences: read the saved ones
        prefs = bpy.context.preferences
        repo = next(r for r in prefs.extensions.repos if r.module == REPO_MODULE)
    index = list(prefs.extensions.repos).index(repo)
    results = [bpy.ops.extensions.repo_sync(repo_index=index)]
    if argv[0] == "install":
        results.append(bpy.ops.extensions.package_install(repo_index=index, pkg_id="codim", enable_on_install=True))
        prefs.use_preferences_save = False  # saved once, explicitly
        bpy.ops.wm.save_userpref()
    else:
        results.append(bpy.ops.extensions.package_upgrade_all())
    print(json.dumps({"results": [sorted(r) for r in results], **_state(repo)}))


if __name__ == "__main__":
    main(sys.argv[1:])
