"""foldmesh: geological point clouds and surfaces to marked, material-tagged tetrahedral meshes.

The public API::

    model = foldmesh.load_model("model.toml")
    result = foldmesh.mesh(model)
    result.write("out/")

Heavy modules load on first use, so that ``import foldmesh`` (and the
TetGen child process) start fast.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

__all__ = ["__version__", "load_model", "mesh", "MeshResult", "Model", "PointCloud", "FoldmeshError"]

_LAZY = {
    "load_model": "foldmesh.model",
    "Model": "foldmesh.model",
    "PointCloud": "foldmesh.datatypes",
    "mesh": "foldmesh.pipeline",
    "MeshResult": "foldmesh.pipeline",
    "FoldmeshError": "foldmesh.errors",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'foldmesh' has no attribute {name!r}")
