"""The Codim sidebar panels: each draws against a recording layout; every property it draws is a
real, documented RNA property, every button a registered operator, every icon a real icon; and
each panel shows only for the objects it applies to."""

import types

import bpy
import helpers
import pytest

ICONS = set(bpy.types.UILayout.bl_rna.functions["prop"].parameters["icon"].enum_items.keys())


def test_recorder_fails_where_a_real_layout_would():
    layout = helpers.Recorder()
    layout.use_property_split = True
    layout.column(align=True).row(heading="Fibres").separator()
    with pytest.raises(AssertionError, match="no method 'propp'"):
        layout.propp(bpy.context.scene, "frame_current")
    with pytest.raises(AssertionError, match="no keyword"):
        layout.column(aligned=True)
    with pytest.raises(AssertionError, match="no property 'use_property_splt'"):
        layout.use_property_splt = True
    with pytest.raises(AssertionError, match="no keyword"):
        layout.prop(bpy.context.scene, "frame_current", txt="Frame")


@pytest.fixture
def panel(mods):
    return mods.panel


@pytest.fixture
def objects_module(mods):
    return mods.objects


def _context(obj):
    return types.SimpleNamespace(object=obj, active_object=obj, scene=bpy.context.scene)


def _draw(cls, obj):
    layout = helpers.Recorder()
    cls.draw(types.SimpleNamespace(layout=layout), _context(obj))
    return layout.log


def _check(log):
    """Every drawn property resolves, is documented and in range; every operator and icon exists."""
    for data, path, kwargs in log.props:
        if path.startswith('["') and path.endswith('"]'):  # a custom property: it exists, with a tooltip
            assert path[2:-2] in data, f"{data!r} has no custom property {path!r}"
            assert data.id_properties_ui(path[2:-2]).as_dict()["description"].strip(), f"{path} has no tooltip"
            continue
        assert path in data.bl_rna.properties, f"{data!r} has no property {path!r}"
        rna = data.bl_rna.properties[path]
        assert rna.description.strip(), f"{path} has no tooltip"
        if "index" in kwargs:
            assert 0 <= kwargs["index"] < rna.array_length
    for idname in log.operators:
        module, name = idname.split(".")
        assert module == "codim"
        getattr(getattr(bpy.ops, module), name).get_rna_type()  # raises KeyError when not registered
        assert hasattr(bpy.types, "CODIM_OT_" + name)
    for icon in log.icons:
        assert icon in ICONS, icon
    for idname, name, _value in log.operator_props:
        rna = getattr(bpy.ops.codim, idname.split(".")[1]).get_rna_type()
        assert name in rna.properties, f"{idname} has no property {name!r}"


def _paths(log):
    """The settings drawn, by name: a material setting is drawn as the custom property that keeps
    it (``codim_<name>``, ``settings.key``)."""
    return [path[len('["codim_') : -2] if path.startswith('["codim_') else path for _data, path, _kwargs in log.props]


def _objects(objects_module, engine):
    """A 4D Codim surface, a 4D Codim curve, fur, an ordinary mesh and a lamp."""
    geometry = engine.geometry
    surface = geometry.clifford_torus(nu=8, nv=8)
    mesh = objects_module.new_mesh_object("Torus4", surface, surface.points[:, :3])
    curve = geometry.torus_curve(dimension=4, samples=32)
    curves = objects_module.new_curves_object(
        "Curve4",
        curve.points[:, :3],
        [len(curve.points)],
        0.01,
        nd_points=curve.points,
        nd_derivatives=curve.derivatives,
    )
    fur = objects_module.new_curves_object("Fur", [[0, 0, 0], [0, 0, 1]], [2], 0.01, kind="FUR")
    fur.codim.surface = mesh
    bpy.ops.mesh.primitive_cube_add()
    plain = bpy.context.active_object
    lamp = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", "SUN"))
    bpy.context.collection.objects.link(lamp)
    return {"mesh": mesh, "curve": curves, "fur": fur, "plain": plain, "lamp": lamp, "none": None}


def test_every_panel_draws_real_properties_operators_and_icons(panel, objects_module, engine):
    found = _objects(objects_module, engine)
    found["mesh"].codim.space = "AMBIENT"
    found["mesh"].codim.note = "a note for the artist"
    drawn = 0
    for obj in found.values():
        for cls in panel.classes:
            if not hasattr(cls, "poll") or cls.poll(_context(obj)):
                log = _draw(cls, obj)
                _check(log)
                drawn += 1
    assert drawn >= 5 * 2 + 5
    assert "a note for the artist" in _draw(panel.CODIM_PT_object, found["mesh"]).labels


def test_add_panel_offers_every_generator(panel):
    log = _draw(panel.CODIM_PT_add, None)
    _check(log)
    expected = {
        "codim.add_torus",
        "codim.add_torus_curve",
        "codim.add_satin_sphere",
        "codim.add_bumpy_torus",
        "codim.add_parametric",
        "codim.add_fur",
        "codim.convert_particle_hair",
    }
    assert expected <= set(log.operators)


def test_bake_panel(panel):
    log = _draw(panel.CODIM_PT_bake, None)
    _check(log)
    assert {"codim.bake", "codim.bake_all"} <= set(log.operators)
    assert {"auto_bake", "set_standard_view"} <= set(_paths(log))


def test_bake_panel_offers_live_or_says_why_not(panel, mods):
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    log = _draw(panel.CODIM_PT_bake, cube)
    _check(log)
    assert (cube.codim, "live") in [(data, path) for data, path, _ in log.props]
    cube.codim.live = True
    cube.modifiers.new("After", "SIMPLE_DEFORM")
    log = _draw(panel.CODIM_PT_bake, cube)
    _check(log)
    assert "codim.live_move_last" in log.operators
    assert any("not shaded" in label for label in log.labels)
    cube.codim.live = False
    cube.codim.space = "AMBIENT"
    log = _draw(panel.CODIM_PT_bake, cube)
    assert "live" not in _paths(log)
    assert f"Live: {mods.live_problems.AMBIENT_NOTE}" in log.labels


def test_polls(panel, objects_module, engine):
    found = _objects(objects_module, engine)
    found["mesh"].codim.space = "AMBIENT"
    found["plain"].codim.space = "AMBIENT"  # ignored: an ordinary mesh is lit in 3-space
    shown = {
        name: {cls.bl_idname for cls in panel.classes if not hasattr(cls, "poll") or cls.poll(_context(obj))}
        for name, obj in found.items()
    }
    always = {"CODIM_PT_add", "CODIM_PT_bake"}
    assert shown["mesh"] == always | {"CODIM_PT_object", "CODIM_PT_view", "CODIM_PT_light"}
    assert shown["curve"] == always | {"CODIM_PT_object", "CODIM_PT_view"}
    assert shown["fur"] == always | {"CODIM_PT_object"}
    assert shown["plain"] == always | {"CODIM_PT_object"}
    assert shown["lamp"] == always
    assert shown["none"] == always


def test_object_panel_contents(panel, objects_module, engine):
    found = _objects(objects_module, engine)
    curve = found["curve"]
    curve.codim.compensation = "AUTO"
    log = _draw(panel.CODIM_PT_object, curve)
    paths = _paths(log)
    assert {
        "space",
        "color",
        "k_ambient",
        "k_diffuse",
        "k_specular",
        "shininess",
        "compensation",
        "condition",
        "density",
    } <= set(paths)
    # k and n describe the data Codim made: shown, not edited (a bake refuses them once changed)
    assert not {"manifold_dimension", "ambient_dimension"} & set(paths)
    assert any("k = 1" in text and "n = 4" in text for text in log.labels)
    assert "exponent" not in paths
    p = engine.model.compensation_exponent(1, 4)
    assert any(f"{p:.4g}" in text for text in log.labels)

    curve.codim.compensation = "CUSTOM"
    curve.codim.exponent = 3.5
    log = _draw(panel.CODIM_PT_object, curve)
    assert "exponent" in _paths(log)
    assert any("3.5" in text for text in log.labels)

    fur = _draw(panel.CODIM_PT_object, found["fur"])
    assert {"surface", "condition", "density"} <= set(_paths(fur))
    plain = _draw(panel.CODIM_PT_object, found["plain"])
    assert not {"manifold_dimension", "ambient_dimension", "condition", "density"} & set(_paths(plain))


def test_view_and_light_panels_follow_the_dimension(panel, objects_module, engine):
    found = _objects(objects_module, engine)
    mesh = found["mesh"]
    for n in (4, 5):
        mesh.codim.ambient_dimension = n
        mesh.codim.space = "AMBIENT"
        view = _draw(panel.CODIM_PT_view, mesh)
        rotation = [(kw["index"], kw["text"]) for _d, path, kw in view.props if path == "rotation"]
        names = engine.projection.plane_names(n)
        assert rotation == list(enumerate(names)) and len(names) == n * (n - 1) // 2
        assert {"projection", "eye_distance"} <= set(_paths(view))
        light = _draw(panel.CODIM_PT_light, mesh)
        indices = [kw["index"] for data, path, kw in light.props if path == "light_direction"]
        assert indices == list(range(n))
        assert all(data == bpy.context.scene.codim for data, _p, _k in light.props)
        assert "light_intensity" in _paths(light)


def _operator_stand_in(cls, rna, layout):
    """An object with the operator's property values (their defaults) and helper methods, whose
    ``layout`` records what the operator's redo panel draws."""
    values = {}
    for prop in rna.properties:
        if prop.identifier == "rna_type":
            continue
        values[prop.identifier] = tuple(prop.default_array) if getattr(prop, "is_array", False) else prop.default
    op = types.SimpleNamespace(layout=layout, **values)
    op.properties = types.SimpleNamespace(is_property_set=lambda name: False)  # nothing set by the caller
    for klass in cls.__mro__:
        for name, member in vars(klass).items():
            if callable(member) and not name.startswith("__") and name not in {"draw", "execute", "invoke", "poll"}:
                setattr(op, name, types.MethodType(member, op))
    return op


def test_every_redo_panel_draws_real_documented_properties(mods):
    """The redo panel of every Codim operator with a draw(): each property it shows is one of the
    operator's own, with a tooltip (3D and 4D variants both drawn)."""
    drawn = 0
    for module in (mods.add, mods.fur, mods.bake):
        for cls in getattr(module, "classes", ()):
            if not (issubclass(cls, bpy.types.Operator) and "draw" in vars(cls)):
                continue
            rna = getattr(bpy.ops.codim, cls.bl_idname.split(".")[1]).get_rna_type()
            names = {p.identifier for p in rna.properties}
            for dimension in (3, 4):
                layout = helpers.Recorder()
                op = _operator_stand_in(cls, rna, layout)
                if hasattr(op, "dimension"):
                    op.dimension = dimension
                cls.draw(op, bpy.context)
                for _data, path, _kwargs in layout.log.props:
                    assert path in names, f"{cls.bl_idname} draws unknown property {path!r}"
                    assert rna.properties[path].description.strip(), f"{cls.bl_idname}.{path} has no tooltip"
                assert layout.log.props, f"{cls.bl_idname} draws nothing"
            drawn += 1
    assert drawn >= 2  # at least add_torus and add_torus_curve have their own redo panels


def test_every_operator_property_has_a_tooltip():
    names = [name for name in dir(bpy.ops.codim) if not name.startswith("_")]
    assert len(names) >= 8
    for name in names:
        for prop in getattr(bpy.ops.codim, name).get_rna_type().properties:
            if prop.identifier != "rna_type":
                assert prop.description.strip(), f"codim.{name}: {prop.identifier} has no tooltip"


def test_add_menus_and_the_add_panel_show_the_same_entries_and_icons(panel, mods):
    menu, curve = helpers.Recorder(), helpers.Recorder()
    mods.add.VIEW3D_MT_codim_add.draw(types.SimpleNamespace(layout=menu), bpy.context)
    mods.fur._menu(types.SimpleNamespace(layout=curve), bpy.context)
    side = _draw(panel.CODIM_PT_add, None)
    for log in (menu.log, curve.log, side):
        _check(log)
    assert len(menu.log.operators) == 7 and len(curve.log.operators) == 2
    assert side.operators == menu.log.operators + curve.log.operators
    assert [i for i in side.icons if i != "NONE"] == menu.log.icons + curve.log.icons
    assert side.operator_props == menu.log.operator_props + curve.log.operator_props
