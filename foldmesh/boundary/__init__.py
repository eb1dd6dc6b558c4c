"""Stage 2: boundary loops of surfaces in the parameter plane.

Convex hull and alpha-shape loops of 2D point sets, the exact boundary loops
of triangulated surfaces, the 3D angular-gap boundary of raw clouds
(:mod:`foldmesh.boundary.angular_gap`), corner detection, and resampling of loops and
polylines at a target edge length.
"""

from foldmesh.boundary.angular_gap import GAP_NEIGHBOURS, angular_gap_loop, angular_gaps
from foldmesh.boundary.hull import ALPHA_FACTOR, alpha_loop, convex_loop, spacing
from foldmesh.boundary.loop import corners, loop_area, points_in_loop, resample_loop, resample_polyline
from foldmesh.boundary.mesh import boundary_edges, loop_vector_area, mesh_loops

__all__ = [
    "ALPHA_FACTOR",
    "alpha_loop",
    "angular_gap_loop",
    "angular_gaps",
    "GAP_NEIGHBOURS",
    "boundary_edges",
    "convex_loop",
    "corners",
    "loop_area",
    "loop_vector_area",
    "mesh_loops",
    "points_in_loop",
    "resample_loop",
    "resample_polyline",
    "spacing",
]
