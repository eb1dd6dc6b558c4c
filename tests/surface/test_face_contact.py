"""A surface on a domain face over an area is refused (it is that face); touching a face along a crest is not."""

from __future__ import annotations

import numpy as np
import pytest

from foldmesh.errors import SurfaceError
from foldmesh.model import Box
from foldmesh.surface.fit import check_face_contact
from foldmesh.tol import Tolerance

BOX = Box((0.0, 0.0, 0.0), (2000.0, 1500.0, 1000.0))
TOL = Tolerance(scale=BOX.diagonal)


def _plane(level, axis=2, n=400, seed=0):
    rng = np.random.default_rng(seed)
    other = rng.random((n, 2)) * np.delete(BOX.extent, axis)
    return np.insert(other, axis, level, axis=1)


@pytest.mark.parametrize("face, axis, level", [("domain_zmax", 2, 1000.0), ("domain_zmin", 2, 0.0),
                                               ("domain_xmin", 0, 0.0), ("domain_ymax", 1, 1500.0)])
@pytest.mark.parametrize("gap", [0.0, 1e-6, 1e-3])
def test_a_surface_on_a_face_is_refused_naming_the_face(face, axis, level, gap):
    points = _plane(level - gap if level else gap, axis)
    with pytest.raises(SurfaceError, match=rf"surface 'h' lies on the domain face {face} "):
        check_face_contact("h", points, BOX, length=100.0, origin=np.zeros(3), tol=TOL)


def test_the_message_gives_the_face_in_the_users_frame():
    points = _plane(1000.0)
    with pytest.raises(SurfaceError, match=r"\(z = -9000\)"):
        check_face_contact("h", points, BOX, length=100.0, origin=np.array([5e5, 7e6, -1e4]), tol=TOL)


@pytest.mark.parametrize("gap", [1.0, 10.0])
def test_a_surface_a_metre_from_the_face_is_not_on_it(gap):
    check_face_contact("h", _plane(1000.0 - gap), BOX, length=100.0, origin=np.zeros(3), tol=TOL)


def test_a_dome_touching_the_top_along_its_crest_is_allowed():
    rng = np.random.default_rng(1)
    xy = rng.random((2000, 2)) * [2000, 1500]
    z = 1000.0 - ((xy[:, 0] - 1000) ** 2 + (xy[:, 1] - 750) ** 2) / 2000.0
    points = np.vstack([np.column_stack([xy, z]), [[1000.0, 750.0, 1000.0]]])
    check_face_contact("dome", points, BOX, length=100.0, origin=np.zeros(3), tol=TOL)
    assert np.sum(np.abs(points[:, 2] - 1000.0) <= 1e-4 * BOX.diagonal) >= 1


def test_a_surface_crossing_a_face_with_data_sampled_on_it_is_not_on_it():
    # A recumbent fold's data reach the wall y = 0 exactly: a folded curve on the face, not an area.
    rng = np.random.default_rng(3)
    t, y = rng.random(3000) * 2 * np.pi, rng.random(3000) * 1500
    y[:200] = 0.0
    points = np.column_stack([1000 + 600 * np.cos(t), y, 500 + 300 * np.sin(t)])
    check_face_contact("fold", points, BOX, length=100.0, origin=np.zeros(3), tol=TOL)
