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


@pytest.mark.parametrize("exact_pairs", [0, 10**9], ids=["open3d", "every pair"])
def test_nearest_of_many_triangles_matches_brute_force(exact_pairs):
    rng = np.random.default_rng(3)
    tris = rng.random((300, 3, 3))
    vertices, triangles = tris.reshape(-1, 3), np.arange(900).reshape(-1, 3)
    queries = rng.random((150, 3)) * 2 - 0.5
    distance, nearest = closest_on_triangles(vertices, triangles, queries, exact_pairs=exact_pairs)
    p = np.repeat(queries, len(tris), axis=0)
    t = np.tile(tris, (len(queries), 1, 1))
    brute = np.linalg.norm(p - closest_points_on_triangles(p, t[:, 0], t[:, 1], t[:, 2]), axis=1)
    brute = brute.reshape(len(queries), -1)
    assert distance == pytest.approx(brute.min(axis=1), abs=1e-6)
    assert np.allclose(brute[np.arange(len(queries)), nearest], distance)
