"""Run Codim inside the PyPI ``bpy`` wheel the way a user runs it: build the extension zip with
Blender's own ``blender_ext.py``, install it into a temporary user extension repository with
``package_install_files`` and enable it.

Used by ``tests/blender/conftest.py``, by ``./codim`` (build, build --repo, demo, bake, render,
info), by ``tools/blender`` and by the benchmarks. :func:`start` must run before anything imports
bpy, because Blender reads ``BLENDER_USER_*`` from the environment when it loads.
"""

import atexit
import contextlib
import fnmatch
import hashlib
import importlib
import importlib.util
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]
REPO = "codim_test"
"""Name (and module) of the temporary user repository the extension is installed into."""


def bpy_scripts():
    """The ``scripts`` folder of the installed bpy wheel, found without importing bpy."""
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("the bpy wheel is not installed in this Python (run ./codim to set it up)")
    package = pathlib.Path(list(spec.submodule_search_locations)[0])
    versions = sorted(p for p in package.iterdir() if p.is_dir() and p.name[:1].isdigit())
    if not versions:
        raise RuntimeError(f"no Blender version folder inside {package}")
    return versions[-1] / "scripts"


def blender_ext(*args):
    """Run Blender's extension tool with plain Python; returns the completed process."""
    scripts = bpy_scripts()
    tool = scripts / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    tags = scripts / "modules" / "_bpy_internal" / "extensions" / "tags.py"
    command = [sys.executable, str(tool), *args]
    if args and args[0] in {"build", "validate"}:
        command += ["--valid-tags", str(tags)]
    return subprocess.run(command, capture_output=True, text=True)


def build(output_dir, source=ROOT):
    """Build and validate the extension zip of ``source`` (the repository) into ``output_dir``;
    returns its path."""
    output_dir = pathlib.Path(output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    done = blender_ext("build", "--source-dir", str(source), "--output-dir", str(output_dir))
    zips = sorted(output_dir.glob("codim-*.zip"), key=lambda p: p.stat().st_mtime)
    if done.returncode != 0 or not zips:
        raise RuntimeError(f"blender_ext build failed:\n{done.stdout}{done.stderr}")
    checked = blender_ext("validate", str(zips[-1]))
    if checked.returncode != 0:
        raise RuntimeError(f"blender_ext validate rejected {zips[-1]}:\n{checked.stdout}{checked.stderr}")
    return zips[-1]


def _excluded(relative, patterns):
    """Whether ``relative`` (a POSIX path in the source, folders ending in '/') matches the
    manifest's ``paths_exclude_pattern`` (gitignore-like: '/x/' anchored, 'x/' any folder, globs)."""
    parts = relative.rstrip("/").split("/")
    folders = parts if relative.endswith("/") else parts[:-1]
    for pattern in patterns:
        body = pattern.strip("/")
        if pattern.startswith("/"):
            candidates = folders[:1] if pattern.endswith("/") else [relative.rstrip("/")]
        else:
            candidates = folders if pattern.endswith("/") else parts
        if any(fnmatch.fnmatchcase(part, body) for part in candidates):
            return True
    return False


def _source_files(source, patterns):
    for folder, dirs, files in os.walk(source):
        base = pathlib.Path(folder).relative_to(source).as_posix()
        prefix = "" if base == "." else f"{base}/"
        dirs[:] = sorted(d for d in dirs if not _excluded(f"{prefix}{d}/", patterns))
        for name in sorted(files):
            if not _excluded(prefix + name, patterns):
                yield prefix + name


def source_digest(source=ROOT):
    """A digest of what goes into the extension zip of ``source``: every file the manifest does not
    exclude (name and contents), and the Blender whose ``blender_ext.py`` builds it."""
    source = pathlib.Path(source)
    manifest = tomllib.loads((source / "blender_manifest.toml").read_text(encoding="utf-8"))
    patterns = manifest.get("build", {}).get("paths_exclude_pattern", [])
    digest = hashlib.sha256(str(bpy_scripts()).encode())
    for relative in _source_files(source, patterns):
        digest.update(relative.encode() + b"\0" + (source / relative).read_bytes() + b"\0")
    return digest.hexdigest()[:16]


CACHE_KEEP = 3
"""How many built zips :func:`cached_build` keeps (other processes may still be installing one)."""


def cached_build(source=ROOT, cache=None):
    """The extension zip of ``source``, built only when its files changed since the last build:
    kept in ``cache`` (default: ``codim-build`` in this Python's environment, or a temporary folder
    when that cannot be written) under :func:`source_digest`. Returns its path."""
    cache = pathlib.Path(cache or pathlib.Path(sys.prefix) / "codim-build")
    key = source_digest(source)
    done = cache / key
    zips = sorted(done.glob("codim-*.zip"))
    if zips:
        return zips[-1]
    try:
        cache.mkdir(parents=True, exist_ok=True)
        staging = pathlib.Path(tempfile.mkdtemp(prefix=f".{key}-", dir=cache))
    except OSError:  # a Python environment we may not write (another user's): build for this run only
        staging = pathlib.Path(tempfile.mkdtemp(prefix="codim-build-"))
        atexit.register(shutil.rmtree, staging, ignore_errors=True)
        return build(staging, source)
    built = build(staging, source)
    try:
        staging.rename(done)
    except OSError:  # another process built the same source meanwhile: use its zip
        shutil.rmtree(staging, ignore_errors=True)
    else:
        for old in sorted(
            (p for p in cache.iterdir() if p.name != key and not p.name.startswith(".")),
            key=lambda p: p.stat().st_mtime,
        )[: -CACHE_KEEP + 1 or None]:
            shutil.rmtree(old, ignore_errors=True)
    return sorted(done.glob("codim-*.zip"))[-1] if done.is_dir() else built


ARCHIVE = "archive"
"""The folder of an extensions repository (``build_repo``) that keeps the versions published before."""


def build_repo(directory, source=ROOT):
    """Make ``directory`` a static extensions repository holding this build of Codim, as Blender's
    ``extension server-generate`` writes one: the zip, ``index.json`` and ``index.html``. Users add
    ``.../index.json`` as a remote repository and get updates from it. What was published before
    stays downloadable: older Codim zips move to ``archive/`` (not scanned: the index lists the
    newest only, as Blender wants one version per extension); a build of a version already
    published replaces its zip. Returns the index path."""
    directory = pathlib.Path(directory)
    if directory.exists() and not directory.is_dir():
        raise RuntimeError(f"{directory} is a file, not a folder")
    directory.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="codim-build-") as staging:
        built = build(staging, source)
        archive = directory / ARCHIVE
        for old in directory.glob("codim-*.zip"):
            if old.name != built.name:
                archive.mkdir(exist_ok=True)
                old.replace(archive / old.name)
        shutil.copy2(built, directory / built.name)
    done = blender_ext("server-generate", "--repo-dir", str(directory), "--html")
    if done.returncode != 0:
        raise RuntimeError(f"blender_ext server-generate failed:\n{done.stdout}{done.stderr}")
    return directory / "index.json"


@contextlib.contextmanager
def _quiet_stdout():
    """Silence the process's stdout (file descriptor 1, which Blender's C code writes to as well)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def add_bundled_python_packages(bpy):
    """Put the site-packages of Blender's bundled Python on ``sys.path`` (after everything else), as
    Blender does: the bpy wheel ships that folder (in 5.0 with USD's Python bindings, ``pxr``, which
    Codim's USD hook needs; the 4.2 wheels ship none) but leaves it off ``sys.path``. Returns the
    folders added."""
    base = bpy.utils.system_resource("PYTHON")
    if not base:
        return []
    added = []
    for folder in sorted(pathlib.Path(base).glob("lib/python3*/site-packages")):
        if folder.is_dir() and str(folder) not in sys.path:
            sys.path.append(str(folder))
            added.append(folder)
    return added


def start(home=None, zip_path=None):
    """Isolate Blender's user folders in ``home`` (by default a new temporary folder, removed at
    exit), import bpy,
    install the built extension there and enable it. Returns the installed package module
    (``bl_ext.codim_test.codim``)."""
    if "bpy" in sys.modules:
        raise RuntimeError("blender_wheel.start() must run before bpy is imported")
    if home is None:  # a folder of our own: removed when Python exits
        home = pathlib.Path(tempfile.mkdtemp(prefix="codim-blender-"))
        atexit.register(shutil.rmtree, home, ignore_errors=True)
    home = pathlib.Path(home)
    for name in ("EXTENSIONS", "CONFIG", "SCRIPTS"):
        os.environ[f"BLENDER_USER_{name}"] = str(home / name.lower())
    if zip_path is None:  # the cached build, copied where callers find it (home/dist)
        built = cached_build()
        (home / "dist").mkdir(parents=True, exist_ok=True)
        zip_path = pathlib.Path(shutil.copy2(built, home / "dist" / built.name))
    import bpy

    add_bundled_python_packages(bpy)  # before the extension registers: it looks for pxr then

    bpy.context.preferences.extensions.repos.new(
        name=REPO, module=REPO, custom_directory=str(home / "repo"), source="USER"
    )
    with _quiet_stdout():  # Blender reports 'STATUS Installed "codim"' on stdout: keep it for errors only
        result = bpy.ops.extensions.package_install_files(filepath=str(zip_path), repo=REPO, enable_on_install=True)
    if result != {"FINISHED"}:
        raise RuntimeError(f"installing {zip_path} failed: {result}")
    return importlib.import_module(f"bl_ext.{REPO}.codim")


def module(codim, name):
    """The module ``name`` of the installed extension's ``operators`` ("bake", "ndstore", ...), in
    whichever of its packages holds it (module names are unique across them), or directly under
    ``operators`` as in revisions before the packages (benchmarks run those too). Raises
    ModuleNotFoundError when no package holds it."""
    import pkgutil

    operators = importlib.import_module(f"{codim.__name__}.operators")
    packages = [info.name for info in pkgutil.iter_modules(operators.__path__) if info.ispkg]
    places = [f"{operators.__name__}.{package}.{name}" for package in packages]
    places.append(f"{operators.__name__}.{name}")  # last: the package "bake" holds the module "bake"
    for place in places:
        if importlib.util.find_spec(place) is not None:
            return importlib.import_module(place)
    raise ModuleNotFoundError(f"no module {name!r} in {operators.__name__}")
