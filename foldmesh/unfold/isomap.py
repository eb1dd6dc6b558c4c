"""Geodesic unfolding of a folded surface: landmark Isomap on the pruned k-NN graph, refined as-rigid-as-possible.

1. The k-NN graph of the cloud without its cross-limb shortcuts
   (:func:`foldmesh.geometry.neighbors.surface_graph`: endpoint normals disagree,
   chords steep to the normals, edges much longer than the local spacing).
   It must be connected: a surface whose graph falls apart cannot be
   unfolded (:class:`~foldmesh.errors.UnfoldError`).
2. Geodesic distances by Dijkstra (``scipy.sparse.csgraph``) from
   :data:`LANDMARKS` landmarks chosen by farthest-point sampling in the
   graph metric, and landmark MDS (de Silva and Tenenbaum 2003): classical
   MDS of the landmarks, every other point placed by distance-based
   triangulation.  Memory and time grow like ``landmarks * n`` instead of
   ``n**2``.
3. The embedding is refined by a few local/global iterations of
   as-rigid-as-possible parameterization (Liu et al. 2008): each point's
   neighbourhood, in its tangent plane (lengthened to arc length where the
   normals turn, at a hinge), is rotated -- never mirrored -- onto the map,
   and the map is solved to agree with all of them (a sparse factorization
   up to :data:`DIRECT_LIMIT` points, Jacobi sweeps and a fitted scale
   above).  Graph distances zigzag, so raw Isomap is off by a spacing or so
   and locally jittered; after refinement a developable fold is unrolled
   isometrically and the map keeps the orientation of every neighbourhood.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, diags, identity
from scipy.sparse.csgraph import dijkstra
from scipy.sparse.linalg import splu

from foldmesh.errors import UnfoldError
from foldmesh.geometry.neighbors import Neighbourhood, SurfaceGraph, neighbourhood, orient_normals, surface_graph

__all__ = ["Unfolding", "isomap", "landmark_mds", "LANDMARKS", "GRAPH_NEIGHBOURS"]

log = logging.getLogger(__name__)

#: Number of landmarks (fewer for small clouds).
LANDMARKS = 100
#: Neighbours per point in the geodesic graph.
GRAPH_NEIGHBOURS = 10
#: As-rigid-as-possible iterations after landmark MDS.
REFINE_ITERATIONS = 8
#: Up to this many points the refinement factorizes its Laplacian; above, each iteration takes
#: JACOBI_SWEEPS Jacobi sweeps (local corrections only) and the map's scale is fitted at the end.
DIRECT_LIMIT = 30_000
JACOBI_SWEEPS = 20
#: The largest connected piece of the pruned graph must hold this share of the points; smaller pieces
#: (isolated outliers) are left out of the map.
MIN_CONNECTED = 0.99


@dataclass(frozen=True)
class Unfolding:
    """A 2D map of a surface cloud.

    Attributes
    ----------
    uv : (n, 2) float
        Map coordinates (model units; lengths along the surface are kept);
        NaN for points left out (``mapped`` False).
    mapped : (n,) bool
        Points in the connected surface graph; the others are outliers.
    normals : (n, 3) float
        Unit normals, oriented consistently; the map keeps their orientation
        (counter-clockwise in the map is counter-clockwise about the normal).
    graph : SurfaceGraph
        The pruned k-NN graph.
    landmarks : (l,) int64
    spacing : float
        Median nearest-neighbour distance of the cloud.
    stats : dict
        Timings (s) of each step, edge counts, and the refinement's
        relative residual (RMS misfit of the mapped neighbourhoods over
        the RMS edge length).
    """

    uv: np.ndarray
    mapped: np.ndarray
    normals: np.ndarray
    graph: SurfaceGraph
    landmarks: np.ndarray
    spacing: float
    stats: dict


def isomap(
    points,
    *,
    k: int = GRAPH_NEIGHBOURS,
    landmarks: int = LANDMARKS,
    refine: int = REFINE_ITERATIONS,
    max_normal_angle: float = 75.0,
    max_tilt: float = 40.0,
    max_length: float = 2.5,
    hood: Neighbourhood | None = None,
    name: str = "surface",
) -> Unfolding:
    """Unfold a surface cloud into the plane along its geodesics.

    Parameters
    ----------
    points : (n, 3) float
        Distinct points (merge duplicates first).
    k : int
        Neighbours per point in the graph.
    landmarks : int
        Sources of the geodesic distances.
    refine : int
        As-rigid-as-possible iterations (0: the landmark-MDS map as is).
    max_normal_angle, max_tilt, max_length : float
        Pruning of cross-limb edges, see :func:`foldmesh.geometry.neighbors.surface_graph`.
    hood : Neighbourhood, optional
        Of ``points`` with at least ``k`` neighbours, if computed already.
    name : str
        Surface name for messages.

    Returns
    -------
    Unfolding

    Raises
    ------
    UnfoldError
        Fewer than 10 points, or a pruned graph that falls apart.
    """
    points = np.asarray(points, dtype=float)
    n = len(points)
    if points.ndim != 2 or points.shape[1] != 3 or n < 10:
        raise UnfoldError(f"surface {name!r}: Isomap needs an (n, 3) cloud of at least 10 points, got shape "
                          f"{points.shape}")
    timings = {}
    start = time.perf_counter()
    hood = hood if hood is not None else neighbourhood(points, k=max(k, 10))
    graph = surface_graph(points, hood, k=k, max_normal_angle=max_normal_angle, max_tilt=max_tilt,
                          max_length=max_length)
    sub, mapped, edges, lengths = _main_component(graph, n, name)
    timings["graph_s"] = time.perf_counter() - start
    m = len(sub)
    matrix = coo_matrix((np.concatenate([lengths, lengths]), (np.concatenate([edges[:, 0], edges[:, 1]]),
                                                              np.concatenate([edges[:, 1], edges[:, 0]]))),
                        shape=(m, m)).tocsr()
    oriented = orient_normals(hood.normals, graph)

    start = time.perf_counter()
    chosen, geodesic = choose_landmarks(matrix, min(landmarks, m))
    timings["dijkstra_s"] = time.perf_counter() - start
    start = time.perf_counter()
    uv = landmark_mds(geodesic, chosen)
    timings["mds_s"] = time.perf_counter() - start
    del geodesic

    start = time.perf_counter()
    tangent, src, dst = _tangent_offsets(points[sub], oriented[sub], hood.tangents[sub, 0], edges)
    if np.mean(np.linalg.det(_fit_linear(uv, tangent, src, dst, m))) < 0:
        uv = uv * np.array([1.0, -1.0])  # MDS mirrors at random; the map keeps the normals' orientation
    uv, residual = _arap(uv, tangent, src, dst, m, refine)
    timings["refine_s"] = time.perf_counter() - start
    uv = _canonical(uv)
    full = np.full((n, 2), np.nan)
    full[sub] = uv
    stats = {**{k_: round(v, 4) for k_, v in timings.items()}, "points": n, "mapped": int(m),
             "landmarks": int(len(chosen)), "edges": int(len(edges)), "pruned": graph.pruned,
             "aligned_edge_fraction": graph.aligned_fraction, "residual": residual}
    log.debug("isomap %r: %s", name, stats)
    return Unfolding(full, mapped, oriented, graph, sub[chosen], hood.spacing, stats)


def _main_component(graph, n: int, name: str):
    """The largest connected piece of the surface graph: its point ids, mask, and edges/lengths in local ids.

    Raises
    ------
    UnfoldError
        The graph falls apart (the largest piece holds less than :data:`MIN_CONNECTED` of the points).
    """
    count, labels = graph.components(n)
    sizes = np.bincount(labels)
    main = int(np.argmax(sizes))
    if sizes[main] < MIN_CONNECTED * n:
        pruned = graph.pruned
        big = np.sort(sizes)[::-1][:4].tolist()
        raise UnfoldError(
            f"surface {name!r}: its neighbour graph falls apart into {count} pieces (largest {big} of {n} points) "
            f"after removing the cross-limb edges ({pruned['normal']} with disagreeing normals, {pruned['tilt']} "
            f"running along the normals, {pruned['length']} too long, of {pruned['total']}); "
            f"{100 * graph.aligned_fraction:.1f} % of neighbour edges run along the normal, so the limbs are "
            "about a neighbourhood apart or the data have wide gaps: sample the surface more densely than its "
            "limb separation, or split it at the hinge into separate surfaces"
        )
    mapped = labels == main
    sub = np.flatnonzero(mapped)
    if len(sub) < n:
        log.info("surface %r: %d isolated point(s) left out of the map", name, n - len(sub))
    # Work on the main component with local indices.
    local = np.full(n, -1, dtype=np.int64)
    local[sub] = np.arange(len(sub))
    keep = mapped[graph.edges[:, 0]] & mapped[graph.edges[:, 1]]
    edges = local[graph.edges[keep]]
    lengths = graph.lengths[keep]
    return sub, mapped, edges, lengths


def _tangent_offsets(p: np.ndarray, normals: np.ndarray, e1: np.ndarray, edges: np.ndarray):
    """Each directed graph edge as a 2D offset in its source point's tangent plane, corrected for hinge curvature.

    Returns
    -------
    tangent : (2e, 2) float
    src, dst : (2e,) int
        Source and destination of each directed edge.
    """
    e2 = np.cross(normals, e1)
    src = np.concatenate([edges[:, 0], edges[:, 1]])
    dst = np.concatenate([edges[:, 1], edges[:, 0]])
    offsets = p[dst] - p[src]
    tangent = np.column_stack([np.einsum("md,md->m", offsets, e1[src]), np.einsum("md,md->m", offsets, e2[src])])
    # Projected onto one end's tangent plane, a neighbour on a tight hinge
    # comes out short: by cos(theta / 2) where the normals turn by theta,
    # against the arc's theta / 2 / sin(theta / 2).  Lengthen the offsets by
    # that ratio, with theta above the noise of the normals (twice their
    # median turn; the projection is immune to it), so that a developable
    # fold unrolls to its true size, hinge included.
    turn = np.arccos(np.clip(np.einsum("md,md->m", normals[src], normals[dst]), -1.0, 1.0))
    half = 0.5 * np.sqrt(np.maximum(turn**2 - 4.0 * float(np.median(turn)) ** 2, 0.0))
    tangent *= np.where(half > 1e-8, half / np.maximum(np.sin(half) * np.cos(half), 1e-300), 1.0)[:, None]
    return tangent, src, dst


def choose_landmarks(matrix, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Farthest-point sampling in the graph metric; returns landmark indices (l,) and their distances (l, m)."""
    m = matrix.shape[0]
    # The matrix is symmetric: as a directed graph it is the same graph, and
    # scipy then skips converting it on every call.
    first = dijkstra(matrix, directed=True, indices=0)
    chosen = [int(np.argmax(first))]
    rows = []
    nearest = np.full(m, np.inf)
    for _ in range(count):  # one Dijkstra per landmark, as the distances are needed anyway
        row = dijkstra(matrix, directed=True, indices=chosen[-1])
        rows.append(row)
        nearest = np.minimum(nearest, row)
        if len(chosen) < count:
            chosen.append(int(np.argmax(nearest)))
    return np.array(chosen, dtype=np.int64), np.vstack(rows)


def landmark_mds(geodesic: np.ndarray, landmarks: np.ndarray) -> np.ndarray:
    """Landmark MDS to 2D (de Silva and Tenenbaum 2003).

    Parameters
    ----------
    geodesic : (l, m) float
        Distances from each landmark to every point.
    landmarks : (l,) int
        The landmarks' own indices among the ``m`` points.

    Returns
    -------
    (m, 2) float
    """
    squared = geodesic**2
    among = squared[:, landmarks]
    count = len(landmarks)
    centring = np.eye(count) - 1.0 / count
    gram = -0.5 * centring @ among @ centring
    values, vectors = np.linalg.eigh(gram)
    values, vectors = values[::-1][:2], vectors[:, ::-1][:, :2]
    if values[1] <= 0:
        raise UnfoldError("landmark MDS found fewer than two positive directions: the landmarks lie on a line; "
                          "the surface is too narrow to unfold")
    pseudo = vectors / np.sqrt(values)
    return -0.5 * (squared - among.mean(axis=1)[:, None]).T @ pseudo


def _fit_linear(uv, tangent, src, dst, m) -> np.ndarray:
    """Per point, the sum of outer products (map offset) x (tangent offset): (m, 2, 2)."""
    mapped = uv[dst] - uv[src]
    a = np.zeros((m, 2, 2))
    for r in range(2):
        for c in range(2):
            a[:, r, c] = np.bincount(src, mapped[:, r] * tangent[:, c], minlength=m)
    return a


def _arap(uv, tangent, src, dst, m, iterations: int) -> tuple[np.ndarray, float]:
    """Local/global as-rigid-as-possible refinement; returns the map and its relative residual."""
    adjacency = coo_matrix((np.ones(len(src)), (src, dst)), shape=(m, m)).tocsr()
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    # A tiny pull towards the previous map fixes the free translation.
    eps = 1e-8 * float(degree.mean())
    laplacian = (diags(degree) - adjacency + eps * identity(m)).tocsr()
    direct = m <= DIRECT_LIMIT
    if direct:
        factor = splu(laplacian.tocsc(), permc_spec="MMD_AT_PLUS_A")
        solve = lambda rhs, guess: factor.solve(rhs)  # noqa: E731
    else:
        # The landmark map is right at large scale; what the refinement fixes
        # is local jitter, which a few Jacobi sweeps of the same system remove.
        diagonal = laplacian.diagonal()

        def solve(rhs, guess):
            for _ in range(JACOBI_SWEEPS):
                guess = guess + (rhs - laplacian @ guess) / diagonal
            return guess
    scale = float(np.sqrt(np.mean(np.sum(tangent**2, axis=1))))
    residual = np.nan
    for _ in range(iterations):
        a = _fit_linear(uv, tangent, src, dst, m)
        angle = np.arctan2(a[:, 1, 0] - a[:, 0, 1], a[:, 0, 0] + a[:, 1, 1])  # best rotation, no mirror
        c, s = np.cos(angle)[src], np.sin(angle)[src]
        target = np.column_stack([c * tangent[:, 0] - s * tangent[:, 1], s * tangent[:, 0] + c * tangent[:, 1]])
        rhs = np.zeros((m, 2))
        for r in range(2):
            rhs[:, r] = 0.5 * (np.bincount(dst, target[:, r], minlength=m)
                               - np.bincount(src, target[:, r], minlength=m))
        uv = np.column_stack([solve(rhs[:, r] + eps * uv[:, r], uv[:, r]) for r in range(2)])
        if not direct:
            # Graph geodesics zigzag, so the landmark map is a little too large;
            # local sweeps cannot change that: fit the scale to the neighbourhoods.
            mapped = uv[dst] - uv[src]
            uv = uv * float(np.sum(mapped * target) / max(np.sum(mapped * mapped), 1e-300))
    if iterations:
        misfit = uv[dst] - uv[src] - target
        residual = float(np.sqrt(np.mean(np.sum(misfit**2, axis=1)))) / scale
    return uv, residual


def _canonical(uv: np.ndarray) -> np.ndarray:
    """Centre the map and turn it onto its principal axes (a rotation: orientation is kept)."""
    centred = uv - uv.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    if np.linalg.det(vt) < 0:
        vt[1] = -vt[1]
    return centred @ vt.T
