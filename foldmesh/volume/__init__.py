"""Stage 8-9: tetrahedral meshing of a PLC and material assignment."""

from foldmesh.volume.regions import assign_materials, locate_points
from foldmesh.volume.tetgen import tetrahedralize
from foldmesh.volume.tetwild import tetrahedralize_tetwild

__all__ = ["tetrahedralize", "tetrahedralize_tetwild", "assign_materials", "locate_points"]
