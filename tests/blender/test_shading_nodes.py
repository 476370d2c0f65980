"""The live group as built from ``codim_addon.equations``: it reads like MODEL.md (a Frame per
equation, MODEL.md's names), a lamp adds one Lamp Term group node and its drivers, its text dump is
the golden file's, its version is its content (a saved group of another layout is rebuilt on load,
an unchanged one kept), and a rebuild that fails part-way leaves the old group working and says why.

Regenerate the golden file after an intended change of the tree with
``CODIM_GOLDEN=write ./codim test tests/blender/test_shading_nodes.py``."""

import os
import pathlib

import bpy
import helpers
import numpy as np
import pytest

GOLDEN = pathlib.Path(__file__).parent / "golden" / "codim_shading.txt"
GOLDEN_BLENDER = (5, 3)
"""The Blender release the golden file is written with (socket defaults differ between releases)."""

EQUATIONS = (
    "eqs. 1, 3: x = x_T + x_N",
    "eqs. 1, 5: sin^p(alpha) = |l_N|^p",
    "eq. 3: S = |l_N||v_N| - l_T . v_T",
    "eq. 6: clamp(n . l)",
    "eq. 6a: [n . l > 0]",
    "eq. 8: (1 - rho)^(d_in + d_out)",
    "lamp: l and I_source",
)


def _rig():
    """One lamp of each type, aimed at the origin, and a camera."""
    lamps = [
        helpers.lamp("SUN"),
        helpers.lamp("POINT", location=(0.0, -3.0, 1.0)),
        helpers.lamp("SPOT", location=(2.0, 2.0, 3.0), rotation=(-0.5, 0.4, 0.0)),
        helpers.lamp("AREA", location=(-2.0, -2.0, 2.0), rotation=(0.8, -0.6, 0.0)),
    ]
    helpers.camera()
    return lamps


def _trees(mods, scene):
    main = mods.shading_nodes.find_group(scene)
    sum_tree = next(n.node_tree for n in main.nodes if n.bl_idname == "GeometryNodeGroup")
    return main, sum_tree


def _group_nodes(tree, name):
    return [n for n in tree.nodes if n.bl_idname == "GeometryNodeGroup" and n.node_tree.get("codim_group") == name]


def test_the_tree_reads_like_model(mods):
    _rig()
    obj = helpers.sphere(24, 12, k_specular=0.5)
    obj.codim.live = True
    main, sum_tree = _trees(mods, bpy.context.scene)
    lamps = _group_nodes(sum_tree, "Codim Lamps 1-4")[0].node_tree
    lamp_term = _group_nodes(lamps, "Codim Lamp Term")[0].node_tree
    frames = {n.label for tree in (sum_tree, lamp_term) for n in tree.nodes if n.bl_idname == "NodeFrame"}
    frames |= {n.label for n in bpy.data.node_groups["Codim Split"].nodes if n.bl_idname == "NodeFrame"}
    assert set(EQUATIONS) <= frames, f"missing frames: {set(EQUATIONS) - frames}"
    labels = {n.label for n in lamp_term.nodes}
    for name in ("l", "I_source", "S", "sin^p", "w", "clamp(S)^e", "n . l", "(1 - rho)^d"):
        assert name in labels
    # every computing node of the lamp term sits in a frame, and left of the output
    output = next(n for n in lamp_term.nodes if n.bl_idname == "NodeGroupOutput")
    for n in lamp_term.nodes:
        if n.bl_idname in {"ShaderNodeMath", "ShaderNodeVectorMath"}:
            assert n.parent is not None, f"{n.name} ({n.label}) is in no frame"
            assert n.location.x < output.location.x
    # one sum, used by the mesh and by the curves
    sums = _group_nodes(main, "Codim Sum")
    assert len(sums) == 2 and sums[0].node_tree == sums[1].node_tree
    assert {s.inputs["Fibre"].default_value for s in sums} == {False, True}


def test_lamps_cost_what_they_add(mods):
    """Each lamp adds an Object Info, a Lamp Term group node and its drivers (to a "Codim Lamps"
    group of up to eight), not another copy of the sum; the lamp term is one shared group."""
    obj = helpers.sphere(24, 12)
    helpers.camera()
    counts = []
    for i in range(11):
        helpers.lamp("POINT" if i % 2 else "SUN", location=(i, -3.0, 2.0))
        if i == 0:
            obj.codim.live = True
        bpy.context.view_layer.update()
        _main, sum_tree = _trees(mods, bpy.context.scene)
        lamps = [t for t in bpy.data.node_groups if t.get("codim_group", "").startswith("Codim Lamps")]
        nodes = sum(len(t.nodes) for t in lamps)
        drivers = sum(len(t.animation_data.drivers) for t in lamps if t.animation_data)
        terms = sum(len(_group_nodes(t, "Codim Lamp Term")) for t in lamps)
        counts.append((nodes, drivers, terms, len(sum_tree.nodes), len(lamps)))
    assert [c[2] for c in counts] == list(range(1, 12))
    assert [c[4] for c in counts] == [1] * 8 + [2] * 3  # eight lamp terms per Lamps group
    steps = {(b[0] - a[0], b[1] - a[1]) for a, b in zip(counts[:7], counts[1:8])}
    assert steps == {(2, 4)}, counts  # Object Info + group node; colour (3) and power drivers
    assert len({c[3] for c in counts[1:8]}) == 1  # the sum itself does not grow
    assert len([t for t in bpy.data.node_groups if t.get("codim_group") == "Codim Lamp Term"]) == 1
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))


def test_no_statistic_sorts_the_points(mods):
    """Attribute Statistic sorts every value when its Min, Max, Range or Median is used (a full
    sort of 1.5M squared offsets cost 145 ms against 4 ms for a Sum, Blender 5.3.1): Codim's
    groups, with every lamp type, use its Sum only."""
    _rig()
    helpers.sphere(24, 12).codim.live = True
    bpy.context.view_layer.update()
    codim = [t for t in bpy.data.node_groups if t.get("codim_group")]
    assert codim
    used = {
        (tree.name, socket.name)
        for tree in codim
        for node in tree.nodes
        if node.bl_idname == "GeometryNodeAttributeStatistic"
        for socket in node.outputs
        if socket.is_linked
    }
    assert used and {name for _tree, name in used} == {"Sum"}, used


def test_the_dump_is_the_golden_file(mods):
    _rig()
    obj = helpers.sphere(24, 12)
    obj.codim.live = True
    main, _ = _trees(mods, bpy.context.scene)
    text = mods.text.dump(main) + "\n"
    assert (
        text
        == mods.text.dump(mods.shading_nodes.build(bpy.context.scene, mods.scene_data.lamps(bpy.context.scene))) + "\n"
    )
    if os.environ.get("CODIM_GOLDEN") == "write":
        GOLDEN.parent.mkdir(exist_ok=True)
        GOLDEN.write_text(text)
    if bpy.app.version[:2] != GOLDEN_BLENDER:
        pytest.skip(f"the golden file is Blender {GOLDEN_BLENDER}'s; this is {bpy.app.version_string}")
    assert text == GOLDEN.read_text(), (
        "the live tree changed: if intended, regenerate with "
        "CODIM_GOLDEN=write ./codim test tests/blender/test_shading_nodes.py"
    )


def test_a_saved_group_of_another_layout_is_rebuilt_and_an_unchanged_one_kept(mods, tmp_path):
    _rig()
    name = helpers.sphere(24, 12).name
    bpy.data.objects[name].codim.live = True
    main, sum_tree = _trees(mods, bpy.context.scene)
    main["marker"] = 1
    path = tmp_path / "kept.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    main, sum_tree = _trees(mods, bpy.context.scene)
    assert main.get("marker") == 1  # the same content: kept, not rebuilt
    # another layout: a node of the sum gone, as an older version would have saved it
    sum_tree.nodes.remove(next(n for n in sum_tree.nodes if n.label == "world to space"))
    path = tmp_path / "old.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    main, sum_tree = _trees(mods, bpy.context.scene)
    assert main.get("marker") is None  # rebuilt
    assert any(n.label == "world to space" for n in sum_tree.nodes)
    obj = bpy.data.objects[name]
    assert mods.codim_modifiers.live_modifier(obj).node_group == main
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))


def test_a_rebuild_failing_part_way_keeps_the_old_group_and_says_why(mods, monkeypatch):
    helpers.lamp("SUN")
    helpers.camera()
    obj = helpers.sphere(24, 12)
    obj.codim.live = True
    before = helpers.live_colours(obj)
    main, sum_tree = _trees(mods, bpy.context.scene)
    names = sorted(t.name for t in bpy.data.node_groups)

    def broken(*args, **kwargs):
        raise RuntimeError("a socket was renamed")

    monkeypatch.setattr(mods.shading_reads, "lamp", broken)
    helpers.lamp("POINT", location=(0.0, -3.0, 1.0))
    bpy.context.view_layer.update()
    assert sorted(t.name for t in bpy.data.node_groups) == names  # nothing half-built left
    assert mods.codim_modifiers.live_modifier(obj).node_group == main
    assert np.abs(helpers.live_colours(obj) - before).max() <= helpers.LEVEL  # the old group, still working
    assert "a socket was renamed" in obj.codim.note and "could not follow" in obj.codim.note

    monkeypatch.undo()
    obj.location.x += 0.0  # any update: the lamps are followed again
    bpy.context.view_layer.update()
    mods.live_group.update_scene(bpy.context.scene)
    assert obj.codim.note == ""
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))


def test_a_file_saved_by_the_previous_version_is_upgraded_on_opening(mods, tmp_path):
    """data/live_saved_by_ec07e6e.blend: a live sphere (green, k_s 0.3) and a Sun, saved by Blender
    5.3.1 with Codim at ec07e6e, whose "Codim Shading" was one flat group of 427 nodes."""
    if bpy.app.version < (5, 3, 0):
        pytest.skip("the file was saved by Blender 5.3, which older releases do not read")
    source = pathlib.Path(__file__).parent / "data" / "live_saved_by_ec07e6e.blend"
    path = tmp_path / source.name
    path.write_bytes(source.read_bytes())
    bpy.ops.wm.open_mainfile(filepath=str(path))
    obj = bpy.data.objects["Ball"]
    main, sum_tree = _trees(mods, bpy.context.scene)
    assert mods.codim_modifiers.live_modifier(obj).node_group == main
    assert len(_group_nodes(main, "Codim Sum")) == 2  # the new layout
    assert len([t for t in bpy.data.node_groups if t.get("codim_live_scene")]) == 1  # the old one gone
    mod = mods.codim_modifiers.live_modifier(obj)
    ids = {i.name: i.identifier for i in main.interface.items_tree if i.item_type == "SOCKET" and i.in_out == "INPUT"}
    assert mods.modifier_inputs.read(mod, ids["Color"])[:3] == pytest.approx((0.2, 0.8, 0.3))  # the values it held
    assert mods.modifier_inputs.read(mod, ids["Specular"]) == pytest.approx(0.3)
    helpers.assert_close(helpers.live_colours(obj), helpers.baked(mods, obj))
