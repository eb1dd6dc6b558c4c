"""Simulator exports read back by independent readers: Exodus II, Gmsh 4.1, OpenGeoSys boundary meshes, STL/OBJ."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import meshio
import netCDF4
import numpy as np
import pytest
import pyvista as pv

from foldmesh.datasets import fracture_well_model
from foldmesh.errors import InputError
from foldmesh.io import output
from foldmesh.io.sides import EXODUS_TET_SIDES, OGS_TET_FACES
from foldmesh.model import EXPORT_FORMATS
from foldmesh.pipeline import mesh

ALL = ["vtu", "exodus", "gmsh", "ogs", "stl", "obj"]


def _tool(name: str) -> str:
    path = Path(sys.executable).parent / name
    found = str(path) if path.exists() else shutil.which(name)
    if not found:
        pytest.fail(f"OpenGeoSys tool {name!r} not found: install the test extra (pip install -e '.[test]', "
                    "which brings the `ogs` wheel)")
    return found


def _areas(points, tris):
    a, b, c = (points[tris[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def _keys(tris):
    return {tuple(t) for t in np.sort(tris, axis=1).tolist()}


@pytest.fixture(scope="module")
def exported(demo, tmp_path_factory):
    _, _, result = demo
    out = tmp_path_factory.mktemp("exports")
    written = result.write(out, formats=ALL)
    return out, result, written


@pytest.fixture(scope="module")
def fractures(tmp_path_factory):
    """Finite vertical fractures, a horizon and a real well (node set)."""
    model, _ = fracture_well_model()
    result = mesh(model)
    out = tmp_path_factory.mktemp("fracture_exports")
    result.write(out, formats=["exodus", "ogs", "gmsh"])
    return out, result


def test_every_format_has_an_exporter():
    assert tuple(output.EXPORTERS) == EXPORT_FORMATS


def test_summary_lists_the_files_their_sizes_and_times(exported):
    out, result, written = exported
    summary = json.loads((out / "summary.json").read_text())
    files = summary["files"]
    assert [Path(p) for p in written] == [out / f for f in files]
    assert {"mesh.vtu", "surfaces.vtu", "mesh.exo", "mesh.msh", "summary.json"} <= set(files)
    names = set(result.surface_names.values())
    assert {f"ogs/{n}.vtu" for n in names} | {f"surfaces/{n}.stl" for n in names} <= set(files)
    assert summary["export"]["formats"] == ALL
    assert set(summary["export"]["timings_s"]) == set(ALL)
    for name, size in summary["export"]["bytes"].items():
        assert (out / name).stat().st_size == size > 0
    assert not list(out.glob(".foldmesh-*"))


# --- Exodus II ----------------------------------------------------------------------------------


def _chars(var) -> list[str]:
    return [str(s) for s in netCDF4.chartostring(var[:])]


def test_exodus_structure_follows_the_spec(exported):
    out, result, _ = exported
    with netCDF4.Dataset(out / "mesh.exo") as nc:
        assert nc.file_format == "NETCDF3_64BIT_OFFSET"
        for attr in ("api_version", "version", "floating_point_word_size", "file_size", "title"):
            assert attr in nc.ncattrs()
        assert int(nc.floating_point_word_size) == 8
        dims = {k: len(v) for k, v in nc.dimensions.items()}
        assert dims["num_dim"] == 3 and dims["num_nodes"] == len(result.points)
        assert dims["num_elem"] == len(result.tets)
        materials = np.unique(result.material_ids)
        assert dims["num_el_blk"] == len(materials)
        assert dims["num_side_sets"] == len(np.unique(result.facet_markers))
        assert {"len_string", "len_line", "len_name", "four", "time_step"} <= set(dims)
        assert nc.dimensions["time_step"].isunlimited()
        for var in ("coordx", "coordy", "coordz", "coor_names", "eb_names", "eb_prop1", "eb_status",
                    "ss_names", "ss_prop1", "ss_status", "time_whole", "elem_num_map"):
            assert var in nc.variables, var
        xyz = np.column_stack([nc["coordx"][:], nc["coordy"][:], nc["coordz"][:]])
        assert np.array_equal(xyz, result.points)
        assert nc["eb_prop1"].getncattr("name") == "ID"
        assert nc["eb_prop1"][:].tolist() == materials.tolist()
        names = {m["material_id"]: m["name"] for m in result.materials}
        assert _chars(nc["eb_names"]) == [names[m] for m in materials.tolist()]
        # Every tet is in exactly one block, the block of its material; elem_num_map points back to mesh.vtu.
        element_map = nc["elem_num_map"][:] - 1
        assert np.array_equal(np.sort(element_map), np.arange(len(result.tets)))
        start = 0
        for b, m in enumerate(materials.tolist(), start=1):
            connect = nc[f"connect{b}"]
            assert connect.elem_type.upper().startswith("TETRA") and connect.shape[1] == 4
            rows = connect[:] - 1
            ids = element_map[start:start + len(rows)]
            assert np.array_equal(rows, result.tets[ids])
            assert np.all(result.material_ids[ids] == m)
            start += len(rows)
        assert start == len(result.tets)


def test_exodus_side_sets_cover_exactly_the_faces_of_each_surface(exported):
    out, result, _ = exported
    surfaces = meshio.read(out / "surfaces.vtu")
    tris = surfaces.cells_dict["triangle"]
    markers = surfaces.cell_data["FacetMarkers"][0]
    with netCDF4.Dataset(out / "mesh.exo") as nc:
        blocks = [nc[f"connect{b}"][:] - 1 for b in range(1, len(nc.dimensions["num_el_blk"]) + 1)]
        connect = np.vstack(blocks)  # Exodus element order: block by block
        ids = nc["ss_prop1"][:].tolist()
        names = _chars(nc["ss_names"])
        assert ids == sorted(result.surface_names)
        assert names == [result.surface_names[i] for i in ids]
        for s, marker in enumerate(ids, start=1):
            elems = nc[f"elem_ss{s}"][:] - 1
            sides = nc[f"side_ss{s}"][:]
            assert sides.min() >= 1 and sides.max() <= 4
            faces = np.take_along_axis(connect[elems], EXODUS_TET_SIDES[sides - 1], axis=1)
            mine = tris[markers == marker]
            assert len(faces) == len(mine), result.surface_names[marker]
            assert _keys(faces) == _keys(mine), result.surface_names[marker]
            assert _areas(result.points, faces).sum() == pytest.approx(_areas(surfaces.points, mine).sum(), rel=1e-12)


def test_exodus_reads_back_with_meshio_and_vtk(exported):
    import vtk

    out, result, _ = exported
    m = meshio.read(out / "mesh.exo")
    materials, counts = np.unique(result.material_ids, return_counts=True)
    assert [c.type for c in m.cells] == ["tetra"] * len(materials)
    assert [len(c.data) for c in m.cells] == counts.tolist()
    assert np.array_equal(m.points, result.points)
    reader = vtk.vtkExodusIIReader()  # the SEACAS Exodus library, as ParaView and MOOSE use it
    reader.SetFileName(str(out / "mesh.exo"))
    reader.UpdateInformation()
    names = {mm["material_id"]: mm["name"] for mm in result.materials}
    blocks = [(reader.GetObjectId(reader.ELEM_BLOCK, i), reader.GetObjectName(reader.ELEM_BLOCK, i),
               reader.GetNumberOfEntriesInObject(reader.ELEM_BLOCK, i))
              for i in range(reader.GetNumberOfObjects(reader.ELEM_BLOCK))]
    assert blocks == [(int(mat), names[int(mat)], int(c)) for mat, c in zip(materials, counts)]
    per_marker = dict(zip(*np.unique(result.facet_markers, return_counts=True)))
    side_sets = [(reader.GetObjectId(reader.SIDE_SET, i), reader.GetObjectName(reader.SIDE_SET, i),
                  reader.GetNumberOfEntriesInObject(reader.SIDE_SET, i))
                 for i in range(reader.GetNumberOfObjects(reader.SIDE_SET))]
    assert side_sets == [(int(k), result.surface_names[int(k)], int(v)) for k, v in sorted(per_marker.items())]


def test_exodus_node_sets_from_well_nodes(demo, tmp_path):
    _, _, result = demo
    wells = {"GT1": np.array([5, 7, 11, 13]), "GT2-side track": np.arange(20, 40)}
    synthetic = dataclasses.replace(result, well_nodes=wells)
    synthetic.write(tmp_path, formats=["exodus"])
    with netCDF4.Dataset(tmp_path / "mesh.exo") as nc:
        assert len(nc.dimensions["num_node_sets"]) == 2
        assert _chars(nc["ns_names"]) == list(wells)
        assert nc["ns_prop1"][:].tolist() == [1, 2]
        for w, nodes in enumerate(wells.values(), start=1):
            assert (nc[f"node_ns{w}"][:] - 1).tolist() == nodes.tolist()
    m = meshio.read(tmp_path / "mesh.exo")
    assert {k: v.tolist() for k, v in m.point_sets.items()} == {k: v.tolist() for k, v in wells.items()}
    assert result.well_nodes == {}  # the input is untouched


@pytest.mark.slow
def test_real_well_is_a_node_set_and_fractures_are_side_sets(fractures):
    out, result = fractures
    with netCDF4.Dataset(out / "mesh.exo") as nc:
        names = _chars(nc["ns_names"])
        assert names == list(result.well_nodes)
        for w, name in enumerate(names, start=1):
            nodes = nc[f"node_ns{w}"][:] - 1
            assert nodes.tolist() == np.asarray(result.well_nodes[name]).tolist()
            # The node set lies on the trajectory's nodes of the tet mesh.
            assert np.all(np.isin(nodes, result.tets))
        assert set(_chars(nc["ss_names"])) == set(result.surface_names.values())


# --- Gmsh 4.1 -------------------------------------------------------------------------------------


def test_gmsh_reads_back_with_the_same_cell_counts_per_physical_group(exported):
    out, result, _ = exported
    text = (out / "mesh.msh").read_text()
    assert text.startswith("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n")
    for section in ("$PhysicalNames", "$Entities", "$Nodes", "$Elements"):
        assert section in text
    m = meshio.read(out / "mesh.msh")
    assert np.array_equal(m.points, result.points)
    assert "gmsh:dim_tags" in m.point_data
    counts = {}
    for block, physical in zip(m.cells, m.cell_data["gmsh:physical"]):
        assert len(np.unique(physical)) == 1  # one physical group per cell block
        dim = 3 if block.type == "tetra" else 2
        key = (dim, int(physical[0]))
        counts[key] = counts.get(key, 0) + len(block.data)
    groups = {name: (int(dim), int(tag)) for name, (tag, dim) in m.field_data.items()}
    expected = {}
    for mat in result.materials:
        n = int(np.count_nonzero(result.material_ids == mat["material_id"]))
        if n:
            expected[mat["name"]] = (3, mat["material_id"] + 1, n)
    for marker, name in result.surface_names.items():
        expected[name] = (2, marker, int(np.count_nonzero(result.facet_markers == marker)))
    assert {name: (d, t) for name, (d, t, _) in expected.items()} == groups
    assert {(d, t): n for d, t, n in expected.values()} == counts
    # The same tets and triangles (as node sets) as mesh.vtu and surfaces.vtu.
    tets = np.vstack([b.data for b in m.cells if b.type == "tetra"])
    assert _keys(tets) == _keys(result.tets) and len(tets) == len(result.tets)
    tris = np.vstack([b.data for b in m.cells if b.type == "triangle"])
    assert _keys(tris) == _keys(result.faces) and len(tris) == len(result.faces)


@pytest.mark.slow
def test_gmsh_module_reads_one_1d_physical_group_per_well(fractures):
    """The file read by Gmsh itself: one 1D physical group per well, holding exactly its segments."""
    try:
        import gmsh
    except (ImportError, OSError) as exc:  # the wheel links system GL/X libraries (./run.sh installs them)
        if os.environ.get("CI"):
            pytest.fail(f"the gmsh module cannot be imported ({exc}); ./run.sh test installs its system libraries")
        pytest.skip(f"the gmsh Python module cannot be imported: {exc}")
    out, result = fractures
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(out / "mesh.msh"))
        lines = {}
        for dim, tag in gmsh.model.getPhysicalGroups(1):
            name = gmsh.model.getPhysicalName(dim, tag)
            segments = []
            for entity in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                types, _, nodes = gmsh.model.mesh.getElements(dim, entity)
                assert list(types) == [1]  # 2-node lines
                segments.append(np.asarray(nodes[0], dtype=np.int64).reshape(-1, 2) - 1)
            lines[name] = (tag, np.vstack(segments))
        volumes = {gmsh.model.getPhysicalName(*g) for g in gmsh.model.getPhysicalGroups(3)}
        surfaces = {gmsh.model.getPhysicalName(*g) for g in gmsh.model.getPhysicalGroups(2)}
        _, coords, _ = gmsh.model.mesh.getNodes()
    finally:
        gmsh.finalize()
    assert list(lines) == list(result.well_segments) and len(lines) >= 1
    for k, (name, segments) in enumerate(result.well_segments.items(), start=1):
        tag, read = lines[name]
        assert tag == k and np.array_equal(read, segments), name
    assert volumes == {m["name"] for m in result.materials} and surfaces == set(result.surface_names.values())
    assert np.array_equal(coords.reshape(-1, 3), result.points)


# --- OpenGeoSys -------------------------------------------------------------------------------------


@pytest.mark.slow
def test_ogs_well_is_a_polyline_mesh_with_bulk_ids(fractures, tmp_path):
    out, result = fractures
    for k, (name, segments) in enumerate(result.well_segments.items()):
        grid = pv.read(str(out / "ogs" / "wells" / f"{name}.vtu"))
        nodes = grid.point_data["bulk_node_ids"]
        assert nodes.dtype == np.uint64 and grid.cell_data["bulk_element_ids"].dtype == np.uint64
        nodes = nodes.astype(np.int64)
        assert np.array_equal(grid.points, result.points[nodes])
        lines = nodes[grid.cells.reshape(-1, 3)[:, 1:]]
        assert np.array_equal(lines, segments)
        assert np.all(grid.cell_data["WellIDs"] == k)
        # Each segment is an edge of its bulk tetrahedron.
        tets = result.tets[grid.cell_data["bulk_element_ids"].astype(np.int64)]
        assert np.all((tets == lines[:, :1]).any(axis=1) & (tets == lines[:, 1:]).any(axis=1))
        # OGS's own identifySubdomains finds the same bulk nodes by coordinates.
        run = subprocess.run([_tool("identifySubdomains"), "-m", str(out / "mesh.vtu"), "-o", str(tmp_path / "id_"),
                              "-s", "1e-6", "--", str(out / "ogs" / "wells" / f"{name}.vtu")],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, run.stdout + run.stderr
        theirs = pv.read(str(tmp_path / f"id_{name}.vtu"))
        assert np.array_equal(theirs.point_data["bulk_node_ids"].astype(np.int64), nodes)


def _check_mesh(path) -> tuple[str, int]:
    """checkMesh's log of one file and the number of elements it flags for their node order."""
    run = subprocess.run([_tool("checkMesh"), "-v", str(path)], capture_output=True, text=True, timeout=120)
    log = run.stdout + run.stderr
    assert run.returncode == 0, log
    found = re.search(r"(\d+) elements found with wrong node order", log)
    return log, int(found.group(1)) if found else 0


@pytest.mark.slow
@pytest.mark.parametrize("which", ["demo", "fracture_well"])
def test_check_mesh_on_every_file_of_the_ogs_bundle(exported, fractures, which):
    """Every file: no unused nodes, zero volumes, non-planar or non-convex elements, no holes.

    The one thing checkMesh notes (at its info level, not as a warning or an
    error) is the node order of triangles whose normal
    does not point up: for a 2D element OGS's ``FaceRule::testElementNodeOrder``
    is "normal z > 0", which a vertical wall (z exactly 0) fails in both
    windings and the domain's bottom (wound outward from its tetrahedron,
    as ``ExtractSurface`` writes it and as surface-flux output needs) fails
    always; OGS's own ``ExtractSurface`` output is flagged the same way.
    """
    out = exported[0] if which == "demo" else fractures[0]
    files = [out / "mesh.vtu", *sorted((out / "ogs").rglob("*.vtu"))]
    assert len(files) >= 11 and (which == "demo" or any("wells" in p.parts for p in files))
    for path in files:
        # At OGS's warning level checkMesh prints nothing for the bundle's files; for mesh.vtu only that it
        # skips the name arrays (field data `Material:<name>` ..., which OGS has no use for).
        quiet = subprocess.run([_tool("checkMesh"), "-v", "-l", "warn", str(path)], capture_output=True, text=True,
                               timeout=120)
        lines = (quiet.stdout + quiet.stderr).strip().splitlines()
        skipped = [line for line in lines if re.fullmatch(r"warning: Skipping property vector "
                                                          r"'(Material|Surface|Well):[^']+' - not defined on cells or "
                                                          r"nodes\.", line)]
        assert quiet.returncode == 0 and lines == (skipped if path.name == "mesh.vtu" else []), (path, lines)
        log, flagged = _check_mesh(path)
        for fact in ("Found 0 potentially collapsible nodes", "No elements found with zero volume",
                     "No elements found with non coplanar nodes", "No elements found with non-convex geometry",
                     "No holes found within the mesh"):
            assert fact in log, (path, log)
        grid = pv.read(str(path))
        if grid.cells_dict.keys() == {pv.CellType.TRIANGLE}:
            assert flagged == int(np.count_nonzero(_normals(grid)[:, 2] <= 0)), path
        else:  # tetrahedra, well lines
            assert flagged == 0 and "No errors found" in log, (path, log)
    # The horizons, the fault and the top are clean.
    for name in ("H1", "F1", "domain_zmax") if which == "demo" else ("Top_reservoir", "domain_zmax"):
        assert "No errors found" in _check_mesh(out / "ogs" / f"{name}.vtu")[0], name



def _boundary(out, name):
    return pv.read(str(out / "ogs" / f"{name}.vtu"))


def _normals(grid):
    """Normals of a boundary mesh's triangles as wound, shape (k, 3)."""
    tris = grid.cells.reshape(-1, 4)[:, 1:]
    a, b, c = (grid.points[tris[:, k]] for k in range(3))
    return np.cross(b - a, c - a)


def _check_boundary_meshes(out, result):
    for marker, name in result.surface_names.items():
        grid = _boundary(out, name)
        assert grid.point_data["bulk_node_ids"].dtype == np.uint64
        assert grid.cell_data["bulk_element_ids"].dtype == np.uint64
        assert grid.cell_data["bulk_face_ids"].dtype == np.uint64
        assert grid.cell_data["MaterialIDs"].dtype == np.int32
        nodes = grid.point_data["bulk_node_ids"].astype(np.int64)
        assert np.array_equal(grid.points, result.points[nodes])
        tris = nodes[grid.cells.reshape(-1, 4)[:, 1:]]
        mine = result.faces[result.facet_markers == marker]
        assert len(tris) == len(mine) and _keys(tris) == _keys(mine), name
        bulk = grid.cell_data["bulk_element_ids"].astype(np.int64)
        face = grid.cell_data["bulk_face_ids"].astype(np.int64)
        # Each triangle is, node for node, MeshLib's face `face` of its bulk tetrahedron.
        expected = np.take_along_axis(result.tets[bulk], OGS_TET_FACES[face], axis=1)
        assert np.array_equal(tris, expected), name
        assert np.array_equal(grid.cell_data["MaterialIDs"], result.material_ids[bulk])


def test_ogs_boundary_meshes_point_into_the_bulk_mesh(exported, fractures):
    _check_boundary_meshes(*exported[:2])
    _check_boundary_meshes(*fractures)


def test_ogs_internal_surfaces_take_the_tet_below(exported, fractures):
    out, result, _ = exported
    names = {m["name"]: m["material_id"] for m in result.materials}
    lower = {"H1": names["Basement"], "H2": names["Unit1"], "H3": names["Unit2"]}
    for horizon, material in lower.items():
        grid = _boundary(out, horizon)
        assert np.all(grid.cell_data["MaterialIDs"] == material), horizon
        assert np.all(_normals(grid)[:, 2] > 0), horizon
    # A fault's triangles all face one way (into the hanging wall: its normal has a positive z).
    assert np.all(_normals(_boundary(out, "F1"))[:, 2] > 0)
    # Vertical fractures point to +x: the bulk tets lie west of them.
    out, result = fractures
    for name in ("Frac1", "Frac2", "Frac3", "Frac4"):
        grid = _boundary(out, name)
        tets = result.tets[grid.cell_data["bulk_element_ids"].astype(np.int64)]
        centres = result.points[tets].mean(axis=1)
        assert np.all(centres[:, 0] < grid.points[:, 0].mean()), name


def test_ogs_check_mesh_accepts_the_bulk_and_boundary_meshes(exported):
    out, _, _ = exported
    for path in (out / "mesh.vtu", out / "ogs" / "F1.vtu"):
        run = subprocess.run([_tool("checkMesh"), "-v", str(path)], capture_output=True, text=True, timeout=120)
        log = run.stdout + run.stderr
        assert run.returncode == 0, log
        for fact in ("No errors found", "No elements found with zero volume",
                     "No elements found with wrong node order", "No elements found with non-convex geometry"):
            assert fact in log, log


@pytest.mark.parametrize("wall, normal", [("domain_zmax", (0, 0, -1)), ("domain_zmin", (0, 0, 1)),
                                          ("domain_xmin", (1, 0, 0))])
def test_ogs_bulk_ids_match_extract_surface(exported, tmp_path, wall, normal):
    """OGS's own ExtractSurface (its normals point inward) gives the same bulk elements, faces and node order."""
    out = exported[0]
    truth = tmp_path / f"{wall}.vtu"
    args = [_tool("ExtractSurface"), "-i", str(out / "mesh.vtu"), "-o", str(truth), "-a", "1",
            "-x", str(normal[0]), "-y", str(normal[1]), "-z", str(normal[2])]
    run = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    theirs, ours = pv.read(str(truth)), _boundary(out, wall)

    def facts(grid):
        nodes = grid.point_data["bulk_node_ids"].astype(np.int64)
        tris = nodes[grid.cells.reshape(-1, 4)[:, 1:]]
        return sorted(zip(grid.cell_data["bulk_element_ids"].tolist(), grid.cell_data["bulk_face_ids"].tolist(),
                          map(tuple, tris.tolist())))

    assert facts(ours) == facts(theirs)


# --- per-surface files and atomic writing ---------------------------------------------------------


def test_stl_and_obj_hold_each_surface(exported):
    out, result, _ = exported
    for marker, name in result.surface_names.items():
        area = _areas(result.points, result.faces[result.facet_markers == marker]).sum()
        count = int(np.count_nonzero(result.facet_markers == marker))
        for ext, rel in ((".obj", 1e-12), (".stl", 1e-5)):
            surface = pv.read(str(out / "surfaces" / f"{name}{ext}"))
            assert surface.n_cells == count, (name, ext)
            assert surface.area == pytest.approx(area, rel=rel), (name, ext)


def test_unknown_format_lists_the_choices(demo, tmp_path):
    _, _, result = demo
    with pytest.raises(InputError, match=r"\['vtu', 'exodus', 'gmsh', 'ogs', 'stl', 'obj'\]"):
        result.write(tmp_path, formats=["vtu", "abaqus"])
    assert not any(tmp_path.iterdir())


def test_a_failing_exporter_leaves_the_previous_output(demo, tmp_path, monkeypatch):
    _, _, result = demo
    result.write(tmp_path, formats=["ogs"])
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    (tmp_path / "ogs" / "stale.vtu").write_text("from an older run")

    def broken(job, staging):
        (staging / "mesh.msh").write_text("half")
        raise RuntimeError("disk full")

    monkeypatch.setitem(output.EXPORTERS, "gmsh", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        result.write(tmp_path, formats=["ogs", "gmsh"])
    assert not (tmp_path / "mesh.msh").exists()
    assert not list(tmp_path.glob(".foldmesh-*"))
    assert all(p.read_bytes() == data for p, data in before.items())
    monkeypatch.undo()
    # A successful run replaces the ogs/ folder whole: no file of an older run stays.
    result.write(tmp_path, formats=["ogs", "exodus"])
    assert not (tmp_path / "ogs" / "stale.vtu").exists()
    assert len(list((tmp_path / "ogs").iterdir())) == len(result.surface_names)
    # Outputs of formats not asked for this time would describe an older mesh: they go.
    result.write(tmp_path, formats=["vtu"])
    assert not (tmp_path / "ogs").exists() and not (tmp_path / "mesh.exo").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mesh.vtu", "summary.json", "surfaces.vtu"]
