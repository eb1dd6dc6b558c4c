"""assemble_plc: the conformed pieces welded into one checked PLC, surface names per marker, wells attached."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import UTM

from foldmesh.datatypes import PlaneFrame
from foldmesh.errors import PLCError
from foldmesh.plc import Network, assemble_plc
from foldmesh.plc.assemble import edge_incidence
from foldmesh.plc.wells import WellChains
from foldmesh.surface import Sheet, box_face_sheets
from foldmesh.tol import Tolerance

LOWER, UPPER = np.array([0.0, 0.0, -600.0]), np.array([1000.0, 800.0, 0.0])
TOL = Tolerance(scale=float(np.linalg.norm(UPPER - LOWER)))
ORIGIN = np.asarray(UTM)
CENTRE = np.array([200.0, 300.0, -300.0])  # a vertex of the horizon, where the well crosses it


def _sheets(*, finite_patch=False):
    frame = PlaneFrame(np.array([500.0, 400.0, -300.0]), np.eye(3))
    horizon = Sheet("H", 1, "horizon", frame, None, 100.0)
    patch = Sheet("P", 8, "fault", PlaneFrame(np.array([700.0, 400.0, -300.0]), np.eye(3)[[1, 2, 0]]), None, 100.0)
    if finite_patch:
        patch = dataclasses.replace(patch, loops=(np.array([[700.0, 300, -400], [700, 500, -400], [700, 400, -200]]),))
    return [horizon] + box_face_sheets(LOWER, UPPER, first_marker=2, length=100.0) + [patch]


def _rect(corners, marker, jitter=0.0, seed=0):
    """A quadrilateral (4, 3) as two triangles with its own vertex copies, optionally jittered."""
    vertices = np.asarray(corners, float) + jitter * np.random.default_rng(seed).uniform(-1, 1, (4, 3))
    return vertices, np.array([[0, 1, 2], [0, 2, 3]]), marker


def _pieces():
    """A box split at z = -300 by the horizon (marker 1, four triangles fanned round CENTRE); walls 2..7.

    Every wall is given below and above the horizon as separate pieces with their own copies of the vertices,
    some moved by a third of the merge distance, as conform_surfaces hands them over.
    """
    (x0, y0, z0), (x1, y1, z1) = LOWER, UPPER
    zm = -300.0
    square = np.array([[x0, y0, zm], [x1, y0, zm], [x1, y1, zm], [x0, y1, zm]])
    fan = np.vstack([square, CENTRE])
    pieces = [(fan, np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]), 1)]
    noise = TOL.merge_distance / 3
    for lo, hi, k in ((z0, zm, 0), (zm, z1, 1)):
        pieces += [
            _rect([[x0, y0, lo], [x0, y1, lo], [x0, y1, hi], [x0, y0, hi]], 2, noise, k),
            _rect([[x1, y0, lo], [x1, y0, hi], [x1, y1, hi], [x1, y1, lo]], 3, noise, k + 2),
            _rect([[x0, y0, lo], [x0, y0, hi], [x1, y0, hi], [x1, y0, lo]], 4),
            _rect([[x0, y1, lo], [x1, y1, lo], [x1, y1, hi], [x0, y1, hi]], 5),
        ]
    pieces += [_rect([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0]], 6),
               _rect([[x0, y0, z1], [x0, y1, z1], [x1, y1, z1], [x1, y0, z1]], 7, noise, 9)]
    return pieces


def _network(chains=()):
    return Network([], 0, np.zeros((0, 3)), wells=WellChains(list(chains)))


def test_the_pieces_are_welded_into_one_closed_plc_with_a_marker_per_surface():
    out = assemble_plc(_pieces(), _sheets(), _network(), origin=ORIGIN, tol=TOL)
    plc = out.plc
    assert len(plc.vertices) == 12 + 1  # the box corners, the horizon's 4 corners and its centre
    assert len(plc.triangles) == 4 + 4 * 2 * 2 + 2 * 2
    assert np.bincount(plc.markers).tolist() == [0, 4, 4, 4, 4, 4, 2, 2]
    _, counts, _ = edge_incidence(plc.triangles)
    assert counts.min() >= 2  # closed: the horizon's rim edges are shared by three triangles
    assert out.checks == ["non_degenerate", "closed", "no_self_intersections"]
    assert out.names == {1: "H", 2: "domain_xmin", 3: "domain_xmax", 4: "domain_ymin", 5: "domain_ymax",
                         6: "domain_zmin", 7: "domain_zmax", 8: "P"}
    assert out.well_ids == [] and plc.segments.shape == (0, 2)
    # Welding keeps the first copy of each vertex exactly: the horizon's corners and centre, unjittered.
    assert np.array_equal(plc.vertices[:5], _pieces()[0][0])


def test_wells_are_attached_as_segments_reusing_the_surface_vertex_they_cross():
    nodes = np.array([[200.0, 300.0, 0.0], [200.0, 300.0, -150.0], CENTRE + 0.2 * TOL.merge_distance,
                      [200.0, 300.0, -450.0], [200.0, 300.0, -600.0]])
    out = assemble_plc(_pieces(), _sheets(), _network([("W", nodes)]), origin=ORIGIN, tol=TOL)
    plc = out.plc
    ((name, ids),) = out.well_ids
    assert name == "W" and len(ids) == 5
    assert np.array_equal(plc.vertices[ids[2]], CENTRE)  # the horizon's vertex, not a new one
    assert ids[2] < 13 and np.all(ids[[0, 1, 3, 4]] >= 13)
    assert np.array_equal(plc.vertices[ids[[0, 1, 3, 4]]], nodes[[0, 1, 3, 4]])
    assert plc.segments.tolist() == np.column_stack([ids[:-1], ids[1:]]).tolist()
    assert len(plc.triangles) == 24  # the triangles are untouched


def test_a_surface_that_ends_inside_the_domain_is_refused_naming_it_in_model_coordinates():
    pieces = _pieces() + [_rect(PATCH, 8)]
    with pytest.raises(PLCError, match=r"not closed: 4 edge\(s\) belong to one triangle only, on surface\(s\) "
                                       r"\['P'\], first near \[") as caught:
        assemble_plc(pieces, _sheets(), _network(), origin=ORIGIN, tol=TOL)
    where = np.array([float(v) for v in str(caught.value).split("near [")[1].split("]")[0].split(",")])
    assert where[0] - ORIGIN[0] == pytest.approx(700.0, abs=1e-3)


PATCH = [[700.0, 300, -250], [700, 500, -250], [700, 500, -100], [700, 300, -100]]  # above the horizon


def test_a_finite_sheet_may_have_free_edges():
    # A planar patch that dies out inside the volume: its own loop, not the walls, bounds it.
    pieces = _pieces() + [_rect(PATCH, 8)]
    out = assemble_plc(pieces, _sheets(finite_patch=True), _network(), origin=ORIGIN, tol=TOL)
    assert np.count_nonzero(out.plc.markers == 8) == 2
    assert out.checks == ["non_degenerate", "closed", "no_self_intersections"]


def test_a_hole_in_a_wall_is_refused_naming_the_wall():
    pieces = _pieces()
    vertices, triangles, marker = pieces[-1]
    pieces[-1] = (vertices, triangles[:1], marker)  # half of the top wall missing
    with pytest.raises(PLCError, match=r"on surface\(s\) \['domain_xmax', 'domain_ymin', 'domain_zmax'\]"):
        assemble_plc(pieces, _sheets(), _network(), origin=ORIGIN, tol=TOL)


def test_a_surface_crossing_another_without_a_line_is_refused_naming_both():
    # A finite patch through the horizon that was never cut by it (no intersection line): the PLC intersects itself.
    crossing = _rect([[700.0, 300, -400], [700, 500, -400], [700, 500, -200], [700, 300, -200]], 8)
    with pytest.raises(PLCError, match=r"intersects itself: 2 triangle pair\(s\), first between surface\(s\) "
                                       r"\['H', 'P'\] near \[") as caught:
        assemble_plc(_pieces() + [crossing], _sheets(finite_patch=True), _network(), origin=ORIGIN, tol=TOL)
    where = np.array([float(v) for v in str(caught.value).split("near [")[1].split("]")[0].split(",")])
    assert where[2] - ORIGIN[2] == pytest.approx(-300.0, abs=1e-3)  # a horizon triangle, in model coordinates
