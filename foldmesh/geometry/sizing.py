"""Element size bounds from a target edge length: the one place a length becomes an area or a volume.

Triangle and TetGen bound element size by area and volume, while a model
asks for a target edge length ``L``.  The bound is the size of the regular
element of edge ``L``: a mesher that refines until every element is below it
produces elements whose edges are about ``L`` (shorter where the quality
bound or the geometry needs it, never much longer).
"""

from __future__ import annotations

import numpy as np

__all__ = ["max_triangle_area", "max_tet_volume"]


def max_triangle_area(length: float) -> float:
    """Triangle's area bound for edge ``length``: an equilateral triangle, ``sqrt(3) / 4 * L**2``.

    ``sqrt(3) / 4`` is its area over its squared side (base ``L``, height
    ``sqrt(3) / 2 * L``).
    """
    return np.sqrt(3.0) / 4.0 * length**2


def max_tet_volume(length: float) -> float:
    """TetGen's volume bound for edge ``length``: a regular tetrahedron, ``L**3 * sqrt(2) / 12``.

    ``sqrt(2) / 12`` is its volume over its cubed edge (base area
    ``sqrt(3) / 4 * L**2`` times height ``sqrt(2 / 3) * L``, over 3).
    """
    return length**3 * np.sqrt(2) / 12
