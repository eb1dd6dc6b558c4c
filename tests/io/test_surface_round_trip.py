"""One triangulated surface with a hole through every surface format: same triangles, same boundary."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from foldmesh.boundary import mesh_loops
from foldmesh.datatypes import TriSurface
from foldmesh.io import SUPPORTED_EXTENSIONS, read
from helpers import UTM, l_patch

VERTICES, FACES = l_patch(120.0, offset=UTM)


def _write_ts(path: Path, vertices, faces) -> None:
    rows = [f"VRTX {k + 1} {x!r} {y!r} {z!r}" for k, (x, y, z) in enumerate(vertices.tolist())]
    tris = [f"TRGL {a + 1} {b + 1} {c + 1}" for a, b, c in faces.tolist()]
    path.write_text("\n".join(["GOCAD TSurf 1", "HEADER {", "name: L", "}", "TFACE", *rows, *tris, "END"]) + "\n")


def _write_obj(path: Path, vertices, faces) -> None:
    rows = [f"v {x!r} {y!r} {z!r}" for x, y, z in vertices.tolist()] + [f"f {a + 1} {b + 1} {c + 1}"
                                                                      for a, b, c in faces.tolist()]
    path.write_text("\n".join(rows) + "\n")


def _write_ply(path: Path, vertices, faces) -> None:
    import open3d

    mesh = open3d.geometry.TriangleMesh(open3d.utility.Vector3dVector(vertices), open3d.utility.Vector3iVector(faces))
    open3d.io.write_triangle_mesh(str(path), mesh)  # binary, double


def _write_vtk(path: Path, vertices, faces) -> None:
    import pyvista

    pyvista.PolyData(vertices, np.hstack([np.full((len(faces), 1), 3), faces]).ravel()).save(path)


WRITERS = {".ts": _write_ts, ".obj": _write_obj, ".ply": _write_ply, ".vtp": _write_vtk, ".vtk": _write_vtk,
           ".stl": _write_vtk}


def test_every_triangulated_format_is_covered():
    assert set(WRITERS) == set(SUPPORTED_EXTENSIONS) - {".xyz", ".csv", ".txt"}


@pytest.mark.parametrize("extension", sorted(WRITERS))
def test_write_read_keeps_triangles_and_boundary(tmp_path, extension):
    path = tmp_path / f"patch{extension}"
    WRITERS[extension](path, VERTICES, FACES)
    surface = read(path)
    assert isinstance(surface, TriSurface) and len(surface.faces) == len(FACES)
    if extension == ".stl":
        # float32 storage: about 1e-7 of the UTM coordinate, corners merged back into shared vertices.
        tol = 1e-7 * np.abs(VERTICES).max()
    else:
        tol = 0.0
        np.testing.assert_array_equal(surface.vertices, VERTICES)
        np.testing.assert_array_equal(surface.faces, FACES)
    corners = np.sort(surface.vertices[surface.faces].reshape(len(FACES), -1), axis=0)
    np.testing.assert_allclose(corners, np.sort(VERTICES[FACES].reshape(len(FACES), -1), axis=0), rtol=0, atol=tol)
    expected = mesh_loops(VERTICES, FACES)
    got = mesh_loops(surface.vertices, surface.faces)
    assert [len(loop) for loop in got] == [len(loop) for loop in expected]
    for a, b in zip(got, expected):
        np.testing.assert_allclose(np.sort(surface.vertices[a], axis=0), np.sort(VERTICES[b], axis=0), rtol=0, atol=tol)
