"""Compile every numba kernel once, on tiny inputs of the types the pipeline passes.

numba compiles a kernel per argument types, on its first call; the pipeline
calls :func:`compile_kernels` when :func:`foldmesh.geometry.jit.kernels_cached`
says the on-disk cache misses one, so that the compilation happens in a stage
of its own ("compiling kernels (first run only)") and is written to the
cache for every later process.  ``python -m foldmesh.geometry.warmup`` does
the same from a shell (``./run.sh setup`` runs it after installing).
"""

from __future__ import annotations

import sys

import numpy as np

from foldmesh.geometry.intersect import chain_segments, intersect_meshes, self_intersections
from foldmesh.geometry.jit import KERNELS, kernels_cached
from foldmesh.geometry.locate import locate_points
from foldmesh.geometry.quality import tet_measures
from foldmesh.geometry.rbf import GlobalThinPlate, LocalThinPlate
from foldmesh.geometry.repair import (best_replacement, compass_search, replacement_score, signed_volumes, star_cavity,
                                      star_search, tet_scores)
from foldmesh.geometry.segments import segment_crossings, self_crossings

__all__ = ["compile_kernels"]


def _grid(n: int, z) -> tuple[np.ndarray, np.ndarray]:
    """An n x n vertex grid over the unit square, heights ``z(x, y)``, as (v, 3) float and (f, 3) int64."""
    x, y = np.meshgrid(np.linspace(0.0, 1.0, n), np.linspace(0.0, 1.0, n))
    vertices = np.column_stack([x.ravel(), y.ravel(), z(x.ravel(), y.ravel())])
    ids = np.arange(n * n).reshape(n, n)
    a, b, c, d = ids[:-1, :-1].ravel(), ids[:-1, 1:].ravel(), ids[1:, :-1].ravel(), ids[1:, 1:].ravel()
    faces = np.vstack([np.column_stack([a, b, d]), np.column_stack([a, d, c])]).astype(np.int64)
    return vertices, faces


def compile_kernels() -> int:
    """Run every kernel once (compiling and caching what is missing); returns the number of kernels."""
    flat = _grid(5, lambda x, y: 0.5 + 0.0 * x)
    tilted = _grid(5, lambda x, y: 0.2 + 0.6 * x)
    segments, _ = intersect_meshes(*flat, *tilted, tol=1e-9)
    chain_segments(segments, tol=1e-9)
    # A flat and a tilted sheet in one mesh: crossing and coplanar (shared-plane) pairs both occur.
    vertices = np.vstack([flat[0], tilted[0], flat[0] + [0.5, 0.0, 0.0]])
    faces = np.vstack([flat[1], tilted[1] + len(flat[0]), flat[1] + 2 * len(flat[0])])
    self_intersections(vertices, faces, tol=1e-9)
    square = np.array([[[0.0, 0.0], [1.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]]])
    segment_crossings(square, square[::-1], eps=1e-9)
    self_crossings(square, eps=1e-9)
    tet_measures(vertices, faces[:2, [0, 1, 2, 2]] + [0, 0, 0, 1])
    locate_points(np.eye(4, 3), np.array([[3, 0, 1, 2]]), np.array([[0.2, 0.2, 0.2]]))
    LocalThinPlate(flat[0][:, :2], tilted[0][:, 2], smoothing=0.0, neighbors=8)(flat[0][:3, :2] + 0.1)
    GlobalThinPlate(flat[0][:, :2], tilted[0][:, 2], smoothing=0.0)(flat[0][:3, :2] + 0.1)
    corner, tet, side = np.eye(4, 3), np.array([[3, 0, 1, 2]], dtype=np.int64), np.zeros(1, dtype=np.int64)
    tet_scores(corner, tet, min_dihedral=10.0, max_radius_edge=2.0)
    signed_volumes(corner, tet)
    replacement_score(corner, tet, tet.copy(), side, 10.0, 2.0)
    best_replacement(corner, tet, tet[None].copy(), side, 10.0, 2.0)
    star = np.vstack([corner, [[0.25, 0.25, 0.25]]])
    walls, free, inside = np.full((1, 4), -1, dtype=np.int64), np.zeros(5, dtype=bool), np.zeros(1, dtype=bool)
    star_cavity(star, tet, walls, free, 4, 1.0, 8, 10.0, 2.0, inside)
    steps = np.array([0.1, 0.03])
    star_search(star, tet, walls, free, 4, 1.0, 8, 10.0, 2.0, inside, star[4].copy(), -np.inf, 0.1, steps, 2)
    compass_search(star, np.vstack([tet, [[4, 1, 2, 3]]]), np.array([1], dtype=np.int64), 4, star[4].copy(), -np.inf,
                   0.1, steps, 2, 10.0, 2.0)
    return len(KERNELS)


if __name__ == "__main__":
    cached = kernels_cached()
    count = compile_kernels()
    print(f"foldmesh: {count} numba kernels {'already cached' if cached else 'compiled and cached'}")
    sys.exit(0)
