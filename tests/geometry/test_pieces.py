"""Separate pieces of a triangulated surface (foldmesh.geometry.pieces)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.geometry.pieces import piece_labels, split_pieces
from foldmesh.geometry.quality import triangle_areas
from helpers import joined


def grid(nu: int, nv: int, size: float, offset) -> tuple[np.ndarray, np.ndarray]:
    s, t = np.meshgrid(np.linspace(0, size, nu + 1), np.linspace(0, size, nv + 1), indexing="ij")
    pts = np.column_stack([s.ravel(), t.ravel(), np.zeros(s.size)]) + np.asarray(offset, float)
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return pts, np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def test_pieces_largest_first_with_exact_vertices():
    small, large, middle = grid(1, 1, 1.0, (0, 0, 0)), grid(3, 3, 3.0, (10, 0, 0)), grid(2, 2, 2.0, (0, 10, 0))
    vertices, faces = joined([small, large, middle])
    pieces = split_pieces(vertices, faces)
    assert [len(f) for _, f in pieces] == [18, 8, 2]
    for (v, f), (ev, ef) in zip(pieces, [large, middle, small]):
        np.testing.assert_array_equal(v, ev)
        np.testing.assert_array_equal(f, ef)


def test_one_piece_and_a_vertex_joint():
    vertices, faces = grid(2, 1, 1.0, (0, 0, 0))
    assert len(split_pieces(vertices, faces)) == 1
    # Two squares touching at one corner are one piece (a bow tie: mesh_loops refuses it, naming the vertex).
    other = grid(1, 1, 1.0, (1.0, 1.0, 0))
    v, f = joined([(vertices, faces), other])
    _, unique_index, inverse = np.unique(v, axis=0, return_index=True, return_inverse=True)
    assert len(split_pieces(v[unique_index], inverse.ravel()[f])) == 1


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(1, 4), st.integers(1, 4)), min_size=1, max_size=5),
       st.randoms(use_true_random=False))
def test_pieces_partition_the_triangles(sizes, rng):
    parts = [grid(nu, nv, 1.0, (3.0 * k, 0, 0)) for k, (nu, nv) in enumerate(sizes)]
    vertices, faces = joined(parts)
    order = list(range(len(faces)))
    rng.shuffle(order)
    faces = faces[order]
    labels = piece_labels(vertices, faces)
    pieces = split_pieces(vertices, faces)
    assert len(pieces) == len(sizes) == labels.max() + 1
    areas = [triangle_areas(v, f).sum() for v, f in pieces]
    assert all(a >= b * (1 - 1e-12) for a, b in zip(areas, areas[1:]))  # equal areas differ by rounding
    assert sum(len(f) for _, f in pieces) == len(faces)
    assert np.isclose(sum(areas), triangle_areas(vertices, faces).sum(), rtol=1e-12)
    # Every piece's triangles are the input triangles of its label, in input order, at the same coordinates.
    for k, (v, f) in enumerate(pieces):
        np.testing.assert_array_equal(v[f], vertices[faces[labels == k]])
