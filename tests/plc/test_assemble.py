"""Welding surfaces into one PLC: coincident vertices merged within tol, markers kept, edge incidence."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import UTM
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.plc import edge_incidence, weld
from foldmesh.plc.assemble import unique_rows

TOL = 1e-6


def _square(x0, z=0.0):
    """A unit square [x0, x0 + 1] x [0, 1] at height z, as two triangles."""
    vertices = np.array([[x0, 0, z], [x0 + 1, 0, z], [x0 + 1, 1, z], [x0, 1, z]], float)
    return vertices, np.array([[0, 1, 2], [0, 2, 3]])


def _tet_surface():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    return vertices, np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def test_two_squares_sharing_an_edge_within_tol_are_welded():
    a, ta = _square(0.0)
    b, tb = _square(1.0)
    b = b + np.array([0.3, -0.2, 0.4]) * TOL  # rounding noise well inside tol
    plc = weld([(a, ta, 3), (b, tb, 5)], tol=TOL)
    assert len(plc.vertices) == 6 and len(plc.triangles) == 4
    assert plc.markers.tolist() == [3, 3, 5, 5]
    # The first appearance wins: the shared edge keeps the exact coordinates of the first square.
    for corner in ([1.0, 0.0, 0.0], [1.0, 1.0, 0.0]):
        assert np.linalg.norm(plc.vertices - corner, axis=1).min() == 0.0
    edges, counts, _ = edge_incidence(plc.triangles)
    shared = edges[counts == 2]
    assert len(edges) == 9 and len(shared) == 3  # two diagonals and the shared edge
    assert sorted(plc.vertices[shared].mean(axis=1)[:, 0].round(6).tolist()).count(1.0) == 1


def test_vertices_farther_apart_than_tol_stay_apart():
    a, ta = _square(0.0)
    b, tb = _square(1.0 + 10 * TOL)
    plc = weld([(a, ta, 1), (b, tb, 2)], tol=TOL)
    assert len(plc.vertices) == 8
    _, counts, _ = edge_incidence(plc.triangles)
    assert counts.max() == 2 and np.count_nonzero(counts == 2) == 2  # only the diagonals


def test_a_triangle_that_collapses_is_dropped_and_unused_vertices_go():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.5 * TOL, 0, 0], [7, 7, 7]], float)
    triangles = np.array([[0, 1, 2], [0, 3, 2]])  # the second has two corners within tol
    plc = weld([(vertices, triangles, 1)], tol=TOL)
    assert len(plc.triangles) == 1 and len(plc.vertices) == 3
    assert not np.any(np.all(plc.vertices == 7.0, axis=1))


def test_the_same_triangle_from_two_surfaces_is_kept_once_with_the_first_marker():
    a, ta = _square(0.0)
    plc = weld([(a, ta, 1), (a.copy(), ta[:, ::-1].copy(), 2)], tol=TOL)
    assert len(plc.triangles) == 2 and plc.markers.tolist() == [1, 1]


def test_weld_keeps_markers_of_a_closed_surface_and_is_translation_invariant():
    v, t = _tet_surface()
    pieces = [(v[:3] * 1000, np.array([[0, 2, 1]]), 1), (v * 1000, t[1:], 2)]
    here = weld(pieces, tol=TOL * 1000)
    there = weld([(p + np.asarray(UTM), tri, m) for p, tri, m in pieces], tol=TOL * 1000)
    assert np.array_equal(here.triangles, there.triangles) and np.array_equal(here.markers, there.markers)
    assert there.vertices - np.asarray(UTM) == pytest.approx(here.vertices, abs=1e-9)
    edges, counts, _ = edge_incidence(here.triangles)
    assert len(edges) == 6 and np.all(counts == 2)  # closed
    assert sorted(here.markers.tolist()) == [1, 2, 2, 2]


def test_edge_incidence_of_a_grid_counts_boundary_and_interior_edges():
    n = 5  # 5 x 5 cells, 2 triangles each
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a = (i * (n + 1) + j).ravel()
    triangles = np.vstack([np.column_stack([a, a + n + 1, a + n + 2]), np.column_stack([a, a + n + 2, a + 1])])
    edges, counts, tri_edges = edge_incidence(triangles)
    assert len(edges) == 2 * n * (n + 1) + n * n  # rows, columns and diagonals
    assert np.count_nonzero(counts == 1) == 4 * n and set(counts.tolist()) == {1, 2}
    assert np.all(edges[:, 0] < edges[:, 1])
    # tri_edges points at each triangle's own three edges.
    for k in (0, 7, len(triangles) - 1):
        own = {tuple(sorted(e)) for e in ((triangles[k, 0], triangles[k, 1]), (triangles[k, 1], triangles[k, 2]),
                                          (triangles[k, 2], triangles[k, 0]))}
        assert {tuple(e) for e in edges[tri_edges[k]].tolist()} == own


def test_unique_rows_keeps_the_order_of_first_appearance():
    points = np.array([[2.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0], [0.0, 5, 0], [1.0, 0, 0]])
    unique, inverse = unique_rows(points)
    assert unique.tolist() == [[2.0, 0, 0], [1.0, 0, 0], [0.0, 5, 0]]
    assert inverse.tolist() == [0, 1, 0, 2, 1]


@st.composite
def soups(draw):
    """Triangle soups from a few pieces of a jittered grid, with exact and near duplicates between pieces."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    base = rng.random((12, 3)) * 100
    pieces = []
    for marker in range(draw(st.integers(1, 4))):
        pick = rng.choice(12, size=8, replace=False)
        noise = rng.choice([0.0, 0.3 * TOL, 50 * TOL], size=(8, 1)) * rng.normal(size=(8, 3))
        triangles = np.array([rng.choice(8, 3, replace=False) for _ in range(draw(st.integers(1, 6)))])
        pieces.append((base[pick] + noise, triangles, marker + 1))
    return pieces


@settings(max_examples=60, deadline=None)
@given(soups())
def test_weld_is_idempotent_and_leaves_no_vertices_within_tol(pieces):
    once = weld(pieces, tol=TOL)
    # Welded output, handed back piece by piece (its triangles are in marker order), comes back unchanged.
    twice = weld([(once.vertices, once.triangles[once.markers == m], m) for m in np.unique(once.markers)], tol=TOL)
    assert np.array_equal(twice.vertices, once.vertices)
    assert np.array_equal(twice.triangles, once.triangles) and np.array_equal(twice.markers, once.markers)
    if len(once.vertices) > 1:
        d = np.linalg.norm(once.vertices[:, None] - once.vertices[None], axis=2)
        assert d[np.triu_indices(len(d), 1)].min() > TOL
    assert np.all(np.isin(np.arange(len(once.vertices)), once.triangles))  # every vertex used
