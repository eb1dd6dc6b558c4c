"""Tolerances relative to the size of the model, and every other relative factor used as a tolerance.

All geometric comparisons in foldmesh go through a :class:`Tolerance` built
from the model's bounding box, so that a model at UTM coordinates
(x ~ 5e5, y ~ 7e6) behaves exactly like the same model in a unit box.  Its
fields are relative: to the model's diagonal (``merge`` ... ``envelope``), or
to the quantity the field's description names (a surface's refine length, the
domain's volume, the point spacing).  The module constants below are the few
tolerances used where no model :class:`Tolerance` is at hand; each is relative
to the size named in its comment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foldmesh.errors import InputError

__all__ = [
    "LOOP_SNAP",
    "ARRANGEMENT_PASSES",
    "PLANAR_MESH",
    "Tolerance",
    "EDGE_ON_AREA",
    "VERTEX_SLACK",
    "COINCIDENT_SPACING",
    "DOUBLED_SPACING",
    "TRIPLE_POINT_REACH",
    "EXTENDED_AREA",
    "FACE_CONTACT",
    "FACE_CONTACT_AREA",
    "OPTIMIZED_VOLUME",
    "COLUMN_FOOTPRINT",
    "COLUMN_NOISE",
    "WELL_LINE_SNAP",
]

#: Relative area (to the squared extent of a triangulated surface in its parameter plane) below which an input
#: triangle is seen edge-on there, so the projection is not one-to-one.  A conditioning threshold of the
#: barycentric solve, not a degeneracy test of the triangle itself (that is :attr:`Tolerance.area`, relative to the
#: model): below it a point's barycentric coordinates keep fewer than 4 significant digits (1e-16 / 1e-12).
EDGE_ON_AREA = 1e-12
#: Relative distance (to the largest side of a PLC's bounding box) that TetGen may move an input vertex beyond
#: twice the snapping shift: the round-off of centring and restoring local coordinates.  More means TetGen merged
#: or moved the vertex (near-duplicate vertices).
VERTEX_SLACK = 1e-9
#: Relative distance (to a cloud's point spacing) under which a neighbour is the point itself (a duplicate): it
#: gives no direction, so the angular-gap test skips it.
COINCIDENT_SPACING = 1e-9
#: Relative distance (to a cloud's point spacing) under which two consecutive vertices of a boundary loop are one
#: point visited twice: real boundary points are about one spacing apart.
DOUBLED_SPACING = 0.25
#: How far, in snap distances, a triple point found on two lines of one surface may lie from the third line: that
#: line is cut from the other two surfaces' working meshes, whose interpolation differs by far more than the snap
#: distance; farther than this, the third line is another line.
TRIPLE_POINT_REACH = 1e3
#: Relative area (to a surface's total area) above which the surface counts as extended past its data in the
#: summary: below it the "extension" is the triangulation rounding the data's boundary.
EXTENDED_AREA = 1e-3
#: Relative distance (to a line's refine length) within which a well's crossing with a surface is moved onto an
#: intersection line of that surface (it becomes a node of the line): a crossing nearer than this would leave a
#: sliver between itself and the line -- a triangle below Triangle's minimum angle, since the line's segments
#: may not be split -- or a well segment nearly touching the line.  A quarter length keeps the move well inside
#: the line's own node spacing.
WELL_LINE_SNAP = 0.25
#: Relative distance (to the domain's diagonal) within which a surface's data point lies on a domain face.  Two
#: sheets this close meet in intersection lines that coincide with the face's own edges and lines, which Triangle
#: cannot mesh (it crashed on them at 1e-6 m in a 2.7 km box; 1 m below the face meshes): 1e-4 is well above the
#: data grid and the snapping, and well below any practical refine length.
FACE_CONTACT = 1e-4
#: Area (in squared refine lengths of the surface) of its data on a domain face above which the surface lies on the
#: face over an area (refused), not tangentially (a crest touching the top: allowed).
FACE_CONTACT_AREA = 1.0
#: Relative volume change (to a compartment's volume) allowed when the optimisation stage (MMG and the local repair)
#: rewrites its tetrahedra: they must tile the same region, so the sum changes by round-off only (~1e-15); a lost or
#: moved surface triangle changes it by a tetrahedron's share, ~1e-5 at any practical refine length.
OPTIMIZED_VOLUME = 1e-9
#: Height spread (relative to its extent) of a triangulated source's vertices off their PCA plane below which it is
#: a plane: remeshing it freely keeps it exactly (round-off of real coordinates is ~1e-15), so it need not keep its
#: input triangulation (foldmesh.surface.MeshSheet.keeps_input).
PLANAR_MESH = 1e-9
#: Distance (in refine lengths of a finite surface) within which a chord of one of its lines and a chord of its own
#: boundary loop touch: Triangle cannot keep two constraints that cross or touch without a shared vertex, and a
#: node closer than this to a constraint gives triangles a thousand times smaller than asked for; the loop (a free
#: edge) then moves by at most this much onto the line (foldmesh.plc.arrangement).
LOOP_SNAP = 1e-3
#: Most passes over all surfaces the constraint arrangement makes before it stops (foldmesh.plc.arrangement): a
#: pass that changes nothing ends it (a fixed point); each pass only welds, splits and adds nodes at conflicts the
#: previous one made, so real networks settle quickly (the SCEC faults and pairs at 8 to 1 km: at most three passes,
#: the last one changing nothing).
ARRANGEMENT_PASSES = 12
#: How far (in a horizon's median data spacing) from its nearest data point a place still counts as covered by its
#: data, when the stratigraphic column compares two horizons where both have data: beyond a few spacings the fit
#: is interpolation across a gap, which is what the column may overrule.
COLUMN_FOOTPRINT = 3.0
#: How many times the two fits' data misfits (rms) a data point may lie on the wrong side of another horizon and
#: still count as on it (noise at a pinch-out), for the column's checks; 0 misfit (exact fits) leaves the snap
#: distance.
COLUMN_NOISE = 3.0


@dataclass(frozen=True)
class Tolerance:
    """Scale-relative tolerances of one model.

    Parameters
    ----------
    scale : float
        Length of the bounding-box diagonal of the model, in model units.
    merge : float
        Relative distance below which two vertices are the same vertex: far
        above the round-off of coordinates (~1e-16 relative), far below any
        refine length, so welding never joins two real vertices.
    intersect : float
        Relative distance used by the intersection kernel to decide touching:
        below :attr:`merge`, so a touch decided by the kernel welds.
    snap : float
        Relative distance within which polyline end points and triple points
        are merged: line ends computed on different surfaces differ by the
        surfaces' interpolation error, which is much larger than round-off.
    area : float
        Relative area (to ``scale**2``) below which a PLC triangle is
        degenerate: a triangle that small spans about one cell of the snapping
        :attr:`grid` (area ~ ``grid**2``), i.e. it is round-off, not geometry.
    grid : float
        Relative spacing of the grid that local coordinates are snapped to
        before Triangle and TetGen see them (see :meth:`quantize`): coarse
        enough that a translated model rounds to the same grid, fine enough
        that no geometry moves visibly (a ten-millionth of the model).
    data_grid : float
        Relative spacing of the grid that point clouds and wells are snapped to
        when they are read: data are measured far coarser than this, and the
        coarser grid makes a model at UTM coordinates read bit-identically.
    envelope : float
        Relative distance that TetWild's surface may stray from the PLC
        (fTetWild's ``epsilon``, whose default is the same 1e-3); a TetWild
        face whose vertices and centroid are this close to a PLC facet lies on
        it and takes its marker (see :mod:`foldmesh.volume.tetwild`).
    fill_volume : float
        Relative volume (to the domain box's volume) by which TetGen's
        tetrahedra may miss filling the box: TetGen keeps the walls exactly, so
        the sum differs from the box by round-off (~1e-12), while a hole or an
        overlap of one tetrahedron at any practical refine length is larger.
    line_reach : float
        How far, in refine lengths of the coarsest surface, intersection lines
        are kept past the walls: the walls then cut every line, and a line that
        ends just inside a wall is not lost to round-off.
    outline_reach : float
        How far, in the same lengths, each surface's triangulated region reaches
        past the walls: beyond :attr:`line_reach`, so every kept line lies
        inside the region Triangle meshes.
    working_reach : float
        How far, in the same lengths, the working meshes that lines are cut from
        reach past the walls: beyond :attr:`outline_reach`, so no line stops at
        the edge of a working mesh inside the outline.
    wall_clearance : float
        How far, in the surface's own refine lengths, a folded surface's working
        mesh must reach past every wall before it counts as reaching the walls
        (room for the lines kept :attr:`line_reach` past them).
    duplicate_radius : float
        Relative distance (to the point spacing of a cloud) under which data
        points are duplicates of each other and merged before fitting: scans and
        merged data sets repeat points with slightly different heights.
    """

    scale: float
    merge: float = 1e-9
    intersect: float = 1e-10
    snap: float = 1e-6
    area: float = 1e-14
    grid: float = 1e-7
    data_grid: float = 1e-6
    envelope: float = 1e-3
    fill_volume: float = 1e-6
    line_reach: float = 0.5
    outline_reach: float = 2.0
    working_reach: float = 3.0
    wall_clearance: float = 0.25
    duplicate_radius: float = 0.05

    def __post_init__(self) -> None:
        if not np.isfinite(self.scale) or self.scale <= 0:
            raise InputError(f"Tolerance scale must be a positive finite length (the model's bounding-box diagonal), "
                             f"got {self.scale!r}: check that the model's points or domain box are finite and not "
                             "all the same point")

    @classmethod
    def from_points(cls, points: np.ndarray, **kwargs) -> "Tolerance":
        """Tolerances for points of shape ``(n, 3)``: scale is their bbox diagonal."""
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or len(points) == 0:
            raise InputError(f"Tolerance.from_points needs points of shape (n, 3) with n >= 1, got {points.shape}")
        diag = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
        # All points equal: any positive scale works; a NaN diagonal is refused by __post_init__.
        return cls(scale=1.0 if diag == 0 else diag, **kwargs)

    @property
    def merge_distance(self) -> float:
        """Absolute distance under which vertices are welded."""
        return self.merge * self.scale

    @property
    def intersect_distance(self) -> float:
        """Absolute distance used by the intersection kernel."""
        return self.intersect * self.scale

    @property
    def snap_distance(self) -> float:
        """Absolute distance for snapping polyline nodes and triple points."""
        return self.snap * self.scale

    @property
    def envelope_distance(self) -> float:
        """Absolute distance TetWild's surface may stray from the PLC."""
        return self.envelope * self.scale

    @property
    def min_area(self) -> float:
        """Absolute area under which a triangle counts as degenerate."""
        return self.area * self.scale**2

    def quantum(self, grid: float | None = None) -> float:
        """Absolute snapping step: a power of two near ``grid * scale`` (default :attr:`grid`)."""
        return float(2.0 ** np.floor(np.log2((self.grid if grid is None else grid) * self.scale)))

    def quantize(self, local: np.ndarray, *, grid: float | None = None) -> np.ndarray:
        """Round coordinates relative to a local origin onto the :meth:`quantum` grid.

        Triangle and TetGen break ties between cocircular points by the last
        bits of the input; the same model translated to UTM coordinates differs
        exactly there.  Snapping local coordinates to a scale-relative grid makes
        both runs see identical input, so a translated model gives the same mesh.
        """
        q = self.quantum(grid)
        return np.round(np.asarray(local, dtype=float) / q) * q
