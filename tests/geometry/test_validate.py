"""Validation at the public edge of the geometry kernels: every error names the argument and says what to pass."""

from __future__ import annotations

import numpy as np
import pytest

from foldmesh.errors import InputError
from foldmesh.geometry.validate import as_chain, as_fixed, as_length, as_points


# --- as_points -----------------------------------------------------------------------------------


def test_as_points_returns_a_float_copy():
    given = [[1, 2], [3, 4]]
    array = as_points(given, "uv")
    assert array.dtype == float and array.tolist() == [[1.0, 2.0], [3.0, 4.0]]
    source = np.array([[1.0, 2.0, 3.0]])
    copy = as_points(source, "xyz", dims=(3,))
    copy[0, 0] = 9.0
    assert source[0, 0] == 1.0  # the caller's array is never modified through the result


@pytest.mark.parametrize("value, message", [
    ([["a", "b"]], r"^corners must be a numeric array of shape \(n, 2\); cannot convert it"),
    ([[1.0, 2.0], [3.0]], r"^corners must be a numeric array of shape \(n, 2\); cannot convert it"),
    ([1.0, 2.0], r"^corners must have shape \(n, 2\), got \(2,\); pass one point per row"),
    ([[1.0, 2.0, 3.0]], r"^corners must have shape \(n, 2\), got \(1, 3\)"),
    ([[0.0, 1.0], [np.nan, 2.0], [np.inf, 0.0]], r"^corners has 2 rows with NaN or infinite coordinates"),
])
def test_as_points_errors_name_the_argument(value, message):
    with pytest.raises(InputError, match=message):
        as_points(value, "corners")


def test_as_points_lists_every_accepted_width():
    with pytest.raises(InputError, match=r"^loop_xyz must have shape \(n, 2 or 3\), got \(4, 4\)"):
        as_points(np.zeros((4, 4)), "loop_xyz", dims=(2, 3))
    assert as_points(np.zeros((4, 3)), "loop_xyz", dims=(2, 3)).shape == (4, 3)


# --- as_chain ------------------------------------------------------------------------------------


def test_as_chain_needs_three_vertices_for_a_loop_and_two_for_a_polyline():
    with pytest.raises(InputError, match="^ring must have at least 3 vertices to form a loop, got 2"):
        as_chain(np.zeros((2, 2)), "ring")
    with pytest.raises(InputError, match="^track must have at least 2 vertices to form a polyline, got 1"):
        as_chain(np.zeros((1, 3)), "track", dims=(3,), minimum=2)
    assert as_chain(np.zeros((2, 3)), "track", dims=(3,), minimum=2).shape == (2, 3)


def test_as_chain_checks_the_points_first():
    with pytest.raises(InputError, match=r"^ring has 1 rows with NaN"):
        as_chain([[0.0, 0.0], [1.0, 0.0], [np.nan, 1.0]], "ring")


# --- as_length -----------------------------------------------------------------------------------


@pytest.mark.parametrize("value", [0, -1.5, np.nan, np.inf, -np.inf])
def test_as_length_refuses_what_is_not_a_positive_finite_length(value):
    with pytest.raises(InputError, match=r"^spacing must be a positive finite length, got "):
        as_length(value, "spacing")


@pytest.mark.parametrize("value", ["long", None, [1.0, 2.0]])
def test_as_length_refuses_what_is_not_a_number(value):
    with pytest.raises(InputError, match=rf"^spacing must be a positive length, got {value!r}".replace("[", r"\[")):
        as_length(value, "spacing")


def test_as_length_accepts_numbers_as_floats():
    assert as_length(3, "spacing") == 3.0 and isinstance(as_length(3, "spacing"), float)
    assert as_length(np.float32(0.5), "spacing") == 0.5


# --- as_fixed ------------------------------------------------------------------------------------


def test_as_fixed_sorts_deduplicates_and_wraps_negative_indices():
    assert as_fixed([4, -1, 0, 4, 2], 5).tolist() == [0, 2, 4]
    assert as_fixed(np.array([-5, -4]), 5).tolist() == [0, 1]
    assert as_fixed(np.array([3], dtype=np.uint8), 5).dtype == np.int64


def test_as_fixed_of_nothing_is_an_empty_int_array():
    for value in (None, [], np.zeros(0)):
        out = as_fixed(value, 5)
        assert out.shape == (0,) and out.dtype == np.int64


@pytest.mark.parametrize("value, message", [
    ([0.5, 1.0], r"^fixed must be a 1D array of integer vertex indices, got dtype float64 and shape \(2,\)"),
    ([[0, 1]], r"^fixed must be a 1D array of integer vertex indices, got dtype int64 and shape \(1, 2\)"),
    ([True, False], r"^fixed must be a 1D array of integer vertex indices, got dtype bool"),
    ([0, 5], r"^fixed indices must lie in 0\.\.4, got values from 0 to 5"),
    ([-6, 1], r"^fixed indices must lie in 0\.\.4, got values from -6 to 1"),
])
def test_as_fixed_errors_name_the_argument_and_the_range(value, message):
    with pytest.raises(InputError, match=message):
        as_fixed(value, 5)
