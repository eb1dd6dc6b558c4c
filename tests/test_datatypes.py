"""The domain dataclasses: shapes checked at construction, errors are InputError, arrays are read-only copies."""

from __future__ import annotations

import numpy as np
import pytest

from foldmesh.datatypes import PLC, PointCloud, Polyline, TetMesh, TriSurface
from foldmesh.errors import FoldmeshError, InputError


def test_points_of_the_wrong_shape_name_the_object_and_the_shape():
    with pytest.raises(InputError, match=r"PointCloud 'top': points must have shape \(n, 3\), got \(4, 2\)"):
        PointCloud(np.zeros((4, 2)), name="top")
    with pytest.raises(InputError, match=r"Polyline: points must have shape \(n, 3\), got \(3,\)"):
        Polyline(np.zeros(3))


def test_non_numbers_are_an_input_error_not_a_numpy_error():
    with pytest.raises(InputError, match=r"points must be an array of shape \(n, 3\) of numbers"):
        PointCloud([["a", "b", "c"]])


def test_faces_outside_the_vertices_are_named():
    with pytest.raises(InputError, match=r"TriSurface 's': faces index vertices 0\.\.3, outside 0\.\.2"):
        TriSurface(np.eye(3), [[0, 1, 3]], name="s")


def test_plc_and_tet_mesh_lengths_must_agree():
    with pytest.raises(InputError, match="2 triangles but 1 markers"):
        PLC(np.eye(3), [[0, 1, 2], [0, 2, 1]], [1])
    with pytest.raises(InputError, match="PLC segments index vertices outside 0..2"):
        PLC(np.eye(3), [[0, 1, 2]], [1], [[0, 5]])
    points = np.vstack([np.eye(3), np.zeros(3)])
    with pytest.raises(InputError, match="1 tets but 2 material ids"):
        TetMesh(points, [[0, 1, 2, 3]], [1, 2], np.zeros((0, 3)), np.zeros(0), np.zeros((0, 2)))
    with pytest.raises(InputError, match="faces, 0 facet markers"):
        TetMesh(points, [[0, 1, 2, 3]], [1], [[0, 1, 2]], np.zeros(0), np.zeros((1, 2)))


def test_shape_errors_are_foldmesh_and_value_errors():
    with pytest.raises(FoldmeshError):
        PointCloud(np.zeros((2, 2)))
    with pytest.raises(ValueError):
        PointCloud(np.zeros((2, 2)))


def test_arrays_are_read_only_copies():
    source = np.zeros((3, 3))
    cloud = PointCloud(source)
    source[0, 0] = 1.0
    assert cloud.points[0, 0] == 0.0
    with pytest.raises(ValueError):
        cloud.points[0, 0] = 2.0
