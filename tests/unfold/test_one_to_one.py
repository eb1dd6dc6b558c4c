"""one_to_one_unfolding: a map of a triangulated disc that is one-to-one by construction, as rigid as allowed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from foldmesh.datatypes import PlaneFrame
from foldmesh.io import read
from foldmesh.surface.project import SurfaceProjection
from foldmesh.unfold.mesh_unfold import is_embedding, mesh_unfolding, one_to_one_unfolding
from foldmesh.boundary import mesh_loops

SCEC = Path(__file__).resolve().parents[2] / "data" / "scec_cfm"


def ramp(turns: float, n_theta: int = 60, n_r: int = 4):
    """A helicoidal ramp winding ``turns`` times around an axis: a disc no isometric map flattens one-to-one."""
    theta = np.linspace(0.0, 2 * np.pi * turns, n_theta + 1)
    r = np.linspace(300.0, 600.0, n_r + 1)
    tt, rr = np.meshgrid(theta, r, indexing="ij")
    vertices = np.column_stack([rr.ravel() * np.cos(tt.ravel()), rr.ravel() * np.sin(tt.ravel()),
                                5.0 * tt.ravel()])
    idx = np.arange(tt.size).reshape(tt.shape)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return vertices, np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def check_one_to_one(vertices, faces):
    uv, oriented = one_to_one_unfolding(vertices, faces)
    (loop,) = mesh_loops(vertices, oriented)
    assert is_embedding(uv, oriented, loop)
    plane = SurfaceProjection.from_mesh(PlaneFrame(np.zeros(3), np.eye(3)), np.column_stack([uv, np.zeros(len(uv))]),
                                        oriented, check=False)
    assert plane.folds().size == 0
    e3 = np.linalg.norm(vertices[oriented] - vertices[np.roll(oriented, -1, axis=1)], axis=2)
    e2 = np.linalg.norm(uv[oriented] - uv[np.roll(oriented, -1, axis=1)], axis=2)
    return e2 / e3


@pytest.mark.parametrize("turns", [0.5, 1.1, 1.3])
def test_a_ramp_winding_up_to_more_than_a_turn_gets_a_one_to_one_map(turns):
    vertices, faces = ramp(turns)
    stretch = check_one_to_one(vertices, faces)
    assert 0.1 < stretch.min() and stretch.max() < 10


def test_listric_puente_hills_thrust_gets_a_one_to_one_map_of_its_own_triangles():
    (path,) = SCEC.glob("*COYT*.ts")
    surface = read(path)
    vertices = surface.vertices - surface.vertices.min(axis=0)
    uv, oriented = mesh_unfolding(vertices, surface.faces)
    (loop,) = mesh_loops(vertices, oriented)
    assert not is_embedding(uv, oriented, loop)  # 3 triangles overlap where its boundary curls over
    stretch = check_one_to_one(vertices, surface.faces)
    # Nearly rigid: edges keep their lengths within a factor of two.
    assert 0.5 < stretch.min() and stretch.max() < 2.0


def test_an_embedding_needs_a_simple_boundary():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    assert is_embedding(square, faces, np.arange(4))
    bow = square[[0, 1, 3, 2]]  # the boundary crosses itself
    assert not is_embedding(bow, faces, np.arange(4))
