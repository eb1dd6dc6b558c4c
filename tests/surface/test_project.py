"""Remeshing a triangulated surface on itself: SurfaceProjection, remesh, MeshSheet."""

from __future__ import annotations

import numpy as np
import pytest
import triangle
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from foldmesh.boundary import loop_area, mesh_loops, points_in_loop
from foldmesh.datasets.folds import Fold, upright_fold
from foldmesh.errors import SurfaceError, UnfoldError
from foldmesh.surface import MeshSheet, SurfaceProjection, remesh
from foldmesh.surface.mesh_sheet import OUTLINE_GROWTH
from foldmesh.surface.triangulated import sheet_from_mesh
from foldmesh.unfold import parameterize
from helpers import UTM, distance_to_polylines, distance_to_triangles, l_patch


@pytest.fixture(scope="module")
def patch():
    """The L-shaped patch with its cut-out at UTM coordinates, its loops, frame and a remesh at 35 m."""
    vertices, faces = l_patch(80.0, offset=UTM)
    loops = mesh_loops(vertices, faces, name="L")
    frame, _ = parameterize(vertices)
    new_vertices, new_faces = remesh(vertices, faces, loops, frame, length=35.0, name="L")
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    return vertices, faces, loops, frame, new_vertices, new_faces, diagonal


def fold_mesh(fold: Fold, step: float) -> tuple[np.ndarray, np.ndarray]:
    """A fold triangulated in its intrinsic (s, y) coordinates and put on the exact sheet."""
    s, y = np.meshgrid(np.linspace(0, fold.length, int(np.ceil(fold.length / step)) + 1),
                       np.linspace(*fold.y_range, int(np.ceil(np.ptp(fold.y_range) / step)) + 1))
    st_ = np.column_stack([s.ravel(), y.ravel()])
    faces = triangle.triangulate({"vertices": st_}, "Q")["triangles"]
    return fold.at(st_[:, 0], st_[:, 1]), np.asarray(faces, dtype=np.int64)


def test_remesh_keeps_every_boundary_vertex_exactly(patch):
    vertices, faces, loops, _, new_vertices, new_faces, diagonal = patch
    boundary = np.concatenate(loops)
    # Every input boundary vertex is an output vertex with the same coordinates (the first rows, in loop order).
    present = {tuple(p) for p in new_vertices.tolist()}
    assert all(tuple(p) in present for p in vertices[boundary].tolist())
    new_loops = mesh_loops(new_vertices, new_faces)
    assert len(new_loops) == 2
    new_boundary = new_vertices[np.concatenate(new_loops)]
    # Hausdorff distance between the boundaries: input vertices are output vertices, and output
    # boundary vertices lie on the input boundary edges.
    assert cKDTree(new_boundary).query(vertices[boundary])[0].max() == 0.0
    assert distance_to_polylines(new_boundary, [vertices[loop] for loop in loops]).max() <= 1e-9 * diagonal


def test_remeshed_vertices_lie_on_the_input_triangles(patch):
    vertices, faces, _, _, new_vertices, new_faces, diagonal = patch
    assert len(new_faces) > 2 * len(faces)  # 35 m instead of 80 m: a much finer mesh
    distance = distance_to_triangles(new_vertices, vertices, faces)
    assert distance.max() <= 1e-6 * diagonal
    # Centroids of new triangles are chords of a curved surface: close to it, but not on it.
    chords = distance_to_triangles(new_vertices[new_faces].mean(axis=1), vertices, faces)
    assert 0 < chords.max() < 0.02 * 35.0


def test_remesh_covers_the_same_region(patch):
    vertices, faces, loops, frame, new_vertices, new_faces, _ = patch
    uv, new_uv = frame.to_local(vertices)[:, :2], frame.to_local(new_vertices)[:, :2]

    def area(points, tris):
        a, b, c = (points[tris[:, k]] for k in range(3))
        return 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]).sum()

    expected = abs(loop_area(uv[loops[0]])) - abs(loop_area(uv[loops[1]]))
    assert area(new_uv, new_faces) == pytest.approx(expected, rel=1e-9)
    assert area(uv, faces) == pytest.approx(expected, rel=1e-9)
    # Nothing inside the cut-out.
    assert not points_in_loop(new_uv[new_faces].mean(axis=1), uv[loops[1]]).any()
    edges = np.linalg.norm(new_vertices[new_faces] - new_vertices[np.roll(new_faces, 1, axis=1)], axis=2)
    assert 0.5 * 35.0 < np.median(edges) < 1.2 * 35.0


def test_remesh_without_splitting_keeps_the_input_boundary_edges(patch):
    vertices, faces, loops, frame, *_ = patch
    new_vertices, new_faces = remesh(vertices, faces, loops, frame, length=60.0, split_boundary=False)
    new_loops = mesh_loops(new_vertices, new_faces)
    assert [len(loop) for loop in new_loops] == [len(loop) for loop in loops]
    for old, new in zip(loops, new_loops):
        assert {tuple(p) for p in vertices[old].tolist()} == {tuple(p) for p in new_vertices[new].tolist()}


def test_inputs_are_not_modified(patch):
    vertices, faces, loops, frame, *_ = patch
    v0, f0 = vertices.copy(), faces.copy()
    remesh(vertices, faces, loops, frame, length=100.0)
    np.testing.assert_array_equal(vertices, v0)
    np.testing.assert_array_equal(faces, f0)


PLANE = np.array([0.3, -0.2, 15.0])  # z = 0.3 x - 0.2 y + 15


def plane_mesh(n: int = 9, seed: int = 0):
    rng = np.random.default_rng(seed)
    xy = np.vstack([[[0, 0], [100, 0], [100, 100], [0, 100]], rng.random((n * n, 2)) * 100])
    faces = triangle.triangulate({"vertices": xy}, "Q")["triangles"]
    return np.column_stack([xy, xy @ PLANE[:2] + PLANE[2]]), np.asarray(faces, dtype=np.int64)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_projection_is_exact_on_a_piecewise_plane(seed):
    """Any triangulation of a plane: lifted points lie on the plane, inside or (extrapolated) outside."""
    vertices, faces = plane_mesh(seed=seed % 7)
    frame, _ = parameterize(vertices)
    projection = SurfaceProjection.from_mesh(frame, vertices, faces)
    rng = np.random.default_rng(seed)
    xy = rng.random((200, 2)) * 140 - 20  # some outside the square
    on_plane = np.column_stack([xy, xy @ PLANE[:2] + PLANE[2]])
    uv = frame.to_local(on_plane)[:, :2]
    lifted = frame.to_model(np.column_stack([uv, projection(uv)]))
    np.testing.assert_allclose(lifted, on_plane, rtol=0, atol=1e-9 * 150)
    triangle_, bary, inside = projection.locate(uv)
    square = np.all((xy >= 0) & (xy <= 100), axis=1)
    np.testing.assert_array_equal(inside, square)
    np.testing.assert_allclose(bary.sum(axis=1), 1.0)
    assert np.all(bary[inside] >= -1e-9)
    # Distance in the plane to the square, for points outside (the plane's uv is a rotation of a tilted xy).
    distance = projection.distance_to_data(uv)
    assert np.all(distance[square] == 0) and np.all(distance[~square] > 0)


def test_upright_fold_is_refused_as_folding_over():
    vertices, faces = fold_mesh(upright_fold(), 100.0)
    frame, _ = parameterize(vertices)
    with pytest.raises(UnfoldError, match=r"surface 'upright': its projection onto the best-fit plane folds over "
                                          r"\(\d+ of \d+ triangles"):
        SurfaceProjection.from_mesh(frame, vertices, faces, name="upright")


def test_overlapping_layers_are_refused():
    vertices, faces = plane_mesh()
    upper = vertices + [30.0, 20.0, 40.0]
    both = np.vstack([vertices, upper])
    frame, _ = parameterize(vertices)
    with pytest.raises(UnfoldError, match="folds over"):
        SurfaceProjection.from_mesh(frame, both, np.vstack([faces, faces + len(vertices)]), name="two layers")
    assert len(SurfaceProjection.from_mesh(frame, vertices, faces).folds()) == 0


def test_gentle_fold_projects_and_remeshes_on_itself():
    fold = Fold("gentle", (0.0, -500.0), np.radians(20.0), (600.0, 600.0), -np.radians(40.0), 500.0, (0.0, 900.0))
    vertices, faces = fold_mesh(fold, 90.0)
    loops = mesh_loops(vertices, faces)
    frame, _ = parameterize(vertices)
    new_vertices, new_faces = remesh(vertices, faces, loops, frame, length=60.0)
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    assert distance_to_triangles(new_vertices, vertices, faces).max() <= 1e-6 * diagonal
    assert distance_to_polylines(new_vertices[mesh_loops(new_vertices, new_faces)[0]],
                                 [vertices[loops[0]]]).max() <= 1e-9 * diagonal


# --------------------------------------------------------------------------- MeshSheet


@pytest.fixture(scope="module")
def sheet(patch):
    vertices, faces, loops, frame, *_ = patch
    return sheet_from_mesh("L", 3, "fault", vertices, faces, loops, frame, 50.0)


def test_mesh_sheet_loops_rings_and_working_mesh(sheet, patch):
    vertices, faces, loops, *_ , diagonal = patch
    assert sheet.finite and len(sheet.loops) == 2 and sheet.height.method == "mesh"
    for loop, index in zip(sheet.loops, loops):
        np.testing.assert_array_equal(loop, vertices[index])
    rings = sheet.rings(20.0)
    for ring, loop in zip(rings, sheet.loops):
        assert sheet.is_boundary_vertex(ring).sum() == len(loop)
        assert distance_to_polylines(ring, [loop]).max() <= 1e-12 * diagonal
        assert np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1).max() <= 20.0 * (1 + 1e-12)
    working_vertices, working_faces = sheet.working_mesh(np.zeros((8, 3)), 10.0)
    np.testing.assert_array_equal(working_vertices, vertices)
    np.testing.assert_array_equal(working_faces, faces)


def test_mesh_sheet_lift_offset_and_outline(sheet, patch):
    vertices, faces, *_ , diagonal = patch
    rng = np.random.default_rng(1)
    inside = vertices[faces[:50]].mean(axis=1)
    uv = sheet.to_uv(inside)
    np.testing.assert_allclose(sheet.lift(uv), inside, rtol=0, atol=1e-9 * diagonal)
    normal = sheet.frame.axes[2]
    lift = 5.0 + rng.random(50)
    np.testing.assert_allclose(sheet.offset(inside + lift[:, None] * normal), lift, rtol=1e-9)
    outline = sheet.outline(np.zeros((8, 3)), 50.0)
    outer_uv = sheet.to_uv(sheet.loops[0])
    assert points_in_loop(outer_uv, outline).all()
    gap = distance_to_polylines(np.column_stack([outer_uv, np.zeros(len(outer_uv))]),
                                [np.column_stack([outline, np.zeros(len(outline))])])
    assert gap.min() >= 0.99 * OUTLINE_GROWTH * 50.0 and gap.max() <= 4.01 * OUTLINE_GROWTH * 50.0


def test_mesh_sheet_refuses_pieces_and_closed_surfaces(patch):
    vertices, faces, loops, frame, *_ = patch
    two = np.vstack([vertices, vertices + [2000.0, 0, 0]])
    both = np.vstack([faces, faces + len(vertices)])
    frame2, _ = parameterize(two)
    with pytest.raises(SurfaceError, match=r"surface 'twins' is made of 2 separate pieces \(it has 4 boundary loops"):
        sheet_from_mesh("twins", 1, "horizon", two, both, mesh_loops(two, both), frame2, 50.0)
    with pytest.raises(SurfaceError, match="'box' is closed"):
        sheet_from_mesh("box", 1, "horizon", vertices, faces, [], frame, 50.0)
