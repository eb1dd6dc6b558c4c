"""Stage 8-9: tetrahedral meshing of a PLC and material assignment."""

from foldmesh.volume.checks import check_volume, well_report
from foldmesh.volume.mesh import MESHER_NAMES, mesh_volume, optimize_volume
from foldmesh.volume.optimization import OPTIMIZERS, Optimized, optimize
from foldmesh.volume.regions import Regions, assign_materials, bounding_surfaces, find_regions, locate_points
from foldmesh.volume.tetgen import tetrahedralize
from foldmesh.volume.tetwild import tetrahedralize_tetwild
from foldmesh.volume.volume_mesh import VolumeMesh

__all__ = ["VolumeMesh", "mesh_volume", "MESHER_NAMES", "find_regions", "Regions", "bounding_surfaces", "check_volume", "well_report", "tetrahedralize", "tetrahedralize_tetwild", "assign_materials", "locate_points", "optimize", "optimize_volume", "Optimized", "OPTIMIZERS"]
