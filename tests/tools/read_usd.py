"""Read a USD file with Pixar's usd-core and print what Codim's export tests check, as JSON on stdout.

Runs in its own venv (tests/tools/usd-requirements.txt, installed by ./codim), never inside bpy.

    python read_usd.py FILE [PRIMVAR ...]

For every geometric prim (Mesh, BasisCurves, Points...): its type, point count, bound material and
the named primvars that have an authored value (type, interpolation, element size, flattened
values at the default time); for
every Material: the shader network behind its surface output (each shader's id, input values and
input connections); and the errors of USD's own validators (UsdValidation, every registered one:
composition, attribute types, shader inputs against their Sdr definitions, material bindings...).
"""

import json
import sys

from pxr import Usd, UsdGeom, UsdShade, UsdValidation


def _plain(value):
    if value is None:
        return None
    if isinstance(value, (bool, int, float, str)):
        return value
    try:
        return [_plain(v) for v in value]
    except TypeError:
        return str(value)


def _primvar(primvar):
    values = primvar.ComputeFlattened(Usd.TimeCode.Default())
    return {
        "type": str(primvar.GetTypeName()),
        "interpolation": str(primvar.GetInterpolation()),
        "element_size": primvar.GetElementSize(),
        "indexed": primvar.IsIndexed(),
        "time_samples": len(primvar.GetAttr().GetTimeSamples()),
        "values": _plain(values),
    }


def _network(shader, seen):
    path = str(shader.GetPath())
    if path in seen:
        return
    node = seen[path] = {"id": str(shader.GetIdAttr().Get()), "inputs": {}, "connections": {}}
    for shader_input in shader.GetInputs():
        name = str(shader_input.GetBaseName())
        value = shader_input.Get()
        if value is not None:
            node["inputs"][name] = _plain(value)
        for source in shader_input.GetConnectedSources()[0]:
            upstream = UsdShade.Shader(source.source.GetPrim())
            node["connections"][name] = [str(upstream.GetPath()), str(source.sourceName)]
            _network(upstream, seen)


def _validation_errors(stage):
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    return [{"type": str(e.GetType()), "name": str(e.GetName()), "message": e.GetMessage()} for e in errors]


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    stage = Usd.Stage.Open(argv[1])
    if stage is None:
        print(f"read_usd: cannot open {argv[1]}", file=sys.stderr)
        return 1
    names = argv[2:]
    prims, materials = {}, {}
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Gprim):
            api = UsdGeom.PrimvarsAPI(prim)
            points = UsdGeom.PointBased(prim).GetPointsAttr().Get() if prim.IsA(UsdGeom.PointBased) else None
            material, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()
            prims[str(prim.GetPath())] = {
                "type": str(prim.GetTypeName()),
                "points": None if points is None else len(points),
                "material": str(material.GetPath()) if material else None,
                # authored ones only: a schema's built-in primvars (displayColor) always "exist"
                "primvars": {
                    name: _primvar(api.GetPrimvar(name))
                    for name in names
                    if api.HasPrimvar(name) and api.GetPrimvar(name).HasAuthoredValue()
                },
            }
        elif prim.IsA(UsdShade.Material):
            material = UsdShade.Material(prim)
            source = material.ComputeSurfaceSource()[0]
            shaders = {}
            if source:
                _network(source, shaders)
            materials[str(prim.GetPath())] = {"surface": str(source.GetPath()) if source else None, "shaders": shaders}
    json.dump(
        {
            "usd_version": list(Usd.GetVersion()),
            "prims": prims,
            "materials": materials,
            "validation_errors": _validation_errors(stage),
        },
        sys.stdout,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
