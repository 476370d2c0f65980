# SPDX-License-Identifier: GPL-3.0-or-later
"""Where a node tree's nodes sit, so it reads left to right like the sum it computes: each node in
the column of its depth (the longest chain of links from the group's input; the group's output last,
right of everything), each column top to bottom by Frame and then creation order, so every Frame is
a horizontal band. The node builder lays out every group it fills (``node_builder.fill``); the text
dump (``text.dump``) leaves locations out, so a layout change rebuilds no saved group."""


def layout(tree, dx=220.0, dy=170.0):
    """Place the nodes left to right by their depth (the longest chain of links from the group's
    input), each column top to bottom by Frame and then creation order, so every Frame is a band."""
    nodes = [n for n in tree.nodes if n.bl_idname != "NodeFrame"]
    inputs = {n.name: [] for n in nodes}
    for link in tree.links:
        inputs[link.to_node.name].append(link.from_node.name)
    depth = {}

    def column(name, seen=()):
        if name not in depth:
            depth[name] = 1 + max((column(f, (*seen, name)) for f in inputs[name] if f not in seen), default=-1)
        return depth[name]

    for n in nodes:
        column(n.name)
    last = max(depth.values(), default=0)
    for n in nodes:
        if n.bl_idname == "NodeGroupOutput":
            depth[n.name] = last + 1
    frames = [n.name for n in tree.nodes if n.bl_idname == "NodeFrame"]
    order = {n.name: i for i, n in enumerate(nodes)}

    def band(n):
        return frames.index(n.parent.name) + 1 if n.parent is not None else 0

    rows = {}
    for n in sorted(nodes, key=lambda n: (depth[n.name], band(n), order[n.name])):
        row = rows.get(depth[n.name], 0)
        rows[depth[n.name]] = row + 1
        n.location = (dx * depth[n.name], -dy * row)
