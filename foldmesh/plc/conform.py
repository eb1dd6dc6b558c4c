"""Constraint graphs of each surface, and clipping of the remeshed surfaces."""

from __future__ import annotations

import numpy as np

from foldmesh.plc.assemble import unique_rows

__all__ = ["surface_constraints"]


def surface_constraints(lines, surface: int, to_uv, outline_uv: np.ndarray, points=None):
    """The planar straight-line graph of one surface.

    Parameters
    ----------
    lines : list of Line
        All intersection lines; those of ``surface`` are used.
    surface : int
    to_uv : callable
        Maps (n, 3) points of the surface to its (n, 2) parameter plane.
    outline_uv : (k, 2) float
        The closed outer outline of the triangulated region.
    points : (q, 3) float, optional
        Isolated vertices the triangulation must contain (well crossings).

    Returns
    -------
    uv : (n, 2) float
        Vertices: the nodes of the lines, then the outline.
    xyz : (n, 3) float
        Model coordinates of the line nodes; NaN for outline vertices.
    segments : (s, 2) int
    """
    own = [line for line in lines if surface in line.pair]
    blocks, seg_blocks, offset = [], [], 0
    for line in own:
        n = len(line.points)
        idx = np.arange(n) + offset
        seg_blocks.append(np.column_stack([idx, np.roll(idx, -1)]) if line.closed else np.column_stack([idx[:-1], idx[1:]]))
        blocks.append(line.points)
        offset += n
    if points is not None and len(points):
        blocks.append(np.asarray(points, dtype=float))
    xyz = np.vstack(blocks) if blocks else np.zeros((0, 3))
    # Lines meet at triple points with identical coordinates: one vertex each.
    xyz, inverse = unique_rows(xyz)
    segments = inverse[np.vstack(seg_blocks)] if seg_blocks else np.zeros((0, 2), np.int64)
    segments = np.unique(np.sort(segments, axis=1), axis=0)
    segments = segments[segments[:, 0] != segments[:, 1]]
    m = len(outline_uv)
    ring = np.arange(m) + len(xyz)
    segments = np.vstack([segments, np.column_stack([ring, np.roll(ring, -1)])])
    uv = np.vstack([to_uv(xyz), outline_uv]) if len(xyz) else outline_uv
    xyz = np.vstack([xyz, np.full((m, 3), np.nan)])
    return uv, xyz, segments
