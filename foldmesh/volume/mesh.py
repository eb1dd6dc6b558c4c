"""Stage 8 for a model: its PLC tetrahedralized by the mesher the model asks for."""

from __future__ import annotations

from foldmesh.datatypes import PLC
from foldmesh.geometry.sizing import max_tet_volume
from foldmesh.model import MeshOptions
from foldmesh.tol import Tolerance
from foldmesh.volume.optimization import Optimized, optimize
from foldmesh.volume.tetgen import tetrahedralize
from foldmesh.volume.tetwild import tetrahedralize_tetwild

__all__ = ["mesh_volume", "optimize_volume", "MESHER_NAMES"]

#: ``[mesh] mesher`` -> the name shown to users.
MESHER_NAMES = {"tetgen": "TetGen", "tetwild": "TetWild"}


def mesh_volume(plc: PLC, options: MeshOptions, *, isolate: bool, tol: Tolerance, progress=None):
    """Tetrahedralize ``plc`` with TetGen (quality, markers, wells) or fTetWild (the cross-check).

    Parameters
    ----------
    plc : PLC
        Local coordinates.
    options : MeshOptions
        ``mesher``, ``refine_length``, ``max_radius_edge``, ``max_volume``, ``preserve_surfaces``,
        ``optimize`` (``"tetgen"`` turns on TetGen's own optimisation) and ``min_dihedral``.
    isolate : bool
        Run the mesher in a child process, so that an abort in it becomes a MeshingError.
    tol : Tolerance
    progress : callable, optional
        ``progress(message)`` while the mesher runs in its child process: its phases, or the elapsed time.

    Returns
    -------
    VolumeMesh
    """
    if options.mesher == "tetwild":
        return tetrahedralize_tetwild(plc, edge_length=options.refine_length, envelope=tol.envelope_distance,
                                      isolate=isolate, snap=tol.quantize, progress=progress)
    max_volume = options.max_volume or max_tet_volume(options.refine_length)
    return tetrahedralize(plc, max_radius_edge=options.max_radius_edge, max_volume=max_volume,
                          preserve_surfaces=options.preserve_surfaces, isolate=isolate, snap=tol.quantize,
                          min_dihedral=options.min_dihedral if options.optimize == "tetgen" else None,
                          progress=progress)


def optimize_volume(volume_mesh, plc: PLC, options: MeshOptions, *, isolate: bool) -> Optimized:
    """Stage 8b for a model: ``[mesh] optimize`` on a TetGen mesh (fTetWild's meshes are left as they are)."""
    method = options.optimize if options.mesher == "tetgen" else "none"
    return optimize(volume_mesh, plc, method=method, min_dihedral=options.min_dihedral,
                    radius_edge_bound=options.final_radius_edge_bound, isolate=isolate)
