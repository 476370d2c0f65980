"""The builder interface (``codim_addon.builder``): the numpy backend implements every operation
with the interface's parameters, and the model's description calls nothing else. (The node
builder is held to it in tests/blender/test_node_builder.py.)"""

import ast
import pathlib

from codim_addon import builder
from codim_addon.numpy_builder import NumpyBuilder

ENGINE = pathlib.Path(builder.__file__).parent


def _calls_on_the_builder(path):
    """The names of the methods ``path`` calls on its builder, ``b``."""
    tree = ast.parse(path.read_text())
    return {
        node.func.attr
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and isinstance(node.func.value, ast.Name)
        and node.func.value.id == "b"
    }


def test_the_numpy_backend_implements_the_interface():
    assert builder.mismatches(NumpyBuilder) == []


def test_a_backend_that_lacks_an_operation_or_names_a_parameter_otherwise_is_told():
    class Lacking(NumpyBuilder):
        def select(self, condition, false, true):
            return super().select(condition, true, false)

    Lacking.cross = None
    found = builder.mismatches(Lacking)
    assert found[0].startswith("Lacking.select(self, condition, false, true) is not Builder.select")
    assert found[1] == "Lacking has no cross"
    assert len(found) == 2


def test_the_description_calls_only_the_interface():
    for module in ("equations.py", "nd_equations.py"):
        called = _calls_on_the_builder(ENGINE / module)
        assert called, module
        assert called <= set(builder.OPERATIONS), (module, called - set(builder.OPERATIONS))
