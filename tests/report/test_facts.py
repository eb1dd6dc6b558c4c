"""The facts a report shows about one mesh, on a two-tet mesh whose volumes, areas and angles are known by hand."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import UTM
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.datatypes import TetMesh
from foldmesh.report.facts import METRICS, boundary_distance, histogram, histogram_edges, mesh_facts, quality_arrays

#: The corner tet of the unit cube, and a regular tet of edge 2 sqrt 2 centred at (10, 0, 0).
CORNER = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
REGULAR = np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) + [10.0, 0.0, 0.0]
POINTS = np.vstack([CORNER, REGULAR]) + np.asarray(UTM)
TETS = np.array([[0, 1, 2, 3], [4, 6, 5, 7]])  # both positively oriented
#: The corner tet's three faces on the coordinate planes (marker 1) and one face of the regular tet (marker 4).
FACES = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [4, 5, 6]])

CORNER_DIHEDRALS = [90.0, 90.0, 90.0] + [np.degrees(np.arccos(1 / np.sqrt(3)))] * 3
REGULAR_DIHEDRAL = np.degrees(np.arccos(1 / 3))


@pytest.fixture(scope="module")
def mesh():
    return TetMesh(POINTS, TETS, np.array([2, 5]), FACES, np.array([1, 1, 1, 4]), np.full((4, 2), -1))


def test_quality_arrays_by_hand(mesh):
    q = quality_arrays(mesh.points, mesh.tets)
    assert set(q) == set(METRICS)
    # Circumradius over shortest edge: sqrt(3) / 2 for the corner tet, sqrt(6) / 4 for the regular one.
    assert q["radius_edge_ratio"] == pytest.approx([np.sqrt(3) / 2, np.sqrt(6) / 4], rel=1e-9)
    assert q["min_dihedral_deg"] == pytest.approx([min(CORNER_DIHEDRALS), REGULAR_DIHEDRAL], rel=1e-9)
    # Longest edge over 2 sqrt 6 inradius; the corner tet's inradius is 3 V / A = 0.5 / (1.5 + sqrt(3) / 2).
    inradius = 0.5 / (1.5 + np.sqrt(3) / 2)
    assert q["aspect_ratio"] == pytest.approx([np.sqrt(2) / (2 * np.sqrt(6) * inradius), 1.0], rel=1e-9)


def test_mesh_facts_by_hand(mesh):
    facts = mesh_facts(mesh, material_names={2: "Sand", 9: "Unused"}, surface_names={1: "Walls", 7: "Fault"})
    regular_volume = (2 * np.sqrt(2)) ** 3 / (6 * np.sqrt(2))
    assert facts["counts"] == {"points": 8, "tets": 2, "faces": 4, "materials": 3}
    assert facts["materials"] == [
        {"material_id": 2, "name": "Sand", "tets": 1, "volume": pytest.approx(1 / 6, rel=1e-9)},
        {"material_id": 5, "name": "material_5", "tets": 1, "volume": pytest.approx(regular_volume, rel=1e-9)},
        {"material_id": 9, "name": "Unused", "tets": 0, "volume": 0.0},
    ]
    assert facts["total_volume"] == pytest.approx(1 / 6 + regular_volume, rel=1e-9)
    assert facts["surfaces"] == [
        {"marker": 1, "name": "Walls", "triangles": 3, "area": pytest.approx(1.5, rel=1e-9)},
        {"marker": 4, "name": "surface_4", "triangles": 1, "area": pytest.approx(np.sqrt(3) / 4 * 8, rel=1e-9)},
        {"marker": 7, "name": "Fault", "triangles": 0, "area": 0.0},
    ]
    dihedral = facts["quality"]["min_dihedral_deg"]
    assert dihedral["min"] == pytest.approx(min(CORNER_DIHEDRALS)) and dihedral["max"] == pytest.approx(
        REGULAR_DIHEDRAL)
    assert dihedral["mean"] == pytest.approx(0.5 * (min(CORNER_DIHEDRALS) + REGULAR_DIHEDRAL))
    for metric in METRICS:
        assert sum(facts["quality"][metric]["histogram"]["counts"]) == 2


def test_given_quality_and_bin_edges_are_used(mesh):
    quality = {"radius_edge_ratio": np.array([0.7, 5.0])}
    edges = {"radius_edge_ratio": np.array([0.0, 1.0, 2.0])}
    facts = mesh_facts(mesh, material_names={}, surface_names={}, quality=quality, edges=edges)
    assert list(facts["quality"]) == ["radius_edge_ratio"]
    entry = facts["quality"]["radius_edge_ratio"]
    assert entry["histogram"] == {"edges": [0.0, 1.0, 2.0], "counts": [1, 1]}  # 5.0 lands in the last bin
    assert entry["max"] == 5.0


def test_infinite_values_are_left_out_of_the_statistics(mesh):
    quality = {"aspect_ratio": np.array([1.5, np.inf])}  # a flat tet
    entry = mesh_facts(mesh, material_names={}, surface_names={}, quality=quality)["quality"]["aspect_ratio"]
    assert entry["max"] == 1.5 and sum(entry["histogram"]["counts"]) == 1


# --- histograms ----------------------------------------------------------------------------------


def test_histogram_clips_to_its_edges_and_drops_non_finite_values():
    out = histogram(np.array([-3.0, 0.5, 1.5, 1.5, 9.0, np.nan, np.inf]), np.array([0.0, 1.0, 2.0]))
    assert out == {"edges": [0.0, 1.0, 2.0], "counts": [2, 3]}
    assert all(type(c) is int for c in out["counts"]) and all(type(e) is float for e in out["edges"])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 50.0), min_size=1, max_size=200), st.integers(1, 60))
def test_histogram_counts_every_finite_value_once(values, bins):
    edges = histogram_edges("radius_edge_ratio", [np.array(values)], bins=bins)
    assert len(edges) == bins + 1 and np.all(np.diff(edges) > 0)
    assert sum(histogram(np.array(values), edges)["counts"]) == len(values)


def test_histogram_edges_fixed_and_open_ended():
    assert histogram_edges("min_dihedral_deg", [], bins=36).tolist() == np.linspace(0.0, 72.0, 37).tolist()
    best = np.sqrt(6.0) / 4.0
    few = histogram_edges("radius_edge_ratio", [np.array([0.7, 0.8])], bins=4)
    assert few[0] == best and few[-1] == pytest.approx(1.5 * best)  # at least 1.5 times the best value
    # Shared by several meshes: up to the largest 99.5th percentile, the far tail folded into the last bin.
    a, b = np.linspace(1.0, 2.0, 1001), np.linspace(1.0, 4.0, 1001)
    edges = histogram_edges("aspect_ratio", [a, b, np.array([np.inf])], bins=10)
    assert edges[0] == 1.0 and edges[-1] == pytest.approx(np.percentile(b, 99.5))


# --- boundary_distance ---------------------------------------------------------------------------


def _sheet(n=6, z=0.0):
    x, y = np.meshgrid(np.linspace(0, 1000, n + 1), np.linspace(0, 800, n + 1), indexing="ij")
    points = np.column_stack([x.ravel(), y.ravel(), z + 30 * np.sin(x.ravel() / 300)]) + np.asarray(UTM)
    index = np.arange(len(points)).reshape(n + 1, n + 1)
    a, b, c, d = index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    return points, np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def test_the_distance_of_a_surface_to_itself_is_zero():
    points, faces = _sheet()
    out = boundary_distance(points, faces, points, faces, scale=1500.0)
    # Zero up to the round-off of the closest-point kernel (measured 6e-14 m on a 1 km sheet at UTM).
    values = [out["hausdorff"], out["mean"], *out["mesh_to_plc"].values(), *out["plc_to_mesh"].values()]
    assert max(values) <= 1e-12 * 1500.0
    assert out["hausdorff_relative"] == out["hausdorff"] / 1500.0


def test_the_distance_to_a_differently_triangulated_copy_is_its_interpolation_gap():
    # The same vertices split along the other diagonal: both sides sample points of the other's triangles, so the
    # distances are the gap between two piecewise linear surfaces through the same points; a flat grid has none.
    points, faces = _sheet()
    flat = points.copy()
    flat[:, 2] = UTM[2]
    other = faces.copy()
    n = 6
    index = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    other = np.concatenate([np.column_stack([a, b, d]), np.column_stack([b, c, d])])
    assert boundary_distance(flat, faces, flat, other, scale=1500.0)["hausdorff"] == pytest.approx(0.0, abs=1e-9)
    curved = boundary_distance(points, faces, points, other, scale=1500.0)
    assert 0 < curved["hausdorff"] < 30.0


def test_a_lifted_copy_is_as_far_as_it_was_lifted():
    points, faces = _sheet()
    lifted = points + [0.0, 0.0, 7.0]
    out = boundary_distance(lifted, faces, points, faces, scale=1400.0)
    # A sheet that only undulates along x: every sample is 7 m above it vertically, closer along its normal.
    slope = 30 / 300  # the steepest slope of 30 sin(x / 300)
    assert 7.0 / np.sqrt(1 + slope**2) * (1 - 1e-9) <= out["mesh_to_plc"]["max"] <= 7.0 * (1 + 1e-9)
    assert out["hausdorff"] == max(out["mesh_to_plc"]["max"], out["plc_to_mesh"]["max"])
    assert out["hausdorff_relative"] == pytest.approx(out["hausdorff"] / 1400.0)
    assert out["mesh_to_plc"]["mean"] <= out["mesh_to_plc"]["max"]
