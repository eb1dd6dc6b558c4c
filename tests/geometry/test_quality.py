"""Element quality measures against known tetrahedra."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from foldmesh.geometry.quality import dihedral_angles, quality_summary, radius_edge_ratio, tet_volumes

REGULAR = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)


def _positive(points):
    tet = np.array([[0, 1, 2, 3]])
    return tet if tet_volumes(points, tet)[0] > 0 else tet[:, [0, 2, 1, 3]]


def test_regular_tetrahedron():
    tet = _positive(REGULAR)
    assert radius_edge_ratio(REGULAR, tet)[0] == pytest.approx(np.sqrt(6) / 4)
    assert dihedral_angles(REGULAR, tet)[0] == pytest.approx(np.full(6, np.degrees(np.arccos(1 / 3))))
    assert tet_volumes(REGULAR, tet)[0] == pytest.approx(8 / 3)


def test_corner_tetrahedron():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    tet = np.array([[0, 1, 2, 3]])
    angles = np.sort(dihedral_angles(points, tet)[0])
    assert angles[:3] == pytest.approx([np.degrees(np.arccos(1 / np.sqrt(3)))] * 3)
    assert angles[3:] == pytest.approx([90, 90, 90])
    # Circumcentre (0.5, 0.5, 0.5): R = sqrt(3)/2, shortest edge 1.
    assert radius_edge_ratio(points, tet)[0] == pytest.approx(np.sqrt(3) / 2)
    assert tet_volumes(points, tet)[0] == pytest.approx(1 / 6)


def test_flat_tetrahedron_is_infinitely_bad():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    assert radius_edge_ratio(points, np.array([[0, 1, 2, 3]]))[0] == np.inf


@settings(max_examples=50, deadline=None)
@given(arrays(np.float64, (4, 3), elements=st.floats(-10, 10)), st.floats(0.1, 100), st.floats(-1e6, 1e6))
def test_measures_are_invariant_under_scaling_and_translation(points, scale, shift):
    tet = np.array([[0, 1, 2, 3]])
    vol = tet_volumes(points, tet)[0]
    if abs(vol) < 1e-3:
        return
    tet = _positive(points)
    moved = points * scale + shift
    assert radius_edge_ratio(moved, tet)[0] == pytest.approx(radius_edge_ratio(points, tet)[0], rel=1e-6)
    assert dihedral_angles(moved, tet) == pytest.approx(dihedral_angles(points, tet), abs=1e-6)
    angles = dihedral_angles(points, tet)[0]
    assert np.all((angles > 0) & (angles < 180))
    assert radius_edge_ratio(points, tet)[0] >= np.sqrt(6) / 4 - 1e-9


def test_summary_keys():
    summary = quality_summary(REGULAR, _positive(REGULAR))
    assert set(summary) == {"radius_edge_ratio", "min_dihedral_deg", "max_dihedral_deg", "volume"}
    assert set(summary["volume"]) == {"min", "mean", "p99", "max"}


@settings(max_examples=30, deadline=None)
@given(arrays(np.float64, (12, 3), elements=st.floats(-100, 100)), st.floats(-1e6, 1e6))
def test_compiled_measures_equal_the_numpy_ones(points, shift):
    from foldmesh.geometry.quality import measure_quality, tet_measures

    points = points + shift
    tets = np.array([[0, 1, 2, 3], [4, 5, 6, 7], [8, 9, 10, 11], [0, 4, 8, 11]])
    volumes = tet_volumes(points, tets)
    if np.any(np.abs(volumes) < 1e-3 * (1 + abs(shift)) ** 2):
        return  # near-flat: both are round-off
    measures = tet_measures(points, tets)
    np.testing.assert_allclose(measures[:, 0], volumes, rtol=1e-6)
    np.testing.assert_allclose(measures[:, 1], radius_edge_ratio(points, tets), rtol=1e-6)
    angles = dihedral_angles(points, tets)
    np.testing.assert_allclose(measures[:, 2], angles.min(axis=1), atol=1e-5)
    np.testing.assert_allclose(measures[:, 3], angles.max(axis=1), atol=1e-5)
    summary, vols = measure_quality(points, tets)
    assert summary == quality_summary(points, tets) and np.array_equal(vols, measures[:, 0])
    assert summary["min_dihedral_deg"]["min"] == pytest.approx(angles.min(), abs=1e-5)


def test_a_flat_tetrahedron_has_an_infinite_compiled_radius_edge_ratio():
    from foldmesh.geometry.quality import tet_measures

    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    volume, ratio, low, high = tet_measures(points, np.array([[0, 1, 2, 3]]))[0]
    assert volume == 0.0 and ratio == np.inf and low == pytest.approx(0.0, abs=1e-6)
