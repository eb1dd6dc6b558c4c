"""sheet_from_mesh: a MeshSheet over the PCA plane for a surface that does not overhang, an UnfoldedMeshSheet for
one that does; count_pieces."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import UTM, l_patch

from foldmesh.boundary import mesh_loops
from foldmesh.datasets.folds import isoclinal_fold
from foldmesh.errors import SurfaceError, UnfoldError
from foldmesh.surface import MeshSheet
from foldmesh.surface.triangulated import count_pieces, sheet_from_mesh
from foldmesh.surface.unfolded_mesh import UnfoldedMeshSheet
from foldmesh.unfold import parameterize


def strip_mesh(fold, step):
    """A fold's sheet on a structured (s, y) grid: vertices (n, 3), faces (m, 3)."""
    s = np.linspace(0.0, fold.length, int(np.ceil(fold.length / step)) + 1)
    y = np.linspace(*fold.y_range, int(np.ceil(np.ptp(fold.y_range) / step)) + 1)
    ss, yy = np.meshgrid(s, y, indexing="ij")
    index = np.arange(ss.size).reshape(ss.shape)
    a, b, c, d = index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return fold.at(ss.ravel(), yy.ravel()), faces


def _sheet(vertices, faces, *, unfold="auto", name="S"):
    frame, _ = parameterize(vertices, method="pca")
    return sheet_from_mesh(name, 4, "fault", vertices, faces, mesh_loops(vertices, faces, name=name), frame, 60.0,
                           unfold=unfold)


@pytest.fixture(scope="module")
def patch():
    return l_patch(150.0, offset=UTM)


@pytest.fixture(scope="module")
def folded():
    """An isoclinal fold (limbs 120 apart, one above the other in plan view), triangulated every 40."""
    return strip_mesh(isoclinal_fold(separation=120.0, limb=500.0, y_range=(0.0, 400.0)), 40.0)


def test_a_surface_that_does_not_overhang_is_a_height_field_over_its_plane(patch):
    vertices, faces = patch
    sheet = _sheet(vertices, faces)
    assert type(sheet) is MeshSheet
    assert (sheet.name, sheet.marker, sheet.role, sheet.length) == ("S", 4, "fault", 60.0)
    assert sheet.finite and len(sheet.loops) == 2  # the L's outline and its square cut-out
    assert np.array_equal(sheet.vertices, vertices) and np.array_equal(sheet.faces, faces)


def test_a_folded_surface_is_unfolded_from_its_own_triangles(folded):
    vertices, faces = folded
    sheet = _sheet(vertices, faces)
    assert type(sheet) is UnfoldedMeshSheet
    # The parameter map is one-to-one where the PCA projection was not: the two limbs, on top of each other in
    # plan view, get parameter points about a limb's length apart.
    uv = sheet.to_uv(vertices)
    assert np.isfinite(uv).all()
    upper = vertices[:, 2] > vertices[:, 2].mean()
    assert np.linalg.norm(uv[upper].mean(axis=0) - uv[~upper].mean(axis=0)) > 300.0
    assert sheet.lift(uv) == pytest.approx(vertices, abs=1e-6)


def test_asking_for_the_pca_plane_of_a_folded_surface_is_an_unfold_error(folded):
    vertices, faces = folded
    with pytest.raises(UnfoldError, match="'S'"):
        _sheet(vertices, faces, unfold="pca")


def test_asking_for_an_unfolding_of_a_flat_surface_gives_one(patch):
    vertices, faces = patch
    sheet = _sheet(vertices, faces, unfold="isomap")
    assert type(sheet) is UnfoldedMeshSheet
    assert sheet.lift(sheet.to_uv(vertices)) == pytest.approx(vertices, abs=1e-6)


def test_the_inputs_are_copied_and_frozen(patch):
    vertices, faces = patch
    given_vertices, given_faces = vertices.copy(), faces.copy()
    sheet = _sheet(given_vertices, given_faces)
    given_vertices[0] += 1000.0
    given_faces[0] = given_faces[0][::-1]
    assert np.array_equal(sheet.vertices, vertices) and np.array_equal(sheet.faces, faces)
    assert not sheet.vertices.flags.writeable and not sheet.faces.flags.writeable


def test_a_closed_surface_and_separate_pieces_are_refused(patch):
    vertices, faces = patch
    frame, _ = parameterize(vertices)
    with pytest.raises(SurfaceError, match=r"surface 'S' is closed .* remove the faces that close it"):
        sheet_from_mesh("S", 1, "horizon", vertices, faces, [], frame, 50.0)
    three = np.vstack([vertices + [dx, 0.0, 0.0] for dx in (0.0, 2000.0, 4000.0)])
    faces3 = np.vstack([faces + k * len(vertices) for k in range(3)])
    with pytest.raises(SurfaceError, match=r"surface 'S' is made of 3 separate pieces \(it has 6 boundary loops\)"):
        sheet_from_mesh("S", 1, "horizon", three, faces3, mesh_loops(three, faces3), frame, 50.0)


# --- count_pieces --------------------------------------------------------------------------------


def test_count_pieces_of_one_two_and_three_copies(patch):
    vertices, faces = patch
    n = len(vertices)
    for k in (1, 2, 3):
        assert count_pieces(k * n, np.vstack([faces + j * n for j in range(k)])) == k


def test_unused_vertices_are_not_pieces(patch):
    vertices, faces = patch
    assert count_pieces(len(vertices) + 5, faces) == 1
    assert count_pieces(len(vertices) + 5, faces + 5) == 1  # unused ones before the used ones


def test_pieces_touching_at_one_vertex_count_as_one():
    # Connectivity is through mesh edges (shared vertices); mesh_loops refuses such a bow tie by itself.
    faces = np.array([[0, 1, 2], [0, 2, 3], [2, 4, 5], [2, 5, 6]])
    assert count_pieces(7, faces) == 1
    assert count_pieces(7, np.array([[0, 1, 2], [3, 4, 5]])) == 2
