"""The Blender layer's modules form layers, not loops: the graph of imports between the modules of
``operators/``, imports inside functions included, has no cycle, and no module imports one of a
higher layer (docs/ARCHITECTURE.md, "Layers"). A cycle only works while some import sits inside a
function, and breaks when someone moves it."""

import ast
import pathlib

OPERATORS = pathlib.Path(__file__).resolve().parents[2] / "operators"
LAYERS = (
    {"ndstore", "handlers", "modifier_inputs", "node_builder"},  # saved keys; handlers; modifier inputs; nodes
    {"objects", "ndview", "shading_nodes", "view_nodes", "settings"},  # what an object is, its n-D view; the live
    # node trees; where the material settings live
    {"quality", "materials", "scene_data", "subject", "bake_cache", "shown"},  # notes, material, lights, what is lit,
    # cache, the colours Live shows kept in the data
    {"live_shading", "checks"},  # live shading (never through the bake); what a bake refuses
    {"gather", "bake_write"},  # what a bake lights; writing its colours
    {"bake"},  # the bake and its operators
    {"auto_rebake", "plain_render", "cli", "export"},  # Auto Re-Bake and animation; what a Blender without
    # Codim renders right; the command line; export hooks
    {"panel", "properties", "add", "fur"},  # the user interface: panels, settings, operators
)
"""Each module of operators/ by layer, lowest first: a module imports from its own layer or lower."""


def imports_of(source, modules):
    """The sibling modules (names in ``modules``) that ``source`` imports anywhere in its body."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                found.add(node.module.split(".")[0])
            else:
                found |= {alias.name for alias in node.names}
    return found & modules


def import_graph(folder):
    """{module: the sibling modules it imports} for every module of ``folder``."""
    paths = {p.stem: p for p in folder.glob("*.py") if p.stem != "__init__"}
    return {name: imports_of(path.read_text(), set(paths)) for name, path in paths.items()}


def find_cycle(graph):
    """One import cycle as a list of modules (first == last), or None."""
    state = {}

    def visit(node, path):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state:
                cycle = visit(nxt, path + [nxt])
                if cycle:
                    return cycle
        state[node] = "done"
        return None

    for start in sorted(graph):
        if start not in state:
            cycle = visit(start, [start])
            if cycle:
                return cycle
    return None


def test_operators_import_graph_has_no_cycle():
    cycle = find_cycle(import_graph(OPERATORS))
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_every_module_has_a_layer_and_imports_none_above_it():
    graph = import_graph(OPERATORS)
    layer = {name: index for index, names in enumerate(LAYERS) for name in names}
    assert set(graph) == set(layer), "place new modules in LAYERS (and in docs/ARCHITECTURE.md)"
    upward = [
        f"{name} -> {other}" for name, imported in graph.items() for other in imported if layer[other] > layer[name]
    ]
    assert not upward, f"imports from a higher layer: {upward}"


def test_cycle_check_sees_a_cycle_through_a_function_level_import():
    a = "from . import b\n"
    b = "def f():\n    from . import c\n"
    c = "from .a import x\n"
    graph = {name: imports_of(src, {"a", "b", "c"}) for name, src in (("a", a), ("b", b), ("c", c))}
    assert find_cycle(graph) == ["a", "b", "c", "a"]
    graph["c"] = set()
    assert find_cycle(graph) is None
