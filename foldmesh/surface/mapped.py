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
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import RBFInterpolator
from scipy.spatial import cKDTree

from foldmesh.errors import SurfaceError
from foldmesh.geometry.proximity import closest_points
from foldmesh.geometry.resample import subdivide_loop
from foldmesh.surface.triangulate import grid_mesh

__all__ = ["MappedSheet", "SurfaceMap", "fit_map"]

#: Up to this many points the spline is solved globally; above, each evaluation uses the nearest
#: ``LOCAL_NEIGHBORS``, blended far from the data into a global spline on a thinned cloud.
GLOBAL_LIMIT = 2000
LOCAL_NEIGHBORS = 32
IDW_NEIGHBORS = 8


@dataclass(frozen=True, eq=False)
class SurfaceMap:
    """A fitted map ``(u, v) -> (x, y, z)`` through the data (thin-plate splines or IDW); call it with (m, 2) points."""

    method: str
    center: np.ndarray
    scale: float
    offset: np.ndarray
    spacing: float
    _local: object
    _global: object
    _tree: cKDTree

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        """Points (m, 3) at parameter points (m, 2)."""
        q = (np.asarray(uv, dtype=float).reshape(-1, 2) - self.center) / self.scale
        if self._local is None:
            return self._global(q) * self.scale + self.offset
        out = self._local(q)
        if self._global is not None:
            d, _ = self._tree.query(q)
            s = self.spacing / self.scale
            t = np.clip((d - 2 * s) / (6 * s), 0.0, 1.0)
            beta = (t * t * (3 - 2 * t))[:, None]
            far = beta[:, 0] > 0
            if np.any(far):
                out[far] = (1 - beta[far]) * out[far] + beta[far] * self._global(q[far])
        return out * self.scale + self.offset

    def distance_to_data(self, uv: np.ndarray) -> np.ndarray:
        """Distance in the parameter plane from each (m, 2) point to the nearest data point, shape (m,)."""
        d, _ = self._tree.query((np.asarray(uv, dtype=float).reshape(-1, 2) - self.center) / self.scale)
        return d * self.scale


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
        Thin-plate splines (global up to ``GLOBAL_LIMIT`` points, neighbour
        limited above, with a smooth global far field), or inverse distance
        weighting of the ``IDW_NEIGHBORS`` nearest data points.
    smoothing : float
        Spline smoothing in coordinates scaled to the unit size of the data.
    name : str

    Returns
    -------
    SurfaceMap
    """
    if method not in ("tps", "idw"):
        raise SurfaceError(f"surface {name!r}: interpolation {method!r} is not one of ['tps', 'idw']")
    uv = np.asarray(uv, dtype=float)
    xyz = np.asarray(xyz, dtype=float)
    if len(uv) < 3:
        raise SurfaceError(f"surface {name!r}: {len(uv)} mapped points; at least 3 are needed")
    center = uv.mean(axis=0)
    scale = float(np.ptp(uv, axis=0).max()) or 1.0
    offset = xyz.mean(axis=0)
    q = (uv - center) / scale
    values = (xyz - offset) / scale
    tree = cKDTree(q)
    spacing = float(np.median(tree.query(q, k=2)[0][:, 1])) * scale
    if method == "idw":
        return SurfaceMap("idw", center, scale, offset, spacing, _idw(q, values, tree), None, tree)
    if len(q) <= GLOBAL_LIMIT:
        local, glob = None, RBFInterpolator(q, values, kernel="thin_plate_spline", smoothing=smoothing)
    else:
        local = RBFInterpolator(q, values, kernel="thin_plate_spline", smoothing=smoothing, neighbors=LOCAL_NEIGHBORS)
        qt, vt = _thin(q, values, GLOBAL_LIMIT // 2)
        glob = RBFInterpolator(qt, vt, kernel="thin_plate_spline", smoothing=max(smoothing, 1e-6))
    return SurfaceMap("tps", center, scale, offset, spacing, local, glob, tree)


def _idw(q: np.ndarray, values: np.ndarray, tree: cKDTree):
    k = min(IDW_NEIGHBORS, len(q))

    def evaluate(x: np.ndarray) -> np.ndarray:
        d, i = tree.query(x, k=k)
        weight = 1.0 / np.maximum(d, 1e-12) ** 2
        out = np.einsum("mk,mkd->md", weight, values[i]) / weight.sum(axis=1)[:, None]
        exact = d[:, 0] <= 1e-12
        out[exact] = values[i[exact, 0]]
        return out

    return evaluate


def _thin(q: np.ndarray, values: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """Average the data in square bins so that about ``target`` points remain."""
    lo, hi = q.min(axis=0), q.max(axis=0)
    cell = np.sqrt(float(np.prod(np.maximum(hi - lo, 1e-12))) / target)
    _, labels = np.unique(np.floor((q - lo) / cell).astype(np.int64), axis=0, return_inverse=True)
    labels = labels.ravel()
    counts = np.bincount(labels)
    qt = np.column_stack([np.bincount(labels, q[:, k]) for k in range(2)]) / counts[:, None]
    vt = np.column_stack([np.bincount(labels, values[:, k]) for k in range(values.shape[1])]) / counts[:, None]
    return qt, vt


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
        """Folded sheets reach the domain walls: never finite."""
        return False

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
        """A folded sheet is not finite: no loops."""
        return []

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

        The last mesh made is the one :meth:`to_uv` inverts exactly.
        """
        spacing = float(spacing or 0.5 * self.length)
        key = round(spacing, 12)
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
