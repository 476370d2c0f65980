# SPDX-License-Identifier: GPL-3.0-or-later
"""The files the command line reads and writes: paths taken the way Blender takes them (absolute,
relative to the folder the command was started in, ``CODIM_CALLER_CWD`` when set, ``~`` for the
home folder, and for outputs ``//`` relative to the folder of the input .blend), a .blend file
opened with Blender's own messages kept off stdout, a folder checked by writing into it, and a copy
of the open file saved to ``--output``. Every problem is a :class:`UserError`: a sentence for
stderr, never a traceback.
"""

import contextlib
import ctypes
import os
import re
import sys
import tempfile

import bpy


class UserError(Exception):
    """A mistake the user can fix: printed on stderr, exit status 1."""


CALLER_CWD = "CODIM_CALLER_CWD"
"""Environment variable naming the folder relative paths are resolved in (set by ``./codim``)."""


def resolve(text, blend=None):
    """The absolute path ``text`` names: ``~`` expanded; ``//`` relative to the folder of the .blend
    file ``blend`` (a UserError without one); other relative paths in :data:`CALLER_CWD` or, when
    that is not set, the current folder."""
    if text.startswith("//"):
        if blend is None:
            raise UserError(
                f"{text!r} starts with //, Blender's prefix for a path relative to the open .blend "
                "file, but no file is open yet: give the input as a relative or absolute path"
            )
        return os.path.normpath(os.path.join(os.path.dirname(blend), text[2:]))
    path = os.path.expanduser(text)
    if not os.path.isabs(path):
        path = os.path.join(os.environ.get(CALLER_CWD) or os.getcwd(), path)
    return os.path.normpath(path)


def writable_folder(folder, what):
    """Raise UserError unless ``folder`` is an existing folder this process can write a file into
    (tried with a file of its own: permissions alone do not say it, e.g. /proc as root)."""
    if not os.path.isdir(folder):
        problem = "is a file, not a folder" if os.path.exists(folder) else "does not exist"
        raise UserError(f"the folder of {what} {problem}: {folder}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UserError(f"the folder of {what} is not writable: {folder}")
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".codim-write-test-"):
            pass
    except OSError as error:
        raise UserError(f"the folder of {what} cannot hold new files ({error.strerror or error}): {folder}") from None


@contextlib.contextmanager
def _stdout_to_stderr():
    """Blender's own messages while a file is read (``Read blend: ...``, written by its C code on
    file descriptor 1) go to stderr: stdout holds the command's output only (``info --json``)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        _flush_c_stdio()  # Blender's log may sit in C's stdout buffer: out before fd 1 is put back
        os.dup2(saved, 1)
        os.close(saved)


def _flush_c_stdio():
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to ask (not on Linux or macOS): nothing buffered to lose
        pass


def open_blend(path):
    """Open the .blend file ``path`` names (see :func:`resolve`); returns its absolute path."""
    path = resolve(path)
    if os.path.isdir(path):
        raise UserError(f"{path} is a folder, not a .blend file: give the .blend file inside it")
    if not os.path.isfile(path):
        raise UserError(f"no such file: {path}")
    if not re.search(r"\.blend\d*$", path.lower()):  # .blend1, .blend2...: Blender's backups open too
        raise UserError(f"not a .blend file: {path}")
    try:
        with _stdout_to_stderr():
            bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
    except RuntimeError as error:
        raise UserError(f"could not open {path}: {str(error).strip()}") from None
    return path


def check_output(output):
    """Raise UserError unless ``output`` names a .blend file this process can write."""
    if not output.lower().endswith(".blend"):
        raise UserError(f"--output must name a .blend file: {output}")
    if os.path.isdir(output):
        raise UserError(f"--output names a folder, not a .blend file: {output}")
    writable_folder(os.path.dirname(output), "--output")
    if os.path.exists(output) and not os.access(output, os.W_OK):
        raise UserError(f"--output exists and cannot be overwritten: {output}")


def save_copy(output):
    """Save a copy of the open file to ``output`` (the open file stays as it is)."""
    try:
        bpy.ops.wm.save_as_mainfile(filepath=output, copy=True)
    except RuntimeError as error:
        raise UserError(f"could not write {output}: {str(error).strip()}") from None
    if not os.path.isfile(output):
        raise UserError(f"could not write {output}")
