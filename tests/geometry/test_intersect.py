"""Tests of the triangle-triangle intersection kernel and of segment chaining."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv
import trimesh
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from foldmesh.errors import InputError
from foldmesh.geometry import intersect
from foldmesh.geometry.intersect import chain_segments, intersect_meshes, self_intersections
from helpers import UTM

OFFSET = np.asarray(UTM)


# --------------------------------------------------------------------------- shapes and helpers


def grid_surface(cells_x, cells_y, height, *, x=(0.0, 1.0), y=(0.0, 1.0)):
    """A gridded graph z = height(x, y): vertices (n, 3), faces (2 * cells_x * cells_y, 3)."""
    gx, gy = np.meshgrid(np.linspace(*x, cells_x + 1), np.linspace(*y, cells_y + 1), indexing="ij")
    gx, gy = gx.ravel(), gy.ravel()
    index = np.arange(len(gx)).reshape(cells_x + 1, cells_y + 1)
    a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    return np.c_[gx, gy, height(gx, gy)], np.concatenate([np.c_[a, b, c], np.c_[a, c, d]])


def wavy(x, y):
    return 50.0 * np.sin(x / 100.0) * np.cos(y / 100.0)


def inclined(x, y):
    return 0.08 * (x - 500.0) - 0.05 * (y - 500.0) + 3.0


def wavy_and_plane(offset=np.zeros(3)):
    va, fa = grid_surface(40, 40, wavy, x=(0.0, 1000.0), y=(0.0, 1000.0))
    vb, fb = grid_surface(7, 6, inclined, x=(-100.0, 1100.0), y=(-80.0, 1090.0))
    return va + offset, fa, vb + offset, fb


def diagonal(*vertex_arrays):
    points = np.vstack(vertex_arrays)
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def polyline_length(points, closed):
    if closed:
        points = np.vstack([points, points[:1]])
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def total_length(polylines):
    return sum(polyline_length(points, closed) for points, closed in polylines)


def distance_to_triangle(points, triangle):
    """Distance (k,) of points (k, 3) to one triangle (3, 3)."""
    triangles = np.repeat(triangle[None], len(points), axis=0)
    closest = trimesh.triangles.closest_point(triangles, points)
    return np.linalg.norm(points - closest, axis=1)


def reference_segment(t1, t2, slack):
    """t1 ∩ t2 by another route: t1 cut by t2's plane, then clipped to t2's prism (Liang-Barsky).

    Corners within 1e-12 of the plane (relative to t1's size) count as on it,
    so that rounding does not lose a segment on a shared edge, and the prism
    is grown by ``slack`` (shrunk if negative).  Returns the segment (2, 3),
    or None.
    """
    normal = np.cross(t2[1] - t2[0], t2[2] - t2[0])
    normal /= np.linalg.norm(normal)
    d = (t1 - t2[0]) @ normal
    d[np.abs(d) <= 1e-12 * np.abs(t1).max()] = 0.0
    points = [t1[i] for i in range(3) if d[i] == 0.0]
    for i, j in ((0, 1), (1, 2), (2, 0)):
        if d[i] * d[j] < 0:
            points.append(t1[i] + (t1[j] - t1[i]) * (d[i] / (d[i] - d[j])))
    if len(points) < 2:
        return None
    start, end = points[0], points[1]
    t_lo, t_hi = 0.0, 1.0
    for i, j in ((0, 1), (1, 2), (2, 0)):
        inward = np.cross(normal, t2[j] - t2[i])
        inward /= np.linalg.norm(inward)
        f_start, f_end = inward @ (start - t2[i]) + slack, inward @ (end - t2[i]) + slack
        if f_start < 0 and f_end < 0:
            return None
        if f_start < 0 or f_end < 0:
            cut = f_start / (f_start - f_end)
            t_lo, t_hi = (max(t_lo, cut), t_hi) if f_start < 0 else (t_lo, min(t_hi, cut))
    if t_lo >= t_hi:
        return None
    return np.array([start + t_lo * (end - start), start + t_hi * (end - start)])


def vtk_line_length(va, fa, vb, fb):
    mesh_a = pv.PolyData(va, np.c_[np.full(len(fa), 3), fa].ravel())
    mesh_b = pv.PolyData(vb, np.c_[np.full(len(fb), 3), fb].ravel())
    lines, _, _ = mesh_a.intersection(mesh_b, split_first=False, split_second=False)
    return float(lines.compute_cell_sizes(length=True, area=False, volume=False)["Length"].sum())


# --------------------------------------------------------------------------- intersect_meshes


def test_plane_crossing_plane_gives_a_straight_line_of_analytic_length():
    va, fa = grid_surface(10, 10, lambda x, y: 0.0 * x)
    vb, fb = grid_surface(7, 9, lambda x, y: 0.0 * x, x=(-1.0, 1.0), y=(-0.5, 1.5))
    vb = np.c_[0.37 + 0.2 * vb[:, 0], vb[:, 1], vb[:, 0]]  # the plane x = 0.37 + 0.2 z
    segments, pairs = intersect_meshes(va, fa, vb, fb, tol=1e-10)
    assert segments.shape[1:] == (2, 3) and pairs.shape == (len(segments), 2) and pairs.dtype == np.int64
    np.testing.assert_allclose(segments[..., 0], 0.37, atol=1e-12)
    np.testing.assert_allclose(segments[..., 2], 0.0, atol=1e-12)
    (points, closed), = chain_segments(segments, tol=1e-10)
    assert not closed
    np.testing.assert_allclose(points[[0, -1]], [[0.37, 0, 0], [0.37, 1, 0]], atol=1e-12)
    assert polyline_length(points, closed) == pytest.approx(1.0, rel=1e-12)


def test_line_along_shared_edges_is_chained_once():
    # x = 0.5 runs along edges of both grids: every piece is found by up to four face pairs
    va, fa = grid_surface(10, 10, lambda x, y: 0.0 * x)
    vb, fb = grid_surface(10, 10, lambda x, y: 0.0 * x)
    vb = np.c_[np.full(len(vb), 0.5), 2 * vb[:, 0] - 0.5, 2 * vb[:, 1] - 1]
    segments, _ = intersect_meshes(va, fa, vb, fb, tol=1e-10)
    (points, closed), = chain_segments(segments, tol=1e-10)
    assert not closed and len(points) == 11
    assert polyline_length(points, closed) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("normal", [(0.0, 0.0, 1.0), (0.3, -0.2, 1.0)], ids=["through-vertices", "inclined"])
def test_sphere_cut_through_its_centre_gives_one_great_circle(normal):
    radius, centre = 1.0, np.array([0.2, -0.1, 0.3])
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    vs = sphere.vertices + centre
    normal = np.asarray(normal) / np.linalg.norm(normal)
    vp, fp = grid_surface(5, 4, lambda x, y: 0.0 * x, x=(-2.0, 2.0), y=(-2.0, 2.0))
    vp[:, 2] = -(normal[0] * vp[:, 0] + normal[1] * vp[:, 1]) / normal[2]
    vp += centre
    tol = 1e-10 * diagonal(vs, vp)
    segments, _ = intersect_meshes(vs, sphere.faces, vp, fp, tol=tol)
    assert np.abs((segments - centre) @ normal).max() <= 1e-9
    (points, closed), = chain_segments(segments, tol=tol)
    assert closed and not np.allclose(points[0], points[-1])
    assert polyline_length(points, closed) == pytest.approx(2 * np.pi * radius, rel=1e-2)


def test_wavy_surface_and_inclined_plane_agree_with_vtk():
    va, fa, vb, fb = wavy_and_plane()
    tol = 1e-10 * diagonal(va, vb)
    segments, _ = intersect_meshes(va, fa, vb, fb, tol=tol)
    polylines = chain_segments(segments, tol=tol)
    assert len(polylines) >= 2
    assert total_length(polylines) == pytest.approx(vtk_line_length(va, fa, vb, fb), rel=1e-6)


def test_utm_offsets_change_nothing():
    local = wavy_and_plane()
    utm = wavy_and_plane(OFFSET)
    tol = 1e-10 * diagonal(local[0], local[2])
    segments_local, pairs_local = intersect_meshes(*local, tol=tol)
    segments_utm, pairs_utm = intersect_meshes(*utm, tol=tol)
    np.testing.assert_array_equal(pairs_utm, pairs_local)
    np.testing.assert_allclose(segments_utm - OFFSET, segments_local, atol=1e-9 * diagonal(local[0], local[2]))
    lines_local, lines_utm = chain_segments(segments_local, tol=tol), chain_segments(segments_utm, tol=tol)
    assert len(lines_utm) == len(lines_local)
    assert total_length(lines_utm) == pytest.approx(total_length(lines_local), rel=1e-9)


def test_chunks_and_growing_candidate_buffers_give_the_same_result(monkeypatch):
    va, fa, vb, fb = wavy_and_plane()
    tol = 1e-10 * diagonal(va, vb)
    expected = intersect_meshes(vb, fb, va, fa, tol=tol)
    monkeypatch.setattr(intersect, "_CHUNK", 1)  # one face per chunk, far more candidates than the buffer
    result = intersect_meshes(vb, fb, va, fa, tol=tol)
    for got, want in zip(result, expected):
        np.testing.assert_array_equal(got, want)


def test_disjoint_and_empty_meshes_give_empty_arrays():
    va, fa = grid_surface(3, 3, lambda x, y: 0.0 * x)
    for vb, fb in ((va + [0, 0, 1], fa), (va, np.empty((0, 3), dtype=int))):
        segments, pairs = intersect_meshes(va, fa, vb, fb, tol=1e-10)
        assert segments.shape == (0, 2, 3) and pairs.shape == (0, 2) and pairs.dtype == np.int64


def test_coplanar_pairs_are_skipped():
    va, fa = grid_surface(3, 3, lambda x, y: 0.0 * x)
    segments, _ = intersect_meshes(va, fa, va + [0.1, 0.2, 1e-12], fa, tol=1e-10)
    assert len(segments) == 0


def test_inputs_are_not_mutated():
    va, fa, vb, fb = wavy_and_plane(OFFSET)
    inputs = [va, fa, vb, fb]
    copies = [array.copy() for array in inputs]
    for array in inputs:
        array.setflags(write=False)
    segments, _ = intersect_meshes(*inputs, tol=1e-6)
    chain_segments(segments, tol=1e-6)
    self_intersections(va, fa, tol=1e-6)
    for array, copy in zip(inputs, copies):
        np.testing.assert_array_equal(array, copy)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda v, f: (v[:, :2], f), r"vertices of mesh a must have shape \(n, 3\)"),
        (lambda v, f: (np.where(v == v.max(), np.nan, v), f), "NaN or infinite"),
        (lambda v, f: (v, f + 1), "index vertices 1..16, but there are 16 vertices"),
        (lambda v, f: (v, f.astype(float)), "integer array of shape"),
    ],
)
def test_bad_meshes_are_rejected(change, match):
    v, f = grid_surface(3, 3, lambda x, y: 0.0 * x)
    with pytest.raises(InputError, match=match):
        intersect_meshes(*change(v, f), v, f, tol=1e-10)


@pytest.mark.parametrize("tol", [0.0, -1.0, np.nan, "small"])
def test_bad_tolerances_are_rejected(tol):
    v, f = grid_surface(1, 1, lambda x, y: 0.0 * x)
    with pytest.raises(InputError, match="tol must be a positive finite length"):
        intersect_meshes(v, f, v, f, tol=tol)


# --------------------------------------------------------------------------- property: single pairs

coordinates = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False, allow_subnormal=False)
weights = st.floats(0.05, 1.0)


def well_shaped(triangle):
    edges = np.roll(triangle, -1, axis=0) - triangle
    twice_area = np.linalg.norm(np.cross(edges[0], edges[1]))
    longest = np.linalg.norm(edges, axis=1).max()
    return longest > 0.1 and twice_area > 0.1 * longest**2


@st.composite
def triangle_pairs(draw):
    """Two well-shaped triangles, often crossing, at unit or kilometre scale, sometimes at UTM offsets."""
    t1 = draw(arrays(np.float64, (3, 3), elements=coordinates))
    t2 = draw(arrays(np.float64, (3, 3), elements=coordinates))
    assume(well_shaped(t1) and well_shaped(t2))
    if draw(st.booleans()):  # put t2's centroid on t1, so that they usually cross
        w = draw(arrays(np.float64, 3, elements=weights))
        t2 = t2 - t2.mean(axis=0) + (w / w.sum()) @ t1
    scale = draw(st.sampled_from([1.0, 1e3]))
    offset = OFFSET if scale > 1 and draw(st.booleans()) else np.zeros(3)
    return t1 * scale + offset, t2 * scale + offset, scale, offset


def nearly_coplanar(t1, t2, tol):
    def distances(t, plane):
        normal = np.cross(plane[1] - plane[0], plane[2] - plane[0])
        return np.abs((t - plane[0]) @ (normal / np.linalg.norm(normal)))

    return (distances(t1, t2) <= 2 * tol).all() or (distances(t2, t1) <= 2 * tol).all()


def length(segment):
    return 0.0 if segment is None else float(np.linalg.norm(segment[1] - segment[0]))


@settings(max_examples=300, deadline=None, database=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(triangle_pairs())
def test_segment_of_a_triangle_pair_matches_a_brute_force_reference(case):
    t1, t2, scale, offset = case
    # The kernel's contract is for transversal pairs: for planes at angle theta an
    # end point is only defined to about tol / sin(theta) (see intersect.py), so
    # pairs within a milliradian of parallel are left to the coplanar handling.
    n1, n2 = (np.cross(t[1] - t[0], t[2] - t[0]) for t in (t1, t2))
    assume(np.linalg.norm(np.cross(n1, n2)) > 1e-3 * np.linalg.norm(n1) * np.linalg.norm(n2))
    tol = 1e-10 * diagonal(t1, t2)
    accuracy = 1e-9 * scale
    faces = np.array([[0, 1, 2]])
    segments, pairs = intersect_meshes(t1, faces, t2, faces, tol=tol)
    local1, local2 = t1 - offset, t2 - offset
    # the intersection is only defined up to tol: bracket it between a shrunk and a grown t2
    tight = reference_segment(local1, local2, -accuracy)
    loose = reference_segment(local1, local2, accuracy)
    assert len(segments) <= 1
    event("segment" if len(segments) else "no segment")
    if len(segments):
        np.testing.assert_array_equal(pairs, [[0, 0]])
        ends = segments[0] - offset
        assert distance_to_triangle(ends, local1).max() <= accuracy
        assert distance_to_triangle(ends, local2).max() <= accuracy
        assert length(tight) - accuracy <= length(ends) <= length(loose) + accuracy
        exact = reference_segment(local1, local2, 0.0)
        if length(loose) - length(tight) <= accuracy and exact is not None:
            assert min(np.abs(ends - exact).max(), np.abs(ends[::-1] - exact).max()) <= accuracy
    elif not nearly_coplanar(local1, local2, tol):
        assert length(tight) <= tol + accuracy


# --------------------------------------------------------------------------- self_intersections


def test_clean_sphere_has_no_self_intersections():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    pairs = self_intersections(sphere.vertices, sphere.faces, tol=1e-10)
    assert pairs.shape == (0, 2) and pairs.dtype == np.int64


def test_sphere_and_shifted_copy_intersect_across_copies_only():
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=2.0)
    n_vertices, n_faces = len(sphere.vertices), len(sphere.faces)
    vertices = np.vstack([sphere.vertices, sphere.vertices + [1.0, 0.0, 0.0]])
    faces = np.vstack([sphere.faces, sphere.faces + n_vertices])
    pairs = self_intersections(vertices, faces, tol=1e-10)
    assert len(pairs) > 0
    assert (pairs[:, 0] < n_faces).all() and (pairs[:, 1] >= n_faces).all()
    segments, _ = intersect_meshes(sphere.vertices, sphere.faces, vertices[n_vertices:], sphere.faces, tol=1e-10)
    assert len(pairs) == len(segments)


def test_overlapping_coplanar_faces_count_but_touching_ones_do_not():
    base = [[0, 0, 0], [2, 0, 0], [0, 2, 0]]
    shifted = [[0.5, 0.5, 0], [2.5, 0.5, 0], [0.5, 2.5, 0]]
    beside = [[2, 0, 0], [0, 2, 0], [2, 2, 0]]  # meets base along an edge, through duplicated vertices
    vertices = np.array(base + shifted + beside, dtype=float)
    overlapping, touching = np.array([[0, 1, 2], [3, 4, 5]]), np.array([[0, 1, 2], [6, 8, 7]])
    np.testing.assert_array_equal(self_intersections(vertices, overlapping, tol=1e-10), [[0, 1]])
    assert len(self_intersections(vertices, touching, tol=1e-10)) == 0


# --------------------------------------------------------------------------- chain_segments

SQUARE = np.array(
    [[[0, 0, 0], [1, 0, 0]], [[1, 0, 0], [1, 1, 0]], [[1, 1, 0], [0, 1, 0]], [[0, 1, 0], [0, 0, 0]]], dtype=float
)


def test_square_is_one_closed_loop_without_repeated_point():
    (points, closed), = chain_segments(SQUARE, tol=1e-9)
    assert closed and len(points) == 4
    np.testing.assert_array_equal(points[0], [0, 0, 0])


def test_welding_removes_noise_zero_length_and_duplicate_segments():
    rng = np.random.default_rng(7)
    noisy = SQUARE + rng.uniform(-1e-11, 1e-11, SQUARE.shape)
    extra = np.array([[[1, 0, 0], [1, 0, 1e-12]], SQUARE[1][::-1]])
    segments = np.concatenate([noisy, extra, noisy[:2]])
    (points, closed), = chain_segments(segments, tol=1e-9)
    assert closed and len(points) == 4
    np.testing.assert_allclose(points, [[0, 0, 0], [0, 1, 0], [1, 1, 0], [1, 0, 0]], atol=1e-10)


def test_three_segments_meeting_at_a_node_give_three_polylines_sharing_it():
    node = np.array([0.5, 0.5, 0.5])
    tips = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    segments = np.stack([np.broadcast_to(node, tips.shape) + [[1e-12, 0, 0], [0, -1e-12, 0], [0, 0, 0]], tips], axis=1)
    polylines = chain_segments(segments, tol=1e-9)
    assert len(polylines) == 3 and not any(closed for _, closed in polylines)
    ends = np.array([points[[0, -1]] for points, _ in polylines])
    shared = ends[np.isclose(ends, node, atol=1e-9).all(axis=2)]
    assert len(shared) == 3 and (shared == shared[0]).all()


def test_branches_of_several_segments_end_at_the_branch_point():
    # a Y: a two-segment stem into the node at the origin, two one-segment arms out of it
    stem = [[[0, -2, 0], [0, -1, 0]], [[0, -1, 0], [0, 0, 0]]]
    arms = [[[0, 0, 0], [1, 1, 0]], [[0, 0, 0], [-1, 1, 0]]]
    segments = np.array(stem + arms, dtype=float)
    polylines = chain_segments(segments, tol=1e-9)
    assert sorted(len(points) for points, _ in polylines) == [2, 2, 3]
    assert all((points[[0, -1]] == 0).all(axis=1).any() for points, _ in polylines)


def test_chaining_depends_only_on_the_set_of_segments():
    va, fa, vb, fb = wavy_and_plane()
    tol = 1e-10 * diagonal(va, vb)
    segments, _ = intersect_meshes(va, fa, vb, fb, tol=tol)
    rng = np.random.default_rng(3)
    shuffled = segments[rng.permutation(len(segments))]
    flip = rng.random(len(segments)) < 0.5
    shuffled[flip] = shuffled[flip][:, ::-1]
    expected = chain_segments(segments, tol=tol)
    result = chain_segments(shuffled, tol=tol)
    assert len(result) == len(expected)
    for (points, closed), (points_expected, closed_expected) in zip(result, expected):
        assert closed == closed_expected
        np.testing.assert_array_equal(points, points_expected)


def test_chaining_nothing_gives_nothing():
    assert chain_segments(np.empty((0, 2, 3)), tol=1e-9) == []


def test_bad_segments_are_rejected():
    with pytest.raises(InputError, match=r"shape \(k, 2, 3\)"):
        chain_segments(np.zeros((4, 3)), tol=1e-9)
