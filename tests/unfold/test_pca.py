"""The best-fit plane: principal frame, planarity ratio, projection, fold-over of a projection."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import UTM, cap_planarity, plane_cloud, plane_normal, sphere_cap
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.datasets import recumbent_fold, upright_fold
from foldmesh.errors import UnfoldError
from foldmesh.surface import grid_mesh
from foldmesh.unfold import parameterize, pca_frame, planarity, projection_folds


def _check_frame(frame):
    axes = frame.axes
    assert axes @ axes.T == pytest.approx(np.eye(3), abs=1e-12)
    assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-12)  # right-handed: e1 x e2 = n
    assert np.cross(axes[0], axes[1]) == pytest.approx(axes[2], abs=1e-12)


def test_frame_of_a_tilted_plane():
    points = plane_cloud(500, noise=0.0)
    frame, s = pca_frame(points)
    _check_frame(frame)
    assert frame.origin == pytest.approx(points.mean(axis=0), rel=1e-14)
    assert frame.axes[2] == pytest.approx(plane_normal(), abs=1e-12)  # the plane's upward normal
    assert s[0] >= s[1] > 0 and s[2] < 1e-9 * s[1]
    local = frame.to_local(points)
    assert np.abs(local[:, 2]).max() < 1e-9  # on the plane
    assert frame.to_model(local) == pytest.approx(points, rel=1e-14)


@pytest.mark.parametrize("axis", [0, 1])
def test_a_vertical_plane_gets_a_normal_along_plus_x_then_plus_y(axis):
    rng = np.random.default_rng(0)
    points = rng.random((200, 3)) * [1000.0, 1000.0, 500.0]
    points[:, axis] = 42.0
    frame, _ = pca_frame(points)
    _check_frame(frame)
    expected = np.zeros(3)
    expected[axis] = 1.0
    assert frame.axes[2] == pytest.approx(expected, abs=1e-12)


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_frame_of_any_rotated_flat_cloud_is_orthonormal_right_handed_and_points_up(seed):
    rng = np.random.default_rng(seed)
    rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    points = (rng.normal(size=(300, 3)) * [100.0, 30.0, 0.5]) @ rotation.T + rng.normal(size=3) * 1e3
    frame, s = pca_frame(points)
    _check_frame(frame)
    assert s[0] >= s[1] >= s[2] >= 0
    assert frame.axes[2, 2] >= 0  # up (a horizontal normal is allowed by the tie rule only)
    assert abs(frame.axes[2] @ rotation[:, 2]) > 0.999  # the thin direction of the cloud


def test_utm_coordinates_give_the_same_frame():
    points = plane_cloud(300, noise=2.0)
    here, s_here = pca_frame(points)
    there, s_there = pca_frame(points + np.asarray(UTM))
    assert there.axes == pytest.approx(here.axes, abs=1e-9)
    assert s_there == pytest.approx(s_here, rel=1e-9)
    assert there.origin - np.asarray(UTM) == pytest.approx(here.origin, abs=1e-6)


def test_planarity_of_a_plane_is_zero_and_of_a_sphere_cap_its_closed_form():
    assert planarity(plane_cloud(400)) < 1e-12
    for degrees in (30.0, 60.0, 90.0, 120.0):
        half = np.radians(degrees)
        ratio = planarity(sphere_cap(20000, half, seed=1))
        # 0.18, 0.32, 0.5 (the hemisphere sits exactly on the routing limit), 0.71; sampling error about 1 %.
        assert ratio == pytest.approx(cap_planarity(half), rel=0.03)
    assert planarity(sphere_cap(20000, np.radians(60.0))) < 0.5 < planarity(sphere_cap(20000, np.radians(120.0)))


def test_planarity_is_independent_of_scale_and_position():
    cap = sphere_cap(3000, np.radians(70.0))
    assert planarity(cap * 1e-3 + np.asarray(UTM)) == pytest.approx(planarity(cap), rel=1e-6)


def test_parameterize_pca_is_the_orthogonal_projection():
    points = plane_cloud(300, noise=5.0)
    frame, uv = parameterize(points, method="pca")
    assert uv == pytest.approx(frame.to_local(points)[:, :2], abs=1e-9)
    # An orthonormal frame: squared 3D distances split exactly into the in-plane part and the height part.
    w = frame.to_local(points)[:, 2]
    d3 = np.sum((points[1:] - points[:-1]) ** 2, axis=1)
    d2 = np.sum((uv[1:] - uv[:-1]) ** 2, axis=1)
    assert d3 - d2 == pytest.approx(np.diff(w) ** 2, abs=1e-6)
    assert np.abs(w).max() < 6 * 5.0  # the noise, not a tilt: the plane was found


def test_parameterize_rejects_an_unknown_method_listing_the_choices():
    with pytest.raises(UnfoldError, match=r"'lle'.*\['pca', 'isomap'\]"):
        parameterize(plane_cloud(50), method="lle")


def test_projection_folds_is_zero_for_a_flat_grid_and_half_for_a_grid_folded_in_two():
    uv, triangles = grid_mesh(np.array([-1.0, 0.0]), np.array([1.0, 1.0]), 0.1)
    assert projection_folds(uv, triangles) == 0.0
    assert projection_folds(uv[:, ::-1].copy(), triangles) == 0.0  # all reversed is consistent, not a fold
    folded = np.column_stack([np.abs(uv[:, 0]), uv[:, 1]])  # the left half laid over the right half
    assert projection_folds(folded, triangles) == 0.5
    quarter = np.column_stack([np.maximum(uv[:, 0], -0.5 - (uv[:, 0] + 0.5)), uv[:, 1]])  # fold at u = -0.5
    assert projection_folds(quarter, triangles) == 0.25


def test_projection_folds_ignores_degenerate_triangles_within_tol():
    uv = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [2.0, 0.0], [3.0, 0.0], [2.5, -1e-9]])
    flat = np.array([[0, 1, 2], [1, 3, 4]])  # the second has zero area: neither orientation
    assert projection_folds(uv, flat) == 0.0
    assert projection_folds(uv, flat[:, [0, 2, 1]]) == 0.0
    sliver = np.array([[0, 1, 2], [3, 4, 5]])  # the second turns the other way by a signed area of 5e-10
    assert projection_folds(uv, sliver) == 0.5
    assert projection_folds(uv, sliver, tol=1e-9) == 0.0


@pytest.mark.parametrize("fold, expected", [(recumbent_fold(), 0.5), (upright_fold(), (0.45, 0.5))])
def test_pca_projection_of_a_triangulated_fold_folds_over(fold, expected):
    """Triangulated in its intrinsic coordinates (consistently oriented), projected onto its PCA plane."""
    st_uv, triangles = grid_mesh(np.array([0.0, fold.y_range[0]]), np.array([fold.length, fold.y_range[1]]), 50.0)
    points = fold.at(st_uv[:, 0], st_uv[:, 1])
    assert projection_folds(st_uv, triangles) == 0.0
    _, uv = parameterize(points, method="pca")
    share = projection_folds(uv, triangles)
    if isinstance(expected, tuple):
        assert expected[0] <= share <= expected[1]
    else:
        assert share == expected  # the limbs mirror each other: exactly half the triangles turn over
