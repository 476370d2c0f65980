"""The Blender tests' scene builders and readers, written once: lamps, cameras and spheres linked to
the active scene, what Blender draws of an object (its evaluated copy, the colours the live
modifier stored on it), the numpy engine's bake of it, the 1/255 comparison of the two, and a
recording layout that draws a panel as a real ``UILayout`` would. Plain functions, called as
``helpers.sun(...)`` (tests/blender is on pytest's pythonpath); conftest.py has installed the
extension before any test module imports this one; operators modules come in through ``mods``."""

import types

import bpy
import numpy as np
from mathutils import Vector

SHADING = "codim_shading"
LEVEL = 1.0 / 255.0


def link(obj):
    """``obj`` linked to the active scene's collection."""
    bpy.context.scene.collection.objects.link(obj)
    return obj


def select(*objects):
    """Select ``objects`` alone in the view layer, the first one active, as a click and shift-clicks do."""
    for obj in bpy.context.view_layer.objects:
        obj.select_set(False)
    for obj in objects:
        obj.select_set(True)
    bpy.context.view_layer.objects.active = objects[0]


def separate_half(obj):
    """Separate the first half of the mesh ``obj``'s vertices into an object of their own (Edit
    Mode, P > Selection), back in Object Mode."""
    select(obj)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="DESELECT")  # edges and faces too
    bpy.ops.object.mode_set(mode="OBJECT")
    half = np.zeros(len(obj.data.vertices), dtype=bool)
    half[: len(half) // 2] = True
    obj.data.vertices.foreach_set("select", half)
    bpy.ops.object.mode_set(mode="EDIT")
    assert bpy.ops.mesh.separate(type="SELECTED") == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")


def aim(obj, target=(0.0, 0.0, 0.0)):
    """Turn ``obj`` (a lamp or camera, which look along -Z) toward ``target``."""
    obj.rotation_euler = (Vector(target) - obj.location).to_track_quat("-Z", "Y").to_euler()


def lamp(kind="SUN", location=(2.0, -3.0, 4.0), rotation=(0.6, 0.2, 0.4), color=(1.0, 1.0, 1.0), energy=None):
    """A lamp of ``kind`` (energy 2 for a Sun, 800 W otherwise; a Spot of size 1.2, blend 0.4)."""
    data = bpy.data.lights.new(kind.title(), kind)
    data.color = color
    data.energy = energy if energy is not None else (2.0 if kind == "SUN" else 800.0)
    if kind == "SPOT":
        data.spot_size = 1.2
        data.spot_blend = 0.4
    obj = link(bpy.data.objects.new(data.name, data))
    obj.location = location
    obj.rotation_euler = rotation
    return obj


def sun(direction=(0.0, 0.0, 1.0), *, rotation=None, energy=1.0, color=(1.0, 1.0, 1.0), name="Sun"):
    """A Sun lamp whose light comes from ``direction`` (its +Z axis, as a quaternion; by default from
    straight above), or turned by the Euler ``rotation``. Blender gives a new lamp an energy of 10."""
    obj = link(bpy.data.objects.new(name, bpy.data.lights.new(name, "SUN")))
    obj.data.energy = energy
    obj.data.color = color
    if rotation is not None:
        obj.rotation_euler = rotation
    else:
        obj.rotation_mode = "QUATERNION"
        obj.rotation_quaternion = Vector(direction).normalized().to_track_quat("Z", "Y")
    return obj


def camera(location=(4.0, -5.0, 3.0), rotation=None, kind="PERSP"):
    """The scene's camera at ``location``, turned by the Euler ``rotation`` (default: aimed at the
    origin); ``kind`` is its type (PERSP, ORTHO)."""
    obj = link(bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera")))
    obj.data.type = kind
    obj.location = location
    if rotation is None:
        aim(obj)
    else:
        obj.rotation_euler = rotation
    bpy.context.scene.camera = obj
    return obj


def sphere(segments=32, rings=16, *, name=None, location=(0.0, 0.0, 0.0), **settings):
    """A UV sphere of radius 1 (``segments`` x ``rings``), the active object, with Codim
    ``settings`` (``Object.codim`` names) set."""
    bpy.ops.mesh.primitive_uv_sphere_add(segments=segments, ring_count=rings, radius=1.0, location=location)
    obj = bpy.context.active_object
    if name is not None:
        obj.name = name
    for key, value in settings.items():
        setattr(obj.codim, key, value)
    return obj


def evaluated(obj):
    """``obj`` as Blender draws it now: its evaluated copy after a view layer update."""
    bpy.context.view_layer.update()
    return obj.evaluated_get(bpy.context.evaluated_depsgraph_get())


def stored_colours(data):
    """The ``codim_shading`` colours (N, 4) stored on mesh or curves ``data`` (None when it has none)."""
    attribute = data.attributes.get(SHADING)
    if attribute is None:
        return None
    values = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", values)
    return values.reshape(-1, 4)


def live_colours(obj):
    """The colours the live modifier stored on the evaluated geometry, (N, 4)."""
    attribute = evaluated(obj).data.attributes[SHADING]
    assert attribute.data_type == "FLOAT_COLOR" and attribute.domain == "POINT"
    values = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", values)
    return values.reshape(-1, 4)


def baked(mods, obj, scene=None):
    """The numpy engine's bake of ``obj`` under ``scene`` (default the active one), nothing written."""
    bpy.context.view_layer.update()
    rgba, _ = mods.bake.compute(obj, scene or bpy.context.scene)
    return rgba


def bake(mods, obj, scene=None):
    """``bake.bake_object`` of ``obj`` (written to its data) after a view layer update (current
    world matrices for the objects and lamps a test made); the number of points baked."""
    bpy.context.view_layer.update()
    return mods.bake.bake_object(obj, scene or bpy.context.scene)


def assert_close(live, reference):
    """``live`` equals ``reference`` within 1/255, is finite, and is lit and shaded (not flat)."""
    assert live.shape == reference.shape
    assert np.isfinite(live).all()
    error = np.abs(live - reference).max()
    assert error <= LEVEL, f"live differs from the bake by {error:.4g} (> 1/255)"
    assert np.ptp(reference[:, :3]) > 0.05  # a lit, shaded object, not a flat colour


def applied_copy(obj):
    """A plain copy of what ``obj`` draws (modifiers and shape keys applied), same transform and
    Codim settings, without the live modifier."""
    return plain_object(obj, bpy.data.meshes.new_from_object(evaluated(obj)), " applied")


def plain_object(obj, data, suffix=" plain"):
    """A new object of ``data``, not Codim's (lit as any mesh or hair), with ``obj``'s transform
    and material settings."""
    copy = link(bpy.data.objects.new(obj.name + suffix, data))
    copy.matrix_world = obj.matrix_world
    for key in ("k_ambient", "k_diffuse", "k_specular", "shininess", "condition", "compensation", "space"):
        setattr(copy.codim, key, getattr(obj.codim, key))
    copy.codim.color = obj.codim.color
    return copy


def armature_deformed(obj):
    """``obj`` deformed by a posed one-bone armature (every vertex weighted to the bone)."""
    armature = link(bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig")))
    bpy.context.view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode="EDIT")
    bone = armature.data.edit_bones.new("Bone")
    bone.head, bone.tail = (0.0, 0.0, -1.0), (0.0, 0.0, 1.0)
    bpy.ops.object.mode_set(mode="OBJECT")
    group = obj.vertex_groups.new(name="Bone")
    group.add(list(range(len(obj.data.vertices))), 1.0, "REPLACE")
    obj.modifiers.new("Armature", "ARMATURE").object = armature
    pose = armature.pose.bones["Bone"]
    pose.rotation_mode = "XYZ"
    pose.rotation_euler = (0.9, 0.0, 0.4)
    pose.scale = (1.0, 1.6, 1.0)  # a stretch along the bone: the normals change, not only turn
    return armature


def nodes_modifier(obj, build):
    """A Geometry Nodes modifier "Deform" on ``obj`` whose tree is ``build(tree, geometry)``."""
    tree = bpy.data.node_groups.new("Deform", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    inp, out = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    tree.links.new(build(tree, inp.outputs[0]), out.inputs[0])
    obj.modifiers.new("Deform", "NODES").node_group = tree


def offset(tree, geometry, factor=(0.3, -0.2, 0.4)):
    """Set Position by position * ``factor``: a deformation that keeps the point count."""
    nodes, links = tree.nodes, tree.links
    scale = nodes.new("ShaderNodeVectorMath")
    scale.operation = "MULTIPLY"
    scale.inputs[1].default_value = factor
    links.new(nodes.new("GeometryNodeInputPosition").outputs[0], scale.inputs[0])
    setter = nodes.new("GeometryNodeSetPosition")
    links.new(geometry, setter.inputs["Geometry"])
    links.new(scale.outputs[0], setter.inputs["Offset"])
    return setter.outputs[0]


def tiny_render(scene, path):
    """``scene`` set to render a 48 x 36 PNG to ``path`` with one sample of Cycles on the CPU."""
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 1
    scene.cycles.device = "CPU"
    scene.render.resolution_x, scene.render.resolution_y = 48, 36
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = str(path)


def pixels(path):
    """The image at ``path`` as a (height, width, 4) float32 array."""
    image = bpy.data.images.load(str(path))
    values = np.array(image.pixels[:], dtype=np.float32).reshape(image.size[1], image.size[0], 4)
    bpy.data.images.remove(image)
    return values


# ------------------------------------------------------------------------------------------------
# what a panel draws

LAYOUT = bpy.types.UILayout.bl_rna
"""What a real layout offers: its methods (``functions``) and settable properties."""


class OperatorSettings:
    """What ``Recorder.operator`` returns: records each property a panel sets on the button."""

    def __init__(self, idname, log):
        object.__setattr__(self, "_where", (idname, log))

    def __setattr__(self, name, value):
        idname, log = self._where
        log.operator_props.append((idname, name, value))


class Recorder:
    """A stand-in for ``UILayout`` that records what a panel draws, and fails as a real layout
    would: on a method or keyword ``UILayout`` does not have, or a layout property it does not have."""

    def __init__(self, log=None):
        log = (
            log
            if log is not None
            else types.SimpleNamespace(props=[], operators=[], labels=[], icons=[], operator_props=[])
        )
        object.__setattr__(self, "log", log)

    def _called(self, method, kwargs, positional=0):
        assert method in LAYOUT.functions, f"UILayout has no method {method!r}"
        parameters = list(LAYOUT.functions[method].parameters.keys())
        unknown = set(kwargs) - set(parameters)
        assert not unknown, f"UILayout.{method} has no keyword {sorted(unknown)}"
        assert positional <= len(parameters), f"UILayout.{method} takes {len(parameters)} arguments"
        if "icon" in kwargs:
            self.log.icons.append(kwargs["icon"])

    def __setattr__(self, name, value):
        assert name in LAYOUT.properties, f"UILayout has no property {name!r}"
        assert not LAYOUT.properties[name].is_readonly, f"UILayout.{name} is read-only"

    def prop(self, data, path, **kwargs):
        self._called("prop", kwargs, 2)
        self.log.props.append((data, path, kwargs))

    def operator(self, idname, **kwargs):
        self._called("operator", kwargs, 1)
        self.log.operators.append(idname)
        return OperatorSettings(idname, self.log)

    def label(self, **kwargs):
        self._called("label", kwargs)
        self.log.labels.append(kwargs.get("text", ""))

    def __getattr__(self, name):  # row, column, box, split, separator, menu, template_*: checked, recorded
        if name.startswith("__"):
            raise AttributeError(name)

        def method(*args, **kwargs):
            self._called(name, kwargs, len(args))
            return Recorder(self.log)

        return method
