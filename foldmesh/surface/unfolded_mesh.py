"""A pre-triangulated surface that overhangs itself, meshed in an unfolded map of its own triangles.

A :class:`~foldmesh.surface.MeshSheet` is a height field over its PCA plane;
a recumbent or overturned fold folds over in that plane.  An
:class:`UnfoldedMeshSheet` takes its parameter coordinates from a 2D map of
the input vertices instead (:func:`foldmesh.unfold.mesh_unfold.mesh_unfolding`,
checked one-to-one), and a :class:`MeshMapProjection` moves between the two
piecewise linearly, triangle by triangle:

- ``to_uv`` of a point: its closest point on the input triangles, and that
  point's barycentric coordinates in its triangle applied to the triangle's
  map corners (exact for points on the input surface);
- ``lift`` of a parameter point: the map triangle containing it (the
  triangle-location grid of :class:`SurfaceProjection`, built on the map),
  and the same barycentric combination of that triangle's 3D corners -- so
  every lifted point lies on an input triangle.

The boundary loops keep their exact input vertices, as for a MeshSheet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from foldmesh.datatypes import PlaneFrame
from foldmesh.errors import UnfoldError
from foldmesh.geometry.proximity import closest_points
from foldmesh.surface.mesh_sheet import MeshSheet
from foldmesh.geometry.resample import subdivide_loop
from foldmesh.surface.project import SurfaceProjection, hole_seed
from foldmesh.surface.triangulate import triangulate

__all__ = ["MeshMapProjection", "UnfoldedMeshSheet"]

_IDENTITY = PlaneFrame(np.zeros(3), np.eye(3))


@dataclass(frozen=True, eq=False)
class MeshMapProjection:
    """A triangulated surface and a one-to-one 2D map of it, with both directions between them.

    Build it with :meth:`from_mesh`.

    Attributes
    ----------
    vertices : (n, 3) float
    uv : (n, 2) float
        Map coordinates of the vertices.
    faces : (m, 3) int
        Counter-clockwise in the map.
    plane : SurfaceProjection
        Triangle location in the map.
    method : str
        ``"mesh"``, for summaries.
    """

    vertices: np.ndarray
    uv: np.ndarray
    faces: np.ndarray
    plane: SurfaceProjection
    name: str
    _tree: cKDTree

    method = "mesh"

    @classmethod
    def from_mesh(cls, vertices, faces, *, name: str = "surface", origin=(0.0, 0.0, 0.0)) -> "MeshMapProjection":
        """Unfold a triangulated surface and check that its map is one-to-one.

        The as-rigid-as-possible map (:func:`~foldmesh.unfold.mesh_unfold.mesh_unfolding`) when it is
        one-to-one; else (a few triangles overlapping where a listric fault curls over, or a boundary flap) a
        map that is one-to-one by construction and as rigid as that allows
        (:func:`~foldmesh.unfold.mesh_unfold.one_to_one_unfolding`).

        Parameters
        ----------
        vertices : (n, 3) float
        faces : (m, 3) int
        name : str
        origin : (3,) float
            The vertices' frame origin in the user's frame (messages give places there).

        Raises
        ------
        UnfoldError
            Neither map is one-to-one (a surface with holes whose map overlaps, a closed-around surface).
        """
        from foldmesh.unfold.mesh_unfold import mesh_unfolding, one_to_one_unfolding

        vertices = np.asarray(vertices, dtype=float)
        uv, oriented = mesh_unfolding(vertices, faces, name=name)
        projection, flipped, bad = cls._checked(vertices, uv, oriented, name)
        if not (flipped or bad.size):
            return projection
        try:
            uv, oriented = one_to_one_unfolding(vertices, faces, name=name)
        except UnfoldError:
            pass
        else:
            repaired, again, still = cls._checked(vertices, uv, oriented, name)
            if not (again or still.size):
                return repaired
        first = bad[0] if bad.size else 0
        where = vertices[oriented[first]].mean(axis=0) + np.asarray(origin, dtype=float)
        raise UnfoldError(
            f"surface {name!r}: neither its best-fit plane nor an unfolding of its triangles is one-to-one "
            f"({flipped} of {len(oriented)} triangles flipped and {bad.size} overlapping in the unfolded map, "
            f"first near {[float(f'{v:.10g}') for v in where]}); split it into pieces that are not closed "
            "around on themselves (one [[surface]] each), or give its vertices as a cloud with as_points = true"
        )

    @classmethod
    def _checked(cls, vertices, uv, faces, name: str):
        """The projection for map ``uv`` and what makes it fail to be one-to-one: (projection, flipped, folds)."""
        uv = np.where(np.isfinite(uv), uv, 0.0)
        plane = SurfaceProjection.from_mesh(_IDENTITY, np.column_stack([uv, np.zeros(len(uv))]), faces, name=name,
                                            check=False)
        a, b, c = (uv[faces[:, i]] for i in range(3))
        flipped = np.count_nonzero((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
                                   <= 0)
        return cls(vertices, uv, faces, plane, name, cKDTree(vertices[faces].mean(axis=1))), flipped, plane.folds()

    def to_uv(self, points) -> np.ndarray:
        """(k, 3) points -> (k, 2) map coordinates of their closest points on the input triangles."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(points) == 0:
            return np.zeros((0, 2))
        tri, bary, _ = closest_points(points, self.vertices, self.faces, self._tree)
        return np.einsum("nk,nkd->nd", bary, self.uv[self.faces[tri]])

    def lift(self, uv) -> np.ndarray:
        """(k, 2) map points -> (k, 3) points on the input triangles (outside the map: the nearest triangle's plane)."""
        triangle, bary, _ = self.plane.locate(np.asarray(uv, dtype=float).reshape(-1, 2))
        return np.einsum("nk,nkd->nd", bary, self.vertices[self.faces[triangle]])

    def __call__(self, uv) -> np.ndarray:
        """:meth:`lift`: the projection is a map ``(u, v) -> (x, y, z)``, as a fitted lift is."""
        return self.lift(uv)

    def offset(self, points) -> np.ndarray:
        """Signed distance (k,) of (k, 3) points from the input triangles, positive on the side of their normals."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        tri, bary, dist = closest_points(points, self.vertices, self.faces, self._tree)
        corner = self.vertices[self.faces[tri]]
        normal = np.cross(corner[:, 1] - corner[:, 0], corner[:, 2] - corner[:, 0])
        foot = np.einsum("nk,nkd->nd", bary, corner)
        return np.sign(np.einsum("nd,nd->n", points - foot, normal)) * dist

    def distance_to_data(self, uv) -> np.ndarray:
        """Distance in the map from (k, 2) points to the mapped surface, shape (k,); 0 on it."""
        return self.plane.distance_to_data(uv)


@dataclass(frozen=True, eq=False)
class UnfoldedMeshSheet(MeshSheet):
    """A :class:`MeshSheet` parameterized by an unfolded map of its triangles; ``height`` is a MeshMapProjection.

    Build it with :func:`foldmesh.surface.triangulated.sheet_from_mesh`
    (``unfold="auto"`` or ``"isomap"``).  ``frame`` is the PCA plane, kept for reports only.
    """

    #: How the parameter plane was made, for summary.json.
    unfold = "isomap"

    def to_uv(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) points -> (n, 2) map coordinates (exact on the input triangles)."""
        return self.height.to_uv(points)

    def lift(self, uv: np.ndarray) -> np.ndarray:
        """(n, 2) map points -> (n, 3) points on the input triangles."""
        return self.height.lift(uv)

    def offset(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of (n, 3) points from the input surface, shape (n,)."""
        return self.height.offset(points)

    def remesh(self, length: float | None = None, *, min_angle: float = 25.0, split_boundary: bool = True,
               snap=None) -> tuple[np.ndarray, np.ndarray]:
        """The surface re-triangulated in its map at ``length`` (default: its own), boundary kept.

        Returns the same as :func:`foldmesh.surface.project.remesh`: boundary
        points first (every input boundary vertex exact, in loop order), then
        interior points on the input triangles; triangles counter-clockwise in
        the map.
        """
        length = self.length if length is None else length
        rings = [np.asarray(r) for r in self.loops]
        if split_boundary:
            rings = [subdivide_loop(r, length) for r in rings]
        xyz = np.vstack(rings)
        uv = self.to_uv(xyz)
        sizes = np.array([len(r) for r in rings])
        starts = np.cumsum(sizes) - sizes
        index = np.arange(len(xyz))
        nxt = index + 1
        nxt[starts + sizes - 1] = starts
        holes = np.array([hole_seed(uv[s:s + k], self.name) for s, k in zip(starts[1:], sizes[1:])]).reshape(-1, 2)
        tri_uv, triangles = triangulate(uv, np.column_stack([index, nxt]), length=length, min_angle=min_angle,
                                        snap=snap, name=self.name, holes=holes if len(holes) else None)
        out = self.lift(tri_uv)
        out[: len(xyz)] = xyz
        return out, triangles
