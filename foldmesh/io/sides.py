"""Which tetrahedron, and which of its sides, each marked triangle belongs to.

Simulators attach a boundary triangle to one bulk element and one local side
of it: OpenGeoSys by ``bulk_element_ids`` + ``bulk_face_ids`` (MeshLib's face
order), Exodus II by ``elem_ss`` + ``side_ss`` (the Exodus side order).  A
triangle on a domain wall has one tetrahedron; one on an internal surface
(horizon, fault) has two, and the exporters pick one side, the same for all of
them:

* the triangles of each connected piece of a surface are oriented coherently
  (across every edge that two triangles of the surface share), and the piece's
  normal is made to point **up** (+z); a vertical piece points to +x, then +y;
* the bulk element is the tetrahedron **below**, on the side the normal points
  away from.  For a horizon in normal stratigraphy that is the older unit; for
  a fault, the footwall.  The boundary triangle is wound as the face of that
  tetrahedron (outward from it), so its normal is the piece's normal.

The orientation follows the surface, not each triangle, so it stays
consistent across an overturned fold limb.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from foldmesh.errors import InputError

__all__ = [
    "OGS_TET_FACES",
    "EXODUS_TET_SIDES",
    "BulkSides",
    "bulk_sides",
    "opposite_vertex",
    "ogs_face_ids",
    "exodus_side_ids",
]

#: MeshLib's (OpenGeoSys) local faces of a 4-node tet; face ``i`` is ``bulk_face_ids == i``.
#: Measured with OGS 6.5.9 ``ExtractSurface`` on a single tetrahedron.
OGS_TET_FACES = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]], dtype=np.int64)
#: Exodus II TETRA4 sides 1..4 (row ``s - 1``), 0-based local nodes (Exodus II manual, side set numbering).
EXODUS_TET_SIDES = np.array([[0, 1, 3], [1, 2, 3], [0, 3, 2], [0, 2, 1]], dtype=np.int64)

# Each local face is named by the one vertex it does not contain.
_OGS_FACE_OF_OPPOSITE = np.array([2, 3, 1, 0], dtype=np.int64)
_EXODUS_SIDE_OF_OPPOSITE = np.array([2, 3, 1, 4], dtype=np.int64)
# A piece whose normal's z component is below this fraction of its length is
# vertical, and points to +x (then +y) instead; dimensionless.
_VERTICAL = 1e-6


class BulkSides:
    """The chosen tetrahedron of every marked triangle.

    Attributes
    ----------
    bulk : (k,) int64
        Tetrahedron of each face.
    opposite : (k,) int64
        Local index (0..3) of the vertex of ``bulk`` that is not on the face.
    nodes : (k, 3) int64
        Face vertices in the order of the bulk tetrahedron's OpenGeoSys face
        (wound outward from ``bulk``).
    """

    def __init__(self, bulk: np.ndarray, opposite: np.ndarray, nodes: np.ndarray):
        self.bulk, self.opposite, self.nodes = bulk, opposite, nodes

    @property
    def ogs_faces(self) -> np.ndarray:
        """OpenGeoSys ``bulk_face_ids`` (0..3), shape (k,)."""
        return ogs_face_ids(self.opposite)

    @property
    def exodus_sides(self) -> np.ndarray:
        """Exodus II local side numbers (1..4), shape (k,)."""
        return exodus_side_ids(self.opposite)


def ogs_face_ids(opposite: np.ndarray) -> np.ndarray:
    """MeshLib face index (0..3) of the face opposite local vertex ``opposite`` (k,)."""
    return _OGS_FACE_OF_OPPOSITE[opposite]


def exodus_side_ids(opposite: np.ndarray) -> np.ndarray:
    """Exodus TETRA4 side number (1..4) of the face opposite local vertex ``opposite`` (k,)."""
    return _EXODUS_SIDE_OF_OPPOSITE[opposite]


def opposite_vertex(tets: np.ndarray, bulk: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Local index of the vertex of tet ``bulk[i]`` that is not a vertex of ``faces[i]``.

    Parameters
    ----------
    tets : (m, 4) int
    bulk : (k,) int
        A tetrahedron of each face.
    faces : (k, 3) int

    Returns
    -------
    (k,) int64 in 0..3

    Raises
    ------
    InputError
        A face is not a face of its tetrahedron (faces and face_tets do not
        describe the same mesh).
    """
    corners = tets[bulk]
    on_face = (corners[:, :, None] == faces[:, None, :]).any(axis=2)
    bad = on_face.sum(axis=1) != 3
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"face {i} {faces[i].tolist()} is not a face of tetrahedron {int(bulk[i])} "
                         f"{corners[i].tolist()}: the faces and their face_tets do not describe the same mesh")
    return np.argmin(on_face, axis=1).astype(np.int64)


def bulk_sides(points: np.ndarray, tets: np.ndarray, faces: np.ndarray, markers: np.ndarray,
               face_tets: np.ndarray) -> BulkSides:
    """Pick one tetrahedron per marked face: the only one, or the one below the surface.

    Parameters
    ----------
    points : (n, 3) float
    tets : (m, 4) int
        Positively oriented tetrahedra.
    faces : (k, 3) int
    markers : (k,) int
        Facet marker of each face; faces with the same marker are one surface.
    face_tets : (k, 2) int
        Tetrahedra on both sides of each face, -1 for none.

    Returns
    -------
    BulkSides
    """
    faces = np.asarray(faces, dtype=np.int64)
    face_tets = np.asarray(face_tets, dtype=np.int64)
    tets = np.asarray(tets, dtype=np.int64)
    a, b, c = (points[faces[:, k]] for k in range(3))
    normals = np.cross(b - a, c - a)  # length = twice the area, so sums are area-weighted
    first = np.where(face_tets[:, 0] >= 0, face_tets[:, 0], face_tets[:, 1])
    other = np.where(face_tets[:, 0] >= 0, face_tets[:, 1], -1)
    two = other >= 0
    # Which of the two tets lies on the side the stored winding's normal points to.
    opp_first = opposite_vertex(tets, first, faces)
    apex = points[tets[first, opp_first]]
    first_above = np.einsum("ij,ij->i", normals, apex - a) > 0
    up = _upward(faces, markers, normals)
    # Keep the tet the (coherent, upward) normal points away from.
    below_is_first = first_above != up
    bulk = np.where(two & ~below_is_first, other, first)
    opposite = np.where(bulk == first, opp_first, 0)
    if np.any(bulk != first):
        swap = bulk != first
        opposite[swap] = opposite_vertex(tets, bulk[swap], faces[swap])
    local = OGS_TET_FACES[_OGS_FACE_OF_OPPOSITE[opposite]]
    nodes = np.take_along_axis(tets[bulk], local, axis=1)
    return BulkSides(bulk, opposite, nodes)


def _upward(faces: np.ndarray, markers: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Whether each face's stored winding already gives its piece's upward normal, shape (k,)."""
    k = len(faces)
    if k == 0:
        return np.zeros(0, dtype=bool)
    # Half-edges u -> v of every face, grouped by (marker, undirected edge).
    u = faces.ravel()
    v = faces[:, [1, 2, 0]].ravel()
    owner = np.repeat(np.arange(k), 3)
    lo, hi = np.minimum(u, v), np.maximum(u, v)
    _, marker_rank = np.unique(markers, return_inverse=True)
    keys = np.stack([np.repeat(marker_rank, 3), lo, hi], axis=1)
    _, group, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    group = group.ravel()
    # Edges of exactly two faces of one surface join those faces; non-manifold edges join nothing.
    order = np.argsort(group, kind="stable")
    paired = counts[group[order]] == 2
    first_half = order[paired][0::2]
    second_half = order[paired][1::2]
    f, g = owner[first_half], owner[second_half]
    coherent = u[first_half] == v[second_half]  # the shared edge is run in opposite directions
    # Nodes f (the + side of face f) and f + k (its - side); sides that touch across an edge are joined.
    rows = np.concatenate([f, f + k])
    cols = np.concatenate([np.where(coherent, g, g + k), np.where(coherent, g + k, g)])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(2 * k, 2 * k))
    _, labels = connected_components(graph, directed=False)
    # Area-weighted normal of each side component: + sides count n, - sides count -n.
    total = np.zeros((labels.max() + 1, 3))
    np.add.at(total, labels[:k], normals)
    np.add.at(total, labels[k:], -normals)
    score = _up_score(total)
    plus_up = score[labels[:k]] > 0
    # A non-orientable piece has one component for both sides (score 0): fall back to each face.
    lonely = labels[:k] == labels[k:]
    plus_up[lonely] = _up_score(normals[lonely]) > 0
    return plus_up


def _up_score(vectors: np.ndarray) -> np.ndarray:
    """+1 / -1 / 0: whether (n, 3) vectors point up (+z; +x, then +y, when vertical)."""
    length = np.linalg.norm(vectors, axis=1)
    score = np.zeros(len(vectors))
    for axis in (1, 0, 2):  # filled so that z wins, then x, then y
        comp = vectors[:, axis]
        clear = np.abs(comp) > _VERTICAL * length
        score = np.where(clear, np.sign(comp), score)
    return score
