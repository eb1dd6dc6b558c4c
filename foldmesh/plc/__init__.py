"""Stages 5-7: intersections, conforming remesh, PLC assembly and checks."""

from foldmesh.plc.build import Network, build_network
from foldmesh.plc.complex import AssembledPLC, assemble_plc
from foldmesh.plc.conform import conform_surfaces
from foldmesh.plc.assemble import edge_incidence, weld
from foldmesh.plc.checks import check_plc, triangle_areas
from foldmesh.plc.conform import surface_constraints
from foldmesh.plc.network import Line, insert_triple_points, intersection_lines, loop_lines, resample_lines
from foldmesh.plc.wells import attach_segments, segment_triangle_crossings, well_nodes

__all__ = [
    "Network", "build_network", "conform_surfaces", "AssembledPLC", "assemble_plc",
    "Line", "intersection_lines", "insert_triple_points", "resample_lines", "loop_lines",
    "surface_constraints", "well_nodes", "attach_segments", "segment_triangle_crossings", "weld", "edge_incidence", "check_plc", "triangle_areas",
]
