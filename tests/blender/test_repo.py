"""The extensions repository: ``./codim build --repo DIR`` writes a static repository
(the zip, ``index.json`` and ``index.html``, as Blender's ``extension server-generate`` writes
them); a clean Blender (the bpy wheel with user folders of its own, tests/tools/extension_client.py)
adds it by URL, installs Codim from it, and after a newer build is written there updates to it,
while the version published before stays in ``archive/``. And the zip is built again only when
the source it is built from changed (``blender_wheel.cached_build``)."""

import json
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import blender_wheel

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLIENT = ROOT / "tests" / "tools" / "extension_client.py"


def _client(home, url):
    """The client started on ``url`` with user folders in ``home``: (process, its first report)."""
    env = dict(os.environ)
    for name in ("EXTENSIONS", "CONFIG", "SCRIPTS"):
        env[f"BLENDER_USER_{name}"] = str(home / name.lower())
    process = subprocess.Popen(
        [sys.executable, str(CLIENT), url],
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    return process, _report(process)


def _report(process):
    for line in process.stdout:
        if line.startswith("{"):
            return json.loads(line)
    process.wait(timeout=60)
    raise AssertionError(f"the client ended ({process.returncode}) without a report:\n{process.stderr.read()}")


def _newer_source(tmp_path):
    """A copy of the repository whose manifest has the next patch version; returns (copy, version)."""
    copy = tmp_path / "newer"
    shutil.copytree(
        ROOT, copy, ignore=shutil.ignore_patterns(".git", ".venv*", "dist", "out", "node_modules", "__pycache__")
    )
    manifest = copy / "blender_manifest.toml"
    text = manifest.read_text()
    version = next(line.split('"')[1] for line in text.splitlines() if line.startswith("version ="))
    major, minor, patch = map(int, version.split("."))
    newer = f"{major}.{minor}.{patch + 1}"
    manifest.write_text(text.replace(f'version = "{version}"', f'version = "{newer}"', 1))
    return copy, version, newer


def test_build_repo_writes_a_repository_blender_installs_and_updates_from(tmp_path):
    repo = tmp_path / "repo"
    done = subprocess.run(
        [str(ROOT / "codim"), "build", "--repo", "repo"], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    index = json.loads((repo / "index.json").read_text())
    (entry,) = index["data"]
    assert entry["id"] == "codim" and (repo / entry["archive_url"]).is_file() and (repo / "index.html").is_file()
    with zipfile.ZipFile(repo / entry["archive_url"]) as archive:
        assert "blender_manifest.toml" in archive.namelist()
    url = (repo / "index.json").as_uri()
    assert url in done.stdout

    process, first = _client(tmp_path / "home", url)
    try:
        copy, version, newer = _newer_source(tmp_path)
        done = {"results": [["FINISHED"], ["FINISHED"]], "enabled": True, "registered": True}
        assert first == {**done, "version": version}

        published = (repo / f"codim-{version}.zip").read_bytes()
        blender_wheel.build_repo(repo, copy)
        assert [p.name for p in repo.glob("codim-*.zip")] == [f"codim-{newer}.zip"]
        assert [e["version"] for e in json.loads((repo / "index.json").read_text())["data"]] == [newer]
        # what was published stays, byte for byte, for studios that pin it (README)
        assert (repo / "archive" / f"codim-{version}.zip").read_bytes() == published
        process.stdin.write("updated\n")
        process.stdin.flush()
        assert _report(process) == {**done, "version": newer}
    finally:
        process.kill()
        process.communicate(timeout=60)


def test_build_repo_bad_input_is_one_error(tmp_path):
    target = tmp_path / "taken"
    target.write_text("a file")
    done = subprocess.run(
        [str(ROOT / "codim"), "build", "--repo", "taken"], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 1 and done.stderr.strip().splitlines() == [
        f"codim: error: {target} is a file, not a folder"
    ]
    assert target.read_text() == "a file"


def test_the_zip_is_built_again_only_when_its_source_changed(tmp_path, monkeypatch):
    """Built once per source: a second call finds it (no build); a change in a file the manifest
    leaves out of the zip (tests/) does not build again, a change in a file the zip holds does."""
    copy, _, _ = _newer_source(tmp_path)
    cache = tmp_path / "cache"
    first = blender_wheel.cached_build(copy, cache)
    builds = []
    real = blender_wheel.build
    monkeypatch.setattr(blender_wheel, "build", lambda *a: builds.append(a) or real(*a))
    assert blender_wheel.cached_build(copy, cache) == first and builds == []
    (copy / "tests" / "core" / "test_model.py").write_text("# not in the zip\n", encoding="utf-8")
    assert blender_wheel.cached_build(copy, cache) == first and builds == []
    engine = copy / "codim_addon" / "model.py"
    engine.write_text(engine.read_text(encoding="utf-8") + "\n# changed\n", encoding="utf-8")
    second = blender_wheel.cached_build(copy, cache)
    assert second != first and len(builds) == 1
    with zipfile.ZipFile(second) as archive:
        assert archive.read("codim_addon/model.py").endswith(b"# changed\n")
