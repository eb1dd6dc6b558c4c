"""The constraint arrangement (foldmesh.plc.arrangement): lines, loops and their crossings, one node table."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from foldmesh.datatypes import PlaneFrame
from foldmesh.geometry.resample import subdivide_loop
from foldmesh.plc.arrangement import arrange_lines
from foldmesh.plc.network import Line
from foldmesh.surface.sheet import Sheet

LENGTH = 100.0
FLAT = PlaneFrame(np.zeros(3), np.eye(3))


def square_sheet() -> Sheet:
    ring = subdivide_loop(np.array([[0, 0], [1000, 0], [1000, 1000], [0, 1000]], float), LENGTH)
    loop = np.column_stack([ring, np.zeros(len(ring))])
    return Sheet("F", 1, "fault", FLAT, None, LENGTH, (loop,))


def other_sheet() -> Sheet:
    return Sheet("G", 2, "fault", PlaneFrame(np.zeros(3), np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])), None,
                 LENGTH)


def nodes_of(line: Line) -> set:
    return {tuple(p) for p in line.points.round(9).tolist()}


def test_a_line_leaving_the_sheet_is_cut_at_a_node_of_the_loop():
    sheets = [square_sheet(), other_sheet()]
    loop = Line((0, 0), sheets[0].loops[0].copy(), True, np.zeros(0, dtype=np.int64))
    # A line of both sheets that starts inside and runs 300 past the loop's edge x = 1000, crossing it mid-chord.
    x = np.linspace(400.0, 1300.0, 10)
    line = Line((0, 1), np.column_stack([x, np.full(10, 333.3), np.zeros(10)]), False)
    lines, loops, cuts = arrange_lines([line], [loop], sheets, tol=1e-6)
    assert cuts == {0: 3}
    (kept,) = lines
    assert kept.points[:, 0].max() == 1000.0 and kept.points[:, 0].min() == 400.0
    # Its new end is a fixed node of the loop, at identical coordinates.
    end = tuple(kept.points[-1].round(9))
    assert end == (1000.0, 333.3, 0.0) and end in nodes_of(loops[0])
    assert len(kept.points) - 1 in kept.fixed


def test_a_line_along_the_loop_shares_its_nodes():
    sheets = [square_sheet(), other_sheet()]
    loop = Line((0, 0), sheets[0].loops[0].copy(), True, np.zeros(0, dtype=np.int64))
    # A line within 0.05 (below the snap distance, 0.1) of the loop's edge y = 0, with nodes between the loop's.
    x = np.array([150.0, 230.0, 310.0, 390.0])
    line = Line((0, 1), np.column_stack([x, np.full(4, 0.05), np.zeros(4)]), False)
    lines, loops, _ = arrange_lines([line], [loop], sheets, tol=1e-6)
    (kept,) = lines
    # Every node of the line is a node of the loop (the loop moved onto it by at most the snap distance)...
    assert nodes_of(kept) <= nodes_of(loops[0])
    # ... and the loop's nodes between them are on the line: the coincident stretch is the same segments.
    inner = [p for p in loops[0].points if 150.0 < p[0] < 390.0 and p[1] < 1.0]
    assert {tuple(p) for p in np.round(inner, 9).tolist()} <= nodes_of(kept)
    np.testing.assert_array_equal(kept.points[:, 1], 0.05)  # the line kept its place


def test_nothing_changes_without_crossings():
    sheets = [square_sheet(), other_sheet()]
    loop = Line((0, 0), sheets[0].loops[0].copy(), True, np.zeros(0, dtype=np.int64))
    line = Line((0, 1), np.array([[200.0, 500, 0], [500, 500, 0], [800, 500, 0]]), False)
    lines, loops, cuts = arrange_lines([line], [loop], sheets, tol=1e-6)
    assert cuts == {} and lines[0] is line and loops[0] is loop


def third_sheet() -> Sheet:
    """The plane y = 500 (its parameter plane x, z)."""
    return Sheet("H", 3, "fault", PlaneFrame(np.array([0.0, 500.0, 0.0]), np.array([[1.0, 0, 0], [0, 0, 1],
                                                                                    [0, -1, 0]])), None, LENGTH)


def test_two_lines_crossing_between_nodes_get_one_shared_node():
    sheets = [square_sheet(), other_sheet(), third_sheet()]
    # On F (z = 0): F x G along y = 0 ... shifted to y = 300 for the test, F x H along x = 500; their chords cross
    # at (500, 300) between nodes.
    a = Line((0, 1), np.array([[100.0, 300, 0], [450, 300, 0], [650, 300, 0], [900, 300, 0]]), False)
    b = Line((0, 2), np.array([[500.0, 100, 0], [500, 250, 0], [500, 420, 0], [500, 900, 0]]), False)
    lines, loops, cuts = arrange_lines([a, b], [], sheets, tol=1e-6)
    assert cuts == {}
    shared = nodes_of(lines[0]) & nodes_of(lines[1])
    assert shared == {(500.0, 300.0, 0.0)}
    # The lines keep their other nodes and places.
    assert nodes_of(a) <= nodes_of(lines[0]) and nodes_of(b) <= nodes_of(lines[1])


def test_a_weld_moves_the_node_for_every_line_it_is_on():
    sheets = [square_sheet(), other_sheet(), third_sheet()]
    # Two lines on F whose nodes are 0.05 apart (below the weld reach, 0.2): one node afterwards, in both lines.
    a = Line((0, 1), np.array([[100.0, 300, 0], [500, 300, 0], [900, 300, 0]]), False)
    b = Line((0, 2), np.array([[500.05, 300, 0], [500, 600, 0], [500, 900, 0]]), False)
    lines, _, _ = arrange_lines([a, b], [], sheets, tol=1e-6)
    assert len(nodes_of(lines[0]) & nodes_of(lines[1])) == 1
    (node,) = nodes_of(lines[0]) & nodes_of(lines[1])
    assert np.linalg.norm(np.subtract(node, (500.0, 300.0, 0.0))) <= 0.05 + 1e-12


def wall(name: str, marker: int, origin, axes) -> Sheet:
    return Sheet(name, marker, "boundary", PlaneFrame(np.array(origin, float), np.array(axes, float)), None, LENGTH)


def test_a_weld_never_takes_a_node_off_a_wall_it_lies_on():
    # F (z = 0) meets the walls x = 500 and y = 300; their lines end 0.05 apart near the corner (below the weld
    # reach, 0.2) without the walls meeting there.  Welded, one end would leave its wall's plane: both stay.
    sheets = [square_sheet(), wall("W1", 2, (500, 0, 0), [[0, 1, 0], [0, 0, 1], [1, 0, 0]]),
              wall("W2", 3, (0, 300, 0), [[1, 0, 0], [0, 0, 1], [0, -1, 0]])]
    a = Line((0, 1), np.array([[500.0, 100, 0], [500, 200, 0], [500, 300.05, 0]]), False)
    b = Line((0, 2), np.array([[500.05, 300, 0], [700, 300, 0], [900, 300, 0]]), False)
    lines, _, _ = arrange_lines([a, b], [], sheets, tol=1e-6)
    np.testing.assert_array_equal(lines[0].points[:, 0], 500.0)
    np.testing.assert_array_equal(lines[1].points[:, 1], 300.0)
    assert not nodes_of(lines[0]) & nodes_of(lines[1])
    # The same ends on a free surface's lines (not exact: cut from a fit's working mesh) are welded, as before.
    free = [square_sheet(), other_sheet(), third_sheet()]
    welded, _, _ = arrange_lines([Line((0, 1), a.points, False), Line((0, 2), b.points, False)], [], free, tol=1e-6)
    assert len(nodes_of(welded[0]) & nodes_of(welded[1])) == 1


def test_a_node_on_another_segment_becomes_a_node_of_it():
    sheets = [square_sheet(), other_sheet(), third_sheet()]
    # b ends 0.05 off a's chord between a's nodes (a T-junction): a gets b's end as a node.
    a = Line((0, 1), np.array([[100.0, 300, 0], [900, 300, 0]]), False)
    b = Line((0, 2), np.array([[500.0, 300.05, 0], [500, 900, 0]]), False)
    lines, _, _ = arrange_lines([a, b], [], sheets, tol=1e-6)
    assert (500.0, 300.05, 0.0) in nodes_of(lines[0])


def test_the_arrangement_is_a_fixed_point_without_crossings_left():
    sheets = [square_sheet(), other_sheet(), third_sheet()]
    loop = Line((0, 0), sheets[0].loops[0].copy(), True, np.zeros(0, dtype=np.int64))
    a = Line((0, 1), np.column_stack([np.linspace(150.0, 1300.0, 7), np.full(7, 0.05), np.zeros(7)]), False)
    b = Line((0, 2), np.array([[500.0, -200, 0], [500, 250, 0], [500, 420, 0], [500, 900, 0]]), False)
    lines, loops, _ = arrange_lines([a, b], [loop], sheets, tol=1e-6)
    again, loops_again, cuts = arrange_lines(lines, loops, sheets, tol=1e-6)
    assert cuts == {} and all(x is y for x, y in zip(again + loops_again, lines + loops))
    # Every pair of segments on F either shares a node or does not touch.
    from foldmesh.geometry.segments import polyline_segments, self_crossings
    segs = np.vstack([polyline_segments(line.points, line.closed) for line in lines + loops])[:, :, :2]
    for i, j, s, t in self_crossings(segs, eps=0.0):
        assert min(s, 1 - s) == 0.0 or min(t, 1 - t) == 0.0


def partner(k: int) -> Sheet:
    """An unbounded vertical plane (it holds one line only, so nothing is arranged on it)."""
    angle = 0.3 * k
    axes = np.array([[np.cos(angle), np.sin(angle), 0.0], [0.0, 0.0, 1.0], [np.sin(angle), -np.cos(angle), 0.0]])
    return Sheet(f"P{k}", k + 1, "fault", PlaneFrame(np.zeros(3), axes), None, LENGTH)


polylines = st.lists(st.lists(st.tuples(st.floats(20.0, 980.0), st.floats(20.0, 980.0)), min_size=2, max_size=5),
                     min_size=2, max_size=4)


@settings(max_examples=40, deadline=None)
@given(polylines)
def test_random_lines_become_one_planar_arrangement_and_a_fixed_point(nodes):
    sheets = [square_sheet()] + [partner(k) for k in range(1, len(nodes) + 1)]
    lines = [Line((0, k + 1), np.column_stack([np.array(p), np.zeros(len(p))]), False) for k, p in enumerate(nodes)
             if np.linalg.norm(np.diff(np.array(p), axis=0), axis=1).min() > 1.0]
    loop = Line((0, 0), sheets[0].loops[0].copy(), True, np.zeros(0, dtype=np.int64))
    out, loops, _ = arrange_lines(lines, [loop], sheets, tol=1e-6)
    # Every two segments on the sheet that meet share a node there: no crossing, no T-junction left.
    from foldmesh.geometry.segments import polyline_segments, self_crossings
    segs = np.vstack([polyline_segments(line.points, line.closed) for line in out + loops])
    for i, j, s, t in self_crossings(segs[:, :, :2], eps=0.0):
        ends_i, ends_j = segs[int(i)].round(9).tolist(), segs[int(j)].round(9).tolist()
        assert any(p in ends_j for p in ends_i)
    # The result is a fixed point: arranged again, nothing changes.
    again, loops_again, _ = arrange_lines(out, loops, sheets, tol=1e-6)
    assert all(x is y for x, y in zip(again + loops_again, out + loops))


near_lines = st.tuples(st.tuples(*[st.floats(100.0, 900.0)] * 4),
                       st.lists(st.tuples(st.floats(0.0, 1.0), st.floats(-0.3, 0.3), st.floats(100.0, 900.0),
                                          st.floats(100.0, 900.0)), min_size=1, max_size=3))


@settings(max_examples=60, deadline=None)
@given(near_lines)
def test_random_wall_lines_keep_every_node_on_their_walls(lines_in):
    # Straight lines on F, each where F meets its own wall (a vertical plane through it), each after the first
    # starting a little (within the weld reach, 0.2, or farther) off a point of the one before: welds, T-junctions
    # and crossings among them may not take a node off its wall (a crossing of two lines is on both walls).
    first, rest = lines_in
    sheets, lines = [square_sheet()], []

    def add(start, end):
        d = np.array([end[0] - start[0], end[1] - start[1], 0.0])
        if np.linalg.norm(d) < 50.0:
            return
        u = d / np.linalg.norm(d)
        sheets.append(wall(f"W{len(sheets)}", len(sheets) + 1, (start[0], start[1], 0.0),
                           [u, [0, 0, 1], np.cross(u, [0, 0, 1])]))
        t = np.linspace(0.0, 1.0, 5)[:, None]
        lines.append(Line((0, len(sheets) - 1), np.array([start[0], start[1], 0.0]) + t * d, False))

    add(first[:2], first[2:])
    for at, gap, x1, y1 in rest:
        if not lines:
            break
        a, b = lines[-1].points[0], lines[-1].points[-1]
        normal = np.cross(b - a, [0, 0, 1]) / np.linalg.norm(b - a)
        add(a + at * (b - a) + gap * normal, (x1, y1))
    assume(len(lines) >= 2)
    out, _, _ = arrange_lines(lines, [], sheets, tol=1e-6)
    for line in out:
        assert np.abs(sheets[line.pair[1]].offset(line.points)).max() <= 1e-6
    # Still one planar arrangement: two segments that cross share a node there.
    from foldmesh.geometry.segments import polyline_segments, self_crossings
    segs = np.vstack([polyline_segments(line.points, line.closed) for line in out])
    for i, j, s, t in self_crossings(segs[:, :, :2], eps=0.0):
        ends_i, ends_j = segs[int(i)].round(6).tolist(), segs[int(j)].round(6).tolist()
        assert any(p in ends_j for p in ends_i)


def ridge_sheet():
    """A triangulated source bent along the ridge x = 500 (z = 20 there, 0 at x = 0 and 1000): four triangles."""
    from foldmesh.boundary import mesh_loops
    from foldmesh.surface.triangulated import sheet_from_mesh
    from foldmesh.unfold import parameterize

    vertices = np.array([[0, 0, 0], [500, 0, 20], [1000, 0, 0], [0, 1000, 0], [500, 1000, 20], [1000, 1000, 0]],
                        float)
    faces = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    frame, _ = parameterize(vertices, method="pca")
    return sheet_from_mesh("F", 1, "fault", vertices, faces, mesh_loops(vertices, faces), frame, LENGTH,
                           unfold="pca")


def ridge_height(x):
    return 20.0 * (1.0 - np.abs(np.asarray(x) - 500.0) / 500.0)


def test_a_weld_never_cuts_a_line_across_a_bend_of_its_triangulated_source():
    # F's line with the plane y = 300 has a node wherever it crosses an input edge (the ridge x = 500 and the two
    # diagonals, x = 150 and 650), and one 0.15 short of the ridge (below the weld
    # reach, 0.2).  Welded, the chord from the remaining node to the next would cut under the ridge by 6e-3 (far
    # above the snap distance, 1e-6; the old rule allowed the loop snap distance, 0.1): both nodes stay.
    sheets = [ridge_sheet(), Sheet("G", 2, "fault", PlaneFrame(np.array([0.0, 300, 0]),
                                                                 np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])),
                                   None, LENGTH)]
    assert sheets[0].keeps_input
    x = np.array([100.0, 150.0, 300.0, 499.85, 500.0, 650.0, 700.0, 900.0])
    line = Line((0, 1), np.column_stack([x, np.full(len(x), 300.0), ridge_height(x)]), False,
                np.arange(len(x), dtype=np.int64))
    lines, _, _ = arrange_lines([line], [], sheets, tol=1e-6)
    (kept,) = lines
    assert len(kept.points) == len(x) and np.any(kept.points[:, 0] == 500.0)
    # Every chord follows F within the snap distance, at the ridge too.
    steps = np.linspace(0.0, 1.0, 101)[:, None, None]
    along = (kept.points[:-1] * (1 - steps) + kept.points[1:] * steps).reshape(-1, 3)
    assert np.abs(along[:, 2] - ridge_height(along[:, 0])).max() <= 1e-6
    # Two nodes as close on one facet (no bend between them) are welded as before.
    x = np.array([100.0, 150.0, 300.0, 399.85, 400.0, 500.0, 650.0, 700.0, 900.0])
    flat = Line((0, 1), np.column_stack([x, np.full(len(x), 300.0), ridge_height(x)]), False,
                np.arange(len(x), dtype=np.int64))
    (welded,), _, _ = arrange_lines([flat], [], sheets, tol=1e-6)
    assert len(welded.points) == len(x) - 1
