"""Stage 8b: element quality after TetGen — MMG3D's optimisation, then a local repair, every marked entity kept.

TetGen with preserved facets leaves slivers next to them (min dihedral
~1.5-2°).  ``method = "mmg"`` runs ``mmg3d -optim -nosurf -opnbdy -noinsert``
(the ``mmgpy`` wheel, in a child process so that a crash becomes a
MeshingError) on the tetrahedra that miss a bound (``min_dihedral``,
``radius_edge_bound``) plus one layer of neighbours, with the region's
boundary, every marked triangle, its edges, every well segment and every PLC
vertex required, then :func:`foldmesh.volume.improve.improve_tets` on the
tetrahedra that still miss a bound; a second pass (three layers around what
is left: :data:`REGION_RINGS`) is kept if it is no worse.  Nothing is
trusted: afterwards every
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
from foldmesh.volume.improve import improve_tets, tet_scores
from foldmesh.volume.volume_mesh import VolumeMesh

__all__ = ["optimize", "Optimized", "OPTIMIZERS", "face_pairs"]

log = logging.getLogger(__name__)

#: ``[mesh] optimize`` values.
OPTIMIZERS = MODEL_OPTIMIZERS
#: Tetrahedron faces, face k opposite vertex k, outward for a positive tetrahedron.
_TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])
#: Layers of neighbouring tetrahedra (sharing a vertex) given to MMG around each tetrahedron that misses a bound, one
#: entry per pass (MMG, then the local repair): the first pass on one layer (15 % of the mesh at refine 50; three
#: layers are 90 % of it and cost 2-3x for the same result), then three layers around the few tets that still miss
#: (MMG needs room to swap and move: with one layer a few caps stay at the region's edge), kept if no worse.
REGION_RINGS = (1, 3)
#: Fraction of the tets that may still miss a bound for the second pass to run: it is for the few tets MMG left
#: at its region's edge (7 in 363k on fault_offset at refine 50, 1 % on a small box); when many miss (the SCEC
#: fault networks at 8 km: 40 %, faults crossing at small angles, surface triangles as large as the tets), three
#: layers around them are the whole mesh and the pass repeats the first one's work for the same worst tet.
FEW_LEFT = 0.1
#: Vertex count below which three sorted vertex ids code one int64 (n**3 < 2**63).
_MAX_CODED = 2_097_151


@dataclass(frozen=True, eq=False)
class Optimized:
    """The mesh after the optimisation stage.

    Attributes
    ----------
    mesh : VolumeMesh
    method : str
        What was applied: ``"mmg"``, ``"tetgen"``, ``"none"``, ``"none (fallback)"`` or ``"repair (MMG failed)"``.
    warnings : list of str
        Why the optimised mesh was refused, if it was.
    """

    mesh: VolumeMesh
    method: str
    warnings: list = field(default_factory=list)


def optimize(volume_mesh: VolumeMesh, plc: PLC, *, method: str, min_dihedral: float, radius_edge_bound: float,
             isolate: bool = True) -> Optimized:
    """Improve the tetrahedra of a TetGen mesh without touching its marked faces, interfaces or wells.

    Parameters
    ----------
    volume_mesh : VolumeMesh
        From :func:`foldmesh.volume.mesh_volume` (TetGen: the PLC's vertices first).
    plc : PLC
        The meshed PLC (local coordinates); its vertices and well segments are kept.
    method : {"mmg", "tetgen", "none"}
    min_dihedral, radius_edge_bound : float
        The bounds the final mesh must meet, which MMG's region and the local repair aim at (degrees, ratio:
        ``[mesh] min_dihedral`` and ``radius_edge_bound``).
    isolate : bool
        Run MMG in a child process.

    Returns
    -------
    Optimized
    """
    if method != "mmg":
        return Optimized(volume_mesh, method)
    refused = []
    try:
        improved = _mmg(volume_mesh, plc, min_dihedral=min_dihedral, aim=radius_edge_bound, isolate=isolate,
                        refused=refused)
    except MeshingError as exc:
        warning = f"MMG optimisation refused, TetGen's mesh kept: {exc}"
        log.warning(warning)
        return Optimized(volume_mesh, "none (fallback)", [warning])
    if refused:
        warning = f"MMG failed on the poor tets ({refused[0]}); the local repair alone improved TetGen's mesh"
        log.warning(warning)
        return Optimized(improved, "repair (MMG failed)", [warning])
    return Optimized(improved, "mmg")


def _mmg(vm: VolumeMesh, plc: PLC, *, min_dihedral: float, aim: float, isolate: bool,
         refused: list | None = None) -> VolumeMesh:
    """MMG on the region around the poor tets, then the local repair, checked; raises MeshingError if refused.

    Where MMG itself fails on the first region ("Remeshing failed"), the local repair still works on TetGen's
    mesh (it removes the flat tetrahedra TetGen can leave between coplanar marked triangles, which MMG usually
    would); the reason is appended to ``refused``.  A failure on the second pass keeps the first.
    """
    n = len(plc.vertices)
    faces = vm.faces
    segments = np.asarray(plc.segments, dtype=np.int64).reshape(-1, 2)
    fixed = np.zeros(len(vm.points), dtype=bool)
    fixed[:n] = True
    fixed[faces.ravel()] = True
    fixed[segments.ravel()] = True
    refs = np.round(vm.attributes).astype(np.int64)
    points, tets, out_refs = vm.points, vm.tets, refs
    scores = tet_scores(points, tets, min_dihedral=min_dihedral, max_radius_edge=aim)
    worst = scores.min(initial=np.inf)
    for rings in REGION_RINGS:
        left = int(np.sum(scores < 1.0))
        if left == 0 or (rings != REGION_RINGS[0] and left > FEW_LEFT * len(tets)):
            break
        region = _grow(tets, scores < 1.0, rings=rings)
        mesh = _Region(points, tets, out_refs, faces, vm.face_markers)
        try:
            new_points, new_tets, new_refs = _mmg_region(mesh, region, fixed, segments, isolate=isolate)
        except MeshingError as exc:
            if refused is None:
                raise
            if rings != REGION_RINGS[0]:
                log.info("MMG failed on the second region (%s): the first pass is kept", exc)
                break
            refused.append(str(exc))
            new_points, new_tets, new_refs = points, tets, out_refs
        free = np.ones(len(new_points), dtype=bool)
        free[:len(fixed)] = ~fixed
        new_points, new_tets, new_refs = improve_tets(new_points, new_tets, new_refs, free, min_dihedral=min_dihedral,
                                                      max_radius_edge=aim, keep_faces=faces,
                                                      keep_edges=segments)
        new_scores = tet_scores(new_points, new_tets, min_dihedral=min_dihedral, max_radius_edge=aim)
        if new_scores.min(initial=np.inf) < worst:  # each pass is kept only if its worst tet is no worse
            break
        points, tets, out_refs, scores = new_points, new_tets, new_refs, new_scores
        worst = scores.min(initial=np.inf)
    used = np.zeros(len(points), dtype=bool)
    used[tets.ravel()] = True
    used[:len(fixed)] |= fixed
    new_index = np.cumsum(used) - 1
    points, tets = points[used], new_index[tets]
    new_faces, new_segments = new_index[faces], new_index[segments]
    kept_ids = np.flatnonzero(fixed)
    if not np.array_equal(points[new_index[kept_ids]], vm.points[kept_ids]):
        moved = int(np.sum(np.any(points[new_index[kept_ids]] != vm.points[kept_ids], axis=1)))
        raise MeshingError(f"{moved} vertices of marked triangles, PLC vertices or well nodes moved")
    face_tets = _check(vm, refs, points, tets, out_refs, faces, new_faces, new_segments)
    return VolumeMesh(points, tets, out_refs.astype(float), new_faces, vm.face_markers, face_tets,
                      mesher_seconds=vm.mesher_seconds)


def _grow(tets: np.ndarray, selected: np.ndarray, *, rings: int) -> np.ndarray:
    """``selected`` tets plus ``rings`` layers of the tets that share a vertex with them, as a mask."""
    region = selected.copy()
    for _ in range(rings):
        touched = np.zeros(int(tets.max(initial=-1)) + 1, dtype=bool)
        touched[tets[region].ravel()] = True
        region = touched[tets].any(axis=1)
    return region


@dataclass(frozen=True)
class _Region:
    """The mesh a pass of MMG works on: points, tets, their compartments, and the marked faces."""

    points: np.ndarray
    tets: np.ndarray
    refs: np.ndarray
    faces: np.ndarray
    face_markers: np.ndarray


def _mmg_region(vm: _Region, region: np.ndarray, fixed: np.ndarray, segments: np.ndarray, *,
                isolate: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MMG on the tets of ``region``, its boundary and every marked face or well edge in it required.

    Returns the whole mesh: points (the input's, then MMG's new vertices), tets (those outside the region, then
    MMG's) and their compartments.  Raises MeshingError if MMG moved or lost a vertex it had to keep.
    """
    # Centred, like TetGen's input: MMG rescales to a unit box, and offsets waste digits.
    center = 0.5 * (vm.points.min(axis=0) + vm.points.max(axis=0))
    inputs, ids = _mmg_inputs(vm, region, fixed, segments, center)
    if isolate:
        out = run_worker("foldmesh.volume.mmg_worker", inputs, mesher="MMG", hint=(
            'use [mesh] optimize = "none" (or "tetgen") to keep TetGen\'s mesh'))
    else:
        out = mmg_worker.run(**inputs)
    out_points = out["points"] + center
    required = inputs["required"]
    found = _match(vm.points[ids[required]], out_points)
    if np.any(found < 0):
        raise MeshingError(f"MMG lost or moved {int(np.sum(found < 0))} of the {len(required)} vertices it had to "
                           "keep")
    # MMG's vertices -> global ids: kept ones go back to their own id (and exact coordinates), new ones follow.
    to_global = np.full(len(out_points), -1, dtype=np.int64)
    to_global[found] = ids[required]
    new = np.flatnonzero(to_global < 0)
    to_global[new] = len(vm.points) + np.arange(len(new))
    points = np.vstack([vm.points, out_points[new]])
    tets = np.vstack([vm.tets[~region], to_global[out["tets"]]])
    return points, tets, np.concatenate([vm.refs[~region], out["refs"]])


def _mmg_inputs(vm: _Region, region: np.ndarray, fixed: np.ndarray, segments: np.ndarray,
                center: np.ndarray) -> tuple[dict, np.ndarray]:
    """MMG's input for the tets of ``region`` (local vertex ids) and the global id of each local vertex."""
    sub = vm.tets[region]
    ids = np.unique(sub)  # local vertex k is global ids[k]
    local = np.searchsorted(ids, sub)
    unique, pairs = face_pairs(local)
    marked = np.all(np.isin(vm.faces, ids), axis=1)
    marked_local = np.searchsorted(ids, vm.faces[marked])
    inside = _lookup(unique, pairs, marked_local)
    keep_marked = np.all(inside >= 0, axis=1)  # marked faces with the region on both sides
    triangles = np.vstack([unique[pairs[:, 1] < 0], marked_local[keep_marked]])
    markers = np.concatenate([np.zeros(int(np.sum(pairs[:, 1] < 0)), np.int64), vm.face_markers[marked][keep_marked]])
    triangles, first = np.unique(np.sort(triangles, axis=1), axis=0, return_index=True)
    markers = markers[first]
    seg = segments[np.all(np.isin(segments, ids), axis=1)]
    seg_local = np.searchsorted(ids, seg)
    kept = np.zeros(len(vm.points), dtype=bool)  # the vertices of an earlier pass's MMG or repair are free
    kept[:len(fixed)] = fixed
    required = np.unique(np.concatenate([triangles.ravel(), np.flatnonzero(kept[ids]), seg_local.ravel()]))
    edges = np.unique(np.sort(np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]],
                                         seg_local]), axis=1), axis=0)
    inputs = {"points": vm.points[ids] - center, "tets": local, "refs": vm.refs[region], "faces": triangles,
              "markers": markers, "edges": edges, "required": required,
              "frozen": _tets_on_edges(local, len(ids), seg_local)}
    return inputs, ids


def _tets_on_edges(tets: np.ndarray, n: int, segments: np.ndarray) -> np.ndarray:
    """Indices of the tetrahedra that have one of ``segments`` as an edge."""
    if len(segments) == 0:
        return np.zeros(0, dtype=np.int64)
    edges = np.sort(tets[:, TET_EDGES], axis=2)
    codes = edges[..., 0] * n + edges[..., 1]
    seg = np.sort(segments, axis=1)
    return np.flatnonzero(np.isin(codes, seg[:, 0] * n + seg[:, 1]).any(axis=1))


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
    sides_before = vm.face_tets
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
        near = tets[np.isin(tets, segments).any(axis=1)]  # the tets at a well node (all edges: 1.3 s at 370k tets)
        edges = np.sort(near[:, TET_EDGES].reshape(-1, 2), axis=1)
        have = np.unique(edges[:, 0] * len(points) + edges[:, 1])
        seg = np.sort(segments, axis=1)
        if not np.all(np.isin(seg[:, 0] * len(points) + seg[:, 1], have)):
            raise MeshingError("a well segment is no longer an edge of the optimised mesh")
    return face_tets


def face_pairs(tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique faces (f, 3, sorted vertex ids, in lexicographic order) of (m, 4) tets and the two tets of each
    (f, 2), -1 on the hull.

    Raises MeshingError if a face is shared by more than two tetrahedra.
    """
    faces = np.sort(tets[:, _TET_FACES].reshape(-1, 3), axis=1)
    codes = _codes(faces, int(tets.max(initial=-1)) + 1)
    order = np.argsort(codes, kind="stable")
    sorted_codes = codes[order]
    starts = np.flatnonzero(np.concatenate([[True], sorted_codes[1:] != sorted_codes[:-1]]))
    counts = np.diff(np.concatenate([starts, [len(codes)]]))
    if np.any(counts > 2):
        raise MeshingError("the optimised mesh is not face-manifold (a face shared by three tetrahedra)")
    owners = order // 4
    pair = np.full((len(starts), 2), -1, dtype=np.int64)
    pair[:, 0] = owners[starts]
    two = counts == 2
    pair[two, 1] = owners[starts[two] + 1]
    return faces[order[starts]], pair


def _codes(rows: np.ndarray, n: int) -> np.ndarray:
    """One int64 per sorted vertex triple (lexicographic order is code order)."""
    if n >= _MAX_CODED:
        raise MeshingError(f"the mesh has {n} vertices, more than the face lookup codes ({_MAX_CODED})")
    rows = rows.astype(np.int64)
    return (rows[:, 0] * n + rows[:, 1]) * n + rows[:, 2]


def _lookup(unique: np.ndarray, pairs: np.ndarray, faces: np.ndarray, *, present_only: bool = False) -> np.ndarray:
    """The tets of each of ``faces`` (-1, -1 where it is not a face); with ``present_only`` the rows found."""
    key = np.sort(faces, axis=1)
    n = max(int(unique.max(initial=0)), int(key.max(initial=0))) + 1
    code_u, code_f = _codes(unique, n), _codes(key, n)
    at = np.clip(np.searchsorted(code_u, code_f), 0, max(len(code_u) - 1, 0))
    hit = (code_u[at] == code_f) if len(code_u) else np.zeros(len(code_f), bool)
    if present_only:
        return at[hit]
    return np.where(hit[:, None], pairs[at], -1)
