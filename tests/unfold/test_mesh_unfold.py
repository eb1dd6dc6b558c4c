"""mesh_unfolding: a triangulated developable fold unrolled into the plane, one-to-one, keeping its edge lengths;
orient_faces."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import UTM, signed_areas, unique_edges
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.datasets.folds import isoclinal_fold, recumbent_fold
from foldmesh.errors import SurfaceError, UnfoldError
from foldmesh.unfold.mesh_unfold import mesh_unfolding, orient_faces


def strip_mesh(fold, step):
    """A fold's sheet on a structured (s, y) grid: vertices (n, 3), faces (m, 3), and the grid (n, 2) of (s, y).

    Each grid cell's four corners share two profile points, so every cell is a planar rectangle: the triangulated
    sheet is exactly developable, whatever the profile's curvature.
    """
    s = np.linspace(0.0, fold.length, int(np.ceil(fold.length / step)) + 1)
    y = np.linspace(*fold.y_range, int(np.ceil(np.ptp(fold.y_range) / step)) + 1)
    ss, yy = np.meshgrid(s, y, indexing="ij")
    index = np.arange(ss.size).reshape(ss.shape)
    a, b, c, d = index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return fold.at(ss.ravel(), yy.ravel()), faces, (len(s), len(y))


def developed(vertices, shape):
    """The exact development of a strip_mesh: chord lengths along the profile, y across, shape (n, 2)."""
    ns, ny = shape
    grid = vertices.reshape(ns, ny, 3)
    chords = np.linalg.norm(np.diff(grid[:, 0, [0, 2]], axis=0), axis=1)
    u = np.concatenate([[0.0], np.cumsum(chords)])
    return np.column_stack([np.repeat(u, ny), grid[:, :, 1].ravel()])


def procrustes_residual(uv, target):
    """Largest distance between ``uv`` and ``target`` after the best rotation and translation (no mirror)."""
    a, b = uv - uv.mean(axis=0), target - target.mean(axis=0)
    u, _, vt = np.linalg.svd(a.T @ b)
    if np.linalg.det(u @ vt) < 0:
        u[:, -1] *= -1
    return float(np.linalg.norm(a @ (u @ vt) - b, axis=1).max())


def edge_stretch(vertices, uv, faces):
    edges = unique_edges(faces)
    l3 = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    l2 = np.linalg.norm(uv[edges[:, 0]] - uv[edges[:, 1]], axis=1)
    return np.abs(l2 / l3 - 1)


def covered_count(uv, faces, samples):
    """How many map triangles contain each of the (p, 2) sample points."""
    a, b, c = (uv[faces[:, k]] for k in range(3))
    def side(p, q, r):
        return (q[None, :, 0] - p[None, :, 0]) * (r[:, None, 1] - p[None, :, 1]) - \
            (q[None, :, 1] - p[None, :, 1]) * (r[:, None, 0] - p[None, :, 0])
    inside = (side(a, b, samples) >= 0) & (side(b, c, samples) >= 0) & (side(c, a, samples) >= 0)
    return inside.sum(axis=1)


FOLDS = {
    "isoclinal": isoclinal_fold(separation=120.0, limb=500.0, y_range=(0.0, 400.0)),
    "recumbent": recumbent_fold(limb=600.0, hinge=400.0, y_range=(0.0, 500.0)),
}


@pytest.fixture(scope="module", params=list(FOLDS))
def unrolled(request):
    vertices, faces, shape = strip_mesh(FOLDS[request.param], 40.0)
    vertices = vertices + np.asarray(UTM)
    uv, oriented = mesh_unfolding(vertices, faces, name=request.param)
    return vertices, faces, shape, uv, oriented


def test_a_developable_fold_keeps_its_edge_lengths(unrolled):
    vertices, _, _, uv, faces = unrolled
    # 12 as-rigid-as-possible iterations: measured worst 0.54 %, median 0.06 % on these folds.
    stretch = edge_stretch(vertices, uv, faces)
    assert stretch.max() < 0.01 and np.median(stretch) < 0.002
    areas_3d = 0.5 * np.linalg.norm(np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]],
                                             vertices[faces[:, 2]] - vertices[faces[:, 0]]), axis=1)
    assert signed_areas(uv, faces).sum() == pytest.approx(areas_3d.sum(), rel=1e-4)


def test_the_map_is_the_development_up_to_a_rigid_motion(unrolled):
    vertices, _, shape, uv, _ = unrolled
    target = developed(vertices, shape)
    size = float(np.ptp(target, axis=0).max())
    assert procrustes_residual(uv, target) < 0.005 * size  # measured 0.23 % of the strip's length


def test_the_map_is_one_to_one(unrolled):
    _, _, _, uv, faces = unrolled
    assert signed_areas(uv, faces).min() > 0  # every triangle counter-clockwise: nothing folds over
    rng = np.random.default_rng(0)
    samples = uv.min(axis=0) + rng.random((3000, 2)) * np.ptp(uv, axis=0)
    counts = covered_count(uv, faces, samples)
    assert counts.max() == 1 and counts.mean() > 0.5  # no point of the plane is covered twice


def test_more_iterations_bring_the_map_closer_to_an_isometry():
    vertices, faces, _ = strip_mesh(FOLDS["isoclinal"], 40.0)
    worst = [edge_stretch(vertices, *mesh_unfolding(vertices, faces, iterations=k)).max() for k in (0, 3, 12, 40)]
    # Landmark MDS alone is far off (measured 143 %); the iterations then converge (2.6 %, 0.42 %, 0.031 %).
    assert worst[0] > 0.5
    assert worst[1] > worst[2] > worst[3] and worst[3] < 1e-3


def test_unused_vertices_get_nan():
    vertices, faces, _ = strip_mesh(FOLDS["isoclinal"], 80.0)
    extra = np.vstack([vertices, [[1e4, 1e4, 1e4]]])
    uv, _ = mesh_unfolding(extra, faces)
    assert np.isnan(uv[-1]).all() and np.isfinite(uv[:-1]).all()


# The flat frame of the degenerate triangle divides by its zero normal before the check refuses it.
@pytest.mark.filterwarnings("ignore:invalid value encountered in divide:RuntimeWarning")
def test_a_degenerate_triangle_is_an_unfold_error_naming_the_surface():
    vertices, faces, _ = strip_mesh(FOLDS["isoclinal"], 80.0)
    vertices = vertices.copy()
    vertices[faces[0, 2]] = 0.5 * (vertices[faces[0, 0]] + vertices[faces[0, 1]])  # on the opposite edge
    with pytest.raises(UnfoldError, match=r"surface 'flat': 1 triangle\(s\) have zero area in 3D"):
        mesh_unfolding(vertices, faces, name="flat")


# --- orient_faces ----------------------------------------------------------------------------------


def _directed_edges_agree(faces):
    """Whether every interior edge is traversed once in each direction."""
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    _, counts = np.unique(directed, axis=0, return_counts=True)
    return counts.max() == 1


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_orient_faces_undoes_random_flips_keeping_the_first_triangle(seed):
    _, faces, _ = strip_mesh(FOLDS["isoclinal"], 80.0)
    flip = np.random.default_rng(seed).random(len(faces)) < 0.5
    shuffled = faces.copy()
    shuffled[flip] = shuffled[flip][:, ::-1]
    out = orient_faces(shuffled)
    assert _directed_edges_agree(out)
    assert np.array_equal(out[0], shuffled[0])
    assert np.array_equal(np.sort(out, axis=1), np.sort(faces, axis=1))  # the same triangles
    # All agree with the first: either all as generated or all reversed.
    same = np.all(out == faces, axis=1)
    assert same.all() or not same.any()


def test_a_moebius_strip_is_not_orientable():
    n = 24
    theta = 2 * np.pi * np.arange(n) / n
    ring = []
    for t in (-1.0, 1.0):
        r = 10 + 3 * t * np.cos(theta / 2)
        ring.append(np.column_stack([r * np.cos(theta), r * np.sin(theta), 3 * t * np.sin(theta / 2)]))
    vertices = np.vstack(ring)  # 0..n-1 one edge of the band, n..2n-1 the other
    faces = []
    for i in range(n):
        j = (i + 1) % n
        a, b = i, n + i
        c, d = (j, n + j) if j else (n + j, j)  # the half twist: the edges swap where the band closes
        faces += [[a, c, d], [a, d, b]]
    with pytest.raises(SurfaceError, match=r"surface 'band' is not orientable"):
        orient_faces(np.array(faces), name="band")
