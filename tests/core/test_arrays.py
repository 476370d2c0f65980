"""The engine's one input-check style (codim_addon/arrays.py): every module reports a bad array or
number the same way, naming the argument, whichever function was called."""

import numpy as np
import pytest

from codim_addon import arrays, frames, fur, geometry, model, shading

NAN_ROW = np.array([[1.0, 0.0, 0.0], [np.nan, 0.0, 0.0]])


@pytest.mark.parametrize(
    "call",
    [
        lambda: model.diffuse(NAN_ROW, np.array([[[0.0, 1.0, 0.0]], [[0.0, 1.0, 0.0]]])),
        lambda: frames.tangent_frame(NAN_ROW[:, None, :]),
        lambda: fur.interpolate(NAN_ROW, [[0, 1, 1]], [0], [[1.0, 0.0, 0.0]]),
        lambda: fur.strand_points(NAN_ROW, NAN_ROW, [1.0, 1.0], 1),
    ],
    ids=["model", "frames", "fur.interpolate", "fur.strand_points"],
)
def test_a_non_finite_array_is_refused_in_one_wording(call):
    with pytest.raises(ValueError, match=r"^\w+.* contains non-finite values \(NaN or inf\) in 1 row\(s\)$"):
        call()


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: shading.Material(k_diffuse=-1.0), "Material.k_diffuse"),
        (lambda: geometry.torus3(R=-1.0), "R"),
        (lambda: fur.strand_lengths(3, 0.0), "length"),
        (lambda: fur.strand_directions(np.eye(3), blend=2.0), "blend"),
        (lambda: model.compensated_diffuse(0.5, float("nan")), "exponent p"),
        (lambda: geometry.satin_fibres(pole_gap=True), "pole_gap"),
    ],
    ids=["shading", "geometry", "fur.length", "fur.blend", "model", "bool"],
)
def test_a_bad_number_is_refused_in_one_wording(call, name):
    bounds = r"( [<>]=? \S+( and [<>]=? \S+)?)?"
    with pytest.raises(ValueError, match=rf"^{name} must be a finite real number{bounds}, got "):
        call()


def test_integers_and_arrays_one_wording():
    for call in (
        lambda: fur.strand_points(np.zeros((1, 3)), np.ones((1, 3)), [1.0], 0),
        lambda: fur.strand_points(np.zeros((1, 3)), np.ones((1, 3)), [1.0], True),  # a bool is no integer
        lambda: geometry.torus3(nu=2),
    ):
        with pytest.raises(ValueError, match=r"^\w+ must be an integer >= \d+, got "):
            call()
    with pytest.raises(ValueError, match=r"^values must be a 2-D array, got shape \(3,\)$"):
        fur.interpolate([1.0, 2.0, 3.0], [[0, 1, 2]], [0], [[1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"^l must be a real numeric array, got dtype <U1$"):
        arrays.real_array(["a"], "l")


def test_real_array_keeps_float32_and_converts_the_rest():
    a32 = np.ones(3, dtype=np.float32)
    assert arrays.real_array(a32, "a") is a32
    assert arrays.real_array([1, 2], "a").dtype == np.float64
    assert arrays.real_array(a32, "a", np.float64).dtype == np.float64
    assert arrays.real_number(3, "x", lo=0, lo_open=True) == 3.0
    assert arrays.integer(np.int64(4), "n", 1) == 4
