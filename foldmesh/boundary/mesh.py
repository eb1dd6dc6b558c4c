"""Exact boundary of a triangulated surface: its edges used by one triangle, chained into loops.

No reconstruction is involved: the loops are made of the surface's own
vertices and edges.  A surface that is not a manifold with boundary — an edge
shared by three or more triangles, or a vertex where two pieces of the
surface touch in a single point (a bow tie) — has no well-defined boundary
loop and is refused with its location.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, depth_first_order

from foldmesh.errors import SurfaceError

__all__ = ["mesh_loops", "boundary_edges", "loop_vector_area"]


def _as_mesh(vertices, faces, name: str) -> tuple[np.ndarray, np.ndarray]:
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise SurfaceError(f"surface {name!r}: vertices must have shape (n, 3), got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or not np.issubdtype(faces.dtype, np.integer):
        raise SurfaceError(f"surface {name!r}: faces must be integer rows of shape (m, 3), got {faces.shape} "
                           f"{faces.dtype}")
    faces = faces.astype(np.int64)
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise SurfaceError(f"surface {name!r}: faces index vertices {faces.min()}..{faces.max()}, but there are "
                           f"{len(vertices)} vertices")
    return vertices, faces


def _where(point: np.ndarray, origin=None) -> list:
    """A place for a message, in the user's frame (``origin`` added back) and as plain numbers."""
    point = np.asarray(point, dtype=float) + (0.0 if origin is None else np.asarray(origin, dtype=float))
    return [float(f"{c:.10g}") for c in point]


def boundary_edges(vertices, faces, *, name: str = "surface", origin=None) -> np.ndarray:
    """Edges used by exactly one triangle, oriented as in that triangle.

    Triangles with a repeated vertex index are ignored (they have no area and
    carry no topology).

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    name : str
        Surface name for messages.

    Returns
    -------
    edges : (b, 2) int
        ``(start, end)`` vertex indices, in the order of the triangles.

    Raises
    ------
    SurfaceError
        An edge is used by three or more triangles (non-manifold); the
        message gives the count and the edge's midpoint.
    """
    vertices, faces = _as_mesh(vertices, faces, name)
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])]
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    n = max(len(vertices), 1)
    keys = np.sort(directed, axis=1)
    key = keys[:, 0] * n + keys[:, 1]
    unique, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    crowded = np.flatnonzero(counts > 2)
    if crowded.size:
        worst = crowded[np.argmax(counts[crowded])]
        a, b = divmod(int(unique[worst]), n)
        raise SurfaceError(
            f"surface {name!r} is not a manifold: {crowded.size} edge(s) are shared by more than two triangles "
            f"(the edge between vertices {a} and {b}, near {_where(0.5 * (vertices[a] + vertices[b]), origin)}, by "
            f"{counts[worst]}); remove the duplicated or overlapping triangles there, or set as_points = true"
        )
    return directed[counts[inverse.ravel()] == 1]


def loop_vector_area(points: np.ndarray) -> np.ndarray:
    """Vector area ``0.5 * sum(p_i x p_{i+1})`` of a closed (k, 3) loop, shape (3,).

    Its length is the area the loop encloses seen along its best direction
    (for a planar loop, the area itself); it does not depend on the origin.
    """
    p = np.asarray(points, dtype=float)
    p = p - p.mean(axis=0)
    return 0.5 * np.cross(p, np.roll(p, -1, axis=0)).sum(axis=0)


def mesh_loops(vertices, faces, *, name: str = "surface", origin=None) -> list[np.ndarray]:
    """Closed boundary loops of a triangulated surface, outer loop first.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    name : str
        Surface name for messages.
    origin : (3,) float, optional
        Origin of the vertices' frame in the user's frame: messages give places there.

    Returns
    -------
    list of (k,) int
        Vertex indices of each loop in order (the first vertex is not
        repeated), running along the boundary edges in the direction of their
        triangles (the surface on the left of a counter-clockwise
        triangulation).  Sorted by the enclosed area (the length of
        :func:`loop_vector_area`), then by length, largest first: the outer
        loop, then the holes.  A surface made of several separate pieces has
        one outer loop per piece, all sorted together; a closed surface has
        no loop (an empty list).

    Raises
    ------
    SurfaceError
        An edge is used by three or more triangles, or a vertex joins more
        than two boundary edges (two pieces of the surface touch only there,
        a "bow tie"); the message names the surface and the location.
    """
    vertices, faces = _as_mesh(vertices, faces, name)
    edges = boundary_edges(vertices, faces, name=name, origin=origin)
    if len(edges) == 0:
        return []
    n = len(vertices)
    degree = np.bincount(edges.ravel(), minlength=n)
    pinched = np.flatnonzero(degree > 2)
    if pinched.size:
        v = int(pinched[0])
        raise SurfaceError(
            f"surface {name!r} is not a manifold: {pinched.size} vertex(es) join more than two boundary edges, "
            f"first vertex {v} at {_where(vertices[v], origin)} ({degree[v]} boundary edges) — two pieces of the surface "
            "touch only at a point there (a bow tie); separate or merge the pieces at that vertex, or set "
            "as_points = true"
        )
    # The graph of the boundary vertices only: a few per cent of a large surface.
    nodes = np.flatnonzero(degree)
    local = np.searchsorted(nodes, edges)
    m = len(nodes)
    graph = coo_matrix((np.ones(len(local)), (local[:, 0], local[:, 1])), shape=(m, m)).tocsr()
    _, labels = connected_components(graph, directed=False)
    successor = np.full(m, -1, dtype=np.int64)
    successor[local[:, 0]] = local[:, 1]
    starts = np.unique(labels, return_index=True)[1]
    loops = []
    for start in starts:
        # On a cycle, depth-first order from any node walks once around it.
        order = depth_first_order(graph, int(start), directed=False, return_predecessors=False).astype(np.int64)
        # Walk the way the triangle at the first edge runs.
        if successor[order[0]] != order[1] and successor[order[1]] == order[0]:
            order = np.concatenate([order[:1], order[1:][::-1]])
        loops.append(nodes[order])
    areas = np.array([np.linalg.norm(loop_vector_area(vertices[loop])) for loop in loops])
    lengths = np.array([np.linalg.norm(vertices[loop] - vertices[np.roll(loop, -1)], axis=1).sum() for loop in loops])
    rank = np.lexsort((-lengths, -areas))
    return [loops[k] for k in rank]
