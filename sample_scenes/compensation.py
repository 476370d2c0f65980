# SPDX-License-Identifier: GPL-3.0-or-later
"""The paper's compensation claim, measured on Illustration 1 through the public operators: every
object is baked with k_a = 0.05, k_d = 0.95 and colour red 1, so its baked red channel R gives back
the diffuse term, sin^p(alpha) = (R - 0.05) / 0.95, at every point. Its mean over the manifold
(weighted by n-D arc length or area, from the n-D coordinates Codim keeps on the objects) is taken
under the figure's light and, re-baking with the function behind ``codim.bake_all``, under random lights
uniform on S^(n-1), where the paper says compensation (equation 5) makes every object as bright as
a surface in 3-space: 1/2. Used by ``demo.py``; import after the extension is enabled.
"""

import math

import bpy
import common  # noqa: E402
import illustration_1  # noqa: E402
import numpy as np


def mean_power(k, n, p):
    """Mean of sin^p(alpha) over lights uniform on S^(n-1) (MODEL.md, equation 5's closed form)."""
    c = n - k
    return math.exp(math.lgamma((c + p) / 2) + math.lgamma(n / 2) - math.lgamma(c / 2) - math.lgamma((n + p) / 2))


def _attribute(data, name, width):
    attribute = data.attributes[name]
    values = np.empty(len(attribute.data) * width, dtype=np.float32)
    attribute.data.foreach_get({1: "value", 4: "color"}[width], values)
    return values.astype(np.float64).reshape(-1, width) if width > 1 else values.astype(np.float64)


def nd_points(obj):
    """The n-D coordinates Codim keeps on ``obj`` (attributes codim_p0 ..), (N, n)."""
    n = obj.codim.ambient_dimension
    return np.stack([_attribute(obj.data, f"codim_p{i}", 1) for i in range(n)], axis=1)


def point_measure(obj):
    """Per-point share (N,) of the n-D arc length (curves: half of each adjacent segment) or area
    (meshes: a third of each adjacent fan triangle), from the stored n-D coordinates."""
    points = nd_points(obj)
    weights = np.zeros(len(points))
    data = obj.data
    if obj.type == "CURVES":
        offsets = np.empty(len(data.curves) + 1, dtype=np.int32)
        data.curve_offset_data.foreach_get("value", offsets)
        same = np.ones(len(points) - 1, dtype=bool)
        same[offsets[1:-1] - 1] = False  # no segment between strands
        seg = np.linalg.norm(np.diff(points, axis=0), axis=1) * same
        np.add.at(weights, np.arange(len(seg)), seg / 2)
        np.add.at(weights, np.arange(1, len(seg) + 1), seg / 2)
    else:
        loops = np.empty(len(data.loops), dtype=np.int32)
        data.loops.foreach_get("vertex_index", loops)
        starts = np.empty(len(data.polygons), dtype=np.int32)
        totals = np.empty(len(data.polygons), dtype=np.int32)
        data.polygons.foreach_get("loop_start", starts)
        data.polygons.foreach_get("loop_total", totals)
        for corner in range(1, int(totals.max()) - 1):  # fan triangles (0, corner, corner + 1), per corner count
            has = totals > corner + 1
            a = points[loops[starts[has]]]
            e1 = points[loops[starts[has] + corner]] - a
            e2 = points[loops[starts[has] + corner + 1]] - a
            gram = np.einsum("ij,ij->i", e1, e1) * np.einsum("ij,ij->i", e2, e2) - np.einsum("ij,ij->i", e1, e2) ** 2
            area = 0.5 * np.sqrt(np.maximum(gram, 0.0))
            for offset in (0, corner, corner + 1):
                np.add.at(weights, loops[starts[has] + offset], area / 3)
    return weights


def mean_diffuse(obj):
    """Weighted mean of the baked diffuse term sin^p(alpha) of an Illustration 1 object."""
    material = illustration_1.MATERIAL
    red = _attribute(obj.data, "codim_shading", 4)[:, 0]
    diffuse = (red - material["k_ambient"] * material["color"][0]) / (material["k_diffuse"] * material["color"][0])
    weights = point_measure(obj)
    return float(np.dot(weights, diffuse) / weights.sum())


def measure_compensation(lights=1024, seed=1994):
    """Build Illustration 1, bake it under the figure's light and under ``lights`` random lights;
    returns rows (k, n, p, figure plain, figure compensated, uniform plain, uniform compensated)."""
    common.fresh_scene()
    created = illustration_1.build()
    bpy.ops.codim.bake_all()
    figure = {key: mean_diffuse(obj) for key, obj in created.items() if key != "camera"}
    rng = np.random.default_rng(seed)
    samples = {key: [] for key in figure}
    bake = common.extension_module("bake")  # the plain function behind codim.bake_all: no report per bake
    scene = bpy.context.scene
    for _ in range(lights):
        direction = rng.standard_normal(4)
        scene.codim.light_direction[:4] = tuple(direction / np.linalg.norm(direction))
        bake.bake_objects(bake.codim_objects(scene), scene)
        for key in samples:
            samples[key].append(mean_diffuse(created[key]))
    uniform = {key: (float(np.mean(v)), float(np.std(v, ddof=1) / math.sqrt(len(v)))) for key, v in samples.items()}
    rows = []
    for k, n in illustration_1.COLUMNS:
        plain, comp = illustration_1.name(k, n, "plain"), illustration_1.name(k, n, "compensated")
        rows.append((k, n, illustration_1.TABLE_1[(k, n)], figure[plain], figure[comp], uniform[plain], uniform[comp]))
    return rows


def compensation_markdown(rows, lights):
    """The measurement as a markdown table with its explanation."""
    lines = [
        "| k | n | p (Table 1) | figure's light, plain | figure's light, compensated "
        f"| {lights} random lights, plain | closed form | {lights} random lights, compensated | closed form |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for k, n, p, fig_plain, fig_comp, (uni_plain, se_plain), (uni_comp, se_comp) in rows:
        lines.append(
            f"| {k} | {n} | {p:g} | {fig_plain:.3f} | {fig_comp:.3f} "
            f"| {uni_plain:.3f} ± {se_plain:.3f} | {mean_power(k, n, 1):.3f} "
            f"| {uni_comp:.3f} ± {se_comp:.3f} | {mean_power(k, n, p):.3f} |"
        )
    spread = [max(r[i] for r in rows) - min(r[i] for r in rows) for i in (3, 4)]
    spread += [max(r[i][0] for r in rows) - min(r[i][0] for r in rows) for i in (5, 6)]
    lines += [
        "",
        "Mean of the baked diffuse term sin^p(alpha) over each object of Illustration 1 (weighted by n-D arc "
        "length or area), read back from the baked colours (k_a = 0.05, k_d = 0.95, red 1). The random lights "
        "are uniform on S^(n-1) (± one standard error over the lights); the closed form is MODEL.md's mean over "
        "uniform light. Plain, the mean grows with codimension (spread "
        f"{spread[2]:.3f} over the four objects); compensated, all four are near 1/2, the value of an ordinary "
        f"surface in 3-space (spread {spread[3]:.3f}). Under the figure's single light the spread goes from "
        f"{spread[0]:.3f} (plain) to {spread[1]:.3f} (compensated).",
    ]
    return "\n".join(lines) + "\n"
