"""The pipeline: the only module that chains the stages.

``mesh(model)`` runs (compile, when numba's cache misses a kernel) -> load -> surfaces (boundary, unfold, fit) -> intersect ->
conform -> assemble + check -> volume -> regions -> quality and returns a
:class:`MeshResult`.  It holds no algorithm: each stage is one call of a
stage's public function, passing typed results on.  Each stage is timed;
``progress`` (if given) is called as ``progress(stage, message)`` when a
stage starts.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from foldmesh import plc, surface, volume
from foldmesh.datatypes import PLC, TetMesh
from foldmesh.geometry.jit import kernels_cached
from foldmesh.geometry.quality import measure_quality
from foldmesh.geometry.warmup import compile_kernels
from foldmesh.io.load import load_surface, load_well, split_sources
from foldmesh.model import Model
from foldmesh.report.summary import build_summary, mesh_misfit
from foldmesh.tol import Tolerance

__all__ = ["mesh", "compare", "MeshResult", "STAGES"]

log = logging.getLogger(__name__)

STAGES = ("load", "estimate", "surfaces", "intersect", "conform", "assemble", "volume", "optimize", "regions",
          "quality")
Progress = Callable[[str, str], None]


@dataclass(frozen=True, eq=False)
class MeshResult:
    """The meshed model: the tetrahedral mesh plus the summary written to ``summary.json``.

    Attributes
    ----------
    mesh : TetMesh
        Points (model coordinates), tets, material ids, marked faces and the tets on both sides of each face.
    surface_names : dict
        Facet marker -> surface name.
    materials : list of dict
    plc : PLC
        The PLC that was meshed (model coordinates).
    summary : dict
    well_nodes : dict
        Well name -> (q,) mesh node ids along the well.
    well_segments : dict
        Well name -> (s, 2) mesh node ids of its segments.
    export : tuple of str
        The model's ``[export] formats``: what :meth:`write` writes unless told otherwise.
    """

    mesh: TetMesh
    surface_names: dict[int, str]
    materials: list[dict]
    plc: PLC
    summary: dict = field(default_factory=dict)
    well_nodes: dict = field(default_factory=dict)
    well_segments: dict = field(default_factory=dict)
    export: tuple[str, ...] = ("vtu",)

    points = property(lambda self: self.mesh.points, doc="(n, 3) float")
    tets = property(lambda self: self.mesh.tets, doc="(m, 4) int")
    material_ids = property(lambda self: self.mesh.material_ids, doc="(m,) int")
    faces = property(lambda self: self.mesh.faces, doc="(k, 3) int: mesh triangles on model surfaces or domain faces")
    facet_markers = property(lambda self: self.mesh.facet_markers, doc="(k,) int")
    face_tets = property(lambda self: self.mesh.face_tets, doc="(k, 2) int: tets on both sides of each face (-1: none)")

    def write(self, outdir, *, formats=None) -> list:
        """Write ``mesh.vtu``, ``surfaces.vtu``, ``summary.json`` and the ``formats`` into ``outdir`` atomically.

        ``formats``: any of :data:`foldmesh.model.EXPORT_FORMATS` (see
        :func:`foldmesh.io.output.write_result`); default: the model's
        ``[export] formats`` (:attr:`export`).  Returns the paths written.
        """
        from foldmesh.io.output import write_result

        return write_result(self, outdir, formats=self.export if formats is None else formats)


class _Timer:
    def __init__(self, progress: Progress | None):
        self.timings: dict[str, float] = {}
        self.progress = progress

    @contextmanager
    def stage(self, name: str, message: str):
        if self.progress:
            self.progress(name, message)
        log.info("%s: %s", name, message)
        start = time.perf_counter()
        yield
        self.timings[name] = self.timings.get(name, 0.0) + time.perf_counter() - start

    def notes(self, name: str) -> Callable[[str], None] | None:
        """``message -> progress(name, message)``: news from inside stage ``name`` (``None`` without progress)."""
        return None if self.progress is None else (lambda message: self.progress(name, message))


def mesh(model: Model, *, progress: Progress | None = None, isolate: bool = True) -> MeshResult:
    """Mesh a model.

    Parameters
    ----------
    model : Model
    progress : callable, optional
        ``progress(stage, message)`` is called at the start of every stage, and
        again with the same stage for news from inside it (the mesher's phases
        and elapsed time while it runs).
    isolate : bool
        Run the volume mesher in a child process (default), so that an abort
        in it becomes a :class:`~foldmesh.errors.MeshingError`.

    Returns
    -------
    MeshResult
    """
    model.require_domain()
    timer = _Timer(progress)
    tol = Tolerance(scale=model.domain.diagonal)
    # Everything runs relative to the domain's lower corner, on snapped input
    # (see foldmesh.io.load): a model at UTM coordinates meshes identically.
    origin = np.asarray(model.domain.lower, dtype=float)
    box = model.domain.shifted(-origin)
    units = tuple(replace(u, seeds=tuple(tuple(np.subtract(p, origin)) for p in u.seeds)) for u in model.units)
    if not kernels_cached():
        with timer.stage("compile", "compiling kernels (first run only)"):
            compile_kernels()
    with timer.stage("load", f"reading {len(model.surfaces)} surface(s)"):
        sources = split_sources(model, [load_surface(spec, origin=origin, tol=tol, realization=model.realization)
                                        for spec in model.surfaces])
        wells = [load_well(spec, origin=origin, tol=tol) for spec in model.wells]
    run, data = sources.model, sources.data  # the surfaces meshed: a multi-piece source split into its pieces
    size = volume.estimate_size(run, data, wells, box=box)
    with timer.stage("estimate", size.describe()):
        volume.check_size(size)
    with timer.stage("surfaces", "fitting surfaces (boundary, parameter plane, interpolation)"):
        fitted = [surface.fit_surface(spec, d, model=run, box=box, origin=origin, tol=tol, marker=marker)
                  for spec, d, marker in zip(run.surfaces, data, sources.markers)]
        sides = surface.fault_blocks(run, [f.sheet for f in fitted], data)
        fitted = surface.bound_folds(fitted, sides, box=box, origin=origin, tol=tol)
        column = surface.resolve_column(run, fitted, data, sides, box, origin=origin, tol=tol)
        fitted, sides = list(column.fitted), column.sides
        sheets = [f.sheet for f in fitted] + surface.box_face_sheets(
            box.lower, box.upper, first_marker=sources.next_marker, length=model.mesh.refine_length)
    with timer.stage("intersect", f"intersecting {len(sheets)} surfaces pairwise"):
        lengths = [w.refine_length or model.mesh.refine_length for w in model.wells]
        network = plc.build_network(sheets, sides, box, wells=wells, well_lengths=lengths, origin=origin, tol=tol)
    with timer.stage("conform", "remeshing every surface with its intersection lines"):
        pieces = plc.conform_surfaces(sheets, network, sides, box, min_angle=model.mesh.min_angle, tol=tol,
                                       origin=origin)
    with timer.stage("assemble", "welding and checking the PLC"):
        assembled = plc.assemble_plc(pieces, sheets, network, origin=origin, tol=tol, units=units,
                                     names=sources.names)
    mesher = volume.MESHER_NAMES[model.mesh.mesher]
    with timer.stage("volume", f"{mesher} on {len(assembled.plc.triangles)} triangles (estimate: at most "
                               f"~{size.tets:,} tetrahedra)"):
        # The mesher runs in a child process: meanwhile this one measures the PLC's misfit to the data (the mesh's
        # marked faces are the PLC's triangles) and loads what the later stages need.
        with _Meanwhile(enabled=isolate) as meanwhile:
            plc_misfit = (meanwhile.submit(mesh_misfit, assembled.plc.vertices, assembled.plc.triangles,
                                           assembled.plc.markers, sheets, data, box) if data else None)
            meanwhile.submit(_prepare_later_stages)
            tetra = volume.mesh_volume(assembled.plc, model.mesh, isolate=isolate, tol=tol,
                                       progress=timer.notes("volume"))
    with timer.stage("optimize", f"element optimisation ({model.mesh.optimize})"):
        optimized = volume.optimize_volume(tetra, assembled.plc, model.mesh, isolate=isolate)
        tetra = optimized.mesh
    with timer.stage("regions", "finding compartments and materials"):
        regions = volume.find_regions(tetra, units, assembled.names, origin=origin)
    with timer.stage("quality", "measuring element quality"):
        quality, volumes = measure_quality(tetra.points, tetra.tets, min_dihedral=model.mesh.min_dihedral,
                                           max_radius_edge=model.mesh.final_radius_edge_bound)
        checks = assembled.checks + volume.check_volume(volumes, box, tol, mesher=model.mesh.mesher,
                                                        points=tetra.points, tets=tetra.tets, origin=origin,
                                                        optimize=model.mesh.optimize)
        wells_report = volume.well_report(assembled.well_ids, network.wells.counts, tetra.points, tetra.tets,
                                          assembled.plc, tol)
        checks += ["wells_are_mesh_edges"] if assembled.well_ids else []
    summary = build_summary(model, fitted, sheets, sides, network, assembled, tetra, regions, volumes, quality,
                            checks, wells_report, timer.timings, tol, optimized=optimized, column=column, data=data,
                            origin=origin, pieces=sources.pieces, meshed=run.surfaces,
                            plc_misfit=plc_misfit.result() if plc_misfit is not None else None)
    summary["estimate"] = {**asdict(size), "elements": size.elements}
    return _result(tetra, regions, assembled, summary, origin, model.export)


class _Meanwhile:
    """Jobs that do not need the volume mesh, run on one thread while the mesher's child process works.

    The main thread only waits for the child then, so the jobs take no wall time of their own; each runs numba
    with one thread (the mesher has the other core).  Every job has finished when the block ends (its error is
    raised by ``result()``).  Not enabled (the mesher in this process): a job runs when its result is asked for.
    """

    def __init__(self, *, enabled: bool):
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="foldmesh-meanwhile") if enabled else None

    def submit(self, function, *args):
        if self._pool is None:
            return _Later(function, args)
        return self._pool.submit(_one_thread, function, *args)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=exc[0] is not None)
        return False


class _Later:
    """A job run when its result is first asked for."""

    def __init__(self, function, args):
        self._call = lambda: function(*args)

    def result(self):
        value = self._call()
        self._call = lambda: value
        return value


def _one_thread(function, *args):
    import numba

    numba.set_num_threads(1)  # thread-local: the main thread keeps every core for the stages after the mesher
    return function(*args)


def _prepare_later_stages() -> None:
    """Load what the stages after the mesher use: their numba kernels from the cache, the VTK writers."""
    if kernels_cached():
        compile_kernels()  # every kernel called once on tiny inputs: loaded from numba's cache
    import pyvista  # noqa: F401  (writes mesh.vtu and surfaces.vtu)
    from vtkmodules import vtkIOXML  # noqa: F401


def _result(tetra, regions, assembled, summary: dict, origin: np.ndarray, export: tuple[str, ...]) -> MeshResult:
    """The result in model coordinates, with every well's nodes and segments gathered over its chains."""
    chains: dict[str, list] = {}
    for name, ids in assembled.well_ids:
        chains.setdefault(name, []).append(ids)
    complex_ = assembled.plc
    return MeshResult(
        TetMesh(tetra.points + origin, tetra.tets, regions.material_ids, regions.faces, regions.facet_markers,
                regions.face_tets),
        assembled.names, regions.materials, PLC(complex_.vertices + origin, complex_.triangles, complex_.markers),
        summary,
        well_nodes={name: np.concatenate(parts) for name, parts in chains.items()},
        well_segments={name: np.vstack([np.column_stack([p[:-1], p[1:]]) for p in parts])
                       for name, parts in chains.items()},
        export=tuple(export))


# --- orchestration: TetGen vs TetWild ---


def compare(model: Model, *, progress: Progress | None = None, isolate: bool = True):
    """Mesh ``model`` with TetGen and with TetWild; the facts of both (:func:`foldmesh.report.compare_meshes`).

    fTetWild cannot keep wells as edges: it meshes the model without them.
    ``progress`` stages are prefixed with the mesher.  Returns a
    :class:`~foldmesh.report.Comparison`, written by :func:`foldmesh.report.write_comparison`.
    """
    from foldmesh.report.compare import COMPARED, compare_meshes

    results, wall = {}, {}
    for key, label in COMPARED.items():
        step = (lambda s, m, label=label: progress(f"{label} {s}", m)) if progress else None
        variant = replace(model, mesh=replace(model.mesh, mesher=key), wells=() if key == "tetwild" else model.wells)
        start = time.perf_counter()
        results[key] = mesh(variant, progress=step, isolate=isolate)
        wall[key] = time.perf_counter() - start
    if progress:
        progress("compare", "volumes, areas, quality and distances to the PLC")
    return compare_meshes(model, results, run_times=wall)
