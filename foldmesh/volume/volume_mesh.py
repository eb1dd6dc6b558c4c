"""What a volume mesher returns: tetrahedra, their compartments, and the mesh faces on the PLC."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foldmesh.errors import MeshingError

__all__ = ["VolumeMesh"]

#: Field -> (dtype, width; None for one value per row).
_FIELDS = {"points": (float, 3), "tets": (np.int64, 4), "attributes": (float, None),
           "faces": (np.int64, 3), "face_markers": (np.int64, None), "face_tets": (np.int64, 2)}


@dataclass(frozen=True, eq=False)
class VolumeMesh:
    """A tetrahedral mesh of a PLC, before materials are assigned.

    Parameters
    ----------
    points : (n, 3) float
        The PLC's vertices first, at their exact coordinates (TetGen), then
        the points the mesher added.
    tets : (m, 4) int
        Positively oriented.
    attributes : (m,) float
        Region attribute of each tetrahedron: one value per closed compartment.
    faces : (k, 3) int
        Mesh triangles on PLC facets (and, from TetGen, on the hull).
    face_markers : (k,) int
        Facet marker of each face (0: on no facet).
    face_tets : (k, 2) int
        Tetrahedra on either side of each face; -1 where there is none.
    mesher_seconds : float, optional
        Wall time of the mesher's own call (without starting its process and passing the arrays).
    """

    points: np.ndarray
    tets: np.ndarray
    attributes: np.ndarray
    faces: np.ndarray
    face_markers: np.ndarray
    face_tets: np.ndarray
    mesher_seconds: float | None = None

    def __post_init__(self) -> None:
        for name, (dtype, width) in _FIELDS.items():
            array = np.asarray(getattr(self, name), dtype=dtype)
            if array.ndim != (1 if width is None else 2) or (width is not None and array.shape[1] != width):
                shape = "(n,)" if width is None else f"(n, {width})"
                raise MeshingError(f"the volume mesher returned {name} of shape {array.shape}, expected {shape}")
            object.__setattr__(self, name, array)
        if len(self.attributes) != len(self.tets):
            raise MeshingError(f"the volume mesher returned {len(self.tets)} tets but {len(self.attributes)} "
                               "region attributes")
        if not (len(self.faces) == len(self.face_markers) == len(self.face_tets)):
            raise MeshingError("the volume mesher returned faces, face markers and face tets of different lengths")
