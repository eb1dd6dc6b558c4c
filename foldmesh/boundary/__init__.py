"""Stage 2: boundary loops of surfaces in the parameter plane.

Convex hull and alpha-shape loops of 2D point sets, corner detection, and
resampling of loops and polylines at a target edge length.
"""

from foldmesh.boundary.hull import ALPHA_FACTOR, alpha_loop, convex_loop, spacing
from foldmesh.boundary.loop import corners, loop_area, points_in_loop, resample_loop, resample_polyline

__all__ = [
    "ALPHA_FACTOR",
    "alpha_loop",
    "convex_loop",
    "corners",
    "loop_area",
    "points_in_loop",
    "resample_loop",
    "resample_polyline",
    "spacing",
]
