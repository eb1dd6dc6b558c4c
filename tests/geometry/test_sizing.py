"""Size bounds are the area and volume of the regular element of the target edge length."""

from __future__ import annotations

import numpy as np
import pytest

from foldmesh.geometry.quality import tet_volumes
from foldmesh.geometry.sizing import max_tet_volume, max_triangle_area


@pytest.mark.parametrize("length", [1.0, 37.5, 2e4])
def test_the_bounds_are_the_regular_triangle_and_tetrahedron(length):
    corners = length * np.array([[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0], [0.5, np.sqrt(3) / 6, np.sqrt(2 / 3)]])
    edges = np.linalg.norm(corners[:, None] - corners[None], axis=2)[np.triu_indices(4, 1)]
    assert edges == pytest.approx(np.full(6, length), rel=1e-12)
    area = 0.5 * np.linalg.norm(np.cross(corners[1] - corners[0], corners[2] - corners[0]))
    assert max_triangle_area(length) == pytest.approx(area, rel=1e-12)
    assert max_tet_volume(length) == pytest.approx(abs(tet_volumes(corners, np.array([[0, 1, 2, 3]]))[0]), rel=1e-12)


def test_the_bounds_keep_the_arithmetic_the_meshes_were_made_with():
    # Triangle and TetGen get these values to 17 digits: a changed formula changes every mesh.
    assert max_triangle_area(50.0) == np.sqrt(3.0) / 4.0 * 50.0**2
    assert max_tet_volume(50.0) == 50.0**3 * np.sqrt(2) / 12
