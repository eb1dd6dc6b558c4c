"""Readers of foldmesh.io: round trips through files written in tmp_path."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from foldmesh.datatypes import PointCloud, Polyline, TriSurface
from foldmesh.errors import InputError, MissingFileError
from foldmesh.io import SUPPORTED_EXTENSIONS, read, read_points, read_polyline

# Points at UTM coordinates, where float32 storage is visibly lossy.
OFFSET = np.array([5.5e5, 7.8e6, -2.0e3])


def utm_points(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return OFFSET + rng.random((n, 3)) * [2.0e4, 1.5e4, 1.0e3]


def fmt(value: float) -> str:
    return repr(float(value))  # shortest string that reads back to the same float64


def write_rows(path: Path, points: np.ndarray, separator: str = ",", *, header: str | None = None) -> Path:
    lines = [] if header is None else [header]
    lines += [separator.join(fmt(value) for value in row) for row in points]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_open3d_cloud(path: Path, points: np.ndarray) -> None:
    import open3d

    open3d.io.write_point_cloud(str(path), open3d.geometry.PointCloud(open3d.utility.Vector3dVector(points)))


def write_open3d_mesh(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    import open3d

    mesh = open3d.geometry.TriangleMesh(open3d.utility.Vector3dVector(vertices), open3d.utility.Vector3iVector(faces))
    open3d.io.write_triangle_mesh(str(path), mesh)


def grid_faces(nx: int, ny: int) -> np.ndarray:
    """Triangles of an nx-by-ny grid of points numbered row by row."""
    ids = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = ids[:-1, :-1].ravel(), ids[:-1, 1:].ravel(), ids[1:, 1:].ravel(), ids[1:, :-1].ravel()
    return np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def grid_points(nx: int = 4, ny: int = 3, seed: int = 1) -> np.ndarray:
    x, y = np.meshgrid(np.linspace(0, 3000, nx), np.linspace(0, 2000, ny))
    rng = np.random.default_rng(seed)
    z = 50 * np.sin(x / 700) + rng.random(x.shape)
    return OFFSET + np.column_stack([x.ravel(), y.ravel(), z.ravel()]) + rng.random((nx * ny, 3)) * 1e-3


# --------------------------------------------------------------------------- text


@pytest.mark.parametrize("separator", [",", ";", " ", "\t", "   ", ", ", " ; ", "\t "], ids=repr)
def test_text_separators_round_trip_exactly(tmp_path, separator):
    points = utm_points(50)
    cloud = read(write_rows(tmp_path / "top.xyz", points, separator))
    assert isinstance(cloud, PointCloud)
    assert cloud.name == "top"
    np.testing.assert_array_equal(cloud.points, points)  # full float64 precision


@pytest.mark.parametrize("extension", [".csv", ".txt", ".XYZ"])
def test_text_extensions(tmp_path, extension):
    points = utm_points(5)
    np.testing.assert_array_equal(read(write_rows(tmp_path / f"p{extension}", points)).points, points)


def test_header_without_names_uses_first_three_columns(tmp_path):
    points = utm_points(6)
    path = write_rows(tmp_path / "p.csv", points, header="col1,col2,col3")
    np.testing.assert_array_equal(read(path).points, points)


def test_header_names_pick_columns_in_any_order(tmp_path):
    points = utm_points(6)
    path = write_rows(tmp_path / "p.csv", points[:, [1, 0, 2]], header="Y,X,Z")
    np.testing.assert_array_equal(read(path).points, points)


def test_header_names_with_extra_columns_and_units(tmp_path):
    points = utm_points(6)
    ids = np.arange(6.0)[:, None]
    table = np.hstack([ids, points[:, [2]], points[:, [0]], ids * 2, points[:, [1]]])
    path = write_rows(tmp_path / "p.txt", table, "\t", header="id\tElevation [m]\tEasting (m)\tvalue\tNorthing (m)")
    np.testing.assert_array_equal(read(path).points, points)


def test_header_blank_separated_with_unit_tokens(tmp_path):
    points = utm_points(4)
    path = write_rows(tmp_path / "p.xyz", points, " ", header="X (m) Y (m) Z (m)")
    np.testing.assert_array_equal(read(path).points, points)


def test_depth_column_is_used_as_z_unchanged(tmp_path):
    points = utm_points(4)
    path = write_rows(tmp_path / "p.csv", points, header="easting,northing,depth")
    np.testing.assert_array_equal(read(path).points, points)


def test_several_header_lines_and_comments(tmp_path):
    points = utm_points(4)
    rows = [",".join(fmt(v) for v in row) for row in points]
    text = "\n".join(
        ["# exported by a survey tool", "Survey 2019", "", "x,y,z  # metres", rows[0], "# a comment", ""]
        + [rows[1] + " # note", "   ", rows[2], "\t", rows[3], ""]
    )
    (tmp_path / "p.csv").write_text(text)
    np.testing.assert_array_equal(read(tmp_path / "p.csv").points, points)


def test_partial_header_names_are_an_error(tmp_path):
    path = write_rows(tmp_path / "p.csv", utm_points(4), header="easting,northing,value")
    with pytest.raises(InputError, match=r"line 1.*none for z"):
        read(path)


def test_blank_separated_names_that_do_not_match_columns(tmp_path):
    table = np.hstack([np.arange(4.0)[:, None], utm_points(4)])
    path = write_rows(tmp_path / "p.txt", table, " ", header="point id x y z")
    with pytest.raises(InputError, match=r"5 names but the rows have 4 columns"):
        read(path)


def test_crlf_and_byte_order_mark(tmp_path):
    points = utm_points(5)
    path = tmp_path / "p.csv"
    text = "\r\n".join(["x,y,z"] + [",".join(fmt(v) for v in row) for row in points])
    path.write_bytes(b"\xef\xbb\xbf" + text.encode())
    np.testing.assert_array_equal(read(path).points, points)


def test_malformed_value_names_line_and_text(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("x,y,z\n1,2,3\n# c\n4,5,6\n7,abc,9\n10,11,12\n")
    with pytest.raises(InputError, match=r"p\.csv: line 5: y value 'abc' in '7,abc,9' is not a number.*fix or delete"):
        read(path)


def test_too_few_columns_names_line(tmp_path):
    path = tmp_path / "p.xyz"
    path.write_text("1 2 3\n4 5 6\n\n7 8\n10 11 12\n")
    with pytest.raises(InputError, match=r"line 4: '7 8' has 2 columns.*expected at least 3"):
        read(path)


def test_empty_field_names_line(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("1,2,3\n4,,6\n7,8,9\n")
    with pytest.raises(InputError, match=r"line 2: y value ''"):
        read(path)


def test_decimal_comma_gets_a_hint(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("1,5;2,5;3,5\n1;2;3\n")
    with pytest.raises(InputError, match=r"line 1: .*decimals with '\.'"):
        read(path)


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "NaN"])
def test_non_finite_row_names_line(tmp_path, bad):
    path = tmp_path / "p.csv"
    path.write_text(f"x,y,z\n1,2,3\n4,5,6\n7,{bad},9\n10,11,12\n")
    with pytest.raises(InputError, match=r"p\.csv: line 4: .*NaN or infinite.*remove or fill the rows"):
        read(path)


def test_nan_in_an_ignored_column_is_fine(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("1,2,3,nan\n4,5,6,nan\n7,8,9,1\n")
    np.testing.assert_array_equal(read(path).points, [[1, 2, 3], [4, 5, 6], [7, 8, 9]])


def test_two_points_are_too_few(tmp_path):
    path = write_rows(tmp_path / "p.csv", utm_points(2))
    with pytest.raises(InputError, match=r"p\.csv: 2 points found.*at least 3"):
        read(path)


def test_header_only_file(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("x,y,z\n# nothing else\n")
    with pytest.raises(InputError, match="no row of numbers"):
        read(path)


def test_name_argument_overrides_stem(tmp_path):
    path = write_rows(tmp_path / "p.csv", utm_points(3))
    assert read(path, name="top_reservoir").name == "top_reservoir"
    assert read(str(path)).name == "p"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    points=arrays(
        np.float64,
        st.tuples(st.integers(3, 25), st.just(3)),
        elements=st.floats(allow_nan=False, allow_infinity=False, width=64),
    ),
    separator=st.sampled_from([",", ";", " ", "\t", "  ", ", ", "; "]),
    header=st.sampled_from([None, "x y z", "X,Y,Z", "a;b;c", "easting\tnorthing\televation"]),
    extra=st.booleans(),
)
def test_text_parser_reads_back_any_finite_array(tmp_path_factory, points, separator, header, extra):
    table = np.hstack([points, np.ones((len(points), 1))]) if extra else points
    path = write_rows(tmp_path_factory.mktemp("h") / "cloud.xyz", table, separator, header=header)
    np.testing.assert_allclose(read(path).points, points, rtol=1e-12, atol=0)


# ---------------------------------------------------------------------- errors


def test_missing_file(tmp_path):
    missing = tmp_path / "data" / "nowhere.ply"
    with pytest.raises(MissingFileError, match=r"nowhere\.ply: file not found.*relative to the folder of the model"):
        read(missing)
    assert issubclass(MissingFileError, InputError)
    assert issubclass(MissingFileError, FileNotFoundError)
    with pytest.raises(FileNotFoundError):
        read_polyline(tmp_path / "nowhere.csv")


def test_unknown_extension_lists_supported(tmp_path):
    path = tmp_path / "surface.dxf"
    path.write_text("0\nSECTION\n")
    with pytest.raises(InputError, match=r"'\.dxf'.*\.csv, \.obj, \.ply, \.stl, \.ts, \.txt, \.vtk, \.vtp, \.xyz"):
        read(path)
    assert SUPPORTED_EXTENSIONS == (".csv", ".obj", ".ply", ".stl", ".ts", ".txt", ".vtk", ".vtp", ".xyz")


@pytest.mark.parametrize("extension", SUPPORTED_EXTENSIONS)
def test_empty_file(tmp_path, extension):
    path = tmp_path / f"empty{extension}"
    path.write_bytes(b"")
    with pytest.raises(InputError, match="the file is empty"):
        read(path)


def test_folder_is_not_a_file(tmp_path):
    (tmp_path / "dir.csv").mkdir()
    with pytest.raises(InputError, match="is a folder"):
        read(tmp_path / "dir.csv")


# ------------------------------------------------------------------------- PLY


def test_ply_points_only_double_is_exact(tmp_path):
    points = utm_points(40)
    write_open3d_cloud(tmp_path / "cloud.ply", points)  # binary, double
    cloud = read(tmp_path / "cloud.ply")
    assert isinstance(cloud, PointCloud)
    np.testing.assert_array_equal(cloud.points, points)


def test_ply_with_faces_double_is_exact(tmp_path):
    vertices, faces = grid_points(), grid_faces(4, 3)
    write_open3d_mesh(tmp_path / "surf.ply", vertices, faces)  # binary, double
    surface = read(str(tmp_path / "surf.ply"))
    assert isinstance(surface, TriSurface)
    np.testing.assert_array_equal(surface.vertices, vertices)
    np.testing.assert_array_equal(surface.faces, faces)


def test_ply_float32_keeps_float32_values_and_vertex_order(tmp_path):
    import trimesh

    vertices, faces = grid_points(), grid_faces(4, 3)
    vertices = np.vstack([vertices, vertices[:1]])  # a duplicate and unused vertex: must not be merged or dropped
    path = tmp_path / "surf.ply"
    trimesh.Trimesh(vertices, faces, process=False).export(path)
    surface = read(path)
    np.testing.assert_array_equal(surface.vertices, vertices.astype(np.float32).astype(np.float64))
    np.testing.assert_array_equal(surface.faces, faces)
    assert not np.array_equal(surface.vertices, vertices)  # float32 at UTM: not exact


def test_ply_polygons_are_split_into_triangles(tmp_path):
    vertices = utm_points(6)
    header = (
        "ply\nformat ascii 1.0\nelement vertex 6\nproperty double x\nproperty double y\nproperty double z\n"
        "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
    )
    body = "\n".join(" ".join(fmt(v) for v in row) for row in vertices) + "\n3 0 1 2\n4 2 3 4 5\n"
    (tmp_path / "q.ply").write_text(header + body)
    surface = read(tmp_path / "q.ply")
    np.testing.assert_array_equal(surface.vertices, vertices)  # ASCII with 17 digits is exact too
    assert len(surface.faces) == 3
    np.testing.assert_array_equal(surface.faces[0], [0, 1, 2])
    assert set(surface.faces[1:].ravel()) == {2, 3, 4, 5}


def test_ply_without_trimesh_falls_back_to_open3d(tmp_path, monkeypatch):
    vertices, faces = grid_points(), grid_faces(4, 3)
    write_open3d_mesh(tmp_path / "s.ply", vertices, faces)
    write_open3d_cloud(tmp_path / "c.ply", vertices)
    monkeypatch.setitem(sys.modules, "trimesh", None)  # import trimesh -> ImportError
    surface = read(tmp_path / "s.ply")
    np.testing.assert_array_equal(surface.vertices, vertices)
    np.testing.assert_array_equal(surface.faces, faces)
    cloud = read(tmp_path / "c.ply")
    assert isinstance(cloud, PointCloud)
    np.testing.assert_array_equal(cloud.points, vertices)


def test_ply_garbage_and_no_vertices(tmp_path):
    (tmp_path / "bad.ply").write_text("this is not a ply file\n")
    with pytest.raises(InputError, match=r"bad\.ply: not a readable PLY file"):
        read(tmp_path / "bad.ply")
    properties = "".join(f"property float {axis}\n" for axis in "xyz")
    header = f"ply\nformat ascii 1.0\nelement vertex 0\n{properties}end_header\n"
    (tmp_path / "none.ply").write_text(header)
    with pytest.raises(InputError, match=r"none\.ply: no points found"):
        read(tmp_path / "none.ply")


# ------------------------------------------------------------------------- OBJ


def test_obj_written_by_trimesh(tmp_path):
    import trimesh

    vertices, faces = grid_points(), grid_faces(4, 3)
    path = tmp_path / "s.obj"
    trimesh.Trimesh(vertices, faces, process=False).export(path)
    surface = read(path)
    assert isinstance(surface, TriSurface)
    np.testing.assert_array_equal(surface.faces, faces)
    # trimesh writes 8 decimals: exact to 1e-8 m, not to the last bit.
    np.testing.assert_allclose(surface.vertices, vertices, rtol=0, atol=1e-8)


def test_obj_exact_vertices_polygons_and_index_forms(tmp_path):
    vertices = utm_points(8)
    lines = ["# test", "o part"] + [f"v {fmt(a)} {fmt(b)} {fmt(c)} 0.5 0.5 0.5" for a, b, c in vertices[:6]]
    lines += ["vt 0 0", "vt 1 0", "vn 0 0 1", "f 1/1/1 2/2/1 3/1/1", "f 3//1 4//1 5//1 6//1", "usemtl rock"]
    lines += [f"v {fmt(a)} {fmt(b)} {fmt(c)}" for a, b, c in vertices[6:]]
    lines += ["f -3 -2 -1  # negative: relative to the vertices above", ""]
    (tmp_path / "s.obj").write_text("\n".join(lines))
    surface = read(tmp_path / "s.obj")
    np.testing.assert_array_equal(surface.vertices, vertices)  # all 8, in file order, none split
    np.testing.assert_array_equal(surface.faces, [[0, 1, 2], [2, 3, 4], [2, 4, 5], [5, 6, 7]])


def test_obj_unused_vertices_are_kept(tmp_path):
    vertices = utm_points(5)
    lines = [f"v {fmt(a)} {fmt(b)} {fmt(c)}" for a, b, c in vertices] + ["f 2 4 5"]
    (tmp_path / "s.obj").write_text("\n".join(lines))
    surface = read(tmp_path / "s.obj")
    np.testing.assert_array_equal(surface.vertices, vertices)
    np.testing.assert_array_equal(surface.faces, [[1, 3, 4]])


def test_obj_points_only(tmp_path):
    vertices = utm_points(5)
    (tmp_path / "p.obj").write_text("\n".join(f"v {fmt(a)} {fmt(b)} {fmt(c)}" for a, b, c in vertices))
    cloud = read(tmp_path / "p.obj")
    assert isinstance(cloud, PointCloud)
    np.testing.assert_array_equal(cloud.points, vertices)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("v 1 2 3\nv 4 5\nv 7 8 9\nf 1 2 3\n", r"line 2: 'v 4 5' is not a vertex"),
        ("v 1 2 3\nv 4 5 6\nv 7 8 9\nf 1 2 4\n", r"line 4: face 'f 1 2 4' uses a vertex that does not exist"),
        ("v 1 2 3\nv 4 5 6\nv 7 8 9\nf 1 2 3\nf 0 1 2\n", r"line 5: .*index 0"),
        ("v 1 2 3\nv 4 5 6\nv 7 8 9\nf 1 2\n", r"line 4: .*fewer than three"),
        ("v 1 2 3\nv 4 5 6\nv 7 8 9\nf 1 2 x\n", r"line 4: .*not an integer"),
        ("# no geometry\nvt 0 0\n", r"no 'v x y z' vertex lines"),
    ],
)
def test_obj_errors_name_the_line(tmp_path, text, match):
    (tmp_path / "bad.obj").write_text(text)
    with pytest.raises(InputError, match=match):
        read(tmp_path / "bad.obj")


# ------------------------------------------------------------------------- VTK


def quad_surface():
    import pyvista

    vertices = utm_points(7)
    return vertices, pyvista.PolyData(vertices, faces=np.hstack([[3, 0, 1, 2], [4, 2, 3, 4, 5]]))


@pytest.mark.parametrize("extension", [".vtp", ".vtk"])
def test_vtk_binary_exact_and_polygons_triangulated(tmp_path, extension):
    vertices, poly = quad_surface()  # vertex 6 is unused and must be kept
    path = tmp_path / f"s{extension}"
    poly.save(path)
    surface = read(path)
    assert isinstance(surface, TriSurface)
    np.testing.assert_array_equal(surface.vertices, vertices)
    np.testing.assert_array_equal(surface.faces, [[0, 1, 2], [2, 3, 4], [2, 4, 5]])


def test_vtk_ascii_keeps_about_eleven_digits(tmp_path):
    vertices, poly = quad_surface()
    poly.save(tmp_path / "s.vtk", binary=False)
    surface = read(tmp_path / "s.vtk")
    np.testing.assert_allclose(surface.vertices, vertices, rtol=0, atol=1e-3)


def test_stl_is_float32_and_merged(tmp_path):
    vertices, poly = quad_surface()
    poly.triangulate().save(tmp_path / "s.stl")
    surface = read(tmp_path / "s.stl")
    assert isinstance(surface, TriSurface)
    assert len(surface.faces) == 3
    used = vertices[:6].astype(np.float32).astype(np.float64)
    # STL stores corners per triangle; the reader merges them into 6 vertices.
    np.testing.assert_array_equal(np.unique(surface.vertices, axis=0), np.unique(used, axis=0))
    def corner_sets(triangles):
        return {frozenset(map(tuple, corners)) for corners in triangles}

    assert corner_sets(surface.vertices[surface.faces]) == corner_sets(used[[[0, 1, 2], [2, 3, 4], [2, 4, 5]]])


@pytest.mark.parametrize("extension", [".vtp", ".vtk"])
def test_vtk_points_only(tmp_path, extension):
    import pyvista

    points = utm_points(9)
    pyvista.PolyData(points).save(tmp_path / f"p{extension}")  # one vertex cell per point
    cloud = read(tmp_path / f"p{extension}")
    assert isinstance(cloud, PointCloud)
    np.testing.assert_array_equal(cloud.points, points)


def test_vtk_lines_only_is_a_point_cloud(tmp_path):
    import pyvista

    points = utm_points(5)
    pyvista.PolyData(points, lines=[5, 0, 1, 2, 3, 4]).save(tmp_path / "contour.vtp")
    cloud = read(tmp_path / "contour.vtp")
    assert isinstance(cloud, PointCloud)
    np.testing.assert_array_equal(cloud.points, points)


def test_vtk_unstructured_grid_surface(tmp_path):
    import pyvista

    vertices = utm_points(10)
    cells = {
        pyvista.CellType.TRIANGLE: np.array([[0, 1, 2], [2, 3, 4]]),
        pyvista.CellType.QUAD: np.array([[5, 6, 7, 8]]),
    }
    pyvista.UnstructuredGrid(cells, vertices).save(tmp_path / "ug.vtk")
    surface = read(tmp_path / "ug.vtk")
    np.testing.assert_array_equal(surface.vertices, vertices)
    assert len(surface.faces) == 4
    assert {tuple(f) for f in surface.faces[:2]} == {(0, 1, 2), (2, 3, 4)}
    assert set(surface.faces[2:].ravel()) == {5, 6, 7, 8}


def test_vtk_structured_grid_surface_and_cell_free_grid(tmp_path):
    import pyvista

    x, y, z = np.meshgrid(np.arange(4.0), np.arange(3.0), np.zeros(1), indexing="ij")
    grid = pyvista.StructuredGrid(x + OFFSET[0], y + OFFSET[1], z + OFFSET[2])  # a gridded horizon
    grid.save(tmp_path / "sg.vtk")
    surface = read(tmp_path / "sg.vtk")
    np.testing.assert_array_equal(surface.vertices, grid.points)
    assert len(surface.faces) == 12  # 6 quads
    points = utm_points(5)
    empty = pyvista.UnstructuredGrid(np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.uint8), points)
    empty.save(tmp_path / "pts.vtk")
    cloud = read(tmp_path / "pts.vtk")
    assert isinstance(cloud, PointCloud)
    np.testing.assert_array_equal(cloud.points, points)


def test_vtk_volume_cells_are_rejected(tmp_path):
    import pyvista

    grid = pyvista.UnstructuredGrid({pyvista.CellType.TETRA: np.array([[0, 1, 2, 3]])}, utm_points(4))
    grid.save(tmp_path / "vol.vtk")
    with pytest.raises(InputError, match="volume cells"):
        read(tmp_path / "vol.vtk")


@pytest.mark.parametrize("extension", [".vtp", ".vtk"])
def test_vtk_garbage_is_an_input_error_and_prints_nothing(tmp_path, capfd, extension):
    path = tmp_path / f"bad{extension}"
    path.write_text("not a vtk file at all\n")
    with pytest.raises(InputError, match=r"bad\.vt[pk]: not a readable"):
        read(path)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_vtk_no_points(tmp_path):
    (tmp_path / "empty.vtk").write_text("# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 0 float\n")
    with pytest.raises(InputError, match="no points"):
        read(tmp_path / "empty.vtk")


# ------------------------------------------------------------------ read_points


@pytest.mark.parametrize("extension", [".vtp", ".obj"])
def test_read_points_of_a_surface(tmp_path, extension):
    vertices, poly = quad_surface()
    path = tmp_path / f"s{extension}"
    if extension == ".vtp":
        poly.save(path)
    else:
        path.write_text("\n".join(f"v {fmt(a)} {fmt(b)} {fmt(c)}" for a, b, c in vertices) + "\nf 1 2 3\n")
    cloud = read_points(path, name="horizon")
    assert isinstance(cloud, PointCloud)
    assert cloud.name == "horizon"
    np.testing.assert_array_equal(cloud.points, vertices)


def test_read_points_of_a_cloud(tmp_path):
    points = utm_points(4)
    np.testing.assert_array_equal(read_points(write_rows(tmp_path / "p.csv", points)).points, points)


# ------------------------------------------------------------------- polylines


def well_points(n: int = 20) -> np.ndarray:
    depth = np.linspace(0, -2500, n)
    return OFFSET + np.column_stack([100 * np.sin(depth / 900), 50 * (depth / 2500) ** 2, depth])


@pytest.mark.parametrize("extension", [".csv", ".xyz", ".txt"])
def test_read_polyline_text_keeps_order(tmp_path, extension):
    points = well_points()[::-1]  # order must be kept, not sorted
    path = write_rows(tmp_path / f"gt1{extension}", points, "," if extension == ".csv" else " ", header="x y z")
    well = read_polyline(path)
    assert isinstance(well, Polyline)
    assert well.name == "gt1" and not well.closed
    np.testing.assert_array_equal(well.points, points)


def test_read_polyline_two_points_is_enough(tmp_path):
    points = well_points(2)
    np.testing.assert_array_equal(read_polyline(write_rows(tmp_path / "w.csv", points)).points, points)
    with pytest.raises(InputError, match="1 point found"):
        read_polyline(write_rows(tmp_path / "w1.csv", points[:1]))


@pytest.mark.parametrize("extension", [".vtp", ".vtk"])
def test_read_polyline_vtk_follows_the_cell_order(tmp_path, extension):
    import pyvista

    points = well_points(6)
    storage = np.array([3, 0, 5, 1, 4, 2])  # stored shuffled; the line cell gives the order
    order = np.argsort(storage)
    pyvista.PolyData(points[storage], lines=np.hstack([[6], order])).save(tmp_path / f"w{extension}")
    well = read_polyline(tmp_path / f"w{extension}", name="GT1")
    assert well.name == "GT1"
    np.testing.assert_array_equal(well.points, points)


def test_read_polyline_vtk_segments_are_chained(tmp_path):
    import pyvista

    points = well_points(5)
    segments = np.hstack([[2, i, i + 1] for i in range(4)])
    pyvista.PolyData(points, lines=segments).save(tmp_path / "w.vtp")
    np.testing.assert_array_equal(read_polyline(tmp_path / "w.vtp").points, points)


def test_read_polyline_vtk_closed_loop(tmp_path):
    import pyvista

    points = well_points(4)
    pyvista.PolyData(points, lines=[5, 0, 1, 2, 3, 0]).save(tmp_path / "loop.vtp")
    loop = read_polyline(tmp_path / "loop.vtp")
    assert loop.closed
    np.testing.assert_array_equal(loop.points, points)


def test_read_polyline_vtk_errors(tmp_path):
    import pyvista

    points = well_points(5)
    pyvista.PolyData(points, lines=[2, 0, 1, 2, 3, 4]).save(tmp_path / "broken.vtp")
    with pytest.raises(InputError, match="do not form one chain"):
        read_polyline(tmp_path / "broken.vtp")
    pyvista.PolyData(points).save(tmp_path / "points.vtp")
    with pytest.raises(InputError, match="no line cells"):
        read_polyline(tmp_path / "points.vtp")


def test_read_polyline_unsupported_extension(tmp_path):
    (tmp_path / "w.ply").write_text("ply\n")
    with pytest.raises(InputError, match=r"well trajectory.*\.csv, \.pl, \.txt, \.vtk, \.vtp, \.xyz"):
        read_polyline(tmp_path / "w.ply")


# ------------------------------------------------------------------ the package


def test_import_is_cheap():
    root = Path(__file__).resolve().parents[2]
    code = (
        "import sys, foldmesh.io; "
        "print(sorted(m for m in ('trimesh', 'open3d', 'pyvista', 'vtk', 'vtkmodules', 'scipy') if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


def test_readers_do_not_print(tmp_path, capfd):
    vertices, poly = quad_surface()
    poly.save(tmp_path / "s.vtp")
    write_open3d_cloud(tmp_path / "c.ply", vertices)
    write_rows(tmp_path / "c.csv", vertices)
    for name in ("s.vtp", "c.ply", "c.csv"):
        read(tmp_path / name)
    out, err = capfd.readouterr()
    assert out == "" and err == ""
