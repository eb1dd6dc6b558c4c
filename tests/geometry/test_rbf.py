"""The compiled thin-plate splines (neighbour-limited and global) against scipy's RBFInterpolator, and their exact
properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import RBFInterpolator

from foldmesh.geometry import rbf
from foldmesh.geometry.rbf import GlobalThinPlate, LocalThinPlate


def _cloud(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    y = rng.random((n, 2))
    return y, np.sin(4 * y[:, 0]) * np.cos(3 * y[:, 1]) + 0.05 * rng.standard_normal(n)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(40, 400), k=st.integers(4, 40),
       smoothing=st.sampled_from([0.0, 1e-6, 1e-3, 0.1]))
def test_same_values_as_scipy(seed, n, k, smoothing):
    y, d = _cloud(seed, n)
    x = np.random.default_rng(seed + 1).random((300, 2)) * 1.4 - 0.2  # inside and beyond the data
    ours = LocalThinPlate(y, d, smoothing=smoothing, neighbors=k)(x)
    theirs = RBFInterpolator(y, d, kernel="thin_plate_spline", smoothing=smoothing, neighbors=k)(x)
    assert ours.shape == theirs.shape == (300,)
    # The same systems solved by LU with partial pivoting: round-off, amplified by the system's condition.
    assert np.max(np.abs(ours - theirs)) <= 1e-8 * max(np.max(np.abs(theirs)), 1.0)


def test_vector_values_keep_their_shape_and_match_scipy():
    y, d = _cloud(3, 500)
    values = np.column_stack([d, 2 * d + 1, y[:, 0] - y[:, 1]])
    x = np.random.default_rng(4).random((200, 2))
    ours = LocalThinPlate(y, values, smoothing=0.0, neighbors=16)(x)
    theirs = RBFInterpolator(y, values, kernel="thin_plate_spline", neighbors=16)(x)
    assert ours.shape == (200, 3)
    assert np.max(np.abs(ours - theirs)) <= 1e-9


def test_interpolates_the_data_and_reproduces_planes_exactly():
    y, d = _cloud(5, 600)
    spline = LocalThinPlate(y, d, smoothing=0.0, neighbors=32)
    assert np.max(np.abs(spline(y) - d)) <= 1e-9
    plane = 2.0 - 0.5 * y[:, 0] + 3.0 * y[:, 1]
    x = np.random.default_rng(6).random((500, 2)) * 3 - 1  # far outside too: the polynomial part carries it
    exact = 2.0 - 0.5 * x[:, 0] + 3.0 * x[:, 1]
    assert np.max(np.abs(LocalThinPlate(y, plane, smoothing=0.0, neighbors=32)(x) - exact)) <= 1e-9


def test_smoothing_pulls_away_from_noisy_data():
    y, d = _cloud(7, 800)
    exact = LocalThinPlate(y, d, smoothing=0.0, neighbors=32)(y)
    smooth = LocalThinPlate(y, d, smoothing=1.0, neighbors=32)(y)
    assert np.max(np.abs(exact - d)) <= 1e-9 < np.sqrt(np.mean((smooth - d) ** 2))


def test_collinear_neighbourhood_is_a_singular_system():
    y = np.vstack([np.column_stack([np.linspace(0, 1, 100), np.zeros(100)]), [[0.5, 1.0], [0.3, 2.0], [0.7, 1.5]]])
    with pytest.raises(np.linalg.LinAlgError, match="one line"):
        LocalThinPlate(y, y[:, 0] ** 2, smoothing=0.0, neighbors=32)(np.array([[0.1, 0.0]]))


def test_code_collisions_fall_back_to_comparing_rows(monkeypatch):
    y, d = _cloud(8, 300)
    x = np.random.default_rng(9).random((400, 2))
    expected = LocalThinPlate(y, d, smoothing=0.0, neighbors=12)(x)
    monkeypatch.setattr(rbf, "_row_codes", lambda index: np.zeros(len(index), dtype=np.uint64))
    assert np.array_equal(LocalThinPlate(y, d, smoothing=0.0, neighbors=12)(x), expected)


def test_empty_queries_and_more_neighbours_than_points():
    y, d = _cloud(10, 20)
    spline = LocalThinPlate(y, d, smoothing=0.0, neighbors=50)
    assert spline(np.zeros((0, 2))).shape == (0,)
    x = np.array([[0.5, 0.5]])
    theirs = RBFInterpolator(y, d, kernel="thin_plate_spline", neighbors=20)(x)
    assert np.allclose(spline(x), theirs, atol=1e-9)


# --- GlobalThinPlate ------------------------------------------------------------------------------


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 600), columns=st.sampled_from([0, 1, 3]),
       smoothing=st.sampled_from([0.0, 1e-6, 1e-3, 0.1]))
def test_global_spline_is_scipys(seed, n, columns, smoothing):
    """The same system solved by the same LAPACK call: the same coefficients, bit for bit; values to round-off."""
    y, d = _cloud(seed, n)
    values = d if columns == 0 else np.column_stack([d * (k + 1) + k for k in range(columns)])
    x = np.random.default_rng(seed + 1).random((250, 2)) * 3.0 - 1.0  # inside and far beyond the data
    ours = GlobalThinPlate(y, values, smoothing=smoothing)
    theirs = RBFInterpolator(y, values, kernel="thin_plate_spline", smoothing=smoothing)
    np.testing.assert_array_equal(ours.coeffs, theirs._coeffs)
    got, want = ours(x), theirs(x)
    assert got.shape == want.shape == (250,) + values.shape[1:]
    assert np.max(np.abs(got - want)) <= 1e-10 * max(np.max(np.abs(want)), 1.0)


def test_global_spline_interpolates_reproduces_planes_and_refuses_collinear_data():
    y, d = _cloud(5, 300)
    spline = GlobalThinPlate(y, d, smoothing=0.0)
    assert np.max(np.abs(spline(y) - d)) < 1e-9
    plane = 3.0 - 2.0 * y[:, 0] + 0.5 * y[:, 1]
    far = np.array([[-5.0, 7.0], [10.0, -3.0]])
    np.testing.assert_allclose(GlobalThinPlate(y, plane, smoothing=1e-3)(far), 3.0 - 2.0 * far[:, 0] + 0.5 * far[:, 1],
                               atol=1e-9)
    assert GlobalThinPlate(y, d, smoothing=0.0)(np.zeros((0, 2))).shape == (0,)
    line = np.column_stack([np.linspace(0, 1, 10), np.linspace(0, 2, 10)])
    with pytest.raises(np.linalg.LinAlgError):
        GlobalThinPlate(line, line[:, 0], smoothing=0.0)
