"""Unfold a triangulated surface into the plane from its own connectivity.

A pre-triangulated surface needs no neighbour graph: its edges are the
graph.  :func:`mesh_unfolding`

1. orients the triangles consistently (pointer jumping over a spanning tree
   of the triangle adjacency graph, no loop over triangles);
2. places the vertices by landmark MDS (:func:`foldmesh.unfold.landmark_mds`)
   of Dijkstra distances along the mesh edges;
3. refines the map by as-rigid-as-possible iterations on the triangles
   (Liu et al. 2008): each triangle, laid flat isometrically, is rotated --
   never mirrored -- onto the map, and the map is solved (cotangent
   Laplacian, one sparse factorization) to agree with all of them.

A developable surface (a cylindrical fold) is unrolled isometrically; the
caller checks that the map is one-to-one
(:meth:`foldmesh.surface.SurfaceProjection.folds` on the map).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components
from scipy.sparse.linalg import splu

from foldmesh.errors import SurfaceError, UnfoldError
from foldmesh.unfold.isomap import choose_landmarks, landmark_mds

__all__ = ["mesh_unfolding", "orient_faces", "MESH_LANDMARKS", "MESH_ARAP_ITERATIONS"]

#: Landmarks of the MDS step (fewer for small meshes).
MESH_LANDMARKS = 60
#: As-rigid-as-possible iterations.
MESH_ARAP_ITERATIONS = 12
#: Smallest cotangent weight, relative to the mean (keeps the Laplacian positive definite).
MIN_WEIGHT = 1e-3


def _half_edges(faces: np.ndarray):
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    key = np.sort(directed, axis=1)
    n = int(faces.max()) + 1
    code = key[:, 0] * n + key[:, 1]
    order = np.argsort(code, kind="stable")
    pair = np.flatnonzero(code[order][1:] == code[order][:-1])
    return directed, order[pair], order[pair + 1]


def orient_faces(faces, *, name: str = "surface") -> np.ndarray:
    """The (m, 3) triangles reordered so that neighbours traverse their shared edge in opposite directions.

    The orientation of the first triangle of each connected piece is kept.

    Raises
    ------
    SurfaceError
        The surface is not orientable (a Moebius strip).
    """
    faces = np.asarray(faces, dtype=np.int64)
    m = len(faces)
    directed, first, second = _half_edges(faces)
    ta, tb = first // 3, second // 3
    # Same direction on the shared edge: the two triangles disagree.
    flip_edge = np.all(directed[first] == directed[second], axis=1)
    graph = coo_matrix((np.ones(2 * len(ta)), (np.concatenate([ta, tb]), np.concatenate([tb, ta]))),
                       shape=(m, m)).tocsr()
    _, labels = connected_components(graph, directed=False)
    parent = np.arange(m)
    for root in np.unique(labels, return_index=True)[1]:  # one BFS per connected piece (usually one)
        _, pred = breadth_first_order(graph, int(root), directed=False, return_predecessors=True)
        reached = pred >= 0
        parent[reached] = pred[reached]
    # Whether each triangle disagrees with its tree parent.
    lookup = coo_matrix((np.concatenate([flip_edge, flip_edge]).astype(np.int8) + 1,
                         (np.concatenate([ta, tb]), np.concatenate([tb, ta]))), shape=(m, m)).tocsr()
    parity = (np.asarray(lookup[np.arange(m), parent]).ravel() == 2) & (parent != np.arange(m))
    # Pointer jumping: parity with respect to the root of the tree.
    hop = parent.copy()
    for _ in range(int(np.ceil(np.log2(max(m, 2)))) + 1):
        parity = parity ^ parity[hop]
        hop = hop[hop]
    out = faces.copy()
    out[parity] = out[parity][:, ::-1]
    directed, first, second = _half_edges(out)
    bad = np.all(directed[first] == directed[second], axis=1)
    if np.any(bad):
        raise SurfaceError(f"surface {name!r} is not orientable ({int(bad.sum())} edges join triangles that cannot "
                           "be given one side); split it into orientable pieces")
    return out


def _flat_triangles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Each triangle laid flat isometrically, counter-clockwise: (m, 3, 2)."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    ab, ac = b - a, c - a
    e1 = ab / np.linalg.norm(ab, axis=1, keepdims=True)
    normal = np.cross(ab, ac)
    e2 = np.cross(normal / np.linalg.norm(normal, axis=1, keepdims=True), e1)
    flat = np.zeros((len(faces), 3, 2))
    flat[:, 1, 0] = np.linalg.norm(ab, axis=1)
    flat[:, 2, 0] = np.einsum("ij,ij->i", ac, e1)
    flat[:, 2, 1] = np.einsum("ij,ij->i", ac, e2)
    return flat


def mesh_unfolding(vertices, faces, *, landmarks: int = MESH_LANDMARKS, iterations: int = MESH_ARAP_ITERATIONS,
                   name: str = "surface") -> tuple[np.ndarray, np.ndarray]:
    """A 2D map of a triangulated surface (lengths along the surface kept where it is developable).

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        One connected, orientable, manifold piece without degenerate triangles.
    landmarks, iterations : int
        Landmark MDS sources; as-rigid-as-possible iterations.
    name : str
        Surface name for messages.

    Returns
    -------
    uv : (n, 2) float
        Map coordinates; every triangle of ``faces`` is counter-clockwise in
        them unless the map folds over there.  Vertices used by no triangle
        get NaN.
    faces : (m, 3) int
        The triangles, consistently oriented (:func:`orient_faces`).

    Raises
    ------
    UnfoldError
        Degenerate triangles (zero area in 3D).
    """
    vertices = np.asarray(vertices, dtype=float)
    faces = orient_faces(faces, name=name)
    n = len(vertices)
    used = np.unique(faces)
    flat = _flat_triangles(vertices, faces)
    area = 0.5 * (flat[:, 1, 0] * flat[:, 2, 1])
    if not np.all(np.isfinite(flat)) or np.any(area <= 0):
        bad = int(np.count_nonzero(~(area > 0)))
        raise UnfoldError(f"surface {name!r}: {bad} triangle(s) have zero area in 3D; remove degenerate triangles "
                          "before unfolding")
    # 1. Landmark MDS of edge-graph distances.
    edges = np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    length = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    local = np.full(n, -1, dtype=np.int64)
    local[used] = np.arange(len(used))
    e = local[edges]
    k = len(used)
    matrix = coo_matrix((np.concatenate([length, length]), (np.concatenate([e[:, 0], e[:, 1]]),
                                                            np.concatenate([e[:, 1], e[:, 0]]))), shape=(k, k)).tocsr()
    chosen, geodesic = choose_landmarks(matrix, min(landmarks, k))
    uv = landmark_mds(geodesic, chosen)
    lf = local[faces]
    signed = _signed(uv, lf)
    if np.sum(signed) < 0:
        uv[:, 1] *= -1.0  # MDS mirrors at random; the triangles must stay counter-clockwise
    # 2. As-rigid-as-possible refinement with cotangent weights.
    # Half-edge h = (i, j) of triangle t, opposite corner o: weight cot(angle at o).
    hi, hj, ho = (0, 1, 2), (1, 2, 0), (2, 0, 1)
    flat_i, flat_j, flat_o = flat[:, hi], flat[:, hj], flat[:, ho]  # (m, 3, 2)
    u_, v_ = flat_i - flat_o, flat_j - flat_o
    cross = u_[..., 0] * v_[..., 1] - u_[..., 1] * v_[..., 0]
    weight = np.einsum("mhd,mhd->mh", u_, v_) / np.abs(cross)
    weight = np.maximum(weight, MIN_WEIGHT * float(np.mean(np.abs(weight))))
    src, dst = lf[:, hi], lf[:, hj]  # (m, 3)
    x = flat_i - flat_j  # (m, 3, 2) flat edge vectors
    w = weight.ravel()
    s, d = src.ravel(), dst.ravel()
    lap = coo_matrix((np.concatenate([w, w, -w, -w]), (np.concatenate([s, d, s, d]), np.concatenate([s, d, d, s]))),
                     shape=(k, k)).tocsc()
    # The free translation: pin the first vertex.
    keep = np.arange(1, k)
    free = lap[keep]
    solve = splu(free[:, keep].tocsc())
    pinned = free[:, [0]].toarray()
    for _ in range(iterations):
        mapped = uv[src] - uv[dst]  # (m, 3, 2)
        cov = np.einsum("mh,mhr,mhc->mrc", weight, mapped, x)
        left, _, right = np.linalg.svd(cov)
        det = np.linalg.det(left @ right)
        left[det < 0, :, 1] *= -1.0
        rot = left @ right  # (m, 2, 2), proper rotations
        target = np.einsum("mrc,mhc->mhr", rot, x) * weight[..., None]  # weighted R x per half-edge
        rhs = np.zeros((k, 2))
        for c in range(2):
            rhs[:, c] = (np.bincount(s, target[..., c].ravel(), minlength=k)
                         - np.bincount(d, target[..., c].ravel(), minlength=k))
        uv[keep] = solve.solve(rhs[keep] - pinned * uv[0])
    out = np.full((n, 2), np.nan)
    out[used] = uv
    return out, faces


def _signed(uv: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = uv[faces[:, 0]], uv[faces[:, 1]], uv[faces[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
