"""Neighbourhoods of a cloud on a surface: k-NN, tangent frames, the pruned surface graph, oriented normals."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import UTM, grid_points, plane_cloud, plane_normal, sphere_cap
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.geometry.neighbors import (
    SurfaceGraph,
    chord_tilt,
    neighbourhood,
    orient_normals,
    surface_graph,
    tangent_offsets,
)


def _dots(a, b):
    return np.einsum("nd,nd->n", a, b)


# --- neighbourhood -------------------------------------------------------------------------------


@pytest.mark.parametrize("offset", [np.zeros(3), np.asarray(UTM)])
def test_on_a_plane_normals_are_the_plane_normal_and_tangents_orthonormal(offset):
    points = plane_cloud(400, seed=3) + offset
    hood = neighbourhood(points)
    n = plane_normal()
    assert np.abs(np.abs(hood.normals @ n) - 1).max() < 1e-12
    t1, t2 = hood.tangents[:, 0], hood.tangents[:, 1]
    for u in (t1, t2, hood.normals):
        assert np.abs(np.linalg.norm(u, axis=1) - 1).max() < 1e-12
    assert np.abs(_dots(t1, t2)).max() < 1e-12
    assert np.abs(t1 @ n).max() < 1e-12 and np.abs(t2 @ n).max() < 1e-12
    assert np.abs(np.cross(t1, t2) - hood.normals).max() < 1e-12  # right-handed, as documented


def test_neighbours_are_sorted_exclude_the_point_itself_and_have_true_distances():
    points = plane_cloud(300, seed=1)
    hood = neighbourhood(points, k=7)
    assert hood.indices.shape == (300, 7) and hood.indices.dtype == np.int64
    assert not np.any(hood.indices == np.arange(300)[:, None])
    assert np.all(np.diff(hood.distances, axis=1) >= 0)
    true = np.linalg.norm(points[hood.indices] - points[:, None], axis=2)
    assert hood.distances == pytest.approx(true, rel=1e-12)
    # The k nearest: nothing outside the list is closer than the last one in it.
    all_d = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(all_d, np.inf)
    assert np.sort(all_d, axis=1)[:, :7] == pytest.approx(hood.distances, rel=1e-12)
    assert hood.spacing == float(np.median(hood.distances[:, 0]))


def test_k_is_capped_at_the_other_points():
    points = plane_cloud(6, seed=2)
    assert neighbourhood(points, k=20).indices.shape == (6, 5)


def test_spacing_and_sampling_on_a_grid():
    points = np.column_stack([grid_points(20, 20, spacing=3.0), np.zeros(400)])
    hood = neighbourhood(points)
    assert hood.spacing == 3.0
    # The 10th neighbour of an interior grid node is at 2 spacings (4 at 1, 4 at sqrt 2, then 4 at 2), and most
    # nodes are interior: sampling = sqrt(pi / 10.5) * 2 * spacing, within 10 % of the spacing.
    assert hood.sampling == pytest.approx(np.sqrt(np.pi / 10.5) * 2 * 3.0, rel=1e-12)
    assert hood.sampling == pytest.approx(hood.spacing, rel=0.1)


def test_sampling_of_random_points_is_the_square_root_of_the_area_per_point():
    points = plane_cloud(2000, seed=4)  # over 1000 x 1000 (times the plane's slope factor)
    hood = neighbourhood(points)
    area = 1000.0 * 1000.0 / plane_normal()[2]
    assert hood.sampling == pytest.approx(np.sqrt(area / 2000), rel=0.05)
    assert 1.7 < hood.sampling / hood.spacing < 2.5  # "about twice spacing"


def test_tangent_offsets_of_a_plane_keep_the_distances():
    points = plane_cloud(200, seed=5)
    hood = neighbourhood(points)
    offsets = tangent_offsets(points, hood)
    assert offsets.shape == (200, hood.indices.shape[1], 2)
    assert np.linalg.norm(offsets, axis=2) == pytest.approx(hood.distances, rel=1e-9)


def test_normals_on_a_sphere_cap_are_radial():
    points = sphere_cap(800, 1.0, seed=1)
    hood = neighbourhood(points)
    radial = points / np.linalg.norm(points, axis=1, keepdims=True)
    # A 10-neighbour PCA frame on a sphere of radius 1000 sampled every ~60: measured worst 5.8 degrees.
    assert np.degrees(np.arccos(np.abs(_dots(hood.normals, radial)).min())) < 8.0


# --- chord_tilt ----------------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(st.floats(0.01, 1e4), st.floats(-np.pi, np.pi), st.floats(0.01, 0.49 * np.pi), st.booleans(), st.booleans())
def test_chords_of_a_circle_have_zero_tilt_whatever_the_curvature_and_normal_signs(radius, a, arc, flip_a, flip_b):
    b = a + arc  # less than a quarter circle apart: the end normals are less than 90 degrees apart
    pa, pb = radius * np.array([np.cos(a), np.sin(a), 0.0]), radius * np.array([np.cos(b), np.sin(b), 0.0])
    na = np.array([np.cos(a), np.sin(a), 0.0]) * (-1 if flip_a else 1)
    nb = np.array([np.cos(b), np.sin(b), 0.0]) * (-1 if flip_b else 1)
    unit = (pb - pa) / np.linalg.norm(pb - pa)
    assert chord_tilt(unit[None], na[None], nb[None])[0] == pytest.approx(0.0, abs=1e-9)


def test_a_chord_over_more_than_a_quarter_circle_looks_like_a_cross_limb_edge():
    # Normals without sign: ones more than 90 degrees apart are taken as nearly parallel (one flipped), so the
    # bisector runs along the chord. surface_graph's normal rule (75 degrees) removes such edges anyway.
    a, b = 0.0, 2.0
    pa, pb = np.array([np.cos(a), np.sin(a), 0.0]), np.array([np.cos(b), np.sin(b), 0.0])
    unit = (pb - pa) / np.linalg.norm(pb - pa)
    assert chord_tilt(unit[None], pa[None], pb[None])[0] == pytest.approx(1.0, abs=1e-12)


def test_a_chord_along_parallel_normals_has_tilt_one():
    up = np.array([[0.0, 0.0, 1.0]])
    assert chord_tilt(up, up, -up)[0] == pytest.approx(1.0)
    slanted = np.array([[np.sqrt(0.5), 0.0, np.sqrt(0.5)]])
    assert chord_tilt(slanted, up, up)[0] == pytest.approx(np.sqrt(0.5))


# --- surface_graph: two parallel sheets closer than the neighbourhood ----------------------------

SHEET = 24  # nodes per side of each sheet, spacing 1


def _two_sheets(separation, seed=0):
    """Two jittered grids (spacing 1) at z = 0 and z = separation; returns points (2n, 3) and sheet ids."""
    rng = np.random.default_rng(seed)
    n = SHEET * SHEET
    lower = np.column_stack([grid_points(SHEET, SHEET) + rng.uniform(-0.1, 0.1, (n, 2)), np.zeros(n)])
    upper = np.column_stack([grid_points(SHEET, SHEET) + rng.uniform(-0.1, 0.1, (n, 2)), np.full(n, separation)])
    return np.vstack([lower, upper]), np.repeat([0, 1], n)


def _knn_cross_pairs(hood, sheet, k=10):
    src = np.repeat(np.arange(len(sheet)), k)
    dst = hood.indices[:, :k].ravel()
    return src, dst, sheet[src] != sheet[dst]


def test_with_exact_normals_every_cross_sheet_edge_is_pruned_by_the_tilt_rule():
    points, sheet = _two_sheets(1.5)
    hood = neighbourhood(points)
    up = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    exact = dataclasses.replace(hood, normals=up * np.where(np.arange(len(points)) % 3, 1.0, -1.0)[:, None])
    src, dst, cross = _knn_cross_pairs(hood, sheet)
    assert cross.mean() > 0.2  # the other sheet is well inside the 10-neighbourhood
    graph = surface_graph(points, exact)
    assert not np.any(sheet[graph.edges[:, 0]] != sheet[graph.edges[:, 1]])
    # In-plane chords have tilt 0 and parallel normals, cross ones tilt >= atan(1.5 / 1.33) > 40 degrees: the
    # tilt rule removes exactly the cross pairs, and nothing else is removed.
    assert graph.pruned == {"total": len(src), "normal": 0, "tilt": int(cross.sum()), "length": 0}
    chord = points[dst] - points[src]
    steep = np.abs(chord[:, 2]) / np.linalg.norm(chord, axis=1) > np.sin(np.radians(45.0))
    assert graph.aligned_fraction == pytest.approx(steep.mean(), abs=1e-15)
    assert graph.components(len(points))[0] == 2
    unpruned = surface_graph(points, exact, max_normal_angle=90.0, max_tilt=90.0, max_length=1e9)
    assert unpruned.components(len(points))[0] == 1


def test_with_estimated_normals_cross_sheet_edges_survive_only_at_the_sheets_free_edges():
    points, sheet = _two_sheets(1.8)
    hood = neighbourhood(points)
    _, _, cross = _knn_cross_pairs(hood, sheet)
    graph = surface_graph(points, hood)
    kept = graph.edges[sheet[graph.edges[:, 0]] != sheet[graph.edges[:, 1]]]
    xy = points[:, :2]
    border = np.min(np.column_stack([xy, SHEET - 1 - xy]), axis=1)
    # Measured on this seed: 1500 directed cross pairs in the 10-NN, 189 kept as edges, each with an end on the
    # outermost row, where the one-sided neighbourhood tilts the frame.
    assert cross.sum() > 1000
    assert 0 < len(kept) < 0.15 * cross.sum()
    assert np.all(border[kept].min(axis=1) < 0.5)
    # Two rows in, the second pass drops the other sheet from most frames: measured median 0, worst 20.5 degrees.
    angle = np.degrees(np.arccos(np.minimum(np.abs(hood.normals[border > 1.5, 2]), 1.0)))
    assert np.median(angle) < 1e-6 and angle.max() < 30.0


def test_edges_much_longer_than_the_local_spacing_are_pruned():
    # A 10 x 10 grid and, 20 spacings away, a small cluster of 7 points (a hexagon and its centre): each cluster
    # point's 10-NN are its 6 mates (median spacing ~1) and 4 grid points 20 away, far beyond 2.5 spacings.
    grid = np.column_stack([grid_points(10, 10), np.zeros(100)])
    angles = np.arange(6) * np.pi / 3
    cluster = np.vstack([[0.0, 0.0, 0.0], np.column_stack([np.cos(angles), np.sin(angles), np.zeros(6)])])
    points = np.vstack([grid, cluster + [4.5, 29.0, 0.0]])
    hood = neighbourhood(points)
    graph = surface_graph(points, hood)
    assert graph.pruned == {"total": 1070, "normal": 0, "tilt": 0, "length": 7 * 4}
    across = (graph.edges[:, 0] < 100) != (graph.edges[:, 1] < 100)
    assert not across.any()
    assert graph.components(107)[0] == 2
    assert surface_graph(points, hood, max_length=1e3).components(107)[0] == 1


def test_the_graph_matrix_is_symmetric_with_the_edge_lengths():
    points = plane_cloud(150, seed=6)
    graph = surface_graph(points, neighbourhood(points))
    assert isinstance(graph, SurfaceGraph)
    assert np.all(graph.edges[:, 0] < graph.edges[:, 1])
    assert len(np.unique(graph.edges, axis=0)) == len(graph.edges)
    m = graph.matrix(150)
    assert (m - m.T).nnz == 0
    i, j = graph.edges.T
    assert np.asarray(m[i, j]).ravel() == pytest.approx(np.linalg.norm(points[i] - points[j], axis=1), rel=1e-12)


# --- orient_normals ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cap():
    points = sphere_cap(800, 1.2, seed=2)
    hood = neighbourhood(points)
    return points, hood, surface_graph(points, hood)


def test_oriented_normals_on_a_sphere_cap_all_point_the_same_way(cap):
    points, hood, graph = cap
    radial = points / np.linalg.norm(points, axis=1, keepdims=True)
    signs = np.sign(_dots(hood.normals, radial))
    assert 0 < (signs > 0).sum() < len(points)  # PCA gives them arbitrary signs
    oriented = orient_normals(hood.normals, graph)
    side = np.sign(_dots(oriented, radial))
    assert abs(side.sum()) == len(points)
    assert np.array_equal(oriented[0], hood.normals[0])  # the root keeps its sign
    assert np.array_equal(np.abs(oriented), np.abs(hood.normals))  # only signs change


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_orientation_does_not_depend_on_the_input_signs(seed, cap):
    _, hood, graph = cap
    reference = orient_normals(hood.normals, graph)
    flips = np.random.default_rng(seed).choice([-1.0, 1.0], len(hood.normals))[:, None]
    oriented = orient_normals(hood.normals * flips, graph)
    relative = np.sign(_dots(oriented, reference))
    assert np.all(relative == relative[0])  # the same orientation, up to one global sign
    assert np.array_equal(np.abs(oriented), np.abs(reference))
    assert np.array_equal(oriented[0], hood.normals[0] * flips[0])


def test_a_component_cut_off_by_pruning_takes_the_orientation_of_its_neighbours(cap):
    points, hood, graph = cap
    radial = points / np.linalg.norm(points, axis=1, keepdims=True)
    outward = hood.normals * np.sign(_dots(hood.normals, radial))[:, None]
    # Cut a patch off the graph and turn its normals inwards.
    patch = np.linalg.norm(points - points[400], axis=1) < 250.0
    assert 10 < patch.sum() < 100
    keep = patch[graph.edges[:, 0]] == patch[graph.edges[:, 1]]
    cut = SurfaceGraph(graph.edges[keep], graph.lengths[keep], graph.pruned, graph.aligned_fraction)
    assert cut.components(len(points))[0] == 2
    given_ = np.where(patch[:, None], -outward, outward)
    # Without the neighbourhood each component keeps its root's sign: the patch stays inwards.
    alone = orient_normals(given_, cut)
    assert np.all(_dots(alone[patch], radial[patch]) < 0) and np.all(_dots(alone[~patch], radial[~patch]) > 0)
    # With it, the patch's points vote with their neighbours in the large component and flip as one.
    joined = orient_normals(given_, cut, hood)
    assert np.all(_dots(joined, radial) > 0)
