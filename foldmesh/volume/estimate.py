"""How big a mesh a model asks for, estimated before any expensive stage, and the limit it must stay under.

A refine length of 1 m in a kilometre box, or a ``max_volume`` of 1e-3, asks
for billions of elements: the run would not finish, or would take the
machine's memory with it.  :func:`estimate_size` predicts the counts from the
model alone (areas and volumes over the element sizes of
:mod:`foldmesh.geometry.sizing`), and :func:`check_size` refuses a model above
``[mesh] max_elements`` or above the machine's memory, with the estimate and
the setting to change.  The factors below were measured on the demos
(see the README, *Size estimate*); the estimate is meant to be an upper
bound of the real counts within a small factor, not a prediction to 1 %.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from foldmesh.datatypes import Polyline, TriSurface
from foldmesh.errors import ModelError
from foldmesh.geometry.sizing import max_tet_volume, max_triangle_area
from foldmesh.model import Box, Model

__all__ = ["SizeEstimate", "estimate_size", "check_size", "physical_memory"]

#: Triangles of a quality triangulation per equilateral triangle of the area bound (Triangle refines below the
#: bound and adds triangles at constraints: 1.3-1.9 measured on the demos).
TRIANGLE_FACTOR = 2.0
#: Tetrahedra of a TetGen quality mesh per regular tetrahedron of the volume bound (1.8 measured on the demos).
TET_FACTOR = 2.5
#: Tetrahedra per surface triangle: the layer TetGen grades away from a finely meshed surface (fracture demo).
TETS_PER_TRIANGLE = 6.0
#: Tetrahedra per well node: a node is a fixed vertex with a segment on each side, which TetGen surrounds with a
#: shell of small tetrahedra whatever max_volume asks (97 measured: a 1 km well at 0.5 m in a 2 x 1.5 x 1 km box).
TETS_PER_WELL_NODE = 120.0
#: Triangles of the grid working meshes (spacing half a refine length, reaching past the walls) per final triangle.
WORKING_FACTOR = 4.0
#: Peak memory (bytes) per tetrahedron: TetGen's own structures, the arrays copied back, regions and quality
#: (measured peak resident size of the volume stage over tets on the demos: 0.6-0.8 kB).
BYTES_PER_TET = 1200
#: Peak memory (bytes) per surface triangle: working meshes, intersection candidates, Triangle's copies.
BYTES_PER_TRIANGLE = 1500
#: Memory of the interpreter with numpy, scipy, numba and the readers loaded.
BASE_BYTES = 400 * 2**20
#: Share of the machine's physical memory a run may plan to use.
MEMORY_SHARE = 0.8


@dataclass(frozen=True)
class SizeEstimate:
    """Predicted size of a model's mesh.

    Attributes
    ----------
    surface_triangles : int
        PLC triangles of all surfaces, the domain faces included.
    tets : int
    well_nodes : int
    memory_bytes : int
        Peak memory of the run.
    max_elements : int
        The limit it is checked against (``[mesh] max_elements``).
    """

    surface_triangles: int
    tets: int
    well_nodes: int
    memory_bytes: int
    max_elements: int

    @property
    def elements(self) -> int:
        """Tetrahedra + surface triangles + well nodes: what ``max_elements`` bounds."""
        return self.surface_triangles + self.tets + self.well_nodes

    def describe(self) -> str:
        """One line: the counts and the memory."""
        return (f"~{_count(self.surface_triangles)} surface triangles, ~{_count(self.tets)} tetrahedra, "
                f"~{_count(self.well_nodes)} well nodes, ~{_bytes(self.memory_bytes)} of memory")


def estimate_size(model: Model, data, wells=(), *, box: Box | None = None) -> SizeEstimate:
    """The size of the mesh ``model`` asks for, from its loaded data.

    Parameters
    ----------
    model : Model
    data : sequence of PointCloud or TriSurface
        Each surface's data (any frame), in model order.
    wells : sequence of Polyline
    box : Box, optional
        The domain in the frame of ``data``; the model's by default.

    Returns
    -------
    SizeEstimate
    """
    box = box or model.require_domain()
    extent = box.extent
    faces = 2.0 * (extent[0] * extent[1] + extent[1] * extent[2] + extent[2] * extent[0])
    triangles = faces / max_triangle_area(model.mesh.refine_length)
    for spec, item in zip(model.surfaces, data):
        triangles += _surface_area(item, box, extend=spec.extend) / max_triangle_area(model.refine_length(spec))
    triangles *= TRIANGLE_FACTOR
    max_volume = model.mesh.max_volume or max_tet_volume(model.mesh.refine_length)
    tets = TET_FACTOR * box.volume / max_volume + TETS_PER_TRIANGLE * triangles
    nodes = 0.0
    for spec, well in zip(model.wells, wells):
        points = well.points if isinstance(well, Polyline) else np.asarray(well, dtype=float)
        length = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
        nodes += len(points) + length / (spec.refine_length or model.mesh.refine_length)
    tets += TETS_PER_WELL_NODE * nodes
    memory = BASE_BYTES + BYTES_PER_TET * tets + BYTES_PER_TRIANGLE * WORKING_FACTOR * triangles
    return SizeEstimate(_int(triangles), _int(tets), _int(nodes), _int(memory), model.mesh.max_elements)


def check_size(estimate: SizeEstimate, *, memory: int | None = None) -> None:
    """Refuse a model whose estimate exceeds ``max_elements`` or the machine's memory.

    Parameters
    ----------
    estimate : SizeEstimate
    memory : int, optional
        Bytes the run may use; :data:`MEMORY_SHARE` of :func:`physical_memory` by default.

    Raises
    ------
    ModelError
        Giving the estimate, the limit and the settings to change.
    """
    fix = ("raise [mesh] refine_length (or a surface's or well's refine_length) or max_volume")
    if estimate.elements > estimate.max_elements:
        raise ModelError(f"the mesh would have {estimate.describe()} — {_count(estimate.elements)} elements, more than "
                         f"[mesh] max_elements = {estimate.max_elements} (--max-elements): {fix}, or raise "
                         "max_elements if the machine can take it")
    memory = memory if memory is not None else int(MEMORY_SHARE * physical_memory())
    if memory and estimate.memory_bytes > memory:
        raise ModelError(f"the mesh would have {estimate.describe()}, more than this machine's "
                         f"{_bytes(memory)} ({100 * MEMORY_SHARE:.0f} % of its memory): {fix}")


def physical_memory() -> int:
    """Bytes of physical memory of the machine; 0 when unknown."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return 0


def _surface_area(data, box: Box, *, extend: bool) -> float:
    """Area of a surface inside the box: its data's there, or for one extended to the walls its cross-section."""
    if isinstance(data, TriSurface):
        v, f = data.vertices, data.faces
        return 0.5 * float(np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1).sum())
    points = np.asarray(data.points, dtype=float)
    inside = points[box.contains(points)]
    points = inside if len(inside) >= 3 else points[:0]
    if len(points) == 0:
        return box.volume / float(box.extent.min()) if extend else 0.0  # no data inside: at most a cross-section
    centred = points - points.mean(axis=0)
    _, _, axes = np.linalg.svd(centred[:: max(1, len(points) // 20000)], full_matrices=False)
    uv = centred @ axes[:2].T
    data_area = float(np.prod(np.ptp(uv, axis=0)))  # the data's bounding rectangle in their plane
    if not extend:
        return data_area
    # A plane with unit normal n cuts the box in an area of about volume / width along n.
    width = float(np.abs(axes[2]) @ box.extent)
    return max(data_area, box.volume / max(width, 1e-300))


def _int(value: float) -> int:
    return int(min(value, 2**62)) if np.isfinite(value) else 2**62


def _count(n: int) -> str:
    return f"{n:,}" if n < 10**7 else f"{n:.3g}"


def _bytes(n: int) -> str:
    for unit, size in (("TB", 2**40), ("GB", 2**30), ("MB", 2**20)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 2**10:.3g} kB"
