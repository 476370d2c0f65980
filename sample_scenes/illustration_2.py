# SPDX-License-Identifier: GPL-3.0-or-later
"""Illustration 2 of Banks (1994), the satin ball: a sphere in 3-space with a north-south (meridian)
field of fibres, four copies side by side, built with ``bpy.ops.codim.add_satin_sphere``.

(A) the integral curves of the field alone, lit with equation (1) (the sphere is a holdout: not
drawn, but it hides the fibres on the far side; fewer and thicker fibres so single curves show);
(B) the sphere (codimension 1) alone; (C) the fibres lit with equation (1), neglecting any
self-shadowing; (D) the fibres conditioned by the sphere's normals, equation (6). Material of the
paper: k_a = 0.1, k_d = 0.5, k_s = 1.0, colour (1.0, 0.25, 0.30) (shininess is not given: 20).
Lit in 3-space ('PROJECTED') by one Sun lamp of strength 1 from the paper's light direction
(0.7, 0.6, 0.38) read in camera coordinates (x right, y up, z toward the viewer), seen by an
orthographic camera 25 degrees above the equator (the specular term needs the view).

Run standalone: ``.venv/bin/python sample_scenes/illustration_2.py`` (writes out/illustration_2.*).
"""

import math
import sys

if __name__ == "__main__" and "bpy" not in sys.modules:  # from the venv: install the extension first
    import blender_wheel

    blender_wheel.start()

import bpy  # noqa: E402
import common  # noqa: E402
from mathutils import Vector  # noqa: E402

MATERIAL = dict(k_ambient=0.1, k_diffuse=0.5, k_specular=1.0, shininess=20.0, color=(1.0, 0.25, 0.30))
"""The satin ball's material (the paper, section 4)."""
PANELS = ("A", "B", "C", "D")
LIGHT_CAMERA = (0.7, 0.6, 0.38)
"""Toward the light in camera coordinates (x right, y up, z toward the viewer)."""
SPACING = 2.6
ELEVATION = math.radians(25.0)
"""The camera looks down on the balls by this much, so the meridians' convergence at the pole shows."""


def light_world(camera):
    """The Sun's direction toward the light in world space: :data:`LIGHT_CAMERA` in ``camera``'s axes."""
    axes = camera.rotation_euler.to_matrix()
    return axes @ Vector(LIGHT_CAMERA)


def build(scene=None, *, meridians=720, sparse_meridians=48, labels=True):
    """Build the figure in ``scene`` (default: the context scene). Returns 'A_fibres', 'A_sphere'
    (a holdout), 'B_sphere', 'C_fibres', 'C_sphere', 'D_fibres', 'D_sphere', 'camera' and 'sun' (and the
    panel letters as text unless ``labels`` is False)."""
    with common.in_scene(scene) as scene:
        created = {}
        positions = common.grid_positions(len(PANELS), 1, (SPACING, 0.0))[0]
        for panel, position in zip(PANELS, positions):
            fibres = panel != "B"
            count = sparse_meridians if panel == "A" else meridians
            radius = 0.012 if panel == "A" else 0.0035
            objs = common.run_add(
                bpy.ops.codim.add_satin_sphere,
                radius=1.0,
                resolution_u=96,
                resolution_v=48,
                fibres=fibres,
                meridians=count,
                fibre_samples=49,
                fibre_radius=radius,
            )
            sphere = next(o for o in objs if o.type == "MESH")
            sphere.name = f"Satin Sphere {panel}"
            sphere.location = position
            common.set_codim(sphere, space="PROJECTED", **MATERIAL)
            created[f"{panel}_sphere"] = sphere
            if fibres:
                fur = next(o for o in objs if o.type == "CURVES")
                fur.name = f"Satin Fibres {panel}"
                common.set_codim(fur, space="PROJECTED", condition=panel == "D", density=0.0, **MATERIAL)
                created[f"{panel}_fibres"] = fur
            if panel == "A":  # the field alone: the sphere is not drawn, but hides the far side's fibres
                sphere.is_holdout = True
        cam = created["camera"] = common.add_camera(
            scene,
            (0.0, -20.0 * math.cos(ELEVATION), 20.0 * math.sin(ELEVATION)),
            (0.0, 0.0, 0.0),
            ortho_scale=SPACING * len(PANELS) + 0.3,
        )
        _, up = common.camera_axes(cam)
        back = cam.rotation_euler.to_matrix() @ Vector((0.0, 0.0, 1.0))
        if labels:
            for panel, position in zip(PANELS, positions):
                common.add_label(scene, panel, position - up * 1.5 + back * 3.0, cam, size=0.4)
        created["sun"] = common.add_sun(scene, light_world(cam), strength=1.0)
        common.set_background(scene)
    return created


if __name__ == "__main__":
    common.main(build, "illustration_2")
