"""A folded surface as a map: parameter coordinates from an unfolding, x, y and z as functions of them.

A :class:`MappedSheet` has the interface of :class:`~foldmesh.surface.Sheet`
but is not a height field over a plane.  Its parameter coordinates are those
of an unfolding of its data (Isomap), and it is lifted back to 3D by
thin-plate splines ``x(u, v)``, ``y(u, v)``, ``z(u, v)`` through the data
(:class:`SurfaceMap`), so the limbs of a recumbent or isoclinal fold are
separate parts of one parameter region however they overlap in space.

Its working mesh is a grid of that region lifted to 3D.  Points on the
working mesh -- where the intersection stage puts every line node -- map back
to parameter coordinates exactly: the nearest working-mesh triangle in 3D
and the point's barycentric coordinates in it.  A folded surface is not
extended far beyond its data: the working mesh reaches ``extension`` past
the region boundary (the unfolded boundary loop) and the outline a little
further, and the caller checks that this takes it past the domain walls.

A *finite* mapped sheet (``extend = false``: a fold nappe, a folded lens
inside the volume) keeps its region loop as its own boundary: its working
mesh is the region triangulated in the map up to that loop, lifted, so the
lifted loop (:meth:`MappedSheet.rings`) is exactly the working mesh's
boundary and the lines that leave the sheet end on it, as for a finite
:class:`~foldmesh.surface.Sheet`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from foldmesh.errors import SurfaceError
from foldmesh.geometry.proximity import closest_points
from foldmesh.geometry.resample import subdivide_loop
from foldmesh.surface.interpolate import HeightField, fit_field
from foldmesh.surface.triangulate import grid_mesh, triangulate

__all__ = ["MappedSheet", "SurfaceMap", "fit_map"]

#: The lift of a mapped sheet is the same fit as a height field, with (x, y, z) as its values.
SurfaceMap = HeightField


def fit_map(uv: np.ndarray, xyz: np.ndarray, *, method: str = "tps", smoothing: float = 0.0,
            name: str = "surface") -> SurfaceMap:
    """Fit a map from parameter coordinates to model coordinates: thin-plate splines, or IDW.

    Parameters
    ----------
    uv : (n, 2) float
        Parameter coordinates of the data (distinct).
    xyz : (n, 3) float
        Their model coordinates.
    method : {"tps", "idw"}
        See :func:`~foldmesh.surface.interpolate.fit_field`.
    smoothing : float
        Spline smoothing in coordinates scaled to the unit size of the data.
    name : str

    Returns
    -------
    SurfaceMap
        Called with (m, 2) parameter points, it returns (m, 3) points.
    """
    if len(uv) < 3:
        raise SurfaceError(f"surface {name!r}: {len(uv)} mapped points; at least 3 are needed")
    return fit_field(uv, xyz, method=method, smoothing=smoothing, centre_values=True, name=name)


def _inside_loop(q: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """Crossing-number test of (m, 2) points against a closed (k, 2) loop, shape (m,) bool."""
    a, b = loop, np.roll(loop, -1, axis=0)
    inside = np.zeros(len(q), dtype=bool)
    step = max(1, 2_000_000 // max(len(loop), 1))
    for lo in range(0, len(q), step):  # chunks bound the (m, k) temporaries
        x, y = q[lo: lo + step, :1], q[lo: lo + step, 1:]
        straddle = (a[:, 1] > y) != (b[:, 1] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            cross = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        inside[lo: lo + step] = np.count_nonzero(straddle & (x < cross), axis=1) % 2 == 1
    return inside


@dataclass(frozen=True, eq=False)
class MappedSheet:
    """A surface parameterized by an unfolding of its data.

    Parameters
    ----------
    name : str
    marker : int
    role : str
    length : float
        Target edge length.
    points : (n, 3) float
        The data (distinct, mapped points only).
    uv : (n, 2) float
        Their parameter coordinates (model units, lengths along the surface).
    region : (k, 2) float
        The data region in parameter coordinates: a simple loop,
        counter-clockwise, first point not repeated.
    height : SurfaceMap
        The lift ``(u, v) -> (x, y, z)``; named as the height field of a
        :class:`~foldmesh.surface.Sheet` so that reports read its ``method``.
    extension : float
        How far the working mesh reaches past ``region``.
    outline_loop : (j, 2) float
        The outline of the triangulated region, containing the working mesh:
        simple, counter-clockwise.
    normals_sign : float
        +1 or -1: the side of the sheet :meth:`offset` counts positive.
    loops : tuple of (k, 3) float
        Empty for a sheet that reaches the walls; for a finite sheet its own
        boundary, ``(lift(region),)``: the sheet ends there inside the volume.
    """

    name: str
    marker: int
    role: str
    length: float
    points: np.ndarray
    uv: np.ndarray
    region: np.ndarray
    height: SurfaceMap
    extension: float
    outline_loop: np.ndarray
    normals_sign: float = 1.0
    loops: tuple = ()
    _cache: dict = field(default_factory=dict, repr=False)

    #: How the parameter plane was made, for summary.json.
    unfold = "isomap"

    @property
    def finite(self) -> bool:
        """Whether the sheet ends at its own boundary (its region loop) instead of at the walls."""
        return len(self.loops) > 0

    def lift(self, uv: np.ndarray) -> np.ndarray:
        """(n, 2) parameter points -> (n, 3) points on the surface."""
        return self.height(np.asarray(uv, dtype=float))

    def distance_to_data(self, uv: np.ndarray) -> np.ndarray:
        """Distance in the parameter plane from each (m, 2) point to the nearest data point."""
        return self.height.distance_to_data(uv)

    def outline(self, corners: np.ndarray, length: float) -> np.ndarray:
        """The closed outline of the region to triangulate (``corners`` are not needed): (k, 2), CCW."""
        return subdivide_loop(self.outline_loop, length)

    def rings(self, spacing: float) -> list[np.ndarray]:
        """The boundary of a finite sheet, the region loop subdivided at ``spacing`` and lifted: [(k, 3)].

        It is exactly the boundary of :meth:`working_mesh` at the same
        spacing, so lines of the working mesh end on its edges.  Empty for a
        sheet that reaches the walls.
        """
        return [self.lift(subdivide_loop(self.region, spacing))] if self.finite else []

    def region_mask(self, q: np.ndarray, extension: float | None = None) -> np.ndarray:
        """Which (m, 2) parameter points lie in the region grown by ``extension`` (default: the sheet's)."""
        extension = self.extension if extension is None else extension
        q = np.asarray(q, dtype=float).reshape(-1, 2)
        inside = _inside_loop(q, self.region)
        if extension <= 0:
            return inside
        dense = subdivide_loop(self.region, 0.1 * extension)
        near, _ = cKDTree(dense).query(q, distance_upper_bound=extension)
        return inside | np.isfinite(near)

    def working_mesh(self, corners: np.ndarray | None = None, spacing: float | None = None):
        """A grid of the grown region at ``spacing``, lifted to 3D: vertices (n, 3), triangles (m, 3).

        For a finite sheet: the region itself triangulated up to its loop.

        The last mesh made is the one :meth:`to_uv` inverts exactly.
        """
        spacing = float(spacing or 0.5 * self.length)
        key = round(spacing, 12)
        if key not in self._cache and self.finite:
            ring = subdivide_loop(self.region, spacing)
            index = np.arange(len(ring))
            grid_uv, triangles = triangulate(ring, np.column_stack([index, np.roll(index, -1)]), length=spacing,
                                             min_angle=20.0, name=self.name)
            vertices = self.lift(grid_uv)
            self._cache[key] = (grid_uv, vertices, triangles, cKDTree(vertices[triangles].mean(axis=1)))
        if key not in self._cache:
            lower = self.region.min(axis=0) - self.extension - 2 * spacing
            upper = self.region.max(axis=0) + self.extension + 2 * spacing
            grid_uv, triangles = grid_mesh(lower, upper, spacing)
            keep = self.region_mask(grid_uv[triangles].mean(axis=1))
            triangles = triangles[keep]
            used, triangles = np.unique(triangles, return_inverse=True)
            triangles = triangles.reshape(-1, 3)
            grid_uv = grid_uv[used]
            vertices = self.lift(grid_uv)
            centroids = vertices[triangles].mean(axis=1)
            self._cache[key] = (grid_uv, vertices, triangles, cKDTree(centroids))
        self._cache["last"] = self._cache[key]
        _, vertices, triangles, _ = self._cache[key]
        return vertices.copy(), triangles.copy()

    def parameter_mesh(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The last working mesh made: its parameter points (n, 2), vertices (n, 3) and triangles (m, 3)."""
        if "last" not in self._cache:
            self.working_mesh()
        grid_uv, vertices, triangles, _ = self._cache["last"]
        return grid_uv, vertices, triangles

    def _located(self, points: np.ndarray):
        if "last" not in self._cache:
            self.working_mesh()
        grid_uv, vertices, triangles, tree = self._cache["last"]
        tri, bary, dist = closest_points(points, vertices, triangles, tree)
        return grid_uv, vertices, triangles, tri, bary, dist

    def to_uv(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) points -> (n, 2) parameter coordinates, through the nearest working-mesh triangle.

        Exact (to rounding) for points on the working mesh; points off it get
        the coordinates of their closest point on it.
        """
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(points) == 0:
            return np.zeros((0, 2))
        grid_uv, _, triangles, tri, bary, _ = self._located(points)
        return np.einsum("nk,nkd->nd", bary, grid_uv[triangles[tri]])

    def offset(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of (n, 3) points from the sheet along its working mesh's normal, shape (n,)."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        _, vertices, triangles, tri, bary, dist = self._located(points)
        corner = vertices[triangles[tri]]
        normal = np.cross(corner[:, 1] - corner[:, 0], corner[:, 2] - corner[:, 0])
        foot = np.einsum("nk,nkd->nd", bary, corner)
        side = np.sign(np.einsum("nd,nd->n", points - foot, normal))
        return self.normals_sign * side * dist
