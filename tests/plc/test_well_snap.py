"""A well passing next to an intersection line is routed through a node of the line."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.plc.network import Line
from foldmesh.plc.wells import WellChains, snap_crossings
from foldmesh.tol import WELL_LINE_SNAP

LENGTH = 100.0


def _line():
    """The line x = 1000, z = -500 along y, nodes every 100, between surfaces 0 and 1."""
    y = np.arange(0.0, 1500.1, LENGTH)
    return Line((0, 1), np.column_stack([np.full_like(y, 1000.0), y, np.full_like(y, -500.0)]), False)


def _wells(offset: float, y: float = 750.0):
    """A vertical well at x = 1000 + offset crossing surface 0 (z = -500) and surface 1 30 above."""
    chain = np.array([[1000 + offset, y, z] for z in (0.0, -250.0, -470.0, -500.0, -750.0, -1000.0)])
    crossings = {0: chain[[3]], 1: chain[[2]]}
    return WellChains([("W", chain)], crossings, {"W": {"a": 1, "b": 1}})


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 0.99 * WELL_LINE_SNAP * LENGTH), st.floats(20.0, 1480.0))
def test_a_crossing_next_to_a_line_becomes_one_of_its_nodes(offset, y):
    wells, (line,) = snap_crossings(_wells(offset, y), [_line()], [LENGTH], snap=WELL_LINE_SNAP, tol=1e-6)
    node = wells.crossings[0][0]
    # On the line, a fixed node of it, shared by both surfaces' crossings and the well.
    assert node[0] == 1000.0 and node[2] == -500.0 and abs(node[1] - y) <= WELL_LINE_SNAP * LENGTH
    assert np.array_equal(wells.crossings[1][0], node)
    assert any(np.array_equal(line.points[i], node) for i in line.fixed)
    chain = wells.chains[0][1]
    assert sum(np.array_equal(p, node) for p in chain) == 1
    # The line stays resampled: no segment shorter than the snap reach (nearer a fixed node, it takes that node).
    assert np.linalg.norm(np.diff(line.points, axis=0), axis=1).min() >= WELL_LINE_SNAP * LENGTH - 1e-9


def test_a_crossing_farther_away_stays_where_it_is():
    before = _wells(1.01 * WELL_LINE_SNAP * LENGTH)
    wells, (line,) = snap_crossings(before, [_line()], [LENGTH], snap=WELL_LINE_SNAP, tol=1e-6)
    assert np.array_equal(wells.crossings[0], before.crossings[0])
    assert np.array_equal(wells.chains[0][1], before.chains[0][1])
    assert np.array_equal(line.points, _line().points)


def test_a_crossing_next_to_a_fixed_node_snaps_onto_it():
    """Next to a line end (on a wall, or a triple point) the crossing takes that node: no new short segment."""
    wells, (line,) = snap_crossings(_wells(5.0, y=10.0), [_line()], [LENGTH], snap=WELL_LINE_SNAP, tol=1e-6)
    np.testing.assert_array_equal(wells.crossings[0][0], [1000.0, 0.0, -500.0])
    assert len(line.points) == len(_line().points)


@pytest.mark.slow
def test_a_well_passing_a_tenth_of_a_length_from_a_line_meets_it_at_a_node_without_slivers():
    from foldmesh.datatypes import PointCloud, Polyline
    from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec, WellSpec
    from foldmesh.pipeline import mesh

    box = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))
    grid = np.mgrid[0:2000:40, 0:1500:40].reshape(2, -1).T.astype(float)
    horizon = np.column_stack([grid, -500 + 0.05 * (grid[:, 0] - 1000)])
    y, z = np.mgrid[0:1500:40, -1000:0:40].reshape(2, -1).astype(float)
    fault = np.column_stack([1000 + 0.3 * (z + 500), y, z])
    # Their line is x = 1000, z = -500; the well passes 0.1 refine lengths from it, inclined.
    well = np.array([[1010.0 - 300, 750.0, 0.0], [1010.0 + 300, 750.0, -1000.0]])
    model = Model("w", (SurfaceSpec("H", data=PointCloud(horizon)),
                        SurfaceSpec("F", role="fault", data=PointCloud(fault))), domain=box,
                  mesh=MeshOptions(refine_length=LENGTH), wells=(WellSpec("W", refine_length=50.0,
                                                                          data=Polyline(well)),))
    result = mesh(model)
    nodes = result.points[result.well_nodes["W"]]
    on_line = np.hypot(nodes[:, 0] - 1000.0, nodes[:, 2] + 500.0)
    assert on_line.min() <= 1e-9 * box.diagonal
    assert "wells_are_mesh_edges" in result.summary["checks"]
    v, triangles, markers = result.plc.vertices, result.plc.triangles, result.plc.markers
    for marker in (1, 2):
        corners = v[triangles[markers == marker]]
        edges = [corners[:, (k + 1) % 3] - corners[:, k] for k in range(3)]
        cosines = [np.einsum("ij,ij->i", -edges[k - 1], edges[k])
                   / np.linalg.norm(edges[k - 1], axis=1) / np.linalg.norm(edges[k], axis=1) for k in range(3)]
        smallest = np.degrees(np.arccos(np.clip(np.max(cosines, axis=0), -1, 1)))
        assert smallest.min() >= model.mesh.min_angle - 1e-6, result.surface_names[marker]
