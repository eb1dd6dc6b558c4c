"""Local neighbourhoods of a point cloud on a surface: k nearest neighbours, tangent frames, the surface graph.

Shared by the boundary stage (angular gap) and the unfold stage (Isomap).
Everything works on raw 3D clouds, with no projection: normals come from PCA
of each point's neighbours, are re-estimated from the neighbours near the
first tangent plane (so that a second limb a few spacings away does not tilt
them), and can be oriented consistently along the graph.

The surface graph is the k-nearest-neighbour graph without the edges that
cannot lie on the surface -- the cross-limb shortcuts of a fold:

- edges whose endpoint normals disagree (sign-invariant angle above
  ``max_normal_angle``),
- edges steep (above ``max_tilt``) to the plane normal to the bisector of
  their endpoint normals: a chord of a curved surface is perpendicular to
  that bisector however tight the curve, while an edge between two limbs
  runs along their normals,
- edges much longer than the local spacing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components, minimum_spanning_tree
from scipy.spatial import cKDTree

__all__ = ["Neighbourhood", "neighbourhood", "surface_graph", "SurfaceGraph", "orient_normals", "tangent_offsets",
           "chord_tilt"]

#: Neighbours per point for the tangent frames: few enough to follow a hinge a few spacings tight.
FRAME_NEIGHBOURS = 10
#: Neighbours within this angle of the first tangent plane are used to re-estimate it.
FRAME_TILT = 30.0


@dataclass(frozen=True)
class Neighbourhood:
    """The k nearest neighbours of every point and its tangent frame.

    Attributes
    ----------
    indices : (n, k) int64
        Neighbours of each point, nearest first, the point itself excluded.
    distances : (n, k) float
    normals : (n, 3) float
        Unit normals, not oriented (sign arbitrary).
    tangents : (n, 2, 3) float
        Two unit tangent directions; ``tangents[:, 0] x tangents[:, 1] == normals``.
    spacing : float
        Median nearest-neighbour distance.
    sampling : float
        Sampling length ``sqrt(area per point)``, from the median radius of
        the ``frame_k`` nearest neighbours; on uniformly random points it is
        about twice ``spacing``, on a grid equal to it.
    """

    indices: np.ndarray
    distances: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    spacing: float
    sampling: float


def _frames(points: np.ndarray, indices: np.ndarray, weights: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvectors of the (weighted) neighbour covariance: normals (n, 3) and tangents (n, 2, 3)."""
    nbr = points[indices]  # (n, k, 3)
    if weights is None:
        weights = np.ones(indices.shape)
    w = weights / np.maximum(weights.sum(axis=1, keepdims=True), 1e-300)
    mean = (w[:, None, :] @ nbr)[:, 0]
    centred = nbr - mean[:, None, :]
    cov = np.swapaxes(centred * w[..., None], 1, 2) @ centred
    _, vectors = np.linalg.eigh(cov)  # ascending eigenvalues; columns are eigenvectors
    normals = vectors[:, :, 0]
    e1 = vectors[:, :, 2]
    e2 = np.cross(normals, e1)
    return normals, np.stack([e1, e2], axis=1)


def neighbourhood(points: np.ndarray, *, k: int = FRAME_NEIGHBOURS, frame_k: int = FRAME_NEIGHBOURS,
                  tree: cKDTree | None = None) -> Neighbourhood:
    """k nearest neighbours and tangent frames of a cloud.

    Parameters
    ----------
    points : (n, 3) float
        Points; exact duplicates are harmless but add nothing.
    k : int
        Neighbours per point to keep (at most ``n - 1``).
    frame_k : int
        How many of the nearest of them make the tangent frame: a small
        neighbourhood follows a tight hinge, a large one averages noise.
    tree : cKDTree, optional
        A tree of ``points``, if one exists already.

    Returns
    -------
    Neighbourhood
    """
    points = np.asarray(points, dtype=float)
    k = int(min(k, len(points) - 1))
    tree = tree or cKDTree(points, balanced_tree=False, compact_nodes=False)
    distances, indices = tree.query(points, k=k + 1, workers=-1)
    distances, indices = distances[:, 1:], indices[:, 1:].astype(np.int64)
    with_self = np.column_stack([np.arange(len(points)), indices[:, : max(min(frame_k, k), 2)]])
    normals, tangents = _frames(points, with_self, None)
    # Second pass where some neighbours lie off the first tangent plane (on
    # another limb, offset along the normal): without them, they cannot tilt
    # the frame.
    offsets = points[with_self] - points[:, None, :]
    along = np.abs((offsets @ normals[:, :, None])[..., 0])
    near_plane = along <= np.tan(np.radians(FRAME_TILT)) * np.linalg.norm(offsets, axis=2) + 1e-12
    near_plane[:, 0] = True
    redo = np.flatnonzero(~near_plane.all(axis=1) & (near_plane.sum(axis=1) >= 4))
    if len(redo):
        normals[redo], tangents[redo] = _frames(points, with_self[redo], near_plane[redo].astype(float))
    spacing = float(np.median(distances[:, 0]))
    m = with_self.shape[1] - 1
    # m neighbours fill a disc of radius r_m: pi r_m^2 is about (m + 1/2) areas per point.
    sampling = float(np.sqrt(np.pi / (m + 0.5)) * np.median(distances[:, m - 1]))
    return Neighbourhood(indices, distances, normals, tangents, spacing, sampling)


def chord_tilt(units: np.ndarray, normals_a: np.ndarray, normals_b: np.ndarray) -> np.ndarray:
    """Sine of the angle between unit chords (m, 3) and the plane normal to the bisector of their end normals.

    Zero for any chord of a circle (or cylinder) whatever its curvature;
    one for a chord along parallel normals (across two limbs).  The normals'
    signs do not matter.
    """
    flip = np.where(np.einsum("md,md->m", normals_a, normals_b) < 0, -1.0, 1.0)
    bisector = normals_a + flip[:, None] * normals_b
    bisector /= np.maximum(np.linalg.norm(bisector, axis=1), 1e-300)[:, None]
    return np.abs(np.einsum("md,md->m", units, bisector))


def tangent_offsets(points: np.ndarray, hood: Neighbourhood, indices: np.ndarray | None = None) -> np.ndarray:
    """Offsets of each point's neighbours in its tangent frame, shape (n, k, 2)."""
    indices = hood.indices if indices is None else indices
    offsets = points[indices] - points[:, None, :]
    return offsets @ np.swapaxes(hood.tangents, 1, 2)


@dataclass(frozen=True)
class SurfaceGraph:
    """The pruned k-NN graph of a cloud on a surface.

    Attributes
    ----------
    edges : (m, 2) int64
        Undirected edges ``i < j``, unique.
    lengths : (m,) float
    pruned : dict
        Numbers of k-NN edges removed by each rule: ``normal``, ``tilt``,
        ``length``; and ``total`` edges before pruning.
    aligned_fraction : float
        Fraction of all k-NN edges that run closer to the normal than to the
        tangent plane (tilt above 45 degrees): a sign that limbs are within
        the neighbourhood size of each other.
    """

    edges: np.ndarray
    lengths: np.ndarray
    pruned: dict
    aligned_fraction: float

    def matrix(self, n: int):
        """Symmetric sparse matrix of the edge lengths, shape (n, n)."""
        i, j = self.edges[:, 0], self.edges[:, 1]
        w = np.maximum(self.lengths, 1e-300)
        return coo_matrix((np.concatenate([w, w]), (np.concatenate([i, j]), np.concatenate([j, i]))),
                          shape=(n, n)).tocsr()

    def components(self, n: int) -> tuple[int, np.ndarray]:
        """Number of connected components and the label of each of the ``n`` points."""
        return connected_components(self.matrix(n), directed=False)


def surface_graph(
    points: np.ndarray,
    hood: Neighbourhood,
    *,
    k: int = 10,
    max_normal_angle: float = 75.0,
    max_tilt: float = 40.0,
    max_length: float = 2.5,
) -> SurfaceGraph:
    """The k-NN graph of a surface cloud without its cross-limb shortcuts.

    Parameters
    ----------
    points : (n, 3) float
    hood : Neighbourhood
        Of ``points``, with at least ``k`` neighbours per point.
    k : int
        Neighbours per point in the graph.
    max_normal_angle : float
        Degrees; edges whose endpoint normals differ by more (ignoring their
        sign) are removed.
    max_tilt : float
        Degrees; edges that make a larger angle with the plane normal to the
        bisector of their endpoint normals (:func:`chord_tilt`) are removed.
    max_length : float
        Edges longer than this many local spacings (the median neighbour
        distance of the endpoint with the sparser neighbourhood) are removed.

    Returns
    -------
    SurfaceGraph
    """
    n = len(points)
    k = int(min(k, hood.indices.shape[1]))
    src = np.repeat(np.arange(n), k)
    dst = hood.indices[:, :k].ravel()
    vec = points[dst] - points[src]
    length = np.linalg.norm(vec, axis=1)
    unit = vec / np.maximum(length, 1e-300)[:, None]
    cos_normals = np.abs(np.einsum("md,md->m", hood.normals[src], hood.normals[dst]))
    sin_tilt = chord_tilt(unit, hood.normals[src], hood.normals[dst])
    local = np.median(hood.distances[:, :k], axis=1)
    bad_normal = cos_normals < np.cos(np.radians(max_normal_angle))
    bad_tilt = sin_tilt > np.sin(np.radians(max_tilt))
    bad_length = length > max_length * np.maximum(local[src], local[dst])
    aligned = float(np.mean(sin_tilt > np.sin(np.radians(45.0)))) if len(src) else 0.0
    keep = ~(bad_normal | bad_tilt | bad_length)
    lo, hi = np.minimum(src[keep], dst[keep]), np.maximum(src[keep], dst[keep])
    _, first = np.unique(lo * n + hi, return_index=True)
    pairs = np.column_stack([lo[first], hi[first]])
    pruned = {"total": int(len(src)), "normal": int(bad_normal.sum()), "tilt": int(bad_tilt.sum()),
              "length": int(bad_length.sum())}
    return SurfaceGraph(pairs.astype(np.int64), length[keep][first], pruned, aligned)


def orient_normals(normals: np.ndarray, graph: SurfaceGraph, hood: Neighbourhood | None = None) -> np.ndarray:
    """Flip normals so that neighbours along the graph agree.

    Hoppe's rule: propagate the orientation along a minimum spanning tree of
    the graph weighted by ``1 - |n_i . n_j|``, so that it crosses a hinge
    where the normals turn gradually.  Each component's root keeps its sign.
    With ``hood``, the points of the smaller components (cut off by the
    pruning, often a few points at an edge) then take the orientation of
    their nearest neighbours in the largest one.

    Parameters
    ----------
    normals : (n, 3) float
    graph : SurfaceGraph
    hood : Neighbourhood, optional
        Of the same points.

    Returns
    -------
    (n, 3) float
        Oriented copy.
    """
    n = len(normals)
    i, j = graph.edges[:, 0], graph.edges[:, 1]
    w = 1.0 - np.abs(np.einsum("md,md->m", normals[i], normals[j])) + 1e-9
    tree = minimum_spanning_tree(coo_matrix((w, (i, j)), shape=(n, n)).tocsr()).tocoo()
    _, labels = connected_components(tree, directed=False)
    roots = np.unique(labels, return_index=True)[1]
    # A virtual node n joins the root of every component, so that one
    # breadth-first pass orders the whole forest.
    rows = np.concatenate([tree.row, np.full(len(roots), n)])
    cols = np.concatenate([tree.col, roots])
    forest = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n + 1, n + 1)).tocsr()
    _, pred = breadth_first_order(forest, n, directed=False, return_predecessors=True)
    parent = np.append(pred[:n], n)
    parent[roots] = roots
    parent = parent[:n]
    sign = np.where(np.einsum("nd,nd->n", normals, normals[parent]) < 0, -1.0, 1.0)
    sign[roots] = 1.0
    # Sign relative to the root: product of the relative signs along the tree
    # path, by pointer doubling (log2(depth) vectorised passes).
    up = parent.copy()
    while True:
        done = bool(np.all(up[up] == up))
        sign = sign * sign[up]
        up = up[up]
        if done:
            break
    oriented = normals * sign[:, None]
    if hood is not None and len(roots) > 1:
        main = labels == np.argmax(np.bincount(labels))
        k = min(hood.indices.shape[1], FRAME_NEIGHBOURS)
        nbr = hood.indices[:, :k]
        vote = np.einsum("nd,nkd->nk", oriented, oriented[nbr]) * main[nbr]
        # Whole components flip together, by the sum of their points' votes.
        total = np.bincount(labels, np.where(main, 0.0, vote.sum(axis=1)), minlength=len(roots))
        flip = (total < 0)[labels] & ~main
        oriented[flip] = -oriented[flip]
    return oriented
