"""The 3D angular-gap boundary of raw clouds: closed, ordered, within two spacings of the truth, at hinges too."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import distance_to_polylines
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from foldmesh.boundary import angular_gap_loop, angular_gaps
from foldmesh.datasets.folds import isoclinal_fold, recumbent_fold, upright_fold
from foldmesh.errors import InputError, SurfaceError
from foldmesh.geometry.segments import segment_crossings

SPACING = 40.0


def _cloud(fold, *, noise=0.0, seed=0, jitter=1.0):
    points = fold.sample(int(fold.area / SPACING**2), noise=noise, seed=seed, jitter=jitter)
    return points, float(np.sqrt(fold.area / len(points)))


def _crosses_itself(loop_2d: np.ndarray) -> bool:
    segs = np.stack([loop_2d, np.roll(loop_2d, -1, axis=0)], axis=1)
    hits = segment_crossings(segs, segs, eps=1e-9)
    gap = np.abs(hits[:, 0] - hits[:, 1])
    return bool(np.any((gap > 1) & (gap < len(loop_2d) - 1)))


def _check_loop(fold, points, loop, spacing, *, within=2.0):
    assert loop.dtype == np.int64 and loop.ndim == 1
    assert len(np.unique(loop)) == len(loop), "a vertex repeats"
    p = points[loop]
    # Closed: no step of the loop, the closing one included, jumps far.
    steps = np.linalg.norm(p - np.roll(p, -1, axis=0), axis=1)
    assert steps.max() < 4 * spacing
    # Both ways within `within` spacings of the true boundary.
    truth = fold.boundary(spacing / 4)
    assert distance_to_polylines(truth, [p]).max() < within * spacing
    assert distance_to_polylines(p, [truth]).max() < within * spacing
    # Simple in the fold's own (unrolled) coordinates: it does not cross itself anywhere, nor jump limbs.
    intrinsic = fold.intrinsic(p)
    assert not _crosses_itself(intrinsic)
    assert np.linalg.norm(intrinsic - np.roll(intrinsic, -1, axis=0), axis=1).max() < 4 * spacing


@pytest.mark.parametrize("make, noise", [(upright_fold, 2.0), (recumbent_fold, 0.0), (recumbent_fold, 4.0),
                                         (isoclinal_fold, 0.0)], ids=["upright-noisy", "recumbent", "recumbent-noisy",
                                                                      "isoclinal"])
def test_the_loop_is_closed_and_within_two_spacings_of_the_true_boundary(make, noise):
    fold = make()
    points, spacing = _cloud(fold, noise=noise, seed=3)
    _check_loop(fold, points, angular_gap_loop(points, name=fold.name), spacing)


def test_uniformly_random_clouds_give_a_loop_within_three_spacings():
    # Independent random points leave gaps of two spacings and more along the edge.
    fold = recumbent_fold()
    points, spacing = _cloud(fold, noise=2.0, seed=5, jitter=None)
    _check_loop(fold, points, angular_gap_loop(points), spacing, within=3.0)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**16), noise=st.floats(0.0, 4.0), jitter=st.floats(0.3, 1.0),
       separation=st.floats(150.0, 300.0))
def test_isoclinal_loops_follow_the_hinge_for_any_sampling(seed, noise, jitter, separation):
    """Limbs about four to eight spacings apart: the loop goes round the hinge, never across the limbs.

    (At three spacings -- a hinge 1.3 spacings tight -- the parametrized case above passes, but some
    samplings give no loop, or one that doubles back inside the hinge; the pipeline then falls back to
    the alpha shape of the unfolded map, see ``foldmesh.surface.routing``.)
    """
    fold = isoclinal_fold(separation=separation, limb=600.0, y_range=(0.0, 700.0))
    points, spacing = _cloud(fold, noise=noise, seed=seed, jitter=jitter)
    _check_loop(fold, points, angular_gap_loop(points), spacing)


def test_doubled_points_and_a_shuffled_order_give_the_same_boundary():
    fold = upright_fold()
    points, spacing = _cloud(fold, noise=1.0, seed=1)
    rng = np.random.default_rng(0)
    doubled = np.vstack([points, points[:300] + 1e-3 * rng.standard_normal((300, 3))])
    order = rng.permutation(len(doubled))
    loop = order[angular_gap_loop(doubled[order])]
    _check_loop(fold, doubled, loop, spacing)
    # Each doubled pair contributes at most one vertex: no zero-length steps.
    steps = np.linalg.norm(doubled[loop] - np.roll(doubled[loop], -1, axis=0), axis=1)
    assert steps.min() > 0.1 * spacing


def test_interior_points_have_small_gaps_and_edge_points_half_a_turn():
    fold = recumbent_fold()
    points, spacing = _cloud(fold, seed=2)
    gaps, outward = angular_gaps(points)
    st_ = fold.intrinsic(points)
    (y0, y1), length = fold.y_range, fold.length
    depth = np.minimum.reduce([st_[:, 0], length - st_[:, 0], st_[:, 1] - y0, y1 - st_[:, 1]])
    assert np.mean(gaps[depth > 2 * spacing] > 90) < 0.002
    # On an edge, more than three spacings from a corner.
    straight = (depth < 0.3 * spacing) & (np.maximum(np.minimum(st_[:, 0], length - st_[:, 0]),
                                                     np.minimum(st_[:, 1] - y0, y1 - st_[:, 1])) > 3 * spacing)
    assert np.median(gaps[straight]) == pytest.approx(180, abs=25)
    # The outward direction points away from the sheet: across the nearest edge, within the tangent plane.
    on_y0 = straight & (st_[:, 1] - y0 < 0.3 * spacing)
    assert np.median(outward[on_y0, 1]) < -0.9


def test_a_closed_surface_has_no_boundary():
    rng = np.random.default_rng(0)
    sphere = rng.standard_normal((3000, 3))
    sphere /= np.linalg.norm(sphere, axis=1, keepdims=True)
    with pytest.raises(SurfaceError, match="surface 'ball'.*no boundary"):
        angular_gap_loop(sphere * 500.0, name="ball")


def test_bad_input_is_refused_with_the_reason():
    with pytest.raises(InputError, match=r"shape \(n, 3\)"):
        angular_gap_loop(np.zeros((20, 2)))
    with pytest.raises(SurfaceError, match="at least 8 points"):
        angular_gap_loop(np.random.default_rng(0).random((5, 3)), name="tiny")
    with pytest.raises(SurfaceError, match="max_gap"):
        angular_gap_loop(np.random.default_rng(0).random((50, 3)), max_gap=400)
