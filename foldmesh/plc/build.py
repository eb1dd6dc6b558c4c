"""Stage 5 for a model: the intersection network of all its surfaces and wells.

:func:`build_network` intersects the working meshes of every pair of sheets,
inserts triple points into all three lines, closes the boundary loops of
finite sheets (with the line ends on them as shared nodes), resamples every
line at the finer of its two surfaces' lengths, and finds where the wells
cross the surfaces; a crossing next to a line of its surface is moved onto
the line (it becomes one of the line's nodes).  Both surfaces of a line later receive exactly its nodes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from foldmesh.errors import IntersectionError
from foldmesh.model import Box
from foldmesh.plc.arrangement import arrange_lines
from foldmesh.plc.network import (Line, insert_triple_points, intersection_lines, loop_lines, resample_lines,
                                  moved, onto_walls, snap_to_walls, wall_moves)
from foldmesh.plc.wells import WellChains, snap_crossings, well_chains
from foldmesh.surface import MappedSheet, MeshSheet, kept_side
from foldmesh.surface.sheet import working_corners
from foldmesh.tol import WELL_LINE_SNAP, Tolerance

__all__ = ["Network", "build_network", "check_horizon_crossings"]


@dataclass(frozen=True, eq=False)
class Network:
    """The conforming skeleton of the PLC.

    Attributes
    ----------
    lines : list of Line
        Intersection lines and the boundary loops of finite sheets, resampled.
    intersections : int
        How many of ``lines`` are intersections (the rest are loops).
    triple_points : (t, 3) float
    tips : dict
        Finite sheet index -> number of line ends on its boundary loop.
    wells : WellChains
    meshes : list of (vertices, triangles)
        The working mesh of every sheet the lines were computed on.
    """

    lines: list
    intersections: int
    triple_points: np.ndarray
    tips: dict = field(default_factory=dict)
    wells: WellChains = field(default_factory=WellChains)
    meshes: list = field(default_factory=list)


def build_network(sheets, sides: dict, box: Box, *, wells=(), well_lengths=(), origin, tol: Tolerance) -> Network:
    """Intersect every pair of sheets (and the wells with them) inside the domain.

    Parameters
    ----------
    sheets : list
        Model surfaces then the six box faces, in marker order.
    sides : dict
        From :func:`foldmesh.surface.fault_blocks`.
    box : Box
        The domain in local coordinates.
    wells : sequence of Polyline
        Trajectories in local coordinates.
    well_lengths : sequence of float
        Node spacing of each well.
    origin : (3,) float
        The local origin, for messages in model coordinates.
    tol : Tolerance

    Raises
    ------
    IntersectionError
        Two horizons cross inside the domain.
    """
    # Lines are kept a little past the walls; the working meshes reach further.
    margin = max(s.length for s in sheets)
    clip_lower = np.subtract(box.lower, tol.line_reach * margin)
    clip_upper = np.add(box.upper, tol.line_reach * margin)
    corners = working_corners(box, margin, tol)
    meshes = [s.working_mesh(corners, 0.5 * s.length) for s in sheets]
    bounds = np.array([[v.min(axis=0), v.max(axis=0)] for v, _ in meshes])
    lines = intersection_lines(meshes, bounds, clip_lower=clip_lower, clip_upper=clip_upper,
                               tol=tol.intersect_distance, quantize=tol.quantize)
    check_horizon_crossings(lines, sheets, sides, box, origin, tol)
    lines, triple = insert_triple_points(lines, [s.to_uv for s in sheets], tol=tol.snap_distance, origin=origin,
                                        names=[s.name for s in sheets])
    rings = {k: s.rings(0.5 * s.length) for k, s in enumerate(sheets) if s.finite}
    loops, tips = loop_lines(lines, rings, tol=tol.snap_distance)
    loops = _keep_mesh_vertices(loops, sheets)
    lines = resample_lines(_keep_input_crossings(lines, sheets),
                           [min(sheets[a].length, sheets[b].length) for a, b in (l.pair for l in lines)])
    loops = resample_lines(loops, [sheets[line.pair[0]].length for line in loops])
    lines, loops, _ = arrange_lines(lines, loops, sheets, tol=tol.snap_distance)
    every = lines + loops
    chains = well_chains(wells, well_lengths, meshes, box,
                         accept=lambda k, points: kept_side(points, sides.get(k, []), sheets),
                         names=[s.name for s in sheets], tol=tol)
    spacing = [min(sheets[a].length, sheets[b].length) for a, b in (line.pair for line in every)]
    chains, every = snap_crossings(chains, every, spacing, snap=WELL_LINE_SNAP, tol=tol.snap_distance)
    every = _loops_on_mapped_sheets(every, sheets)
    moves = wall_moves(every, _walls(sheets), tol=tol.merge_distance, reach=tol.snap_distance)
    every = snap_to_walls(every, box.lower, box.upper, tol=tol.merge_distance, moves=moves)
    triple = onto_walls(moved(triple, moves), box.lower, box.upper, tol=tol.merge_distance)
    return Network(every, len(lines), triple, tips, chains, meshes)


def _walls(sheets) -> dict[int, tuple[int, float]]:
    """Sheet index -> (axis, coordinate) of each wall (the box faces: planar sheets normal to an axis)."""
    walls = {}
    for k, sheet in enumerate(sheets):
        if sheet.role == "boundary":
            axis = int(np.argmax(np.abs(sheet.frame.axes[2])))
            walls[k] = (axis, float(sheet.frame.origin[axis]))
    return walls


def _keep_input_crossings(lines: list[Line], sheets) -> list[Line]:
    """Lines on a triangulated surface keep every node: each is where the line crosses an input edge.

    Every segment then lies inside one input triangle of the surface, so it
    lies on the input surface and crosses no input edge (which the conform
    stage keeps as constraints); resampling only subdivides long segments.
    """
    out = []
    for line in lines:
        if any(isinstance(sheets[k], MeshSheet) and sheets[k].keeps_input for k in line.pair):
            line = Line(line.pair, line.points, line.closed, np.arange(len(line.points), dtype=np.int64))
        out.append(line)
    return out


def _keep_mesh_vertices(loops: list[Line], sheets) -> list[Line]:
    """Loops of triangulated surfaces keep every input boundary vertex as a fixed node (boundary = "mesh")."""
    out = []
    for line in loops:
        sheet = sheets[line.pair[0]]
        if isinstance(sheet, MeshSheet):
            keep = np.flatnonzero(sheet.is_boundary_vertex(line.points))
            line = Line(line.pair, line.points, line.closed, np.union1d(line.fixed, keep).astype(np.int64))
        out.append(line)
    return out


def _loops_on_mapped_sheets(lines: list[Line], sheets) -> list[Line]:
    """The free nodes of a finite mapped sheet's loop, moved from the chords of its ring onto the sheet.

    Resampling puts nodes on the straight edges of the lifted ring; on a
    curved fold (a hinge) those chords leave the surface.  Each free node
    is lifted from its parameter point instead; fixed nodes (line ends,
    shared with other lines) keep their coordinates.
    """
    out = []
    for line in lines:
        sheet = sheets[line.pair[0]]
        if line.pair[0] == line.pair[1] and isinstance(sheet, MappedSheet):
            free = np.setdiff1d(np.arange(len(line.points)), line.fixed)
            points = line.points.copy()
            points[free] = sheet.lift(sheet.to_uv(points[free]))
            line = Line(line.pair, points, line.closed, line.fixed)
        out.append(line)
    return out


def check_horizon_crossings(lines: list[Line], sheets, sides: dict, box: Box, origin, tol: Tolerance) -> None:
    """Refuse two horizons that cross inside the domain (on the kept sides of their bounding faults).

    A pair of which one ends against the other (``sides``, from the
    stratigraphic column) meets along that line by design.

    Raises
    ------
    IntersectionError
        Naming both horizons and the first crossing point in model coordinates.
    """
    for line in lines:
        a, b = (sheets[k] for k in line.pair)
        if _ends_against(sides, *line.pair):
            continue  # one ends against the other (the stratigraphic column): the line is where it ends
        if a.role == "horizon" and b.role == "horizon":
            inside = box.contains(line.points, tol=-tol.snap_distance)
            for k in line.pair:
                inside &= kept_side(line.points, sides.get(k, []), sheets)
            if np.any(inside):
                where = line.points[np.flatnonzero(inside)[0]] + origin
                raise IntersectionError(
                    f"horizons {a.name!r} and {b.name!r} cross inside the domain near {where.round(2).tolist()}; "
                    "where data is missing their extensions meet — add data there, or trim the domain box")


def _ends_against(sides: dict, a: int, b: int) -> bool:
    return any(j == b for j, _ in sides.get(a, [])) or any(j == a for j, _ in sides.get(b, []))
