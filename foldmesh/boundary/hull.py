"""Boundary loops of 2D point sets: convex hull and alpha shape.

Both functions return indices into the input points, ordered
counter-clockwise and starting at the smallest index, so that the result is a
pure function of the point set (translating the points, e.g. to UTM
coordinates, gives the same indices).
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, Delaunay, QhullError, cKDTree

from foldmesh.errors import InputError, SurfaceError
from foldmesh.geometry.validate import as_points
from foldmesh.tol import Tolerance

__all__ = ["ALPHA_FACTOR", "convex_loop", "spacing", "alpha_loop"]

logger = logging.getLogger(__name__)

#: Default alpha of :func:`alpha_loop`, in multiples of the sampling length
#: ``sqrt(area per point)`` (see :func:`_density_spacing`; the grid step of
#: gridded data).  A triangle is kept when its circumradius is below alpha,
#: so bays wider than ``2 * alpha`` stay open.  In median nearest-neighbour
#: spacings (:func:`spacing`) this is 2.4 on a regular grid, 2.9 on a grid
#: jittered by 30 %, and 4.1 on uniformly random points: random clouds have a
#: much shorter nearest-neighbour distance for the same density, and a fixed
#: multiple of 2.5-3 of it cuts notches into their boundary.
ALPHA_FACTOR = 2.2


def _unique_rows(points: np.ndarray) -> np.ndarray:
    """Indices of the first occurrence of every distinct row, in input order."""
    _, first = np.unique(points, axis=0, return_index=True)
    return np.sort(first)


def _centred(points: np.ndarray) -> np.ndarray:
    """Points relative to their bounding-box centre (keeps precision at UTM offsets)."""
    return points - 0.5 * (points.min(axis=0) + points.max(axis=0))


def _require_plane_set(points: np.ndarray, n_given: int, tol: Tolerance, what: str) -> None:
    """Raise SurfaceError unless ``points`` (distinct, centred) span a plane."""
    if len(points) < 3:
        raise SurfaceError(
            f"{what} needs at least 3 distinct points, got {len(points)} distinct of {n_given} given; "
            "check that the surface data was read completely"
        )
    # Width across the principal direction: a relative, not absolute, test.
    centred = points - points.mean(axis=0)
    _, _, axes = np.linalg.svd(centred, full_matrices=False)
    width = float(np.ptp(centred @ axes[1]))
    if width <= tol.merge_distance:
        raise SurfaceError(
            f"{what} needs points spanning an area, but the {len(points)} distinct points are collinear "
            f"(width {width:.3g} across a length of {tol.scale:.3g}); a line has no 2D boundary: "
            "treat the data as a polyline, or check the projection plane"
        )


def _qhull_failure(what: str, n: int, exc: Exception) -> SurfaceError:
    first_line = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return SurfaceError(
        f"{what} of {n} points failed in Qhull ({first_line}); the points are nearly collinear or coincident: "
        "check the projection plane, or treat the data as a polyline"
    )


def _as_alpha(alpha) -> float:
    try:
        value = float(alpha)
    except (TypeError, ValueError) as exc:
        raise InputError(f"alpha must be a positive length, got {alpha!r}") from exc
    if not value > 0:
        raise InputError(f"alpha must be a positive length, got {alpha!r}; omit it to derive it from the point density")
    return value


def convex_loop(uv, *, tol: Tolerance | None = None) -> np.ndarray:
    """Convex hull of a 2D point set as an ordered loop.

    Parameters
    ----------
    uv : (n, 2) float
        Points.
    tol : Tolerance, optional
        Model tolerances; by default from the bounding box of ``uv``.

    Returns
    -------
    (k,) int64
        Indices into ``uv`` of the hull vertices, counter-clockwise, starting
        at the smallest index, the first not repeated at the end.

    Raises
    ------
    SurfaceError
        Fewer than 3 distinct points, or collinear points.
    """
    points = as_points(uv, "uv")
    tol = tol or Tolerance.from_points(points)
    keep = _unique_rows(points)
    centred = _centred(points[keep])
    _require_plane_set(centred, len(points), tol, "convex_loop")
    try:
        hull = ConvexHull(centred)
    except QhullError as exc:
        raise _qhull_failure("convex hull", len(points), exc) from exc
    # Qhull gives 2D hull vertices counter-clockwise.
    loop = keep[hull.vertices].astype(np.int64)
    return np.roll(loop, -int(np.argmin(loop)))


def spacing(uv) -> float:
    """Median nearest-neighbour distance of a point set.

    Exact duplicates are merged first, so that repeated points do not give a
    spacing of zero.

    Parameters
    ----------
    uv : (n, 2) or (n, 3) float
        Points.

    Returns
    -------
    float
        Median over the distinct points of the distance to the nearest other
        distinct point.

    Raises
    ------
    SurfaceError
        Fewer than 2 distinct points.
    """
    points = as_points(uv, "uv", dims=(2, 3))
    distinct = points[_unique_rows(points)]
    if len(distinct) < 2:
        raise SurfaceError(
            f"spacing needs at least 2 distinct points, got {len(distinct)} distinct of {len(points)} given"
        )
    distances, _ = cKDTree(_centred(distinct)).query(_centred(distinct), k=2)
    return float(np.median(distances[:, 1]))


def _circumradii(corners: np.ndarray, min_area: float) -> tuple[np.ndarray, np.ndarray]:
    """Signed areas and circumradii of triangles ``(m, 3, 2)``; degenerate ones get an infinite radius."""
    a = corners[:, 1] - corners[:, 0]
    b = corners[:, 2] - corners[:, 0]
    signed = 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    lengths = np.linalg.norm(corners - np.roll(corners, -1, axis=1), axis=2)
    area = np.abs(signed)
    radii = np.full(len(corners), np.inf)
    ok = area > min_area
    radii[ok] = lengths[ok].prod(axis=1) / (4.0 * area[ok])
    return signed, radii


def _density_spacing(areas: np.ndarray, min_area: float) -> float:
    """Sampling length ``sqrt(area per point)`` of a Delaunay triangulation.

    A triangulation of ``n`` points has about ``2 n`` triangles, so twice the
    median triangle area is the area per point; the median ignores the large
    triangles of bays and of the hull.
    """
    return float(np.sqrt(2.0 * np.median(areas[areas > min_area])))


def _components(n_nodes: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Connected-component label of each node of an undirected graph given by edges ``(i, j)``."""
    graph = coo_matrix((np.ones(len(i), dtype=np.int8), (i, j)), shape=(n_nodes, n_nodes))
    return connected_components(graph, directed=False)[1]


def _region(simplices_area: np.ndarray, neighbors: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Largest edge-connected component of ``keep`` with its holes filled.

    A hole is a set of triangles not edge-connected to the outside of the
    triangulation.  Filling them makes the region a topological disc: a vertex
    where the region touched itself would enclose such a hole, so the boundary
    is one simple loop without pinch vertices.
    """
    m = len(keep)
    owner = np.repeat(np.arange(m), 3)
    other = neighbors.ravel()
    inside = other >= 0
    both = inside & keep[owner] & keep[np.where(inside, other, 0)]
    labels = _components(m, owner[both], other[both])
    area = np.bincount(labels[keep], weights=simplices_area[keep], minlength=labels.max() + 1)
    region = keep & (labels == int(np.argmax(area)))

    # The complement, plus node m standing for everything outside the hull.
    free = ~region
    edge_free = free[owner] & (~inside | free[np.where(inside, other, 0)])
    target = np.where(inside, other, m)
    labels = _components(m + 1, owner[edge_free], target[edge_free])
    holes = free & (labels[:m] != labels[m])
    if holes.any():
        logger.debug("alpha_loop: filled %d hole triangles", int(holes.sum()))
    return region | holes


def _order_cycle(succ: np.ndarray) -> np.ndarray:
    """Order of the nodes of one cycle given by a successor array, starting at node 0.

    List ranking by pointer doubling (vectorised, ``log2(k)`` passes).  Raises
    if ``succ`` is not a single cycle through all nodes.
    """
    k = len(succ)
    nxt = succ.copy()
    last = int(np.flatnonzero(succ == 0)[0])
    nxt[last] = last
    dist = np.ones(k, dtype=np.int64)
    dist[last] = 0
    for _ in range(max(1, int(np.ceil(np.log2(k))) + 1)):
        dist = dist + dist[nxt]
        nxt = nxt[nxt]
    position = (k - 1) - dist
    if position.min() < 0 or np.bincount(position, minlength=k).max() != 1:
        raise SurfaceError(
            "alpha_loop: the boundary edges do not form one closed loop (internal error); "
            "use convex_loop, or report the point set"
        )
    order = np.empty(k, dtype=np.int64)
    order[position] = np.arange(k)
    return order


def alpha_loop(uv, *, alpha: float | None = None, tol: Tolerance | None = None) -> np.ndarray:
    """Concave boundary of a 2D point set by an alpha shape.

    The Delaunay triangles whose circumradius is below ``alpha`` are kept;
    of those, the largest edge-connected component (by area) with its holes
    filled is the region whose outer boundary is returned.  The region is
    then a topological disc, so the loop is simple: no pinch vertex, no
    crossing, each vertex once.

    Parameters
    ----------
    uv : (n, 2) float
        Points.
    alpha : float, optional
        Circumradius threshold, in model units.  By default
        :data:`ALPHA_FACTOR` (2.2) times ``sqrt(area per point)``, the area
        per point being twice the median Delaunay triangle area; that is 2.4
        to 2.9 median nearest-neighbour spacings (:func:`spacing`) on gridded
        data and 4.1 on uniformly random points.  Bays wider than
        ``2 * alpha`` (4.4 grid steps) are kept, and a convex shape, gridded
        or randomly sampled, stays convex.  Reflex corners are rounded off by
        up to about ``alpha / sqrt(2)``.  The default is never below twice
        the median circumradius, so it always keeps at least half of the
        triangles.  ``alpha=k * spacing(uv)`` gives the plain
        nearest-neighbour rule.
    tol : Tolerance, optional
        Model tolerances (collinearity and degenerate triangles); by default
        from the bounding box of ``uv``.

    Returns
    -------
    (k,) int64
        Indices into ``uv`` of the loop vertices, counter-clockwise, starting
        at the smallest index, the first not repeated at the end.  Of exact
        duplicate points only the first is used.

    Raises
    ------
    SurfaceError
        Fewer than 3 distinct points, collinear points, or a given ``alpha``
        so small that no triangle is kept.
    """
    points = as_points(uv, "uv")
    tol = tol or Tolerance.from_points(points)
    keep_rows = _unique_rows(points)
    centred = _centred(points[keep_rows])
    _require_plane_set(centred, len(points), tol, "alpha_loop")
    if alpha is not None:
        alpha = _as_alpha(alpha)
    try:
        triangulation = Delaunay(centred)
    except QhullError as exc:
        raise _qhull_failure("Delaunay triangulation", len(points), exc) from exc

    simplices = triangulation.simplices.astype(np.int64)
    signed, radii = _circumradii(centred[simplices], tol.min_area)
    if alpha is None:
        # The floor keeps at least half of the triangles where the density
        # estimate fails (a few points, clusters of slivers); it is below the
        # density term for any reasonably sampled cloud.
        density = _density_spacing(np.abs(signed), tol.min_area)
        alpha = max(ALPHA_FACTOR * density, 2.0 * float(np.median(radii)))
    keep = radii < alpha
    if not keep.any():
        raise SurfaceError(
            f"alpha_loop: alpha={alpha:.6g} keeps none of the {len(simplices)} Delaunay triangles of "
            f"{len(points)} points (median spacing {spacing(centred):.6g}, smallest circumradius "
            f"{radii.min():.6g}); pass a larger alpha, or omit it to derive it from the point density"
        )
    region = _region(np.abs(signed), triangulation.neighbors, keep)

    # Edge j of a triangle is opposite its vertex j; orient it so that the
    # region lies on its left, which makes the outer loop counter-clockwise.
    nbr = triangulation.neighbors
    boundary = region[:, None] & ((nbr < 0) | ~region[np.maximum(nbr, 0)])
    tri, local = np.nonzero(boundary)
    a = simplices[tri, (local + 1) % 3]
    b = simplices[tri, (local + 2) % 3]
    ccw = signed[tri] > 0
    src = np.where(ccw, a, b)
    dst = np.where(ccw, b, a)

    vertices, src_local = np.unique(src, return_inverse=True)
    if len(vertices) != len(src) or not np.array_equal(np.unique(dst), vertices):
        raise SurfaceError(
            "alpha_loop: the boundary has a pinch vertex (internal error); use convex_loop, or report the point set"
        )
    succ = np.empty(len(vertices), dtype=np.int64)
    succ[src_local] = np.searchsorted(vertices, dst)
    loop = keep_rows[vertices[_order_cycle(succ)]].astype(np.int64)
    logger.debug(
        "alpha_loop: %d points, alpha=%.6g, %d of %d triangles in the region, %d loop vertices",
        len(points), alpha, int(region.sum()), len(simplices), len(loop),
    )
    return loop
