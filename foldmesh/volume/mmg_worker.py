"""Runs MMG3D's optimisation in a child process: a crash inside MMG must not kill the caller.

Used as ``python -m foldmesh.volume.mmg_worker IN.npz OUT.npz`` by
:func:`foldmesh.volume.child.run_worker`.
"""

from __future__ import annotations

import sys

import numpy as np

from foldmesh.volume.child import serve

#: MMG's options: optimisation at the mesh's own sizes, the surfaces left alone, open boundaries (a fault with the
#: same compartment on both sides) kept, and no new vertices: with insertion MMG adds 10-30 % tets to the region
#: (its size map from mean edge lengths is finer than TetGen's next to the surfaces) and takes 3-5x longer, and
#: the repair afterwards meets the same bounds either way (measured on the demos at refine 50: 1.3 s instead of
#: 3.4-6.6 s for the MMG call, the same worst tets).
OPTIONS = {"optim": 1, "nosurf": 1, "opnbdy": 1, "noinsert": 1, "verbose": -1}
#: Memory given to MMG, MB: at least this, or this much per tetrahedron of the region.  MMG's own default (half the
#: machine's memory) costs time in proportion (0.5 s on 4k tets, 0.3 s on 56k, measured); 56k tets need 300-600 MB.
#: If it runs out, MMG runs again with its default.
MEMORY_MB = 500
MEMORY_PER_TET_MB = 0.012


def run(points: np.ndarray, tets: np.ndarray, refs: np.ndarray, faces: np.ndarray, markers: np.ndarray,
        edges: np.ndarray, required: np.ndarray, frozen: np.ndarray) -> dict:
    """Optimise a tetrahedral mesh with ``mmg3d -optim -nosurf -opnbdy -noinsert``, every given entity required.

    Parameters
    ----------
    points : (n, 3) float
    tets : (m, 4) int
    refs : (m,) int
        Tetrahedron references (compartments): MMG keeps the interfaces between them.
    faces : (k, 3) int
        Triangles that must stay as they are (all marked mesh faces), with ``markers`` (k,).
    edges : (e, 2) int
        Edges that must stay (triangle edges and well segments).
    required : (r,) int
        Vertices that must stay where they are.
    frozen : (f,) int
        Tetrahedra MMG must not change: those around a well segment (MMG keeps
        required edges only on surfaces; an edge inside the volume stays only
        if the tetrahedra around it stay).

    Returns
    -------
    dict
        ``points``, ``tets``, ``refs``, ``faces``, ``markers``, ``edges`` as MMG returns them.
    """
    from mmgpy import MmgMesh3D

    def load() -> MmgMesh3D:
        mesh = MmgMesh3D()
        mesh.set_mesh_size(vertices=len(points), tetrahedra=len(tets), triangles=len(faces), edges=len(edges))
        mesh.set_vertices(np.ascontiguousarray(points, dtype=np.float64))
        mesh.set_tetrahedra(np.ascontiguousarray(tets, dtype=np.int32), np.asarray(refs, dtype=np.int64))
        mesh.set_triangles(np.ascontiguousarray(faces, dtype=np.int32), np.asarray(markers, dtype=np.int64))
        mesh.set_edges(np.ascontiguousarray(edges, dtype=np.int32), np.ones(len(edges), dtype=np.int64))
        mesh.set_required_triangles(np.arange(len(faces), dtype=np.int32))
        mesh.set_required_edges(np.arange(len(edges), dtype=np.int32))
        mesh.set_required_vertices(np.asarray(required, dtype=np.int32))
        if len(frozen):
            mesh.set_required_tetrahedra(np.asarray(frozen, dtype=np.int32))
        return mesh

    mesh = load()
    try:
        mesh.remesh(**OPTIONS, mem=max(MEMORY_MB, int(MEMORY_PER_TET_MB * len(tets))))
    except RuntimeError:  # out of the memory given: again with MMG's own (half the machine's)
        mesh = load()
        mesh.remesh(**OPTIONS)
    out_tets, out_refs = mesh.get_tetrahedra_with_refs()
    out_faces, out_markers = mesh.get_triangles_with_refs()
    return {"points": np.asarray(mesh.get_vertices(), dtype=float), "tets": np.asarray(out_tets, dtype=np.int64),
            "refs": np.asarray(out_refs, dtype=np.int64), "faces": np.asarray(out_faces, dtype=np.int64),
            "markers": np.asarray(out_markers, dtype=np.int64), "edges": np.asarray(mesh.get_edges(), dtype=np.int64)}


if __name__ == "__main__":
    sys.exit(serve(run, sys.argv[1:]))
