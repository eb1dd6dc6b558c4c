"""Faults that die out inside the model, faults with offset, and wells as 1D constraints."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import UTM, tet_face_keys
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from foldmesh.cli import main
from foldmesh.datasets import dying_fault_model, fault_offset_model, fracture_well_model
from foldmesh.pipeline import mesh
from foldmesh.plc import edge_incidence
from foldmesh.geometry.quality import tet_volumes

pytestmark = pytest.mark.slow  # end-to-end: every test here runs the pipeline


def _marker(result, name):
    return next(m for m, n in result.surface_names.items() if n == name)


def _area(points, faces):
    a, b, c = (points[faces[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()


@pytest.fixture(scope="module")
def dying():
    model, truth = dying_fault_model(refine_length=120.0)
    return model, truth, mesh(model)


def test_dying_fault_triangles_lie_on_the_fault_with_tets_on_both_sides(dying):
    model, truth, result = dying
    faces = result.faces[result.facet_markers == _marker(result, "F1")]
    assert len(faces) > 0
    p = result.points[np.unique(faces)]
    fault = truth.fault
    distance = np.abs(p[:, 0] - fault(p[:, 1], p[:, 2])) / np.sqrt(1 + fault.b**2)
    assert distance.max() <= 1e-6 * model.domain.diagonal
    sel = result.facet_markers == _marker(result, "F1")
    assert np.all(result.face_tets[sel] >= 0)
    # One compartment on both sides: the fault does not split the units.
    comps = result.summary["counts"]["compartments"]
    assert comps == 3
    assert _area(result.points, faces) == pytest.approx(truth.surface_areas["F1"], rel=1e-2)


def test_dying_fault_tip_is_free_and_inside(dying):
    model, truth, result = dying
    faces = result.faces[result.facet_markers == _marker(result, "F1")]
    edges, counts, _ = edge_incidence(faces)
    free = edges[counts == 1]
    mid = result.points[free].mean(axis=1)
    box = model.domain
    on_wall = np.any(np.isclose(mid, box.lower, atol=1e-6) | np.isclose(mid, box.upper, atol=1e-6), axis=1)
    tip = mid[~on_wall]
    assert len(tip) > 0
    # The tip is the data's edge y = 900, from the bottom to the top of the box.
    assert tip[:, 1] == pytest.approx(np.full(len(tip), 900.0), abs=1e-6)
    assert tip[:, 2].min() < -900 and tip[:, 2].max() > -100


def _pieces_apart_from(result, name, cut):
    """Connected pieces of a surface when its triangles may not be joined across edges of ``cut``."""
    faces = result.faces[result.facet_markers == _marker(result, name)]
    cut_faces = result.faces[result.facet_markers == _marker(result, cut)]
    edges, counts, tri_edges = edge_incidence(faces)
    cut_edges, _, _ = edge_incidence(cut_faces)
    n = len(result.points)
    blocked = np.isin(edges[:, 0] * n + edges[:, 1], cut_edges[:, 0] * n + cut_edges[:, 1])
    owner = np.repeat(np.arange(len(faces)), 3)
    edge_of = tri_edges.ravel()
    order = np.argsort(edge_of, kind="stable")
    joinable = (counts == 2) & ~blocked
    first = np.searchsorted(edge_of[order], np.flatnonzero(joinable))
    a, b = owner[order][first], owner[order][first + 1]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(faces), len(faces)))
    return connected_components(graph, directed=False)[0]


def test_horizons_stay_continuous_beyond_the_tip(dying):
    _, _, result = dying
    for name in ("H1", "H2"):
        # Not joined across the fault, a horizon is still one piece: around the tip.
        assert _pieces_apart_from(result, name, "F1") == 1, name


def test_a_through_going_fault_cuts_the_horizons(demo):
    _, _, result = demo
    assert _pieces_apart_from(result, "H1", "F1") == 2


def test_dying_fault_unit_volumes(dying):
    _, truth, result = dying
    vols = tet_volumes(result.points, result.tets)
    assert vols.min() > 0
    for m in result.summary["materials"]:
        assert m["volume"] == pytest.approx(truth.unit_volumes[m["name"]], rel=5e-3)


def test_fault_offset_volumes_per_side():
    model, truth, side_volumes = fault_offset_model(refine_length=120.0)
    result = mesh(model)
    assert result.summary["counts"]["compartments"] == 6
    for entry in result.summary["surfaces"][:4]:
        assert entry["bounded_by"] == ["F"], entry["name"]
    vols = tet_volumes(result.points, result.tets)
    c = result.points[result.tets].mean(axis=1)
    west = c[:, 0] < truth.fault(c[:, 1], c[:, 2])
    for m in result.summary["materials"]:
        mine = result.material_ids == m["material_id"]
        for side, mask in (("fw", west), ("hw", ~west)):
            assert vols[mine & mask].sum() == pytest.approx(side_volumes[(m["name"], side)], rel=1e-2)


@pytest.fixture(scope="module")
def fractures():
    model, truth = fracture_well_model()
    return model, truth, mesh(model)


def test_every_well_vertex_is_a_node_and_every_segment_an_edge(fractures):
    model, _, result = fractures
    (report,) = result.summary["wells"]
    assert report["coverage"] == 1.0
    ids = result.well_nodes["GT1"]
    nodes = result.points[ids]
    trajectory = model.wells[0].data.points
    # Every trajectory vertex is a well node.
    for p in trajectory:
        assert np.min(np.linalg.norm(nodes - p, axis=1)) < 1e-3
    edges = {tuple(e) for e in np.sort(tet_face_keys(result.tets)[:, [0, 1]], axis=1).tolist()}
    edges |= {tuple(e) for e in np.sort(tet_face_keys(result.tets)[:, [1, 2]], axis=1).tolist()}
    segments = np.sort(result.well_segments["GT1"], axis=1)
    assert all(tuple(s) in edges for s in segments.tolist())
    # The well follows its trajectory: its length is the trajectory's.
    length = np.linalg.norm(np.diff(trajectory, axis=0), axis=1).sum()
    assert report["length"] == pytest.approx(length, rel=1e-9)


def test_well_crossings_are_nodes_of_the_crossed_surfaces(fractures):
    model, truth, result = fractures
    ids = set(result.well_nodes["GT1"].tolist())
    trajectory = model.wells[0].data.points
    for k, x in enumerate((900.0, 1100.0, 1300.0, 1500.0)):
        faces = result.faces[result.facet_markers == _marker(result, f"Frac{k + 1}")]
        vertices = np.unique(faces)
        crossing = [x, 760.0, np.interp(x, trajectory[:, 0], trajectory[:, 2])]
        hit = vertices[np.linalg.norm(result.points[vertices] - crossing, axis=1) < 1e-3]
        assert len(hit) == 1 and int(hit[0]) in ids
        assert _area(result.points, faces) == pytest.approx(40000.0, rel=1e-9)
    assert result.summary["wells"][0]["surface_crossings"]["Top_reservoir"] == 1
    faces = result.faces[result.facet_markers == _marker(result, "Top_reservoir")]
    assert len(set(np.unique(faces).tolist()) & ids) == 1


def test_fractures_keep_their_local_refine_length(fractures):
    _, _, result = fractures
    faces = result.faces[result.facet_markers == _marker(result, "Frac1")]
    edges, _, _ = edge_incidence(faces)
    lengths = np.linalg.norm(np.diff(result.points[edges], axis=1)[:, 0], axis=1)
    assert np.median(lengths) < 30.0  # fracture_length 25 m in a box meshed at 150 m
    assert result.summary["counts"]["tets"] < 60000


@pytest.mark.parametrize("make", [dying_fault_model, fracture_well_model])
def test_utm_shift_gives_the_same_counts(make):
    model, _ = make()
    a = mesh(model)
    b = mesh(model.shifted(UTM))
    assert a.summary["counts"] == b.summary["counts"]


def test_demos_run_from_the_command_line(tmp_path, capsys):
    assert main(["demo", "--list"]) == 0
    listed = capsys.readouterr().out
    for name in ("anticline_fault", "dying_fault", "fault_offset", "fracture_well"):
        assert name in listed
    assert main(["demo", "fault_offset", "-o", str(tmp_path), "-q", "--refine-length", "200"]) == 0
    assert (tmp_path / "mesh.vtu").is_file()
    # Both bounds of the final mesh (min dihedral 10, radius-edge 2: not TetGen's target 1.2) are met: no warning.
    err = capsys.readouterr().err
    assert "min dihedral angle bound" not in err and "radius-edge ratio bound" not in err
    assert main(["demo", "nope", "-o", str(tmp_path / "x"), "-q"]) == 2


@pytest.mark.parametrize("which", ["dying", "fractures"])
def test_optimised_meshes_have_no_slivers(which, request):
    """The dying fault (an internal surface inside one compartment) and the wells survive the optimisation: min
    dihedral >= 10 degrees everywhere; radius-edge <= 2 except for tetrahedra whose four corners are all PLC
    vertices (no move can reach them: at a well crossing a fracture, two tets reach 2.06 and 2.11)."""
    from foldmesh.geometry.quality import dihedral_angles, radius_edge_ratio

    result = request.getfixturevalue(which)[2]
    assert result.summary["optimization"]["applied"] == "mmg"
    assert dihedral_angles(result.points, result.tets).min() >= 10.0
    ratio = radius_edge_ratio(result.points, result.tets)
    stuck = np.all(result.tets < len(result.plc.vertices), axis=1)
    assert ratio[~stuck].max() <= 2.0
    assert (ratio > 2.0).sum() <= 2


def test_fault_offset_at_refine_50_meets_both_bounds_with_every_marked_triangle_kept(monkeypatch):
    """Where the fault meets a horizon at 60 degrees, the surface mesher leaves triangles of base 50 m and height
    14.7 m on both: the tets between them have two marked faces and were stuck at radius-edge 2.04-2.10 until the
    star insertion; now every tet meets min dihedral >= 10 degrees and radius-edge <= 2, and each marked triangle
    is the one TetGen meshed (same corners, same coordinates, same marker)."""
    from foldmesh import volume
    from foldmesh.geometry.quality import dihedral_angles, radius_edge_ratio

    meshed = {}
    real = volume.optimize_volume

    def capture(tetra, plc, options, **kw):
        meshed["tetra"], meshed["optimized"] = tetra, real(tetra, plc, options, **kw)
        return meshed["optimized"]

    monkeypatch.setattr(volume, "optimize_volume", capture)
    model, _, _ = fault_offset_model(refine_length=50.0)
    result = mesh(model)
    tetra, optimized = meshed["tetra"], meshed["optimized"].mesh
    assert result.summary["optimization"]["applied"] == "mmg"
    assert dihedral_angles(result.points, result.tets).min() >= 10.0
    assert radius_edge_ratio(result.points, result.tets).max() <= 2.0
    np.testing.assert_array_equal(optimized.points[optimized.faces], tetra.points[tetra.faces])
    np.testing.assert_array_equal(optimized.face_markers, tetra.face_markers)
    assert len(result.faces) == len(tetra.faces)
    keys = {tuple(k) for k in tet_face_keys(result.tets).tolist()}
    assert all(tuple(sorted(f)) in keys for f in result.faces.tolist())


def test_wells_vtu_holds_the_well_as_mesh_lines(fractures, tmp_path):
    import meshio

    _, _, result = fractures
    result.write(tmp_path)
    wells = meshio.read(tmp_path / "wells.vtu")
    lines = wells.cells_dict["line"]
    assert wells.cell_data["WellIDs"][0].dtype == np.int32
    assert np.array_equal(np.sort(lines, axis=1), np.sort(result.well_segments["GT1"], axis=1))
    assert wells.field_data["Well:GT1"].tolist() == [0]
    # Its points are the mesh nodes.
    assert np.array_equal(wells.points, result.points)
