"""Ordered loops and polylines: area, point in loop, corners, resampling."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.boundary import corners, loop_area, points_in_loop, resample_loop, resample_polyline
from foldmesh.errors import InputError
from helpers import UTM as UTM_XYZ

UTM = np.array(UTM_XYZ[:2])  # (5.5e5, 7.8e6)


def regular_polygon(k, radius=1.0, phase=0.0):
    t = phase + 2 * np.pi * np.arange(k) / k
    return radius * np.column_stack([np.cos(t), np.sin(t)])


def densify(polygon, step):
    """The closed polygon with vertices added every ``step`` along its edges (its own vertices kept)."""
    polygon = np.asarray(polygon, float)
    pieces = []
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
        m = max(1, int(round(np.linalg.norm(b - a) / step)))
        pieces.append(a + (np.arange(m) / m)[:, None] * (b - a))
    return np.vstack(pieces)


def perimeter(points, *, closed=True):
    chain = np.vstack([points, points[:1]]) if closed else points
    return float(np.linalg.norm(np.diff(chain, axis=0), axis=1).sum())


def edge_lengths(points, *, closed=True):
    chain = np.vstack([points, points[:1]]) if closed else points
    return np.linalg.norm(np.diff(chain, axis=0), axis=1)


def distance_to_chain(points, chain):
    """Distance of each point ``(n, d)`` to the polyline ``chain`` (open; repeat the first vertex to close it)."""
    a = chain[:-1]
    ab = chain[1:] - a
    q = points[:, None, :]
    t = np.clip(np.sum((q - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=1), 1e-300), 0, 1)
    return np.linalg.norm(q - (a + t[..., None] * ab), axis=2).min(axis=1)


SQUARE = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
L_OUTLINE = np.array([[0, 0], [1, 0], [1, 0.4], [0.4, 0.4], [0.4, 1], [0, 1]], float)


# --- loop_area ---------------------------------------------------------------------


def test_loop_area_is_signed():
    assert loop_area(SQUARE) == 1.0
    assert loop_area(SQUARE[::-1]) == -1.0
    assert loop_area(L_OUTLINE) == pytest.approx(0.64)


@pytest.mark.parametrize("k", [3, 7, 100])
def test_loop_area_of_a_regular_polygon(k):
    assert loop_area(regular_polygon(k, 3.0)) == pytest.approx(0.5 * k * 9.0 * np.sin(2 * np.pi / k))


def test_loop_area_at_utm_offset():
    loop = regular_polygon(50, 400.0)
    assert loop_area(loop + UTM) == pytest.approx(loop_area(loop), rel=1e-12)


# --- points_in_loop ---------------------------------------------------------------------


def test_points_in_a_fine_polygonal_disc():
    loop = regular_polygon(720, 2.0)
    points = np.random.default_rng(0).uniform(-2.5, 2.5, (20_000, 2))
    r = np.linalg.norm(points, axis=1)
    clear = np.abs(r - 2.0) > 1e-3  # the polygon is within 4e-5 of the circle
    inside = points_in_loop(points, loop)
    assert inside.shape == (len(points),) and inside.dtype == bool
    assert np.array_equal(inside[clear], r[clear] < 2.0)
    assert np.array_equal(points_in_loop(points, loop[::-1]), inside)


def test_points_in_a_concave_loop():
    points = np.array([[0.2, 0.2], [0.7, 0.7], [0.2, 0.9], [0.9, 0.2], [-0.1, 0.5], [0.5, 1.5]])
    assert points_in_loop(points, L_OUTLINE).tolist() == [True, False, True, True, False, False]
    assert points_in_loop(np.zeros((0, 2)), L_OUTLINE).shape == (0,)


@pytest.mark.parametrize("seed", range(20))
def test_points_in_loop_agrees_with_matplotlib(seed):
    path = pytest.importorskip("matplotlib.path")
    rng = np.random.default_rng(seed)
    k = int(rng.integers(3, 80))
    t = np.sort(rng.uniform(0, 2 * np.pi, k))
    loop = rng.uniform(0.2, 1.0, k)[:, None] * np.column_stack([np.cos(t), np.sin(t)])
    if seed % 3 == 0:
        loop = loop[::-1]
    if seed % 4 == 0:  # horizontal edges and repeated heights
        loop = np.round(loop, 1)
    points = rng.uniform(-1.2, 1.2, (3000, 2))
    if seed % 4 == 0:
        points = np.round(points, 2) + [0.00537, 0.00291]  # on no edge of the rounded loop
    expected = path.Path(loop).contains_points(points)
    assert np.array_equal(points_in_loop(points, loop), expected)
    assert np.array_equal(points_in_loop(points + UTM, loop + UTM), expected)


# --- corners --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "polygon, expected",
    [
        (regular_polygon(3), [0, 1, 2]),
        (SQUARE, [0, 1, 2, 3]),
        (np.array([[0, 0], [10, 0], [10, 1], [0, 1]], float), [0, 1, 2, 3]),
        (regular_polygon(6), list(range(6))),  # 120 degrees
        (L_OUTLINE, [0, 1, 2, 4, 5]),  # vertex 3 is reflex
    ],
    ids=["triangle", "square", "thin-rectangle", "hexagon", "L"],
)
def test_corners_of_exact_polygons(polygon, expected):
    assert corners(polygon).tolist() == expected
    # Clockwise input is measured as its reverse.
    k = len(polygon)
    assert sorted((k - 1 - corners(polygon[::-1])).tolist()) == expected


def test_corner_threshold_is_strict():
    octagon = regular_polygon(8)  # 135 degrees
    assert corners(octagon, max_angle=130.0).size == 0
    assert corners(octagon, max_angle=140.0).tolist() == list(range(8))


def test_corners_of_a_noisy_dense_square_are_its_four_corners():
    rng = np.random.default_rng(1)
    step = 0.01
    loop = densify(SQUARE, step)
    loop = loop + rng.normal(0, 0.15 * step, loop.shape)
    found = corners(loop)
    assert found.dtype == np.int64 and len(found) == 4
    assert np.linalg.norm(loop[found][:, None] - SQUARE[None], axis=2).min(axis=0).max() < 2 * step


def test_corners_of_a_dense_l_outline_skip_the_reflex_corner():
    loop = densify(L_OUTLINE, 0.01)
    found = loop[corners(loop)]
    convex = L_OUTLINE[[0, 1, 2, 4, 5]]
    assert len(found) == 5
    assert np.linalg.norm(found[:, None] - convex[None], axis=2).min(axis=0).max() < 0.02


@pytest.mark.parametrize("seed", range(3))
def test_a_noisy_circle_has_no_corners(seed):
    rng = np.random.default_rng(seed)
    loop = regular_polygon(400, 50.0) + rng.normal(0, 0.1, (400, 2))
    assert corners(loop).size == 0
    assert corners(loop + UTM).size == 0


def test_corner_scale_can_be_given():
    # A step of 0.1 deep in a dense straight edge: sharp at a small scale, smoothed out at a large one.
    outline = np.array([[0, 0], [2, 0], [2, 0.1], [4, 0.1], [4, 2], [0, 2]], float)
    loop = densify(outline, 0.01)
    at = np.linalg.norm(loop - [2, 0], axis=1).argmin()
    assert at in corners(loop, scale=0.05)
    assert at not in corners(loop, scale=1.0)


def test_corners_refuse_bad_input():
    with pytest.raises(InputError, match="at least 3 vertices"):
        corners(SQUARE[:2])
    with pytest.raises(InputError, match="max_angle must be in"):
        corners(SQUARE, max_angle=0)
    with pytest.raises(InputError, match="zero length"):
        corners(np.ones((5, 2)))


# --- resample_loop ------------------------------------------------------------------------


def wavy_loop(k=500):
    """A closed 3D loop: an ellipse 300 x 200 with a vertical wave, at UTM-like coordinates."""
    t = 2 * np.pi * np.arange(k) / k
    return np.column_stack([300 * np.cos(t) + UTM[0], 200 * np.sin(t) + UTM[1], 20 * np.sin(3 * t) - 1500])


def test_resample_loop_keeps_fixed_vertices_and_edge_length():
    loop = wavy_loop()
    fixed = np.array([400, 17, 260, 130])
    length = 25.0
    points, fixed_out = resample_loop(loop, length, fixed=fixed)
    assert points.shape[1] == 3 and fixed_out.dtype == np.int64
    assert fixed_out[0] == 0 and np.all(np.diff(fixed_out) > 0)
    assert np.array_equal(points[fixed_out], loop[np.sort(fixed)])
    edges = edge_lengths(points)
    assert edges.min() >= 0.5 * length and edges.max() <= 1.5 * length
    assert perimeter(points) == pytest.approx(perimeter(loop), rel=0.01)
    assert distance_to_chain(points, np.vstack([loop, loop[:1]])).max() < 1e-6


def test_resample_a_square_with_fixed_corners():
    loop = densify(np.array([[0, 0], [4, 0], [4, 2], [0, 2]], float), 0.37)
    fixed = [np.flatnonzero(np.all(loop == c, axis=1))[0] for c in ([0, 0], [4, 0], [4, 2], [0, 2])]
    points, fixed_out = resample_loop(loop, 0.5, fixed=fixed)
    assert np.diff(np.append(fixed_out, len(points))).tolist() == [8, 4, 8, 4]
    assert points[fixed_out].tolist() == [[0, 0], [4, 0], [4, 2], [0, 2]]
    assert np.allclose(edge_lengths(points), 0.5)


def test_resample_loop_without_fixed_vertices():
    loop = regular_polygon(360, 10.0)
    points, fixed_out = resample_loop(loop, 1.0)
    assert fixed_out.size == 0
    assert len(points) == round(perimeter(loop) / 1.0)
    assert np.array_equal(points[0], loop[0])
    # A target longer than the loop still gives a loop.
    assert len(resample_loop(loop, 1e3)[0]) == 3


def test_resample_loop_does_not_mutate_its_input():
    loop = wavy_loop(100)
    loop.setflags(write=False)
    fixed = np.array([5, 50])
    fixed.setflags(write=False)
    resample_loop(loop, 30.0, fixed=fixed)
    resample_polyline(loop, 30.0, fixed=fixed)
    assert fixed.tolist() == [5, 50]


def test_resample_loop_refuses_bad_input():
    with pytest.raises(InputError, match="positive finite length"):
        resample_loop(SQUARE, 0.0)
    with pytest.raises(InputError, match=r"fixed indices must lie in 0..3"):
        resample_loop(SQUARE, 0.1, fixed=[1, 4])
    with pytest.raises(InputError, match="integer vertex indices"):
        resample_loop(SQUARE, 0.1, fixed=[0.5])
    with pytest.raises(InputError, match="zero length"):
        resample_loop(np.zeros((4, 3)), 0.1)
    with pytest.raises(InputError, match=r"shape \(n, 2 or 3\)"):
        resample_loop(np.zeros((4, 4)), 0.1)


# --- resample_polyline ------------------------------------------------------------------------


def test_resample_polyline_keeps_end_points():
    t = np.linspace(0, 1, 200)
    well = np.column_stack([100 * t + UTM[0], 50 * t**2 + UTM[1], -2000 * t])
    length = 40.0
    points, fixed_out = resample_polyline(well, length, fixed=[120])
    assert np.array_equal(points[[0, -1]], well[[0, -1]])
    assert fixed_out.tolist() == [0, fixed_out[1], len(points) - 1]
    assert np.array_equal(points[fixed_out[1]], well[120])
    edges = edge_lengths(points, closed=False)
    assert edges.min() >= 0.5 * length and edges.max() <= 1.5 * length
    assert perimeter(points, closed=False) == pytest.approx(perimeter(well, closed=False), rel=0.01)


def test_resample_polyline_of_a_short_segment():
    points, fixed_out = resample_polyline(np.array([[0.0, 0.0], [1.0, 0.0]]), 10.0)
    assert points.tolist() == [[0, 0], [1, 0]] and fixed_out.tolist() == [0, 1]
    with pytest.raises(InputError, match="at least 2 vertices"):
        resample_polyline(np.zeros((1, 3)), 1.0)


# --- resampling: properties ----------------------------------------------------------------------


@st.composite
def loops_to_resample(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    k = draw(st.integers(3, 60))
    dims = draw(st.sampled_from([2, 3]))
    t = np.sort(rng.uniform(0, 2 * np.pi, k))
    loop = rng.uniform(0.3, 1.0, k)[:, None] * np.column_stack([np.cos(t), np.sin(t)])
    if dims == 3:
        loop = np.column_stack([loop, rng.normal(0, 0.2, k)])
    loop = loop * draw(st.sampled_from([1.0, 1e3])) + (UTM[0] if draw(st.booleans()) else 0.0)
    fixed = rng.choice(k, size=draw(st.integers(0, min(k, 6))), replace=False)
    length = perimeter(loop) / draw(st.floats(1.0, 200.0))
    return loop, fixed, length


def _check_resampled(vertices, fixed_in, chain, points, fixed_out, length, *, closed):
    scale = np.ptp(vertices, axis=0).max()
    assert np.all(np.diff(fixed_out) > 0)
    assert np.array_equal(points[fixed_out], vertices[fixed_in])
    # Every new vertex lies on the input, and no edge is longer than its arc.
    assert distance_to_chain(points, chain).max() <= 1e-9 * scale
    assert perimeter(points, closed=closed) <= perimeter(vertices, closed=closed) * (1 + 1e-9)
    cumulative = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(chain, axis=0), axis=1))])
    ends = np.append(fixed_out, len(points)) if closed else fixed_out
    starts = cumulative[fixed_in]
    pieces = np.diff(np.append(starts, starts[0] + cumulative[-1])) if closed else np.diff(starts)
    parts = np.maximum(1, np.floor(pieces / length + 0.5))
    if parts.sum() >= 3 or not closed:
        assert np.diff(ends).tolist() == parts.astype(int).tolist()
    else:
        assert len(points) == 3
    return cumulative


@settings(max_examples=200, deadline=None)
@given(loops_to_resample())
def test_resample_loop_invariants(case):
    loop, fixed, length = case
    points, fixed_out = resample_loop(loop, length, fixed=fixed)
    assert points.shape[1] == loop.shape[1] and len(points) >= 3
    assert len(fixed_out) == len(np.unique(fixed))
    if len(fixed):
        assert fixed_out[0] == 0
        _check_resampled(loop, np.unique(fixed), np.vstack([loop, loop[:1]]), points, fixed_out, length, closed=True)
    else:
        assert np.array_equal(points[0], loop[0])
        # round(perimeter / length); at a tie (x.5 within round-off) the two sums of edge lengths may round apart.
        ratio = perimeter(loop) / length
        allowed = {max(3, int(np.floor(ratio + 0.5 + e))) for e in (-1e-9, 0.0, 1e-9)}
        assert len(points) in allowed


@settings(max_examples=200, deadline=None)
@given(loops_to_resample())
def test_resample_polyline_invariants(case):
    line, fixed, length = case
    points, fixed_out = resample_polyline(line, length, fixed=fixed)
    fixed_in = np.unique(np.concatenate([[0, len(line) - 1], fixed]))
    assert fixed_out[0] == 0 and fixed_out[-1] == len(points) - 1
    _check_resampled(line, fixed_in, line, points, fixed_out, length, closed=False)
