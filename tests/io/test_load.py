"""Loading a model's surfaces and wells into the run's local frame: shifted by the origin, snapped to the grid."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import UTM, l_patch, plane_cloud

from foldmesh.datatypes import PointCloud, Polyline, TriSurface
from foldmesh.errors import InputError, ModelError
from foldmesh.io.load import data_points, load_surface, load_well
from foldmesh.model import SurfaceSpec, WellSpec
from foldmesh.tol import Tolerance

ORIGIN = np.asarray(UTM)
TOL = Tolerance(scale=2500.0)


def _write_xyz(path: Path, points: np.ndarray) -> Path:
    path.write_text("".join(" ".join(repr(float(v)) for v in row) + "\n" for row in points))
    return path


def _write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in vertices.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces.tolist()]
    path.write_text("\n".join(lines) + "\n")
    return path


def _on_grid(values: np.ndarray, quantum: float) -> bool:
    return bool(np.all(values / quantum == np.round(values / quantum)))


def _patch():
    vertices, faces = l_patch(150.0, offset=UTM)
    return vertices, faces


# --- surfaces ------------------------------------------------------------------------------------


def test_a_cloud_is_shifted_by_the_origin_and_snapped_to_the_data_grid():
    points = plane_cloud(300, seed=1) + ORIGIN
    loaded = load_surface(SurfaceSpec("H", data=PointCloud(points)), origin=ORIGIN, tol=TOL)
    assert isinstance(loaded, PointCloud)
    q = TOL.quantum(TOL.data_grid)
    assert q == 2.0 ** -9  # the power of two at or below 1e-6 * 2500
    assert _on_grid(loaded.points, q)
    assert np.abs(loaded.points - (points - ORIGIN)).max() <= 0.5 * q
    assert np.array_equal(loaded.points, TOL.quantize(points - ORIGIN, grid=TOL.data_grid))


def test_the_same_cloud_at_another_origin_loads_bit_identically():
    # The contract behind byte-identical meshes of translated models: local input does not depend on the offset.
    local = plane_cloud(300, seed=2)
    here = load_surface(SurfaceSpec("H", data=PointCloud(local)), origin=np.zeros(3), tol=TOL)
    there = load_surface(SurfaceSpec("H", data=PointCloud(local + ORIGIN)), origin=ORIGIN, tol=TOL)
    assert np.array_equal(here.points, there.points)


@pytest.mark.parametrize("boundary", ["auto", "mesh"])
def test_a_triangulated_surface_meshed_by_its_triangles_stays_a_trisurface(boundary):
    vertices, faces = _patch()
    spec = SurfaceSpec("F", role="fault", data=TriSurface(vertices, faces, "from_file"), boundary=boundary)
    loaded = load_surface(spec, origin=ORIGIN, tol=TOL)
    assert isinstance(loaded, TriSurface) and loaded.name == "F"
    assert np.array_equal(loaded.faces, faces)
    # Snapped to the finer merge grid, so that its boundary edges keep their shape.
    q = TOL.quantum(TOL.merge)
    assert q < TOL.quantum(TOL.data_grid) / 1000
    assert _on_grid(loaded.vertices, q)
    assert np.abs(loaded.vertices - (vertices - ORIGIN)).max() <= 0.5 * q


@pytest.mark.parametrize("kwargs", [{"as_points": True}, {"boundary": "alpha"}, {"boundary": "convex"},
                                    {"boundary": "angular_gap"}])
def test_a_triangulated_surface_used_as_points_becomes_a_cloud_of_its_vertices(kwargs):
    vertices, faces = _patch()
    loaded = load_surface(SurfaceSpec("F", data=TriSurface(vertices, faces), **kwargs), origin=ORIGIN, tol=TOL)
    assert isinstance(loaded, PointCloud) and loaded.name == "F"
    assert len(loaded.points) == len(vertices)
    assert np.array_equal(loaded.points, TOL.quantize(vertices - ORIGIN, grid=TOL.data_grid))


def test_files_are_read_and_named_after_the_surface(tmp_path):
    points = plane_cloud(50, seed=3) + ORIGIN
    cloud = load_surface(SurfaceSpec("Top", source=_write_xyz(tmp_path / "top.xyz", points)), origin=ORIGIN,
                         tol=TOL)
    assert isinstance(cloud, PointCloud) and cloud.name == "Top"
    assert np.array_equal(cloud.points, TOL.quantize(points - ORIGIN, grid=TOL.data_grid))
    vertices, faces = _patch()
    mesh = load_surface(SurfaceSpec("Fault", source=_write_obj(tmp_path / "f.obj", vertices, faces)),
                        origin=ORIGIN, tol=TOL)
    assert isinstance(mesh, TriSurface) and mesh.name == "Fault"
    assert np.array_equal(mesh.faces, faces)
    assert np.abs(mesh.vertices - (vertices - ORIGIN)).max() <= 0.5 * TOL.quantum(TOL.merge)


def test_the_input_is_not_modified():
    points = plane_cloud(50, seed=4) + ORIGIN
    cloud = PointCloud(points)
    load_surface(SurfaceSpec("H", data=cloud), origin=ORIGIN, tol=TOL)
    assert np.array_equal(cloud.points, points)


def test_a_file_with_nan_rows_is_refused_naming_the_file_and_the_line(tmp_path):
    path = tmp_path / "horizon.xyz"
    path.write_text("0 0 0\n1 0 0\nnan 1 0\n0 1 1\n")
    with pytest.raises(InputError, match=rf"{path}: line 3: 'nan 1 0' has a NaN or infinite coordinate"):
        load_surface(SurfaceSpec("H", source=path), origin=np.zeros(3), tol=TOL)


def test_a_file_with_nan_rows_is_refused_naming_the_file_and_row(tmp_path):
    path = tmp_path / "horizon.xyz"
    path.write_text("0 0 0\n1 0 0\nnan 1 0\n0 1 1\n")
    with pytest.raises(InputError, match=rf"{path}.*3"):
        load_surface(SurfaceSpec("H", source=path), origin=np.zeros(3), tol=TOL)


def test_too_few_points_in_a_file_are_refused_naming_the_file(tmp_path):
    path = _write_xyz(tmp_path / "two.xyz", np.array([[0.0, 0, 0], [1.0, 0, 0]]))
    with pytest.raises(InputError, match=rf"{path}: 2 points found, but a surface needs at least 3"):
        load_surface(SurfaceSpec("H", source=path), origin=np.zeros(3), tol=TOL)


def test_boundary_mesh_on_a_point_file_is_a_model_error(tmp_path):
    path = _write_xyz(tmp_path / "cloud.xyz", plane_cloud(20))
    with pytest.raises(ModelError, match=rf"surface 'H': boundary = \"mesh\" needs a triangulated source .* "
                                         rf"but {path} holds only points; use boundary = \"alpha\""):
        load_surface(SurfaceSpec("H", source=path, boundary="mesh"), origin=np.zeros(3), tol=TOL)


def test_data_points_of_a_cloud_and_of_a_mesh():
    vertices, faces = _patch()
    assert np.array_equal(data_points(TriSurface(vertices, faces)), vertices)
    assert np.array_equal(data_points(PointCloud(vertices)), vertices)


# --- wells ---------------------------------------------------------------------------------------


def test_a_csv_trajectory_is_shifted_and_snapped_in_order(tmp_path):
    t = np.linspace(0.0, 1.0, 12)
    track = np.column_stack([300 + 50 * t, 400 + 20 * t**2, -900 * t]) + ORIGIN
    path = tmp_path / "gt1.csv"
    path.write_text("x,y,z\n" + "".join(",".join(repr(float(v)) for v in row) + "\n" for row in track))
    well = load_well(WellSpec("GT1", source=path), origin=ORIGIN, tol=TOL)
    assert isinstance(well, Polyline) and well.name == "GT1" and not well.closed
    q = TOL.quantum(TOL.data_grid)
    assert _on_grid(well.points, q)
    assert np.abs(well.points - (track - ORIGIN)).max() <= 0.5 * q
    assert np.all(np.diff(well.points[:, 2]) < 0)  # file order kept


def test_an_in_memory_trajectory_is_loaded_the_same_way():
    track = np.array([[10.0, 20.0, -5.0], [11.0, 20.5, -500.0], [12.5, 21.0, -900.0]]) + ORIGIN
    well = load_well(WellSpec("W", data=track), origin=ORIGIN, tol=TOL)
    assert np.array_equal(well.points, TOL.quantize(track - ORIGIN, grid=TOL.data_grid))
    assert well.name == "W"


def test_a_trajectory_file_with_one_row_is_refused_naming_the_file(tmp_path):
    path = tmp_path / "short.csv"
    path.write_text("x,y,z\n1,2,3\n")
    with pytest.raises(InputError, match=rf"{path}: 1 point found, but a well needs at least 2"):
        load_well(WellSpec("W", source=path), origin=np.zeros(3), tol=TOL)
