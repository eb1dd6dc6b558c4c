"""Stage 10: reports — the facts of a mesh, TetGen against TetWild, self-contained HTML pages."""

from foldmesh.report.compare import VOLUME_TOLERANCE, Comparison, compare, write_comparison
from foldmesh.report.facts import boundary_distance, mesh_facts
from foldmesh.report.single import read_mesh_folder, write_report

__all__ = ["compare", "Comparison", "write_comparison", "write_report", "read_mesh_folder", "mesh_facts",
           "boundary_distance", "VOLUME_TOLERANCE"]
