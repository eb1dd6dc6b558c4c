"""TetWild: compartments and facet markers recovered from an unfiltered background mesh."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.datatypes import PLC
from foldmesh.errors import MeshingError
from foldmesh.geometry.quality import tet_volumes
from foldmesh.volume import tetrahedralize_tetwild
from foldmesh.volume.tetwild import recover_regions

STEP = 0.1  # grid spacing of the synthetic background mesh


def _kuhn_grid(lo: float, hi: float, step: float):
    """A conforming tetrahedral mesh of the cube [lo, hi]^3: each grid cell cut into six tets along 0-7."""
    n = int(round((hi - lo) / step))
    axis = lo + step * np.arange(n + 1)
    points = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    i, j, k = (a.ravel() for a in np.meshgrid(*(np.arange(n),) * 3, indexing="ij"))
    corner = lambda di, dj, dk: ((i + di) * (n + 1) + (j + dj)) * (n + 1) + (k + dk)  # noqa: E731
    c = [corner(d & 1, (d >> 1) & 1, (d >> 2) & 1) for d in range(8)]
    paths = [(1, 3), (1, 5), (2, 3), (2, 6), (4, 5), (4, 6)]
    tets = np.concatenate([np.column_stack([c[0], c[a], c[a | b], c[7]]) for a, b in paths])
    return points, tets


def _square(x0, x1, y0, y1, z, step):
    """Triangles of the square [x0, x1] x [y0, y1] at height z, on the grid, shape (2 n^2, 3, 3)."""
    xs, ys = np.arange(x0, x1 - 1e-9, step), np.arange(y0, y1 - 1e-9, step)
    x, y = (a.ravel() for a in np.meshgrid(xs, ys, indexing="ij"))
    p = lambda dx, dy: np.column_stack([x + dx, y + dy, np.full_like(x, z)])  # noqa: E731
    return np.concatenate([np.stack([p(0, 0), p(step, 0), p(step, step)], 1),
                           np.stack([p(0, 0), p(step, step), p(0, step)], 1)])


def _split_cube_soup(step=STEP, flap=False):
    """The unit cube split at z = 0.3: walls marker 1, bottom/top 2, the split 3; optional flap 4 at z = 0.6."""
    parts = []
    for z, marker in ((0.0, 2), (1.0, 2)):
        parts.append((_square(0, 1, 0, 1, z, step), marker))
    parts.append((_square(0, 1, 0, 1, 0.3, step), 3))
    wall = _square(0, 1, 0, 1, 0.0, step)  # in the xy plane, rotated onto the four walls below
    for perm, value in (((2, 0, 1), 0.0), ((2, 0, 1), 1.0), ((0, 2, 1), 0.0), ((0, 2, 1), 1.0)):
        w = wall[..., perm].copy()
        axis = int(np.flatnonzero(np.array(perm) == 2)[0])
        w[..., axis] = value
        parts.append((w, 1))
    if flap:
        parts.append((_square(0.2, 0.8, 0.2, 0.8, 0.6, step), 4))
    tris = np.concatenate([t for t, _ in parts])
    markers = np.concatenate([np.full(len(t), m) for t, m in parts])
    vertices, index = np.unique(np.round(tris.reshape(-1, 3), 9), axis=0, return_inverse=True)
    return vertices, index.reshape(-1, 3), markers


def _area(out: dict, marker: int) -> float:
    p = out.points[out.faces[out.face_markers == marker]]
    return float(0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum())


@pytest.fixture(scope="module")
def grid():
    return _kuhn_grid(-0.2, 1.2, STEP)


def test_recovery_on_an_exact_background_mesh(grid):
    points, tets = grid
    vertices, triangles, markers = _split_cube_soup()
    out = recover_regions(points, tets, vertices, triangles, markers, distance=1e-6)
    vols = tet_volumes(out.points, out.tets)
    assert vols.min() > 0
    comps = out.attributes.astype(int)
    per = sorted(vols[comps == c].sum() for c in np.unique(comps))
    assert per == pytest.approx([0.3, 0.7], rel=1e-12)  # the outside of the cube is dropped
    # Every PLC triangle is a face of the mesh with its own marker: 4 walls x 200, 2 x 200, 200.
    assert np.bincount(out.face_markers).tolist() == [0, 800, 400, 200]
    assert _area(out, 3) == pytest.approx(1.0) and _area(out, 1) == pytest.approx(4.0)
    inner = out.face_markers == 3
    assert np.all(out.face_tets[inner] >= 0) and np.all(out.face_tets[~inner, 1] == -1)
    assert np.all(comps[out.face_tets[inner, 0]] != comps[out.face_tets[inner, 1]])


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_recovery_does_not_depend_on_tet_order_or_orientation(grid, seed):
    points, tets = grid
    rng = np.random.default_rng(seed)
    shuffled = tets[rng.permutation(len(tets))]
    flip = rng.random(len(tets)) < 0.5
    shuffled[flip] = shuffled[flip][:, [1, 0, 2, 3]]
    vertices, triangles, markers = _split_cube_soup()
    out = recover_regions(points, shuffled, vertices, triangles, markers, distance=1e-6)
    vols = tet_volumes(out.points, out.tets)
    comps = out.attributes.astype(int)
    assert vols.min() > 0
    assert sorted(vols[comps == c].sum() for c in np.unique(comps)) == pytest.approx([0.3, 0.7], rel=1e-12)
    assert np.bincount(out.face_markers).tolist() == [0, 800, 400, 200]


def test_a_gap_in_the_meshed_surface_is_a_leak(grid):
    # The PLC is closed, but the mesh misses part of the split (its nodes there are
    # lifted off it by more than the distance): the compartments run into each other.
    points, tets = grid
    points = points.copy()
    lift = (np.abs(points[:, 2] - 0.3) < 1e-9) & (np.linalg.norm(points[:, :2] - 0.5, axis=1) < 0.15)
    points[lift, 2] += 0.02
    with pytest.raises(MeshingError, match="same compartment on both sides"):
        recover_regions(points, tets, *_split_cube_soup(), distance=1e-6)


def test_a_surface_with_free_edges_may_lie_inside_one_compartment(grid):
    points, tets = grid
    out = recover_regions(points, tets, *_split_cube_soup(flap=True), distance=1e-6)
    flap = out.face_markers == 4
    assert flap.sum() == 72  # 6 x 6 grid squares, two triangles each
    comps = out.attributes.astype(int)
    assert np.all(comps[out.face_tets[flap, 0]] == comps[out.face_tets[flap, 1]])
    assert len(np.unique(comps)) == 2


@pytest.mark.parametrize("isolate", [True, False])
def test_fTetWild_meshes_the_split_cube(isolate):
    vertices, triangles, markers = _split_cube_soup(step=0.5)
    # Sharp box edges make fTetWild slow with a tight envelope; 0.5 % of the diagonal keeps this test short.
    envelope = 5e-3 * np.sqrt(3)
    out = tetrahedralize_tetwild(PLC(vertices, triangles, markers), edge_length=0.2, envelope=envelope,
                                 isolate=isolate)
    vols = tet_volumes(out.points, out.tets)
    assert vols.min() > 0
    comps = out.attributes.astype(int)
    per = sorted(vols[comps == c].sum() for c in np.unique(comps))
    # Each surface stays within the envelope: volumes are off by at most envelope x area.
    assert per == pytest.approx([0.3, 0.7], abs=envelope * 3.2)
    assert set(np.unique(out.face_markers).tolist()) == {1, 2, 3}
    for marker, area in ((1, 4.0), (2, 2.0), (3, 1.0)):
        assert _area(out, marker) == pytest.approx(area, rel=1e-2)
    assert not (Path.cwd() / "__tracked_surface.stl").exists()  # fTetWild's scratch file stays in the child's folder


def test_an_open_surface_alone_encloses_nothing():
    v = np.array([[0, 0, 0], [1, 0, 0.3], [0, 1, 0.6], [1, 1, 1.0]], float)
    with pytest.raises(MeshingError, match="no tetrahedron inside the PLC"):
        tetrahedralize_tetwild(PLC(v, np.array([[0, 1, 2], [1, 3, 2]]), np.array([1, 1])), edge_length=0.3,
                               envelope=5e-3)
