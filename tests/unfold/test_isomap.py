"""Isomap unfolding: developable folds unroll isometrically, cross-limb edges are pruned, fold-over is measured."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.linalg import orthogonal_procrustes

from foldmesh.datasets.folds import Fold, isoclinal_fold, recumbent_fold
from foldmesh.errors import UnfoldError
from foldmesh.geometry.neighbors import neighbourhood, orient_normals, surface_graph
from foldmesh.unfold import isomap, landmark_mds, map_measures, parameterize

SPACING = 40.0


def _cloud(fold, *, noise=0.0, seed=0):
    points = fold.sample(int(fold.area / SPACING**2), noise=noise, seed=seed)
    return points, float(np.sqrt(fold.area / len(points)))


def _rigid_error(uv, truth):
    """Distances (n,) after the best rotation and translation of ``uv`` onto ``truth``; and whether it mirrored."""
    a, b = truth - truth.mean(axis=0), uv - uv.mean(axis=0)
    rotation, _ = orthogonal_procrustes(b, a)
    return np.linalg.norm(b @ rotation - a, axis=1), np.linalg.det(rotation) < 0


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(turn=st.floats(0.5, 1.0), hinge=st.floats(450.0, 800.0), heading=st.floats(-0.4, 0.4),
       seed=st.integers(0, 2**16))
def test_a_developable_fold_unrolls_isometrically(turn, hinge, heading, seed):
    """Any cylindrical fold, up to a recumbent one, maps onto its arc length and axis: lengths are kept.

    The hinge's tightest radius (``hinge / (1.5 turn)``) is at least 2.4 point spacings here.
    """
    fold = Fold("f", (0.0, 0.0), heading, (500.0, 500.0), turn * np.pi, hinge, (0.0, 800.0))
    points, spacing = _cloud(fold, seed=seed)
    result = isomap(points)
    assert result.mapped.all()
    truth = fold.intrinsic(points)
    error, _ = _rigid_error(result.uv, truth)
    assert np.median(error) < 0.15 * spacing
    assert error.max() < 0.5 * spacing
    i, j = result.graph.edges.T
    ratio = np.linalg.norm(result.uv[i] - result.uv[j], axis=1) / np.linalg.norm(truth[i] - truth[j], axis=1)
    assert np.percentile(ratio, [0.5, 99.5]) == pytest.approx([1.0, 1.0], abs=0.04)


def test_the_map_keeps_the_orientation_of_the_normals():
    fold = recumbent_fold()
    points, _ = _cloud(fold, noise=2.0, seed=1)
    result = isomap(points)
    measures = map_measures(points, result.uv, result.normals, tol=1e-6)
    assert measures["injective"] and measures["flipped_fraction"] == 0.0
    # Counter-clockwise in the map is counter-clockwise about the oriented normals, and these agree
    # (up to one global sign) with the true normals of both limbs.
    true = fold.normal_at(fold.intrinsic(points)[:, 0])
    agree = np.einsum("nd,nd->n", result.normals, true)
    assert min(np.mean(agree > 0), np.mean(agree < 0)) == 0.0


def test_noisy_recumbent_fold_matches_its_arc_length_coordinates():
    fold = recumbent_fold()
    points, spacing = _cloud(fold, noise=4.0, seed=2)
    result = isomap(points)
    error, _ = _rigid_error(result.uv, fold.intrinsic(points))
    assert np.median(error) < 0.25 * spacing
    assert result.stats["residual"] < 0.05


def test_cross_limb_edges_are_pruned():
    """Limbs three spacings apart: a 30-neighbour graph reaches across; the pruned graph never does."""
    fold = isoclinal_fold(separation=120.0, limb=600.0, y_range=(0.0, 700.0))
    points, spacing = _cloud(fold, seed=4)
    hood = neighbourhood(points, k=30)
    truth = fold.intrinsic(points)

    def worst(graph):
        i, j = graph.edges.T
        return np.max(np.linalg.norm(truth[i] - truth[j], axis=1) / np.linalg.norm(points[i] - points[j], axis=1))

    everything = surface_graph(points, hood, k=30, max_normal_angle=90.0, max_tilt=90.0, max_length=np.inf)
    pruned = surface_graph(points, hood, k=30)
    assert worst(everything) > 2.0  # an edge across the limbs: short in space, long along the surface
    assert worst(pruned) < 1.2
    assert pruned.pruned["tilt"] > 0 and everything.aligned_fraction > 0.01


def test_agrees_with_scikit_learn_isomap_and_is_closer_to_the_truth():
    from sklearn.manifold import Isomap

    fold = recumbent_fold(limb=900.0, hinge=600.0, y_range=(0.0, 800.0))
    points, spacing = _cloud(fold, seed=5)
    truth = fold.intrinsic(points)
    ours, _ = _rigid_error(isomap(points).uv, truth)
    reference = Isomap(n_neighbors=10, n_components=2).fit_transform(points)
    theirs, _ = _rigid_error(reference, truth)
    # Both unroll the fold (no limb lands on the other) ...
    assert np.median(theirs) < 1.5 * spacing
    # ... and the refined landmark map is the more faithful of the two.
    assert np.median(ours) < np.median(theirs)


def test_landmark_mds_recovers_a_planar_configuration_from_exact_distances():
    rng = np.random.default_rng(0)
    plane = rng.random((500, 2)) * [300.0, 100.0]
    landmarks = np.arange(0, 500, 10)
    distances = np.linalg.norm(plane[landmarks][:, None] - plane[None], axis=2)
    error, _ = _rigid_error(landmark_mds(distances, landmarks), plane)
    assert error.max() < 1e-8 * 300


def test_a_graph_that_falls_apart_is_an_unfold_error_naming_the_surface():
    fold = recumbent_fold(limb=500.0, hinge=400.0, y_range=(0.0, 500.0))
    points, _ = _cloud(fold)
    two = np.vstack([points, points + [0.0, 5000.0, 0.0]])
    with pytest.raises(UnfoldError, match="surface 'twins'.*falls apart into 2 pieces"):
        isomap(two, name="twins")


def test_isolated_outliers_are_left_out_of_the_map():
    fold = recumbent_fold(limb=500.0, hinge=400.0, y_range=(0.0, 500.0))
    points, _ = _cloud(fold)
    lonely = np.vstack([points, [[0.0, 250.0, 3000.0]]])
    result = isomap(lonely)
    assert not result.mapped[-1] and result.mapped[:-1].all()
    assert np.isnan(result.uv[-1]).all()


def test_parameterize_offers_isomap_beside_pca():
    fold = recumbent_fold(limb=500.0, hinge=400.0, y_range=(0.0, 500.0))
    points, spacing = _cloud(fold)
    frame, uv = parameterize(points, method="isomap")
    error, _ = _rigid_error(uv, fold.intrinsic(points))
    assert np.median(error) < 0.25 * spacing
    with pytest.raises(UnfoldError, match=r"\['pca', 'isomap'\]"):
        parameterize(points, method="lle")


def test_the_projection_of_a_recumbent_fold_folds_over_and_its_unfolding_does_not():
    fold = recumbent_fold()
    points, _ = _cloud(fold, noise=2.0, seed=6)
    hood = neighbourhood(points)
    normals = orient_normals(hood.normals, surface_graph(points, hood))
    _, projected = parameterize(points, method="pca")
    folded = map_measures(points, projected, normals, tol=1e-6)
    assert not folded["injective"]
    assert folded["flipped_fraction"] > 0.3 and folded["long_edge_fraction"] > 0.3
    # A gently curved horizon projects one-to-one.
    rng = np.random.default_rng(0)
    xy = rng.random((2000, 2)) * 1000
    horizon = np.column_stack([xy, 50 * np.sin(xy[:, 0] / 200)])
    hood = neighbourhood(horizon)
    flat = map_measures(horizon, xy, orient_normals(hood.normals, surface_graph(horizon, hood)), tol=1e-6)
    assert flat["injective"] and flat["flipped_fraction"] == 0.0 and flat["self_intersections"] == 0
