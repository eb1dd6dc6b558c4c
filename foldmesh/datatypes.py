"""Small frozen dataclasses, one per domain concept.

They hold plain numpy arrays, check their shapes in ``__post_init__`` and are
never mutated: every stage returns new objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from foldmesh.errors import InputError

__all__ = ["PointCloud", "TriSurface", "Polyline", "Boundary", "PLC", "TetMesh"]


# (dtype, ndim, width) of each kind of array the dataclasses hold.
_XYZ = (float, 2, 3)  # coordinates, (n, 3)
_TRIPLES = (np.int64, 2, 3)  # triangles, (m, 3)
_QUADS = (np.int64, 2, 4)  # tetrahedra, (m, 4)
_PAIRS = (np.int64, 2, 2)  # segments or face-to-tet pairs, (m, 2)
_IDS = (np.int64, 1, None)  # markers, material ids, indices, (m,)
_VECTOR = (float, 1, 3)  # one point or direction, (3,)


def _frozen_array(value, name: str, *, dtype, ndim: int, width: int | None, owner: str = "") -> np.ndarray:
    """A read-only copy of ``value`` as ``dtype``, after checking its shape; ``owner`` names the object in errors."""
    shape = (f"({width},)" if width else "(n,)") if ndim == 1 else f"(n, {width})"
    where = f"{owner}: " if owner else ""
    try:
        array = np.array(value, dtype=dtype, copy=True)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}{name} must be an array of shape {shape} of numbers ({exc})") from None
    if array.ndim != ndim or (width is not None and array.shape[-1] != width):
        raise InputError(f"{where}{name} must have shape {shape}, got {array.shape}")
    array.setflags(write=False)
    return array


def _freeze(obj, owner: str, **kinds) -> None:
    """Replace each named field of the frozen ``obj`` by a checked read-only array of its kind (``_XYZ`` ...)."""
    for name, (dtype, ndim, width) in kinds.items():
        array = _frozen_array(getattr(obj, name), name, dtype=dtype, ndim=ndim, width=width, owner=owner)
        object.__setattr__(obj, name, array)


def _owner(kind: str, name: str) -> str:
    return f"{kind} {name!r}" if name else kind


@dataclass(frozen=True)
class PointCloud:
    """Scattered points of one surface.

    Parameters
    ----------
    points : (n, 3) float
        Coordinates.
    name : str
        Where the points came from (surface name or file), used in messages.
    """

    points: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        _freeze(self, _owner("PointCloud", self.name), points=_XYZ)

    def __len__(self) -> int:
        return len(self.points)


@dataclass(frozen=True)
class TriSurface:
    """A triangulated surface.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        Vertex indices of each triangle.
    name : str
    """

    vertices: np.ndarray
    faces: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        owner = _owner("TriSurface", self.name)
        _freeze(self, owner, vertices=_XYZ, faces=_TRIPLES)
        if self.faces.size and (self.faces.min() < 0 or self.faces.max() >= len(self.vertices)):
            raise InputError(f"{owner}: faces index vertices {int(self.faces.min())}..{int(self.faces.max())}, "
                             f"outside 0..{len(self.vertices) - 1}; every face must name three of its vertices")


@dataclass(frozen=True)
class Polyline:
    """An ordered chain of points, e.g. a well trajectory or an intersection line.

    Parameters
    ----------
    points : (n, 3) float
    closed : bool
        Whether the last point connects back to the first.
    name : str
    """

    points: np.ndarray
    closed: bool = False
    name: str = ""

    def __post_init__(self) -> None:
        _freeze(self, _owner("Polyline", self.name), points=_XYZ)

    @property
    def length(self) -> float:
        """Total length along the chain."""
        pts = np.vstack([self.points, self.points[:1]]) if self.closed else self.points
        return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


@dataclass(frozen=True)
class Boundary:
    """An ordered closed boundary loop of a surface.

    Parameters
    ----------
    points : (n, 3) float
        Loop vertices in order; the last connects back to the first.
    corners : (k,) int
        Indices into ``points`` of corner vertices (interior angle < 135 deg).
    """

    points: np.ndarray
    corners: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self) -> None:
        _freeze(self, "Boundary", points=_XYZ, corners=_IDS)


@dataclass(frozen=True)
class PLC:
    """A welded piecewise linear complex made of triangles.

    Parameters
    ----------
    vertices : (n, 3) float
    triangles : (m, 3) int
    markers : (m,) int
        Facet marker (surface id) of each triangle.
    segments : (e, 2) int
        Edge constraints inside the volume (well segments), vertex indices.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    markers: np.ndarray
    segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))

    def __post_init__(self) -> None:
        _freeze(self, "PLC", vertices=_XYZ, triangles=_TRIPLES, markers=_IDS, segments=_PAIRS)
        if len(self.markers) != len(self.triangles):
            raise InputError(f"PLC has {len(self.triangles)} triangles but {len(self.markers)} markers: give one "
                             "facet marker per triangle")
        if self.triangles.size and (self.triangles.min() < 0 or self.triangles.max() >= len(self.vertices)):
            raise InputError(f"PLC triangles index vertices outside 0..{len(self.vertices) - 1}")
        if self.segments.size and (self.segments.min() < 0 or self.segments.max() >= len(self.vertices)):
            raise InputError(f"PLC segments index vertices outside 0..{len(self.vertices) - 1}")


@dataclass(frozen=True)
class TetMesh:
    """A tetrahedral mesh with materials and marked faces.

    Parameters
    ----------
    points : (n, 3) float
    tets : (m, 4) int
    material_ids : (m,) int
    faces : (k, 3) int
        Triangles of the mesh that lie on PLC facets.
    facet_markers : (k,) int
    face_tets : (k, 2) int
        Tetrahedra on either side of each face; -1 where there is none.
    """

    points: np.ndarray
    tets: np.ndarray
    material_ids: np.ndarray
    faces: np.ndarray
    facet_markers: np.ndarray
    face_tets: np.ndarray

    def __post_init__(self) -> None:
        _freeze(self, "TetMesh", points=_XYZ, tets=_QUADS, material_ids=_IDS, faces=_TRIPLES, facet_markers=_IDS,
                face_tets=_PAIRS)
        if self.tets.size and (self.tets.min() < 0 or self.tets.max() >= len(self.points)):
            raise InputError(f"TetMesh tets index points outside 0..{len(self.points) - 1}")
        if len(self.material_ids) != len(self.tets):
            raise InputError(f"TetMesh has {len(self.tets)} tets but {len(self.material_ids)} material ids: give one "
                             "material id per tetrahedron")
        if not (len(self.faces) == len(self.facet_markers) == len(self.face_tets)):
            raise InputError(f"TetMesh has {len(self.faces)} faces, {len(self.facet_markers)} facet markers and "
                             f"{len(self.face_tets)} face_tets rows: they must have the same length")


@dataclass(frozen=True)
class PlaneFrame:
    """An orthonormal frame of a parameter plane.

    Parameters
    ----------
    origin : (3,) float
    axes : (3, 3) float
        Rows ``e1, e2, n``: two in-plane directions and the normal
        (right-handed).
    """

    origin: np.ndarray
    axes: np.ndarray

    def __post_init__(self) -> None:
        _freeze(self, "PlaneFrame", origin=_VECTOR, axes=_XYZ)

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) model coordinates -> (n, 3) local ``(u, v, w)``."""
        return (np.asarray(points, dtype=float) - self.origin) @ self.axes.T

    def to_model(self, local: np.ndarray) -> np.ndarray:
        """(n, 3) local ``(u, v, w)`` -> (n, 3) model coordinates."""
        return np.asarray(local, dtype=float) @ self.axes + self.origin
