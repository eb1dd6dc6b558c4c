"""Height fields fitted to scattered data: thin-plate spline and IDW, duplicate merging, refused inputs."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import UTM, grid_points, plane_height
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from foldmesh.errors import SurfaceError
from foldmesh.surface import fit_height, merge_duplicates
from foldmesh.surface.interpolate import GLOBAL_LIMIT, fit_field


def _wavy(uv):
    return 80 * np.sin(uv[:, 0] / 300) + 50 * np.cos(uv[:, 1] / 250)


def _bowl(uv):
    return ((uv[:, 0] - 500) ** 2 + (uv[:, 1] - 500) ** 2) / 1000


def _scattered(n, seed=0, size=1000.0):
    return np.random.default_rng(seed).random((n, 2)) * size


@pytest.mark.parametrize("n", [300, GLOBAL_LIMIT + 400], ids=["global", "local"])
def test_tps_without_smoothing_interpolates_the_data(n):
    uv = _scattered(n)
    w = _wavy(uv)
    field = fit_height(uv, w)
    # The data span 130 m of height; the fit passes through them to rounding.
    assert np.abs(field(uv) - w).max() < 1e-9


@pytest.mark.parametrize("n", [300, GLOBAL_LIMIT + 400], ids=["global", "local"])
def test_tps_reproduces_a_plane_everywhere_including_far_outside_the_data(n):
    """A thin-plate spline contains the linear polynomials: a plane is fitted exactly, also far from the data."""
    uv = _scattered(n)
    field = fit_height(uv, plane_height(uv))
    query = np.random.default_rng(1).random((500, 2)) * 3000 - 1000  # up to a data width beyond every side
    assert np.abs(field(query) - plane_height(query)).max() < 1e-8


def test_far_from_large_data_the_field_is_the_global_spline_and_blends_continuously():
    """Above GLOBAL_LIMIT points: the local spline near the data, the thinned global one beyond 8 spacings (to the
    bit: the local spline is not evaluated there), a smooth blend between, whatever the batch of queries."""
    uv = _scattered(GLOBAL_LIMIT + 400)
    field = fit_height(uv, _wavy(uv))
    far = np.array([[-400.0, 500.0], [1500.0, -300.0], [2000.0, 2000.0]])
    glob = field._global((far - field.center) / field.scale) * field.scale
    np.testing.assert_array_equal(field(far), glob)
    # Along a ray leaving the data, the field is continuous through the blend (0.1 m steps of a 130 m relief).
    ray = np.column_stack([np.linspace(900.0, 1300.0, 4001), np.full(4001, 500.0)])
    jumps = np.abs(np.diff(field(ray)))
    assert jumps.max() < 0.05
    # One query at a time or all together: the same values to rounding (near, blended and far points in a batch).
    mixed = np.vstack([uv[:3], ray[::500], far])
    np.testing.assert_allclose(np.concatenate([field(p[None]) for p in mixed]), field(mixed), rtol=0, atol=1e-9)


def test_tps_error_on_a_quadratic_is_small_and_shrinks_with_the_spacing():
    """Not exact (a quadratic has bending energy); measured: 0.035 at spacing 53, 3e-4 at 26 (values up to 320)."""
    query = np.random.default_rng(1).random((2000, 2)) * 800 + 100
    errors = []
    for cells in (20, 40):
        uv = grid_points(cells, cells, spacing=1000.0 / (cells - 1))
        field = fit_height(uv, _bowl(uv))
        errors.append(np.abs(field(query) - _bowl(query)).max())
    assert errors[0] < 0.1
    assert errors[1] < errors[0] / 20  # better than second order in the spacing


def test_smoothing_trades_exactness_for_a_flatter_fit():
    uv = _scattered(300)
    w = _wavy(uv) + np.random.default_rng(2).normal(0, 5, len(uv))
    exact, smooth = fit_height(uv, w), fit_height(uv, w, smoothing=1e-3)
    assert np.abs(exact(uv) - w).max() < 1e-9
    residual = np.abs(smooth(uv) - w)
    assert residual.max() > 1.0  # it no longer passes through the noise ...
    rms = lambda v: float(np.sqrt(np.mean(v**2)))  # noqa: E731
    assert rms(smooth(uv) - _wavy(uv)) < rms(w - _wavy(uv))  # ... and is nearer the truth than the data


def test_a_translated_parameter_plane_gives_the_same_heights():
    """The fit works in coordinates centred and scaled by the data, so UTM-sized coordinates lose nothing."""
    uv = _scattered(300)
    w = _wavy(uv)
    query = _scattered(200, seed=3, size=1200.0) - 100
    here = fit_height(uv, w)(query)
    there = fit_height(uv + np.asarray(UTM[:2]), w)(query + np.asarray(UTM[:2]))
    assert np.abs(here - there).max() < 1e-6


def test_idw_is_exact_at_the_data():
    uv = _scattered(300)
    w = _wavy(uv)
    assert np.abs(fit_height(uv, w, method="idw")(uv) - w).max() < 1e-12


def test_idw_weights_by_inverse_squared_distance():
    """At (0.25, 0) the data at distances 1/4, 3/4 and sqrt(17)/4 weigh 16, 16/9 and 16/17: the value is 17/179."""
    uv = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]) * 400.0  # scaled: the weights only depend on ratios
    field = fit_height(uv, np.array([0.0, 1.0, 0.0]), method="idw")
    assert field(np.array([[100.0, 0.0]]))[0] == pytest.approx(17 / 179, rel=1e-12)


@settings(max_examples=30, deadline=None)
@given(arrays(np.float64, 40, elements=st.floats(-1e3, 1e3)), st.integers(0, 2**16))
def test_idw_stays_within_the_data_range(w, seed):
    """IDW is a convex combination of data values, wherever it is evaluated."""
    uv = _scattered(len(w), seed=seed)
    field = fit_height(uv, w, method="idw")
    query = np.random.default_rng(seed + 1).random((300, 2)) * 3000 - 1000
    values = field(query)
    span = max(float(np.ptp(w)), 1.0)
    assert values.min() >= w.min() - 1e-12 * span and values.max() <= w.max() + 1e-12 * span


def test_distance_to_data_is_the_nearest_data_distance():
    uv = grid_points(11, 11, spacing=100.0)
    field = fit_height(uv, plane_height(uv))
    assert np.abs(field.distance_to_data(uv)).max() < 1e-9
    query = np.array([[30.0, 40.0], [1000.0 + 300.0, 1000.0 + 400.0], [-60.0, 500.0]])
    assert field.distance_to_data(query) == pytest.approx([50.0, 500.0, 60.0], rel=1e-12)


def test_merge_duplicates_counts_clusters_and_their_spread():
    uv = grid_points(10, 10, spacing=10.0)
    w = plane_height(uv)
    # Five exact duplicates 3 m higher (two surveys), and one near duplicate 0.4 away, 1 m lower.
    uv_all = np.vstack([uv, uv[:5], uv[50] + [0.4, 0.0]])
    w_all = np.concatenate([w, w[:5] + 3.0, [w[50] - 1.0]])
    merged_uv, merged_w, info = merge_duplicates(uv_all, w_all, radius=1.0)
    assert info == {"merged": 6, "max_spread": pytest.approx(3.0)}
    assert len(merged_uv) == len(merged_w) == 100
    # Each cluster becomes its mean.
    i = np.argmin(np.linalg.norm(merged_uv - uv[0], axis=1))
    assert merged_uv[i] == pytest.approx(uv[0]) and merged_w[i] == pytest.approx(w[0] + 1.5)
    j = np.argmin(np.linalg.norm(merged_uv - uv[50], axis=1))
    assert merged_uv[j] == pytest.approx(uv[50] + [0.2, 0.0]) and merged_w[j] == pytest.approx(w[50] - 0.5)


def test_merge_duplicates_is_transitive_and_radius_zero_merges_nothing():
    uv = np.array([[0.0, 0.0], [0.6, 0.0], [1.2, 0.0], [5.0, 5.0]])
    w = np.array([0.0, 1.0, 2.0, 9.0])
    _, merged_w, info = merge_duplicates(uv, w, radius=1.0)  # 0 and 2 are 1.2 apart, joined through 1
    assert info == {"merged": 2, "max_spread": 2.0}
    assert sorted(merged_w.tolist()) == [1.0, 9.0]
    same_uv, same_w, none = merge_duplicates(uv, w, radius=0.0)
    assert none == {"merged": 0, "max_spread": 0.0}
    assert np.array_equal(same_uv, uv) and np.array_equal(same_w, w)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 60), st.floats(0.0, 0.2), st.integers(0, 2**16))
def test_merge_duplicates_agrees_with_clusters_found_by_brute_force(n, radius, seed):
    """Clusters are the connected components of 'closer than the radius'; each becomes its mean."""
    from scipy.sparse.csgraph import connected_components

    rng = np.random.default_rng(seed)
    uv = rng.random((n, 2))
    w = rng.normal(size=n)
    merged_uv, merged_w, info = merge_duplicates(uv, w, radius=radius)
    close = np.linalg.norm(uv[:, None] - uv[None], axis=2) <= radius if radius > 0 else np.eye(n, dtype=bool)
    k, labels = connected_components(close, directed=False)
    assert len(merged_uv) == len(merged_w) == k and info["merged"] == n - k
    means = np.array([[*uv[labels == c].mean(axis=0), w[labels == c].mean()] for c in range(k)])
    got = np.column_stack([merged_uv, merged_w])
    order = lambda a: a[np.lexsort(a.T[::-1])]  # noqa: E731
    assert np.allclose(order(got), order(means), rtol=0, atol=1e-12)
    spread = max(float(np.ptp(w[labels == c])) for c in range(k))
    assert info["max_spread"] == pytest.approx(spread, abs=1e-12)


def test_too_few_points_is_a_surface_error_naming_the_surface():
    uv = np.array([[0.0, 0.0], [1.0, 0.0]])
    with pytest.raises(SurfaceError, match=r"surface 'top'.*2 distinct points.*at least 3"):
        fit_height(uv, np.zeros(2), name="top")


def test_collinear_points_are_a_surface_error():
    t = np.linspace(0, 1000, 30)
    uv = np.column_stack([t, 0.5 * t + 7])
    with pytest.raises(SurfaceError, match=r"surface 'fault'.*collinear.*two directions"):
        fit_height(uv, np.zeros(30), name="fault")


def test_an_unknown_method_lists_the_choices():
    uv = _scattered(20)
    with pytest.raises(SurfaceError, match=r"'kriging'.*\['tps', 'idw'\]"):
        fit_height(uv, np.zeros(20), method="kriging")


def test_vector_fields_interpolate_points_and_keep_utm_precision():
    """``fit_field`` fits (n, 3) values (a mapped sheet's lift): exact at the data; centring keeps UTM digits."""
    uv = _scattered(300)
    xyz = np.column_stack([uv[:, 0] * 0.9, uv[:, 1] + 0.2 * uv[:, 0], _wavy(uv)]) + np.asarray(UTM)
    field = fit_field(uv, xyz, centre_values=True)
    assert field(uv).shape == (300, 3)
    assert np.abs(field(uv) - xyz).max() < 1e-6  # micrometres at coordinates of 1e7
    # Each component is its own spline: a linear map is reproduced exactly, far outside the data too.
    query = np.random.default_rng(4).random((200, 2)) * 3000 - 1000
    linear = np.column_stack([uv[:, 0] * 0.9, uv[:, 1] + 0.2 * uv[:, 0], plane_height(uv)]) + np.asarray(UTM)
    expected = np.column_stack([query[:, 0] * 0.9, query[:, 1] + 0.2 * query[:, 0], plane_height(query)])
    assert np.abs(fit_field(uv, linear, centre_values=True)(query) - np.asarray(UTM) - expected).max() < 1e-6


def test_a_height_field_and_a_one_column_field_agree():
    uv = _scattered(200)
    w = _wavy(uv)
    query = _scattered(100, seed=5)
    assert fit_height(uv, w)(query) == pytest.approx(fit_field(uv, w)(query), abs=1e-12)
    assert fit_field(uv, w[:, None])(query)[:, 0] == pytest.approx(fit_height(uv, w)(query), abs=1e-9)
