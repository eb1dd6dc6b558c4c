"""Resampling of loops and polylines: fixed vertices kept exactly, equal spacing between them, subdivision.

``tests/boundary/test_loop.py`` checks the counts and the input validation of
:func:`resample_loop` / :func:`resample_polyline` through the boundary
package; here the kernels are pinned on straight pieces, where the spacing
the docstrings promise is exact.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import UTM, star_polygon
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.errors import InputError
from foldmesh.geometry.resample import arc_lengths, ramps, resample_loop, resample_polyline, subdivide_loop


def _on_segment(points, a, b, *, tol):
    """Whether each of the (p, d) points lies on the segment a-b (within tol)."""
    d = b - a
    t = np.clip((points - a) @ d / (d @ d), 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * d - points, axis=1) <= tol


# --- arc_lengths and ramps -----------------------------------------------------------------------


def test_arc_lengths_of_a_3_4_5_path():
    edges, cumulative = arc_lengths(np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [0.0, 0.0]]))
    assert edges.tolist() == [3.0, 4.0, 5.0]
    assert cumulative.tolist() == [0.0, 3.0, 7.0, 12.0]


def test_arc_lengths_of_one_point():
    edges, cumulative = arc_lengths(np.array([[1.0, 2.0, 3.0]]))
    assert edges.shape == (0,) and cumulative.tolist() == [0.0]


def test_ramps():
    assert ramps(np.array([3, 0, 2, 1])).tolist() == [0, 1, 2, 0, 1, 0]
    assert ramps(np.array([0, 0])).tolist() == []


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(0, 30), max_size=12))
def test_ramps_count_up_within_each_run(lengths):
    lengths = np.array(lengths, dtype=np.int64)
    expected = [i for n in lengths for i in range(n)]
    assert ramps(lengths).tolist() == expected


# --- resample_loop -------------------------------------------------------------------------------


def test_a_rectangle_with_fixed_corners_is_split_into_equal_parts_per_side():
    # Sides 3 and 1.2 at length 0.5: round(6) = 6 and round(2.4) = 2 parts, spacings 0.5 and 0.6.
    rect = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.2], [0.0, 1.2]]) + np.asarray(UTM[:2])
    points, fixed_out = resample_loop(rect, 0.5, fixed=[0, 1, 2, 3])
    assert fixed_out.tolist() == [0, 6, 8, 14] and len(points) == 16
    assert np.array_equal(points[fixed_out], rect)
    edges = np.linalg.norm(np.roll(points, -1, axis=0) - points, axis=1)
    assert edges == pytest.approx([0.5] * 6 + [0.6] * 2 + [0.5] * 6 + [0.6] * 2, abs=1e-9)


def test_the_loop_starts_at_its_smallest_fixed_index_and_negative_indices_count_from_the_end():
    rect = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.2], [0.0, 1.2]])
    points, fixed_out = resample_loop(rect, 0.5, fixed=[-1, 2])
    assert fixed_out.tolist() == [0, 6]  # vertex 2 first, then vertex 3 after round(3 / 0.5) = 6 parts
    assert np.array_equal(points[0], rect[2]) and np.array_equal(points[6], rect[3])
    # The piece from vertex 3 round the loop to vertex 2 (length 1.2 + 3 + 1.2 = 5.4) gets round(10.8) = 11 parts.
    assert len(points) == 6 + 11


def test_a_loop_never_gets_fewer_than_three_vertices():
    triangle = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    for fixed in (None, [0], [0, 1]):
        points, _ = resample_loop(triangle, 100.0, fixed=fixed)
        assert len(points) == 3


def test_two_fixed_vertices_at_one_place_give_a_zero_length_edge():
    loop = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    points, fixed_out = resample_loop(loop, 1.0, fixed=[1, 2])
    assert np.array_equal(points[fixed_out[0]], points[fixed_out[1]])
    assert fixed_out[1] - fixed_out[0] == 1  # one part for the zero-length piece


@st.composite
def polygons(draw):
    """A random simple (star-shaped) polygon (k, d) with straight edges, at the origin or at UTM coordinates."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    k = draw(st.integers(3, 9))
    points = star_polygon(rng.uniform(200, 500, k), rng.uniform(0, 2 * np.pi, k))
    if draw(st.booleans()):
        points = np.column_stack([points, rng.uniform(-100, 100, k)])
    if draw(st.booleans()):
        points = points + np.asarray(UTM[:points.shape[1]])
    return points, draw(st.floats(5.0, 400.0))


@settings(max_examples=150, deadline=None)
@given(polygons())
def test_fixing_every_vertex_of_a_polygon_splits_each_edge_into_equal_parts(case):
    poly, length = case
    k = len(poly)
    points, fixed_out = resample_loop(poly, length, fixed=np.arange(k))
    assert np.array_equal(points[fixed_out], poly)
    scale = np.abs(poly).max()
    edges = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
    parts = np.diff(np.append(fixed_out, len(points)))
    expected = np.maximum(1, np.floor(edges / length + 0.5))
    if expected.sum() >= 3:
        assert parts.tolist() == expected.astype(int).tolist()
    for e in range(k):
        a, b = poly[e], poly[(e + 1) % k]
        run = points[fixed_out[e]: fixed_out[e] + parts[e] + 1] if e + 1 < k else \
            np.vstack([points[fixed_out[e]:], points[:1]])
        # Every new vertex on the edge, all steps equal to the edge length over its parts.
        assert _on_segment(run, a, b, tol=1e-9 * scale).all()
        steps = np.linalg.norm(np.diff(run, axis=0), axis=1)
        assert steps == pytest.approx(np.full(parts[e], edges[e] / parts[e]), abs=1e-9 * scale)


def _arc_positions(points, chain):
    """Arc length along the closed ``chain`` (k, d) of each of the (p, d) points, which lie on it."""
    closed = np.vstack([chain, chain[:1]])
    a, b = closed[:-1], closed[1:]
    d = b - a
    t = np.clip(np.einsum("psd,sd->ps", points[:, None] - a[None], d) / np.einsum("sd,sd->s", d, d), 0, 1)
    dist = np.linalg.norm(a[None] + t[..., None] * d[None] - points[:, None], axis=2)
    seg = np.argmin(dist, axis=1)
    _, cumulative = arc_lengths(closed)
    at = cumulative[seg] + t[np.arange(len(points)), seg] * np.linalg.norm(d[seg], axis=1)
    return np.mod(at, cumulative[-1]), cumulative[-1]


@settings(max_examples=100, deadline=None)
@given(polygons(), st.integers(1, 5))
def test_equal_arc_steps_near_the_target_between_fixed_vertices(case, nfixed):
    poly, length = case
    # A dense polygon (vertices every <= length / 7 along its edges) with a few of its vertices fixed.
    dense = subdivide_loop(poly, length / 7)
    fixed = np.unique(np.linspace(0, len(dense) - 1, nfixed + 1)[:-1].astype(int))
    points, fixed_out = resample_loop(dense, length, fixed=fixed)
    assert np.array_equal(points[fixed_out], dense[fixed])
    scale = np.abs(poly).max()
    at, total = _arc_positions(points, dense)
    steps = np.mod(np.diff(np.append(at, at[0])), total)  # arc from each vertex to the next
    _, cumulative = arc_lengths(np.vstack([dense, dense[:1]]))
    pieces = np.diff(np.append(cumulative[fixed], cumulative[fixed[0]] + total))
    parts = np.diff(np.append(fixed_out, len(points)))
    expected = np.repeat(pieces / parts, parts)
    assert steps == pytest.approx(expected, abs=1e-8 * scale)
    if len(points) > 3:  # not padded up to a triangle
        assert parts.tolist() == np.maximum(1, np.floor(pieces / length + 0.5)).astype(int).tolist()
        long_piece = np.repeat(pieces >= 0.5 * length, parts)
        assert np.all(steps[long_piece] >= 0.5 * length * (1 - 1e-9))
        assert np.all(steps[long_piece] < 1.5 * length * (1 + 1e-9))


# --- resample_polyline ---------------------------------------------------------------------------


def test_a_straight_polyline_is_split_into_equal_parts_between_its_fixed_vertices():
    line = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 0.0, -4.0]]) + np.asarray(UTM)
    points, fixed_out = resample_polyline(line, 2.0, fixed=[1])
    assert fixed_out.tolist() == [0, 5, 7]
    assert np.array_equal(points[fixed_out], line)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert steps == pytest.approx([2.0] * 7, abs=1e-9)


def test_a_polyline_without_its_inner_vertices_fixed_cuts_the_corner_on_the_line():
    line = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 3.0]])
    points, fixed_out = resample_polyline(line, 1.0)
    assert fixed_out.tolist() == [0, 6] and len(points) == 7
    # Arc length 6 in six parts: the new vertices are at arc lengths 1..5, so vertex 3 is the corner.
    assert points[3].tolist() == [3.0, 0.0]
    for p in points:
        assert _on_segment(p[None], line[0], line[1], tol=1e-12)[0] or \
            _on_segment(p[None], line[1], line[2], tol=1e-12)[0]


def test_resample_polyline_refuses_a_zero_length_polyline_naming_it():
    with pytest.raises(InputError, match="points has zero length"):
        resample_polyline(np.ones((4, 3)), 1.0)


# --- subdivide_loop ------------------------------------------------------------------------------


def test_subdivide_a_square():
    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    out = subdivide_loop(square, 0.5)
    assert len(out) == 16
    assert np.array_equal(out[::4], square)
    assert np.allclose(np.linalg.norm(np.roll(out, -1, axis=0) - out, axis=1), 0.5, atol=1e-15)


def test_subdividing_at_a_length_longer_than_every_edge_gives_the_loop_back():
    loop = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.5], [0.0, 1.0, 0.2]]) + np.asarray(UTM)
    assert np.array_equal(subdivide_loop(loop, 10.0), loop)


@settings(max_examples=150, deadline=None)
@given(polygons())
def test_subdivide_keeps_the_loop_points_and_puts_the_new_ones_on_its_edges(case):
    poly, length = case
    out = subdivide_loop(poly, length)
    edges = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
    counts = np.maximum(np.ceil(edges / length), 1).astype(int)
    assert len(out) == counts.sum()
    starts = np.cumsum(counts) - counts
    assert np.array_equal(out[starts], poly)  # exact copies, in order
    scale = np.abs(poly).max()
    steps = np.linalg.norm(np.roll(out, -1, axis=0) - out, axis=1)
    assert steps.max() <= length * (1 + 1e-12) + 1e-12 * scale
    for e in range(len(poly)):
        a, b = poly[e], poly[(e + 1) % len(poly)]
        run = out[starts[e]: starts[e] + counts[e]]
        assert _on_segment(run, a, b, tol=1e-9 * scale).all()
        assert steps[starts[e]: starts[e] + counts[e]] == pytest.approx(np.full(counts[e], edges[e] / counts[e]),
                                                                        abs=1e-9 * scale)
