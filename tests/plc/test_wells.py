"""Wells as 1D constraints: crossings with surfaces, inserted and resampled nodes, segments on the PLC vertices."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import distance_to_polylines

from foldmesh.plc import attach_segments, segment_triangle_crossings, well_nodes
from foldmesh.plc.wells import insert_nodes
from foldmesh.surface import grid_mesh

TOL = 1e-6
LOWER, UPPER = np.array([0.0, 0.0, -1000.0]), np.array([2000.0, 1500.0, 0.0])


def _plane(z, *, slope=0.0, lower=(-100.0, -100.0), upper=(2100.0, 1600.0), spacing=250.0):
    """A plane z + slope * x as a grid mesh: (vertices, faces)."""
    uv, faces = grid_mesh(np.asarray(lower), np.asarray(upper), spacing)
    return np.column_stack([uv, z + slope * uv[:, 0]]), faces


SQUARE = (np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0]], float), np.array([[0, 1, 2], [0, 2, 3]]))


@pytest.mark.parametrize("well, expected", [
    ([[3, 4, 5], [3, 4, -5]], [[0, 0.5, 3, 4, 0]]),  # vertical, through a triangle
    ([[5, 5, 5], [5, 5, -5]], [[0, 0.5, 5, 5, 0]]),  # through the shared diagonal: once
    ([[1, 1, 2], [5, 3, -6]], [[0, 0.25, 2, 1.5, 0]]),  # oblique
    ([[2, 2, 3], [2, 2, 0]], [[0, 1.0, 2, 2, 0]]),  # ending on the surface
    ([[1, 1, 1], [4, 4, -2], [8, 6, 2]], [[0, 1 / 3, 2, 2, 0], [1, 0.5, 6, 5, 0]]),  # down and up again
    ([[20, 20, 5], [20, 20, -5]], []),  # beside it
    ([[1, 1, 0], [9, 2, 0]], []),  # in its plane: no transversal crossing
])
def test_crossings_of_a_square_against_hand_computed_points(well, expected):
    vertices, faces = SQUARE
    found = segment_triangle_crossings(np.array(well, float), vertices, faces, tol=TOL)
    assert found.shape == (len(expected), 5)
    if expected:
        assert found == pytest.approx(np.array(expected, float), abs=1e-12)


def test_a_crossing_at_a_survey_station_is_found_once():
    vertices, faces = SQUARE
    well = np.array([[2.0, 2.0, 3.0], [2.0, 2.0, 0.0], [2.0, 2.0, -3.0]])  # the middle station lies on the square
    found = segment_triangle_crossings(well, vertices, faces, tol=TOL)
    assert len(found) == 1 and found[0, 2:] == pytest.approx([2.0, 2.0, 0.0])
    _, crossings = well_nodes(well, [SQUARE], lambda k, p: np.ones(len(p), bool), lower=[-1.0, -1.0, -5.0],
                              upper=[11.0, 11.0, 5.0], length=1.0, tol=TOL)
    assert len(crossings[0]) == 1  # what summary.json reports as the well's crossings with this surface


def test_a_crossing_through_a_vertex_shared_by_six_triangles_is_found_once():
    vertices, faces = _plane(-400.0)
    node = vertices[np.argmin(np.linalg.norm(vertices[:, :2] - [900.0, 650.0], axis=1))]
    assert np.count_nonzero(np.any(faces == np.flatnonzero(np.all(vertices == node, axis=1))[0], axis=1)) >= 3
    well = np.array([node + [0, 0, 100], node - [0, 0, 100]])
    found = segment_triangle_crossings(well, vertices, faces, tol=TOL)
    assert len(found) == 1 and found[0, 2:] == pytest.approx(node)


def test_crossings_of_a_long_deviated_well_with_a_tilted_plane_lie_on_both():
    vertices, faces = _plane(-700.0, slope=0.1)
    x = np.linspace(100.0, 1900.0, 40)
    well = np.column_stack([x, 300 + 0.2 * x, -300 - 0.5 * x + 150 * np.sin(x / 150)])
    found = segment_triangle_crossings(well, vertices, faces, tol=TOL)
    assert len(found) >= 1
    xyz = found[:, 2:]
    assert xyz[:, 2] == pytest.approx(-700 + 0.1 * xyz[:, 0], abs=1e-9)  # on the plane
    seg, t = found[:, 0].astype(int), found[:, 1]
    assert xyz == pytest.approx(well[seg] + t[:, None] * (well[seg + 1] - well[seg]), abs=1e-9)
    # Each crossing is a sign change of the height above the plane, and every sign change is found.
    height = well[:, 2] - (-700 + 0.1 * well[:, 0])
    assert len(found) == np.count_nonzero(np.sign(height[:-1]) != np.sign(height[1:]))
    assert np.all(np.diff(seg + t) > 0)  # ordered along the well


def test_insert_nodes_adds_crossings_and_snaps_those_at_a_node():
    points = np.array([[0.0, 0.0, 10.0], [0.0, 0.0, 0.0], [0.0, 0.0, -10.0]])
    crossings = np.array([[0, 0.3, 0.0, 0.0, 7.0], [1, 1e-8, 1e-7, 0.0, 0.0]])
    nodes, fixed = insert_nodes(points, crossings, tol=TOL)
    assert nodes.tolist() == [[0.0, 0.0, 10.0], [0.0, 0.0, 7.0], [1e-7, 0.0, 0.0], [0.0, 0.0, -10.0]]
    assert fixed.tolist() == [0, 1, 2, 3]  # trajectory vertices and crossings are all fixed
    assert np.array_equal(points[1], [0.0, 0.0, 0.0])  # the input is not modified


def _deviated_well():
    """From 100 m above the box down to 100 m below it, with two survey stations inside."""
    return np.array([[500.0, 500.0, 100.0], [500.0, 500.0, -300.0], [900.0, 600.0, -900.0], [1200.0, 600.0, -1100.0]])


def test_well_nodes_are_clipped_spaced_and_keep_stations_and_crossings():
    well = _deviated_well()
    meshes = [_plane(-400.0), _plane(-700.0, slope=0.1)]
    pieces, crossings = well_nodes(well, meshes, lambda k, p: np.full(len(p), k == 0), lower=LOWER, upper=UPPER,
                                   length=50.0, tol=TOL)
    assert len(pieces) == 1
    nodes = pieces[0]
    assert nodes[0] == pytest.approx([500.0, 500.0, 0.0]) and nodes[-1] == pytest.approx([1050.0, 600.0, -1000.0])
    for station in well[1:3]:  # every vertex of the trajectory inside the box stays a node, exactly
        assert np.any(np.all(nodes == station, axis=1))
    crossing = np.array([500.0 + 400.0 / 6, 500.0 + 100.0 / 6, -400.0])  # 1/6 of the way to the next station
    assert list(crossings) == [0] and crossings[0] == pytest.approx(crossing[None])
    assert np.linalg.norm(nodes - crossings[0][0], axis=1).min() == 0.0  # the crossing is a node
    steps = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    # Each stretch between fixed nodes is cut into round(stretch / length) equal parts; none here is under 180 m.
    assert steps.max() <= 1.5 * 50.0 and steps.min() >= 180.0 / 4
    assert distance_to_polylines(nodes, [np.vstack([well, well[::-1][1:-1]])]).max() < 1e-9  # on the trajectory


def test_a_well_outside_the_box_has_no_nodes_and_one_leaving_and_returning_has_two_pieces():
    outside = np.array([[3000.0, 0.0, -10.0], [3000.0, 0.0, -900.0]])
    pieces, crossings = well_nodes(outside, [_plane(-400.0)], lambda k, p: np.ones(len(p), bool), lower=LOWER,
                                   upper=UPPER, length=50.0, tol=TOL)
    assert pieces == [] and crossings == {}
    u_turn = np.array([[1800.0, 100.0, -200.0], [2200.0, 100.0, -300.0], [1800.0, 100.0, -400.0]])
    pieces, _ = well_nodes(u_turn, [], lambda k, p: np.ones(len(p), bool), lower=LOWER, upper=UPPER, length=50.0,
                           tol=TOL)
    assert len(pieces) == 2
    assert pieces[0][-1][0] == pytest.approx(2000.0) and pieces[1][0][0] == pytest.approx(2000.0)


def test_attach_segments_reuses_vertices_within_tol_and_appends_the_rest():
    vertices = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, -3.0]])
    chain = np.array([[0.0, 10.0, -3.0 + 0.1 * TOL], [0.0, 10.0, -5.0], [0.0, 10.0, -7.0], [1.0, 0.0, 0.0]])
    second = np.array([[10.0, 0.0, 0.0], [10.0, 0.0, -4.0]])
    out, segments, ids = attach_segments(vertices, [chain, second], tol=TOL)
    assert np.array_equal(out[:3], vertices) and np.array_equal(out[3:], [chain[1], chain[2], chain[3], second[1]])
    assert ids[0].tolist() == [2, 3, 4, 5] and ids[1].tolist() == [1, 6]
    assert segments.tolist() == [[2, 3], [3, 4], [4, 5], [1, 6]]
    assert attach_segments(vertices, [], tol=TOL)[1].shape == (0, 2)
