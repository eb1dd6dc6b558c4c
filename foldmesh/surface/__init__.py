"""Stage 4: a surface from its boundary and constraints.

Height fields over a parameter plane are fitted to the data
(:mod:`foldmesh.surface.interpolate`) and constrained Delaunay triangulations
are made in the plane and lifted back (:mod:`foldmesh.surface.triangulate`).
"""

from foldmesh.surface.column import Column, resolve_column
from foldmesh.surface.fit import bound_folds, fault_blocks, fit_surface, kept_side
from foldmesh.surface.fitted import FittedSurface
from foldmesh.surface.interpolate import HeightField, fit_height, merge_duplicates
from foldmesh.surface.mapped import MappedSheet, SurfaceMap, fit_map
from foldmesh.surface.mesh_sheet import MeshSheet
from foldmesh.surface.project import SurfaceProjection, remesh
from foldmesh.surface.sheet import BOX_FACE_NAMES, Sheet, box_face_sheets
from foldmesh.surface.triangulate import grid_mesh, triangulate

__all__ = ["fit_surface", "fault_blocks", "bound_folds", "resolve_column", "Column", "kept_side", "FittedSurface", "HeightField", "fit_height", "merge_duplicates", "triangulate", "grid_mesh", "Sheet", "box_face_sheets", "BOX_FACE_NAMES",
           "MeshSheet", "SurfaceProjection", "remesh", "MappedSheet", "SurfaceMap", "fit_map"]
