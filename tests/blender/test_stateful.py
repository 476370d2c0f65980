"""Random sequences of what users do, through the real operators: a hypothesis
``RuleBasedStateMachine`` adds every Codim object, fur, Subdivision and Geometry Nodes modifiers,
link-duplicates, joins, scales (0 and 1e-6 included), bakes in and out of Edit Mode, turns the n-D
view, edits settings (k, n and extreme values), toggles Live, bakes, undoes and redoes, saves and
reopens; and it drives live n-D objects: adds live 4D Clifford tori and wound curves,
turns them in random planes (``Object.codim.rotation`` or the View modifier's input), sets the
projection and eye distances that put points behind the eye, Lit In, keyframes the rotation as
scripts do (``keyframe_insert("codim.rotation", index=i)``), steps frames, toggles Live and moves
the n-D light; and Blender's data operations: separates half a mesh, applies or removes
the View, the Shading or a modifier of the user's, deletes a node group Codim built, moves points in
Edit Mode, adds a deformer (Simple Deform, Displace; after the View or first), appends an object
from a saved copy of the file, copies the scene (Full and Linked Copy) and keys a material setting
at two frames and plays. After every step:

- no exception but a reported user error (a Codim operator's ERROR report, never a traceback),
  and none inside Codim's update callbacks and handlers (Blender prints those and goes on: the
  test records them through ``sys.excepthook``, and the failures Codim's handlers catch and print);
- every n-D object (n > 3) is drawn by its View modifier with a View group; a join and a separate
  draw every point where one was drawn before (1e-5 relative), points moved in Edit Mode are drawn
  moved (1e-4), and the View modifier applied or removed keeps ``Object.codim.rotation``;
- every reported bake success leaves every drawn point of the baked objects shaded (the evaluated
  geometry's ``codim_shading``), finite and in [0, 1], and what a bake wrote is what the model
  computes for every object drawn with that data and not shaded live;
- a refused bake changes nothing (``snapshot`` of every object, byte for byte);
- a saved and reopened file draws the colours that were drawn before saving (at its frame);
- every n-D object the View modifier draws has finite positions, ``codim_behind`` exactly where
  Codim's projection puts points at or behind an eye, elsewhere ``view_projection.project_object``'s
  positions within 1e-5 (relative to the n-D point, times what a perspective magnifies there, or
  to the drawn point times what float32's rounding of each perspective depth grows to there,
  ``_depth_rounding``), and a bake of it refuses while any point is behind; a live
  one shows the colours ``bake.compute`` gives within 1/255, folded by its view or not (fibres
  where float32 holds their chords to 1e-3);
- a live object with a deformer shows the colours its bake gives (1/255);
- every ``CODIM_WITHOUT_EVERY``-th (4th) save of a file with n-D objects is also opened in a Blender
  without Codim (the bpy wheel, no extension: one process kept running), which draws every mesh
  and curves object at the same positions (1e-5) and in the same colours (1/255) as Codim.

``./codim test`` runs 25 sequences of up to 25 steps (the same ones every time: derandomized,
about half a minute); the soak run ``CODIM_SOAK=500 ./codim test tests/blender/test_stateful.py -s``
runs that many random sequences of up to 40 steps and prints its figures after each one
(``CODIM_NO_SHRINK=1`` skips shrinking a failure, which can take many minutes).
Undo steps are pushed after every step, as the interface does for operators with the UNDO flag,
and undo and redo move along them with ``ed.undo_history`` (see test_undo.py)."""

import builtins
import collections
import os
import pickle
import re
import subprocess
import sys
import tempfile

import bpy
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

SHADING = "codim_shading"
SOAK = int(os.environ.get("CODIM_SOAK", "0") or 0)
REASONS = collections.Counter()
"""The refusals met, by message with names and numbers left out (printed by the soak run)."""
FIGURES = {
    "sequences": 0,
    "steps": 0,
    "bakes": 0,
    "refusals": 0,
    "reopened": 0,
    "without_codim": 0,
    "nd_checks": 0,
    "folded": 0,
}
WITHOUT_CODIM_EVERY = int(os.environ.get("CODIM_WITHOUT_EVERY", "4") or 4)
"""Every this many saves of a file with n-D objects, the file is also opened without Codim."""
SAVES_WITH_VIEWS = [0]

ADDERS = [
    ("add_torus", {"dimension": 4, "resolution_u": 12, "resolution_v": 10}),
    ("add_torus", {"dimension": 3, "resolution_u": 12, "resolution_v": 10}),
    ("add_torus_curve", {"dimension": 4, "samples": 64}),
    ("add_torus_curve", {"dimension": 3, "samples": 64}),
    ("add_satin_sphere", {"meridians": 8, "fibre_samples": 5, "resolution_u": 16, "resolution_v": 8}),
    ("add_bumpy_torus", {"resolution_u": 24, "resolution_v": 12}),
    (
        "add_parametric",
        {
            "dimension": 5,
            "manifold_dimension": 1,
            "resolution_u": 48,
            "x1": "cos(u)",
            "x2": "sin(u)",
            "x3": "cos(2*u)",
            "x4": "sin(2*u)",
            "x5": "cos(3*u)",
        },
    ),
    ("add_parametric", {"dimension": 4, "manifold_dimension": 2, "resolution_u": 12, "resolution_v": 12}),
]
SCALES = [
    (0.0, 0.0, 0.0),
    (1e-6,) * 3,
    (1e-3,) * 3,
    (1.0, 1.0, 1.0),
    (1e4,) * 3,
    (1.0, 1.0, 1e-3),
    (1.0, 0.0, 1.0),
    (2.0, 0.5, 1.0),
]
SETTINGS = [
    ("manifold_dimension", st.integers(1, 7)),
    ("ambient_dimension", st.integers(2, 8)),
    ("space", st.sampled_from(["AMBIENT", "PROJECTED"])),
    ("k_diffuse", st.sampled_from([0.0, 0.5, 1.0, 1e3])),
    ("k_specular", st.sampled_from([0.0, 0.5, 1e3])),
    ("shininess", st.sampled_from([1.0, 20.0, 1e4])),
    ("compensation", st.sampled_from(["NONE", "AUTO", "CUSTOM"])),
    ("exponent", st.sampled_from([0.0, 1.0, 50.0])),
    ("density", st.sampled_from([0.0, 0.1, 0.999])),
    ("condition", st.booleans()),
    ("eye_distance", st.sampled_from([0.01, 1.0, 4.0, 1e3])),
    ("projection", st.sampled_from(["PERSPECTIVE", "ORTHOGRAPHIC"])),
]
ND_ADDERS = [
    ("add_torus", {"dimension": 4, "resolution_u": 12, "resolution_v": 10}),
    ("add_torus_curve", {"dimension": 4, "samples": 48}),
]
EYES = [0.3, 0.7, 0.72, 0.9, 1.0, 1.1, 2.0, 4.0, 1e3]
"""Eye distances: the Clifford torus and its curve lie on the unit 3-sphere, so below 1 an n-D turn
can put points at or behind the eye (and near 1 near it)."""
LIGHTS = [
    (0.7, 0.6, 0.38, 0.0, 0.0, 0.0, 0.0, 0.0),
    (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0),
    (-0.3, 0.2, 0.1, -0.9, 0.5, 0.0, 0.0, 0.0),
    (0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
    (0.0,) * 8,
]
"""Directions toward the n-D light: the default, along w, mixed, along an axis a 4-D object does not
have, none at all."""
PICK = st.integers(0, 1 << 16)
FIXTURES = {}
"""The ``mods`` and ``snapshot`` fixtures, for the machine (set by :func:`_fixtures`)."""
PENDING = {"append", "scenes", "keys", "deformer"}
"""What was held back until the code it tests was merged, all on now: append from a saved file
("append"), copy a scene, full and linked ("scenes"), keyframe a material setting and play
("keys"), and the invariant that a live object with a deformer shows its bake ("deformer", once
behind ``CODIM_PENDING=1``: a closed curve a modifier moved was lit open at its seam, 25/255)."""
ERRORS = []
"""Exceptions raised inside Codim's update callbacks and handlers (which Blender prints and goes
on from: ``sys.excepthook``) and the failures Codim's handlers catch and print ("Codim: ... failed")."""


def _record_exception(kind, value, trace):
    import traceback

    ERRORS.append("".join(traceback.format_exception(kind, value, trace))[-1500:])


def _recording_print(*args, **kwargs):
    text = " ".join(str(a) for a in args)
    if text.startswith("Codim:") and "failed" in text:
        ERRORS.append(text)
    builtins.print(*args, **kwargs)


def _objects(types=("MESH", "CURVES")):
    return sorted(o.name for o in bpy.context.scene.objects if o.type in types)


LARGEST = 4000
"""Objects with more points than this are not subdivided further (a long sequence stays quick)."""


def _points(name):
    data = bpy.data.objects[name].data
    return len(data.attributes["position"].data) if "position" in data.attributes else 0


def _select(names):
    layer = bpy.context.view_layer
    for obj in layer.objects:
        obj.select_set(False)
    for name in names:
        layer.objects[name].select_set(True)
    layer.objects.active = layer.objects[names[0]] if names else None


def _reason(text):
    """A refusal's message with names and numbers left out."""
    return re.sub(r"'[^']*'", "'…'", re.sub(r"[\d.,]+", "#", text))[:90]


def _run(operator, **kwargs):
    """Run a Codim operator as the interface does: its result, or CANCELLED for a reported error
    (anything else, a traceback above all, fails the test)."""
    try:
        return operator(**kwargs)
    except RuntimeError as error:
        text = str(error)
        assert text.startswith("Error:") and "Traceback" not in text, text
        REASONS[_reason(text.split(":", 1)[1])] += 1
        return {"CANCELLED"}


def _blender(operator, **kwargs):
    """Run one of Blender's own operators; its poll failing or its own error is no finding."""
    try:
        return operator(**kwargs)
    except RuntimeError:
        return {"CANCELLED"}


def _drawn(obj, depsgraph):
    """The evaluated ``codim_shading`` (N, 4) of ``obj`` and its drawn point count, or (None, count)."""
    data = obj.evaluated_get(depsgraph).data
    count = len(data.attributes["position"].data) if "position" in data.attributes else 0
    attribute = data.attributes.get(SHADING)
    if attribute is None or attribute.domain != "POINT" or attribute.data_type != "FLOAT_COLOR":
        return None, count
    values = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", values)
    return values.reshape(-1, 4), count


def _evaluated(obj, depsgraph, name, key, width, dtype=np.float32):
    data = obj.evaluated_get(depsgraph).data
    attribute = data.attributes.get(name) if data is not None else None
    if attribute is None or attribute.domain != "POINT":
        return None
    values = np.empty(len(attribute.data) * width, dtype=dtype)
    attribute.data.foreach_get(key, values)
    return values.reshape(-1, width) if width > 1 else values


def _lit_by_other_lamps(obj, scene):
    """Whether ``obj``'s live shading lights it with lamps other than ``scene``'s: an object in
    several scenes (Linked Copy) is lit live by one scene's lamps in all of them, which the panel
    says (asserted here: never silently); the bake in ``scene`` lights it with this one's."""
    mods = FIXTURES["mods"]
    mod = mods.codim_modifiers.live_modifier(obj)
    if mod is None or mod.node_group is None or obj.codim.space != "PROJECTED":
        return False
    lamps_of = mods.live_group.lit_by(mod)
    if lamps_of == scene or lamps_of is None:  # None: no scene's group, which _rebind points at this scene's
        return False
    group_lamps = {lamp.name for lamp in mods.live_group._group_lamps(mod.node_group)}
    if group_lamps == {lamp.name for lamp in mods.scene_data.lamps(scene)}:
        return False  # the same lamps: what the bake lights it with
    notes = mods.live_problems.problems(obj, scene)
    assert any(f"with the lamps of '{lamps_of.name}'" in note for note in notes), (
        f"'{obj.name}' is lit live by the lamps of '{lamps_of.name}' in '{scene.name}', and the panel does not say so"
    )
    REASONS["live colours not compared: lit by another scene's lamps (the panel says whose)"] += 1
    return True


def _views():
    """Names of the Codim n-D objects their "Codim View" modifier draws."""
    mods = FIXTURES["mods"]
    return [
        n
        for n in _objects()
        if mods.nd_objects.needs_view(bpy.data.objects[n])
        and mods.codim_modifiers.view_modifier(bpy.data.objects[n]) is not None
    ]


def _owners():
    """The n-D objects with a view of their own (not fur seen through its surface's)."""
    nd_objects = FIXTURES["mods"].nd_objects
    return [n for n in _views() if nd_objects.view_owner(bpy.data.objects[n]) == bpy.data.objects[n]]


def _expected_view(obj):
    """Codim's projection of ``obj``'s stored n-D points: (positions (N, 3), behind (N,) bool,
    depth rounding (N,): :func:`_depth_rounding`); ``view_projection.project_object`` where no point is at
    or behind an eye."""
    mods, projection = FIXTURES["mods"], FIXTURES["engine"].projection
    n = obj.codim.ambient_dimension
    points, _ = FIXTURES["mods"].ndstore.read_nd(obj.data, n)
    angles, mode, distance = mods.nd_objects.view_settings(obj)
    rotated = projection.rotate(points, projection.rotation_matrix(n, angles))
    result = projection.project(rotated, None, mode=mode, distance=distance, on_behind="mask")
    depths = _depth_rounding(rotated, mode, distance)
    if not result.behind.any():
        return mods.view_projection.project_object(obj, with_tangents=False)[0], result.behind, depths
    return result.points, result.behind, depths


def _depth_rounding(rotated, mode, distance):
    """Sum over the perspective stages m of |x^(m)| / |d - x_m| per point (0 orthographic): how
    much float32 rounding of each depth d - x_m grows in the drawn point, relative to its size.
    The View computes x_m in float32 from all m coordinates, so x_m is held to about eps |x^(m)|
    (absolute), whatever its size: where the depth d - x_m is far smaller than the point (a part
    joined 1e4 from the origin and seen through a turn: x_m ~ 0 from coordinates ~ 1e4, d = 4),
    s = d / (d - x_m) is only known to eps |x^(m)| / |d - x_m| relative, and the drawn point
    s x_(<m) with it (seen: 9.7e-5 relative at |x| = 1e4, d - x_m = 4; numpy's float32 of the
    same projection is as far off). Blender's Geometry Nodes compute in float32 only."""
    if mode == "ORTHOGRAPHIC":
        return np.zeros(len(rotated))
    x, total = np.asarray(rotated, dtype=np.float64), np.zeros(len(rotated))
    for _ in range(x.shape[1] - 3):
        depth = np.abs(distance - x[:, -1])
        total += np.linalg.norm(x, axis=1) / np.maximum(depth, 1e-300)
        x = x[:, :-1] * (distance / np.where(depth > 0, distance - x[:, -1], 1.0))[:, None]
    return total


def _float32_holds_strands(obj, spaces, level=1e-3):
    """Whether float32 holds every chord of ``obj``'s strands (a curves object) to ``level`` of its
    length in each of ``spaces``, (points (N, m), their sizes (N,) as float32 holds them: eps times
    this) pairs, drawn and n-D: live lights fibres by the chords of the points its View computes in
    float32, the bake by those of Codim's float64 projection, and a chord float32 holds to 1e-3
    turns its tangent by about 2e-3, half an 8-bit level of light. Strands 0.1 long on a part
    joined 1e4 from the origin have chords 0.03 held to about 1e-3 in 4-space and 1 as drawn:
    their live tangents are float32's noise (seen: 57/255 from the bake), not a wrong light."""
    if obj.type != "CURVES":
        return True
    counts = FIXTURES["mods"].objects.curve_counts(obj.data)
    strand = np.repeat(np.arange(len(counts)), counts)
    inner = strand[1:] == strand[:-1]
    eps = float(np.finfo(np.float32).eps)
    for points, sizes in spaces:
        chord = np.linalg.norm(np.diff(np.asarray(points, np.float64), axis=0), axis=1)
        rounding = eps * np.maximum(sizes[1:], sizes[:-1])
        if (rounding > level * chord)[inner & (chord > 0)].any():
            return False
    return True


def _folded(obj, depsgraph):
    """Whether the view of ``obj`` folds it (``codim_folded`` somewhere): counted by the soak."""
    flags = _evaluated(obj, depsgraph, "codim_folded", "value", 1, bool)
    return flags is not None and bool(flags.any())


def _diagnosis(obj, bad):
    """For a failure message: the frames at the points where live and bake differ."""
    try:
        _, tangents = FIXTURES["mods"].view_projection.projected_frames(obj)
        if tangents.shape[1] != 2 or obj.type != "MESH":
            return ""
        normal = np.cross(tangents[:, 0], tangents[:, 1])
        relative = np.linalg.norm(normal, axis=1) / np.prod(np.linalg.norm(tangents, axis=2), axis=1)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        mesh = obj.evaluated_get(depsgraph).data
        vertex = np.empty(len(mesh.vertices) * 3, np.float32)
        mesh.vertex_normals.foreach_get("vector", vertex)
        vertex = vertex.reshape(-1, 3)
        unit = normal / np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
        dot = np.einsum("ij,ij->i", unit, vertex)
        return f" (|t0 x t1|/|t0||t1| {relative[bad].round(4)}, n . vertex normal {dot[bad].round(4)})"
    except Exception as error:  # a diagnosis never hides the failure
        return f" (no diagnosis: {error})"


def _behind_anywhere(names):
    """Whether any of ``names`` draws points at or behind an n-D eye (its ``codim_behind``)."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    views = set(_views())
    for name in names:
        if name in views:
            flags = _evaluated(bpy.data.objects[name], depsgraph, "codim_behind", "value", 1, bool)
            if flags is not None and flags.any():
                return True
    return False


_PLAIN = r"""
import pickle, sys
import bpy
import numpy as np
assert not hasattr(bpy.types.Object, "codim"), "Codim is registered"
def read(data, name, key, width):
    attribute = data.attributes.get(name)
    if attribute is None or attribute.domain != "POINT":
        return None
    values = np.empty(len(attribute.data) * width, dtype=np.float32)
    attribute.data.foreach_get(key, values)
    return values.reshape(-1, width)
for line in sys.stdin:
    blend, out = line.rstrip("\n").split("\t")
    bpy.ops.wm.open_mainfile(filepath=blend)
    scene = bpy.context.scene
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    drawn = {}
    for obj in scene.objects:
        if obj.type in {"MESH", "CURVES"}:
            data = obj.evaluated_get(depsgraph).data
            drawn[obj.name] = (read(data, "position", "vector", 3), read(data, "codim_shading", "color", 4))
    with open(out, "wb") as file:
        pickle.dump((scene.frame_current, drawn), file)
    print("done", flush=True)
"""


class _Plain:
    """One Blender (the bpy wheel) without Codim, kept running: it opens a saved file and returns
    the evaluated positions and colours of every mesh and curves object."""

    process = None

    @classmethod
    def drawn(cls, blend):
        if cls.process is None or cls.process.poll() is not None:
            home = tempfile.mkdtemp(prefix="codim-plain-")
            env = dict(
                os.environ,
                **{f"BLENDER_USER_{k}": os.path.join(home, k.lower()) for k in ("EXTENSIONS", "CONFIG", "SCRIPTS")},
            )
            cls.process = subprocess.Popen(
                [sys.executable, "-c", _PLAIN],
                env=env,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
            )
        out = blend + ".pickle"
        cls.process.stdin.write(f"{blend}\t{out}\n")
        cls.process.stdin.flush()
        for line in cls.process.stdout:
            if line.strip() == "done":
                break
        else:
            raise AssertionError("Blender without Codim stopped while opening the saved file")
        with open(out, "rb") as file:
            return pickle.load(file)

    @classmethod
    def stop(cls):
        if cls.process is not None and cls.process.poll() is None:
            cls.process.stdin.close()
            cls.process.wait(timeout=60)
        cls.process = None


def _pass_through_nodes():
    """A Geometry Nodes group that lifts every point by 0.05 along z (a deform: same points)."""
    tree = bpy.data.node_groups.get("Lift")
    if tree is not None:
        return tree
    tree = bpy.data.node_groups.new("Lift", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    given, result = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    lift = tree.nodes.new("GeometryNodeSetPosition")
    lift.inputs["Offset"].default_value = (0.0, 0.0, 0.05)
    tree.links.new(given.outputs[0], lift.inputs["Geometry"])
    tree.links.new(lift.outputs["Geometry"], result.inputs[0])
    return tree


VIEW_GROUPS = os.path.join(tempfile.mkdtemp(prefix="codim-stateful-groups-"), "groups.blend")
"""The View modifiers' node groups built by earlier sequences (:func:`_keep_view_groups`)."""


def _view_group_names():
    return sorted(t.name for t in bpy.data.node_groups if FIXTURES["mods"].codim_modifiers.is_view_group(t))


def _keep_view_groups():
    """Keep the "Codim View" groups this sequence built, for the next sequences: building one
    takes about half a second, which would be most of a short sequence's time."""
    kept = set(_KEPT)
    names = [n for n in _view_group_names() if n not in kept]
    if names:
        groups = {bpy.data.node_groups[n] for n in names + [n for n in _KEPT if n in bpy.data.node_groups]}
        bpy.data.libraries.write(VIEW_GROUPS, groups, fake_user=False)
        _KEPT[:] = sorted(t.name for t in groups)


_KEPT = []


def _reuse_view_groups():
    """A new sequence starts with the View groups earlier ones built (unused, as a file that had
    them): the Add operators find them by their content hash (``node_builder.build_group``), as
    they do in any file that has them, instead of building them again."""
    if _KEPT and os.path.exists(VIEW_GROUPS):
        with bpy.data.libraries.load(VIEW_GROUPS) as (source, target):
            target.node_groups = [n for n in source.node_groups if n in _KEPT]


def _plain_stack(obj):
    """Whether ``obj`` draws its data through Codim's modifiers only (no modifier, shape key or
    deforming parent of the user's moves what is drawn)."""
    return not FIXTURES["mods"].subject.may_deform(obj)


def _drawn_local(obj):
    bpy.context.view_layer.update()
    return _evaluated(obj, bpy.context.evaluated_depsgraph_get(), "position", "vector", 3).astype(np.float64)


def _world_drawn(obj):
    matrix = np.array(obj.matrix_world, dtype=np.float64)
    return _drawn_local(obj) @ matrix[:3, :3].T + matrix[:3, 3]


def _assert_near(shown, before, what, rounding=None):
    """Every point of ``shown`` is drawn where one of ``before`` was (within 1e-5 relative, times
    1 + ``rounding``, each point's :func:`_depth_rounding` when an n-D view draws it)."""
    from mathutils.kdtree import KDTree

    tree = KDTree(len(before))
    for i, point in enumerate(before):
        tree.insert(point, i)
    tree.balance()
    far = np.array([float(np.linalg.norm(p - tree.find(p)[0])) / max(1.0, float(np.abs(p).max())) for p in shown])
    far = far / (1.0 + (np.zeros(len(far)) if rounding is None else rounding))
    assert not len(far) or far.max() <= 1e-5, f"{what}: a point drawn {far.max():.3g} (relative) from where any was"


def _codim_groups():
    tag = FIXTURES["mods"].node_builder.GROUP_TAG
    users = {m.node_group.name for o in bpy.data.objects for m in o.modifiers if m.type == "NODES" and m.node_group}
    return sorted(t.name for t in bpy.data.node_groups if t.get(tag) and t.name in users)


def _move_points(obj, offset):
    """Move every third point of ``obj`` (in Edit Mode) by ``offset`` in its own space."""
    if obj.type == "MESH":
        import bmesh
        from mathutils import Vector

        mesh = bmesh.from_edit_mesh(obj.data)
        mesh.verts.ensure_lookup_table()
        for index in range(0, len(mesh.verts), 3):
            mesh.verts[index].co += Vector(offset)
        bmesh.update_edit_mesh(obj.data)
    else:
        attribute = obj.data.attributes["position"]
        values = np.empty(len(attribute.data) * 3, np.float32)
        attribute.data.foreach_get("vector", values)
        values = values.reshape(-1, 3)
        values[::3] += np.asarray(offset, np.float32)
        attribute.data.foreach_set("vector", values.ravel())
        obj.data.update_tag()


class UserSession(RuleBasedStateMachine):
    def __init__(self):
        super().__init__()
        self.folder = tempfile.mkdtemp(prefix="codim-stateful-")
        self.position = 0
        self.top = 0

    @initialize()
    def start(self):
        bpy.ops.wm.read_homefile(use_empty=True)
        _reuse_view_groups()
        bpy.context.preferences.edit.undo_steps = 256  # every step of a sequence stays undoable (default 32)
        scene = bpy.context.scene
        sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
        scene.collection.objects.link(sun)
        sun.rotation_euler = (0.7, 0.3, 0.2)
        camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
        scene.collection.objects.link(camera)
        camera.location = (0.0, -12.0, 2.0)
        camera.rotation_euler = (1.45, 0.0, 0.0)
        scene.camera = camera
        FIGURES["sequences"] += 1
        ERRORS.clear()  # what the last sequence's teardown printed belongs to no step of this one
        self._push("start", first=True)

    def _push(self, name, first=False):
        bpy.context.view_layer.update()
        assert bpy.ops.ed.undo_push(message=name) == {"FINISHED"}
        self.position = 0 if first else self.position + 1
        self.top = self.position
        FIGURES["steps"] += 0 if first else 1

    # -------------------------------------------------------------------------------- adding

    @rule(which=st.sampled_from(range(len(ADDERS))), live=st.booleans())
    def add_codim_object(self, which, live):
        name, kwargs = ADDERS[which]
        bpy.context.scene.codim.live_new_objects = live
        result = _run(getattr(bpy.ops.codim, name), **kwargs)
        assert result == {"FINISHED"}, name
        self._push(name)

    @rule(kind=st.sampled_from(["sphere", "cube", "wire", "dots"]))
    def add_plain_object(self, kind):
        if kind == "sphere":
            bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=6, location=(2.0, 0.0, 0.0))
        elif kind == "cube":
            bpy.ops.mesh.primitive_cube_add(size=0.6, location=(-2.0, 0.0, 0.0))
        else:
            mesh = bpy.data.meshes.new(kind)
            vertices = [(np.cos(t), np.sin(t), 0.3 * t) for t in np.linspace(0.0, 6.0, 12)]
            edges = [(i, i + 1) for i in range(11)] if kind == "wire" else []
            mesh.from_pydata(vertices, edges, [])
            mesh.update()
            obj = bpy.data.objects.new(kind.title(), mesh)
            bpy.context.scene.collection.objects.link(obj)
        self._push("add " + kind)

    @precondition(lambda self: _objects(("MESH",)))
    @rule(pick=PICK)
    def add_fur(self, pick):
        meshes = _objects(("MESH",))
        _select([meshes[pick % len(meshes)]])
        _run(bpy.ops.codim.add_fur, count=40, length=0.1)
        self._push("fur")

    @precondition(lambda self: _objects())
    @rule(pick=PICK, kind=st.sampled_from(["SUBSURF", "NODES"]))
    def add_modifier(self, pick, kind):
        names = _objects()
        obj = bpy.data.objects[names[pick % len(names)]]
        if kind == "SUBSURF" and (
            obj.type != "MESH" or _points(obj.name) >= LARGEST or any(m.type == "SUBSURF" for m in obj.modifiers)
        ):
            kind = "NODES"
        modifier = obj.modifiers.new("Subdivision" if kind == "SUBSURF" else "Lift", kind)
        if kind == "SUBSURF":
            modifier.levels = 1
        else:
            modifier.node_group = _pass_through_nodes()
        self._push("modifier")

    @precondition(lambda self: _objects())
    @rule(pick=PICK, turn=st.floats(-3.0, 3.0))
    def link_duplicate(self, pick, turn):
        names = _objects()
        _select([names[pick % len(names)]])
        _blender(bpy.ops.object.duplicate_move_linked)
        obj = bpy.context.active_object
        if obj is not None:
            obj.location.x += 2.5
            obj.rotation_euler.z = turn
        self._push("duplicate")

    @precondition(lambda self: len(_objects(("MESH",))) >= 2)
    @rule(pick=PICK, other=PICK)
    def join(self, pick, other):
        meshes = _objects(("MESH",))
        first, second = meshes[pick % len(meshes)], meshes[other % len(meshes)]
        if first == second or _points(first) + _points(second) > 4 * LARGEST:
            return
        objects = [bpy.data.objects[first], bpy.data.objects[second]]
        check = all(_plain_stack(o) and o.data.users == 1 for o in objects) and not _behind_anywhere([first, second])
        # into an object scaled to 0 Blender itself cannot keep the places (its space holds none)
        check = check and abs(np.linalg.det(np.array(objects[0].matrix_world)[:3, :3])) > 1e-12
        before = np.concatenate([_world_drawn(o) for o in objects]) if check else None
        _select([first, second])
        result = _blender(bpy.ops.object.join)
        if before is not None and result == {"FINISHED"} and len(before):
            joined = bpy.data.objects[first]
            if _plain_stack(joined) and not _behind_anywhere([first]):
                # float32's rounding of a perspective depth grows in the drawn point (a part joined
                # far from an eye: 3.6e-4 at 1.2e7 from the origin, eye distance 1e3; seed 71717)
                rounding = _expected_view(joined)[2] if FIXTURES["mods"].nd_objects.needs_view(joined) else None
                _assert_near(_world_drawn(joined), before, f"joining '{second}' into '{first}'", rounding)
        self._push("join")

    # -------------------------------------------------------------------------------- changing

    @precondition(lambda self: _objects())
    @rule(pick=PICK, scale=st.sampled_from(SCALES))
    def scale(self, pick, scale):
        names = _objects()
        bpy.data.objects[names[pick % len(names)]].scale = scale
        self._push("scale")

    @precondition(lambda self: _objects(("MESH",)))
    @rule(pick=PICK, subdivide=st.booleans(), bake=st.booleans())
    def edit_mode(self, pick, subdivide, bake):
        meshes = _objects(("MESH",))
        name = meshes[pick % len(meshes)]
        _select([name])
        if _blender(bpy.ops.object.mode_set, mode="EDIT") != {"FINISHED"}:
            return
        if subdivide and _points(name) < LARGEST:
            bpy.ops.mesh.select_all(action="SELECT")
            _blender(bpy.ops.mesh.subdivide)
        if bake:
            self._bake([name], in_edit_mode=True)
        assert bpy.context.mode == "EDIT_MESH"  # a bake in Edit Mode returns to it
        bpy.ops.object.mode_set(mode="OBJECT")
        self._push("edit")

    @precondition(lambda self: any(bpy.data.objects[n].codim.ambient_dimension > 3 for n in _objects()))
    @rule(pick=PICK, plane=st.integers(0, 27), angle=st.floats(-7.0, 7.0))
    def turn(self, pick, plane, angle):
        names = [n for n in _objects() if bpy.data.objects[n].codim.ambient_dimension > 3]
        bpy.data.objects[names[pick % len(names)]].codim.rotation[plane] = angle
        self._push("turn")

    @precondition(lambda self: _objects())
    @rule(pick=PICK, data=st.data())
    def edit_setting(self, pick, data):
        names = _objects()
        settings_ = bpy.data.objects[names[pick % len(names)]].codim
        name, values = data.draw(st.sampled_from(SETTINGS))
        setattr(settings_, name, data.draw(values))
        self._push("setting")

    @precondition(lambda self: _objects())
    @rule(pick=PICK)
    def toggle_live(self, pick):
        names = _objects()
        settings_ = bpy.data.objects[names[pick % len(names)]].codim
        settings_.live = not settings_.live
        self._push("live")

    # -------------------------------------------------------------------------------- live n-D objects

    @rule(
        which=st.sampled_from(range(len(ND_ADDERS))),
        space=st.sampled_from(["AMBIENT", "PROJECTED"]),
        specular=st.sampled_from([0.0, 0.5]),
        compensation=st.sampled_from(["NONE", "AUTO", "CUSTOM"]),
    )
    def add_live_nd_object(self, which, space, specular, compensation):
        name, kwargs = ND_ADDERS[which]
        bpy.context.scene.codim.live_new_objects = True
        assert _run(getattr(bpy.ops.codim, name), **kwargs) == {"FINISHED"}, name
        settings = bpy.context.active_object.codim
        settings.space, settings.k_specular, settings.compensation = space, specular, compensation
        self._push("add live n-D")

    @precondition(lambda self: _owners())
    @rule(pick=PICK, plane=st.integers(0, 27), angle=st.floats(-7.0, 7.0), on_modifier=st.booleans())
    def turn_nd(self, pick, plane, angle, on_modifier):
        names = _owners()
        obj = bpy.data.objects[names[pick % len(names)]]
        planes = FIXTURES["engine"].projection.plane_names(obj.codim.ambient_dimension)
        if on_modifier:  # as the modifier's panel or a script setting the input does
            view_nodes = FIXTURES["mods"].view_nodes
            view_nodes.write(FIXTURES["mods"].codim_modifiers.view_modifier(obj), planes[plane % len(planes)], angle)
            obj.update_tag()
        else:
            obj.codim.rotation[plane % len(planes)] = angle
        self._push("turn n-D")

    @precondition(lambda self: _owners())
    @rule(pick=PICK, orthographic=st.booleans(), eye=st.sampled_from(EYES))
    def set_view(self, pick, orthographic, eye):
        names = _owners()
        settings = bpy.data.objects[names[pick % len(names)]].codim
        settings.projection = "ORTHOGRAPHIC" if orthographic else "PERSPECTIVE"
        settings.eye_distance = eye
        self._push("view")

    @precondition(lambda self: _views())
    @rule(pick=PICK, space=st.sampled_from(["AMBIENT", "PROJECTED"]))
    def set_space(self, pick, space):
        names = _views()
        bpy.data.objects[names[pick % len(names)]].codim.space = space
        self._push("space")

    @precondition(lambda self: _owners())
    @rule(pick=PICK, plane=st.integers(0, 27), angle=st.floats(-7.0, 7.0), frame=st.integers(1, 24))
    def keyframe_turn(self, pick, plane, angle, frame):
        names = _owners()
        obj = bpy.data.objects[names[pick % len(names)]]
        index = plane % len(FIXTURES["engine"].projection.plane_names(obj.codim.ambient_dimension))
        obj.codim.rotation[index] = angle
        obj.keyframe_insert("codim.rotation", index=index, frame=frame)  # as sample_scenes/animated_torus.py
        self._push("keyframe")

    @rule(frame=st.integers(1, 30))
    def step_frame(self, frame):
        bpy.context.scene.frame_set(frame)
        self._push("frame")

    @precondition(lambda self: _views())
    @rule(pick=PICK)
    def toggle_live_nd(self, pick):
        names = _views()
        settings = bpy.data.objects[names[pick % len(names)]].codim
        settings.live = not settings.live
        self._push("live n-D")

    @rule(direction=st.sampled_from(LIGHTS), strength=st.sampled_from([0.0, 1.0, 2.5]))
    def set_nd_light(self, direction, strength):
        settings = bpy.context.scene.codim
        settings.light_direction = direction
        settings.light_intensity = strength
        self._push("n-D light")

    # -------------------------------------------------------------------------------- data operations

    @precondition(lambda self: _objects(("MESH",)))
    @rule(pick=PICK)
    def separate(self, pick):
        """Separate half of a mesh's vertices (Edit Mode, P > Selection): every point is drawn where one was."""
        meshes = _objects(("MESH",))
        obj = bpy.data.objects[meshes[pick % len(meshes)]]
        if not len(obj.data.vertices) or obj.data.users > 1:
            return
        check = _plain_stack(obj) and not _behind_anywhere([obj.name])
        before = _world_drawn(obj) if check else None
        _select([obj.name])
        if _blender(bpy.ops.object.mode_set, mode="EDIT") != {"FINISHED"}:
            return
        bpy.ops.mesh.select_all(action="DESELECT")  # edges and faces too, or all of it is separated
        bpy.ops.object.mode_set(mode="OBJECT")
        half = np.zeros(len(obj.data.vertices), dtype=bool)
        half[: len(half) // 2] = True
        obj.data.vertices.foreach_set("select", half)
        bpy.ops.object.mode_set(mode="EDIT")
        result = _blender(bpy.ops.mesh.separate, type="SELECTED")
        bpy.ops.object.mode_set(mode="OBJECT")
        bpy.context.view_layer.update()
        if before is not None and result == {"FINISHED"}:
            parts = [o for o in bpy.context.selected_objects if o.type == "MESH"]
            shown = np.concatenate([_world_drawn(o) for o in parts])
            _assert_near(shown, before, f"separating '{obj.name}'")
        self._push("separate")

    @precondition(lambda self: _objects())
    @rule(pick=PICK, which=st.sampled_from(["view", "shading", "user"]), apply=st.booleans())
    def apply_or_remove_modifier(self, pick, which, apply):
        """Apply or remove the View, the Shading or a modifier of the user's."""
        names = _objects()
        obj = bpy.data.objects[names[pick % len(names)]]
        mods = FIXTURES["mods"]
        chosen = {
            "view": mods.codim_modifiers.view_modifier(obj),
            "shading": mods.codim_modifiers.live_modifier(obj),
            "user": next(iter(mods.subject.deforming_modifiers(obj)), None),
        }[which]
        if chosen is None:
            return
        # Blender evaluates the animation again when the stack changes: a turn not keyframed
        # yields to its keys then (as on a frame change, and as save_and_reopen records)
        bpy.context.scene.frame_set(bpy.context.scene.frame_current)
        rotation = list(obj.codim.rotation)
        name = chosen.name
        if apply:
            _select([obj.name])
            _blender(bpy.ops.object.modifier_apply, modifier=name)
        else:
            obj.modifiers.remove(chosen)
        bpy.context.view_layer.update()
        if which == "view" and mods.nd_objects.needs_view(obj):
            assert mods.codim_modifiers.view_modifier(obj) is not None, f"'{obj.name}' lost its View modifier"
            assert list(obj.codim.rotation) == rotation, f"'{obj.name}''s n-D rotation changed"
        self._push("apply" if apply else "remove")

    @precondition(lambda self: _codim_groups())
    @rule(pick=PICK)
    def delete_group(self, pick):
        """Delete one of the node groups Codim built (a View group, a scene's shading group ...)."""
        groups = _codim_groups()
        bpy.data.node_groups.remove(bpy.data.node_groups[groups[pick % len(groups)]])
        bpy.context.view_layer.update()
        self._push("delete group")

    @precondition(lambda self: _objects())
    @rule(pick=PICK, offset=st.sampled_from([(0.1, 0.0, 0.0), (0.0, -0.3, 0.2), (1e-3, 1e-3, 0.0)]))
    def move_in_edit_mode(self, pick, offset):
        """Move every third point in Edit Mode: an n-D object draws them moved, the others where they were."""
        names = _objects()
        obj = bpy.data.objects[names[pick % len(names)]]
        mods = FIXTURES["mods"]
        check = (
            mods.nd_objects.needs_view(obj)
            and mods.codim_modifiers.view_modifier(obj) is not None
            and mods.nd_objects.view_owner(obj) == obj
            and _plain_stack(obj)
            and not _behind_anywhere([obj.name])
        )
        before = _drawn_local(obj) if check else None
        _select([obj.name])
        if _blender(bpy.ops.object.mode_set, mode="EDIT") != {"FINISHED"}:
            return
        bpy.context.view_layer.update()  # as the interface does after switching modes
        _move_points(obj, offset)
        bpy.ops.object.mode_set(mode="OBJECT")
        bpy.context.view_layer.update()
        if before is not None and len(before) and not _behind_anywhere([obj.name]):
            after = _drawn_local(obj)
            moved = np.zeros(len(before), dtype=bool)
            moved[::3] = True
            expected = before + np.where(moved[:, None], np.asarray(offset), 0.0)
            scale = np.maximum(np.abs(expected), 1.0)
            worst = float((np.abs(after - expected) / scale).max())
            assert worst <= 1e-4, (
                f"'{obj.name}': points moved in Edit Mode drawn {worst:.3g} from where they were moved"
            )
        self._push("edit move")

    @precondition(lambda self: _objects())
    @rule(pick=PICK, kind=st.sampled_from(["SIMPLE_DEFORM", "DISPLACE"]), first=st.booleans())
    def add_deformer(self, pick, kind, first):
        """A deformer after the View modifier (or first in the stack)."""
        names = _objects()
        obj = bpy.data.objects[names[pick % len(names)]]
        modifier = obj.modifiers.new("Deform", kind)
        if modifier is None:  # hair curves take Geometry Nodes modifiers only
            return
        if kind == "SIMPLE_DEFORM":
            modifier.deform_method, modifier.angle = "BEND", 0.6
        else:
            modifier.strength = 0.05
        if first:
            obj.modifiers.move(len(obj.modifiers) - 1, 0)
        self._push("deformer")

    @precondition(lambda self: "append" in PENDING and _objects())
    @rule(pick=PICK)
    def append_from_saved_file(self, pick):
        """File > Append of an object from a saved copy of this file, into this scene."""
        names = _objects()
        name = names[pick % len(names)]
        # a file once appended from is in use: a new one each time
        path = tempfile.mktemp(suffix=".blend", prefix="append-", dir=self.folder)
        bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
        _blender(bpy.ops.wm.append, filepath=f"{path}/Object/{name}", directory=f"{path}/Object/", filename=name)
        self._push("append")

    @precondition(lambda self: "scenes" in PENDING and len(bpy.data.scenes) < 4)
    @rule(kind=st.sampled_from(["FULL_COPY", "LINK_COPY"]))
    def copy_scene(self, kind):
        """Scene > New > Full Copy or Linked Copy (the copy becomes the window's scene)."""
        _blender(bpy.ops.scene.new, type=kind)
        self._push("copy scene")

    @precondition(lambda self: "keys" in PENDING and _objects())
    @rule(
        pick=PICK,
        setting=st.sampled_from(["color", "k_specular", "k_diffuse", "exponent", "shininess"]),
        frames=st.tuples(st.integers(1, 12), st.integers(13, 24)),
        play=st.integers(1, 30),
    )
    def keyframe_material_and_play(self, pick, setting, frames, play):
        """Key a material setting at two frames (as the I key over the panel's field) and play."""
        names = _objects()
        settings = bpy.data.objects[names[pick % len(names)]].codim
        values = {"color": [(0.9, 0.2, 0.1), (0.1, 0.5, 0.9)], "exponent": [1.0, 3.0], "shininess": [2.0, 60.0]}
        values = values.get(setting, [0.2, 0.9])
        for frame, value in zip(frames, values):
            setattr(settings, setting, value)
            settings.id_data.keyframe_insert(f"codim.{setting}", frame=frame)
        bpy.context.scene.frame_set(play)
        self._push("keyframe material")

    # -------------------------------------------------------------------------------- baking

    def _snapshot(self):
        return {name: FIXTURES["snapshot"](bpy.data.objects[name]) for name in _objects()}

    def _bake(self, names, in_edit_mode=False, everything=False):
        before = None if in_edit_mode else self._snapshot()
        bake = FIXTURES["mods"].bake
        chosen = [o.name for o in bake.codim_objects(bpy.context.scene)] if everything else names
        behind = not in_edit_mode and _behind_anywhere(chosen)
        if not everything:
            _select(names)
        result = _run(bpy.ops.codim.bake_all if everything else bpy.ops.codim.bake)
        if result == {"FINISHED"}:
            assert not behind, f"a bake of {chosen} went ahead with points drawn at or behind an n-D eye"
            FIGURES["bakes"] += 1
            if in_edit_mode:
                bpy.ops.object.mode_set(mode="OBJECT")
            targets = (
                bake.codim_objects(bpy.context.scene)
                if everything
                else ([bpy.data.objects[n] for n in names if bake.bakeable(bpy.data.objects[n])])
            )
            self._check_baked(bake, targets)
            if in_edit_mode:
                bpy.ops.object.mode_set(mode="EDIT")
        else:
            FIGURES["refusals"] += 1
            if before is not None:
                after = self._snapshot()
                changed = sorted(
                    (
                        name,
                        key,
                        [
                            a[0]
                            for a in after.get(name, {}).get(key, [])
                            if key == "attributes" and a not in state.get(key, [])
                        ],
                    )
                    for name, state in before.items()
                    for key in state
                    if after.get(name, {}).get(key) != state[key]
                )
                assert after == before, f"a refused bake changed {changed}"

    def _check_baked(self, bake, targets):
        scene = bpy.context.scene
        bpy.context.view_layer.update()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        for obj in targets:
            rgba, count = _drawn(obj, depsgraph)
            assert rgba is not None and len(rgba) == count, f"'{obj.name}' reported baked but not shaded"
            assert np.isfinite(rgba).all() and rgba.min() >= 0.0 and rgba.max() <= 1.0, obj.name
            if FIXTURES["mods"].codim_modifiers.is_live(obj):
                continue
            users = [o for o in scene.objects if o.data == obj.data and not FIXTURES["mods"].codim_modifiers.is_live(o)]
            for user in users:  # what is drawn is what the model gives, for every object drawing this data
                expected, _ = bake.compute(user, scene)
                stored, _ = _drawn(user, depsgraph)
                np.testing.assert_allclose(
                    stored, expected, atol=1.0 / 255, err_msg=f"'{user.name}' shows colours that are not its own"
                )

    @precondition(lambda self: _objects())
    @rule(picks=st.lists(PICK, min_size=1, max_size=3))
    def bake(self, picks):
        names = _objects()
        self._bake(sorted({names[p % len(names)] for p in picks}))
        self._push("bake")

    @precondition(lambda self: _objects())
    @rule()
    def bake_all(self):
        self._bake([], everything=True)
        self._push("bake all")

    # -------------------------------------------------------------------------------- history, files

    @precondition(lambda self: self.position > 0)
    @rule()
    def undo(self):
        self.position -= 1
        assert bpy.ops.ed.undo_history(item=self.position) == {"FINISHED"}

    @precondition(lambda self: self.position < self.top)
    @rule()
    def redo(self):
        self.position += 1
        assert bpy.ops.ed.undo_history(item=self.position) == {"FINISHED"}

    @precondition(lambda self: _objects())  # an empty scene's file would tell nothing, at a fifth of a second each
    @rule()
    def save_and_reopen(self):
        scene = bpy.context.scene
        scene.frame_set(scene.frame_current)  # what the file will show: a turn not keyframed yields to its keys
        bpy.context.view_layer.update()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        shown = {name: _drawn(bpy.data.objects[name], depsgraph) for name in _objects()}
        path = os.path.join(self.folder, "session.blend")
        bpy.ops.wm.save_as_mainfile(filepath=path)
        bpy.ops.wm.open_mainfile(filepath=path)
        FIGURES["reopened"] += 1
        bpy.context.view_layer.update()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        assert _objects() == sorted(shown)
        for name, (rgba, count) in shown.items():
            again, count_again = _drawn(bpy.data.objects[name], depsgraph)
            assert count_again == count, name
            if rgba is None:
                assert again is None, name
            else:
                # live objects are evaluated again: float rounding (seen: 1.4e-5), far below an 8-bit level
                np.testing.assert_allclose(again, rgba, atol=1e-4, err_msg=f"'{name}' after reopening")
        views = _views()
        if views:
            SAVES_WITH_VIEWS[0] += 1
            if SAVES_WITH_VIEWS[0] % WITHOUT_CODIM_EVERY == 1:
                self._check_without_codim(path, views)
        self._push("reopened", first=True)

    def _check_without_codim(self, path, views):
        """The saved file opened in a Blender without Codim draws every n-D object (and every other
        mesh and curves object) where and in the colours Codim draws it after opening it."""
        scene = bpy.context.scene
        depsgraph = bpy.context.evaluated_depsgraph_get()
        frame, drawn = _Plain.drawn(path)
        FIGURES["without_codim"] += 1
        assert frame == scene.frame_current
        assert sorted(drawn) == _objects()
        for name, (positions, rgba) in drawn.items():
            obj = bpy.data.objects[name]
            here = _evaluated(obj, depsgraph, "position", "vector", 3)
            colours = _evaluated(obj, depsgraph, SHADING, "color", 4)
            assert (positions is None) == (here is None) and (rgba is None) == (colours is None), name
            if here is not None:
                assert positions.shape == here.shape, name
                scale = np.maximum(np.abs(here), 1.0)
                assert (np.abs(positions - here) <= 1e-5 * scale).all(), f"'{name}' is drawn elsewhere without Codim"
            if colours is not None and len(colours):
                assert colours.shape == rgba.shape, name
                assert np.abs(rgba - colours).max() <= 1.0 / 255, (
                    f"'{name}' is drawn in other colours without Codim{' (n-D)' if name in views else ''}"
                )

    def teardown(self):
        _keep_view_groups()
        if SOAK:  # a running total, so a soak stopped by a time limit still has its figures
            print(_figures_line(), flush=True)
            if FIGURES["sequences"] % 50 == 0:
                _print_reasons()

    # -------------------------------------------------------------------------------- always

    @invariant()
    def no_exception_inside_codims_callbacks_and_handlers(self):
        """Blender prints an exception raised in an update callback or a handler and goes on: here
        it fails the sequence (as does a failure one of Codim's handlers catches and prints)."""
        errors, ERRORS[:] = list(ERRORS), []
        assert not errors, "raised inside Codim's callbacks or handlers:\n" + "\n".join(errors[:3])

    @invariant()
    def every_nd_object_has_its_view(self):
        """An n-D object (n > 3) is drawn by its View modifier, with a View group, in Object Mode."""
        if bpy.context.mode != "OBJECT":
            return
        mods = FIXTURES["mods"]
        for name in _objects():
            obj = bpy.data.objects[name]
            if mods.nd_objects.needs_view(obj):
                mod = mods.codim_modifiers.view_modifier(obj)
                assert mod is not None and mods.codim_modifiers.is_view_group(mod.node_group), (
                    f"'{name}' is not drawn by a View modifier with its group"
                )

    @invariant()
    def nd_objects_draw_what_codim_projects_and_lights(self):
        """Every n-D object the View modifier draws: finite positions, ``codim_behind`` where Codim's
        projection puts points at or behind an eye, elsewhere Codim's projection (within 1e-5,
        relative) while no modifier of the user's moves them; and a live one shows what the bake
        computes (within an 8-bit level) while it can light it (no point behind an eye, nothing
        drawn that the n-D data does not say)."""
        if bpy.context.mode != "OBJECT":
            return
        mods = FIXTURES["mods"]
        scene = bpy.context.scene
        depsgraph = bpy.context.evaluated_depsgraph_get()
        for name in _views():
            obj = bpy.data.objects[name]
            positions = _evaluated(obj, depsgraph, "position", "vector", 3)
            assert positions is not None and np.isfinite(positions).all(), f"'{name}' draws points not finite"
            if mods.subject.deforming_modifiers(obj) or mods.ndstore.edited(obj.data):
                continue
            FIGURES["nd_checks"] += 1
            expected, behind, depths = _expected_view(obj)
            flags = _evaluated(obj, depsgraph, "codim_behind", "value", 1, bool)
            flags = np.zeros(len(positions), bool) if flags is None else flags
            assert len(positions) == len(expected), name
            assert (flags == behind).all(), (
                f"'{name}': {int(np.count_nonzero(flags != behind))} points flagged behind an eye unlike Codim's"
            )
            error = np.abs(positions - expected)[~behind]
            # relative to the n-D point: float32 turns all n coordinates, also those projected away;
            # and as much more as a perspective magnifies there; and relative to the drawn point
            # times how much float32's rounding of each depth d - x_m grows in it (_depth_rounding:
            # near an eye, seen 1.2e-5 at a point drawn 300 times larger; and far from the origin,
            # 9.7e-5 at a part joined 1e4 away). 1e-5 is about 80 float32 epsilons of either.
            points, _ = mods.ndstore.read_nd(obj.data, obj.codim.ambient_dimension)
            drawn_size, nd_size = np.linalg.norm(expected, axis=1), np.linalg.norm(points, axis=1)
            magnified = np.maximum(drawn_size / np.maximum(nd_size, 1e-30), 1.0)
            size = np.maximum(drawn_size, nd_size)
            held = np.maximum(np.maximum(size, 1.0) * magnified, drawn_size * depths)
            scale = held[:, None][~behind]
            assert (error <= 1e-5 * scale).all(), (
                f"'{name}' drawn {float((error / scale).max()):.2g} (relative to its n-D point) from "
                f"Codim's projection; n-D points up to {float(size.max()):.3g} long"
            )
            if behind.any() or not mods.codim_modifiers.is_live(obj):
                continue
            if not _float32_holds_strands(obj, [(expected, held), (points, nd_size)]):
                REASONS["live colours not compared: float32 cannot hold its strands' chords"] += 1
                continue
            rgba, count = _drawn(obj, depsgraph)
            assert rgba is not None and len(rgba) == count, f"'{name}' is live but not shaded"
            if _lit_by_other_lamps(obj, scene):
                continue
            try:
                baked, _ = mods.bake.compute(obj, scene, depsgraph=depsgraph)
            except mods.bake.BakeError as error:  # a user error the bake reports (e.g. no n-D light)
                REASONS["live, and the bake refuses: " + _reason(str(error))] += 1
                continue
            worst = np.abs(rgba - baked).max(axis=1)
            FIGURES["folded"] += int(_folded(obj, depsgraph))
            assert worst.max() <= 1.0 / 255, (
                f"'{name}' live ({obj.codim.space}) is {worst.max() * 255:.1f}/255 from its bake at "
                f"{int(np.count_nonzero(worst > 1.0 / 255))} of {len(worst)} points{_diagnosis(obj, worst > 1.0 / 255)}"
            )

    @invariant()
    def live_deformed_objects_show_their_bake(self):
        """A live object with a deformer (a modifier of the user's that keeps its points) shows what
        the bake computes, within an 8-bit level."""
        if "deformer" not in PENDING or bpy.context.mode != "OBJECT":
            return
        mods = FIXTURES["mods"]
        scene = bpy.context.scene
        depsgraph = bpy.context.evaluated_depsgraph_get()
        for name in _objects():
            obj = bpy.data.objects[name]
            if not mods.codim_modifiers.is_live(obj) or not mods.subject.deforming_modifiers(obj):
                continue
            if _behind_anywhere([name]) or _lit_by_other_lamps(obj, scene):
                continue
            drawn = _evaluated(obj, depsgraph, "position", "vector", 3)
            if drawn is not None and not _float32_holds_strands(obj, [(drawn, np.linalg.norm(drawn, axis=1))]):
                # fur scaled 1e-6 following its surface lies 1e5 from its origin in its own space,
                # where float32 holds its 0.05 chords to 16% (seed 46464: 195/255 from the bake)
                REASONS["live deformed colours not compared: float32 cannot hold its strands' chords"] += 1
                continue
            rgba, count = _drawn(obj, depsgraph)
            try:
                baked, _ = mods.bake.compute(obj, scene, depsgraph=depsgraph)
            except mods.bake.BakeError:
                continue
            if rgba is not None and rgba.shape == baked.shape:
                worst = float(np.abs(rgba - baked).max())
                assert worst <= 1.0 / 255, f"'{name}' live with a deformer is {worst * 255:.1f}/255 from its bake"

    @invariant()
    def drawn_colours_are_finite_and_in_range(self):
        if bpy.context.mode != "OBJECT":
            return
        depsgraph = bpy.context.evaluated_depsgraph_get()
        for name in _objects():
            rgba, _ = _drawn(bpy.data.objects[name], depsgraph)
            if rgba is not None and len(rgba):
                assert np.isfinite(rgba).all() and rgba.min() >= 0.0 and rgba.max() <= 1.0, name


UserSession.TestCase.settings = settings(
    max_examples=SOAK or 25,
    stateful_step_count=40 if SOAK else 25,
    deadline=None,
    derandomize=not SOAK,
    suppress_health_check=list(HealthCheck),
    print_blob=True,
    phases=[p for p in Phase if p != Phase.shrink or not os.environ.get("CODIM_NO_SHRINK")],
)
TestUserSession = UserSession.TestCase


@pytest.fixture(autouse=True)
def _fixtures(mods, snapshot, engine, codim):
    FIXTURES.update(mods=mods, snapshot=snapshot, engine=engine)
    hook, modules = sys.excepthook, [m for n, m in sys.modules.items() if n.startswith(codim.__name__ + ".")]
    sys.excepthook = _record_exception
    for module in modules:
        module.print = _recording_print
    ERRORS.clear()
    yield
    sys.excepthook = hook
    for module in modules:
        module.__dict__.pop("print", None)


def _figures_line():
    return (
        f"codim soak: {FIGURES['sequences']} sequences, {FIGURES['steps']} steps, {FIGURES['bakes']} "
        f"bakes succeeded, {FIGURES['refusals']} refused, {FIGURES['reopened']} saves and reopens, "
        f"{FIGURES['without_codim']} opened without Codim, {FIGURES['nd_checks']} n-D views checked, "
        f"{FIGURES['folded']} live views compared while their view folded them"
    )


@pytest.fixture(autouse=True, scope="module")
def _figures():
    yield
    _Plain.stop()
    if SOAK:
        print("\n" + _figures_line())
        _print_reasons()


def _print_reasons():
    for reason, count in REASONS.most_common(12):
        print(f"  {count:5d} x {reason}", flush=True)


def test_fur_on_a_part_joined_far_away_is_held_to_what_float32_can_hold(mods, engine, monkeypatch):
    """The soak's n-D fur on a sphere scaled 1e4 joined into a turned 4D torus, drawn 9.7e-5
    (relative) from Codim's float64 projection: float32's, not a wrong view. The joined points
    are placed in 4-space where they were drawn, so through the yw turn their depth w' is about 0,
    from y and w about 1e4: float32 holds w' to about 1e-3, d - w' = 4 to 2.5e-4 relative, and the
    drawn point, 1e4 long, moves with it by about 1. numpy's float32 of the same projection is
    as far from float64, beyond the 1e-5 that holds everywhere else; the invariant allows what
    each depth's rounding grows to (:func:`_depth_rounding`), and still finds a wrong view."""
    FIXTURES.update(mods=mods, engine=engine)
    bpy.context.scene.collection.objects.link(bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN")))
    bpy.ops.codim.add_torus(dimension=4, resolution_u=12, resolution_v=10)
    torus = bpy.context.active_object
    torus.codim.rotation[1] = 0.9  # yw
    bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=6, location=(2.0, 0.0, 0.0))
    bpy.context.active_object.scale = (1e4,) * 3
    _select([torus.name, bpy.context.active_object.name])
    assert bpy.ops.object.join() == {"FINISHED"}
    _select([torus.name])
    assert bpy.ops.codim.add_fur(count=40, length=0.1) == {"FINISHED"}
    fur = bpy.context.active_object
    bpy.context.view_layer.update()
    assert fur.name in _views() and not mods.subject.deforming_modifiers(fur)
    projection = engine.projection
    points, _ = mods.ndstore.read_nd(fur.data, 4)
    angles, mode, distance = mods.nd_objects.view_settings(fur)
    exact, _, depths = _expected_view(fur)
    rotated = points.astype(np.float32) @ projection.rotation_matrix(4, angles).astype(np.float32).T
    single = rotated[:, :3] * (np.float32(distance) / (np.float32(distance) - rotated[:, 3]))[:, None]
    size = np.linalg.norm(points, axis=1)
    assert float((np.abs(single - exact).max(axis=1) / np.maximum(size, 1.0)).max()) > 1e-5  # float32's own
    UserSession.nd_objects_draw_what_codim_projects_and_lights(None)
    assert REASONS["live colours not compared: float32 cannot hold its strands' chords"]
    # and a view 0.05 rad off in xy is found (drawn 500 away: the limit there is 250, 80 times the
    # about 3 float32 holds it to, as 1e-5 is 80 epsilons elsewhere)
    view_settings = mods.nd_objects.view_settings

    def turned(obj):
        angles, mode, distance = view_settings(obj)
        return [a + 0.05 * (i == 3) for i, a in enumerate(angles)], mode, distance

    for module in (mods.nd_objects, mods.view_projection):  # where the invariant and project_object read it
        monkeypatch.setattr(module, "view_settings", turned)
    with pytest.raises(AssertionError, match="from Codim's projection"):
        UserSession.nd_objects_draw_what_codim_projects_and_lights(None)
