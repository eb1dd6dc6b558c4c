"""The pipeline: the only module that chains the stages.

``mesh(model)`` runs load -> boundary -> unfold -> surface -> intersect ->
conform -> assemble + check -> volume -> regions -> quality and returns a
:class:`MeshResult`.  Each stage is timed; ``progress`` (if given) is called
as ``progress(stage, message)`` when a stage starts.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import numpy as np

from foldmesh import boundary, io, plc, surface, unfold, volume
from foldmesh.surface import routing
from foldmesh.datatypes import PLC, PointCloud, TriSurface
from foldmesh.errors import InputError, IntersectionError, ModelError, SurfaceError
from foldmesh.model import Model, SurfaceSpec
from foldmesh.geometry.quality import quality_summary, tet_volumes
from foldmesh.report.summary import build_summary
from foldmesh.tol import Tolerance

__all__ = ["mesh", "MeshResult", "STAGES"]

log = logging.getLogger(__name__)

STAGES = ("load", "surfaces", "intersect", "conform", "assemble", "volume", "regions", "quality")
Progress = Callable[[str, str], None]


@dataclass
class MeshResult:
    """The meshed model: arrays plus the summary written to ``summary.json``.

    Attributes
    ----------
    points : (n, 3) float
    tets : (m, 4) int
    material_ids : (m,) int
    faces : (k, 3) int
        Mesh triangles that lie on model surfaces or domain faces.
    facet_markers : (k,) int
    face_tets : (k, 2) int
        Tetrahedra on both sides of each face (-1: none).
    surface_names : dict
        Facet marker -> surface name.
    materials : list of dict
    plc : PLC
    summary : dict
    """

    points: np.ndarray
    tets: np.ndarray
    material_ids: np.ndarray
    faces: np.ndarray
    facet_markers: np.ndarray
    face_tets: np.ndarray
    surface_names: dict[int, str]
    materials: list[dict]
    plc: PLC
    summary: dict = field(default_factory=dict)
    well_nodes: dict = field(default_factory=dict)
    well_segments: dict = field(default_factory=dict)

    def write(self, outdir, *, formats=("vtu",)) -> list:
        """Write ``mesh.vtu``, ``surfaces.vtu``, ``summary.json`` and the ``formats`` into ``outdir`` atomically.

        ``formats``: any of :data:`foldmesh.model.EXPORT_FORMATS` (see
        :func:`foldmesh.io.output.write_result`).
        """
        from foldmesh.io.output import write_result

        return write_result(self, outdir, formats=formats)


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


def mesh(model: Model, *, progress: Progress | None = None, isolate: bool = True) -> MeshResult:
    """Mesh a model.

    Parameters
    ----------
    model : Model
    progress : callable, optional
        ``progress(stage, message)`` is called at the start of every stage.
    isolate : bool
        Run TetGen in a child process (default), so that an abort in it
        becomes a :class:`~foldmesh.errors.MeshingError`.

    Returns
    -------
    MeshResult
    """
    if model.domain is None:
        raise ModelError(f"model {model.name!r} has no [domain] box; give `box = [xmin, ymin, zmin, xmax, ymax, zmax]`"
                         " (models closed by their own boundary surfaces are not supported yet)")
    _check_supported(model)
    timer = _Timer(progress)
    tol = Tolerance(scale=model.domain.diagonal)
    # Everything runs in coordinates relative to the domain's lower corner, with
    # the input snapped to a scale-relative grid: the same model at UTM
    # coordinates then gives bit-identical input to every stage and the same mesh.
    origin = np.asarray(model.domain.lower, dtype=float)
    box = model.domain.shifted(-origin)
    units = tuple(replace(u, seeds=tuple(tuple(np.subtract(p, origin)) for p in u.seeds)) for u in model.units)
    with timer.stage("load", f"reading {len(model.surfaces)} surface(s)"):
        clouds = [_load(spec) for spec in model.surfaces]
        clouds = [_localize(c, origin, tol) for c in clouds]
        wells = [tol.quantize(_load_well(w).points - origin, grid=tol.data_grid) for w in model.wells]
    with timer.stage("surfaces", "fitting surfaces (boundary, parameter plane, interpolation)"):
        fitted = [_fit(spec, cloud, model, box, origin, tol) for spec, cloud in zip(model.surfaces, clouds)]
        sheets = [f["sheet"] for f in fitted]
        sides = _bounding_faults(model, sheets, clouds)
        sheets += surface.box_face_sheets(box.lower, box.upper, first_marker=len(sheets) + 1,
                                          length=model.mesh.refine_length)
    # Lines are kept a little past the walls (half a length, plus one node); the
    # triangulated region reaches further and the working meshes further still.
    margin = max(s.length for s in sheets)
    clip_lower, clip_upper = np.subtract(box.lower, 0.5 * margin), np.add(box.upper, 0.5 * margin)
    with timer.stage("intersect", f"intersecting {len(sheets)} surfaces pairwise"):
        corners = _grown_corners(box, 3 * margin)
        meshes = [s.working_mesh(corners, 0.5 * s.length) for s in sheets]
        bounds = np.array([[v.min(axis=0), v.max(axis=0)] for v, _ in meshes])
        lines = plc.intersection_lines(meshes, bounds, clip_lower=clip_lower, clip_upper=clip_upper,
                                       tol=tol.intersect_distance, quantize=tol.quantize)
        _check_horizon_crossings(lines, sheets, sides, box, origin, tol)
        lines, triple = plc.insert_triple_points(lines, [s.to_uv for s in sheets], tol=tol.snap_distance)
        rings = {k: s.rings(0.5 * s.length) for k, s in enumerate(sheets) if s.finite}
        loops, tips = plc.loop_lines(lines, rings, tol=tol.snap_distance)
        loops = _keep_mesh_vertices(loops, sheets)
        lines = plc.resample_lines(lines + loops,
                                   [min(sheets[a].length, sheets[b].length) for a, b in (l.pair for l in lines + loops)])
        chains, crossings, crossing_counts = _wells(model, wells, meshes, sheets, sides, box, origin, tol)
    with timer.stage("conform", "remeshing every surface with its intersection lines"):
        outline_corners = _grown_corners(box, 2 * margin)
        pieces = []
        for k, sheet in enumerate(sheets):
            vertices, triangles = _remesh(sheet, k, lines, outline_corners, model.mesh.min_angle, tol,
                                          points=crossings.get(k))
            keep = _inside(vertices, triangles, box, tol) & _kept_side(vertices, triangles, sides.get(k, []), sheets)
            pieces.append((vertices, triangles[keep], sheet.marker))
    with timer.stage("assemble", "welding and checking the PLC"):
        names = {s.marker: s.name for s in sheets}
        complex_ = plc.weld(pieces, tol=tol.merge_distance)
        finite = {s.marker for s in sheets if s.finite}
        checks = plc.check_plc(complex_, names, min_area=tol.min_area, tol=tol.intersect_distance, origin=origin,
                               allow_free=finite)
        well_ids = []
        if chains:
            vertices, segments, node_ids = plc.attach_segments(complex_.vertices, [c for _, c in chains],
                                                               tol=tol.merge_distance)
            complex_ = PLC(vertices, complex_.triangles, complex_.markers, segments)
            well_ids = [(name, ids) for (name, _), ids in zip(chains, node_ids)]
    with timer.stage("volume", f"{MESHERS[model.mesh.mesher][0]} on {len(complex_.triangles)} triangles"):
        tg = MESHERS[model.mesh.mesher][1](complex_, model, isolate=isolate, tol=tol)
    with timer.stage("regions", "finding compartments and materials"):
        points, tets = tg["points"], tg["tets"]
        compartments = np.round(tg["attributes"]).astype(np.int64)
        marked = tg["face_markers"] > 0
        faces, markers, face_tets = tg["faces"][marked], tg["face_markers"][marked], tg["face_tets"][marked]
        neighbours = _bounding_surfaces(compartments, markers, face_tets, names)
        material_ids, materials, warnings = volume.assign_materials(points, tets, compartments, units,
                                                                    neighbours=neighbours)
    with timer.stage("quality", "measuring element quality"):
        quality = quality_summary(points, tets)
        vols = tet_volumes(points, tets)
        checks += _mesh_checks(vols, box, tol, mesher=model.mesh.mesher)
        well_report = _well_report(well_ids, crossing_counts, points, tets, complex_, tol)
        if well_ids:
            checks.append("wells_are_mesh_edges")
    summary = build_summary(model, sheets, fitted, lines, triple, complex_, points, tets, vols, material_ids,
                            materials, compartments, faces, markers, quality, checks, warnings, timer.timings, tol)
    summary["wells"] = well_report
    for k, entry in enumerate(summary["surfaces"][: len(fitted)]):
        entry["bounded_by"] = [sheets[j].name for j, _ in sides.get(k, [])]
        entry["finite"] = sheets[k].finite
        if sheets[k].finite:
            entry["line_ends_on_boundary"] = tips.get(k, 0)
    complex_ = PLC(complex_.vertices + origin, complex_.triangles, complex_.markers)
    well_nodes: dict[str, list] = {}
    for name, ids in well_ids:
        well_nodes.setdefault(name, []).append(ids)
    return MeshResult(points + origin, tets, material_ids, faces, markers, face_tets, names, materials, complex_,
                      summary, well_nodes={name: np.concatenate(parts) for name, parts in well_nodes.items()},
                      well_segments={name: np.vstack([np.column_stack([p[:-1], p[1:]]) for p in parts])
                                     for name, parts in well_nodes.items()})


# --- volume meshers --------------------------------------------------------------------------


def _tetgen(complex_: PLC, model: Model, *, isolate: bool, tol: Tolerance) -> dict:
    max_volume = model.mesh.max_volume or model.mesh.refine_length**3 * np.sqrt(2) / 12
    return volume.tetrahedralize(complex_, max_radius_edge=model.mesh.max_radius_edge, max_volume=max_volume,
                                 preserve_surfaces=model.mesh.preserve_surfaces, isolate=isolate, snap=tol.quantize)


def _tetwild(complex_: PLC, model: Model, *, isolate: bool, tol: Tolerance) -> dict:
    return volume.tetrahedralize_tetwild(complex_, edge_length=model.mesh.refine_length,
                                         envelope=tol.envelope_distance, isolate=isolate, snap=tol.quantize)


# mesher name -> (display name, function(PLC, model, isolate=, tol=) -> dict of TetGen's keys)
MESHERS = {"tetgen": ("TetGen", _tetgen), "tetwild": ("TetWild", _tetwild)}


# --- load and fit ----------------------------------------------------------------------------


def _check_supported(model: Model) -> None:
    """Refuse options of the model file that this version cannot honour, instead of ignoring them."""
    if model.mesh.mesher not in MESHERS:
        raise ModelError(f"model {model.name!r}: mesher = {model.mesh.mesher!r} is not available in this version; "
                         f"use one of {', '.join(repr(m) for m in MESHERS)}")
    if model.mesh.mesher == "tetwild" and model.wells:
        raise ModelError(f"model {model.name!r}: mesher = \"tetwild\" cannot keep [[well]] {model.wells[0].name!r} "
                         'as mesh edges (fTetWild moves input vertices); use mesher = "tetgen", or remove the wells')



def _load(spec: SurfaceSpec) -> PointCloud | TriSurface:
    """The surface's data: a TriSurface when it is meshed by its own triangles (boundary "auto"/"mesh"), else a cloud."""
    data = spec.data if spec.data is not None else io.read(spec.source, name=spec.name)
    if isinstance(data, TriSurface) and (spec.as_points or spec.boundary not in ("auto", "mesh")):
        data = PointCloud(data.vertices, spec.name)
    elif isinstance(data, TriSurface):
        data = TriSurface(data.vertices, data.faces, spec.name)
    if not isinstance(data, (PointCloud, TriSurface)):
        raise InputError(f"surface {spec.name!r}: data must be a PointCloud or TriSurface, got {type(data).__name__}")
    if spec.boundary == "mesh" and isinstance(data, PointCloud):
        raise ModelError(f"surface {spec.name!r}: boundary = \"mesh\" needs a triangulated source (its edges used by "
                         "one triangle are the boundary), but "
                         + ("as_points = true" if spec.as_points else "the source holds only points")
                         + '; use boundary = "alpha" or "convex" for a cloud')
    pts = _points(data)
    bad = ~np.all(np.isfinite(pts), axis=1)
    if np.any(bad):
        raise InputError(f"surface {spec.name!r}: {int(bad.sum())} point(s) with NaN or infinite coordinates "
                         f"(first: row {int(np.flatnonzero(bad)[0]) + 1}); remove or fill those rows")
    if len(pts) < 3:
        raise InputError(f"surface {spec.name!r}: {len(pts)} point(s) given, at least 3 are needed")
    return data


def _points(data: PointCloud | TriSurface) -> np.ndarray:
    return data.vertices if isinstance(data, TriSurface) else data.points


def _localize(data: PointCloud | TriSurface, origin, tol: Tolerance) -> PointCloud | TriSurface:
    """Data in local coordinates, snapped; a triangulated surface on a grid fine enough to keep its boundary."""
    if isinstance(data, TriSurface):
        return TriSurface(tol.quantize(data.vertices - origin, grid=tol.merge), data.faces, data.name)
    return PointCloud(tol.quantize(data.points - origin, grid=tol.data_grid), data.name)


def _fit_mesh(spec: SurfaceSpec, data: TriSurface, model: Model) -> dict:
    """A triangulated surface meshed by its own triangles inside its exact boundary loops."""
    pts = data.vertices
    frame, _ = unfold.parameterize(pts, method="pca")
    loops = boundary.mesh_loops(pts, data.faces, name=spec.name)
    marker = 1 + [s.name for s in model.surfaces].index(spec.name)
    sheet = surface.MeshSheet.from_mesh(spec.name, marker, spec.role, pts, data.faces, loops, frame,
                                        model.refine_length(spec), unfold=spec.unfold)
    edges = pts[data.faces] - pts[np.roll(data.faces, -1, axis=1)]
    return {"sheet": sheet, "data_loop": sheet.to_uv(sheet.loops[0]), "planarity": unfold.planarity(pts),
            "duplicates": {"merged": 0, "max_spread": 0.0}, "points": len(pts),
            "spacing": float(np.median(np.linalg.norm(edges, axis=2))), "boundary": "mesh",
            "loops": [len(loop) for loop in loops]}


def _fit(spec: SurfaceSpec, cloud: PointCloud | TriSurface, model: Model, box, origin, tol: Tolerance) -> dict:
    pts = _points(cloud)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    if np.any(lo > np.asarray(box.upper)) or np.any(hi < np.asarray(box.lower)):
        domain = model.domain
        raise SurfaceError(f"surface {spec.name!r} lies entirely outside the domain box "
                           f"{list(domain.lower) + list(domain.upper)} (its points span "
                           f"{(lo + origin).round(3).tolist()} to {(hi + origin).round(3).tolist()}); check its "
                           "coordinates (units, UTM zone, z up vs depth) or the domain")
    if isinstance(cloud, TriSurface):
        return _fit_mesh(spec, cloud, model)
    route = routing.choose(pts, unfold_method=spec.unfold, boundary_method=spec.boundary, name=spec.name, tol=tol)
    if route["unfold"] == "isomap":
        return routing.fit_folded(spec, pts, marker=1 + [s.name for s in model.surfaces].index(spec.name),
                                  length=model.refine_length(spec), box=box, origin=origin, tol=tol, decision=route)
    frame, uv = unfold.parameterize(pts, method="pca")
    w = frame.to_local(pts)[:, 2]
    ratio = unfold.planarity(pts)
    # Duplicates distort every spacing estimate, so the merge radius comes from
    # the mean density over the convex hull instead.
    hull = uv[boundary.convex_loop(uv)] if len(uv) >= 3 else uv
    density_spacing = np.sqrt(abs(boundary.loop_area(hull)) / len(uv)) if len(hull) >= 3 else 0.0
    uv_m, w_m, dup = surface.merge_duplicates(uv, w, radius=max(0.05 * density_spacing, tol.merge_distance))
    if dup["merged"]:
        log.info("surface %r: merged %d duplicate or near-duplicate point(s) (largest height spread %.3g)",
                 spec.name, dup["merged"], dup["max_spread"])
    height = surface.fit_height(uv_m, w_m, method=spec.interpolation, smoothing=spec.smoothing, name=spec.name)
    spacing = boundary.spacing(uv_m)
    method = route["boundary"]
    loop = routing.planar_loop(method, uv_m, frame.to_model(np.column_stack([uv_m, w_m])), spec.name)
    marker = 1 + [s.name for s in model.surfaces].index(spec.name)
    loops = () if spec.extend else (frame.to_model(np.column_stack([uv_m[loop], height(uv_m[loop])])),)
    sheet = surface.Sheet(spec.name, marker, spec.role, frame, height, model.refine_length(spec), loops)
    return {"sheet": sheet, "data_loop": uv_m[loop], "planarity": ratio, "duplicates": dup,
            "points": len(pts), "spacing": spacing, "boundary": method, "routing": route}


def _keep_mesh_vertices(loops, sheets) -> list:
    """Loops of triangulated surfaces keep every input boundary vertex as a fixed node (boundary = "mesh")."""
    out = []
    for line in loops:
        sheet = sheets[line.pair[0]]
        if isinstance(sheet, surface.MeshSheet):
            keep = np.flatnonzero(sheet.is_boundary_vertex(line.points))
            line = plc.Line(line.pair, line.points, line.closed, np.union1d(line.fixed, keep).astype(np.int64))
        out.append(line)
    return out


def _grown_corners(box, margin: float) -> np.ndarray:
    lo, hi = np.subtract(box.lower, margin), np.add(box.upper, margin)
    bits = np.array([[(i >> k) & 1 for k in range(3)] for i in range(8)], dtype=bool)
    return np.where(bits, hi, lo)


def _bounding_faults(model: Model, sheets, clouds) -> dict[int, list[tuple[int, float]]]:
    """Which faults bound each surface, and on which side of each its data lie.

    A surface bounded by a fault (a horizon patch of one fault block) is
    extended across the fault and then clipped to its own side.  Given by
    ``bounded_by`` in the model, else found: a horizon whose data lie (98 %)
    on one side of a fault that reaches the walls.
    """
    index = {s.name: k for k, s in enumerate(sheets)}
    out: dict[int, list[tuple[int, float]]] = {}
    for k, spec in enumerate(model.surfaces):
        if spec.bounded_by is not None:
            candidates = [index[n] for n in spec.bounded_by]
        elif spec.role == "horizon":
            candidates = [j for j, s in enumerate(sheets) if s.role == "fault" and not s.finite and j != k]
        else:
            candidates = []
        points = _points(clouds[k])
        sample = points[:: max(len(points) // 2000, 1)]  # a few thousand points decide the side
        for j in candidates:
            side = np.sign(sheets[j].offset(sample))
            share = max(np.mean(side > 0), np.mean(side < 0))
            if spec.bounded_by is not None or share >= 0.98:
                out.setdefault(k, []).append((j, 1.0 if np.mean(side > 0) >= 0.5 else -1.0))
                log.info("surface %r is bounded by %r (%.1f %% of its data on one side)",
                         spec.name, sheets[j].name, 100 * share)
    return out


def _kept_side(vertices, triangles, faults, sheets) -> np.ndarray:
    return _kept_points(vertices[triangles].mean(axis=1), faults, sheets)


def _kept_points(points, faults, sheets) -> np.ndarray:
    keep = np.ones(len(points), dtype=bool)
    for j, sign in faults:
        keep &= sheets[j].offset(points) * sign > 0
    return keep


# --- wells -----------------------------------------------------------------------------------


def _load_well(spec):
    from foldmesh.datatypes import Polyline

    data = spec.data if spec.data is not None else io.read_polyline(spec.source, name=spec.name)
    if not isinstance(data, Polyline):
        data = Polyline(np.asarray(data, dtype=float), name=spec.name)
    if len(data.points) < 2 or not np.all(np.isfinite(data.points)):
        raise InputError(f"well {spec.name!r}: a trajectory needs at least 2 finite x, y, z rows")
    return data


def _wells(model, wells, meshes, sheets, sides, box, origin, tol: Tolerance):
    """Well node chains (name, (q, 3) nodes) and, per surface, the points where wells cross it."""
    chains, crossings = [], {}
    counts: dict[str, dict[str, int]] = {}

    def accept(k, points):
        return box.contains(points, tol=tol.snap_distance) & _kept_points(points, sides.get(k, []), sheets)

    for spec, points in zip(model.wells, wells):
        length = spec.refine_length or model.mesh.refine_length
        pieces, found = plc.well_nodes(points, meshes, accept, lower=box.lower, upper=box.upper, length=length,
                                       tol=tol.snap_distance)
        if not pieces:
            raise ModelError(f"well {spec.name!r} lies entirely outside the domain box; check its coordinates")
        chains.extend((spec.name, piece) for piece in pieces)
        counts[spec.name] = {sheets[k].name: int(len(pts)) for k, pts in found.items()}
        for k, pts in found.items():
            crossings.setdefault(k, []).append(pts)
    return chains, {k: np.vstack(v) for k, v in crossings.items()}, counts


def _well_report(well_ids, crossing_counts, points, tets, complex_, tol: Tolerance) -> list[dict]:
    from foldmesh.errors import MeshingError

    if not well_ids:
        return []
    edges = np.sort(tets[:, [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]].reshape(-1, 2), axis=1)
    n = len(points)
    have = np.unique(edges[:, 0] * n + edges[:, 1])
    report = {}
    for name, ids in well_ids:
        if not np.allclose(points[ids], complex_.vertices[ids], rtol=0, atol=tol.quantum()):
            raise MeshingError(f"well {name!r}: its nodes moved in the volume mesh; TetGen did not keep its input "
                               "vertices")
        seg = np.sort(np.column_stack([ids[:-1], ids[1:]]), axis=1)
        covered = np.isin(seg[:, 0] * n + seg[:, 1], have)
        entry = report.setdefault(name, {"name": name, "nodes": [], "segments": 0, "covered": 0, "length": 0.0})
        entry["nodes"].extend(ids.tolist())
        entry["segments"] += len(seg)
        entry["covered"] += int(covered.sum())
        entry["length"] += float(np.linalg.norm(np.diff(points[ids], axis=0), axis=1).sum())
    for entry in report.values():
        entry["coverage"] = entry["covered"] / max(entry["segments"], 1)
        if entry["coverage"] < 1.0:
            raise MeshingError(f"well {entry['name']!r}: {entry['segments'] - entry['covered']} of its segments are "
                               "not edges of the tetrahedral mesh")
        entry["surface_crossings"] = crossing_counts.get(entry["name"], {})
    return list(report.values())


def _check_horizon_crossings(lines, sheets, sides, box, origin, tol: Tolerance) -> None:
    for line in lines:
        a, b = (sheets[k] for k in line.pair)
        if a.role == "horizon" and b.role == "horizon":
            inside = box.contains(line.points, tol=-tol.snap_distance)
            for k in line.pair:
                for j, sign in sides.get(k, []):
                    inside &= sheets[j].offset(line.points) * sign > 0
            if np.any(inside):
                where = line.points[np.flatnonzero(inside)[0]] + origin
                raise IntersectionError(
                    f"horizons {a.name!r} and {b.name!r} cross inside the domain near {where.round(2).tolist()}; "
                    "where data is missing their extensions meet — add data there, or trim the domain box")


# --- conform ---------------------------------------------------------------------------------


def _remesh(sheet, index: int, lines, outline_corners: np.ndarray, min_angle: float, tol: Tolerance, points=None):
    # A finite sheet is bounded by its own loops, which are among its lines.
    outline = np.zeros((0, 2)) if sheet.finite else sheet.outline(outline_corners, sheet.length)
    uv, xyz, segments = plc.surface_constraints(lines, index, sheet.to_uv, outline, points=points)
    tri_uv, triangles = surface.triangulate(uv, segments, length=sheet.length, min_angle=min_angle,
                                            snap=tol.quantize, name=sheet.name)
    if len(sheet.loops) > 1:
        centroids = tri_uv[triangles].mean(axis=1)
        in_hole = np.zeros(len(triangles), dtype=bool)
        for hole in sheet.loops[1:]:
            in_hole |= boundary.points_in_loop(centroids, sheet.to_uv(hole))
        triangles = triangles[~in_hole]
    vertices = sheet.lift(tri_uv)
    fixed = np.all(np.isfinite(xyz), axis=1)
    vertices[: len(xyz)][fixed] = xyz[fixed]
    return vertices, triangles


def _inside(vertices, triangles, box, tol: Tolerance) -> np.ndarray:
    centroids = vertices[triangles].mean(axis=1)
    return box.contains(centroids, tol=tol.snap_distance)


# --- regions and checks ----------------------------------------------------------------------


def _bounding_surfaces(compartments, markers, face_tets, names) -> dict[int, list[str]]:
    out: dict[int, set] = {}
    for side in (0, 1):
        has = face_tets[:, side] >= 0
        comps = compartments[face_tets[has, side]]
        for comp, marker in set(zip(comps.tolist(), markers[has].tolist())):
            out.setdefault(comp, set()).add(names.get(marker, str(marker)))
    return {c: sorted(v) for c, v in out.items()}


def _mesh_checks(vols, box, tol: Tolerance, *, mesher: str = "tetgen") -> list[str]:
    from foldmesh.errors import MeshingError

    if np.any(vols <= 0):
        raise MeshingError(f"{int(np.sum(vols <= 0))} tetrahedra have zero or negative volume")
    total = float(vols.sum())
    # TetGen keeps the walls exactly; TetWild's walls may stray by its envelope.
    allowed = 1e-6 * box.volume if mesher == "tetgen" else tol.envelope_distance * 2 * float(
        np.sum(box.extent * np.roll(box.extent, 1)))
    if abs(total - box.volume) > allowed:
        raise MeshingError(f"the tetrahedra fill {total:.6g} of the domain's {box.volume:.6g}: the mesh has holes "
                           "or overlaps; check the PLC")
    return ["positive_volumes", "fills_domain"]
