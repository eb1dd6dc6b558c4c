"""Small helpers shared by the tests (importable as ``helpers``)."""

from __future__ import annotations

import numpy as np

UTM = (5.5e5, 7.8e6, -1e4)


def tet_face_keys(tets: np.ndarray) -> np.ndarray:
    """Sorted vertex triples of every face of every tet, shape (4m, 3)."""
    faces = np.concatenate([tets[:, [1, 2, 3]], tets[:, [0, 2, 3]], tets[:, [0, 1, 3]], tets[:, [0, 1, 2]]])
    return np.sort(faces, axis=1)
