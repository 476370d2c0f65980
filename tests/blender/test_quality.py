"""Scene.codim.quality drives the add operators' sampling when the caller leaves it unset, explicit
values win, a remembered last value does not override the preset, and operators.quality.notes
flags objects coarser than the preset (a coarse shiny sphere, a coarse curve, thin fur with a dense
coat) and stays quiet for fine ones."""

import bpy
import pytest


@pytest.fixture
def presets(engine):
    return engine.presets


@pytest.fixture
def quality(mods):
    return mods.quality


def _set_quality(q):
    bpy.context.scene.codim.quality = q


def _added(op, **kwargs):
    assert op(**kwargs) == {"FINISHED"}
    return bpy.context.active_object


def test_default_quality_is_preview():
    assert bpy.context.scene.codim.quality == "PREVIEW"


@pytest.mark.parametrize("dimension,surface", [(3, "torus3"), (4, "clifford")])
def test_torus_resolution_follows_the_preset(presets, dimension, surface):
    counts = {}
    for q in ("DRAFT", "FINAL"):
        _set_quality(q)
        obj = _added(bpy.ops.codim.add_torus, dimension=dimension)
        nu, nv = presets.surface_resolution(surface, q)
        assert len(obj.data.vertices) == nu * nv
        counts[q] = len(obj.data.vertices)
    assert counts["DRAFT"] < counts["FINAL"]


def test_explicit_resolution_wins_and_is_not_remembered(presets):
    _set_quality("DRAFT")
    obj = _added(bpy.ops.codim.add_torus, dimension=3, resolution_u=10, resolution_v=6)
    assert len(obj.data.vertices) == 60
    # one axis explicit, the other from the preset
    obj = _added(bpy.ops.codim.add_torus, dimension=3, resolution_u=10)
    assert len(obj.data.vertices) == 10 * presets.surface_resolution("torus3", "DRAFT")[1]
    # the next call without values uses the preset, not the last explicit value
    obj = _added(bpy.ops.codim.add_torus, dimension=3)
    assert len(obj.data.vertices) == presets.required_vertices("torus3", "DRAFT")


def test_sphere_bumpy_torus_and_fibres_follow_the_preset(presets):
    _set_quality("DRAFT")
    bpy.ops.codim.add_satin_sphere(meridians=4)
    sphere = bpy.data.objects["Satin Sphere"]
    fibres = bpy.data.objects["Satin Fibres"]
    assert len(sphere.data.vertices) == presets.required_vertices("sphere", "DRAFT", 20.0)
    assert len(fibres.data.points) == 4 * presets.fibre_samples("DRAFT")
    bpy.ops.codim.add_satin_sphere(fibres=True, meridians=4, fibre_samples=7, resolution_u=8, resolution_v=4)
    assert len(bpy.context.active_object.data.vertices) == 8 * 3 + 2
    assert len(bpy.data.objects["Satin Fibres.001"].data.points) == 4 * 7
    _set_quality("PREVIEW")
    torus = _added(bpy.ops.codim.add_bumpy_torus)
    assert len(torus.data.vertices) == presets.required_vertices("bumpy_torus", "PREVIEW")


def test_curve_samples_follow_the_preset(presets):
    _set_quality("FINAL")
    curve = _added(bpy.ops.codim.add_torus_curve, dimension=3, winding_a=5, winding_b=2)
    closing = len(curve.data.points) - curve["codim_resolution"][0]  # a closed curve may repeat its first point
    assert closing in (0, 1)
    assert len(curve.data.points) - closing == presets.curve_samples("FINAL", 5)
    curve = _added(bpy.ops.codim.add_torus_curve, dimension=3, winding_a=5, winding_b=2, samples=77)
    assert len(curve.data.points) - closing == 77


def test_fur_segments_follow_the_preset(presets):
    surface = _added(bpy.ops.codim.add_torus, dimension=3, resolution_u=24, resolution_v=12)
    seen = {}
    for q in ("DRAFT", "FINAL"):
        _set_quality(q)
        bpy.context.view_layer.objects.active = surface
        fur = _added(bpy.ops.codim.add_fur, count=50)
        seen[q] = len(fur.data.points) // len(fur.data.curves) - 1
        assert seen[q] == presets.fur_segments(q, 0.0)
    assert seen["DRAFT"] < seen["FINAL"]
    bpy.context.view_layer.objects.active = surface
    fur = _added(bpy.ops.codim.add_fur, count=50, segments=3)
    assert len(fur.data.points) == 50 * 4


def test_notes_for_a_coarse_shiny_sphere_and_not_a_fine_one(presets, quality):
    scene = bpy.context.scene
    _set_quality("PREVIEW")
    bpy.ops.codim.add_satin_sphere(fibres=False, resolution_u=48, resolution_v=24)
    coarse = bpy.context.active_object
    coarse.name = "Sphere"
    coarse.codim.k_specular = 1.0
    coarse.codim.shininess = 100.0
    need = presets.surface_resolution("sphere", "PREVIEW", 100.0)
    found = quality.notes(coarse, scene)
    assert len(found) == 1
    assert "'Sphere': 48x24" in found[0] and f"({need[0]}x{need[1]})" in found[0]
    assert "Preview" in found[0] and "shininess 100" in found[0] and "highlight" in found[0]
    bpy.ops.codim.add_satin_sphere(fibres=False, resolution_u=need[0], resolution_v=need[1])
    fine = bpy.context.active_object
    fine.codim.k_specular = 1.0
    fine.codim.shininess = 100.0
    assert quality.notes(fine, scene) == []
    # the same fine sphere is coarse for Final
    _set_quality("FINAL")
    assert len(quality.notes(fine, scene)) == 1


def test_notes_for_curves_fur_and_untagged_objects(quality):
    scene = bpy.context.scene
    _set_quality("PREVIEW")
    curve = _added(bpy.ops.codim.add_torus_curve, dimension=4, winding_a=20, winding_b=1, samples=640)
    assert "32 per turn" in quality.notes(curve, scene)[0]
    curve = _added(bpy.ops.codim.add_torus_curve, dimension=4, winding_a=20, winding_b=1)
    assert quality.notes(curve, scene) == []
    surface = _added(bpy.ops.codim.add_torus, dimension=3, resolution_u=24, resolution_v=12)
    fur = _added(bpy.ops.codim.add_fur, count=20, segments=1)
    assert quality.notes(fur, scene) == []  # no attenuation: segments do not matter
    fur.codim.density = 0.9
    assert "coat density 0.9" in quality.notes(fur, scene)[0]
    assert len(quality.notes(surface, scene)) == 1  # 24x12 is coarse for a torus
    bpy.ops.mesh.primitive_uv_sphere_add(segments=8, ring_count=4)
    assert quality.notes(bpy.context.active_object, scene) == []  # not sampled by Codim: no opinion


def test_the_bake_reports_the_quality_note(mods):
    """The bake passes the preset's note on to the user (the summary the operator reports)."""
    bake = mods.bake
    scene = bpy.context.scene
    _set_quality("PREVIEW")
    bpy.ops.object.camera_add(location=(0.0, -6.0, 0.0), rotation=(1.5708, 0.0, 0.0))
    scene.camera = bpy.context.active_object
    bpy.ops.codim.add_satin_sphere(fibres=False, resolution_u=48, resolution_v=24)
    sphere = bpy.context.active_object
    sphere.codim.k_specular, sphere.codim.shininess = 1.0, 100.0
    summary = bake.bake_objects([sphere], scene)
    assert summary.objects == 1
    assert any("coarser than the Preview preset" in m for m in summary.messages)
    bpy.ops.codim.add_satin_sphere(fibres=False)  # sampled as the preset asks
    fine = bpy.context.active_object
    fine.codim.k_specular, fine.codim.shininess = 1.0, 100.0
    assert not any("preset" in m for m in bake.bake_objects([fine], scene).messages)
