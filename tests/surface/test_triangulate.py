"""Constrained Delaunay triangulation in the parameter plane: constraints kept whole, size and angle bounds."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ring_segments, signed_areas, star_polygon, unique_edges
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.errors import SurfaceError
from foldmesh.geometry.resample import subdivide_loop
from foldmesh.surface import grid_mesh, triangulate
from foldmesh.surface.triangulate import max_area_for
from foldmesh.tol import Tolerance

SQUARE = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0], [0.0, 1000.0]])


def _angles(uv, triangles):
    """All three angles (m, 3) of every triangle, degrees."""
    p = uv[triangles]
    out = []
    for k in range(3):
        u, v = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        cos = np.einsum("ij,ij->i", u, v) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
        out.append(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    return np.column_stack(out)


def _has_edges(triangles, segments):
    have = {tuple(e) for e in unique_edges(triangles).tolist()}
    return np.array([tuple(sorted(s)) in have for s in segments.tolist()])


def _square_with_line(length, *, nodes=11):
    """The square's outline subdivided at ``length`` plus an open interior polyline of ``nodes`` nodes."""
    outline = subdivide_loop(SQUARE, length)
    n = len(outline)
    x = np.linspace(100.0, 900.0, nodes)
    line = np.column_stack([x, 300.0 + 0.3 * x])
    chain = np.column_stack([np.arange(n, n + nodes - 1), np.arange(n + 1, n + nodes)])
    return np.vstack([outline, line]), np.vstack([ring_segments(0, n), chain])


def test_max_area_is_that_of_the_equilateral_triangle():
    assert max_area_for(2.0) == pytest.approx(np.sqrt(3.0))
    assert max_area_for(100.0) == pytest.approx(np.sqrt(3.0) / 4 * 1e4, rel=1e-15)


def test_every_constraint_is_an_edge_and_the_input_vertices_come_first_unchanged():
    points, segments = _square_with_line(100.0)
    uv, triangles = triangulate(points, segments, length=100.0)
    assert np.array_equal(uv[: len(points)], points)
    assert _has_edges(triangles, segments).all()
    areas = signed_areas(uv, triangles)
    assert areas.min() > 0  # counter-clockwise, none degenerate
    assert areas.sum() == pytest.approx(1e6, rel=1e-12)  # the square, exactly covered
    assert np.all(np.isin(np.arange(len(uv)), triangles))  # no stray vertex


@pytest.mark.parametrize("min_angle", [20.0, 30.0])
@pytest.mark.parametrize("length", [100.0, 200.0])
def test_area_bound_and_minimum_angle_hold_when_constraints_are_no_longer_than_the_length(length, min_angle):
    """Constraints are never split, so the bounds are Triangle's promise once they are sampled at ``length``."""
    points, segments = _square_with_line(length, nodes=int(np.ceil(836.0 / length)) + 1)  # the line is 835.2 long
    assert np.linalg.norm(points[segments[:, 0]] - points[segments[:, 1]], axis=1).max() <= length
    uv, triangles = triangulate(points, segments, length=length, min_angle=min_angle)
    assert signed_areas(uv, triangles).max() <= max_area_for(length) * (1 + 1e-12)
    assert _angles(uv, triangles).min() >= min_angle - 1e-9


def test_a_long_constraint_is_kept_as_one_edge_with_no_steiner_point_on_it():
    """Triangle's ``YY``: a 600 m constraint in a mesh of 50 m triangles stays one edge, and no vertex lands on it."""
    outline = subdivide_loop(SQUARE, 50.0)
    n = len(outline)
    points = np.vstack([outline, [[200.0, 500.0], [800.0, 500.0]]])
    segments = np.vstack([ring_segments(0, n), [[n, n + 1]]])
    uv, triangles = triangulate(points, segments, length=50.0)
    assert _has_edges(triangles, segments).all()
    a, b = points[segments[:, 0]], points[segments[:, 1]]
    steiner = uv[len(points):]
    d = b - a
    t = np.clip(np.einsum("psk,sk->ps", steiner[:, None, :] - a[None], d) / np.einsum("sk,sk->s", d, d), 0.0, 1.0)
    distance = np.linalg.norm(a[None] + t[..., None] * d[None] - steiner[:, None, :], axis=2)
    assert distance.min() > 1.0  # metres: nothing on (or within a metre of) any constraint
    assert len(steiner) > 100  # the interior was refined


def test_a_hole_is_left_empty():
    outline = subdivide_loop(SQUARE, 100.0)
    hole = subdivide_loop(np.array([[300.0, 300.0], [300.0, 600.0], [600.0, 600.0], [600.0, 300.0]]), 100.0)
    points = np.vstack([outline, hole])
    segments = np.vstack([ring_segments(0, len(outline)), ring_segments(len(outline), len(hole))])
    uv, triangles = triangulate(points, segments, length=100.0, holes=np.array([[450.0, 450.0]]))
    assert signed_areas(uv, triangles).sum() == pytest.approx(1e6 - 9e4, rel=1e-12)
    centroids = uv[triangles].mean(axis=1)
    assert not np.any(np.all((centroids > 300) & (centroids < 600), axis=1))
    assert _has_edges(triangles, segments).all()


def test_crossing_constraints_are_a_surface_error_naming_the_place():
    points, segments = _square_with_line(100.0)
    n = len(points)
    points = np.vstack([points, [[500.0, 100.0], [500.0, 900.0]]])  # crosses the line at (500, 450)
    segments = np.vstack([segments, [[n, n + 1]]])
    with pytest.raises(SurfaceError, match=r"surface 'H': 1 constraint edge\(s\) could not be kept.*\[500\.0, 500\.0\]"
                                           r".*cross"):
        triangulate(points, segments, length=100.0, name="H")


def test_snapping_removes_last_bit_noise():
    """With ``snap``, input that differs in the last bits gives the same triangles; the input vertices stay as given."""
    points, segments = _square_with_line(100.0)
    snap = Tolerance(scale=1500.0).quantize
    noisy = points * (1 + 2e-16 * np.random.default_rng(0).choice([-1, 1], points.shape))
    assert not np.array_equal(noisy, points)
    uv_a, tri_a = triangulate(points, segments, length=100.0, snap=snap)
    uv_b, tri_b = triangulate(noisy, segments, length=100.0, snap=snap)
    assert np.array_equal(tri_a, tri_b)
    assert np.array_equal(uv_a[len(points):], uv_b[len(points):])
    assert np.array_equal(uv_b[: len(points)], noisy)


@st.composite
def star_polygons(draw):
    """Star-shaped polygons around the origin: 4 to 12 vertices, angular gaps within a factor 2 of each other."""
    k = draw(st.integers(4, 12))
    gaps = np.array(draw(st.lists(st.floats(1.0, 2.0), min_size=k, max_size=k)))
    start = draw(st.floats(0.0, 2 * np.pi))
    angles = start + 2 * np.pi * np.cumsum(gaps) / gaps.sum()  # every gap below pi: the origin is inside
    radii = draw(st.lists(st.floats(0.5, 1.0), min_size=k, max_size=k))
    return star_polygon(radii, np.mod(angles, 2 * np.pi))


@settings(max_examples=40, deadline=None)
@given(star_polygons(), st.floats(0.08, 0.4), st.sampled_from([20.0, 28.0]))
def test_random_simple_polygons_keep_every_boundary_edge_and_their_area(polygon, length, min_angle):
    outline = subdivide_loop(polygon, length)
    segments = ring_segments(0, len(outline))
    uv, triangles = triangulate(outline, segments, length=length, min_angle=min_angle)
    assert np.array_equal(uv[: len(outline)], outline)
    assert _has_edges(triangles, segments).all()
    areas = signed_areas(uv, triangles)
    x, y = outline[:, 0], outline[:, 1]
    shoelace = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    assert areas.min() > 0 and areas.sum() == pytest.approx(shoelace, rel=1e-9)
    assert areas.max() <= max_area_for(length) * (1 + 1e-12)
    # Every boundary edge is used by exactly one triangle, every other edge by two: one disc, no overlap.
    edges = np.sort(np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    keys, counts = np.unique(edges, axis=0, return_counts=True)
    boundary = {tuple(e) for e in np.sort(segments, axis=1).tolist()}
    on_boundary = np.array([tuple(e) in boundary for e in keys.tolist()])
    assert np.all(counts[on_boundary] == 1) and np.all(counts[~on_boundary] == 2)


def test_grid_mesh_covers_the_rectangle_with_counter_clockwise_cells():
    uv, triangles = grid_mesh(np.array([-10.0, 5.0]), np.array([290.0, 105.0]), 40.0)
    assert len(uv) == (8 + 1) * (3 + 1) and len(triangles) == 2 * 8 * 3  # ceil(300 / 40), ceil(100 / 40)
    areas = signed_areas(uv, triangles)
    assert areas.min() > 0 and areas.sum() == pytest.approx(300.0 * 100.0, rel=1e-12)
    assert uv.min(axis=0) == pytest.approx([-10.0, 5.0]) and uv.max(axis=0) == pytest.approx([290.0, 105.0])
    cell = np.linalg.norm(uv[triangles] - np.roll(uv[triangles], -1, axis=1), axis=2)
    assert cell.max() <= np.hypot(300 / 8, 100 / 3) * (1 + 1e-12)  # cells no larger than the spacing
