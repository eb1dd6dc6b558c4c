"""Stage 8-9: tetrahedral meshing of a PLC and material assignment."""

from foldmesh.volume.regions import assign_materials, locate_points
from foldmesh.volume.tetgen import tetrahedralize

__all__ = ["tetrahedralize", "assign_materials", "locate_points"]
