"""The constraint graph of one surface: every line node a vertex, consecutive nodes a segment, the outline last."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from helpers import ring_segments, unique_edges

from foldmesh.geometry.resample import subdivide_loop
from foldmesh.plc import Line, surface_constraints
from foldmesh.surface import triangulate


def _to_uv(points):
    return np.asarray(points, float)[:, :2] * [1.0, 2.0]  # any map of the surface's points to its plane


def _network():
    """Lines of surface 0 (with 1, 2, 3) meeting at a triple point, and one line between 1 and 2 only."""
    x = np.linspace(100.0, 500.0, 5)
    a = np.column_stack([x, np.full(5, 200.0), x / 10])  # with surface 1
    b = np.vstack([a[2], [[300.0, 260.0, 7.0], [320.0, 320.0, 8.0], [350.0, 380.0, 9.0]]])  # with 2, from a's node 2
    angle = np.linspace(0.0, 2 * np.pi, 6, endpoint=False)
    c = np.column_stack([600 + 50 * np.cos(angle), 300 + 50 * np.sin(angle), np.zeros(6)])  # closed, with 3
    other = np.array([[0.0, 0.0, 0.0], [10.0, 10.0, 10.0]])
    return [Line((0, 1), a, False), Line((2, 0), b, False), Line((0, 3), c, True), Line((1, 2), other, False)]


OUTLINE = subdivide_loop(np.array([[0.0, 0.0], [800.0, 0.0], [800.0, 900.0], [0.0, 900.0]]), 100.0)
WELLS = np.array([[200.0, 350.0, -5.0], [450.0, 300.0, -6.0]])


def _segment_keys(xyz, segments):
    """Segments as unordered pairs of coordinate tuples."""
    return {frozenset((tuple(xyz[i]), tuple(xyz[j]))) for i, j in segments.tolist()}


def test_every_line_node_is_a_vertex_once_and_consecutive_nodes_are_segments():
    lines = _network()
    uv, xyz, segments = surface_constraints(lines, 0, _to_uv, OUTLINE, points=WELLS)
    nodes = len(xyz) - len(OUTLINE)
    assert nodes == 5 + 4 - 1 + 6 + 2  # the triple point once, the other surface's line not at all
    own = np.vstack([lines[0].points, lines[1].points, lines[2].points, WELLS])
    assert {tuple(p) for p in xyz[:nodes].tolist()} == {tuple(p) for p in own.tolist()}
    assert not any(tuple(p) in {tuple(q) for q in xyz[:nodes].tolist()} for p in lines[3].points.tolist())
    expected = set()
    for line in lines[:3]:
        pts = line.points
        pairs = zip(pts, np.roll(pts, -1, axis=0)) if line.closed else zip(pts[:-1], pts[1:])
        expected |= {frozenset((tuple(p), tuple(q))) for p, q in pairs}
    line_segments = segments[np.all(segments < nodes, axis=1)]
    assert _segment_keys(xyz, line_segments) == expected
    assert len(line_segments) == len(expected) == 4 + 3 + 6  # no duplicates
    assert np.all(line_segments[:, 0] != line_segments[:, 1])
    # Well crossings are isolated vertices: in no segment.
    wells = [k for k in range(nodes) if tuple(xyz[k]) in {tuple(w) for w in WELLS.tolist()}]
    assert len(wells) == 2 and not np.isin(wells, segments).any()


def test_the_outline_follows_the_nodes_as_a_closed_ring_without_coordinates():
    uv, xyz, segments = surface_constraints(_network(), 0, _to_uv, OUTLINE, points=WELLS)
    nodes = len(xyz) - len(OUTLINE)
    assert np.array_equal(uv[nodes:], OUTLINE)
    assert np.isnan(xyz[nodes:]).all() and np.isfinite(xyz[:nodes]).all()
    assert np.array_equal(uv[:nodes], _to_uv(xyz[:nodes]))
    ring = segments[np.any(segments >= nodes, axis=1)]
    assert np.array_equal(ring, ring_segments(nodes, len(OUTLINE)))


def test_a_surface_without_lines_is_its_outline():
    uv, xyz, segments = surface_constraints(_network(), 7, _to_uv, OUTLINE)
    assert np.array_equal(uv, OUTLINE) and np.isnan(xyz).all()
    assert np.array_equal(segments, ring_segments(0, len(OUTLINE)))


def test_the_constraint_graph_triangulates_with_every_segment_an_edge():
    uv, xyz, segments = surface_constraints(_network(), 0, _to_uv, OUTLINE, points=WELLS)
    tri_uv, triangles = triangulate(uv, segments, length=100.0)
    have = {tuple(e) for e in unique_edges(triangles).tolist()}
    assert all(tuple(sorted(s)) in have for s in segments.tolist())
    assert np.array_equal(tri_uv[: len(uv)], uv)
    assert np.isin(np.arange(len(uv)), triangles).all()  # the isolated well vertices are used too


def test_nodes_of_two_lines_at_identical_coordinates_share_one_vertex_exactly():
    lines = _network()
    uv, xyz, _ = surface_constraints(lines, 0, _to_uv, OUTLINE)
    triple = lines[0].points[2]
    assert np.count_nonzero(np.all(xyz == triple, axis=1)) == 1
    nearly = Line((0, 4), np.vstack([triple + [0.0, 0.0, 1e-9], [0.0, 800.0, 0.0]]), False)
    _, xyz2, _ = surface_constraints(lines + [nearly], 0, _to_uv, OUTLINE)
    # Only identical coordinates merge here; near coincidences are the snapping stage's job.
    assert len(xyz2) == len(xyz) + 2
    assert np.count_nonzero(np.all(xyz2 == triple, axis=1)) == 1
    assert np.count_nonzero(np.all(xyz2 == triple + [0.0, 0.0, 1e-9], axis=1)) == 1


def _areas(uv, triangles):
    p, q, r = uv[triangles[:, 0]], uv[triangles[:, 1]], uv[triangles[:, 2]]
    return 0.5 * ((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))


def _line_only(triangles, nodes):
    return int(np.isin(triangles, nodes).all(axis=1).sum())


def _edges(triangles):
    return {tuple(e) for e in np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1).tolist()}


# A line a -> X -> b -> e that bends by a tenth of a metre 3 m from a (it follows the other surface's input edge),
# Triangle's slivers between it and the chords a-b and a-e below it, points c below and d above.
BENT = np.array([[0.0, 0.0], [3.0, 0.1], [1000.0, 4.0], [1600.0, -2.0], [800.0, -300.0], [800.0, 300.0]])
A, X, B, E, C, D = range(6)
BENT_TRIANGLES = np.array([[A, B, X], [A, E, B], [A, C, E], [A, X, D], [X, B, D], [B, E, D]])
BENT_LINE = np.array([[A, X], [X, B], [B, E]])


def test_slivers_along_a_bent_line_are_flipped_to_a_vertex_off_it():
    from foldmesh.plc.conform import unfold_line_slivers

    assert np.all(_areas(BENT, BENT_TRIANGLES) > 0) and _line_only(BENT_TRIANGLES, [A, X, B, E]) == 2
    out = unfold_line_slivers(BENT, BENT_TRIANGLES, BENT_LINE, [np.array([A, X, B, E])])
    # No triangle left with all three corners on the line; the same region, every triangle counter-clockwise ...
    assert _line_only(out, [A, X, B, E]) == 0
    assert np.all(_areas(BENT, out) > 0)
    assert _areas(BENT, out).sum() == pytest.approx(_areas(BENT, BENT_TRIANGLES).sum(), rel=1e-12)
    # ... and every segment of the line still an edge: the slivers went to c, the vertex below.
    assert {tuple(sorted(s)) for s in BENT_LINE.tolist()} <= _edges(out)
    assert {tuple(sorted(t)) for t in out.tolist() if C in t} == {(A, X, C), (X, B, C), (B, E, C)}


def test_a_sliver_closed_by_another_line_is_left_as_it_is():
    from foldmesh.plc.conform import unfold_line_slivers

    # The chord a-e is a segment too (a loop the line runs along): nothing may be flipped across it.
    hard = np.vstack([BENT_LINE, [[A, E]]])
    out = unfold_line_slivers(BENT, BENT_TRIANGLES, hard, [np.array([A, X, B, E])])
    np.testing.assert_array_equal(out, BENT_TRIANGLES)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=12), st.integers(0, 2**31 - 1))
def test_unfolding_keeps_a_valid_triangulation_with_every_segment(bends, seed):
    """Random gently bent lines among random points: every sliver goes; the region, segments and orientation stay."""
    import triangle as tr

    from foldmesh.plc.conform import unfold_line_slivers

    rng = np.random.default_rng(seed)
    n = len(bends)
    x = np.sort(rng.uniform(0.0, 1000.0, n)) + np.arange(n) * 5.0
    line = np.column_stack([x, np.asarray(bends)])
    # Points 100 to 400 off the line on either side (slivers along it are common: nothing nearer), in a frame.
    others = np.column_stack([rng.uniform(-200.0, 1300.0, 12), rng.choice([-1.0, 1.0], 12) * rng.uniform(100, 400, 12)])
    frame = np.array([[-500.0, -1000.0], [1500.0, -1000.0], [1500.0, 1000.0], [-500.0, 1000.0]])
    uv = np.vstack([line, others, frame])
    segments = np.column_stack([np.arange(n - 1), np.arange(1, n)])
    result = tr.triangulate({"vertices": uv, "segments": segments}, "pcYYQ")
    assume(len(result["vertices"]) == len(uv))
    triangles = np.asarray(result["triangles"], dtype=np.int64)
    before = _areas(uv, triangles)
    assume(np.all(before > 0))
    out = unfold_line_slivers(uv, triangles, segments, [np.arange(n)])
    after = _areas(uv, out)
    assert np.all(after > 0)
    assert after.sum() == pytest.approx(before.sum(), rel=1e-9)
    assert {tuple(s) for s in segments.tolist()} <= _edges(out)
    # Every edge is shared by at most two triangles (still a triangulation), and no triangle is left with all
    # three corners on the line (inside the frame each has a neighbour to flip with).
    keys = np.sort(out[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    assert np.unique(keys, axis=0, return_counts=True)[1].max() <= 2
    assert _line_only(out, np.arange(n)) == 0


def test_line_nodes_are_found_among_the_constraint_vertices():
    from foldmesh.plc.conform import _line_nodes

    lines = _network()
    uv, xyz, segments = surface_constraints(lines, 0, _to_uv, OUTLINE)
    found = _line_nodes(lines, 0, xyz)
    # Surface 0's three lines (the closed one too), not the line between 1 and 2: each node once, at its row.
    assert len(found) == 3
    for ids, line in zip(found, [line for line in lines if 0 in line.pair]):
        assert len(ids) == len(np.unique(line.points, axis=0))
        assert {tuple(p) for p in xyz[ids].tolist()} == {tuple(p) for p in line.points.tolist()}


def test_a_fan_of_slivers_behind_each_other_is_unfolded_pass_by_pass():
    from foldmesh.plc.conform import unfold_line_slivers

    # Ten line nodes on an arc 0.2 high over 900 m, fanned from its first node (eight slivers, each behind the
    # next: only the last touches c below the chord), and d above.
    x = np.arange(10) * 100.0
    uv = np.vstack([np.column_stack([x, 0.01 * (x / 100) * (9 - x / 100)]), [[450.0, -300.0], [450.0, 300.0]]])
    c, d = 10, 11
    triangles = [[0, i + 1, i] for i in range(1, 9)] + [[0, 9, c]] + [[i, i + 1, d] for i in range(9)]
    triangles = np.array([t if _areas(uv, np.array([t]))[0] > 0 else t[::-1] for t in triangles])
    segments = np.column_stack([np.arange(9), np.arange(1, 10)])
    assert _line_only(triangles, np.arange(10)) == 8
    out = unfold_line_slivers(uv, triangles, segments, [np.arange(10)])
    assert _line_only(out, np.arange(10)) == 0 and np.all(_areas(uv, out) > 0)
    assert _areas(uv, out).sum() == pytest.approx(_areas(uv, triangles).sum(), rel=1e-12)
    # Every node is joined to c: the fan is now c's.
    assert {v for t in out.tolist() if c in t for v in t} == set(range(10)) | {c}
