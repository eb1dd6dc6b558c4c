"""A pre-triangulated recumbent fold: unfolded from its own triangles, meshed end to end on the input surface."""

from __future__ import annotations

from dataclasses import replace

import meshio
import numpy as np
import pytest
import triangle
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from foldmesh.boundary import mesh_loops
from foldmesh.datasets.folds import recumbent_fold_model
from foldmesh.datatypes import TriSurface
from foldmesh.errors import UnfoldError
from foldmesh.io.output import write_result
from foldmesh.model import Box
from foldmesh.pipeline import mesh
from foldmesh.surface import MeshSheet
from foldmesh.surface.triangulated import sheet_from_mesh
from foldmesh.surface.unfolded_mesh import MeshMapProjection, UnfoldedMeshSheet
from foldmesh.unfold.mesh_unfold import orient_faces
from helpers import distance_to_polylines, distance_to_triangles

LENGTH = 100.0
#: Input triangulation: fine across the hinge (the profile curves), coarse along the fold axis (it is straight).
STEP_S, STEP_Y = 40.0, 150.0


def triangulated_fold(fold):
    """The fold's sheet triangulated in its exact intrinsic coordinates (s, y) and lifted by its generator."""
    (y0, y1), length = fold.y_range, fold.length
    s, y = np.meshgrid(np.linspace(0.0, length, int(np.ceil(length / STEP_S)) + 1),
                       np.linspace(y0, y1, int(np.ceil((y1 - y0) / STEP_Y)) + 1))
    intrinsic = np.column_stack([s.ravel(), y.ravel()])
    faces = np.asarray(triangle.triangulate({"vertices": intrinsic}, "Q")["triangles"], dtype=np.int64)
    return fold.at(intrinsic[:, 0], intrinsic[:, 1]), faces, intrinsic


@pytest.fixture(scope="module")
def recumbent():
    model, truth = recumbent_fold_model(refine_length=LENGTH)
    vertices, faces, intrinsic = triangulated_fold(truth.fold)
    spec = replace(model.surfaces[0], data=TriSurface(vertices, faces, truth.fold.name), boundary="mesh")
    return replace(model, surfaces=(spec,)), truth, vertices, faces, intrinsic


@pytest.fixture(scope="module")
def box_run(recumbent):
    model, *_ = recumbent
    return mesh(model)


def test_map_is_an_isometric_unrolling(recumbent):
    """The unfolded map of a developable fold is its intrinsic (s, y) plane up to a rigid motion."""
    _, truth, vertices, faces, intrinsic = recumbent
    projection = MeshMapProjection.from_mesh(vertices, faces, name="recumbent")
    rng = np.random.default_rng(0)
    i, j = rng.integers(0, len(vertices), (2, 2000))
    mapped = np.linalg.norm(projection.uv[i] - projection.uv[j], axis=1)
    exact = np.linalg.norm(intrinsic[i] - intrinsic[j], axis=1)
    assert np.abs(mapped - exact).max() <= 0.005 * truth.fold.length


def test_projection_round_trips_on_the_input_triangles(recumbent):
    _, _, vertices, faces, _ = recumbent
    projection = MeshMapProjection.from_mesh(vertices, faces, name="recumbent")
    scale = float(np.ptp(vertices, axis=0).max())
    np.testing.assert_array_equal(projection.lift(projection.uv), vertices)  # corners come back exactly
    np.testing.assert_allclose(projection.to_uv(vertices), projection.uv, rtol=0, atol=1e-9 * scale)

    @settings(max_examples=40, deadline=None)
    @given(st.integers(0, len(faces) - 1), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
    def round_trip(t, a, b):
        bary = np.array([1.0 - a, a * (1.0 - b), a * b])
        point = bary @ vertices[faces[t]]
        uv = projection.to_uv(point[None])
        np.testing.assert_allclose(projection.lift(uv)[0], point, rtol=0, atol=1e-9 * scale)
        assert distance_to_triangles(projection.lift(uv), vertices, faces).max() <= 1e-9 * scale

    round_trip()


def test_pca_stays_the_default_where_it_does_not_fold(recumbent):
    """Only the overturned source is unfolded: half of the fold (one limb) stays a PCA height field."""
    _, _, vertices, faces, intrinsic = recumbent
    limb = faces[np.all(intrinsic[faces, 0] <= 1000.0, axis=1)]
    used, limb = np.unique(limb, return_inverse=True)
    limb = limb.reshape(-1, 3)
    from foldmesh.unfold import parameterize

    loops = mesh_loops(vertices[used], limb)
    frame, _ = parameterize(vertices[used], method="pca")
    sheet = sheet_from_mesh("limb", 1, "horizon", vertices[used], limb, loops, frame, LENGTH)
    assert type(sheet) is MeshSheet and sheet.unfold == "pca"
    loops = mesh_loops(vertices, faces)
    frame, _ = parameterize(vertices, method="pca")
    folded = sheet_from_mesh("fold", 1, "horizon", vertices, faces, loops, frame, LENGTH)
    assert isinstance(folded, UnfoldedMeshSheet) and folded.unfold == "isomap"
    with pytest.raises(UnfoldError, match="surface 'fold': its projection onto the best-fit plane folds over"):
        sheet_from_mesh("fold", 1, "horizon", vertices, faces, loops, frame, LENGTH, unfold="pca")


def test_orient_faces_repairs_mixed_orientation(recumbent):
    _, _, _, faces, _ = recumbent
    mixed = faces.copy()
    flip = np.random.default_rng(1).random(len(faces)) < 0.4
    mixed[flip] = mixed[flip][:, ::-1]
    oriented = orient_faces(mixed)
    directed = oriented[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    assert len(np.unique(directed, axis=0)) == len(directed)  # every directed edge used once: consistent
    same = np.all(np.sort(oriented, axis=1) == np.sort(faces, axis=1), axis=1)
    assert same.all()
    # The whole surface ends up on one side: all like the input, or all reversed.
    agrees = np.array([tuple(np.roll(o, -list(o).index(f[0]))) == tuple(f) for o, f in zip(oriented[:50], faces[:50])])
    assert agrees.all() or not agrees.any()


@pytest.mark.slow
def test_recumbent_box_model_volumes_and_surface(recumbent, box_run):
    """The triangulated fold cuts the box into core and host within 1 % of the analytic volumes."""
    model, truth, vertices, faces, _ = recumbent
    result = box_run
    entry = result.summary["surfaces"][0]
    assert (entry["boundary"], entry["unfold"], entry["interpolation"]) == ("mesh", "isomap", "mesh")
    volumes = {m["name"]: m["volume"] for m in result.summary["materials"]}
    for name, exact in truth.unit_volumes.items():
        assert volumes[name] == pytest.approx(exact, rel=0.01), name
    assert sum(volumes.values()) == pytest.approx(model.domain.volume, rel=1e-9)
    diagonal = model.domain.diagonal
    on_fold = result.points[np.unique(result.faces[result.facet_markers == 1])]
    assert distance_to_triangles(on_fold, vertices, faces).max() <= 1e-6 * diagonal
    # Clipped by the walls it crosses: its cut edges lie on x = xmin and the two y walls.
    points, triangles = result.plc.vertices, result.plc.triangles[result.plc.markers == 1]
    cut = points[np.concatenate(mesh_loops(points, triangles))]
    (x0, y0, _), (_, y1, _) = model.domain.lower, model.domain.upper
    walls = np.min(np.abs(np.column_stack([cut[:, 0] - x0, cut[:, 1] - y0, cut[:, 1] - y1])), axis=1)
    assert walls.max() <= 1e-9 * diagonal


@pytest.fixture(scope="module")
def patch_run(recumbent, tmp_path_factory):
    """The same triangulated fold ending inside a larger box: its whole boundary is in the mesh."""
    model, *_ = recumbent
    patch = replace(model, domain=Box((-400.0, -400.0, -1100.0), (2300.0, 1900.0, 100.0)), units=())
    result = mesh(patch)
    out = tmp_path_factory.mktemp("fold_patch")
    write_result(result, out)
    return patch, result, meshio.read(out / "surfaces.vtu")


def _check_boundary(points, triangles, vertices, faces, diagonal):
    loops_in, loops_out = mesh_loops(vertices, faces), mesh_loops(points, triangles)
    assert len(loops_out) == len(loops_in) == 1
    boundary_in, boundary_out = vertices[loops_in[0]], points[loops_out[0]]
    assert cKDTree(boundary_out).query(boundary_in)[0].max() <= 1e-9 * diagonal
    assert distance_to_polylines(boundary_out, [boundary_in]).max() <= 1e-9 * diagonal
    assert distance_to_triangles(points[np.unique(triangles)], vertices, faces).max() <= 1e-6 * diagonal


@pytest.mark.slow
def test_fold_patch_keeps_its_boundary_in_the_plc(recumbent, patch_run):
    _, _, vertices, faces, _ = recumbent
    patch, result, _ = patch_run
    assert result.summary["surfaces"][0]["finite"]
    _check_boundary(result.plc.vertices, result.plc.triangles[result.plc.markers == 1], vertices, faces,
                    patch.domain.diagonal)


@pytest.mark.slow
def test_fold_patch_keeps_its_boundary_in_surfaces_vtu(recumbent, patch_run):
    _, _, vertices, faces, _ = recumbent
    patch, result, surfaces = patch_run
    markers = surfaces.cell_data["FacetMarkers"][0]
    triangles = surfaces.cells_dict["triangle"][markers == 1]
    _check_boundary(np.asarray(surfaces.points, dtype=float), triangles, vertices, faces, patch.domain.diagonal)
    assert result.summary["total_volume"] == pytest.approx(patch.domain.volume, rel=1e-9)


@pytest.mark.slow
def test_upright_fold_source_is_unfolded_by_default():
    """The overturned antiform that PCA refuses meshes with the default unfold = "auto", on its input triangles."""
    from foldmesh.datasets.folds import upright_fold
    from foldmesh.model import MeshOptions, Model, SurfaceSpec

    fold = upright_fold()
    vertices, faces, _ = triangulated_fold(fold)
    model = Model("m", [SurfaceSpec("upright", data=TriSurface(vertices, faces))],
                  domain=Box((-400, 100, -1000), (1200, 1500, 0)), mesh=MeshOptions(refine_length=200.0))
    result = mesh(model)
    assert result.summary["surfaces"][0]["unfold"] == "isomap"
    diagonal = model.domain.diagonal
    on_fold = result.points[np.unique(result.faces[result.facet_markers == 1])]
    assert distance_to_triangles(on_fold, vertices, faces).max() <= 1e-6 * diagonal
    # Its hinge pokes through the top wall (z up to 110): clipped there, both limbs kept.
    assert on_fold[:, 2].max() <= 1e-9 * diagonal
    assert np.count_nonzero(np.abs(on_fold[:, 2]) <= 1e-9 * diagonal) >= 4
    assert on_fold[:, 0].min() < -150 and on_fold[:, 0].max() > 350
