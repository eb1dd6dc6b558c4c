"""A folded map continued beyond its data: exact along a fold axis and down straight limbs, smooth, seamless."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.datasets.folds import recumbent_fold
from foldmesh.surface.continuation import continue_map
from foldmesh.surface.mapped import fit_map

LENGTH = 100.0


@pytest.fixture(scope="module")
def fold_map():
    """A recumbent fold's lift fitted on a jittered cloud in its exact intrinsic coordinates (s, y)."""
    fold = replace(recumbent_fold(y_range=(0.0, 1000.0)), wobble=0.0)  # straight limbs: exact continuations
    rng = np.random.default_rng(0)
    s, y = np.meshgrid(np.arange(10.0, fold.length, 25.0), np.arange(10.0, 1000.0, 25.0), indexing="ij")
    uv = np.column_stack([s.ravel(), y.ravel()]) + rng.uniform(-8, 8, (s.size, 2))
    lift = fit_map(uv, fold.at(uv[:, 0], uv[:, 1]))
    (s0, s1), (y0, y1) = (uv[:, 0].min(), uv[:, 0].max()), (uv[:, 1].min(), uv[:, 1].max())
    region = np.array([[s0, y0], [s1, y0], [s1, y1], [s0, y1]])
    return fold, lift, region, continue_map(lift, region, LENGTH)


def test_a_cylindrical_fold_continues_along_its_axis(fold_map):
    """600 past the data along the fold axis -- across the hinge too -- the continued map stays on the fold."""
    fold, lift, region, continued = fold_map
    s = np.linspace(region[0, 0] + 200, region[1, 0] - 200, 200)
    for y in (region[2, 1] + 600.0, region[0, 1] - 600.0):
        uv = np.column_stack([s, np.full_like(s, y)])
        error = np.linalg.norm(continued(uv) - fold.at(s, uv[:, 1]), axis=1)
        assert error.max() <= 0.005 * 600.0
        # The spline alone relaxes towards a plane out there: the fold opens up.
        assert np.linalg.norm(lift(uv) - fold.at(s, uv[:, 1]), axis=1).max() > 10 * error.max()


def test_straight_limbs_continue_straight(fold_map):
    fold, _, region, continued = fold_map
    y = np.linspace(region[0, 1] + 100, region[2, 1] - 100, 50)
    for s in (region[0, 0] - 500.0, region[1, 0] + 500.0):
        uv = np.column_stack([np.full_like(y, s), y])
        # The limbs are straight: continued, they stay on the lines through their ends.
        end = region[0, 0] if s < region[0, 0] else region[1, 0]
        sign = -1.0 if s < region[0, 0] else 1.0
        start, tangent = fold.at(np.full_like(y, end), y), fold.at(np.full_like(y, end + sign), y) - fold.at(np.full_like(y, end), y)
        exact = start + tangent * abs(s - end)
        assert np.linalg.norm(continued(uv) - exact, axis=1).max() <= 0.01 * 500.0


@settings(max_examples=30, deadline=None)
@given(st.floats(0.05, 0.95), st.floats(0.0, 2 * np.pi))
def test_the_continuation_has_no_seam(fold_map, where, angle):
    """Along any ray leaving the data the map is continuous: no step between neighbouring samples."""
    fold, _, region, continued = fold_map
    centre = region.mean(axis=0)
    size = region.max(axis=0) - region.min(axis=0)
    start = region.min(axis=0) + np.array([where, where]) * size
    direction = np.array([np.cos(angle), np.sin(angle)])
    t = np.arange(0.0, 3000.0, 5.0)
    xyz = continued(start + t[:, None] * direction)
    steps = np.linalg.norm(np.diff(xyz, axis=0), axis=1)
    # Each 5 step moves the lifted point by about 5 (an isometric map), never by a jump.
    assert steps.max() <= 3 * 5.0, (centre, steps.max())
