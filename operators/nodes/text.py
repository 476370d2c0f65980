# SPDX-License-Identifier: GPL-3.0-or-later
"""A node tree as text, and its content hash: :func:`dump` prints a tree's interface, each node
(type, label, Frame, settings, the unlinked inputs that are set), its links and drivers, then each
group it uses, once, in creation order and without locations. The dump is what the golden test
compares (tests/blender/golden), what ``shading_nodes.stale`` compares with a saved group, and, hashed
(:func:`content_hash`), the version of a shared group: a group is found again by its content, so no
version number is kept by hand."""

import hashlib

import bpy

from ..data import ndstore


def _value(socket):
    value = getattr(socket, "default_value", None)
    if value is None:
        return None
    if isinstance(value, (bool, int, str)):
        return repr(value)
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, bpy.types.ID):
        return f"<{value.name}>"
    try:
        return "(" + ", ".join(f"{float(c):.6g}" for c in value) + ")"
    except TypeError:
        return None


_PROPS = ("operation", "data_type", "input_type", "domain", "transform_space", "use_clamp", "component")


def dump(tree, seen=None):
    """``tree`` as text: its interface, each node (type, label, Frame, settings, unlinked inputs
    that are set), links and drivers, then each group it uses, once."""
    seen = set() if seen is None else seen
    seen.add(tree.name)
    lines = [f"tree {tree.get(ndstore.NODE_GROUP, tree.name)!r}"]
    for item in tree.interface.items_tree:
        if item.item_type == "SOCKET":
            lines.append(f"  {item.in_out.lower()} {item.name!r} {item.socket_type}")
    names = {n.name: f"n{i}" for i, n in enumerate(tree.nodes)}
    used = []
    for n in tree.nodes:
        parts = [names[n.name], n.bl_idname]
        if n.label:
            parts.append(f"label={n.label!r}")
        if n.parent is not None:
            parts.append(f"in={names[n.parent.name]}")
        for prop in _PROPS:
            if hasattr(n, prop):
                parts.append(f"{prop}={getattr(n, prop)}")
        if getattr(n, "node_tree", None) is not None:
            parts.append(f"group={n.node_tree.get(ndstore.NODE_GROUP, n.node_tree.name)!r}")
            used.append(n.node_tree)
        lines.append("  " + " ".join(str(p) for p in parts))
        for i, s in enumerate(n.inputs):
            if s.enabled and not s.is_linked and not s.hide_value:
                value = _value(s)
                if value is not None:
                    lines.append(f"    in {i} {s.name!r} = {value}")
    for link in tree.links:
        a, b = link.from_node, link.to_node
        lines.append(
            f"  link {names[a.name]}.{list(a.outputs).index(link.from_socket)} -> "
            f"{names[b.name]}.{list(b.inputs).index(link.to_socket)}"
        )
    if tree.animation_data is not None:
        for fcurve in tree.animation_data.drivers:
            for v in fcurve.driver.variables:
                t = v.targets[0]
                node_path = fcurve.data_path
                for name, short in names.items():
                    node_path = node_path.replace(f'nodes["{name}"]', f"{short}")
                target = t.id.name if t.id is not None else None
                source = f"{t.id_type} {target!r}" if v.type != "CONTEXT_PROP" else t.context_property
                lines.append(f"  driver {node_path}[{fcurve.array_index}] <- {source} {t.data_path}")
    for sub in used:
        if sub.name not in seen:
            lines.extend(dump(sub, seen).splitlines())
    return "\n".join(lines)


def content_hash(tree):
    """A short hash of :func:`dump`: the version of a group is its content."""
    return hashlib.sha256(dump(tree).encode()).hexdigest()[:16]
