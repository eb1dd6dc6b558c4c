"""Checks after meshing: positive tets that fill the box, and wells that are chains of tet edges at their nodes."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import UTM, cube_tets, tet_signed_volumes

from foldmesh.datatypes import PLC
from foldmesh.errors import MeshingError
from foldmesh.model import Box
from foldmesh.tol import Tolerance
from foldmesh.volume import check_volume, well_report

LOWER, UPPER = (0.0, 0.0, -600.0), (900.0, 600.0, 0.0)
BOX = Box(LOWER, UPPER)
TOL = Tolerance(scale=BOX.diagonal)
SHAPE = (3, 3, 3)


@pytest.fixture(scope="module")
def cube():
    """The box as 162 Kuhn tets (cells 300 x 200 x 200), all positive."""
    points, tets = cube_tets(SHAPE, LOWER, UPPER)
    return points, tets, tet_signed_volumes(points, tets)


def _node(i, j, k):
    return (i * (SHAPE[1] + 1) + j) * (SHAPE[2] + 1) + k


# --- check_volume --------------------------------------------------------------------------------


def test_an_exact_tiling_of_the_box_passes_both_checks(cube):
    _, _, volumes = cube
    assert volumes.sum() == pytest.approx(BOX.volume, rel=1e-12)
    assert check_volume(volumes, BOX, TOL) == ["positive_volumes", "fills_domain"]
    assert check_volume(volumes, BOX, TOL, mesher="tetwild") == ["positive_volumes", "fills_domain"]


def test_a_negative_tet_is_refused(cube):
    points, tets, _ = cube
    flipped = tets.copy()
    flipped[[5, 40]] = flipped[[5, 40]][:, [1, 0, 2, 3]]
    with pytest.raises(MeshingError, match="^2 tetrahedra have zero or negative volume"):
        check_volume(tet_signed_volumes(points, flipped), BOX, TOL)


def test_a_flat_tet_is_refused(cube):
    _, _, volumes = cube
    with pytest.raises(MeshingError, match="^1 tetrahedra have zero or negative volume"):
        check_volume(np.append(volumes, 0.0), BOX, TOL)


def test_a_flat_tet_is_placed_in_the_users_frame_and_the_repair_named(cube):
    points, tets, volumes = cube
    # Tet 7 made flat (its fourth corner onto its first): the message gives its place (plus the origin) and, without
    # the MMG stage, that its repair removes such tetrahedra.
    flat = tets.copy()
    flat[7, 3] = flat[7, 0]
    origin = np.array([5.0e5, 7.0e6, 0.0])
    place = points[flat[7]].mean(axis=0) + origin
    with pytest.raises(MeshingError, match=r"^1 tetrahedra have zero or negative volume, first near \[") as error:
        check_volume(tet_signed_volumes(points, flat), BOX, TOL, points=points, tets=flat, origin=origin,
                     optimize="none")
    numbers = [float(v) for v in str(error.value).split("[")[1].split("]")[0].split(",")]
    np.testing.assert_allclose(numbers, place, rtol=1e-9)
    assert 'optimize = "mmg"' in str(error.value)
    with pytest.raises(MeshingError, match="another refine_length"):
        check_volume(tet_signed_volumes(points, flat), BOX, TOL, points=points, tets=flat)


def test_a_missing_tet_leaves_a_hole_that_is_refused(cube):
    _, _, volumes = cube
    with pytest.raises(MeshingError, match=r"the tetrahedra fill 3\.2\d*e\+08 of the domain's 3\.24e\+08: the mesh "
                                           r"has holes or overlaps"):
        check_volume(volumes[1:], BOX, TOL)


@pytest.mark.parametrize("factor, passes", [(0.9, True), (1.1, False)])
def test_tetgen_may_miss_the_box_volume_by_the_fill_tolerance_only(cube, factor, passes):
    _, _, volumes = cube
    scaled = volumes * (1 + factor * TOL.fill_volume)
    if passes:
        assert check_volume(scaled, BOX, TOL) == ["positive_volumes", "fills_domain"]
    else:
        with pytest.raises(MeshingError, match="holes or overlaps"):
            check_volume(scaled, BOX, TOL)


def test_tetwild_may_miss_it_by_its_envelope_over_the_walls(cube):
    _, _, volumes = cube
    walls = 2 * (900 * 600 + 600 * 600 + 900 * 600)  # m^2
    allowed = TOL.envelope_distance * walls
    grown = volumes * (1 + 0.9 * allowed / BOX.volume)
    assert check_volume(grown, BOX, TOL, mesher="tetwild") == ["positive_volumes", "fills_domain"]
    with pytest.raises(MeshingError):
        check_volume(grown, BOX, TOL)  # far beyond TetGen's tolerance
    with pytest.raises(MeshingError):
        check_volume(volumes * (1 + 1.1 * allowed / BOX.volume), BOX, TOL, mesher="tetwild")


# --- well_report ---------------------------------------------------------------------------------


def _plc(points):
    return PLC(points, np.array([[0, 1, 2]]), np.array([1]))


def test_a_well_along_tet_edges_is_covered_and_measured(cube):
    points, tets, _ = cube
    diagonal = np.array([_node(i, i, i) for i in range(4)])  # every cell's main diagonal is a Kuhn tet edge
    crossings = {"W": {"H1": 1}}
    (entry,) = well_report([("W", diagonal)], crossings, points, tets, _plc(points), TOL)
    assert entry["name"] == "W" and entry["nodes"] == diagonal.tolist()
    assert entry["segments"] == 3 and entry["covered"] == 3 and entry["coverage"] == 1.0
    assert entry["length"] == pytest.approx(3 * np.sqrt(300**2 + 200**2 + 200**2), rel=1e-12)
    assert entry["surface_crossings"] == {"H1": 1}


def test_the_chains_of_one_well_are_summed(cube):
    points, tets, _ = cube
    first = np.array([_node(0, 0, 0), _node(1, 0, 0), _node(2, 0, 0)])
    second = np.array([_node(3, 3, 3), _node(3, 3, 2)])
    report = well_report([("W", first), ("W", second), ("V", first[:2])], {}, points, tets, _plc(points), TOL)
    assert [e["name"] for e in report] == ["W", "V"]
    w = report[0]
    assert w["nodes"] == first.tolist() + second.tolist() and w["segments"] == 3 and w["coverage"] == 1.0
    assert w["length"] == pytest.approx(2 * 300.0 + 200.0)
    assert w["surface_crossings"] == {}


def test_no_wells_no_report(cube):
    points, tets, _ = cube
    assert well_report([], {}, points, tets, _plc(points), TOL) == []


def test_a_segment_that_is_not_a_tet_edge_is_refused_naming_the_well(cube):
    points, tets, _ = cube
    # The face diagonal from (1, 0, 0) to (0, 1, 0) of the first cell is not an edge of its Kuhn tets.
    chain = np.array([_node(0, 0, 0), _node(1, 0, 0), _node(0, 1, 0)])
    with pytest.raises(MeshingError, match=r"^well 'GT1': 1 of its segments are not edges of the tetrahedral mesh"):
        well_report([("GT1", chain)], {}, points, tets, _plc(points), TOL)


def test_a_moved_node_is_refused_naming_the_well(cube):
    points, tets, _ = cube
    chain = np.array([_node(i, i, i) for i in range(4)])
    q = TOL.quantum()
    moved = points.copy()
    moved[chain[2]] += [0.0, 0.0, 0.6 * q]  # within the snapping quantum: TetGen saw the snapped vertex
    assert well_report([("GT1", chain)], {}, moved, tets, _plc(points), TOL)[0]["coverage"] == 1.0
    moved[chain[2]] += [0.0, 0.0, 0.6 * q]
    with pytest.raises(MeshingError, match=r"^well 'GT1': its nodes moved in the volume mesh"):
        well_report([("GT1", chain)], {}, moved, tets, _plc(points), TOL)


def test_the_report_is_the_same_at_utm_coordinates(cube):
    points, tets, _ = cube
    chain = np.array([_node(i, i, i) for i in range(4)])
    here = well_report([("W", chain)], {}, points, tets, _plc(points), TOL)
    shifted = points + np.asarray(UTM)
    there = well_report([("W", chain)], {}, shifted, tets, _plc(shifted), TOL)
    assert there[0]["length"] == pytest.approx(here[0]["length"], rel=1e-9)
    assert there[0]["coverage"] == here[0]["coverage"] == 1.0
