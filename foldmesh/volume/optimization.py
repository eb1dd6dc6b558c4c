"""Stage 8b: element quality after TetGen — MMG3D's optimisation, then a local repair, every marked entity kept.

TetGen with preserved facets leaves slivers next to them (min dihedral
~1.5-2°).  ``method = "mmg"`` runs ``mmg3d -optim -nosurf -opnbdy`` (the
``mmgpy`` wheel, in a child process so that a crash becomes a MeshingError)
with every marked triangle, its edges, every well segment and every PLC
vertex required, then :func:`foldmesh.volume.improve.improve_tets` on the
tetrahedra that still miss a bound.  Nothing is trusted: afterwards every
marked triangle must be a face of the new tetrahedra with the same
compartments on both sides, every required vertex at its coordinates, every
well segment an edge, every tetrahedron positive, every compartment's volume
unchanged (1e-9 relative) and the mesh face-manifold.  If any check fails,
the TetGen mesh is kept and the reason is returned as a warning.

``method = "tetgen"`` is TetGen's own optimisation, applied in the volume
stage's switches (see :func:`foldmesh.volume.tetgen.tetgen_switches`);
``"none"`` leaves the mesh as meshed.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from foldmesh.datatypes import PLC
from foldmesh.errors import MeshingError
from foldmesh.geometry.quality import tet_volumes
from foldmesh.model import OPTIMIZERS as MODEL_OPTIMIZERS
from foldmesh.tol import OPTIMIZED_VOLUME, VERTEX_SLACK
from foldmesh.volume import mmg_worker
from foldmesh.volume.checks import TET_EDGES
from foldmesh.volume.child import run_worker
from foldmesh.volume.improve import improve_tets
from foldmesh.volume.volume_mesh import VolumeMesh

__all__ = ["optimize", "Optimized", "OPTIMIZERS", "face_pairs"]

log = logging.getLogger(__name__)

#: ``[mesh] optimize`` values.
OPTIMIZERS = MODEL_OPTIMIZERS
#: Tetrahedron faces, face k opposite vertex k, outward for a positive tetrahedron.
_TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])
#: Vertex count below which three sorted vertex ids code one int64 (n**3 < 2**63).
_MAX_CODED = 2_097_151


@dataclass(frozen=True, eq=False)
class Optimized:
    """The mesh after the optimisation stage.

    Attributes
    ----------
    mesh : VolumeMesh
    method : str
        What was applied: ``"mmg"``, ``"tetgen"``, ``"none"``, or ``"none (fallback)"``.
    warnings : list of str
        Why the optimised mesh was refused, if it was.
    """

    mesh: VolumeMesh
    method: str
    warnings: list = field(default_factory=list)


def optimize(volume_mesh: VolumeMesh, plc: PLC, *, method: str, min_dihedral: float, max_radius_edge: float,
             isolate: bool = True) -> Optimized:
    """Improve the tetrahedra of a TetGen mesh without touching its marked faces, interfaces or wells.

    Parameters
    ----------
    volume_mesh : VolumeMesh
        From :func:`foldmesh.volume.mesh_volume` (TetGen: the PLC's vertices first).
    plc : PLC
        The meshed PLC (local coordinates); its vertices and well segments are kept.
    method : {"mmg", "tetgen", "none"}
    min_dihedral, max_radius_edge : float
        The bounds the local repair aims at (degrees, ratio).
    isolate : bool
        Run MMG in a child process.

    Returns
    -------
    Optimized
    """
    if method != "mmg":
        return Optimized(volume_mesh, method)
    try:
        improved = _mmg(volume_mesh, plc, min_dihedral=min_dihedral, max_radius_edge=max_radius_edge,
                        isolate=isolate)
    except MeshingError as exc:
        warning = f"MMG optimisation refused, TetGen's mesh kept: {exc}"
        log.warning(warning)
        return Optimized(volume_mesh, "none (fallback)", [warning])
    return Optimized(improved, "mmg")


def _mmg(vm: VolumeMesh, plc: PLC, *, min_dihedral: float, max_radius_edge: float, isolate: bool) -> VolumeMesh:
    """MMG plus the local repair, checked; raises MeshingError naming what moved or vanished."""
    n = len(plc.vertices)
    faces = vm.faces
    segments = np.asarray(plc.segments, dtype=np.int64).reshape(-1, 2)
    required = np.unique(np.concatenate([np.arange(n), faces.ravel(), segments.ravel()]))
    edges = np.unique(np.sort(np.vstack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]], segments]), axis=1),
                      axis=0)
    refs = np.round(vm.attributes).astype(np.int64)
    # Centred, like TetGen's input: MMG rescales to a unit box, and offsets waste digits.
    center = 0.5 * (vm.points.min(axis=0) + vm.points.max(axis=0))
    inputs = {"points": vm.points - center, "tets": vm.tets, "refs": refs, "faces": faces,
              "markers": vm.face_markers, "edges": edges, "required": required,
              "frozen": _tets_on_edges(vm.tets, len(vm.points), segments)}
    if isolate:
        out = run_worker("foldmesh.volume.mmg_worker", inputs, mesher="MMG", hint=(
            'use [mesh] optimize = "none" (or "tetgen") to keep TetGen\'s mesh'))
    else:
        out = mmg_worker.run(**inputs)
    points, tets, out_refs = out["points"] + center, out["tets"], out["refs"]
    old_to_new, new_to_old = _renumber(vm.points, required, points, n)
    points, tets = points[new_to_old], old_to_new[tets]
    # Input vertex required[k] is now vertex k (the PLC's vertices keep their indices).
    new_faces, new_segments = np.searchsorted(required, faces), np.searchsorted(required, segments)
    free = np.ones(len(points), dtype=bool)
    free[:len(required)] = False
    points, tets, kept = improve_tets(points, tets, free, min_dihedral=min_dihedral, max_radius_edge=max_radius_edge)
    out_refs = out_refs[kept]
    used = np.zeros(len(points), dtype=bool)
    used[tets.ravel()] = True
    used[:len(required)] = True
    new_index = np.cumsum(used) - 1
    points, tets = points[used], new_index[tets]
    face_tets = _check(vm, refs, points, tets, out_refs, faces, new_faces, new_segments)
    return VolumeMesh(points, tets, out_refs.astype(float), new_faces, vm.face_markers, face_tets)


def _tets_on_edges(tets: np.ndarray, n: int, segments: np.ndarray) -> np.ndarray:
    """Indices of the tetrahedra that have one of ``segments`` as an edge."""
    if len(segments) == 0:
        return np.zeros(0, dtype=np.int64)
    edges = np.sort(tets[:, TET_EDGES], axis=2)
    codes = edges[..., 0] * n + edges[..., 1]
    seg = np.sort(segments, axis=1)
    return np.flatnonzero(np.isin(codes, seg[:, 0] * n + seg[:, 1]).any(axis=1))


def _renumber(before: np.ndarray, required: np.ndarray, after: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Put the required vertices back at their input index and exact coordinates, the others after them.

    Returns ``(old -> new index, new -> old index)`` for MMG's output; ``after`` gets the exact coordinates.
    Raises MeshingError when a required vertex is missing or moved by more than round-off.
    """
    found = _match(before[required], after)
    scale = np.ptp(before, axis=0).max()
    if np.any(found < 0):
        raise MeshingError(f"MMG lost or moved {int(np.sum(found < 0))} of the {len(required)} vertices it had to keep")
    moved = np.abs(after[found] - before[required]).max(initial=0.0)
    if moved > VERTEX_SLACK * scale:
        raise MeshingError(f"MMG moved a vertex it had to keep by {moved:.3g}")
    after[found] = before[required]
    # Required vertices take indices 0..len(required)-1 in their input order; others follow in MMG's order.
    old_to_new = np.full(len(after), -1, dtype=np.int64)
    old_to_new[found] = np.arange(len(required))
    rest = np.flatnonzero(old_to_new < 0)
    old_to_new[rest] = len(required) + np.arange(len(rest))
    new_to_old = np.empty(len(after), dtype=np.int64)
    new_to_old[old_to_new] = np.arange(len(after))
    if not np.array_equal(required[:n], np.arange(n)):
        raise MeshingError("the PLC's vertices are not the first vertices of the volume mesh")
    return old_to_new, new_to_old


def _match(wanted: np.ndarray, pool: np.ndarray) -> np.ndarray:
    """Index in ``pool`` of the nearest row to each ``wanted`` row if it is within round-off, else -1."""
    from scipy.spatial import cKDTree

    scale = max(np.ptp(pool, axis=0).max(), 1.0)
    dist, idx = cKDTree(pool).query(wanted)
    return np.where(dist <= VERTEX_SLACK * scale, idx, -1)


def _check(vm: VolumeMesh, refs: np.ndarray, points: np.ndarray, tets: np.ndarray, out_refs: np.ndarray,
           old_faces: np.ndarray, faces: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """The optimised mesh keeps every marked face, compartment volume and well edge; returns its face_tets."""
    volumes = tet_volumes(points, tets)
    if np.any(volumes <= 0):
        raise MeshingError(f"{int(np.sum(volumes <= 0))} optimised tetrahedra have zero or negative volume")
    before = tet_volumes(vm.points, vm.tets)
    for ref in np.unique(refs):
        v0, v1 = before[refs == ref].sum(), volumes[out_refs == ref].sum()
        if abs(v1 - v0) > OPTIMIZED_VOLUME * v0:
            raise MeshingError(f"compartment {int(ref)} changed volume by {(v1 - v0) / v0:.3g} (relative)")
    all_faces, pairs = face_pairs(tets)
    face_tets = _lookup(all_faces, pairs, faces)
    if np.any(face_tets[:, 0] < 0):
        raise MeshingError(f"{int(np.sum(face_tets[:, 0] < 0))} of the {len(faces)} marked triangles are no longer "
                           "faces of the mesh")
    sides_before = _lookup(*face_pairs(vm.tets), old_faces)
    ref_of = lambda r, t: np.where(t >= 0, r[np.maximum(t, 0)], -1)  # noqa: E731
    b = np.sort(np.column_stack([ref_of(refs, sides_before[:, 0]), ref_of(refs, sides_before[:, 1])]), axis=1)
    a = np.sort(np.column_stack([ref_of(out_refs, face_tets[:, 0]), ref_of(out_refs, face_tets[:, 1])]), axis=1)
    if not np.array_equal(a, b):
        raise MeshingError(f"{int(np.any(a != b, axis=1).sum())} marked triangles have other compartments on their "
                           "sides after optimisation")
    interface = (pairs[:, 1] >= 0) & (out_refs[pairs[:, 0]] != out_refs[np.maximum(pairs[:, 1], 0)])
    hull = pairs[:, 1] < 0
    marked_faces = np.unique(np.sort(faces, axis=1), axis=0)
    boundary = all_faces[interface | hull]
    if len(_lookup(marked_faces, np.zeros((len(marked_faces), 2), np.int64), boundary, present_only=True)) \
            != len(boundary):
        raise MeshingError("the optimised mesh has compartment interfaces or hull faces that are not marked triangles")
    if len(segments):
        edges = np.sort(tets[:, TET_EDGES].reshape(-1, 2), axis=1)
        have = np.unique(edges[:, 0] * len(points) + edges[:, 1])
        seg = np.sort(segments, axis=1)
        if not np.all(np.isin(seg[:, 0] * len(points) + seg[:, 1], have)):
            raise MeshingError("a well segment is no longer an edge of the optimised mesh")
    return face_tets


def face_pairs(tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique faces (f, 3, sorted vertex ids) of (m, 4) tets and the two tets of each (f, 2), -1 on the hull.

    Raises MeshingError if a face is shared by more than two tetrahedra.
    """
    faces = np.sort(tets[:, _TET_FACES].reshape(-1, 3), axis=1)
    owners = np.repeat(np.arange(len(tets)), 4)
    unique, first, inverse, counts = np.unique(faces, axis=0, return_index=True, return_inverse=True,
                                               return_counts=True)
    if np.any(counts > 2):
        raise MeshingError("the optimised mesh is not face-manifold (a face shared by three tetrahedra)")
    order = np.argsort(inverse.reshape(-1), kind="stable")
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    pair = np.full((len(unique), 2), -1, dtype=np.int64)
    pair[:, 0] = owners[order[starts]]
    two = counts == 2
    pair[two, 1] = owners[order[starts[two] + 1]]
    return unique, pair


def _lookup(unique: np.ndarray, pairs: np.ndarray, faces: np.ndarray, *, present_only: bool = False) -> np.ndarray:
    """The tets of each of ``faces`` (-1, -1 where it is not a face); with ``present_only`` the rows found."""
    key = np.sort(faces, axis=1)
    n = max(int(unique.max(initial=0)), int(key.max(initial=0))) + 1
    if n >= _MAX_CODED:
        raise MeshingError(f"the mesh has {n} vertices, more than the face lookup codes ({_MAX_CODED})")
    code_u = (unique[:, 0] * n + unique[:, 1]) * n + unique[:, 2]
    code_f = (key[:, 0] * n + key[:, 1]) * n + key[:, 2]
    at = np.clip(np.searchsorted(code_u, code_f), 0, max(len(code_u) - 1, 0))
    hit = (code_u[at] == code_f) if len(code_u) else np.zeros(len(code_f), bool)
    if present_only:
        return at[hit]
    return np.where(hit[:, None], pairs[at], -1)
