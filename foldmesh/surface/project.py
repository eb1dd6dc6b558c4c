"""A triangulated surface over its parameter plane: point location, projection, remeshing.

A pre-triangulated surface whose projection onto its parameter plane is
one-to-one is a height field made of planar pieces: above every parameter
point lies exactly one point of one input triangle.  :class:`SurfaceProjection`
finds that triangle (a uniform-grid broad phase and a vectorised barycentric
test) and returns the height of the triangle's plane there, so that a point
lifted by it lies *on* the input surface — not on a surface interpolated
through the input vertices.  It has the interface of
:class:`~foldmesh.surface.interpolate.HeightField` (``method``, call,
``distance_to_data``), which lets a :class:`~foldmesh.surface.Sheet` use it.

:func:`remesh` re-triangulates such a surface at a new target length with
Triangle, keeping every vertex of its boundary loops (and, optionally,
points added on the boundary edges), and lifts the new interior vertices by
the projection.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from foldmesh.datatypes import PlaneFrame
from foldmesh.errors import SurfaceError, UnfoldError
from foldmesh.geometry.quality import signed_areas
from foldmesh.geometry.resample import subdivide_loop
from foldmesh.surface.triangulate import triangulate
from foldmesh.tol import EDGE_ON_AREA

__all__ = ["SurfaceProjection", "remesh", "hole_seed"]

#: Barycentric slack (dimensionless) for a point on a triangle's edge to count as inside.
INSIDE_SLACK = 1e-9
#: Candidates examined for points outside every triangle (nearest by centroid).
NEAREST_CANDIDATES = 16


def _barycentric(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (k, 3) of (k, 2) points in (k, 3, 2) triangles (NaN for degenerate ones)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    v0, v1, v2 = b - a, c - a, points - a
    det = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        l1 = (v2[:, 0] * v1[:, 1] - v2[:, 1] * v1[:, 0]) / det
        l2 = (v0[:, 0] * v2[:, 1] - v0[:, 1] * v2[:, 0]) / det
    return np.column_stack([1.0 - l1 - l2, l1, l2])


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = b - a
    dd = np.einsum("...i,...i->...", d, d)
    t = np.clip(np.einsum("...i,...i->...", p - a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    return np.linalg.norm(a + t[..., None] * d - p, axis=-1)


@dataclass(frozen=True, eq=False)
class SurfaceProjection:
    """Height of a triangulated surface above a parameter plane.

    Build it with :meth:`from_mesh`.  Calling it with (k, 2) parameter points
    gives (k,) heights on the input triangles; points outside the projected
    surface get the height of the plane of the nearest triangle.

    Attributes
    ----------
    uv : (n, 2) float
        Parameter coordinates of the input vertices.
    w : (n,) float
        Their heights above the plane.
    faces : (m, 3) int
    method : str
        ``"mesh"``, for summaries (where a HeightField says ``"tps"``).
    """

    uv: np.ndarray
    w: np.ndarray
    faces: np.ndarray
    name: str
    _lower: np.ndarray
    _cell: float
    _shape: tuple[int, int]
    _starts: np.ndarray
    _members: np.ndarray
    _centroids: cKDTree

    method = "mesh"

    @classmethod
    def from_mesh(cls, frame: PlaneFrame, vertices, faces, *, name: str = "surface",
                  check: bool = True, origin=(0.0, 0.0, 0.0)) -> "SurfaceProjection":
        """The projection of a triangulated surface onto ``frame``'s plane.

        Parameters
        ----------
        frame : PlaneFrame
            The parameter plane (for instance :func:`foldmesh.unfold.parameterize`).
        vertices : (n, 3) float
        faces : (m, 3) int
            Triangles with a repeated vertex index are dropped.
        name : str
            Surface name for messages.
        check : bool
            Raise :class:`~foldmesh.errors.UnfoldError` when the projection is
            not one-to-one (see :meth:`folds`).
        origin : (3,) float
            The vertices' frame origin in the user's frame (messages give places there).
        """
        local = frame.to_local(np.asarray(vertices, dtype=float))
        faces = np.asarray(faces, dtype=np.int64)
        faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])]
        if len(faces) == 0:
            raise SurfaceError(f"surface {name!r}: no triangles with three distinct vertices; nothing to project")
        uv = np.ascontiguousarray(local[:, :2])
        tri = uv[faces]
        lo, hi = tri.min(axis=1), tri.max(axis=1)
        lower, upper = lo.min(axis=0), hi.max(axis=0)
        extent = np.maximum(upper - lower, 1e-300)
        # About one cell per triangle, from the median triangle size (not the
        # bounding box: a few huge triangles must not make every cell crowded).
        cell = max(float(np.median(np.max(hi - lo, axis=1))), float(np.sqrt(np.prod(extent) / (4 * len(faces)))))
        shape = tuple(int(s) for s in np.minimum(np.ceil(extent / cell), 4096).astype(int) + 1)
        cell = float(max(extent[0] / (shape[0] - 1 or 1), extent[1] / (shape[1] - 1 or 1), cell))
        i0 = np.floor((lo - lower) / cell).astype(np.int64)
        i1 = np.floor((hi - lower) / cell).astype(np.int64)
        i0, i1 = np.minimum(i0, np.array(shape) - 1), np.minimum(i1, np.array(shape) - 1)
        span = i1 - i0 + 1
        counts = span[:, 0] * span[:, 1]
        owner = np.repeat(np.arange(len(faces)), counts)
        local_k = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        cx = i0[owner, 0] + local_k // span[owner, 1]
        cy = i0[owner, 1] + local_k % span[owner, 1]
        cells = cx * shape[1] + cy
        order = np.argsort(cells, kind="stable")
        starts = np.searchsorted(cells[order], np.arange(shape[0] * shape[1] + 1))
        projection = cls(uv, np.ascontiguousarray(local[:, 2]), faces, name, lower, cell, shape, starts,
                         owner[order], cKDTree(tri.mean(axis=1)))
        if check:
            projection._raise_if_folded(frame, origin)
        return projection

    # --- location -------------------------------------------------------------------------

    def _cells_of(self, points: np.ndarray) -> np.ndarray:
        ij = np.floor((points - self._lower) / self._cell).astype(np.int64)
        inside = np.all((ij >= 0) & (ij < np.array(self._shape)), axis=1)
        ij = np.clip(ij, 0, np.array(self._shape) - 1)
        return np.where(inside, ij[:, 0] * self._shape[1] + ij[:, 1], -1)

    def _candidates(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point, triangle) index pairs sharing a grid cell."""
        cells = self._cells_of(points)
        valid = np.flatnonzero(cells >= 0)
        first, last = self._starts[cells[valid]], self._starts[cells[valid] + 1]
        counts = last - first
        point = np.repeat(valid, counts)
        offset = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        return point, self._members[np.repeat(first, counts) + offset]

    def locate(self, uv) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The input triangle above each parameter point.

        Parameters
        ----------
        uv : (k, 2) float

        Returns
        -------
        triangle : (k,) int
            The containing triangle; for a point outside the projected
            surface, the nearest triangle.
        barycentric : (k, 3) float
            Coordinates of the point in that triangle (negative entries for a
            point outside it).
        inside : (k,) bool
            Whether the point lies in its triangle (within :data:`INSIDE_SLACK`).
        """
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        k = len(uv)
        triangle = np.full(k, -1, dtype=np.int64)
        bary = np.full((k, 3), np.nan)
        best = np.full(k, -np.inf)
        point, cand = self._candidates(uv)
        if len(point):
            lam = _barycentric(uv[point], self.uv[self.faces[cand]])
            score = np.nan_to_num(lam.min(axis=1), nan=-np.inf)
            # The most interior candidate of each point (first on ties).
            order = np.lexsort((-score, point))
            point_s, first = np.unique(point[order], return_index=True)
            pick = order[first]
            triangle[point_s], bary[point_s], best[point_s] = cand[pick], lam[pick], score[pick]
        inside = best >= -INSIDE_SLACK
        outside = np.flatnonzero(~inside)
        if outside.size:
            tri_o, bary_o = self._nearest(uv[outside])
            triangle[outside], bary[outside] = tri_o, bary_o
        return triangle, bary, inside

    def _nearest(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        count = min(NEAREST_CANDIDATES, len(self.faces))
        _, cand = self._centroids.query(uv, k=count)
        cand = np.asarray(cand).reshape(len(uv), count)
        distance = self._triangle_distance(uv[:, None, :], cand)
        pick = cand[np.arange(len(uv)), np.argmin(distance, axis=1)]
        return pick, _barycentric(uv, self.uv[self.faces[pick]])

    def _triangle_distance(self, points: np.ndarray, cand: np.ndarray) -> np.ndarray:
        """Distance in the plane from (k, 1, 2) points to (k, c) triangles (0 inside)."""
        tri = self.uv[self.faces[cand]]  # (k, c, 3, 2)
        edges = np.stack([_segment_distance(points, tri[..., i, :], tri[..., (i + 1) % 3, :]) for i in range(3)])
        shape = cand.shape
        lam = _barycentric(np.broadcast_to(points, shape + (2,)).reshape(-1, 2), tri.reshape(-1, 3, 2))
        inside = (np.nan_to_num(lam.min(axis=1), nan=-1.0) >= -INSIDE_SLACK).reshape(shape)
        return np.where(inside, 0.0, edges.min(axis=0))

    # --- HeightField interface ------------------------------------------------------------

    def __call__(self, uv) -> np.ndarray:
        """Heights (k,) above the plane at (k, 2) parameter points, on the input triangles."""
        triangle, bary, _ = self.locate(uv)
        return np.einsum("ij,ij->i", bary, self.w[self.faces[triangle]])

    def distance_to_data(self, uv) -> np.ndarray:
        """Distance in the plane from (k, 2) points to the projected surface, shape (k,); 0 on it."""
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        triangle, _, inside = self.locate(uv)
        out = np.zeros(len(uv))
        outside = np.flatnonzero(~inside)
        if outside.size:
            count = min(NEAREST_CANDIDATES, len(self.faces))
            _, cand = self._centroids.query(uv[outside], k=count)
            cand = np.asarray(cand).reshape(len(outside), count)
            out[outside] = self._triangle_distance(uv[outside][:, None, :], cand).min(axis=1)
        return out

    # --- one-to-one check -----------------------------------------------------------------

    def folds(self) -> np.ndarray:
        """Triangles that make the projection fail to be one-to-one, shape (f,) int.

        Three tests, none of which depends on how the triangles are oriented:
        a triangle that is degenerate in the plane (seen edge-on); an interior
        edge whose two triangles lie on the same side of it in the plane (the
        surface turns over there); a triangle whose centroid lies inside
        another triangle (two layers overlap).
        """
        uv, faces = self.uv, self.faces
        area = np.abs(signed_areas(uv, faces))
        scale = float(np.ptp(uv, axis=0).max()) or 1.0
        flat = area <= EDGE_ON_AREA * scale**2
        directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
        opposite = faces[:, [2, 0, 1]].reshape(-1)
        key = np.sort(directed, axis=1)
        n = len(uv)
        code = key[:, 0] * n + key[:, 1]
        order = np.argsort(code, kind="stable")
        code_s = code[order]
        pair = np.flatnonzero(code_s[1:] == code_s[:-1])
        first, second = order[pair], order[pair + 1]
        a, b = uv[directed[first, 0]], uv[directed[first, 1]]

        def side(p):
            return (b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])

        same = side(uv[opposite[first]]) * side(uv[opposite[second]]) > 0
        turned = np.zeros(len(faces), dtype=bool)
        turned[first[same] // 3] = True
        turned[second[same] // 3] = True
        centroids = uv[faces].mean(axis=1)
        point, cand = self._candidates(centroids)
        other = cand != point
        lam = _barycentric(centroids[point[other]], uv[faces[cand[other]]])
        strictly = np.nan_to_num(lam.min(axis=1), nan=-1.0) > INSIDE_SLACK
        overlap = np.zeros(len(faces), dtype=bool)
        overlap[point[other][strictly]] = True
        return np.flatnonzero(flat | turned | overlap)

    def _raise_if_folded(self, frame: PlaneFrame, origin=(0.0, 0.0, 0.0)) -> None:
        bad = self.folds()
        if bad.size:
            where = frame.to_model(np.column_stack([self.uv[self.faces[bad[0]]].mean(axis=0)[None, :],
                                                    [self.w[self.faces[bad[0]]].mean()]]))[0] + np.asarray(origin)
            raise UnfoldError(
                f"surface {self.name!r}: its projection onto the best-fit plane folds over ({bad.size} of "
                f"{len(self.faces)} triangles overlap or are seen edge-on, first near "
                f"{[float(f'{c:.10g}') for c in where]}); a triangulated surface is remeshed in that plane, so it "
                "must not overhang itself — split it into pieces that do not (one [[surface]] each), or give its "
                "vertices as a cloud with as_points = true"
            )


def hole_seed(loop_uv: np.ndarray, name: str) -> np.ndarray:
    """A point strictly inside a simple (k, 2) polygon: the centroid of its largest triangle."""
    import triangle as tr

    k = len(loop_uv)
    ring = np.arange(k)
    from foldmesh.geometry.isolate import run_isolated
    from foldmesh.surface.triangulate import check_pslg

    pslg = {"vertices": np.ascontiguousarray(loop_uv, dtype=float),
            "segments": np.column_stack([ring, np.roll(ring, -1)]).astype(np.int32)}
    check_pslg(pslg["vertices"], pslg["segments"], name=name)
    result = run_isolated(tr.triangulate, pslg, "pQ", fail=lambda what: SurfaceError(
        f"surface {name!r}: Triangle {what} on a hole of {k} boundary vertices; the hole's boundary crosses itself "
        "in the parameter plane"))
    tris = np.asarray(result.get("triangles", np.zeros((0, 3))), dtype=np.int64)
    if len(tris) == 0:
        raise SurfaceError(f"surface {name!r}: a hole of {k} boundary vertices has no area in the parameter plane")
    verts = np.asarray(result["vertices"], dtype=float)
    return verts[tris[np.argmax(np.abs(signed_areas(verts, tris)))]].mean(axis=0)

def remesh(
    vertices,
    faces,
    loops,
    frame: PlaneFrame,
    *,
    length: float,
    min_angle: float = 25.0,
    split_boundary: bool = True,
    snap=None,
    name: str = "surface",
    projection: SurfaceProjection | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Re-triangulate a triangulated surface at a new target length, keeping its boundary.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    loops : sequence of (k,) int
        Boundary loops as vertex indices, outer loop first, then holes (as
        :func:`foldmesh.boundary.mesh_loops` returns them).
    frame : PlaneFrame
        The parameter plane; the projection onto it must be one-to-one.
    length : float
        Target edge length of the new triangles.
    min_angle : float
        Triangle's minimum angle, degrees.
    split_boundary : bool
        Add points on boundary edges longer than ``length`` (they lie on those
        edges); with ``False`` the boundary keeps exactly its input edges.
    snap : callable, optional
        Rounds parameter coordinates before Triangle sees them
        (:meth:`foldmesh.tol.Tolerance.quantize`).
    name : str
        Surface name for messages.
    projection : SurfaceProjection, optional
        Reuse a projection built for the same surface and frame.

    Returns
    -------
    new_vertices : (p, 3) float
        The boundary points first, loop after loop (every input boundary
        vertex with its exact coordinates, in loop order), then interior
        points, each on an input triangle.
    triangles : (t, 3) int
        Counter-clockwise in the parameter plane.

    Raises
    ------
    UnfoldError
        The projection onto the plane folds over.
    SurfaceError
        Triangle could not keep the boundary (loops that cross in the plane).
    """
    vertices = np.asarray(vertices, dtype=float)
    if not loops:
        raise SurfaceError(f"surface {name!r} has no boundary loop (a closed surface); it cannot be remeshed as a "
                           "sheet — give an open surface")
    if projection is None:
        projection = SurfaceProjection.from_mesh(frame, vertices, faces, name=name)
    rings = [vertices[np.asarray(loop, dtype=np.int64)] for loop in loops]
    if split_boundary:
        rings = [subdivide_loop(ring, length) for ring in rings]
    xyz = np.vstack(rings)
    uv = frame.to_local(xyz)[:, :2]
    sizes = np.array([len(r) for r in rings])
    starts = np.cumsum(sizes) - sizes
    index = np.arange(len(xyz))
    nxt = index + 1
    nxt[starts + sizes - 1] = starts
    segments = np.column_stack([index, nxt])
    holes = np.array([hole_seed(uv[s:s + k], name) for s, k in zip(starts[1:], sizes[1:])]).reshape(-1, 2)
    tri_uv, triangles = triangulate(uv, segments, length=length, min_angle=min_angle, snap=snap, name=name,
                                    holes=holes if len(holes) else None)
    out = np.empty((len(tri_uv), 3))
    out[: len(xyz)] = xyz
    steiner = tri_uv[len(xyz):]
    if len(steiner):
        out[len(xyz):] = frame.to_model(np.column_stack([steiner, projection(steiner)]))
    return out, triangles
