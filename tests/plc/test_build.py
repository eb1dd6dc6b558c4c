"""The intersection network of a model: lines on both their surfaces, triple points where three meet, wells, and
the refusal of two horizons that cross inside the domain."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from helpers import UTM

from foldmesh.datatypes import PlaneFrame, Polyline
from foldmesh.errors import IntersectionError
from foldmesh.model import Box
from foldmesh.plc import build_network
from foldmesh.surface import Sheet, box_face_sheets
from foldmesh.tol import Tolerance

BOX = Box((0.0, 0.0, -600.0), (1000.0, 800.0, 0.0))
TOL = Tolerance(scale=BOX.diagonal)
ORIGIN = np.asarray(UTM)
LENGTH = 100.0


def plane_sheet(name, marker, role, point, normal, length=LENGTH):
    """A planar sheet through ``point`` with unit ``normal`` (its frame's third axis)."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    helper = [0.0, 1.0, 0.0] if abs(n[1]) < 0.9 else [1.0, 0.0, 0.0]
    e1 = np.cross(helper, n)
    e1 /= np.linalg.norm(e1)
    return Sheet(name, marker, role, PlaneFrame(np.asarray(point, float), np.vstack([e1, np.cross(n, e1), n])),
                 None, length)


def with_walls(*sheets):
    return list(sheets) + box_face_sheets(BOX.lower, BOX.upper, first_marker=len(sheets) + 1, length=LENGTH)


#: A horizon z = -300 + 0.1 (x - 500) and a fault x = 500 + 0.3 (z + 300) dipping ~73 degrees.
HORIZON = plane_sheet("H", 1, "horizon", (500, 400, -300), (-0.1, 0, 1))
FAULT = plane_sheet("F", 2, "fault", (500, 400, -300), (1, 0, -0.3))
WELL = Polyline(np.array([[200.0, 300.0, 50.0], [200.0, 300.0, -700.0]]), name="W")


@pytest.fixture(scope="module")
def network():
    sheets = with_walls(HORIZON, FAULT)
    return sheets, build_network(sheets, {}, BOX, wells=[WELL], well_lengths=[60.0], origin=ORIGIN, tol=TOL)


def _plane_triple_points(sheets):
    """Points where three of the planar sheets meet inside the box, solved directly."""
    found = []
    for trio in itertools.combinations(sheets, 3):
        normals = np.array([s.frame.axes[2] for s in trio])
        if abs(np.linalg.det(normals)) < 1e-9:
            continue
        p = np.linalg.solve(normals, [n @ s.frame.origin for n, s in zip(normals, trio)])
        if BOX.contains(p[None], tol=1e-9 * TOL.scale)[0]:
            found.append(p)
    return np.unique(np.round(np.array(found), 9), axis=0)


def test_lines_are_the_pairs_of_surfaces_that_meet_in_the_domain(network):
    sheets, net = network
    names = {frozenset((sheets[a].name, sheets[b].name)) for a, b in (line.pair for line in net.lines)}
    walls = ("domain_xmin", "domain_xmax", "domain_ymin", "domain_ymax", "domain_zmin", "domain_zmax")
    edges = {frozenset(p) for p in itertools.combinations(walls, 2) if p[0][:-3] != p[1][:-3]}  # the 12 box edges
    expected = ({frozenset(("H", "F"))} | {frozenset(("H", w)) for w in walls[:4]}
                | {frozenset(("F", w)) for w in walls[2:]} | edges)
    assert names == expected and len(net.lines) == 21
    assert net.intersections == 21  # no finite sheet, so no boundary loops
    assert net.tips == {} and len(net.meshes) == len(sheets)


def test_every_line_lies_on_both_of_its_surfaces(network):
    sheets, net = network
    for line in net.lines:
        for k in line.pair:
            assert np.abs(sheets[k].offset(line.points)).max() <= 1e-12 * TOL.scale, (line.pair, k)
        # Kept a little past the walls (line_reach refine lengths), not further.
        reach = TOL.line_reach * LENGTH
        assert BOX.grown(reach * (1 + 1e-9)).contains(line.points).all()
        assert not BOX.contains(line.points[[0, -1]], tol=0.5 * reach).any()


def test_triple_points_are_where_three_surfaces_meet(network):
    sheets, net = network
    expected = _plane_triple_points(sheets)
    # 8 box corners, the horizon at 4 vertical edges, the fault at 4 horizontal ones, the horizon-fault line at
    # the two y walls.
    assert len(expected) == 18 and len(net.triple_points) == 18
    for p in net.triple_points:
        assert np.linalg.norm(expected - p, axis=1).min() <= 1e-9 * TOL.scale
        on = [k for k, s in enumerate(sheets) if abs(s.offset(p[None])[0]) <= 1e-9 * TOL.scale]
        assert len(on) >= 3
        # It is a fixed node, at identical coordinates, of every line between two of those surfaces.
        for line in net.lines:
            if set(line.pair) <= set(on):
                hits = np.flatnonzero(np.all(line.points == p, axis=1))
                assert len(hits) == 1 and hits[0] in line.fixed


def test_lines_are_resampled_at_the_finer_length_between_their_fixed_nodes(network):
    _, net = network
    for line in net.lines:
        steps = np.linalg.norm(np.diff(line.points, axis=0), axis=1)
        assert steps.max() <= 1.5 * LENGTH
        inner = steps[1:-1]  # between the two triple points on the walls, away from the clipped ends
        if len(inner):
            assert inner.min() >= 0.5 * LENGTH


def test_a_well_crossing_the_horizon_gets_the_crossing_as_a_node(network):
    sheets, net = network
    ((name, chain),) = net.wells.chains
    assert name == "W"
    # The clipped well ends on the top and bottom walls, which count as crossings too.
    assert net.wells.counts == {"W": {"H": 1, "domain_zmin": 1, "domain_zmax": 1}}
    (crossing,) = net.wells.crossings[0]
    assert crossing == pytest.approx([200.0, 300.0, -300.0 + 0.1 * (200.0 - 500.0)], abs=1e-9)
    assert np.any(np.all(chain == crossing, axis=1))
    # Clipped to the box, from the top to the bottom wall.
    assert chain[0] == pytest.approx([200.0, 300.0, 0.0]) and chain[-1] == pytest.approx([200.0, 300.0, -600.0])


# --- horizons that cross ---------------------------------------------------------------------------

#: Two horizons crossing along x = 800, z = -270 (H2: z = -270 - 0.1 (x - 800)).
H1 = plane_sheet("H1", 1, "horizon", (500, 400, -300), (-0.1, 0, 1))
H2 = plane_sheet("H2", 2, "horizon", (800, 400, -270), (0.1, 0, 1))


def test_two_horizons_crossing_inside_the_domain_are_refused_naming_both_and_a_point():
    with pytest.raises(IntersectionError, match=r"horizons 'H1' and 'H2' cross inside the domain near \[") as caught:
        build_network(with_walls(H1, H2), {}, BOX, origin=ORIGIN, tol=TOL)
    where = np.array([float(v) for v in re.search(r"near \[([^\]]*)\]", str(caught.value)).group(1).split(",")])
    local = where - ORIGIN  # the message is in model coordinates
    assert local[[0, 2]] == pytest.approx([800.0, -270.0], abs=0.01)
    assert BOX.contains(local[None])[0]
    assert "add data there, or trim the domain box" in str(caught.value)


def test_horizons_crossing_just_outside_the_walls_are_accepted():
    # Crossing at x = 1030, inside the lines' reach past the wall (50) but outside the domain.
    h2 = plane_sheet("H2", 2, "horizon", (1030, 400, -300 + 0.1 * 530), (0.1, 0, 1))
    net = build_network(with_walls(H1, h2), {}, BOX, origin=ORIGIN, tol=TOL)
    (line,) = [line for line in net.lines if line.pair == (0, 1)]
    assert line.points[:, 0] == pytest.approx(np.full(len(line.points), 1030.0))


@pytest.mark.parametrize("sign, refused", [(-1.0, False), (1.0, True)])
def test_a_crossing_on_the_cut_away_side_of_a_bounding_fault_is_accepted(sign, refused):
    # A vertical fault at x = 500 (offset = x - 500); H1 kept where offset * sign > 0.
    fault = plane_sheet("F", 3, "fault", (500, 400, -300), (1, 0, 0))
    sheets = with_walls(H1, H2, fault)
    sides = {0: [(2, sign)]}
    if refused:
        with pytest.raises(IntersectionError, match="'H1' and 'H2'"):
            build_network(sheets, sides, BOX, origin=ORIGIN, tol=TOL)
    else:
        net = build_network(sheets, sides, BOX, origin=ORIGIN, tol=TOL)
        assert any(line.pair == (0, 1) for line in net.lines)  # the crossing is a line, on H1's cut-away side
