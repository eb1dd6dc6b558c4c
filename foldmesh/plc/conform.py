"""Stage 6: every surface remeshed so that it contains every intersection line and its boundary as edges.

:func:`conform_surfaces` triangulates each sheet in its parameter plane with
its lines (and well crossings) as constraints, lifts the result, keeps the
exact coordinates of the constraint nodes, and clips it to the domain and to
the kept side of its bounding faults.
"""

from __future__ import annotations

import numpy as np

from foldmesh import boundary
from foldmesh.model import Box
from foldmesh.plc.assemble import unique_rows
from foldmesh.plc.build import Network
from foldmesh.surface import kept_side, triangulate
from foldmesh.tol import Tolerance

__all__ = ["surface_constraints", "conform_surfaces", "conform_sheet", "kept_against"]


def conform_surfaces(sheets, network: Network, sides: dict, box: Box, *, min_angle: float,
                     tol: Tolerance, origin=(0.0, 0.0, 0.0)) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """Each sheet remeshed with its constraints and clipped: ``(vertices, triangles, marker)`` per sheet.

    Parameters
    ----------
    sheets : list
        Model surfaces then box faces, in marker order.
    network : Network
        From :func:`foldmesh.plc.build.build_network`.
    sides : dict
        Surface index -> bounding faults and sides (:func:`foldmesh.surface.fault_blocks`).
    box : Box
        The domain in local coordinates.
    min_angle : float
        Triangle's minimum angle, degrees.
    tol : Tolerance
    origin : (3,) float
        The local frame's origin in the user's frame (messages give places there).
    """
    corners = box.grown(tol.outline_reach * max(s.length for s in sheets)).corners
    pieces = []
    for k, sheet in enumerate(sheets):
        vertices, triangles = conform_sheet(sheet, k, network.lines, corners, min_angle=min_angle, tol=tol,
                                            points=network.wells.crossings.get(k), origin=origin)
        centroids = vertices[triangles].mean(axis=1)
        faults = [(j, sign) for j, sign in sides.get(k, []) if sheets[j].role != "horizon"]
        keep = box.contains(centroids, tol=tol.snap_distance) & kept_side(centroids, faults, sheets)
        for j, sign in sides.get(k, []):
            if sheets[j].role == "horizon":
                keep &= kept_against(vertices, triangles, sheets[j], sign, _line_edges(network.lines, k, j),
                                     within=keep, tol=tol)
        pieces.append((vertices, triangles[keep], sheet.marker))
    return pieces


def _line_edges(lines, a: int, b: int) -> list[np.ndarray]:
    """The (n, 3) node chains of the lines where sheets ``a`` and ``b`` meet."""
    return [np.vstack([line.points, line.points[:1]]) if line.closed else line.points
            for line in lines if set(line.pair) == {a, b}]


def kept_against(vertices: np.ndarray, triangles: np.ndarray, other, sign: float, chains, *, within=None,
                 tol: Tolerance) -> np.ndarray:
    """Which triangles of a surface that ends against the horizon ``other`` are kept: shape (t,) bool.

    The surface's triangulation contains the lines where it meets ``other``
    (``chains``, (n, 3) node chains) as edges.  They cut it into regions, and
    each region is kept whole or dropped whole, by the side of ``other`` its
    vertices lie on (area-weighted; ``sign`` is the kept side of
    ``other.offset``).  Two horizons meet at a small angle, so a triangle's
    centroid (off the smooth surface) can lie on the wrong side of the other
    near the line; a whole region cannot.  Regions are taken among the
    triangles ``within`` ((t,) bool, those inside the domain): the lines end
    a little past the walls, the triangulation reaches farther.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    if len(triangles) == 0:
        return np.zeros(0, dtype=bool)
    cut = set()
    if chains:
        nodes = np.vstack(chains)
        dist, index = cKDTree(vertices).query(nodes)
        index = np.where(dist <= tol.merge_distance, index, -1)
        start = 0
        for chain in chains:
            ids = index[start:start + len(chain)]
            start += len(chain)
            pairs = np.column_stack([ids[:-1], ids[1:]])
            pairs = np.sort(pairs[(pairs >= 0).all(axis=1)], axis=1)
            cut.update(map(tuple, pairs.tolist()))
    edges = np.sort(triangles[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1)
    owner = np.repeat(np.arange(len(triangles)), 3)
    keys, inverse = np.unique(edges, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    open_edge = np.array([tuple(e) not in cut for e in keys.tolist()]) if cut else np.ones(len(keys), bool)
    order = np.argsort(inverse, kind="stable")
    grouped, owners = inverse[order], owner[order]
    inner = np.ones(len(triangles), dtype=bool) if within is None else np.asarray(within, dtype=bool)
    same = (grouped[1:] == grouped[:-1]) & open_edge[grouped[1:]] & inner[owners[1:]] & inner[owners[:-1]]
    a, b = owners[:-1][same], owners[1:][same]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(triangles),) * 2)
    _, label = connected_components(graph, directed=False)
    corner = vertices[triangles]
    area = 0.5 * np.linalg.norm(np.cross(corner[:, 1] - corner[:, 0], corner[:, 2] - corner[:, 0]), axis=1)
    side = other.offset(vertices) * sign
    vote = np.bincount(label, area * side[triangles].mean(axis=1))
    return vote[label] > 0


def conform_sheet(sheet, index: int, lines, outline_corners: np.ndarray, *, min_angle: float, tol: Tolerance,
                  points=None, origin=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """One sheet triangulated with its lines as constraints and lifted; constraint nodes keep their coordinates.

    A finite sheet is bounded by its own loops (which are among its lines);
    an unbounded one by its outline around ``outline_corners``.  Triangles in
    the holes of a sheet with several loops are dropped.

    Returns
    -------
    vertices : (n, 3) float
    triangles : (m, 3) int
    """
    outline = np.zeros((0, 2)) if sheet.finite else sheet.outline(outline_corners, sheet.length)
    uv, xyz, segments = surface_constraints(lines, index, sheet.to_uv, outline, points=points)
    tri_uv, triangles = triangulate(uv, segments, length=sheet.length, min_angle=min_angle, snap=tol.quantize,
                                    name=sheet.name, stage="conform",
                                    locate=lambda p: sheet.lift(p) + np.asarray(origin, dtype=float))
    if len(sheet.loops) > 1:
        centroids = tri_uv[triangles].mean(axis=1)
        in_hole = np.zeros(len(triangles), dtype=bool)
        for hole in sheet.loops[1:]:
            in_hole |= boundary.points_in_loop(centroids, sheet.to_uv(hole))
        triangles = triangles[~in_hole]
    vertices = sheet.lift(tri_uv)
    fixed = np.all(np.isfinite(xyz), axis=1)
    vertices[: len(xyz)][fixed] = xyz[fixed]
    return vertices, triangles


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
