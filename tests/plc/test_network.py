"""Intersection lines, triple points and resampling."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.geometry.segments import clip_polyline
from foldmesh.plc.network import Line, insert_triple_points, intersection_lines, resample_lines
from foldmesh.surface.triangulate import grid_mesh


def _plane_mesh(axis: int, value: float, lo=-1.0, hi=2.0, step=0.25):
    uv, tris = grid_mesh(np.array([lo, lo]), np.array([hi, hi]), step)
    pts = np.insert(uv, axis, value, axis=1)
    return pts, tris


def _to_uv(axis):
    keep = [k for k in range(3) if k != axis]
    return lambda p: np.asarray(p)[:, keep]


def test_clip_cuts_long_segments_at_the_box():
    line = np.array([[-5.0, 0.5, 0.5], [5.0, 0.5, 0.5]])
    (piece, closed), = clip_polyline(line, False, [0, 0, 0], [1, 1, 1])
    assert not closed
    assert piece == pytest.approx(np.array([[0, 0.5, 0.5], [1, 0.5, 0.5]]))


def test_clip_splits_a_line_that_leaves_and_reenters():
    x = np.linspace(0, 3, 31)
    line = np.column_stack([x, 0.5 + 0.0 * x, 0.5 + 0.6 * np.sin(np.pi * x)])
    pieces = clip_polyline(line, False, [0, 0, 0], [3, 1, 1])
    # It leaves through the top twice and through the bottom once: four pieces.
    assert len(pieces) == 4
    for piece, _ in pieces:
        assert np.all((piece[:, 2] <= 1 + 1e-12) & (piece[:, 2] >= -1e-12))
    ends = np.concatenate([[p[0, 2], p[-1, 2]] for p, _ in pieces])
    assert np.sum(np.isclose(ends, 1.0)) == 4 and np.sum(np.isclose(ends, 0.0)) == 2


def test_three_planes_meet_in_one_triple_point_shared_by_all_lines():
    meshes = [_plane_mesh(0, 0.3), _plane_mesh(1, 0.4), _plane_mesh(2, 0.5)]
    bounds = np.array([[v.min(axis=0), v.max(axis=0)] for v, _ in meshes])
    lines = intersection_lines(meshes, bounds, clip_lower=[0, 0, 0], clip_upper=[1, 1, 1], tol=1e-12)
    assert sorted(line.pair for line in lines) == [(0, 1), (0, 2), (1, 2)]
    lines, triple = insert_triple_points(lines, [_to_uv(0), _to_uv(1), _to_uv(2)], tol=1e-9)
    assert triple == pytest.approx(np.array([[0.3, 0.4, 0.5]]))
    for line in lines:
        hits = np.flatnonzero(np.all(line.points == triple[0], axis=1))
        assert len(hits) == 1 and hits[0] in line.fixed
    resampled = resample_lines(lines, [0.1, 0.1, 0.1])
    for line in resampled:
        assert np.any(np.all(line.points == triple[0], axis=1))
        edges = np.linalg.norm(np.diff(line.points, axis=0), axis=1)
        assert edges.max() <= 0.1 * 1.5 and edges.min() >= 0.1 * 0.5


@settings(max_examples=40, deadline=None)
@given(st.integers(60, 200), st.floats(0.05, 0.5), st.lists(st.integers(1, 58), max_size=4))
def test_resampling_keeps_fixed_nodes_and_length(n, length, inner):
    t = np.linspace(0, 1, n)
    points = np.column_stack([t, 0.3 * np.sin(2 * t), 0 * t])  # curvature <= 1.2: chords lose < 2 %
    fixed = np.unique(np.clip([0, n - 1] + inner, 0, n - 1))
    (line,) = resample_lines([Line((0, 1), points, False, fixed)], [length])
    for f in fixed:
        assert np.any(np.all(line.points == points[f], axis=1))
    total = np.linalg.norm(np.diff(points, axis=0), axis=1).sum()
    new_total = np.linalg.norm(np.diff(line.points, axis=0), axis=1).sum()
    assert new_total <= total + 1e-12
    assert new_total == pytest.approx(total, rel=0.02)


def test_closed_loop_resampling_stays_closed():
    a = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    points = np.column_stack([np.cos(a), np.sin(a), 0 * a])
    (line,) = resample_lines([Line((0, 1), points, True)], [0.1])
    assert line.closed
    edges = np.linalg.norm(np.diff(np.vstack([line.points, line.points[:1]]), axis=0), axis=1)
    assert edges.max() / edges.min() < 1.2
    assert edges.sum() == pytest.approx(2 * np.pi, rel=1e-3)
