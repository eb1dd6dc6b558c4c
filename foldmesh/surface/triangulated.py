"""A pre-triangulated surface as a sheet: over its PCA plane, or in an unfolded map of its triangles.

:func:`sheet_from_mesh` chooses between the two kinds, so neither module
needs the other's: a :class:`~foldmesh.surface.mesh_sheet.MeshSheet` is a
height field over the PCA plane, an
:class:`~foldmesh.surface.unfolded_mesh.UnfoldedMeshSheet` (a surface that
overhangs itself) is parameterized by an unfolding of its own triangles.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from foldmesh.datatypes import PlaneFrame
from foldmesh.errors import SurfaceError, UnfoldError
from foldmesh.surface.mesh_sheet import MeshSheet
from foldmesh.surface.project import SurfaceProjection
from foldmesh.surface.unfolded_mesh import MeshMapProjection, UnfoldedMeshSheet

__all__ = ["sheet_from_mesh", "count_pieces"]


def count_pieces(n: int, faces: np.ndarray) -> int:
    """Number of edge-connected pieces of (m, 3) triangles on ``n`` vertices (unused vertices not counted)."""
    graph = coo_matrix((np.ones(2 * len(faces)), (faces[:, [0, 1]].ravel(), faces[:, [1, 2]].ravel())), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return len(np.unique(labels[np.unique(faces)]))


def sheet_from_mesh(name: str, marker: int, role: str, vertices, faces, loops, frame: PlaneFrame, length: float,
                    *, unfold: str = "auto", origin=(0.0, 0.0, 0.0)) -> MeshSheet:
    """The sheet of a triangulated surface.

    Parameters
    ----------
    name, marker, role, length
        As for :class:`~foldmesh.surface.Sheet`.
    vertices : (n, 3) float
    faces : (m, 3) int
    loops : sequence of (k,) int
        Boundary loops as vertex indices, outer first
        (:func:`foldmesh.boundary.mesh_loops`).
    frame : PlaneFrame
        The PCA plane of the vertices.
    unfold : {"auto", "pca", "isomap"}
        ``"pca"``: a :class:`MeshSheet`, a height field over ``frame``.
        ``"isomap"``: an :class:`UnfoldedMeshSheet` in an unfolded map of the
        triangles.  ``"auto"``: PCA unless its projection folds over, the
        unfolded map then.
    origin : (3,) float
        The vertices' frame origin in the user's frame (messages give places there).

    Raises
    ------
    SurfaceError
        The surface is closed (no loop) or made of several separate pieces.
    UnfoldError
        Its projection onto ``frame`` folds over (``unfold="pca"``), or its
        unfolded map does too.
    """
    vertices = np.array(vertices, dtype=float)
    faces = np.array(faces, dtype=np.int64)
    vertices.setflags(write=False)
    faces.setflags(write=False)
    if not len(loops):
        raise SurfaceError(f"surface {name!r} is closed (every edge is shared by two triangles); a surface in a "
                           "model must be open — remove the faces that close it")
    pieces = count_pieces(len(vertices), faces)
    if pieces > 1:
        raise SurfaceError(
            f"surface {name!r} is made of {pieces} separate pieces (it has {len(loops)} boundary loops); "
            "a model splits such a source into surfaces NAME.1 ... NAME.k (foldmesh.io.load.split_sources); "
            "give each piece its own sheet, or set as_points = true"
        )
    indices = tuple(np.asarray(loop, dtype=np.int64) for loop in loops)
    rings = tuple(vertices[loop] for loop in indices)
    if unfold != "isomap":
        try:
            height = SurfaceProjection.from_mesh(frame, vertices, faces, name=name, origin=origin)
            return MeshSheet(name, marker, role, frame, height, length, rings, vertices, faces, indices)
        except UnfoldError:
            if unfold == "pca":
                raise
    height = MeshMapProjection.from_mesh(vertices, faces, name=name, origin=origin)
    return UnfoldedMeshSheet(name, marker, role, frame, height, length, rings, vertices, faces, indices)
