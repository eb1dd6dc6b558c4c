"""GOCAD TSurf / PLine reader: round trips of files written here, real files, malformed files."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from foldmesh.boundary import mesh_loops
from foldmesh.datatypes import Polyline, TriSurface
from foldmesh.errors import FoldmeshError, InputError
from foldmesh.io import SUPPORTED_EXTENSIONS, read, read_polyline
from foldmesh.io.gocad import read_lines, read_objects

DATA = Path(__file__).resolve().parents[2] / "data"
OFFSET = np.array([5.5e5, 3.75e6, 0.0])


def fmt(value) -> str:
    return repr(float(value))


def tsurf_text(name: str, vertices, parts, *, zpositive: str = "Elevation", atoms=(), start_id: int = 1,
               properties=None, extra: str = "") -> str:
    """A TSurf object: ``parts`` is a list of (vertex rows, triangles by row) — one TFACE each.

    ``atoms`` are (new id, existing row) pairs written after the vertices of
    the part that uses them; triangles may use ``("atom", new_id)``.
    """
    lines = ["GOCAD TSurf 1", "HEADER {", f"name: {name}", "*solid*color: 1 0 0 1", "}",
             "GOCAD_ORIGINAL_COORDINATE_SYSTEM", 'NAME " gocad Local"', "AXIS_NAME X Y Z", "AXIS_UNIT m m m",
             f"ZPOSITIVE {zpositive}", "END_ORIGINAL_COORDINATE_SYSTEM",
             "PROPERTY_CLASS_HEADER Z {", "kind: Depth", "is_z: on", "}"]
    if properties:
        names, values = properties
        lines += ["PROPERTIES " + " ".join(names), "NO_DATA_VALUES " + " ".join("-99999" for _ in names),
                  "ESIZES " + " ".join("1" for _ in names)]
    lines.append(extra) if extra else None
    for k, (rows, triangles, part_atoms) in enumerate(parts):
        lines.append("TFACE")
        for r in rows:
            x, y, z = vertices[r]
            if properties:
                row_values = " ".join(fmt(v) for v in properties[1][r])
                lines.append(f"PVRTX {start_id + r} {fmt(x)} {fmt(y)} {fmt(z)} {row_values}")
            else:
                lines.append(f"VRTX {start_id + r} {fmt(x)} {fmt(y)} {fmt(z)}")
        for new_id, row in part_atoms:
            lines.append(f"ATOM {new_id} {start_id + row}")
        for tri in triangles:
            lines.append("TRGL " + " ".join(str(t) for t in tri))
        lines.append(f"BSTONE {start_id + rows[0]}")
        lines.append(f"BORDER {10 ** 6 + k} {start_id + rows[0]} {start_id + rows[1]}")
    lines.append("END")
    return "\n".join(lines) + "\n"


def square_with_hole(n: int = 6, z=lambda x, y: 0.01 * x * y):
    """An n-by-n grid (UTM-sized) with the middle cell removed: vertices, triangles (rows)."""
    x, y = np.meshgrid(np.arange(n) * 100.0, np.arange(n) * 100.0)
    ids = np.arange(n * n).reshape(n, n)
    a, b, c, d = ids[:-1, :-1], ids[:-1, 1:], ids[1:, 1:], ids[1:, :-1]
    keep = np.ones((n - 1, n - 1), dtype=bool)
    keep[(n - 1) // 2, (n - 1) // 2] = False
    faces = np.concatenate([np.column_stack([a[keep], b[keep], c[keep]]), np.column_stack([a[keep], c[keep], d[keep]])])
    vertices = np.column_stack([x.ravel(), y.ravel(), z(x.ravel(), y.ravel())]) + OFFSET
    return vertices, faces


# --------------------------------------------------------------------------- round trips


def test_registered_extensions():
    assert ".ts" in SUPPORTED_EXTENSIONS
    assert ".pl" not in SUPPORTED_EXTENSIONS  # lines only: a well source, not a surface


def test_single_tsurf_round_trip_exact(tmp_path):
    vertices, faces = square_with_hole()
    rows = np.arange(len(vertices))
    path = tmp_path / "top.ts"
    path.write_text(tsurf_text("Top", vertices, [(rows, faces + 1, [])]))
    surface = read(path)
    assert isinstance(surface, TriSurface) and surface.name == "top"
    np.testing.assert_array_equal(surface.vertices, vertices)  # float64 exact at UTM
    np.testing.assert_array_equal(surface.faces, faces)
    (obj,) = read_objects(path)
    assert (obj.kind, obj.name, obj.zpositive) == ("TSurf", "Top", "Elevation")
    np.testing.assert_array_equal(obj.parts, 0)


def test_multipart_tsurf_with_hole_joined_by_atoms(tmp_path):
    """Two TFACE parts; the second repeats the shared border as ATOMs and numbers its own vertices on."""
    vertices, faces = square_with_hole(n=6)
    n = 6
    # Split the grid at x = 200 (column 2): part 1 holds columns 0..2, part 2 columns 2..5.
    column = np.arange(len(vertices)) % n
    centroid_col = column[faces].mean(axis=1)
    first = centroid_col < 2
    rows1 = np.flatnonzero(column <= 2)
    rows2 = np.flatnonzero(column > 2)
    border = np.flatnonzero(column == 2)
    atom_id = {row: 1000 + k for k, row in enumerate(border)}  # ids of the border in part 2

    def ids(tri, in_second):
        return [atom_id[v] if (in_second and v in atom_id) else v + 1 for v in tri]

    part1 = [ids(t, False) for t in faces[first]]
    part2 = [ids(t, True) for t in faces[~first]]
    text = tsurf_text("Two parts", vertices, [(rows1, part1, []), (rows2, part2, [(atom_id[r], r) for r in border])])
    path = tmp_path / "parts.ts"
    path.write_text(text)
    surface = read(path)
    order = np.concatenate([rows1, rows2])  # file order of the VRTX lines
    np.testing.assert_array_equal(surface.vertices, vertices[order])
    # Triangles map back to the same vertex positions: ATOMs are the border vertices themselves.
    expected = np.sort(np.sort(vertices[np.concatenate([faces[first], faces[~first]])].reshape(-1, 9), axis=1), axis=0)
    got = np.sort(np.sort(surface.vertices[surface.faces].reshape(-1, 9), axis=1), axis=0)
    np.testing.assert_array_equal(got, expected)
    (obj,) = read_objects(path)
    np.testing.assert_array_equal(np.bincount(obj.parts), [first.sum(), (~first).sum()])
    loops = mesh_loops(surface.vertices, surface.faces)
    assert [len(loop) for loop in loops] == [4 * (n - 1), 4]  # one outer loop and the hole: the parts are joined


def test_depth_positive_flips_z(tmp_path):
    vertices, faces = square_with_hole(z=lambda x, y: 1000.0 + 0.1 * x)  # depths, positive down
    rows = np.arange(len(vertices))
    for zpositive, sign in (("Depth", -1.0), ("Elevation", 1.0), ("DEPTH", -1.0)):
        path = tmp_path / f"{zpositive}.ts"
        path.write_text(tsurf_text("H", vertices, [(rows, faces + 1, [])], zpositive=zpositive))
        surface = read(path)
        np.testing.assert_array_equal(surface.vertices[:, :2], vertices[:, :2])
        np.testing.assert_array_equal(surface.vertices[:, 2], sign * vertices[:, 2])
        assert read_objects(path)[0].zpositive == zpositive


def test_properties_and_no_data(tmp_path):
    vertices, faces = square_with_hole(n=4)
    values = np.column_stack([np.arange(len(vertices)) * 0.5, np.arange(len(vertices)) + 10.0])
    values[3, 1] = -99999
    rows = np.arange(len(vertices))
    path = tmp_path / "props.ts"
    path.write_text(tsurf_text("P", vertices, [(rows, faces + 1, [])], properties=(["porosity", "depth_m"], values)))
    (obj,) = read_objects(path)
    np.testing.assert_array_equal(obj.properties["porosity"], values[:, 0])
    expected = values[:, 1].copy()
    expected[3] = np.nan
    np.testing.assert_array_equal(obj.properties["depth_m"], expected)
    np.testing.assert_array_equal(obj.vertices, vertices)


def test_several_objects_are_one_surface_and_separable(tmp_path):
    a, fa = square_with_hole(n=4)
    b, fb = square_with_hole(n=5)
    b = b + [0, 0, -500.0]
    text = (tsurf_text("F1", a, [(np.arange(len(a)), fa + 1, [])])
            + tsurf_text("F2", b, [(np.arange(len(b)), fb, [])], zpositive="Depth", start_id=0))
    path = tmp_path / "faults.ts"
    path.write_text(text)
    objects = read_objects(path)
    assert [o.name for o in objects] == ["F1", "F2"]
    np.testing.assert_array_equal(objects[1].vertices[:, 2], -b[:, 2])
    np.testing.assert_array_equal(objects[1].faces, fb)  # ids from 0 in the second object
    merged = read(path)
    assert len(merged.vertices) == len(a) + len(b) and len(merged.faces) == len(fa) + len(fb)
    np.testing.assert_array_equal(merged.faces[len(fa):], fb + len(a))
    assert objects[0].surface().name == "F1"


def test_real_world_spellings(tmp_path):
    """Tabs, extra tokens after coordinates, comments, CRLF, a one-line header, no coordinate system."""
    text = ("GOCAD TSurf 1\r\nHEADER {name:tiny}\r\n# a comment\r\nTFACE\r\n"
            "VRTX 10\t0 0 0 CNXYZ\r\nVRTX 11 1 0 0\r\nVRTX 12 0 1 0\r\nVRTX 13 1 1 0.5\r\n"
            "TRGL 10 11 12\r\nTRGL 11 13 12\r\nEND\r\n")
    path = tmp_path / "tiny.ts"
    path.write_text(text)
    surface = read(path)
    np.testing.assert_array_equal(surface.faces, [[0, 1, 2], [1, 3, 2]])
    assert read_objects(path)[0].name == "tiny"


def pline_text(vertices, parts, *, segs: bool = True, atoms=()) -> str:
    lines = ["GOCAD PLine 1", "HEADER {", "name: GT1", "}", "ZPOSITIVE Depth"]
    for rows, part_atoms in parts:
        lines.append("ILINE")
        for r in rows:
            lines.append(f"VRTX {r + 1} {' '.join(fmt(v) for v in vertices[r])}")
        for new_id, row in part_atoms:
            lines.append(f"ATOM {new_id} {row + 1}")
        if segs:
            ids = [r + 1 for r in rows]
            if part_atoms:
                ids = [part_atoms[0][0]] + ids
            lines += [f"SEG {i} {j}" for i, j in zip(ids[:-1], ids[1:])]
    lines.append("END")
    return "\n".join(lines) + "\n"


def test_pline_well_round_trip_across_parts(tmp_path):
    rng = np.random.default_rng(3)
    depth = np.linspace(0, 2000, 12)
    points = OFFSET + np.column_stack([rng.random(12) * 10, rng.random(12) * 10, depth])
    # Second ILINE continues from the last vertex of the first through an ATOM.
    text = pline_text(points, [(np.arange(6), []), (np.arange(6, 12), [(500, 5)])])
    path = tmp_path / "gt1.pl"
    path.write_text(text)
    well = read_polyline(path)
    assert isinstance(well, Polyline) and not well.closed and well.name == "gt1"
    expected = points * [1, 1, -1]
    np.testing.assert_array_equal(well.points, expected)
    # Without SEG lines the vertices of each ILINE are joined in file order.
    path2 = tmp_path / "noseg.pl"
    path2.write_text(pline_text(points, [(np.arange(12), [])], segs=False))
    np.testing.assert_array_equal(read_polyline(path2).points, expected)


def test_pline_with_two_lines_and_a_branch(tmp_path):
    points = np.column_stack([np.zeros(6), np.zeros(6), np.arange(6.0)])
    path = tmp_path / "two.pl"
    path.write_text(pline_text(points, [(np.arange(3), []), (np.arange(3, 6), [])]))
    assert [len(line.points) for line in read_lines(path)] == [3, 3]
    with pytest.raises(InputError, match=r"two\.pl: holds 2 separate lines"):
        read_polyline(path)
    branch = path.read_text().replace("END\n", "SEG 2 6\nEND\n")
    path.write_text(branch)
    with pytest.raises(InputError, match="branches"):
        read_polyline(path)


# --------------------------------------------------------------------------- real files


def _own_counts(path: Path) -> tuple[int, int]:
    text = path.read_text()
    return (len(re.findall(r"^P?VRTX ", text, re.MULTILINE)), len(re.findall(r"^TRGL ", text, re.MULTILINE)))


REAL = sorted((DATA / "scec_cfm").glob("*.ts")) + sorted((DATA / "implicit_benchmark").glob("*.ts"))


@pytest.mark.parametrize("path", REAL, ids=lambda p: p.stem[:28])
def test_real_files_read_with_their_own_counts(path):
    surface = read(path)
    n_vertices, n_triangles = _own_counts(path)
    assert (len(surface.vertices), len(surface.faces)) == (n_vertices, n_triangles)
    assert np.all(np.isfinite(surface.vertices))
    # Every vertex is used and every triangle has three distinct corners.
    assert len(np.unique(surface.faces)) == n_vertices
    assert np.all(np.diff(np.sort(surface.faces, axis=1), axis=1) > 0)


def test_real_file_counts_documented_in_the_readme():
    claudius = read(DATA / "implicit_benchmark" / "claudius_fault.ts")
    assert (len(claudius.vertices), len(claudius.faces)) == (93, 133)
    hecho = read_objects(DATA / "implicit_benchmark" / "hecho_faults.ts")
    assert [o.name for o in hecho] == ["F1Surf", "F2Surf", "F3Surf"]
    assert [(len(o.vertices), len(o.faces)) for o in hecho] == [(55, 80), (105, 168), (77, 120)]
    whittier = read(next((DATA / "scec_cfm").glob("*WHIT*.ts")))
    # UTM zone 11N metres, elevations down to about -18 km.
    assert 3.5e5 < whittier.vertices[:, 0].min() < 4.5e5 and 3.7e6 < whittier.vertices[:, 1].min() < 3.8e6
    assert -18500 < whittier.vertices[:, 2].min() < -5000


# --------------------------------------------------------------------------- malformed files


def _valid(tmp_path) -> Path:
    vertices, faces = square_with_hole(n=4)
    path = tmp_path / "ok.ts"
    path.write_text(tsurf_text("ok", vertices, [(np.arange(len(vertices)), faces + 1, [])]))
    return path


def _line_of(path: Path, needle: str) -> int:
    return 1 + next(k for k, line in enumerate(path.read_text().split("\n")) if line.startswith(needle))


def test_truncated_file_names_the_object_line(tmp_path):
    path = _valid(tmp_path)
    text = path.read_text()
    path.write_text(text[: text.index("TRGL 5") + 4])  # cut in the middle of a triangle line, no END
    with pytest.raises(InputError, match=r"ok\.ts: line 1: the GOCAD TSurf object .* no END .*truncated"):
        read(path)


def test_truncated_triangle_line_names_the_line(tmp_path):
    path = _valid(tmp_path)
    text = path.read_text().replace("TRGL 5 6 10", "TRGL 5 6")
    path.write_text(text)
    with pytest.raises(InputError, match=rf"line {_line_of(path, 'TRGL 5 6')}: 'TRGL 5 6' is not a triangle"):
        read(path)


def test_face_index_out_of_range_names_the_line(tmp_path):
    path = _valid(tmp_path)
    text = path.read_text().replace("TRGL 5 6 10", "TRGL 5 6 99")
    path.write_text(text)
    line = _line_of(path, "TRGL 5 6 99")
    with pytest.raises(InputError, match=rf"ok\.ts: line {line}: 'TRGL 5 6 99' uses vertex id 99, .*ids 1\.\.16"):
        read(path)


@pytest.mark.parametrize(("old", "new", "match"), [
    ("VRTX 3 ", "VRTX 3 abc ", r"line \d+: 'VRTX 3 abc .*' is not a vertex"),
    ("VRTX 3 ", "VRTX 2 ", r"defines vertex id 2 a second time"),
    ("TFACE\n", "TFACE\nATOM 50 77\n", r"'ATOM 50 77' refers to vertex id 77, which this object does not define"),
    ("ZPOSITIVE Elevation", "ZPOSITIVE Up", r"ZPOSITIVE 'Up' is neither"),
    ("GOCAD TSurf 1", "solid ascii", r"not a GOCAD ASCII file"),
])
def test_malformed_lines(tmp_path, old, new, match):
    path = _valid(tmp_path)
    path.write_text(path.read_text().replace(old, new, 1))
    with pytest.raises(InputError, match=match):
        read(path)


def test_pline_is_not_a_surface_and_tsurf_is_not_a_well(tmp_path):
    path = _valid(tmp_path)
    with pytest.raises(InputError, match="cannot read a well trajectory"):
        read_polyline(path)
    well = tmp_path / "w.pl"
    well.write_text(pline_text(np.eye(3), [(np.arange(3), [])]))
    with pytest.raises(FoldmeshError, match="cannot read surface files with extension '.pl'"):
        read(well)
    with pytest.raises(InputError, match="holds no GOCAD PLine object .*TSurf"):
        read_lines(path)


def test_points_only_tsurf_is_an_error_not_a_cloud(tmp_path):
    path = tmp_path / "p.ts"
    path.write_text("GOCAD TSurf 1\nTFACE\nVRTX 1 0 0 0\nVRTX 2 1 0 0\nVRTX 3 0 1 0\nTRGLX 1 2 3\nEND\n")
    with pytest.raises(InputError, match="no TRGL triangles"):
        read(path)
    assert read_objects(path)[0].vertices.shape == (3, 3)
