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
from foldmesh.geometry.quality import signed_areas
from foldmesh.unfold.isomap import choose_landmarks, landmark_mds

__all__ = ["mesh_unfolding", "one_to_one_unfolding", "is_embedding", "orient_faces", "MESH_LANDMARKS",
           "MESH_ARAP_ITERATIONS", "INJECTIVE_ITERATIONS"]

#: Landmarks of the MDS step (fewer for small meshes).
MESH_LANDMARKS = 60
#: As-rigid-as-possible iterations.
MESH_ARAP_ITERATIONS = 12
#: Smallest cotangent weight, relative to the mean (keeps the Laplacian positive definite).
MIN_WEIGHT = 1e-3
#: As-rigid-as-possible steps of :func:`one_to_one_unfolding` (each kept only as far as the map stays one-to-one).
INJECTIVE_ITERATIONS = 60
#: Halvings of a step before :func:`one_to_one_unfolding` gives up improving the map.
LINE_SEARCH_HALVINGS = 10
#: Smallest triangle area in a one-to-one map, relative to the map's extent squared (a conditioning bound).
MIN_MAP_AREA = 1e-12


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
    signed = signed_areas(uv, lf)
    if np.sum(signed) < 0:
        uv[:, 1] *= -1.0  # MDS mirrors at random; the triangles must stay counter-clockwise
    # 2. As-rigid-as-possible refinement with cotangent weights.
    arap = _Arap(flat, lf, k)
    for _ in range(iterations):
        uv = arap.step(uv)
    out = np.full((n, 2), np.nan)
    out[used] = uv
    return out, faces


def one_to_one_unfolding(vertices, faces, *, iterations: int = INJECTIVE_ITERATIONS,
                         name: str = "surface") -> tuple[np.ndarray, np.ndarray]:
    """A 2D map of a triangulated disc that is one-to-one by construction, as rigid as that allows.

    For surfaces whose as-rigid-as-possible map (:func:`mesh_unfolding`)
    overlaps itself -- a listric fault whose tip curls over, a boundary flap
    whose angles add up to more than a full turn: no isometric map of those
    is one-to-one.  The map starts as a Tutte embedding (Floater's
    mean-value weights, positive for every triangle, with the boundary loop
    on a convex polygon: the convex hull of the as-rigid-as-possible map's
    boundary, by arc length), which is one-to-one (Floater 2003); then
    as-rigid-as-possible steps (free boundary) move it towards the isometric
    map, each step taken only as far (halving it up to
    :data:`LINE_SEARCH_HALVINGS` times) as the map stays an embedding
    (:func:`is_embedding`).

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        One connected, orientable, manifold piece with one boundary loop.
    iterations : int
    name : str

    Returns
    -------
    uv : (n, 2) float
        NaN for vertices used by no triangle.
    faces : (m, 3) int
        Consistently oriented; counter-clockwise in ``uv``.

    Raises
    ------
    UnfoldError
        The surface has holes (several boundary loops) or none, or degenerate triangles.
    """
    from foldmesh.boundary import mesh_loops

    vertices = np.asarray(vertices, dtype=float)
    start, faces = mesh_unfolding(vertices, faces, name=name)
    loops = mesh_loops(vertices, faces, name=name)
    if len(loops) != 1:
        raise UnfoldError(f"surface {name!r}: its as-rigid-as-possible map folds over, and a one-to-one map by "
                          f"construction needs a disc (one boundary loop; it has {len(loops)}); split it into pieces "
                          "without holes (one [[surface]] each)")
    used = np.unique(faces)
    local = np.full(len(vertices), -1, dtype=np.int64)
    local[used] = np.arange(len(used))
    lf, loop = local[faces], local[loops[0]]
    flat = _flat_triangles(vertices, faces)
    uv = _tutte(vertices[used], lf, loop, _convex_boundary(start[used], loop))
    arap = _Arap(flat, lf, len(used))
    for _ in range(iterations):
        target, step = arap.step(uv), 1.0
        for _ in range(LINE_SEARCH_HALVINGS):
            trial = uv + step * (target - uv)
            if is_embedding(trial, lf, loop):
                uv = trial
                break
            step *= 0.5
        else:
            break
    out = np.full((len(vertices), 2), np.nan)
    out[used] = uv
    return out, faces


def is_embedding(uv: np.ndarray, faces: np.ndarray, loop: np.ndarray) -> bool:
    """Whether a map of a disc is one-to-one: every triangle counter-clockwise and the boundary loop simple.

    A locally one-to-one map (no triangle flipped or degenerate) of a disc
    whose boundary polygon does not cross itself is one-to-one.
    """
    from foldmesh.geometry.segments import segment_crossings

    scale = float(np.ptp(uv, axis=0).max()) or 1.0
    if not np.all(signed_areas(uv, faces) > MIN_MAP_AREA * scale**2):
        return False
    ring = uv[loop]
    segments = np.stack([ring, np.roll(ring, -1, axis=0)], axis=1)
    hits = segment_crossings(segments, segments, eps=0.0)
    i, j = hits[:, 0].astype(np.int64), hits[:, 1].astype(np.int64)
    apart = np.minimum(np.abs(i - j), len(loop) - np.abs(i - j)) > 1
    return not np.any(apart)


def _convex_boundary(uv: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """The loop's vertices placed on the convex hull of their map positions, by arc length, counter-clockwise."""
    from scipy.spatial import ConvexHull

    ring = uv[loop]
    hull = ring[ConvexHull(ring).vertices]  # counter-clockwise
    edges = np.linalg.norm(np.roll(hull, -1, axis=0) - hull, axis=1)
    corner = np.concatenate([[0.0], np.cumsum(edges)])
    steps = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1)
    if 0.5 * np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1]) < 0:
        raise UnfoldError("the boundary loop runs clockwise in the map")  # pragma: no cover - mesh_loops orients it
    first = int(np.argmin(np.linalg.norm(ring - hull[0], axis=1)))
    order = np.roll(np.arange(len(ring)), -first)
    along = np.concatenate([[0.0], np.cumsum(steps[order][:-1])]) / steps.sum() * corner[-1]
    segment = np.minimum(np.searchsorted(corner, along, side="right") - 1, len(hull) - 1)
    t = (along - corner[segment]) / edges[segment]
    placed = np.empty_like(ring)
    placed[order] = hull[segment] + t[:, None] * (np.roll(hull, -1, axis=0)[segment] - hull[segment])
    return placed


def _tutte(vertices: np.ndarray, faces: np.ndarray, loop: np.ndarray, boundary_uv: np.ndarray) -> np.ndarray:
    """Tutte embedding with mean-value weights (Floater 2003): interior vertices solved, ``loop`` fixed."""
    k = len(vertices)
    rows, cols, weights = [], [], []
    for c in range(3):
        i, j, l = faces[:, c], faces[:, (c + 1) % 3], faces[:, (c + 2) % 3]
        eij, eil = vertices[j] - vertices[i], vertices[l] - vertices[i]
        lij, lil = np.linalg.norm(eij, axis=1), np.linalg.norm(eil, axis=1)
        angle = np.arccos(np.clip(np.einsum("md,md->m", eij, eil) / (lij * lil), -1.0, 1.0))
        half = np.tan(0.5 * angle)
        rows += [i, i]
        cols += [j, l]
        weights += [half / lij, half / lil]
    rows, cols, weights = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
    matrix = coo_matrix((weights, (rows, cols)), shape=(k, k)).tocsr()
    matrix.sum_duplicates()
    fixed = np.zeros(k, dtype=bool)
    fixed[loop] = True
    inner = np.flatnonzero(~fixed)
    uv = np.zeros((k, 2))
    uv[loop] = boundary_uv
    if len(inner):
        diagonal = np.asarray(matrix.sum(axis=1)).ravel()
        system = (coo_matrix((diagonal[inner], (np.arange(len(inner)), np.arange(len(inner)))),
                             shape=(len(inner), len(inner))) - matrix[inner][:, inner]).tocsc()
        rhs = matrix[inner][:, np.flatnonzero(fixed)] @ uv[fixed]
        uv[inner] = splu(system).solve(np.asarray(rhs))
    return uv


class _Arap:
    """The global step of as-rigid-as-possible (Liu et al. 2008) with cotangent weights, factorized once.

    Half-edge h = (i, j) of triangle t, opposite corner o: weight cot(angle at o).  The free translation is
    removed by pinning the first vertex.
    """

    def __init__(self, flat: np.ndarray, lf: np.ndarray, k: int):
        hi, hj, ho = (0, 1, 2), (1, 2, 0), (2, 0, 1)
        flat_i, flat_j, flat_o = flat[:, hi], flat[:, hj], flat[:, ho]  # (m, 3, 2)
        u_, v_ = flat_i - flat_o, flat_j - flat_o
        cross = u_[..., 0] * v_[..., 1] - u_[..., 1] * v_[..., 0]
        weight = np.einsum("mhd,mhd->mh", u_, v_) / np.abs(cross)
        self.weight = np.maximum(weight, MIN_WEIGHT * float(np.mean(np.abs(weight))))
        self.src, self.dst = lf[:, hi], lf[:, hj]  # (m, 3)
        self.x = flat_i - flat_j  # (m, 3, 2) flat edge vectors
        w = self.weight.ravel()
        s, d = self.src.ravel(), self.dst.ravel()
        lap = coo_matrix((np.concatenate([w, w, -w, -w]), (np.concatenate([s, d, s, d]),
                                                           np.concatenate([s, d, d, s]))), shape=(k, k)).tocsc()
        self.keep = np.arange(1, k)
        free = lap[self.keep]
        self.solve = splu(free[:, self.keep].tocsc())
        self.pinned = free[:, [0]].toarray()
        self.k = k

    def step(self, uv: np.ndarray) -> np.ndarray:
        """One local (best rotation per triangle) and global (sparse solve) step from the (k, 2) map ``uv``."""
        weight, x, k = self.weight, self.x, self.k
        s, d = self.src.ravel(), self.dst.ravel()
        mapped = uv[self.src] - uv[self.dst]  # (m, 3, 2)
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
        out = uv.copy()
        out[self.keep] = self.solve.solve(rhs[self.keep] - self.pinned * uv[0])
        return out
