"""Fold-over measures of a 2D map: flipped triangles, long edges, self-intersections of the lifted mesh."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import grid_points

from foldmesh.datasets import isoclinal_fold, recumbent_fold
from foldmesh.unfold import map_measures, parameterize
from foldmesh.unfold.injectivity import FLIP_LIMIT, LONG_LIMIT

TOL = 1e-7
UP = np.array([0.0, 0.0, 1.0])


def _flat_grid(nx=21, ny=11, spacing=10.0):
    """Grid points on z = 0 mapped by the identity: Delaunay gives 2 (nx-1)(ny-1) right triangles."""
    uv = grid_points(nx, ny, spacing=spacing)
    return np.column_stack([uv, np.zeros(len(uv))]), uv, np.tile(UP, (len(uv), 1))


def test_the_identity_map_of_a_plane_is_injective():
    points, uv, normals = _flat_grid()
    m = map_measures(points, uv, normals, tol=TOL, aligned_fraction=0.125)
    assert m == {"triangles": 400, "flipped_fraction": 0.0, "long_edge_fraction": 0.0, "self_intersections": 0,
                 "aligned_edge_fraction": 0.125, "injective": True}


def test_a_patch_turned_over_counts_its_triangles_as_flipped():
    """Normals reversed on the columns x <= 40: the 4 cell columns there (80 triangles) and, in the column of
    cells across x = 40..50, the one triangle of each cell with two corners on the reversed side (10)."""
    points, uv, normals = _flat_grid()
    normals[uv[:, 0] <= 40.0] *= -1
    m = map_measures(points, uv, normals, tol=TOL)
    assert m["triangles"] == 400
    assert m["flipped_fraction"] == 90 / 400  # min(flipped, kept) over all oriented triangles
    assert m["long_edge_fraction"] == 0.0 and m["self_intersections"] == 0
    assert not m["injective"] and m["flipped_fraction"] > FLIP_LIMIT


def test_two_distant_strips_mapped_side_by_side_have_long_edges():
    """Columns x >= 110 moved 500 up: the 10 cells between x = 100 and 110 join points 500 apart."""
    points, uv, normals = _flat_grid()
    points[uv[:, 0] >= 110.0, 2] += 500.0
    m = map_measures(points, uv, normals, tol=TOL)
    assert m["long_edge_fraction"] == 20 / 400
    assert m["flipped_fraction"] == 0.0  # seen from above, the bridging triangles still face up
    assert not m["injective"] and m["long_edge_fraction"] > LONG_LIMIT


@pytest.fixture(scope="module")
def isoclinal():
    """An isoclinal fold (limbs 60 apart) on a 10 m grid of its exact intrinsic coordinates."""
    fold = isoclinal_fold(separation=60.0, limb=400.0, y_range=(0.0, 300.0))
    st_uv = grid_points(int(fold.length // 10) + 1, 31, spacing=10.0)
    return fold, fold.at(st_uv[:, 0], st_uv[:, 1]), st_uv, fold.normal_at(st_uv[:, 0])


def test_the_exact_unfolding_of_a_fold_is_injective_and_its_projection_is_not(isoclinal):
    fold, points, st_uv, normals = isoclinal
    unfolded = map_measures(points, st_uv, normals, tol=TOL)
    assert unfolded["injective"] and unfolded["flipped_fraction"] == 0.0 and unfolded["long_edge_fraction"] == 0.0
    _, projected_uv = parameterize(points, method="pca")
    projected = map_measures(points, projected_uv, normals, tol=TOL)
    assert not projected["injective"]
    # The two limbs overlap in the projection: triangles joining them have long edges, and about half turn over.
    assert projected["long_edge_fraction"] > 0.3 and 0.3 < projected["flipped_fraction"] <= 0.5


@pytest.mark.parametrize("depth, crossing", [(40.0, False), (100.0, True)])
def test_a_dent_through_the_other_limb_is_a_self_intersection(isoclinal, depth, crossing):
    """The upper limb pushed down by a smooth dent: 40 m stays above the lower limb 60 m below, 100 m goes through.

    The map and the normals are unchanged, so only the self-intersection measure can tell.
    """
    fold, points, st_uv, normals = isoclinal
    upper = st_uv[:, 0] > fold.limbs[0] + fold.hinge
    centre = np.array([fold.length - 150.0, 150.0])
    dented = points.copy()
    dented[upper, 2] -= depth * np.exp(-np.sum((st_uv[upper] - centre) ** 2, axis=1) / (2 * 50.0**2))
    m = map_measures(dented, st_uv, normals, tol=TOL)
    assert m["flipped_fraction"] == 0.0 and m["long_edge_fraction"] == 0.0
    assert (m["self_intersections"] > 0) == crossing
    assert m["injective"] == (not crossing)


def test_recumbent_fold_projection_folds_over():
    fold = recumbent_fold(limb=900.0, hinge=600.0, y_range=(0.0, 900.0))
    points = fold.sample(1500, seed=0)
    normals = fold.normal_at(fold.intrinsic(points)[:, 0])
    assert map_measures(points, fold.intrinsic(points), normals, tol=TOL)["injective"]
    _, uv = parameterize(points, method="pca")
    m = map_measures(points, uv, normals, tol=TOL)
    assert not m["injective"] and m["flipped_fraction"] > 0.4 and m["long_edge_fraction"] > 0.5


def test_large_clouds_are_measured_on_a_seeded_subset():
    rng = np.random.default_rng(0)
    uv = rng.random((3000, 2)) * 1000
    points = np.column_stack([uv, 0.1 * uv[:, 0]])
    normals = np.tile(np.array([-0.1, 0.0, 1.0]) / np.sqrt(1.01), (3000, 1))
    first = map_measures(points, uv, normals, tol=TOL, max_points=500)
    assert first == map_measures(points, uv, normals, tol=TOL, max_points=500)  # the same subset every time
    assert 0 < first["triangles"] <= 2 * 500 and first["injective"]
    assert map_measures(points, uv, normals, tol=TOL)["triangles"] > 4 * first["triangles"]


def test_a_map_onto_a_line_is_not_injective():
    t = np.linspace(0.0, 1.0, 30)
    points = np.column_stack([t, t**2, np.zeros(30)])
    uv = np.column_stack([t, 2 * t])  # all points collinear in the map
    m = map_measures(points, uv, np.tile(UP, (30, 1)), tol=TOL)
    assert m["triangles"] == 0 and m["injective"] is False
