"""PLC welding and checks on small closed shapes."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from foldmesh.datatypes import PLC
from foldmesh.errors import PLCError
from foldmesh.plc import check_plc, weld

NAMES = {1: "cube", 2: "other"}


def _cube(offset=(0, 0, 0), marker=1):
    box = trimesh.creation.box(extents=(1, 1, 1))
    return box.vertices + offset, box.faces, marker


def test_weld_merges_vertices_within_tolerance_and_keeps_markers():
    v, f, _ = _cube()
    noisy = v + 1e-12
    plc = weld([(v, f[:6], 1), (noisy, f[6:], 2)], tol=1e-9)
    assert len(plc.vertices) == 8
    assert sorted(np.bincount(plc.markers).tolist()) == [0, 6, 6]
    check_plc(plc, NAMES, min_area=1e-12, tol=1e-12)


def test_closed_cube_passes():
    plc = weld([_cube()], tol=1e-9)
    assert check_plc(plc, NAMES, min_area=1e-12, tol=1e-12) == ["non_degenerate", "closed", "no_self_intersections"]


def test_open_surface_is_named():
    v, f, m = _cube()
    plc = PLC(v, f[1:], np.full(len(f) - 1, m))
    with pytest.raises(PLCError, match=r"not closed.*\['cube'\]"):
        check_plc(plc, NAMES, min_area=1e-12, tol=1e-12)


def test_open_edges_of_an_allowed_surface_pass():
    v, f, m = _cube()
    plc = PLC(v, f[1:], np.full(len(f) - 1, m))
    check_plc(plc, NAMES, min_area=1e-12, tol=1e-12, allow_free={1})


def test_overlapping_cubes_are_a_self_intersection_naming_both():
    plc = weld([_cube(), _cube((0.5, 0.3, 0.2), marker=2)], tol=1e-9)
    with pytest.raises(PLCError, match=r"intersects itself.*\['cube', 'other'\]"):
        check_plc(plc, NAMES, min_area=1e-12, tol=1e-12)


def test_degenerate_triangle_is_reported():
    v, f, m = _cube()
    v = np.vstack([v, [[0.5, 0.5, 0.5], [0.6, 0.5, 0.5], [0.7, 0.5, 0.5]]])
    f = np.vstack([f, [[8, 9, 10]]])
    with pytest.raises(PLCError, match="degenerate"):
        check_plc(PLC(v, f, np.full(len(f), m)), NAMES, min_area=1e-12, tol=1e-12)
