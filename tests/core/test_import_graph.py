"""The Blender layer's packages form layers, not loops: the graph of imports between the modules of
``operators/``, imports inside functions included, has no cycle, and no module imports from a
package of a higher layer or from another package of its own layer (so the bake and live shading
never import each other; docs/ARCHITECTURE.md, "Layers"). A cycle only works while some import sits
inside a function, and breaks when someone moves it."""

import ast
import pathlib

OPERATORS = pathlib.Path(__file__).resolve().parents[2] / "operators"
LAYERS = (
    {"data"},  # what Codim keeps in Blender's data, and the facts every package reads
    {"nodes"},  # the node builder and Codim's node groups, the settings that drive them
    {"view"},  # the n-D View
    {"live", "bake"},  # live shading; the bake (neither imports the other)
    {"pipeline", "ui"},  # the command line and export hooks; settings, panel, operators
)
"""Each package of operators/ by layer, lowest first: a module imports from its own package or from
a package of a lower layer."""


def resolve(node, package):
    """The modules ("package.module") an ``ImportFrom`` node inside ``package`` names, or ()."""
    if node.level == 1:
        base = package
    elif node.level == 2:
        base = None
    else:
        return ()
    parts = (node.module or "").split(".") if node.module else []
    if base is None:  # from ..pkg import mod / from ..pkg.mod import name
        if not parts:
            return ()
        base, parts = parts[0], parts[1:]
    if parts:
        return (f"{base}.{parts[0]}",)
    return tuple(f"{base}.{alias.name}" for alias in node.names)


def imports_of(source, package, modules):
    """The modules of ``operators`` (names in ``modules``) that ``source``, a module of ``package``,
    imports anywhere in its body."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            found.update(resolve(node, package))
    return found & modules


def import_graph(folder):
    """{"package.module": the modules it imports} for every module of every package of ``folder``."""
    paths = {f"{p.parent.name}.{p.stem}": p for p in folder.glob("*/*.py") if p.stem != "__init__"}
    return {name: imports_of(path.read_text(), name.split(".")[0], set(paths)) for name, path in paths.items()}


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


def crossings(graph):
    """The imports that go up a layer or sideways to another package of the same layer."""
    layer = {name: index for index, names in enumerate(LAYERS) for name in names}
    wrong = []
    for name, imported in graph.items():
        package = name.split(".")[0]
        for other in imported:
            target = other.split(".")[0]
            if target != package and layer[target] >= layer[package]:
                wrong.append(f"{name} -> {other}")
    return wrong


def test_operators_import_graph_has_no_cycle():
    cycle = find_cycle(import_graph(OPERATORS))
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_every_package_has_a_layer_and_imports_none_above_or_beside_it():
    graph = import_graph(OPERATORS)
    packages = {p.name for p in OPERATORS.iterdir() if (p / "__init__.py").exists()}
    assert packages == set().union(*LAYERS), "place new packages in LAYERS (and in docs/ARCHITECTURE.md)"
    assert not list(OPERATORS.glob("[!_]*.py")), "operators/ holds packages; a module goes into one"
    assert not crossings(graph), f"imports from a higher layer or a sibling package: {crossings(graph)}"


def test_cycle_check_sees_a_cycle_through_a_function_level_import():
    a = "from . import b\n"
    b = "def f():\n    from . import c\n"
    c = "from .a import x\n"
    modules = {"p.a", "p.b", "p.c"}
    graph = {f"p.{name}": imports_of(src, "p", modules) for name, src in (("a", a), ("b", b), ("c", c))}
    assert find_cycle(graph) == ["p.a", "p.b", "p.c", "p.a"]
    graph["p.c"] = set()
    assert find_cycle(graph) is None


def test_crossings_see_the_bake_importing_live_switch():
    source = "def f():\n    from ..live import live_switch\n"
    graph = {"bake.gather": imports_of(source, "bake", {"live.live_switch"}), "live.live_switch": set()}
    assert graph["bake.gather"] == {"live.live_switch"}
    assert crossings(graph) == ["bake.gather -> live.live_switch"]
