"""fTetWild (pytetwild) on a PLC: the independent cross-check of TetGen.

fTetWild meshes a triangle soup robustly, but it keeps neither the input
vertices nor the facet markers, and its winding-number filter deletes
tetrahedra along curved internal surfaces.  So fTetWild runs unfiltered (it
returns its whole background mesh of the enlarged bounding box) and foldmesh
recovers the rest geometrically:

1. a mesh face *lies on the PLC* when its centroid and its three vertices are
   within the envelope distance of one PLC surface (fTetWild guarantees that
   its surface stays inside that envelope; on the demo, faces on the surface
   are within 0.75 envelopes of it and all others more than 3 away);
2. compartments are the connected components of tetrahedra across faces that
   do not lie on the PLC; a component thinner than the envelope (a flat
   tetrahedron lying on a surface) joins its neighbour; components that reach
   the background box are outside the domain and dropped;
3. a face on the PLC takes the marker of the PLC triangle nearest its centroid.

fTetWild is not deterministic (its element counts vary by a few per cent
from run to run, even on one thread); volumes and areas agree to the envelope.

The result is a :class:`~foldmesh.volume.volume_mesh.VolumeMesh`, as from
:func:`foldmesh.volume.tetgen.tetrahedralize`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import tempfile

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from foldmesh.datatypes import PLC
from foldmesh.errors import MeshingError
from foldmesh.geometry.proximity import closest_on_triangles
from foldmesh.geometry.quality import tet_volumes
from foldmesh.plc.checks import triangle_areas
from foldmesh.volume import tetwild_worker
from foldmesh.volume.child import run_worker
from foldmesh.volume.volume_mesh import VolumeMesh

__all__ = ["tetrahedralize_tetwild", "recover_regions"]

log = logging.getLogger(__name__)

# Face k of a tetrahedron is opposite vertex k.
_TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])


def tetrahedralize_tetwild(
    plc: PLC,
    *,
    edge_length: float,
    envelope: float,
    isolate: bool = True,
    snap=None,
    progress=None,
    threads: int = 0,
    optimize: bool = True,
) -> VolumeMesh:
    """Mesh a checked PLC with fTetWild and recover compartments and facet markers.

    Parameters
    ----------
    plc : PLC
    edge_length : float
        fTetWild's ideal edge length, model units.
    envelope : float
        Largest distance of fTetWild's surface from the PLC, model units
        (:attr:`foldmesh.tol.Tolerance.envelope_distance`); also the distance
        under which a mesh face counts as lying on a PLC facet.
    isolate : bool
        Run fTetWild in a child process (default), so that an abort inside it
        becomes a :class:`MeshingError`.  Either way it runs in a scratch
        folder, where it writes ``__tracked_surface.stl``; without isolation
        that changes this process's working directory while it runs.
    snap : callable, optional
        Rounds centred coordinates onto a scale-relative grid.
    progress : callable, optional
        ``progress(message)`` with the elapsed time while fTetWild runs (``isolate`` only; it prints nothing).
    threads : int
        fTetWild threads; 0 uses every core.
    optimize : bool
        Let fTetWild optimise element quality (slower, better elements).

    Returns
    -------
    VolumeMesh
        Attributes numbered 1..c by compartment; face markers all > 0.
    """
    if not (edge_length > 0 and envelope > 0):
        raise MeshingError(f"TetWild needs a positive edge length and envelope, got {edge_length!r}, {envelope!r}")
    center = 0.5 * (plc.vertices.min(axis=0) + plc.vertices.max(axis=0))
    local = plc.vertices - center
    local = snap(local) if snap is not None else local
    diagonal = float(np.linalg.norm(local.max(axis=0) - local.min(axis=0)))
    # fTetWild's epsilon is relative to the diagonal of its input's bounding box.
    options = {"edge_length": float(edge_length), "epsilon": envelope / diagonal, "threads": int(threads),
               "optimize": bool(optimize)}
    log.info("fTetWild on %d vertices, %d triangles: %s", len(local), len(plc.triangles), options)
    inputs = {"vertices": local, "triangles": plc.triangles, **options}
    if isolate:
        raw = run_worker("foldmesh.volume.tetwild_worker", inputs, mesher="TetWild",
                         hint="try another refine_length, or mesher = \"tetgen\"", progress=progress)
    else:
        with tempfile.TemporaryDirectory(prefix="foldmesh-tetwild-") as tmp, contextlib.chdir(tmp):
            raw = tetwild_worker.run(**inputs)
    if len(raw["tets"]) == 0:
        raise MeshingError("TetWild returned no tetrahedra: the PLC encloses no volume; check that the surfaces "
                           "and the domain box form closed compartments")
    mesh = recover_regions(raw["points"], raw["tets"], local, plc.triangles, plc.markers, distance=envelope)
    return dataclasses.replace(mesh, points=mesh.points + center, mesher_seconds=float(raw["seconds"]))


def recover_regions(
    points: np.ndarray,
    tets: np.ndarray,
    plc_vertices: np.ndarray,
    plc_triangles: np.ndarray,
    plc_markers: np.ndarray,
    *,
    distance: float,
) -> VolumeMesh:
    """Compartments and marked faces of an unfiltered tetrahedral mesh of a PLC's bounding box.

    Parameters
    ----------
    points : (n, 3) float
    tets : (m, 4) int
        Tetrahedra covering a box larger than the PLC, in either orientation.
    plc_vertices : (p, 3) float
    plc_triangles : (t, 3) int
    plc_markers : (t,) int
    distance : float
        A face lies on the PLC when its vertices and centroid are this close to
        one surface of it; components thinner than this are merged into a neighbour.

    Returns
    -------
    VolumeMesh
        The tetrahedra inside the PLC, positively oriented, and the faces on it.
    """
    tets = np.asarray(tets, dtype=np.int64)
    vols = tet_volumes(points, tets)
    tets = np.where((vols < 0)[:, None], tets[:, [1, 0, 2, 3]], tets)
    vols = np.abs(vols)
    if np.any(vols == 0):
        raise MeshingError(f"TetWild returned {int(np.sum(vols == 0))} flat tetrahedra; try another refine_length")
    unique_faces, pair = _face_pairs(tets)
    two = pair[:, 1] >= 0
    on_plc, nearest = _on_plc(points, unique_faces, plc_vertices, plc_triangles, plc_markers, distance)
    open_ = two & ~on_plc
    graph = coo_matrix((np.ones(int(open_.sum())), (pair[open_, 0], pair[open_, 1])), shape=(len(tets),) * 2)
    _, labels = connected_components(graph, directed=False)
    areas = triangle_areas(points, unique_faces)
    labels, merged = _merge_thin(labels, pair, on_plc, areas, vols, distance)
    outside = np.unique(labels[pair[~two & ~on_plc, 0]])
    inside = ~np.isin(labels, outside)
    if not np.any(inside):
        raise MeshingError("TetWild's mesh has no tetrahedron inside the PLC: its surface does not close the domain; "
                           "try a smaller refine_length, or mesher = \"tetgen\"")
    kept = np.flatnonzero(inside)
    attributes = _number_compartments(labels[kept])
    new_index = np.full(len(tets), -1, dtype=np.int64)
    new_index[kept] = np.arange(len(kept))

    face_tets = np.where(pair >= 0, new_index[np.maximum(pair, 0)], -1)
    marked = on_plc & ~merged & np.any(face_tets >= 0, axis=1)
    face_tets = face_tets[marked]
    swap = face_tets[:, 0] < 0
    face_tets[swap] = face_tets[swap][:, ::-1]
    face_markers = np.asarray(plc_markers, dtype=np.int64)[nearest[marked]]
    _check_no_leak(attributes, face_tets, face_markers, _open_markers(plc_triangles, plc_markers))
    used, remap = np.unique(tets[kept], return_inverse=True)
    remap = remap.reshape(-1, 4)
    lookup = np.full(len(points), -1, dtype=np.int64)
    lookup[used] = np.arange(len(used))
    return VolumeMesh(np.asarray(points, dtype=float)[used], remap, attributes, lookup[unique_faces[marked]],
                      face_markers, face_tets)


def _number_compartments(labels: np.ndarray) -> np.ndarray:
    """Compartments 1..c (as float attributes) in order of their first tetrahedron, as a stable labelling."""
    _, first_tet, compact = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.empty(len(first_tet), dtype=np.int64)
    rank[np.argsort(first_tet)] = np.arange(len(first_tet))
    return (rank[compact.reshape(-1)] + 1).astype(float)


def _check_no_leak(attributes: np.ndarray, face_tets: np.ndarray, face_markers: np.ndarray,
                   open_markers: np.ndarray) -> None:
    """A closed surface with one compartment on both sides means TetWild's surface leaks.

    A surface with free edges (a finite fault) may have one compartment on both sides.
    """
    both = (face_tets[:, 1] >= 0) & ~np.isin(face_markers, open_markers)
    same = both.copy()
    same[both] = attributes[face_tets[both, 0]] == attributes[face_tets[both, 1]]
    if np.any(same):
        raise MeshingError(f"{int(same.sum())} TetWild face(s) on the PLC have the same compartment on both sides: "
                           "its surface leaks between compartments; try a smaller refine_length, or "
                           "mesher = \"tetgen\"")


def _face_pairs(tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique faces (f, 3) of (m, 4) tets and the two tets of each, (f, 2), -1 on the hull."""
    faces = tets[:, _TET_FACES].reshape(-1, 3)  # (4m, 3): face 4i + k of tet i
    owners = np.repeat(np.arange(len(tets)), 4)
    _, first, inverse, counts = np.unique(np.sort(faces, axis=1), axis=0, return_index=True,
                                          return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    if np.any(counts > 2):
        raise MeshingError("TetWild returned a non-manifold tetrahedral mesh (a face shared by three tetrahedra)")
    order = np.argsort(inverse, kind="stable")
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    pair = np.full((len(first), 2), -1, dtype=np.int64)
    pair[:, 0] = owners[order[starts]]
    two = counts == 2
    pair[two, 1] = owners[order[starts[two] + 1]]
    return faces[first], pair


def _on_plc(points, faces, plc_vertices, plc_triangles, plc_markers, distance):
    """Which faces lie on the PLC, and the PLC triangle nearest each face's centroid.

    A face lies on the PLC when its centroid is within ``distance`` of a PLC
    triangle and its three vertices are within ``distance`` of the same surface
    (marker): a face cutting across the edge where two surfaces meet has its
    vertices near both, but lies on neither.
    """
    centroid_distance, nearest = closest_on_triangles(plc_vertices, plc_triangles, points[faces].mean(axis=1))
    plc_markers = np.asarray(plc_markers)
    on = centroid_distance <= distance
    surface = plc_markers[nearest]
    for marker in np.unique(surface[on]):
        mine = np.flatnonzero(on & (surface == marker))
        corners, inverse = np.unique(faces[mine], return_inverse=True)
        d, _ = closest_on_triangles(plc_vertices, plc_triangles[plc_markers == marker], points[corners])
        on[mine] = d[inverse.reshape(-1, 3)].max(axis=1) <= distance
    return on, nearest


def _merge_thin(labels, pair, on_plc, areas, volumes, distance):
    """Merge components thinner than ``distance`` into the neighbour they share most area with.

    A flat tetrahedron lying on a surface (all four corners on it, all four faces
    "on the PLC") is a component of its own; so is a sliver in the corner where
    two surfaces meet.  Their mean thickness ``2 V / A`` (volume over half the
    bounding area) is below the envelope, that of any real compartment far above.

    Returns
    -------
    labels : (m,) int
    merged : (f,) bool
        Faces that separated a thin component from the one it was merged into.
    """
    labels = labels.copy()
    before = labels.copy()
    inner = on_plc & (pair[:, 1] >= 0)
    a, b = pair[inner, 0], pair[inner, 1]
    for _ in range(len(labels)):
        n = int(labels.max()) + 1
        la, lb = labels[a], labels[b]
        cut = la != lb
        volume = np.bincount(labels, weights=volumes, minlength=n)
        bound = (np.bincount(la[cut], weights=areas[inner][cut], minlength=n)
                 + np.bincount(lb[cut], weights=areas[inner][cut], minlength=n)
                 + np.bincount(labels[pair[on_plc & (pair[:, 1] < 0), 0]],
                               weights=areas[on_plc & (pair[:, 1] < 0)], minlength=n))
        thin = np.flatnonzero((bound > 0) & (2.0 * volume < distance * bound))
        if len(thin) == 0:
            break
        c = thin[np.argmin(volume[thin])]
        touch = cut & ((la == c) | (lb == c))
        if not np.any(touch):
            break
        other = np.where(la[touch] == c, lb[touch], la[touch])
        shared = np.bincount(other, weights=areas[inner][touch], minlength=n)
        labels[labels == c] = int(np.argmax(shared))
    merged = np.zeros(len(pair), dtype=bool)
    merged[inner] = (before[a] != before[b]) & (labels[a] == labels[b])
    return labels, merged


def _open_markers(triangles: np.ndarray, markers: np.ndarray) -> np.ndarray:
    """Markers of the surfaces that have an edge used by a single PLC triangle."""
    triangles = np.asarray(triangles, dtype=np.int64)
    edges = np.sort(triangles[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1)
    _, inverse, counts = np.unique(edges, axis=0, return_inverse=True, return_counts=True)
    free = counts[inverse.reshape(-1)] == 1
    return np.unique(np.repeat(np.asarray(markers, dtype=np.int64), 3)[free])
