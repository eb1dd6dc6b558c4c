"""Stage 8-9: tetrahedral meshing of a PLC and material assignment.

The names below load on first use: the mesher's child process runs
``python -m foldmesh.volume.tetgen_worker``, which imports this package
first, and should not pay for scipy, numba and the PLC stage on every run.
"""

from __future__ import annotations

import importlib

__all__ = ["SizeEstimate", "estimate_size", "check_size", "VolumeMesh", "mesh_volume", "MESHER_NAMES", "find_regions", "Regions", "bounding_surfaces",
           "check_volume", "well_report", "tetrahedralize", "tetrahedralize_tetwild", "assign_materials",
           "locate_points", "optimize", "optimize_volume", "Optimized", "OPTIMIZERS"]

_LAZY = {
    "SizeEstimate": "foldmesh.volume.estimate",
    "estimate_size": "foldmesh.volume.estimate",
    "check_size": "foldmesh.volume.estimate",
    "check_volume": "foldmesh.volume.checks",
    "well_report": "foldmesh.volume.checks",
    "MESHER_NAMES": "foldmesh.volume.mesh",
    "mesh_volume": "foldmesh.volume.mesh",
    "optimize_volume": "foldmesh.volume.mesh",
    "optimize": "foldmesh.volume.optimization",
    "Optimized": "foldmesh.volume.optimization",
    "OPTIMIZERS": "foldmesh.volume.optimization",
    "Regions": "foldmesh.volume.regions",
    "assign_materials": "foldmesh.volume.regions",
    "bounding_surfaces": "foldmesh.volume.regions",
    "find_regions": "foldmesh.volume.regions",
    "locate_points": "foldmesh.volume.regions",
    "tetrahedralize": "foldmesh.volume.tetgen",
    "tetrahedralize_tetwild": "foldmesh.volume.tetwild",
    "VolumeMesh": "foldmesh.volume.volume_mesh",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'foldmesh.volume' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
