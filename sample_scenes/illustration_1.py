# SPDX-License-Identifier: GPL-3.0-or-later
"""Illustration 1 of Banks (1994): local diffuse illumination of a k-manifold in n-space, k in {1, 2}
and n in {3, 4}, built with Codim's public operators.

Columns, left to right, in the order of the paper's labels (p = 4.7635, 7.6737, 1, 2): a curve
wound on the ordinary torus (k=1, n=3), a curve wound on the Clifford torus (k=1, n=4), the
ordinary torus (k=2, n=3) and the Clifford torus (k=2, n=4). The top row is plain diffuse
(equation 1, compensation 'NONE'); the bottom row compensates for the excess brightness of high
codimension (equation 5, compensation 'AUTO', the exponents of Table 1). Every object is lit in its
own n-space ('AMBIENT') by one directional light of strength 1, without specular; the light is the
caption's (0.7, 0.6, 0.38) in 3-space and, for the 4-space objects, (0.7, 0.6, 0.38, 0.0) (the OCR
of the 4-space vector is damaged; this is ``Scene.codim.light_direction``'s default). The light is
given in the objects' own coordinates (torus axis = local z), and every object is turned by the
same 60 degrees about x so the orthographic camera sees the rings from above their plane.

Run standalone: ``.venv/bin/python sample_scenes/illustration_1.py`` (writes out/illustration_1.*).
"""

import math
import sys

if __name__ == "__main__" and "bpy" not in sys.modules:  # from the venv: install the extension first
    import blender_wheel

    blender_wheel.start()

import bpy  # noqa: E402
import common  # noqa: E402

LIGHT = (0.7, 0.6, 0.38, 0.0)
"""Toward the light, in the objects' own space (first 3 components for n = 3)."""
COLUMNS = ((1, 3), (1, 4), (2, 3), (2, 4))
"""(k, n) of each column, in the paper's order."""
TABLE_1 = {(1, 3): 4.7635, (1, 4): 7.6737, (2, 3): 1.0, (2, 4): 2.0}
"""The paper's Table 1: the compensation exponent p(k, n)."""
ROWS = ("plain", "compensated")
MATERIAL = dict(k_ambient=0.05, k_diffuse=0.95, k_specular=0.0, color=(1.0, 0.85, 0.55))
"""k_a + k_d = 1, so no baked colour is clipped and the diffuse term can be read back exactly."""
WINDING = (20, 1)
"""The curve w = 20 u: 20 turns around the tube in one turn around the ring."""
CLIFFORD_RADIUS = 1.4
"""r1 = r2 of the Clifford torus, so its projection is about as large as the 1.5 / 0.75 torus."""
TILT = math.radians(60.0)
SPACING = (5.2, 4.6)


def name(k, n, row):
    """Key of an object in the dict :func:`build` returns, e.g. 'k1_n4_compensated'."""
    return f"k{k}_n{n}_{row}"


def _add(k, n):
    if k == 1:
        return common.run_add(
            bpy.ops.codim.add_torus_curve,
            dimension=n,
            winding_a=WINDING[0],
            winding_b=WINDING[1],
            radius=0.035,
            radius_1=CLIFFORD_RADIUS,
            radius_2=CLIFFORD_RADIUS,
            major_radius=1.5,
            minor_radius=0.75,
        )[0]
    return common.run_add(
        bpy.ops.codim.add_torus,
        dimension=n,
        radius_1=CLIFFORD_RADIUS,
        radius_2=CLIFFORD_RADIUS,
        major_radius=1.5,
        minor_radius=0.75,
        resolution_u=96,
        resolution_v=64,
    )[0]


def build(scene=None, *, light=LIGHT, labels=True):
    """Build the figure in ``scene`` (default: the context scene): eight objects keyed by
    :func:`name`, plus 'camera' (and text labels of k, n and p unless ``labels`` is False, as in
    the paper's plate). Sets the scene's n-D light to ``light``."""
    with common.in_scene(scene) as scene:
        scene.codim.light_direction[:4] = light
        scene.codim.light_intensity = 1.0
        created = {}
        positions = common.grid_positions(len(COLUMNS), len(ROWS), SPACING)
        for r, row in enumerate(ROWS):
            for c, (k, n) in enumerate(COLUMNS):
                obj = _add(k, n)
                obj.name = f"{'Curve' if k == 1 else 'Torus'} k={k} n={n} {row}"
                common.set_codim(
                    obj, space="AMBIENT", compensation="NONE" if row == "plain" else "AUTO", condition=False, **MATERIAL
                )  # local model, no self-shadowing
                obj.location = positions[r][c]
                obj.rotation_euler = (TILT, 0.0, 0.0)
                created[name(k, n, row)] = obj
        width = SPACING[0] * len(COLUMNS) + 0.4
        cam = created["camera"] = common.add_camera(scene, (0.0, -30.0, 0.0), (0.0, 0.0, 0.0), ortho_scale=width)
        if labels:
            top, bottom = positions[0], positions[-1]
            for c, (k, n) in enumerate(COLUMNS):
                x = top[c].x
                common.add_label(scene, f"k={k}  n={n}", (x, -6.0, top[c].z + 2.45), cam, size=0.62)
                common.add_label(scene, f"p={TABLE_1[(k, n)]:g}", (x, -6.0, bottom[c].z - 2.45), cam, size=0.62)
        common.set_background(scene)
    return created


if __name__ == "__main__":
    common.main(build, "illustration_1")
