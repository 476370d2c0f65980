# SPDX-License-Identifier: GPL-3.0-or-later
"""Illustration 3 of Banks (1994): a bumpy torus (radii 1.5 and 0.75) with a field of straight
fibres protruding from it, three copies built with ``bpy.ops.codim.add_bumpy_torus`` and
``bpy.ops.codim.add_fur``.

(A) the fibres lit in isolation, equation (1); (B) conditioned by the surface normals, equation (6),
which gives self-shadowing; (C) conditioned and attenuated through the coat, equation (8). Fibre
material of the paper: k_a = 0.1, k_d = 0.9, k_s = 0.1. The paper's coat density rho = 0.02 has no
stated length unit; in this scene's units (the torus's) it would darken the roots by under 2 %, so
panel C uses :data:`DENSITY` per unit length, which makes the attenuation visible; pass
``density=0.02`` to :func:`build` for the literal value. Lit in 3-space by a Sun lamp from the
paper's light direction (0.7, 0.6, 0.38) in camera coordinates; the camera is needed for the
specular term and for the path length toward the eye.

Run standalone: ``.venv/bin/python sample_scenes/illustration_3.py [strands]``.
"""

import math
import sys

if __name__ == "__main__" and "bpy" not in sys.modules:  # from the venv: install the extension first
    import blender_wheel

    blender_wheel.start()

import bpy  # noqa: E402
import common  # noqa: E402
from mathutils import Vector  # noqa: E402

FIBRE_MATERIAL = dict(k_ambient=0.1, k_diffuse=0.9, k_specular=0.1, shininess=20.0, color=(0.9, 0.62, 0.36))
"""The fibres' material (the paper, section 5; colour and shininess are not given)."""
SURFACE_MATERIAL = dict(k_ambient=0.1, k_diffuse=0.6, k_specular=0.0, color=(0.55, 0.36, 0.2))
PAPER_DENSITY = 0.02
DENSITY = 0.97
"""Coat density rho of panel C, per unit length of this scene (see the module docstring)."""
STRANDS = 60_000
LENGTH = 0.2
PANELS = ("A", "B", "C")
LIGHT_CAMERA = (0.7, 0.6, 0.38)
SPACING = 5.3
ELEVATION = math.radians(50.0)


def build(scene=None, *, strands=STRANDS, density=DENSITY, length=LENGTH, segments=3, labels=True):
    """Build the figure in ``scene`` (default: the context scene) with ``strands`` fibres of
    ``segments`` segments per torus. Returns '{A,B,C}_torus', '{A,B,C}_fur', 'camera' and 'sun' (and
    the panel letters as text unless ``labels`` is False)."""
    with common.in_scene(scene) as scene:
        created = {}
        distance = 30.0
        cam = common.add_camera(
            scene,
            (0.0, -distance * math.cos(ELEVATION), distance * math.sin(ELEVATION)),
            (0.0, 0.0, 0.0),
            ortho_scale=SPACING * len(PANELS) + 0.2,
        )
        right, up = common.camera_axes(cam)
        positions = common.grid_positions(len(PANELS), 1, (SPACING, 0.0), right=right, up=up)[0]
        for panel, position in zip(PANELS, positions):
            torus = common.run_add(
                bpy.ops.codim.add_bumpy_torus, major_radius=1.5, minor_radius=0.75, resolution_u=160, resolution_v=80
            )[0]
            torus.name = f"Bumpy Torus {panel}"
            torus.location = position
            common.set_codim(torus, space="PROJECTED", **SURFACE_MATERIAL)
            fur = common.add_fur(
                torus,
                count=int(strands),
                length=length,
                segments=segments,
                direction="NORMAL",
                length_random=0.3,
                direction_random=math.radians(12.0),
                radius=0.004,
                seed=3,
            )
            fur.name = f"Fur {panel}"
            common.set_codim(
                fur,
                space="PROJECTED",
                condition=panel != "A",
                density=float(density) if panel == "C" else 0.0,
                **FIBRE_MATERIAL,
            )
            created[f"{panel}_torus"] = torus
            created[f"{panel}_fur"] = fur
        created["camera"] = cam
        back = cam.rotation_euler.to_matrix() @ Vector((0.0, 0.0, 1.0))  # toward the camera
        if labels:
            for panel, position in zip(PANELS, positions):
                common.add_label(scene, panel, position - up * 2.75 + back * 3.0, cam, size=0.6)
        toward = Vector((0.0, 0.0, 0.0))
        for axis, value in zip((right, up, back), LIGHT_CAMERA):
            toward += axis * value
        created["sun"] = common.add_sun(scene, toward, strength=1.0)
        common.set_background(scene)
    return created


if __name__ == "__main__":
    count = int(sys.argv[1]) if len(sys.argv) > 1 else STRANDS
    common.main(lambda: build(strands=count), "illustration_3")
