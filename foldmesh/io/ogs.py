"""OpenGeoSys 6 boundary meshes: ``OUT/ogs/<surface>.vtu``, one per model surface.

``mesh.vtu`` already is an OpenGeoSys bulk mesh (``MaterialIDs`` Int32,
positively oriented tets).  A boundary condition or a surface-flux output
needs a lower-dimensional mesh that points into it; measured with OGS 6.5.9:

* ``bulk_node_ids`` (point data, UInt64; Int32 / Int64 are fatal for a
  Dirichlet condition),
* ``bulk_element_ids`` and ``bulk_face_ids`` (cell data, UInt64) for
  surface-flux output; the face id is the local face of MeshLib's Tet
  (:data:`foldmesh.io.sides.OGS_TET_FACES`), as OGS's ``ExtractSurface``
  numbers it.

``identifySubdomains`` writes no ``bulk_face_ids``, and for faces with tets on
both sides ``number_bulk_elements`` instead of ``bulk_element_ids``, so
foldmesh computes the arrays itself.  For an internal surface the bulk
element is the tetrahedron below it (see :mod:`foldmesh.io.sides`); each
triangle is wound as that tetrahedron's face, outward from it, as
``ExtractSurface`` does.  ``MaterialIDs`` (Int32) of the bulk element and
``FacetMarkers`` (Int32) are copied for convenience.

Each well is a polyline mesh ``OUT/ogs/wells/<well>.vtu``: its segments as
line cells, ``bulk_node_ids`` (point data, UInt64) for a nodal or line
source term along the well, ``bulk_element_ids`` (cell data, UInt64: the
lowest-numbered tetrahedron that has the segment as an edge) and
``WellIDs`` (Int32, as in ``wells.vtu``).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from foldmesh.io.vtu import VTK_LINE, VTK_TRIANGLE, write_unstructured

__all__ = ["write_boundary_meshes", "write_well_meshes", "edge_elements", "safe_file_stem", "surface_file_stems"]

_UNSAFE = re.compile(r"[^A-Za-z0-9_.+-]")


def safe_file_stem(name: str) -> str:
    """``name`` with every character other than letters, digits and ``_.+-`` replaced by ``_``."""
    stem = _UNSAFE.sub("_", name).strip(".")
    return stem or "_"


def surface_file_stems(names: dict[int, str]) -> dict[int, str]:
    """File stems per facet marker, unique: a clash after :func:`safe_file_stem` gets ``_<marker>``."""
    stems = {m: safe_file_stem(n) for m, n in sorted(names.items())}
    taken: dict[str, int] = {}
    for s in stems.values():
        taken[s.lower()] = taken.get(s.lower(), 0) + 1
    return {m: (s if taken[s.lower()] == 1 else f"{s}_{m}") for m, s in stems.items()}


def write_boundary_meshes(directory, points: np.ndarray, material_ids: np.ndarray, facet_markers: np.ndarray,
                          sides, surface_names: dict[int, str]) -> list[Path]:
    """Write one OpenGeoSys boundary mesh per facet marker into ``directory``.

    Parameters
    ----------
    directory : path-like
        Created if missing.
    points : (n, 3) float
        Nodes of the bulk mesh.
    material_ids : (m,) int
        Material of each bulk tetrahedron.
    facet_markers : (k,) int
    sides : BulkSides
        From :func:`foldmesh.io.sides.bulk_sides` for the same faces.
    surface_names : dict
        Facet marker -> surface name (the file stem).

    Returns
    -------
    list of Path
        The files written, in marker order.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    stems = surface_file_stems({int(m): surface_names.get(int(m), f"surface_{int(m)}")
                                for m in np.unique(facet_markers)})
    written = []
    for marker, stem in stems.items():
        sel = np.flatnonzero(facet_markers == marker)
        nodes = sides.nodes[sel]
        bulk_nodes, local = np.unique(nodes, return_inverse=True)
        bulk = sides.bulk[sel]
        path = directory / f"{stem}.vtu"
        write_unstructured(path, points[bulk_nodes], local.reshape(-1, 3), VTK_TRIANGLE,
                           point_data={"bulk_node_ids": bulk_nodes.astype(np.uint64)},
                           cell_data={"bulk_element_ids": bulk.astype(np.uint64),
                                      "bulk_face_ids": sides.ogs_faces[sel].astype(np.uint64),
                                      "MaterialIDs": np.asarray(material_ids)[bulk].astype(np.int32),
                                      "FacetMarkers": np.full(len(sel), marker, dtype=np.int32)})
        written.append(path)
    return written


def edge_elements(tets: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """The lowest-numbered tetrahedron having each edge, -1 for an edge of none.

    Parameters
    ----------
    tets : (m, 4) int
    edges : (s, 2) int

    Returns
    -------
    (s,) int64
    """
    tets = np.asarray(tets, dtype=np.int64)
    edges = np.sort(np.asarray(edges, dtype=np.int64).reshape(-1, 2), axis=1)
    pairs = np.array([(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
    all_edges = np.sort(tets[:, pairs].reshape(-1, 2), axis=1)
    owners = np.repeat(np.arange(len(tets), dtype=np.int64), len(pairs))
    n = max(int(tets.max(initial=0)), int(edges.max(initial=0))) + 1
    keys, wanted = all_edges[:, 0] * n + all_edges[:, 1], edges[:, 0] * n + edges[:, 1]
    order = np.lexsort((owners, keys))  # by edge, lowest tetrahedron first
    keys, owners = keys[order], owners[order]
    at = np.minimum(np.searchsorted(keys, wanted), max(len(keys) - 1, 0))
    found = (keys[at] == wanted) if len(keys) else np.zeros(len(wanted), dtype=bool)
    return np.where(found, owners[at] if len(keys) else -1, -1)


def write_well_meshes(directory, points: np.ndarray, tets: np.ndarray, wells: dict[str, np.ndarray]) -> list[Path]:
    """Write one OpenGeoSys polyline mesh per well into ``directory`` (created if missing).

    Parameters
    ----------
    directory : path-like
    points : (n, 3) float
        Nodes of the bulk mesh.
    tets : (m, 4) int
    wells : dict
        Well name -> (s, 2) bulk node ids of its segments, in model order (``WellIDs`` 0, 1, ...).

    Returns
    -------
    list of Path
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    stems = surface_file_stems(dict(enumerate(wells)))
    written = []
    for k, (name, segments) in enumerate(wells.items()):
        segments = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
        bulk_nodes, local = np.unique(segments, return_inverse=True)
        path = directory / f"{stems[k]}.vtu"
        write_unstructured(path, points[bulk_nodes], local.reshape(-1, 2), VTK_LINE,
                           point_data={"bulk_node_ids": bulk_nodes.astype(np.uint64)},
                           cell_data={"bulk_element_ids": edge_elements(tets, segments).astype(np.uint64),
                                      "WellIDs": np.full(len(segments), k, dtype=np.int32)})
        written.append(path)
    return written
