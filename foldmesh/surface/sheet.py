"""A sheet: one surface as a height field over its parameter plane."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import ConvexHull

from foldmesh.datatypes import PlaneFrame
from foldmesh.surface.interpolate import HeightField
from foldmesh.geometry.resample import subdivide_loop
from foldmesh.surface.triangulate import grid_mesh, triangulate

__all__ = ["Sheet", "box_face_sheets", "working_corners", "BOX_FACE_NAMES"]

BOX_FACE_NAMES = ("domain_xmin", "domain_xmax", "domain_ymin", "domain_ymax", "domain_zmin", "domain_zmax")


@dataclass(frozen=True)
class Sheet:
    """A surface to be meshed.

    Parameters
    ----------
    name : str
    marker : int
        Facet marker of its triangles.
    role : str
        ``horizon``, ``fault`` or ``boundary``.
    frame : PlaneFrame
        Its parameter plane.
    height : HeightField or None
        Height above the plane; ``None`` for a planar sheet.
    length : float
        Target edge length.
    loops : tuple of (k, 3) float
        The surface's own closed boundary loops (outer first, then holes) for
        a surface that is not extended to the domain walls — a fault that dies
        out inside the volume, a fracture patch.  Empty: the sheet extends
        past the walls and is clipped by them.
    """

    name: str
    marker: int
    role: str
    frame: PlaneFrame
    height: HeightField | None
    length: float
    loops: tuple = ()
    #: Working meshes made so far, by region and spacing (the column stage and the intersection stage share them).
    _working: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def finite(self) -> bool:
        """Whether the sheet ends at its own boundary instead of at the walls."""
        return len(self.loops) > 0

    def to_uv(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) model points -> (n, 2) parameter coordinates."""
        return self.frame.to_local(points)[:, :2]

    def lift(self, uv: np.ndarray) -> np.ndarray:
        """(n, 2) parameter points -> (n, 3) points on the surface."""
        uv = np.asarray(uv, dtype=float)
        w = self.height(uv) if self.height is not None else np.zeros(len(uv))
        return self.frame.to_model(np.column_stack([uv, w]))

    #: How the parameter plane was made, for summary.json.
    unfold = "pca"

    def offset(self, points: np.ndarray) -> np.ndarray:
        """Signed height of (n, 3) points above the sheet along its normal, shape (n,).

        Its sign tells on which side of the sheet a point lies (hanging wall or
        footwall of a fault).
        """
        local = self.frame.to_local(points)
        w = self.height(local[:, :2]) if self.height is not None else 0.0
        return local[:, 2] - w

    def distance_to_data(self, uv: np.ndarray) -> np.ndarray:
        """Distance in the parameter plane from each (m, 2) point to the nearest data point; 0 for planar sheets."""
        uv = np.asarray(uv, dtype=float)
        return self.height.distance_to_data(uv) if self.height is not None else np.zeros(len(uv))

    def outline(self, corners: np.ndarray, length: float) -> np.ndarray:
        """The closed outer outline of the region to triangulate, in the parameter plane.

        The convex hull of the projected ``corners`` (k, 3) (the grown domain
        box), resampled at ``length``; counter-clockwise, first point not
        repeated.  Every intersection line of the sheet lies inside it.
        """
        uv = self.to_uv(corners)
        return subdivide_loop(uv[ConvexHull(uv).vertices], length)

    def rings(self, spacing: float) -> list[np.ndarray]:
        """The loops of a finite sheet, each subdivided at ``spacing``: list of (k, 3) points.

        They are exactly the boundary of :meth:`working_mesh`, so intersection
        lines of the working mesh end on their edges.
        """
        return [self.lift(subdivide_loop(self.to_uv(loop), spacing)) for loop in self.loops]

    def working_mesh(self, corners: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
        """A grid mesh of the sheet covering the projection of ``corners`` (k, 3).

        Planar sheets need only two triangles, curved ones a grid of ``spacing``
        (a finite sheet: its loop triangulated at ``spacing``).  Made once per
        region and spacing (the arrays are read-only: they are shared).
        """
        key = (None if self.finite or corners is None else np.asarray(corners, dtype=float).tobytes(),
               float(spacing))
        if key not in self._working:
            vertices, triangles = self._working_mesh(corners, spacing)
            vertices.flags.writeable = triangles.flags.writeable = False
            self._working[key] = (vertices, triangles)
        return self._working[key]

    def _working_mesh(self, corners: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
        if self.finite:
            ring = subdivide_loop(self.to_uv(self.loops[0]), spacing)
            index = np.arange(len(ring))
            uv, triangles = triangulate(ring, np.column_stack([index, np.roll(index, -1)]), length=spacing,
                                        min_angle=20.0, name=self.name)
            return self.lift(uv), triangles
        uv = self.to_uv(corners)
        lower, upper = uv.min(axis=0), uv.max(axis=0)
        step = spacing if self.height is not None else float(np.max(upper - lower))
        grid_uv, triangles = grid_mesh(lower, upper, step)
        return self.lift(grid_uv), triangles


def working_corners(box, length: float, tol) -> np.ndarray:
    """The corners (8, 3) of the region the working meshes cover: the domain grown by ``tol.working_reach`` times
    ``length``, the longest refine length of the model's surfaces and walls (see :func:`foldmesh.plc.build_network`).
    """
    return box.grown(tol.working_reach * length).corners


def box_face_sheets(lower, upper, *, first_marker: int, length: float) -> list[Sheet]:
    """The six faces of a box as planar sheets, normals pointing outwards.

    Order and names follow :data:`BOX_FACE_NAMES`.
    """
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    center = 0.5 * (lower + upper)
    sheets = []
    for k, name in enumerate(BOX_FACE_NAMES):
        axis, side = divmod(k, 2)
        normal = np.zeros(3)
        normal[axis] = 1.0 if side else -1.0
        origin = center.copy()
        origin[axis] = upper[axis] if side else lower[axis]
        e1 = np.zeros(3)
        e1[(axis + 1) % 3] = 1.0
        e2 = np.cross(normal, e1)
        frame = PlaneFrame(origin, np.vstack([e1, e2, normal]))
        sheets.append(Sheet(name, first_marker + k, "boundary", frame, None, length))
    return sheets
