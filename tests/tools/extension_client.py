"""A clean Blender (the bpy wheel with its own user folders, ``BLENDER_USER_*`` set by the caller)
doing what a user does in Preferences > Get Extensions: ``extension_client.py URL`` adds the remote
repository URL (``.../index.json``), refreshes it and installs Codim from it, prints one JSON line
(what is installed and enabled), then waits for a line on stdin (the caller writes a newer build
into the repository meanwhile), checks the repository for updates, updates every extension and
prints a second JSON line."""

import json
import pathlib
import sys
import tomllib

import bpy

REPO_MODULE = "codim_remote"


def _report(repo, results):
    manifest = pathlib.Path(repo.directory) / "codim" / "blender_manifest.toml"
    version = tomllib.loads(manifest.read_text())["version"] if manifest.is_file() else None
    enabled = f"bl_ext.{REPO_MODULE}.codim" in bpy.context.preferences.addons
    state = {"results": [sorted(r) for r in results], "version": version, "enabled": enabled}
    print(json.dumps({**state, "registered": hasattr(bpy.types.Object, "codim")}), flush=True)


def main(url):
    prefs = bpy.context.preferences
    prefs.system.use_online_access = True  # Blender asks the user once; installing needs it
    repo = prefs.extensions.repos.new(name="Codim", module=REPO_MODULE, remote_url=url, source="USER")
    index = list(prefs.extensions.repos).index(repo)
    synced = bpy.ops.extensions.repo_sync(repo_index=index)
    installed = bpy.ops.extensions.package_install(repo_index=index, pkg_id="codim", enable_on_install=True)
    _report(repo, [synced, installed])
    sys.stdin.readline()
    synced = bpy.ops.extensions.repo_sync(repo_index=index)  # Check for Updates
    updated = bpy.ops.extensions.package_upgrade_all()
    _report(repo, [synced, updated])


if __name__ == "__main__":
    main(sys.argv[1])
