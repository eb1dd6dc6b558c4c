"""VTU writers: cell types, cell arrays with their dtypes and the field data naming ids, read back by meshio and
pyvista."""

from __future__ import annotations

import meshio
import numpy as np
import pytest
import pyvista as pv
from helpers import UTM, cube_tets, tet_face_keys

from foldmesh.io.vtu import (
    BLOCK_BYTES,
    VTK_LINE,
    VTK_TETRA,
    VTK_TRIANGLE,
    unstructured_grid,
    write_mesh_vtu,
    write_unstructured,
    write_surfaces_vtu,
    write_wells_vtu,
)


@pytest.fixture(scope="module")
def cube():
    """A 2 x 2 x 2 Kuhn cube (48 tets) at UTM coordinates, lower half material 3, upper half 7."""
    points, tets = cube_tets((2, 2, 2), lower=UTM, upper=np.add(UTM, [100.0, 100.0, 100.0]))
    material = np.where(points[tets].mean(axis=1)[:, 2] < UTM[2] + 50.0, 3, 7)
    return points, tets, material


def _boundary_faces(tets):
    """The cube's hull triangles (used by one tet) and that tet, from the face keys."""
    keys = tet_face_keys(tets)
    owner = np.tile(np.arange(len(tets)), 4)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    hull = counts[inverse.ravel()] == 1
    return keys[hull], owner[hull]


# --- unstructured_grid ---------------------------------------------------------------------------


@pytest.mark.parametrize("cells, cell_type", [
    (np.array([[0, 1, 2, 3]]), VTK_TETRA),
    (np.array([[0, 1, 2], [0, 2, 3]]), VTK_TRIANGLE),
    (np.array([[0, 1], [1, 2], [2, 3]]), VTK_LINE),
])
def test_unstructured_grid_holds_the_cells_of_one_type(cells, cell_type):
    points = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]) + np.asarray(UTM)
    grid = unstructured_grid(points, cells, cell_type)
    assert grid.n_cells == len(cells) and grid.n_points == 4
    assert np.array_equal(grid.celltypes, np.full(len(cells), cell_type))
    assert np.array_equal(grid.cells_dict[cell_type], cells)
    assert np.array_equal(grid.points, points)  # float64, no loss at UTM coordinates


def test_vtk_cell_type_numbers():
    assert (VTK_TETRA, VTK_TRIANGLE, VTK_LINE) == (pv.CellType.TETRA, pv.CellType.TRIANGLE, pv.CellType.LINE)


# --- mesh.vtu ------------------------------------------------------------------------------------


def test_mesh_vtu_round_trips_through_meshio_and_pyvista(cube, tmp_path):
    points, tets, material = cube
    path = tmp_path / "mesh.vtu"
    write_mesh_vtu(path, points, tets, material, {3: "Reservoir", 7: "Cap rock"})
    mesh = meshio.read(path)
    assert [block.type for block in mesh.cells] == ["tetra"]
    assert np.array_equal(mesh.cells[0].data, tets)
    assert np.array_equal(mesh.points, points)
    ids = mesh.cell_data["MaterialIDs"][0]
    assert ids.dtype == np.int32 and np.array_equal(ids, material)
    assert {k: v.tolist() for k, v in mesh.field_data.items()} == {"Material:Reservoir": [3], "Material:Cap rock": [7]}
    grid = pv.read(path)
    assert set(grid.celltypes.tolist()) == {VTK_TETRA}
    assert grid.cell_data["MaterialIDs"].dtype == np.int32
    assert grid.volume == pytest.approx(100.0**3, rel=1e-12)  # every tet positive, the cube filled


# --- surfaces.vtu --------------------------------------------------------------------------------


def test_surfaces_vtu_carries_markers_and_the_tets_on_both_sides(cube, tmp_path):
    points, tets, _ = cube
    hull, owner = _boundary_faces(tets)
    # One internal face too (shared by two tets).
    keys = tet_face_keys(tets)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    first = np.flatnonzero(counts[inverse] == 2)[0]
    shared = np.flatnonzero(inverse == inverse[first])
    assert np.array_equal(keys[shared[0]], keys[shared[1]])
    pair = np.tile(np.arange(len(tets)), 4)[shared]
    faces = np.vstack([hull, keys[shared[:1]]])
    markers = np.append(np.arange(len(hull)) % 6 + 1, 9)
    # face_tets as TetGen gives it: -1 on the side without a tet, which may be either column.
    hull_tets = np.column_stack([owner, np.full(len(hull), -1)])
    swap = np.arange(len(hull)) % 2 == 1
    hull_tets[swap] = hull_tets[swap][:, ::-1]
    face_tets = np.vstack([hull_tets, pair[None]])
    path = tmp_path / "surfaces.vtu"
    names = {k: f"S{k}" for k in range(1, 7)} | {9: "fault"}
    write_surfaces_vtu(path, points, faces, markers, face_tets, names)

    mesh = meshio.read(path)
    assert [block.type for block in mesh.cells] == ["triangle"]
    assert np.array_equal(mesh.cells[0].data, faces)
    data = {k: v[0] for k, v in mesh.cell_data.items()}
    assert data["FacetMarkers"].dtype == np.int32 and np.array_equal(data["FacetMarkers"], markers)
    assert data["bulk_element_ids"].dtype == np.uint64
    assert data["opposite_element_ids"].dtype == np.int64
    # The bulk id is the one tet of a hull face, whichever column held it, and the first tet of an internal one;
    # the opposite id is the other tet, -1 on the hull.
    assert np.array_equal(data["bulk_element_ids"], np.append(owner, pair[0]).astype(np.uint64))
    assert np.array_equal(data["opposite_element_ids"], np.append(np.full(len(hull), -1), pair[1]))
    assert {k: v.tolist() for k, v in mesh.field_data.items()} == {f"Surface:{n}": [k] for k, n in names.items()}
    # Each hull face is a face of its bulk tet.
    bulk = tets[data["bulk_element_ids"].astype(np.int64)]
    assert all(set(f) <= set(t) for f, t in zip(faces.tolist(), bulk.tolist()))
    grid = pv.read(path)
    assert set(grid.celltypes.tolist()) == {VTK_TRIANGLE}
    a, b, c = points[faces[-1]]
    inner = 0.5 * np.linalg.norm(np.cross(b - a, c - a))
    assert grid.area == pytest.approx(6 * 100.0**2 + inner, rel=1e-9)


# --- wells.vtu -----------------------------------------------------------------------------------


def test_wells_vtu_numbers_the_wells_in_order_and_names_them(cube, tmp_path):
    points, _, _ = cube
    segments = {"GT1": np.array([[0, 1], [1, 2]]), "GT2": np.array([[3, 4], [4, 5], [5, 8]])}
    path = tmp_path / "wells.vtu"
    write_wells_vtu(path, points, segments)
    mesh = meshio.read(path)
    assert [block.type for block in mesh.cells] == ["line"]
    assert np.array_equal(mesh.cells[0].data, np.vstack(list(segments.values())))
    assert len(mesh.points) == len(points)  # all mesh nodes, so line point ids are mesh node ids
    ids = mesh.cell_data["WellIDs"][0]
    assert ids.dtype == np.int32 and ids.tolist() == [0, 0, 1, 1, 1]
    assert {k: v.tolist() for k, v in mesh.field_data.items()} == {"Well:GT1": [0], "Well:GT2": [1]}
    grid = pv.read(path)
    assert set(grid.celltypes.tolist()) == {VTK_LINE}


# --- write_unstructured: the writer of every VTU file ------------------------------------------------


CASES = {"tetra": (VTK_TETRA, 4, "tetra"), "triangle": (VTK_TRIANGLE, 3, "triangle"), "line": (VTK_LINE, 2, "line")}


def _grid(cells: int, size: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(max(cells, 8), 3)) * 1e3 + [5e5, 7e6, -1e3]  # UTM-sized coordinates
    return points, rng.integers(0, len(points), (cells, size))


@pytest.mark.parametrize("kind", list(CASES))
@pytest.mark.parametrize("cells", [0, 1, 300_000])  # none, one, and arrays over several compressed blocks
def test_vtk_and_meshio_read_back_every_array_exactly(tmp_path, kind, cells):
    cell_type, size, meshio_type = CASES[kind]
    points, conn = _grid(cells, size)
    assert cells < 300_000 or conn.nbytes * 2 > 3 * BLOCK_BYTES
    cell_data = {"MaterialIDs": np.arange(cells, dtype=np.int32) % 7,
                 "bulk_element_ids": np.arange(cells, dtype=np.uint64) * 3,
                 "opposite_element_ids": np.arange(cells, dtype=np.int64) - 1}
    point_data = {"bulk_node_ids": np.arange(len(points), dtype=np.uint64)}
    field_data = {"Surface:top & <base>": np.array([3], dtype=np.int32), 'Well:"W-1"': np.array([0], dtype=np.int32)}
    path = tmp_path / "g.vtu"
    write_unstructured(path, points, conn, cell_type, point_data=point_data, cell_data=cell_data,
                       field_data=field_data)
    grid = pv.read(path)
    assert grid.n_points == len(points) and grid.n_cells == cells
    np.testing.assert_array_equal(np.asarray(grid.points), points)  # float64, bit for bit
    if cells:
        assert set(np.asarray(grid.celltypes)) == {cell_type}
        np.testing.assert_array_equal(grid.cells.reshape(-1, size + 1)[:, 1:], conn)
    for name, values in cell_data.items():
        read = np.asarray(grid.cell_data[name])
        assert read.dtype == values.dtype
        np.testing.assert_array_equal(read, values)
    np.testing.assert_array_equal(np.asarray(grid.point_data["bulk_node_ids"]), point_data["bulk_node_ids"])
    assert {k: int(np.asarray(v)[0]) for k, v in grid.field_data.items()} == {k: int(v[0]) for k, v in
                                                                           field_data.items()}
    if cells:
        mesh = meshio.read(path)
        np.testing.assert_array_equal(mesh.points, points)
        assert [c.type for c in mesh.cells] == [meshio_type]
        np.testing.assert_array_equal(mesh.cells[0].data, conn)
        for name, values in cell_data.items():
            np.testing.assert_array_equal(mesh.cell_data[name][0], values)


def test_the_same_grid_gives_the_same_bytes(tmp_path):
    points, conn = _grid(200_000, 4, seed=1)
    for name in ("a.vtu", "b.vtu"):
        write_unstructured(tmp_path / name, points, conn, VTK_TETRA,
                           cell_data={"MaterialIDs": np.zeros(len(conn), dtype=np.int32)})
    assert (tmp_path / "a.vtu").read_bytes() == (tmp_path / "b.vtu").read_bytes()
