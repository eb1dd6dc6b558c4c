"""Stages 5-7: intersections, conforming remesh, PLC assembly and checks."""

from foldmesh.plc.assemble import edge_incidence, weld
from foldmesh.plc.checks import check_plc, triangle_areas
from foldmesh.plc.conform import inside_box, surface_constraints
from foldmesh.plc.network import Line, insert_triple_points, intersection_lines, resample_lines

__all__ = [
    "Line", "intersection_lines", "insert_triple_points", "resample_lines",
    "surface_constraints", "inside_box", "weld", "edge_incidence", "check_plc", "triangle_areas",
]
