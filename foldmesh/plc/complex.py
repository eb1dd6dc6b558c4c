"""Stage 7: the welded, checked PLC of a model, with the wells attached as edge constraints."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from foldmesh.datatypes import PLC
from foldmesh.plc.assemble import weld
from foldmesh.plc.build import Network
from foldmesh.plc.checks import check_plc
from foldmesh.plc.seeds import check_seeds
from foldmesh.plc.wells import attach_segments
from foldmesh.tol import Tolerance

__all__ = ["AssembledPLC", "assemble_plc"]


@dataclass(frozen=True, eq=False)
class AssembledPLC:
    """The PLC that goes to the volume mesher.

    Attributes
    ----------
    plc : PLC
        Local coordinates; well segments in ``plc.segments``.
    names : dict
        Facet marker -> surface name.
    checks : list of str
        The checks that passed.
    well_ids : list of (str, (q,) int)
        Well name and the PLC vertex index of every node of each chain.
    """

    plc: PLC
    names: dict
    checks: list
    well_ids: list = field(default_factory=list)


def assemble_plc(pieces, sheets, network: Network, *, origin, tol: Tolerance, units=(),
                 names: dict | None = None) -> AssembledPLC:
    """Weld the conformed surfaces, check the PLC and attach the well chains.

    Parameters
    ----------
    pieces : list of (vertices, triangles, marker)
        From :func:`foldmesh.plc.conform.conform_surfaces`.
    sheets : list
        For the surface names and which surfaces may have free edges (finite sheets).
    network : Network
    origin : (3,) float
        For messages in model coordinates.
    tol : Tolerance
    units : sequence of UnitSpec
        Seeds in local coordinates: checked against the PLC
        (:func:`foldmesh.plc.seeds.check_seeds`) before any volume meshing.
    names : dict, optional
        Facet marker -> name where it is not the sheet's name (the pieces of a
        merged multi-piece source share a marker named after the source).

    Raises
    ------
    PLCError
        The PLC is not closed, has degenerate triangles or intersects itself.
    ModelError
        A seed lies on a surface, or two units' seeds share a compartment.
    """
    names = {s.marker: s.name for s in sheets} | dict(names or {})
    complex_ = weld(pieces, tol=tol.merge_distance)
    finite = {s.marker for s in sheets if s.finite}
    checks = check_plc(complex_, names, min_area=tol.min_area, tol=tol.intersect_distance, origin=origin,
                       allow_free=finite)
    check_seeds(complex_, units, names, tol=tol, origin=origin)
    chains = network.wells.chains
    if not chains:
        return AssembledPLC(complex_, names, checks)
    vertices, segments, node_ids = attach_segments(complex_.vertices, [c for _, c in chains], tol=tol.merge_distance)
    complex_ = PLC(vertices, complex_.triangles, complex_.markers, segments)
    return AssembledPLC(complex_, names, checks, [(name, ids) for (name, _), ids in zip(chains, node_ids)])
