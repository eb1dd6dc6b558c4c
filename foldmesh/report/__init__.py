"""Stage 10: reports — the facts of a mesh, TetGen against TetWild, self-contained HTML pages.

The report renders facts it is given; running the meshers belongs to the
pipeline (:func:`foldmesh.pipeline.compare`).
"""

from foldmesh.report.compare import COMPARED, VOLUME_TOLERANCE, Comparison, compare_meshes, write_comparison
from foldmesh.report.facts import boundary_distance, mesh_facts
from foldmesh.report.single import MeshFolder, read_mesh_folder, write_report

__all__ = ["compare_meshes", "Comparison", "write_comparison", "write_report", "read_mesh_folder", "MeshFolder",
           "mesh_facts", "boundary_distance", "VOLUME_TOLERANCE", "COMPARED"]
