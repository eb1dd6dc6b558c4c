"""smoothing = "auto": generalized cross-validation picks the spline smoothing from the data's noise."""

from __future__ import annotations

import numpy as np
import pytest

from foldmesh.surface.interpolate import fit_field, fit_height
from foldmesh.surface.smoothing import GCV_POINTS, choose_smoothing

SIZE = 2000.0
SIGMA = 2.0


def _truth(xy: np.ndarray) -> np.ndarray:
    return -300.0 + 40.0 * np.sin(xy[:, 0] / 400.0) + 30.0 * np.cos(xy[:, 1] / 500.0) + 0.02 * xy[:, 0]


def _cloud(n: int, sigma: float, seed: int = 1):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * SIZE
    return xy, _truth(xy) + sigma * rng.standard_normal(n)


def _rms_error(height) -> float:
    grid = np.stack(np.meshgrid(np.linspace(100, SIZE - 100, 60), np.linspace(100, SIZE - 100, 60)), -1).reshape(-1, 2)
    return float(np.sqrt(np.mean((height(grid) - _truth(grid)) ** 2)))


@pytest.mark.parametrize("n", [800, 3 * GCV_POINTS])  # one global spline, and a cloud chosen on a subset
def test_auto_smoothing_of_noisy_data_is_closer_to_the_truth_than_half_the_noise(n):
    xy, z = _cloud(n, SIGMA)
    auto, exact = fit_height(xy, z, smoothing="auto"), fit_height(xy, z)
    assert auto.smoothing > 0
    assert _rms_error(auto) < 0.5 * SIGMA
    assert _rms_error(exact) > 0.8 * SIGMA  # interpolation copies the noise


@pytest.mark.parametrize("n", [800, 3 * GCV_POINTS])
def test_auto_smoothing_of_exact_data_is_interpolation(n):
    xy, z = _cloud(n, 0.0)
    auto, exact = fit_height(xy, z, smoothing="auto"), fit_height(xy, z)
    assert auto.smoothing == 0.0
    grid = np.random.default_rng(5).random((2000, 2)) * SIZE
    diagonal = np.hypot(SIZE, SIZE)
    assert np.abs(auto(grid) - exact(grid)).max() <= 1e-6 * diagonal


def test_the_noise_estimate_is_the_noise():
    xy, z = _cloud(800, SIGMA)
    scale = float(np.ptp(xy, axis=0).max())
    _, info = choose_smoothing((xy - xy.mean(axis=0)) / scale, z / scale)
    assert info["noise"] * scale == pytest.approx(SIGMA, rel=0.15)


def test_vector_values_share_one_smoothing_and_it_is_translation_free():
    xy, z = _cloud(600, SIGMA)
    points = np.column_stack([xy, z])
    field = fit_field(xy, points, smoothing="auto", centre_values=True)
    moved = fit_field(xy + 5e5, points + [5e5, 7e6, 0.0], smoothing="auto", centre_values=True)
    assert field.smoothing > 0 and moved.smoothing == pytest.approx(field.smoothing, rel=1e-9)


def test_idw_does_not_smooth():
    xy, z = _cloud(300, SIGMA)
    assert fit_height(xy, z, method="idw", smoothing="auto").smoothing == 0.0
