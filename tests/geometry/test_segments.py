"""2D segment crossings, Liang-Barsky clipping of polylines to a box, and the segments of a polyline."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from foldmesh.geometry.segments import clip_polyline, polyline_segments, segment_crossings

EPS = 1e-6


def _segs(*pairs):
    """(n, 2, 2) segments from ((x0, y0), (x1, y1)) pairs."""
    return np.array(pairs, dtype=float)


def _at(seg, t):
    return seg[0] + t * (seg[1] - seg[0])


# --- polyline_segments ---------------------------------------------------------------------------


def test_polyline_segments_open_and_closed():
    points = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    open_ = polyline_segments(points, False)
    closed = polyline_segments(points, True)
    assert open_.shape == (3, 2, 3) and closed.shape == (4, 2, 3)
    assert np.array_equal(open_[:, 0], points[:3]) and np.array_equal(open_[:, 1], points[1:])
    assert np.array_equal(closed[:3], open_)
    assert np.array_equal(closed[3], points[[3, 0]])  # the closing segment, back to the first point


# --- segment_crossings: hand-made cases ----------------------------------------------------------


def test_an_x_crosses_at_the_middle_of_both_segments():
    a = _segs([(0, 0), (2, 2)])
    b = _segs([(0, 2), (2, 0)])
    hits = segment_crossings(a, b, eps=EPS)
    assert hits.tolist() == [[0.0, 0.0, 0.5, 0.5]]


def test_the_parameters_locate_the_crossing_on_both_segments():
    a = _segs([(0, 0), (4, 0)], [(10, 10), (11, 11)])
    b = _segs([(1, -1), (1, 3)], [(3, -2), (3, 6)], [(20, 20), (21, 20)])
    hits = segment_crossings(a, b, eps=EPS)
    assert hits[:, :2].tolist() == [[0, 0], [0, 1]]  # the far-away segments meet nothing
    assert hits[:, 2] == pytest.approx([0.25, 0.75], abs=1e-15)
    assert hits[:, 3] == pytest.approx([0.25, 0.25], abs=1e-15)
    for i, j, s, t in hits:
        assert _at(a[int(i)], s) == pytest.approx(_at(b[int(j)], t), abs=1e-12)


@pytest.mark.parametrize("gap, found", [(0.0, True), (0.5 * EPS, True), (2 * EPS, False)])
def test_an_end_touch_counts_within_eps_and_is_clamped_to_the_end(gap, found):
    # b passes just beyond the end of a (a T junction): within eps it is a crossing at s = 1.
    a = _segs([(0, 0), (1, 0)])
    b = _segs([(1 + gap, -1), (1 + gap, 1)])
    hits = segment_crossings(a, b, eps=EPS)
    if found:
        assert hits.tolist() == [[0.0, 0.0, 1.0, 0.5]]
    else:
        assert hits.shape == (0, 4)


def test_segments_sharing_an_end_point_cross_there():
    a = _segs([(0, 0), (1, 1)])
    b = _segs([(1, 1), (2, 0)])
    assert segment_crossings(a, b, eps=EPS).tolist() == [[0.0, 0.0, 1.0, 0.0]]


def test_eps_is_a_distance_not_a_parameter():
    # The same 0.5 eps gap beyond the end of a long segment and of a short one: both touch.
    for length in (1e-3, 1.0, 1e4):
        a = _segs([(0, 0), (length, 0)])
        b = _segs([(length + 0.5 * EPS, -1), (length + 0.5 * EPS, 1)])
        assert len(segment_crossings(a, b, eps=EPS)) == 1


@pytest.mark.parametrize("b", [
    _segs([(0, 1), (2, 1)]),  # parallel, apart
    _segs([(0, 0.5 * EPS), (2, 0.5 * EPS)]),  # parallel within eps
    _segs([(1, 0), (3, 0)]),  # collinear and overlapping
])
def test_parallel_segments_never_cross(b):
    # A zero determinant is skipped: parallel and even collinear overlapping segments give no crossing.
    a = _segs([(0, 0), (2, 0)])
    assert segment_crossings(a, b, eps=EPS).shape == (0, 4)


def test_empty_inputs_give_an_empty_table():
    some = _segs([(0, 0), (1, 1)])
    for a, b in ((np.zeros((0, 2, 2)), some), (some, np.zeros((0, 2, 2)))):
        hits = segment_crossings(a, b, eps=EPS)
        assert hits.shape == (0, 4) and hits.dtype == float


def test_crossings_of_a_set_with_itself_include_shared_ends():
    # Segments of a closed square: each meets itself along its length (skipped: parallel) and its two
    # neighbours at their shared corners.
    square = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    segs = polyline_segments(square, True)
    hits = segment_crossings(segs, segs, eps=EPS)
    pairs = {(int(i), int(j)) for i, j, _, _ in hits}
    assert pairs == {(i, (i + d) % 4) for i in range(4) for d in (1, 3)}


# --- segment_crossings: against an independent predicate -----------------------------------------


def _orient(p, q, r):
    return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])


def _properly_cross(a, b):
    """Strict crossing by orientation signs (no touching), computed independently of foldmesh."""
    return (_orient(a[0], a[1], b[0]) * _orient(a[0], a[1], b[1]) < 0
            and _orient(b[0], b[1], a[0]) * _orient(b[0], b[1], a[1]) < 0)


coords = st.integers(-20, 20).map(float)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(coords, coords, coords, coords), min_size=1, max_size=6),
       st.lists(st.tuples(coords, coords, coords, coords), min_size=1, max_size=6))
def test_crossings_agree_with_the_orientation_predicate(rows_a, rows_b):
    a = np.array(rows_a).reshape(-1, 2, 2)
    b = np.array(rows_b).reshape(-1, 2, 2)
    hits = segment_crossings(a, b, eps=1e-9)
    found = {(int(i), int(j)) for i, j, _, _ in hits}
    for i in range(len(a)):
        for j in range(len(b)):
            if _properly_cross(a[i], b[j]):
                assert (i, j) in found
    for i, j, s, t in hits:
        assert 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0
        # Integer coordinates: the meeting point is exact to round-off on both segments.
        assert np.linalg.norm(_at(a[int(i)], s) - _at(b[int(j)], t)) <= 1e-9 * 40


# --- clip_polyline -------------------------------------------------------------------------------

LOWER, UPPER = np.zeros(2), np.ones(2)


def test_a_polyline_fully_inside_is_returned_as_is():
    points = np.array([[0.1, 0.1], [0.9, 0.2], [0.5, 0.9]])
    for closed in (False, True):
        ((piece, piece_closed),) = clip_polyline(points, closed, LOWER, UPPER)
        assert piece is points and piece_closed is closed


def test_a_polyline_on_the_walls_counts_as_inside():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    ((piece, closed),) = clip_polyline(square, True, LOWER, UPPER)
    assert piece is square and closed


def test_a_polyline_fully_outside_gives_nothing():
    points = np.array([[2.0, 0.5], [3.0, 0.5], [3.0, 2.0]])
    assert clip_polyline(points, False, LOWER, UPPER) == []
    # One touching the box at a single corner only: a zero-length piece is dropped.
    assert clip_polyline(np.array([[1.0, 2.0], [2.0, 1.0]]), False, LOWER, UPPER) == []
    ((chord, _),) = clip_polyline(np.array([[0.0, 1.5], [1.5, 0.0]]), False, LOWER, UPPER)  # a real chord
    assert chord == pytest.approx(np.array([[0.5, 1.0], [1.0, 0.5]]), abs=1e-15)


def test_a_segment_through_the_box_is_cut_at_both_walls():
    line = np.array([[-1.0, 0.25], [3.0, 1.25]])  # y = 0.25 + 0.25 (x + 1)
    ((piece, closed),) = clip_polyline(line, False, LOWER, UPPER)
    assert not closed
    # It enters through x = 0 at y = 0.5 and leaves through x = 1 at y = 0.75.
    assert piece == pytest.approx(np.array([[0.0, 0.5], [1.0, 0.75]]), abs=1e-15)


def test_inner_vertices_are_kept_exactly_and_only_the_ends_are_cut():
    line = np.array([[-0.5, 0.5], [0.2, 0.5], [0.4, 0.7], [0.6, 0.3], [1.5, 0.3]])
    ((piece, _),) = clip_polyline(line, False, LOWER, UPPER)
    assert len(piece) == 5
    assert np.array_equal(piece[1:4], line[1:4])
    assert piece[0] == pytest.approx([0.0, 0.5], abs=1e-15) and piece[-1] == pytest.approx([1.0, 0.3], abs=1e-15)


def test_a_polyline_that_leaves_and_returns_gives_two_pieces_in_order():
    line = np.array([[0.2, 0.5], [0.8, 0.5], [1.5, 0.5], [1.5, 0.2], [0.7, 0.2], [0.3, 0.2]])
    pieces = clip_polyline(line, False, LOWER, UPPER)
    assert [closed for _, closed in pieces] == [False, False]
    first, second = (p for p, _ in pieces)
    assert np.array_equal(first[:2], line[:2]) and first[2] == pytest.approx([1.0, 0.5], abs=1e-15)
    assert second[0] == pytest.approx([1.0, 0.2], abs=1e-15) and np.array_equal(second[1:], line[4:])


def test_a_closed_polyline_cut_once_gives_one_open_piece_through_its_first_vertex():
    # v0 is inside; the loop leaves through x = 1 on its first edge and comes back on its third.
    loop = np.array([[0.5, 0.2], [1.5, 0.2], [1.5, 0.8], [0.5, 0.8]])
    ((piece, closed),) = clip_polyline(loop, True, LOWER, UPPER)
    assert not closed
    # The last piece (entry, v3, v0) and the first (v0, exit) join at v0, which appears once.
    assert piece == pytest.approx(np.array([[1.0, 0.8], [0.5, 0.8], [0.5, 0.2], [1.0, 0.2]]), abs=1e-15)
    assert np.array_equal(piece[1:3], loop[[3, 0]])


def test_a_closed_polyline_starting_outside_does_not_join():
    loop = np.array([[1.5, 0.2], [1.5, 0.8], [0.5, 0.8], [0.5, 0.2]])  # the same square, v0 outside
    ((piece, closed),) = clip_polyline(loop, True, LOWER, UPPER)
    assert not closed
    assert piece == pytest.approx(np.array([[1.0, 0.8], [0.5, 0.8], [0.5, 0.2], [1.0, 0.2]]), abs=1e-15)


def test_a_closed_polyline_cut_twice_gives_two_pieces():
    # A thin rectangle poking out of the box on the left and on the right: two pieces, top and bottom.
    loop = np.array([[-0.5, 0.4], [1.5, 0.4], [1.5, 0.6], [-0.5, 0.6]])
    pieces = clip_polyline(loop, True, LOWER, UPPER)
    assert len(pieces) == 2
    for piece, closed in pieces:
        assert not closed and len(piece) == 2
        assert sorted(piece[:, 0].tolist()) == pytest.approx([0.0, 1.0], abs=1e-15)


def test_clipping_works_in_3d_with_segments_parallel_to_the_walls():
    line = np.array([[0.5, 0.5, -1.0], [0.5, 0.5, 2.0], [0.5, 2.0, 2.0]])
    ((piece, _),) = clip_polyline(line, False, np.zeros(3), np.ones(3))
    assert piece == pytest.approx(np.array([[0.5, 0.5, 0.0], [0.5, 0.5, 1.0]]), abs=1e-15)


# --- clip_polyline: invariants -------------------------------------------------------------------


def _inside_length(seg, lower, upper, samples=4001):
    """Length of a segment inside the box, by dense sampling (independent of Liang-Barsky)."""
    t = np.linspace(0.0, 1.0, samples)
    pts = seg[0] + t[:, None] * (seg[1] - seg[0])
    inside = np.all((pts >= lower) & (pts <= upper), axis=1)
    return inside.mean() * np.linalg.norm(seg[1] - seg[0])


def _length(points):
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 12), st.booleans())
@example(228, 3, True)  # a closed polyline wholly inside: its closing segment counts
def test_pieces_lie_in_the_box_and_keep_the_inside_length(seed, n, closed):
    rng = np.random.default_rng(seed)
    points = rng.uniform(-0.5, 1.5, (n, 2))
    pieces = clip_polyline(points, closed, LOWER, UPPER)
    segs = polyline_segments(points, closed)
    expected = sum(_inside_length(s, LOWER, UPPER) for s in segs)
    got = sum(_length(np.vstack([piece, piece[:1]]) if piece_closed else piece) for piece, piece_closed in pieces)
    # Sampling at 4000 steps resolves each entry and exit to 1/4000 of the segment (at most ~2.9 long).
    assert got == pytest.approx(expected, abs=2 * len(segs) * 2.9 / 4000)
    strictly_inside = np.all((points > LOWER) & (points < UPPER), axis=1)
    for piece, piece_closed in pieces:
        assert np.all(piece >= LOWER - 1e-15) and np.all(piece <= UPPER + 1e-15)
        assert piece_closed == (closed and strictly_inside.all())
    # Every vertex strictly inside the box is in exactly one piece (the join of a closed polyline's first
    # and last pieces does not repeat its first vertex).
    if not strictly_inside.all():
        for v in points[strictly_inside]:
            assert sum(int(np.sum(np.linalg.norm(piece - v, axis=1) <= 1e-12)) for piece, _ in pieces) == 1
