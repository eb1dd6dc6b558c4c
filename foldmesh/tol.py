"""Tolerances relative to the size of the model.

All geometric comparisons in foldmesh go through a :class:`Tolerance` built
from the model's bounding box, so that a model at UTM coordinates
(x ~ 5e5, y ~ 7e6) behaves exactly like the same model in a unit box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Tolerance"]


@dataclass(frozen=True)
class Tolerance:
    """Scale-relative tolerances of one model.

    Parameters
    ----------
    scale : float
        Length of the bounding-box diagonal of the model, in model units.
    merge : float
        Relative distance below which two vertices are the same vertex.
    intersect : float
        Relative distance used by the intersection kernel to decide touching.
    snap : float
        Relative distance within which polyline end points and triple points
        are merged.
    area : float
        Relative area (to ``scale**2``) below which a triangle is degenerate.
    grid : float
        Relative spacing of the grid that local coordinates are snapped to
        before Triangle and TetGen see them (see :meth:`snap`).
    envelope : float
        Relative distance that TetWild's surface may stray from the PLC
        (fTetWild's ``epsilon``, whose default is the same 1e-3); a TetWild
        face whose vertices and centroid are this close to a PLC facet lies on
        it and takes its marker (see :mod:`foldmesh.volume.tetwild`).
    """

    scale: float
    merge: float = 1e-9
    intersect: float = 1e-10
    snap: float = 1e-6
    area: float = 1e-14
    grid: float = 1e-7
    data_grid: float = 1e-6
    envelope: float = 1e-3

    def __post_init__(self) -> None:
        if not np.isfinite(self.scale) or self.scale <= 0:
            raise ValueError(f"Tolerance scale must be a positive finite length, got {self.scale!r}")

    @classmethod
    def from_points(cls, points: np.ndarray, **kwargs) -> "Tolerance":
        """Tolerances for points of shape ``(n, 3)``: scale is their bbox diagonal."""
        points = np.asarray(points, dtype=float)
        diag = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
        return cls(scale=diag if diag > 0 else 1.0, **kwargs)

    @property
    def merge_distance(self) -> float:
        """Absolute distance under which vertices are welded."""
        return self.merge * self.scale

    @property
    def intersect_distance(self) -> float:
        """Absolute distance used by the intersection kernel."""
        return self.intersect * self.scale

    @property
    def snap_distance(self) -> float:
        """Absolute distance for snapping polyline nodes and triple points."""
        return self.snap * self.scale

    @property
    def envelope_distance(self) -> float:
        """Absolute distance TetWild's surface may stray from the PLC."""
        return self.envelope * self.scale

    @property
    def min_area(self) -> float:
        """Absolute area under which a triangle counts as degenerate."""
        return self.area * self.scale**2

    def quantum(self, grid: float | None = None) -> float:
        """Absolute snapping step: a power of two near ``grid * scale`` (default :attr:`grid`)."""
        return float(2.0 ** np.floor(np.log2((self.grid if grid is None else grid) * self.scale)))

    def quantize(self, local: np.ndarray, *, grid: float | None = None) -> np.ndarray:
        """Round coordinates relative to a local origin onto the :meth:`quantum` grid.

        Triangle and TetGen break ties between cocircular points by the last
        bits of the input; the same model translated to UTM coordinates differs
        exactly there.  Snapping local coordinates to a scale-relative grid makes
        both runs see identical input, so a translated model gives the same mesh.
        """
        q = self.quantum(grid)
        return np.round(np.asarray(local, dtype=float) / q) * q
