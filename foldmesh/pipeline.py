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
from foldmesh.datatypes import PLC, PointCloud, TriSurface
from foldmesh.errors import InputError, IntersectionError, ModelError, SurfaceError
from foldmesh.model import Model, SurfaceSpec
from foldmesh.quality import quality_summary, tet_volumes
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

    def write(self, outdir, *, formats=("vtu",)) -> list:
        """Write ``mesh.vtu``, ``surfaces.vtu`` and ``summary.json`` into ``outdir`` atomically."""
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
        clouds = [PointCloud(tol.quantize(c.points - origin, grid=tol.data_grid), c.name) for c in clouds]
    with timer.stage("surfaces", "fitting surfaces (boundary, parameter plane, interpolation)"):
        fitted = [_fit(spec, cloud, model, box, origin, tol) for spec, cloud in zip(model.surfaces, clouds)]
        sheets = [f["sheet"] for f in fitted]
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
        _check_horizon_crossings(lines, sheets, box, origin, tol)
        lines, triple = plc.insert_triple_points(lines, [s.to_uv for s in sheets], tol=tol.snap_distance)
        lines = plc.resample_lines(lines, [min(sheets[a].length, sheets[b].length) for a, b in (l.pair for l in lines)])
    with timer.stage("conform", "remeshing every surface with its intersection lines"):
        outline_corners = _grown_corners(box, 2 * margin)
        pieces, per_surface = [], []
        for k, sheet in enumerate(sheets):
            vertices, triangles = _remesh(sheet, k, lines, outline_corners, model.mesh.min_angle, tol)
            keep = _inside(vertices, triangles, box, tol)
            pieces.append((vertices, triangles[keep], sheet.marker))
    with timer.stage("assemble", "welding and checking the PLC"):
        names = {s.marker: s.name for s in sheets}
        complex_ = plc.weld(pieces, tol=tol.merge_distance)
        checks = plc.check_plc(complex_, names, min_area=tol.min_area, tol=tol.intersect_distance, origin=origin)
    max_volume = model.mesh.max_volume or model.mesh.refine_length**3 * np.sqrt(2) / 12
    with timer.stage("volume", f"TetGen on {len(complex_.triangles)} triangles"):
        tg = volume.tetrahedralize(complex_, max_radius_edge=model.mesh.max_radius_edge, max_volume=max_volume,
                                   preserve_surfaces=model.mesh.preserve_surfaces, isolate=isolate,
                                   snap=tol.quantize)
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
        checks += _mesh_checks(vols, box, tol)
    summary = _summary(model, sheets, fitted, lines, triple, complex_, points, tets, vols, material_ids, materials,
                       compartments, faces, markers, quality, checks, warnings, timer.timings, tol)
    complex_ = PLC(complex_.vertices + origin, complex_.triangles, complex_.markers)
    return MeshResult(points + origin, tets, material_ids, faces, markers, face_tets, names, materials, complex_,
                      summary)


# --- load and fit ----------------------------------------------------------------------------


def _check_supported(model: Model) -> None:
    """Refuse options of the model file that this version cannot honour, instead of ignoring them."""
    if model.mesh.mesher != "tetgen":
        raise ModelError(f"model {model.name!r}: mesher = {model.mesh.mesher!r} is not available in this version; "
                         'use mesher = "tetgen"')
    if model.wells:
        raise ModelError(f"model {model.name!r}: [[well]] {model.wells[0].name!r}: wells as mesh constraints are not "
                         "available in this version; remove the [[well]] tables to mesh without them")
    for spec in model.surfaces:
        if spec.unfold == "isomap" or spec.boundary in ("angular_gap", "mesh"):
            raise ModelError(f"surface {spec.name!r}: unfold = {spec.unfold!r}, boundary = {spec.boundary!r}: "
                             "Isomap unfolding and angular-gap / mesh boundaries are not available in this version; "
                             'use unfold = "pca" with boundary = "alpha" or "convex"')



def _load(spec: SurfaceSpec) -> PointCloud:
    data = spec.data if spec.data is not None else io.read(spec.source, name=spec.name)
    if isinstance(data, TriSurface):
        data = PointCloud(data.vertices, spec.name)
    if not isinstance(data, PointCloud):
        raise InputError(f"surface {spec.name!r}: data must be a PointCloud or TriSurface, got {type(data).__name__}")
    pts = data.points
    bad = ~np.all(np.isfinite(pts), axis=1)
    if np.any(bad):
        raise InputError(f"surface {spec.name!r}: {int(bad.sum())} point(s) with NaN or infinite coordinates "
                         f"(first: row {int(np.flatnonzero(bad)[0]) + 1}); remove or fill those rows")
    if len(pts) < 3:
        raise InputError(f"surface {spec.name!r}: {len(pts)} point(s) given, at least 3 are needed")
    return data


def _fit(spec: SurfaceSpec, cloud: PointCloud, model: Model, box, origin, tol: Tolerance) -> dict:
    pts = cloud.points
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    if np.any(lo > np.asarray(box.upper)) or np.any(hi < np.asarray(box.lower)):
        domain = model.domain
        raise SurfaceError(f"surface {spec.name!r} lies entirely outside the domain box "
                           f"{list(domain.lower) + list(domain.upper)} (its points span "
                           f"{(lo + origin).round(3).tolist()} to {(hi + origin).round(3).tolist()}); check its "
                           "coordinates (units, UTM zone, z up vs depth) or the domain")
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
    method = "convex" if spec.boundary == "convex" else "alpha"
    loop = boundary.convex_loop(uv_m) if method == "convex" else boundary.alpha_loop(uv_m)
    marker = 1 + [s.name for s in model.surfaces].index(spec.name)
    sheet = surface.Sheet(spec.name, marker, spec.role, frame, height, model.refine_length(spec))
    return {"sheet": sheet, "data_loop": uv_m[loop], "planarity": ratio, "duplicates": dup,
            "points": len(pts), "spacing": spacing, "boundary": method}


def _grown_corners(box, margin: float) -> np.ndarray:
    lo, hi = np.subtract(box.lower, margin), np.add(box.upper, margin)
    bits = np.array([[(i >> k) & 1 for k in range(3)] for i in range(8)], dtype=bool)
    return np.where(bits, hi, lo)


def _check_horizon_crossings(lines, sheets, box, origin, tol: Tolerance) -> None:
    for line in lines:
        a, b = (sheets[k] for k in line.pair)
        if a.role == "horizon" and b.role == "horizon":
            inside = box.contains(line.points, tol=-tol.snap_distance)
            if np.any(inside):
                where = line.points[np.flatnonzero(inside)[0]] + origin
                raise IntersectionError(
                    f"horizons {a.name!r} and {b.name!r} cross inside the domain near {where.round(2).tolist()}; "
                    "where data is missing their extensions meet — add data there, or trim the domain box")


# --- conform ---------------------------------------------------------------------------------


def _remesh(sheet, index: int, lines, outline_corners: np.ndarray, min_angle: float, tol: Tolerance):
    outline = sheet.outline(outline_corners, sheet.length)
    uv, xyz, segments = plc.surface_constraints(lines, index, sheet.to_uv, outline)
    tri_uv, triangles = surface.triangulate(uv, segments, length=sheet.length, min_angle=min_angle,
                                            snap=tol.quantize, name=sheet.name)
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


def _mesh_checks(vols, box, tol: Tolerance) -> list[str]:
    from foldmesh.errors import MeshingError

    if np.any(vols <= 0):
        raise MeshingError(f"{int(np.sum(vols <= 0))} tetrahedra have zero or negative volume")
    total = float(vols.sum())
    if abs(total - box.volume) > 1e-6 * box.volume:
        raise MeshingError(f"the tetrahedra fill {total:.6g} of the domain's {box.volume:.6g}: the mesh has holes "
                           "or overlaps; check the PLC")
    return ["positive_volumes", "fills_domain"]


def _summary(model, sheets, fitted, lines, triple, complex_, points, tets, vols, material_ids, materials,
             compartments, faces, markers, quality, checks, warnings, timings, tol) -> dict:
    from foldmesh import __version__

    areas = plc.triangle_areas(points, faces)
    surfaces = []
    for k, sheet in enumerate(sheets):
        mine = markers == sheet.marker
        entry = {"name": sheet.name, "marker": sheet.marker, "role": sheet.role,
                 "triangles": int(mine.sum()), "area": float(areas[mine].sum())}
        if k < len(fitted):
            entry.update(_fit_report(fitted[k], points, faces[mine]))
        surfaces.append(entry)
    mats = []
    for m in materials:
        sel = material_ids == m["material_id"]
        mats.append({**m, "tets": int(sel.sum()), "volume": float(vols[sel].sum())})
    return {
        "foldmesh_version": __version__,
        "model": _model_dict(model),
        "counts": {"points": int(len(points)), "tets": int(len(tets)), "faces": int(len(faces)),
                   "plc_vertices": int(len(complex_.vertices)), "plc_triangles": int(len(complex_.triangles)),
                   "intersection_lines": len(lines), "triple_points": int(len(triple)),
                   "compartments": int(len(np.unique(compartments)))},
        "surfaces": surfaces,
        "materials": mats,
        "total_volume": float(vols.sum()),
        "quality": quality,
        "checks": checks,
        "warnings": warnings,
        "timings_s": {k: round(v, 4) for k, v in timings.items()},
        "tolerance": {"scale": tol.scale, "merge": tol.merge_distance, "snap": tol.snap_distance},
    }


def _fit_report(fit: dict, points, faces) -> dict:
    sheet = fit["sheet"]
    tri = points[faces]
    centroid_uv = sheet.to_uv(tri.mean(axis=1))
    area = plc.triangle_areas(points, faces)
    outside = ~boundary.points_in_loop(centroid_uv, fit["data_loop"])
    vertex_uv = sheet.to_uv(points[np.unique(faces)]) if len(faces) else np.zeros((0, 2))
    reach = float(sheet.distance_to_data(vertex_uv).max()) if len(vertex_uv) else 0.0
    total = float(area.sum()) or 1.0
    extension_area = float(area[outside].sum())
    return {
        "points": fit["points"], "duplicates_merged": fit["duplicates"]["merged"],
        "planarity_ratio": fit["planarity"], "point_spacing": fit["spacing"],
        "boundary": fit["boundary"], "unfold": sheet.unfold, "interpolation": sheet.height.method,
        "extension": {"extended": bool(extension_area > 1e-3 * total), "area": extension_area,
                      "fraction": extension_area / total, "max_distance_to_data": reach},
    }


def _model_dict(model: Model) -> dict:
    box = model.domain
    return {
        "name": model.name,
        "path": str(model.path) if model.path else None,
        "domain": {"box": list(box.lower) + list(box.upper)} if box else None,
        "mesh": {k: getattr(model.mesh, k) for k in model.mesh.__dataclass_fields__},
        "surfaces": [{"name": s.name, "role": s.role, "source": str(s.source) if s.source else None,
                      "refine_length": model.refine_length(s), "interpolation": s.interpolation,
                      "boundary": s.boundary, "unfold": s.unfold} for s in model.surfaces],
        "units": [{"name": u.name, "material_id": u.material_id, "seeds": [list(p) for p in u.seeds]}
                  for u in model.units],
    }
