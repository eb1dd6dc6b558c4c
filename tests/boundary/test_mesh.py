"""Exact boundary loops of triangulated surfaces (foldmesh.boundary.mesh)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.boundary import boundary_edges, loop_vector_area, mesh_loops
from foldmesh.errors import SurfaceError
from helpers import UTM, l_patch


def grid(nx: int, ny: int, *, z=None):
    x, y = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float))
    ids = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = ids[:-1, :-1].ravel(), ids[:-1, 1:].ravel(), ids[1:, 1:].ravel(), ids[1:, :-1].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    zz = np.zeros(x.size) if z is None else z(x.ravel(), y.ravel())
    return np.column_stack([x.ravel(), y.ravel(), zz]), faces


def directed_edges(faces):
    return {tuple(e) for e in faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).tolist()}


def test_square_grid_one_loop_in_triangle_direction():
    vertices, faces = grid(5, 4, z=lambda x, y: 0.1 * x * y)
    (loop,) = mesh_loops(vertices, faces)
    assert len(loop) == 2 * (4 + 3)
    assert set(loop.tolist()) == {i for i in range(20) if i % 5 in (0, 4) or i // 5 in (0, 3)}
    # Every step is a boundary edge, walked the way its triangle runs.
    steps = set(zip(loop.tolist(), np.roll(loop, -1).tolist()))
    assert steps <= directed_edges(faces)
    assert np.linalg.norm(loop_vector_area(vertices[loop])) > 0


def test_l_patch_with_hole_outer_first():
    vertices, faces = l_patch(100.0, offset=UTM)
    loops = mesh_loops(vertices, faces, name="L")
    assert len(loops) == 2
    outer, hole = (vertices[loop] for loop in loops)
    # The outer loop holds the six corners of the L, the hole the four of the cut-out.
    corners = np.array([[0, 0], [1000, 0], [1000, 400], [400, 400], [400, 1000], [0, 1000]]) + np.array(UTM[:2])
    for corner in corners:
        assert np.min(np.linalg.norm(outer[:, :2] - corner, axis=1)) == 0
    assert np.all((hole[:, :2] - UTM[:2] >= 100) & (hole[:, :2] - UTM[:2] <= 300))
    # Projected areas: the L (0.64 km^2) and the cut-out (0.04 km^2).
    assert abs(loop_vector_area(outer)[2]) == pytest.approx(640000.0, rel=1e-9)
    assert abs(loop_vector_area(hole)[2]) == pytest.approx(40000.0, rel=1e-9)
    # Outer and hole run in opposite directions when the triangles are consistently oriented.
    assert np.sign(loop_vector_area(outer)[2]) == -np.sign(loop_vector_area(hole)[2])


def test_inputs_are_not_modified():
    vertices, faces = l_patch(150.0)
    v0, f0 = vertices.copy(), faces.copy()
    mesh_loops(vertices, faces)
    np.testing.assert_array_equal(vertices, v0)
    np.testing.assert_array_equal(faces, f0)


def test_closed_surface_has_no_loop():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    faces = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    assert mesh_loops(vertices, faces) == []


def test_non_manifold_edge_is_named():
    vertices, faces = grid(3, 3)
    fin = np.vstack([vertices, [[0.5, 0.5, 1.0]]])
    faces = np.vstack([faces, [[0, 4, 9]]])  # a third triangle on the edge 0-4
    with pytest.raises(SurfaceError, match=r"surface 'fin' is not a manifold: 1 edge.* vertices 0 and 4, near \[0.5, "
                                           r"0.5, 0.0\].*by 3"):
        mesh_loops(fin, faces, name="fin")


def test_bow_tie_vertex_is_named():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]], float)
    faces = np.array([[0, 1, 2], [0, 3, 4]])
    with pytest.raises(SurfaceError, match=r"surface 'tie' is not a manifold: .*vertex 0 at \[0.0, 0.0, 0.0\] "
                                           r"\(4 boundary edges\).*bow tie"):
        mesh_loops(vertices, faces, name="tie")


def test_degenerate_triangles_are_ignored():
    vertices, faces = grid(3, 3)
    with_degenerate = np.vstack([faces, [[0, 1, 1]]])
    assert [loop.tolist() for loop in mesh_loops(vertices, with_degenerate)] == [
        loop.tolist() for loop in mesh_loops(vertices, faces)]


def test_separate_pieces_each_have_an_outer_loop():
    a, fa = grid(3, 3)
    b, fb = grid(5, 5)
    vertices = np.vstack([a, b + [10, 0, 0]])
    loops = mesh_loops(vertices, np.vstack([fa, fb + len(a)]))
    assert [len(loop) for loop in loops] == [16, 8]  # the larger piece first


@settings(max_examples=60, deadline=None)
@given(st.integers(3, 7), st.integers(3, 7), st.data())
def test_loops_partition_the_boundary_edges(nx, ny, data):
    """Whatever triangles are removed from a grid: a bow-tie error, or closed loops that use each boundary edge once."""
    vertices, faces = grid(nx, ny)
    keep = np.array(data.draw(st.lists(st.booleans(), min_size=len(faces), max_size=len(faces))))
    if not keep.any():
        keep[0] = True
    faces = faces[keep]
    try:
        loops = mesh_loops(vertices, faces)
    except SurfaceError as exc:
        assert "bow tie" in str(exc)
        degree = np.bincount(boundary_edges(vertices, faces).ravel(), minlength=len(vertices))
        assert degree.max() > 2
        return
    walked = [tuple(sorted(e)) for loop in loops for e in zip(loop.tolist(), np.roll(loop, -1).tolist())]
    expected = sorted(tuple(sorted(e)) for e in boundary_edges(vertices, faces).tolist())
    assert sorted(walked) == expected  # each boundary edge exactly once, nothing else
    assert all(len(set(loop.tolist())) == len(loop) >= 3 for loop in loops)
    areas = [np.linalg.norm(loop_vector_area(vertices[loop])) for loop in loops]
    assert areas == sorted(areas, reverse=True)
