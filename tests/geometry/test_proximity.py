"""Closest points on triangles: exact regions (vertices, edges, interior) and the nearest of many."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from foldmesh.geometry.proximity import closest_on_triangles, closest_points_on_triangles

coords = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, (4, 3), elements=coords))
def test_the_closest_point_lies_on_the_triangle_and_beats_every_other_point_of_it(data):
    p, a, b, c = data
    area = np.linalg.norm(np.cross(b - a, c - a))
    if area < 1e-3:
        return  # nearly degenerate: the barycentric test below is ill-conditioned
    q = closest_points_on_triangles(p[None], a[None], b[None], c[None])[0]
    # On the triangle: barycentric coordinates in [0, 1] and no offset from its plane.
    m = np.column_stack([b - a, c - a])
    lam, *_ = np.linalg.lstsq(m, q - a, rcond=None)
    assert np.allclose(m @ lam + a, q, atol=1e-9)
    assert lam.min() >= -1e-9 and lam.sum() <= 1 + 1e-9
    # No point of a dense barycentric sample of the triangle is closer.
    u, v = np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, 1, 41))
    keep = u + v <= 1
    samples = a + np.outer(u[keep], b - a) + np.outer(v[keep], c - a)
    assert np.linalg.norm(q - p) <= np.linalg.norm(samples - p, axis=1).min() + 1e-9


def test_regions_of_the_unit_triangle():
    a, b, c = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    points = np.array([[-1, -1, 0], [2, -0.5, 0], [0.5, -1, 3], [0.2, 0.2, -4], [1, 1, 0], [-1, 0.5, 0]], float)
    expect = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0, 0], [0.2, 0.2, 0], [0.5, 0.5, 0], [0, 0.5, 0]], float)
    n = len(points)
    got = closest_points_on_triangles(points, np.tile(a, (n, 1)), np.tile(b, (n, 1)), np.tile(c, (n, 1)))
    assert np.allclose(got, expect, atol=1e-12)


def _brute(vertices, triangles, queries):
    tris = vertices[triangles]
    p = np.repeat(queries, len(tris), axis=0)
    t = np.tile(tris, (len(queries), 1, 1))
    d = np.linalg.norm(p - closest_points_on_triangles(p, t[:, 0], t[:, 1], t[:, 2]), axis=1)
    return d.reshape(len(queries), -1)


def test_nearest_of_many_triangles_matches_brute_force():
    rng = np.random.default_rng(3)
    vertices, triangles = rng.random((900, 3)), np.arange(900).reshape(-1, 3)
    queries = rng.random((150, 3)) * 2 - 0.5
    distance, nearest = closest_on_triangles(vertices, triangles, queries)
    brute = _brute(vertices, triangles, queries)
    assert np.array_equal(distance, brute.min(axis=1))
    assert np.array_equal(nearest, np.argmin(brute, axis=1))  # ties: the lowest index, as argmin


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), fine=st.integers(1, 400), coarse=st.integers(0, 4), far=st.booleans())
def test_pruned_search_is_exact_with_mixed_triangle_sizes(seed, fine, coarse, far):
    """A fine surface next to a few huge triangles (coarse walls), queries near and far: the same answer as
    measuring every pair, bit for bit."""
    rng = np.random.default_rng(seed)
    x, y = rng.random((2, fine))
    small = np.stack([np.column_stack([x, y, 0.01 * rng.random(fine)]) + 0.02 * rng.standard_normal((fine, 3))
                      for _ in range(3)], axis=1)
    big = rng.random((coarse, 3, 3)) * 50 - 25
    tris = np.concatenate([small, big]) if coarse else small
    vertices, triangles = tris.reshape(-1, 3), np.arange(3 * len(tris)).reshape(-1, 3)
    queries = rng.random((60, 3)) * (30 if far else 1.2) - (15 if far else 0.1)
    distance, nearest = closest_on_triangles(vertices, triangles, queries)
    brute = _brute(vertices, triangles, queries)
    assert np.array_equal(distance, brute.min(axis=1))
    assert np.array_equal(nearest, np.argmin(brute, axis=1))


def test_shared_vertices_tie_to_the_lowest_index():
    # A fan of triangles around one vertex: a query above it is equally far from all of them.
    ring = np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 9)[:-1]), np.sin(np.linspace(0, 2 * np.pi, 9)[:-1]),
                            np.zeros(8)])
    vertices = np.vstack([[0.0, 0.0, 0.0], ring])
    triangles = np.array([[0, 1 + k, 1 + (k + 1) % 8] for k in range(8)])[::-1].copy()
    distance, nearest = closest_on_triangles(vertices, triangles, np.array([[0.0, 0.0, 2.0]]))
    assert distance[0] == 2.0 and nearest[0] == 0
