"""Checks of an assembled PLC before it goes to the volume mesher.

TetGen can abort the whole process on a PLC that is not conforming, so the
PLC is checked first and every failure names the surfaces involved.
"""

from __future__ import annotations

import numpy as np

from foldmesh.datatypes import PLC
from foldmesh.errors import PLCError
from foldmesh.plc.assemble import edge_incidence
from foldmesh.geometry.intersect import self_intersections
from foldmesh.geometry.quality import triangle_areas

__all__ = ["check_plc", "triangle_areas"]


def check_plc(
    plc: PLC,
    names: dict[int, str],
    *,
    min_area: float,
    tol: float,
    allow_free: set[int] = frozenset(),
    origin=(0.0, 0.0, 0.0),
) -> list[str]:
    """Check that the PLC is closed, non-degenerate and free of self-intersections.

    Parameters
    ----------
    plc : PLC
    names : dict
        Surface name of each facet marker, for messages.
    min_area : float
        Triangles smaller than this are degenerate.
    tol : float
        Absolute tolerance of the intersection kernel.
    allow_free : set of int
        Markers whose surfaces may end inside the volume (finite faults).
    origin : (3,) float
        Added to locations in messages, for a PLC in local coordinates.

    Returns
    -------
    list of str
        Names of the checks that passed.

    Raises
    ------
    PLCError
        Naming the check, the surfaces and a location.
    """
    v, t, m = plc.vertices, plc.triangles, plc.markers
    origin = np.asarray(origin, dtype=float)
    area = triangle_areas(v, t)
    bad = area <= min_area
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise PLCError(f"{int(bad.sum())} degenerate triangle(s) in the PLC, first on surface {names[int(m[i])]!r} "
                       f"near {(v[t[i]].mean(axis=0) + origin).round(3).tolist()}; refine_length may be too small for the data")
    edges, counts, tri_edges = edge_incidence(t)
    free = counts == 1
    if np.any(free):
        owners = np.isin(tri_edges, np.flatnonzero(free)).any(axis=1)
        free_markers = set(np.unique(m[owners]).tolist()) - set(allow_free)
        if free_markers:
            where = v[edges[np.flatnonzero(free)[0]]].mean(axis=0) + origin
            surfaces = sorted(names[k] for k in free_markers)
            raise PLCError(f"the PLC is not closed: {int(free.sum())} edge(s) belong to one triangle only, on "
                           f"surface(s) {surfaces}, first near {where.round(3).tolist()}; the surface ends inside "
                           "the domain — extend it to the domain walls or to the surface that bounds it")
    pairs = self_intersections(v, t, tol=tol)
    if len(pairs):
        a, b = pairs[0]
        where = v[t[a]].mean(axis=0) + origin
        involved = sorted({names[int(m[a])], names[int(m[b])]})
        raise PLCError(f"the PLC intersects itself: {len(pairs)} triangle pair(s), first between surface(s) "
                       f"{involved} near {where.round(3).tolist()}; the surfaces meet where no intersection line "
                       "was found — check that they do not touch tangentially, or lower refine_length")
    return ["non_degenerate", "closed", "no_self_intersections"]
