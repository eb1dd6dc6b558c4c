"""Seeded random depth fields: deterministic, Gaussian covariance of the requested sigma and length, smooth."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.geometry.random_field import depth_field, field_seed


def test_the_same_seed_gives_the_same_field_and_another_seed_another():
    xy = np.random.default_rng(0).random((500, 2)) * 1000.0
    a = depth_field(xy, sigma=10.0, correlation_length=200.0, seed=field_seed(3, 1, "Top"))
    b = depth_field(xy, sigma=10.0, correlation_length=200.0, seed=field_seed(3, 1, "Top"))
    np.testing.assert_array_equal(a, b)
    for other in (field_seed(3, 2, "Top"), field_seed(4, 1, "Top"), field_seed(3, 1, "Base")):
        assert np.abs(depth_field(xy, sigma=10.0, correlation_length=200.0, seed=other) - a).max() > 1.0


def test_values_do_not_depend_on_how_many_points_are_evaluated_at_once():
    xy = np.random.default_rng(1).random((20_000, 2)) * 5000.0  # more than one evaluation block
    whole = depth_field(xy, sigma=5.0, correlation_length=300.0, seed=7)
    np.testing.assert_array_equal(whole[123:4567], depth_field(xy[123:4567], sigma=5.0, correlation_length=300.0,
                                                              seed=7))


def test_ensemble_has_the_gaussian_covariance():
    # Over many seeds: variance sigma^2 at a point, correlation exp(-r^2 / 2 l^2) at distance r.
    sigma, length = 4.0, 250.0
    distances = np.array([0.0, 0.5, 1.0, 2.0]) * length
    xy = np.column_stack([distances, np.zeros_like(distances)]) + [1234.0, 567.0]
    values = np.array([depth_field(xy, sigma=sigma, correlation_length=length, seed=s) for s in range(3000)])
    assert abs(values[:, 0].std() / sigma - 1.0) < 0.05
    correlation = [np.corrcoef(values[:, 0], values[:, k])[0, 1] for k in range(1, 4)]
    np.testing.assert_allclose(correlation, np.exp(-0.5 * (distances[1:] / length) ** 2), atol=0.05)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31), st.floats(10.0, 1e4), st.floats(0.1, 100.0))
def test_the_field_is_smooth_at_the_scale_of_its_correlation_length(seed, length, sigma):
    # The slope of one realization is normal with standard deviation sigma / l (-C''(0) of the covariance):
    # a step of 1e-3 l changes the field by about 1e-3 sigma, never by 8 standard deviations of that.
    start = np.random.default_rng(seed).random(2) * 10 * length
    xy = start + np.outer(np.arange(50), [1e-3 * length, 0.0])
    values = depth_field(xy, sigma=sigma, correlation_length=length, seed=seed)
    bound = 8 * sigma / length * (1e-3 * length)
    assert np.abs(np.diff(values)).max() <= bound
