"""A sheet made from a pre-triangulated surface: its own triangles, its own boundary.

A :class:`MeshSheet` is a :class:`~foldmesh.surface.Sheet` whose height
field is the input triangulation itself (:class:`SurfaceProjection`): every
point it lifts lies on an input triangle.  It is finite — its ``loops`` are
the exact boundary loops of the input (outer first, then holes, the input
vertex coordinates) — so the pipeline triangulates it inside them instead of
extending it to the domain walls.  Its working mesh for the intersection
stage is the input triangulation, so intersection lines lie on the input
surface.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from foldmesh.geometry.resample import subdivide_loop
from foldmesh.surface.project import remesh
from foldmesh.surface.sheet import Sheet

__all__ = ["MeshSheet", "OUTLINE_GROWTH"]

#: How far :meth:`MeshSheet.outline` lies outside the outer loop, as a fraction of the length it is given.
OUTLINE_GROWTH = 0.05


@dataclass(frozen=True, eq=False)
class MeshSheet(Sheet):
    """A pre-triangulated surface as a finite sheet.

    Build it with :func:`foldmesh.surface.triangulated.sheet_from_mesh`.  Besides the :class:`Sheet` fields:

    Parameters
    ----------
    vertices : (n, 3) float
        The input vertices (model coordinates of the pipeline).
    faces : (m, 3) int
        The input triangles.
    loop_indices : tuple of (k,) int
        The loops as vertex indices; ``loops[i] == vertices[loop_indices[i]]``.
    """

    vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    faces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    loop_indices: tuple = ()

    #: The parameter plane is the PCA plane of the vertices.
    unfold = "pca"

    @property
    def keeps_input(self) -> bool:
        """Whether its mesh keeps the input vertices and edges (a curved surface) or may remesh freely (a plane).

        A remeshed curved surface cuts the corners of its input triangles, so
        it would meet the other surfaces away from the intersection lines
        computed on the input; a planar one is the same plane however it is
        triangulated.  Planar: every vertex within
        :data:`~foldmesh.tol.PLANAR_MESH` of the extent from the PCA plane.
        """
        from foldmesh.tol import PLANAR_MESH

        vertices = np.asarray(self.vertices, dtype=float)
        if len(vertices) == 0:
            return False
        height = self.frame.to_local(vertices)[:, 2]
        return bool(np.ptp(height) > PLANAR_MESH * float(np.ptp(vertices, axis=0).max()))

    def rings(self, spacing: float) -> list[np.ndarray]:
        """The loops, every edge split into equal parts no longer than ``spacing``: list of (k, 3).

        Every input boundary vertex is kept with its exact coordinates and
        the added points lie on the input boundary edges, so the rings are the
        boundary of :meth:`working_mesh` and of the input surface.
        """
        return [subdivide_loop(loop, spacing) for loop in self.loops]

    def is_boundary_vertex(self, points: np.ndarray) -> np.ndarray:
        """Which of the (k, 3) points are input boundary vertices (exactly equal coordinates); shape (k,) bool.

        The pipeline keeps these nodes when it resamples the loops, so that
        the meshed surface has every input boundary vertex.
        """
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        own = np.vstack(self.loops)
        _, inverse = np.unique(np.vstack([own, points]), axis=0, return_inverse=True)
        inverse = inverse.ravel()
        return np.isin(inverse[len(own):], inverse[: len(own)])

    def working_mesh(self, corners: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
        """The input triangulation ``(vertices (n, 3), faces (m, 3))``; ``corners`` and ``spacing`` are not used.

        Intersection lines computed on it lie on the input surface.
        """
        return np.array(self.vertices), np.array(self.faces)

    def outline(self, corners: np.ndarray, length: float) -> np.ndarray:
        """The outer loop in the parameter plane, grown by ``OUTLINE_GROWTH * length``, split at ``length``.

        Counter-clockwise, first point not repeated.  Intersection lines that
        end on the surface's boundary then lie strictly inside it.  (The
        pipeline triangulates a finite sheet inside its ``loops``; the outline
        serves callers that need one closed region around the surface.)
        """
        uv = self.to_uv(self.loops[0])
        area = 0.5 * np.sum(uv[:, 0] * np.roll(uv[:, 1], -1) - np.roll(uv[:, 0], -1) * uv[:, 1])
        if area < 0:
            uv = uv[::-1]
        edge = np.roll(uv, -1, axis=0) - uv
        normal = np.column_stack([edge[:, 1], -edge[:, 0]])
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
        # Miter at each vertex: the mean of the normals of its two edges,
        # scaled so that both edges move by the same distance (capped at sharp tips).
        mean = normal + np.roll(normal, 1, axis=0)
        cos_half = np.clip(0.5 * np.linalg.norm(mean, axis=1), 0.25, 1.0)
        mean /= np.maximum(np.linalg.norm(mean, axis=1, keepdims=True), 1e-300)
        grown = uv + (OUTLINE_GROWTH * length / cos_half)[:, None] * mean
        return subdivide_loop(grown, length)

    def remesh(self, length: float | None = None, *, min_angle: float = 25.0, split_boundary: bool = True,
               snap=None) -> tuple[np.ndarray, np.ndarray]:
        """The surface re-triangulated at ``length`` (default: its own), boundary kept.

        See :func:`foldmesh.surface.project.remesh`.
        """
        return remesh(self.vertices, self.faces, self.loop_indices, self.frame,
                      length=self.length if length is None else length, min_angle=min_angle,
                      split_boundary=split_boundary, snap=snap, name=self.name, projection=self.height)
