"""The constraint graph of one surface: every line node a vertex, consecutive nodes a segment, the outline last."""

from __future__ import annotations

import numpy as np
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
