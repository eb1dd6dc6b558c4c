"""Does a 2D map of a surface cloud fold over?  Measures that need no ground truth.

The data points are triangulated in the map (Delaunay, without the long
triangles of its hull) and the triangles are lifted back onto the points'
own 3D coordinates.  If the map is one-to-one, that is a valid surface mesh:

- *flipped triangles*: every triangle is counter-clockwise in the map, so
  its 3D normal agrees with the consistently oriented point normals; where
  the map folds over, the triangles of one limb turn the other way;
- *long edges*: triangles short in the map whose lifted edges are much
  longer (more than three times, and more than three spacings) join points
  that are far apart on the surface -- two limbs stacked in the map;
- *self-intersections* of the lifted triangles;
- and, from the neighbour graph, the share of edges that run along the
  normal: limbs closer than the neighbourhood size.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay, QhullError

__all__ = ["map_measures", "FLIP_LIMIT", "LONG_LIMIT", "MEASURE_POINTS"]

#: A map folds over when more than this share of its triangles are flipped ...
FLIP_LIMIT = 0.005
#: ... or have long edges, or when any lifted triangles intersect.
LONG_LIMIT = 0.005
#: Larger clouds are measured on a seeded random subset of this size.
MEASURE_POINTS = 20_000


def map_measures(points, uv, normals, *, tol: float, aligned_fraction: float | None = None,
                 max_points: int = MEASURE_POINTS) -> dict:
    """Fold-over measures of a map of surface points.

    Parameters
    ----------
    points : (n, 3) float
        The cloud.
    uv : (n, 2) float
        Its map (a projection, or an unfolding).
    normals : (n, 3) float
        Unit normals oriented consistently over the surface
        (:func:`foldmesh.geometry.neighbors.orient_normals`).
    tol : float
        Absolute length tolerance of the self-intersection test.
    aligned_fraction : float, optional
        Share of neighbour edges along the normal, reported as is.
    max_points : int
        Above this many points a seeded random subset is measured.

    Returns
    -------
    dict
        ``triangles`` (measured), ``flipped_fraction``, ``long_edge_fraction``,
        ``self_intersections`` (pairs of lifted triangles),
        ``aligned_edge_fraction`` and ``injective`` (bool: no measure over its
        limit).
    """
    from foldmesh.geometry.intersect import self_intersections  # the kernel is shared, the stage is not

    points, uv, normals = (np.asarray(a, dtype=float) for a in (points, uv, normals))
    if len(points) > max_points:
        pick = np.sort(np.random.default_rng(0).choice(len(points), max_points, replace=False))
        points, uv, normals = points[pick], uv[pick], normals[pick]
    out = {"triangles": 0, "flipped_fraction": 0.0, "long_edge_fraction": 0.0, "self_intersections": 0,
           "aligned_edge_fraction": None if aligned_fraction is None else float(aligned_fraction)}
    try:
        simplices = Delaunay(uv - uv.mean(axis=0)).simplices.astype(np.int64)
    except QhullError:
        out["injective"] = False
        return out
    a, b, c = (uv[simplices[:, k]] for k in range(3))
    signed = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    simplices[signed < 0] = simplices[signed < 0][:, [0, 2, 1]]
    corners = uv[simplices]
    flat = np.linalg.norm(corners - np.roll(corners, -1, axis=1), axis=2)  # (t, 3) map edge lengths
    typical = float(np.median(flat))
    kept = flat.max(axis=1) <= 3.0 * typical  # drop the hull's long slivers and bays
    simplices, flat = simplices[kept], flat[kept]
    lifted = points[simplices]
    edges3d = np.linalg.norm(lifted - np.roll(lifted, -1, axis=1), axis=2)
    long_edge = np.any((edges3d > 3.0 * flat) & (edges3d > 3.0 * typical), axis=1)
    # Orientation only where the map triangle is well shaped (all angles above
    # about 15 degrees): a sliver's 3D normal is noise.
    e1, e2 = corners[kept][:, 1] - corners[kept][:, 0], corners[kept][:, 2] - corners[kept][:, 0]
    area2 = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    well = area2 >= 0.25 * flat.max(axis=1) ** 2 * np.sin(np.radians(15.0))
    normal3d = np.cross(lifted[:, 1] - lifted[:, 0], lifted[:, 2] - lifted[:, 0])
    agree = np.einsum("td,td->t", normal3d, normals[simplices].sum(axis=1))
    pos, neg = np.count_nonzero(well & (agree > 0)), np.count_nonzero(well & (agree < 0))
    crossing = self_intersections(points, simplices, tol=tol) if len(simplices) else np.zeros((0, 2))
    count = max(len(simplices), 1)
    out.update(triangles=int(len(simplices)), flipped_fraction=float(min(pos, neg) / max(pos + neg, 1)),
               long_edge_fraction=float(long_edge.sum() / count), self_intersections=int(len(crossing)))
    out["injective"] = bool(out["flipped_fraction"] <= FLIP_LIMIT and out["long_edge_fraction"] <= LONG_LIMIT
                            and out["self_intersections"] == 0)
    return out
