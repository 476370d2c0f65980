# SPDX-License-Identifier: GPL-3.0-or-later
"""The frames ``render`` renders and the files it writes them to: the frame lists Blender's ``-f``
and the render farms write (``1-10``, ``-5--1``, ``1,3,5..7``, ``1-9:2``), a list written back short,
and the file each frame goes to, named from a ``####`` pattern as Blender names it (``frame_####.png``,
7 -> ``frame_0007.png``, -1 -> ``frame_-0001.png``), so a farm's chunks never write each other's
files; the image formats an output's extension names, set on the scene's render settings.
"""

import argparse
import os
import re

_PART = re.compile(r"\s*(-?\d+)\s*(?:(?:-|\.\.)\s*(-?\d+)\s*(?::\s*(\d+)\s*)?)?")


def frame_list(text):
    """The frames ``text`` names, in order, each once: comma-separated parts ``N``, ``A-B`` or
    ``A..B`` (inclusive; Blender's ``-f`` and the farms' forms) and ``A-B:S`` (every S-th from A, as
    Open Job Description writes steps); negative frames too (``-5--1``, ``-2..3``)."""
    frames = []
    for part in text.split(","):
        match = _PART.fullmatch(part)
        if not match:
            raise argparse.ArgumentTypeError(f"expected frames like 1-10, -5--1 or 1,3,5..7, got {text!r}")
        start = int(match.group(1))
        end = int(match.group(2)) if match.group(2) is not None else start
        step = int(match.group(3) or 1)
        if end < start:
            raise argparse.ArgumentTypeError(f"the range {part.strip()!r} ends before it starts")
        if step < 1:
            raise argparse.ArgumentTypeError(f"the step of {part.strip()!r} must be at least 1")
        frames.extend(range(start, end + 1, step))
    return list(dict.fromkeys(frames))


def frames_text(frames):
    """``frames`` written short, runs of consecutive frames as ``A..B`` (``1..3,7``)."""
    parts, run = [], [frames[0]]
    for frame in frames[1:] + [None]:
        if frame is not None and frame == run[-1] + 1:
            run.append(frame)
            continue
        parts.append(f"{run[0]}..{run[-1]}" if len(run) > 1 else f"{run[0]}")
        run = [frame]
    return ",".join(parts)


def positive(text):
    """``text`` as a whole number of at least 1 (an argparse type)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, got {value}")
    return value


def frame_number(frame, digits):
    """``frame`` as Blender writes it for a run of ``digits`` '#' (C's ``%.*d``: the digits padded,
    a minus sign before them: -1 -> ``-0001``)."""
    return f"{'-' if frame < 0 else ''}{abs(frame):0{digits}d}"


def frame_filename(pattern, frame):
    """The file a frame renders to: the last run of '#' in ``pattern`` replaced by the frame number
    zero-padded to its length (``frame_####.png``, 7 -> ``frame_0007.png``, -1 -> ``frame_-0001.png``);
    without '#', ``_####`` goes before the extension."""
    directory, name = os.path.split(pattern)
    runs = list(re.finditer(r"#+", name))
    if runs:
        run = runs[-1]
        number = frame_number(frame, len(run.group()))
        name = name[: run.start()] + number + name[run.end() :]
    else:
        stem, extension = os.path.splitext(name)
        name = f"{stem}_{frame_number(frame, 4)}{extension}"
    return os.path.join(directory, name)


def output_extension(pattern):
    """The image extension ``pattern`` names, lower case, or '' when it has none (``frame_####``,
    ``frame.####``: Blender then adds the format's own)."""
    extension = os.path.splitext(os.path.basename(pattern))[1].lower()
    return "" if "#" in extension else extension


FORMATS = {
    ".png": "PNG",
    ".jpg": "JPEG",
    ".jpeg": "JPEG",
    ".exr": "OPEN_EXR",
    ".tif": "TIFF",
    ".tiff": "TIFF",
    ".bmp": "BMP",
    ".webp": "WEBP",
}


def set_format(scene, name):
    """Render ``scene``'s frames as image format ``name`` (one of :data:`FORMATS`' values)."""
    settings = scene.render.image_settings
    if hasattr(settings, "media_type"):  # Blender 5: the media type first, then its format
        settings.media_type = "MULTI_LAYER_IMAGE" if name == "OPEN_EXR_MULTILAYER" else "IMAGE"
    settings.file_format = name
