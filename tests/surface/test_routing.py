"""Per-surface routing: PCA plane + alpha shape for projection-compatible clouds, Isomap for folded ones."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import plane_cloud, sphere_cap

from foldmesh.boundary import loop_area
from foldmesh.datasets import recumbent_fold, upright_fold
from foldmesh.errors import FoldmeshError, UnfoldError
from foldmesh.surface.routing import MIN_MEASURED, PLANARITY_LIMIT, choose, planar_loop
from foldmesh.tol import Tolerance
from foldmesh.unfold import parameterize


def _choose(points, **options):
    return choose(points, tol=Tolerance.from_points(points), **options)


@pytest.fixture(scope="module")
def recumbent():
    """The recumbent fold of foldmesh.datasets: planar by its ratio, but its projection folds over."""
    return recumbent_fold().sample(1500, seed=0)


def test_a_plane_goes_to_pca_and_alpha_shape():
    decision = _choose(plane_cloud(600, noise=2.0), name="top")
    assert decision["unfold"] == "pca" and decision["boundary"] == "alpha"
    assert decision["planarity_ratio"] < 0.01
    assert decision["projection"]["injective"] and decision["projection"]["flipped_fraction"] == 0.0
    assert "one-to-one" in decision["reason"]
    assert decision["requested"] == {"unfold": "auto", "boundary": "auto"}


def test_the_recumbent_fold_goes_to_isomap_because_its_projection_folds_over(recumbent):
    decision = _choose(recumbent, name="recumbent")
    assert decision["planarity_ratio"] < PLANARITY_LIMIT  # the ratio alone would say planar ...
    assert decision["unfold"] == "isomap" and decision["boundary"] == "angular_gap"  # ... the projection does not
    assert not decision["projection"]["injective"]
    assert decision["projection"]["flipped_fraction"] > 0.4 and decision["projection"]["long_edge_fraction"] > 0.5
    assert "folds over" in decision["reason"]


def test_a_non_planar_cloud_goes_to_isomap_by_its_ratio_without_testing_the_projection():
    cap = sphere_cap(2000, np.radians(120.0))  # s3/s2 = 0.71
    decision = _choose(cap)
    assert decision["unfold"] == "isomap" and decision["projection"] is None
    assert decision["planarity_ratio"] >= PLANARITY_LIMIT and "s3/s2" in decision["reason"]
    upright = _choose(upright_fold().sample(2000, seed=0))
    assert upright["unfold"] == "isomap" and upright["projection"] is None


def test_user_choices_are_respected(recumbent):
    plane = plane_cloud(600, noise=2.0)
    isomap = _choose(plane, unfold_method="isomap")
    assert isomap["unfold"] == "isomap" and isomap["boundary"] == "angular_gap" and isomap["projection"] is None
    assert isomap["reason"] == 'unfold = "isomap" in the model'
    convex = _choose(plane, boundary_method="convex")
    assert convex["unfold"] == "pca" and convex["boundary"] == "convex"
    both = _choose(recumbent, unfold_method="isomap", boundary_method="alpha")
    assert both["unfold"] == "isomap" and both["boundary"] == "alpha"
    assert both["requested"] == {"unfold": "isomap", "boundary": "alpha"}
    pca = _choose(plane, unfold_method="pca", boundary_method="angular_gap")
    assert pca["unfold"] == "pca" and pca["boundary"] == "angular_gap" and pca["projection"]["injective"]


def test_pca_asked_for_a_folded_cloud_is_an_error_naming_the_surface_and_the_way_out(recumbent):
    with pytest.raises(UnfoldError, match=r"surface 'recumbent': unfold = \"pca\".*folds over.*% of the data "
                                          r"triangles flipped.*use unfold = \"auto\" or \"isomap\""):
        _choose(recumbent, unfold_method="pca", name="recumbent")


def test_a_tiny_cloud_is_planar_by_fiat():
    points = plane_cloud(MIN_MEASURED - 1)
    decision = _choose(points)
    assert decision["unfold"] == "pca" and decision["projection"] is None and "too few" in decision["reason"]


@pytest.mark.parametrize("options, choices", [
    ({"unfold_method": "lle"}, r"\['auto', 'pca', 'isomap'\]"),
    ({"boundary_method": "concave"}, r"\['auto', 'convex', 'alpha', 'angular_gap'\]"),
])
def test_a_wrong_choice_is_an_error_listing_the_choices(options, choices):
    with pytest.raises(FoldmeshError, match=choices):
        _choose(plane_cloud(100), name="top", **options)


@pytest.mark.parametrize("method", ["convex", "alpha", "angular_gap"])
def test_planar_loops_are_counter_clockwise_indices_into_the_points(method):
    points = plane_cloud(800, noise=1.0, seed=3)
    _, uv = parameterize(points, method="pca")
    loop = planar_loop(method, uv, points, "top")
    assert loop.ndim == 1 and len(np.unique(loop)) == len(loop) >= 3
    assert loop.min() >= 0 and loop.max() < len(points)
    assert loop_area(uv[loop]) > 0
    hull = planar_loop("convex", uv, points, "top")
    # Every loop lies inside the convex hull; the hull of a uniformly filled square covers nearly all of it.
    assert loop_area(uv[loop]) <= loop_area(uv[hull]) * (1 + 1e-12)
    assert loop_area(uv[hull]) > 0.95 * 1e6


def test_the_alpha_shape_keeps_a_concave_bay_that_the_hull_closes():
    xy = plane_cloud(3000, seed=4)[:, :2]
    keep = ~((xy[:, 0] > 300) & (xy[:, 0] < 700) & (xy[:, 1] > 500))  # a bay cut from the top edge
    points = plane_cloud(3000, seed=4)[keep]
    _, uv = parameterize(points, method="pca")
    alpha, hull = planar_loop("alpha", uv, points, "bay"), planar_loop("convex", uv, points, "bay")
    bay = 400.0 * 500.0
    assert loop_area(uv[hull]) - loop_area(uv[alpha]) > 0.8 * bay
