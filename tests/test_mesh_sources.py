"""Pre-triangulated surfaces through the whole pipeline: boundary = "mesh", exact boundaries, on-surface vertices."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import triangle
from scipy.spatial import cKDTree

from foldmesh.boundary import mesh_loops
from foldmesh.datasets.folds import Fold, upright_fold
from foldmesh.datatypes import PointCloud, TriSurface
from foldmesh.errors import ModelError, SurfaceError, UnfoldError
from foldmesh.io import read
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec, UnitSpec, load_model
from foldmesh.pipeline import mesh
from helpers import UTM, distance_to_polylines, distance_to_triangles, l_patch

pytestmark = pytest.mark.slow  # end-to-end: every test here runs the pipeline

DATA = Path(__file__).resolve().parent.parent / "data"


def marked(result, marker: int, *, plc: bool):
    """Vertices and triangles of one surface: in the PLC, or among the tet mesh's marked faces."""
    if plc:
        return result.plc.vertices, result.plc.triangles[result.plc.markers == marker]
    return result.points, result.faces[result.facet_markers == marker]


def check_boundary_and_surface(result, marker, vertices, faces, diagonal, *, boundary_tol, surface_tol=1e-6):
    """The surface's triangles end exactly at the input boundary and lie on the input triangles."""
    points, triangles = marked(result, marker, plc=boundary_tol <= 1e-9)
    loops_in = mesh_loops(vertices, faces)
    loops_out = mesh_loops(points, triangles)
    assert len(loops_out) == len(loops_in)
    boundary_in = vertices[np.concatenate(loops_in)]
    boundary_out = points[np.concatenate(loops_out)]
    # Hausdorff distance of the two boundaries: every input boundary vertex is an output
    # boundary vertex, and every output boundary vertex lies on an input boundary edge.
    assert cKDTree(boundary_out).query(boundary_in)[0].max() <= boundary_tol * diagonal
    assert distance_to_polylines(boundary_out, [vertices[loop] for loop in loops_in]).max() <= boundary_tol * diagonal
    used = np.unique(triangles)
    assert distance_to_triangles(points[used], vertices, faces).max() <= surface_tol * diagonal
    return loops_in, loops_out


# --------------------------------------------------------------------------- a fault patch with a hole


@pytest.fixture(scope="module")
def l_fault():
    """The curved L-shaped patch with a cut-out as a fault that ends inside the box, at UTM coordinates."""
    vertices, faces = l_patch(80.0, offset=np.add(UTM, (0, 0, -500.0)))
    lower = np.add(UTM, (-200, -200, -1000))
    model = Model("l_fault", [SurfaceSpec("F", role="fault", data=TriSurface(vertices, faces))],
                  domain=Box(tuple(lower), tuple(lower + (1400, 1400, 1000))), mesh=MeshOptions(refine_length=120.0))
    return model, vertices, faces, mesh(model)


def test_l_fault_plc_keeps_the_input_boundary(l_fault):
    model, vertices, faces, result = l_fault
    loops_in, loops_out = check_boundary_and_surface(result, 1, vertices, faces, model.domain.diagonal,
                                                     boundary_tol=1e-9)
    assert [len(loop) for loop in loops_out] == [len(loop) for loop in loops_in]  # no vertex added or lost


def test_l_fault_tet_mesh_faces_keep_the_input_boundary(l_fault):
    """TetGen sees snapped coordinates, but its input vertices come back exact: 1e-9 of the diagonal."""
    model, vertices, faces, result = l_fault
    check_boundary_and_surface(result, 1, vertices, faces, model.domain.diagonal, boundary_tol=1e-9)


def test_l_fault_summary_and_volume(l_fault):
    model, vertices, faces, result = l_fault
    entry = result.summary["surfaces"][0]
    assert (entry["boundary"], entry["interpolation"], entry["finite"]) == ("mesh", "mesh", True)
    assert entry["points"] == len(vertices)
    area_in = 0.5 * np.linalg.norm(np.cross(*(vertices[faces[:, [1, 2]]] - vertices[faces[:, [0]]]).transpose(1, 0, 2)),
                                   axis=1).sum()
    assert entry["area"] == pytest.approx(area_in, rel=2e-3)  # chords of a curved surface
    assert result.summary["total_volume"] == pytest.approx(model.domain.volume, rel=1e-9)


def test_l_fault_meshes_identically_away_from_utm(l_fault):
    model, _, _, result = l_fault
    local = mesh(model.shifted(-np.asarray(UTM)))
    assert local.summary["counts"] == result.summary["counts"]
    np.testing.assert_array_equal(local.tets, result.tets)
    np.testing.assert_allclose(local.points + UTM, result.points, rtol=0, atol=1e-9 * model.domain.diagonal)


def test_patch_cut_by_a_wall_keeps_its_boundary_inside_the_box():
    """The L sticks out through the x = 700 wall: clipped there, its own boundary kept everywhere else."""
    vertices, faces = l_patch(80.0, offset=(0, 0, -500.0))
    model = Model("cut", [SurfaceSpec("F", role="fault", data=TriSurface(vertices, faces))],
                  domain=Box((-200, -200, -1000), (700, 1200, 0)), mesh=MeshOptions(refine_length=120.0))
    result = mesh(model)
    points, triangles = marked(result, 1, plc=True)
    used = points[np.unique(triangles)]
    diagonal = model.domain.diagonal
    assert used[:, 0].max() <= 700 + 1e-9 * diagonal
    assert distance_to_triangles(used, vertices, faces).max() <= 1e-6 * diagonal
    boundary_out = points[np.concatenate(mesh_loops(points, triangles))]
    inside = vertices[np.concatenate(mesh_loops(vertices, faces))]
    inside = inside[inside[:, 0] < 700 - 1e-6 * diagonal]
    assert cKDTree(boundary_out).query(inside)[0].max() <= 1e-9 * diagonal
    assert np.isclose(boundary_out[:, 0], 700, rtol=0, atol=1e-9 * diagonal).sum() >= 2  # the cut along the wall


# --------------------------------------------------------------------------- a surface across the box


def test_triangulated_plane_across_the_box_splits_it_exactly():
    """A randomly triangulated tilted plane larger than the box, at UTM: the two volumes are exact."""
    rng = np.random.default_rng(5)
    xy = np.vstack([[[-300, -300], [1300, -300], [1300, 1300], [-300, 1300]], rng.random((150, 2)) * 1600 - 300])
    faces = np.asarray(triangle.triangulate({"vertices": xy}, "Q")["triangles"], dtype=np.int64)
    z = -500 + 0.1 * xy[:, 0] + 0.05 * xy[:, 1]
    vertices = np.column_stack([xy, z]) + UTM
    lower = np.asarray(UTM) + (0, 0, -1000)
    model = Model("plane", [SurfaceSpec("H", data=TriSurface(vertices, faces))],
                  domain=Box(tuple(lower), tuple(lower + 1000)), mesh=MeshOptions(refine_length=200.0),
                  units=[UnitSpec("above", 1, ((UTM[0] + 500, UTM[1] + 500, UTM[2] - 100),)),
                         UnitSpec("below", 2, ((UTM[0] + 500, UTM[1] + 500, UTM[2] - 900),))])
    result = mesh(model)
    volumes = {m["name"]: m["volume"] for m in result.summary["materials"]}
    below = 1000 * 1000 * 500 + 0.1 * 5e5 * 1000 + 0.05 * 5e5 * 1000  # integral of z + 1000 over the box
    assert volumes["below"] == pytest.approx(below, rel=1e-7)
    assert volumes["above"] == pytest.approx(1e9 - below, rel=1e-7)
    points, triangles = marked(result, 1, plc=False)
    on_plane = points[np.unique(triangles)] - UTM
    np.testing.assert_allclose(on_plane[:, 2], -500 + 0.1 * on_plane[:, 0] + 0.05 * on_plane[:, 1],
                               rtol=0, atol=1e-6 * model.domain.diagonal)


# --------------------------------------------------------------------------- a pre-triangulated fold


def test_pre_triangulated_fold_keeps_its_boundary():
    """An open anticline from the fold generator, triangulated on the exact sheet, as a horizon patch in a box."""
    fold = Fold("anticline", (100.0, -650.0), np.radians(25.0), (500.0, 500.0), -np.radians(50.0), 500.0,
                (100.0, 1100.0))
    s, y = np.meshgrid(np.linspace(0, fold.length, 17), np.linspace(*fold.y_range, 11))
    intrinsic = np.column_stack([s.ravel(), y.ravel()])
    faces = np.asarray(triangle.triangulate({"vertices": intrinsic}, "Q")["triangles"], dtype=np.int64)
    vertices = fold.at(intrinsic[:, 0], intrinsic[:, 1])
    model = Model("fold", [SurfaceSpec("anticline", data=TriSurface(vertices, faces), boundary="mesh")],
                  domain=Box((0, 0, -1000), (1600, 1200, 0)), mesh=MeshOptions(refine_length=150.0))
    result = mesh(model)
    check_boundary_and_surface(result, 1, vertices, faces, model.domain.diagonal, boundary_tol=1e-9)


# --------------------------------------------------------------------------- a real GOCAD file via a model file


def test_real_tsurf_fault_from_a_model_file(tmp_path):
    source = DATA / "implicit_benchmark" / "claudius_fault.ts"
    fault = read(source)
    lower, upper = fault.vertices.min(axis=0), fault.vertices.max(axis=0)
    pad = 0.2 * float(np.max(upper - lower))
    box = [*(lower - pad).tolist(), *(upper + pad).tolist()]
    (tmp_path / "model.toml").write_text(
        f'[model]\nname = "claudius"\n[domain]\nbox = {box}\n[mesh]\nrefine_length = 200.0\n'
        f'[[surface]]\nname = "fault"\nrole = "fault"\nsource = "{source.as_posix()}"\n')
    model = load_model(tmp_path / "model.toml")
    result = mesh(model)
    loops_in, loops_out = check_boundary_and_surface(result, 1, fault.vertices, fault.faces, model.domain.diagonal,
                                                     boundary_tol=1e-9)
    assert [len(loop) for loop in loops_in] == [51]


# --------------------------------------------------------------------------- routing and errors


def _box_model(spec: SurfaceSpec) -> Model:
    return Model("m", [spec], domain=Box((-100, -100, -1000), (1100, 1100, 0)), mesh=MeshOptions(refine_length=200.0))


def test_as_points_meshes_the_vertices_as_a_cloud():
    vertices, faces = l_patch(100.0, offset=(0, 0, -500.0))
    result = mesh(_box_model(SurfaceSpec("F", role="fault", data=TriSurface(vertices, faces), as_points=True)))
    entry = result.summary["surfaces"][0]
    assert (entry["boundary"], entry["interpolation"], entry["finite"]) == ("alpha", "tps", False)


def test_mesh_boundary_needs_triangles():
    cloud = PointCloud(np.random.default_rng(0).random((50, 3)) * [1000, 1000, 0] - [0, 0, 500])
    with pytest.raises(ModelError, match=r"surface 'F': boundary = \"mesh\" needs a triangulated source"):
        mesh(_box_model(SurfaceSpec("F", data=cloud, boundary="mesh")))


def test_non_manifold_source_is_named():
    vertices, faces = l_patch(100.0, offset=(0, 0, -500.0))
    edges, counts = np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0,
                              return_counts=True)
    a, b = edges[np.flatnonzero(counts == 2)[0]]  # an interior edge gets a third triangle: a fin
    fin = np.vstack([vertices, 0.5 * (vertices[a] + vertices[b]) + [0, 0, 50]])
    faces = np.vstack([faces, [[a, b, len(vertices)]]])
    with pytest.raises(SurfaceError, match=r"surface 'fin' is not a manifold: 1 edge"):
        mesh(_box_model(SurfaceSpec("fin", data=TriSurface(fin, faces))))


def test_overturned_fold_source_is_refused():
    fold = upright_fold()
    s, y = np.meshgrid(np.linspace(0, fold.length, 19), np.linspace(*fold.y_range, 9))
    intrinsic = np.column_stack([s.ravel(), y.ravel()])
    faces = np.asarray(triangle.triangulate({"vertices": intrinsic}, "Q")["triangles"], dtype=np.int64)
    model = Model("m", [SurfaceSpec("upright", data=TriSurface(fold.at(intrinsic[:, 0], intrinsic[:, 1]), faces),
                                    unfold="pca")],  # the default unfolds it (tests/test_mesh_fold.py)
                  domain=Box((-400, 0, -1000), (1200, 1600, 0)), mesh=MeshOptions(refine_length=200.0))
    with pytest.raises(UnfoldError, match="surface 'upright': its projection onto the best-fit plane folds over"):
        mesh(model)


def test_several_pieces_are_split_into_surfaces():
    vertices, faces = l_patch(150.0, offset=(0, 0, -500.0))
    two = np.vstack([vertices * [0.4, 0.4, 1], vertices * [0.4, 0.4, 1] + [600, 600, 0]])
    model = _box_model(SurfaceSpec("twins", data=TriSurface(two, np.vstack([faces, faces + len(vertices)]))))
    assert sorted(mesh(model).surface_names.values())[-2:] == ["twins.1", "twins.2"]
