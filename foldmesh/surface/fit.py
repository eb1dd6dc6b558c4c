"""Stage 4 for one model surface: route it, bound it, unfold it and fit its lift.

:func:`fit_surface` is the surface stage's one entry point: a triangulated
source is meshed by its own triangles (:class:`MeshSheet`); a cloud is routed
(:func:`foldmesh.surface.routing.choose`) to a PCA height field with a planar
boundary (:class:`Sheet`) or to an Isomap unfolding (:class:`MappedSheet`).
:func:`fault_blocks` then finds which faults bound each horizon patch.
"""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np
from scipy.spatial import cKDTree

from foldmesh import boundary, unfold
from foldmesh.datatypes import PointCloud, TriSurface
from foldmesh.errors import SurfaceError
from foldmesh.io.load import data_points
from foldmesh.model import Box, Model, SurfaceSpec
from foldmesh.surface import routing
from foldmesh.surface.fitted import FittedSurface
from foldmesh.surface.interpolate import fit_height, merge_duplicates
from foldmesh.surface.triangulated import sheet_from_mesh
from foldmesh.surface.sheet import Sheet
from foldmesh.tol import FACE_CONTACT, FACE_CONTACT_AREA, Tolerance

__all__ = ["fit_surface", "check_face_contact", "fault_blocks", "bound_folds", "kept_side", "FAULT_BLOCK_SHARE"]

log = logging.getLogger(__name__)

#: A horizon whose data lie this much on one side of a wall-to-wall fault is a patch of one fault block.
FAULT_BLOCK_SHARE = 0.98
#: Nearest data points that must lie on a domain face with a point for it to be inside a contact area.
FACE_NEIGHBOURS = 8
#: Points of a surface's data that decide which side of a fault it lies on (a sample is enough).
SIDE_SAMPLE = 2000
#: Data points on which an interpolating spline's misfit (rounding: a check of its solves) is measured.
FIT_CHECK_SAMPLE = 2000


def fit_surface(spec: SurfaceSpec, data: PointCloud | TriSurface, *, model: Model, box: Box, origin,
                tol: Tolerance, marker: int | None = None) -> FittedSurface:
    """Fit one surface of the model to its data (local coordinates).

    Parameters
    ----------
    spec : SurfaceSpec
    data : PointCloud or TriSurface
        From :func:`foldmesh.io.load.load_surface`.
    model : Model
        For the surface's refine length, and its marker (its position in the model) unless ``marker`` is given.
    box : Box
        The domain in local coordinates.
    origin : (3,) float
        The local origin, for messages in model coordinates.
    tol : Tolerance
    marker : int, optional
        Its facet marker (:attr:`foldmesh.io.load.Sources.markers`: pieces of a merged source share one).

    Raises
    ------
    SurfaceError
        The data lie entirely outside the domain, or cannot be bounded or fitted.
    UnfoldError
        No one-to-one parameterization was found.
    """
    pts = data_points(data)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    if np.any(lo > np.asarray(box.upper)) or np.any(hi < np.asarray(box.lower)):
        domain = model.domain
        raise SurfaceError(f"surface {spec.name!r} lies entirely outside the domain box "
                           f"{list(domain.lower) + list(domain.upper)} (its points span "
                           f"{(lo + origin).round(3).tolist()} to {(hi + origin).round(3).tolist()}); check its "
                           "coordinates (units, UTM zone, z up vs depth) or the domain")
    if marker is None:
        marker = 1 + [s.name for s in model.surfaces].index(spec.name)
    length = model.refine_length(spec)
    check_face_contact(spec.name, pts, box, length=length, origin=origin, tol=tol)
    if isinstance(data, TriSurface):
        return _fit_mesh(spec, data, marker, length, origin, may_be_bounded=bool(_bounding_candidates(spec, model)))
    route = routing.choose(pts, unfold_method=spec.unfold, boundary_method=spec.boundary, name=spec.name, tol=tol)
    if route["unfold"] == "isomap":
        return routing.fit_folded(spec, pts, marker=marker, length=length, box=box, origin=origin, tol=tol,
                                  decision=route, may_be_bounded=bool(_bounding_candidates(spec, model)))
    return _fit_height_field(spec, pts, marker, length, route, tol)


def check_face_contact(name: str, points: np.ndarray, box: Box, *, length: float, origin, tol: Tolerance) -> None:
    """Refuse a surface whose data lie on a face of the domain box over an area.

    A surface that coincides with a domain face over an area *is* that face:
    foldmesh meshes the face anyway (``domain_xmin`` ... ``domain_zmax``), and
    two coincident sheets cannot be meshed (their intersection lines coincide
    with the face's).  Touching a face along a line or at a point (a crest on
    the top face) is allowed.  Points within :data:`~foldmesh.tol.FACE_CONTACT`
    of the domain's diagonal of a face count as on it; those whose
    :data:`FACE_NEIGHBOURS` nearest data points all lie on it too are inside
    the contact (a curve of data on the face has none), and their extent on
    the face above :data:`~foldmesh.tol.FACE_CONTACT_AREA` squared refine
    lengths makes an area.

    Raises
    ------
    SurfaceError
        Naming the surface, the face, how many points lie on it, and the fix.
    """
    from foldmesh.surface.sheet import BOX_FACE_NAMES

    lower, upper = np.asarray(box.lower), np.asarray(box.upper)
    reach = FACE_CONTACT * tol.scale
    for k, face in enumerate(BOX_FACE_NAMES):
        axis, level = k // 2, (lower if k % 2 == 0 else upper)[k // 2]
        on = np.abs(points[:, axis] - level) <= reach
        if on.sum() < 3:
            continue
        # On the face over an area, a point's neighbours on the surface are on the face too; a surface that
        # crosses the face with data sampled on it (a curve there) or touches it at a crest has neighbours off it.
        _, near = cKDTree(points).query(points[on], k=min(FACE_NEIGHBOURS + 1, len(points)))
        inner = np.flatnonzero(on)[on[near].all(axis=1)]
        if len(inner) < 3:
            continue
        across = np.delete(points[inner], axis, axis=1)
        try:
            area = abs(boundary.loop_area(across[boundary.convex_loop(across)]))
        except SurfaceError:  # the points on the face are collinear or coincide: a line or a point, no area
            area = 0.0
        if area > FACE_CONTACT_AREA * length**2:
            coordinate = "xyz"[axis]
            raise SurfaceError(
                f"surface {name!r} lies on the domain face {face} ({coordinate} = {level + origin[axis]:.10g}) over "
                f"an area of {area:.4g} (model units squared; {int(on.sum())} of its {len(points)} points are within "
                f"{reach:.3g} of the face): a surface on a domain face is that face, which foldmesh meshes anyway — "
                f"remove the surface, or move the box face away from it (e.g. {coordinate}"
                f"{'min' if k % 2 == 0 else 'max'} by a few refine lengths)")


def _fit_mesh(spec: SurfaceSpec, data: TriSurface, marker: int, length: float, origin, *,
              may_be_bounded: bool = False) -> FittedSurface:
    """A triangulated surface meshed by its own triangles inside its exact boundary loops.

    A folded one (meshed in an unfolded map of its triangles) that faults may
    bound is kept with its map (``unfolding``) and its reach pending: if a
    fault bounds it, :func:`bound_folds` continues it across the fault as a
    :class:`~foldmesh.surface.MappedSheet` whose lift inside its boundary
    is the input triangulation itself.
    """
    pts = data.vertices
    frame, _ = unfold.parameterize(pts, method="pca")
    loops = boundary.mesh_loops(pts, data.faces, name=spec.name, origin=origin)
    sheet = sheet_from_mesh(spec.name, marker, spec.role, pts, data.faces, loops, frame, length, unfold=spec.unfold,
                            origin=origin)
    edges = pts[data.faces] - pts[np.roll(data.faces, -1, axis=1)]
    spacing = float(np.median(np.linalg.norm(edges, axis=2)))
    unfolding = None
    if may_be_bounded and spec.extend and sheet.unfold == "isomap" and len(loops) == 1:
        region = sheet.to_uv(sheet.loops[0])
        region = region if boundary.loop_area(region) > 0 else region[::-1]
        unfolding = routing.CloudUnfolding(pts, sheet.height.uv, region, sheet.height, "mesh", 0, 0.0, spacing, {})
    return FittedSurface(sheet, sheet.to_uv(sheet.loops[0]), unfold.planarity(pts), len(pts), spacing, "mesh",
                         loops=tuple(len(loop) for loop in loops), pending=unfolding is not None,
                         unfolding=unfolding)


def _fit_height_field(spec: SurfaceSpec, pts: np.ndarray, marker: int, length: float, route: dict,
                      tol: Tolerance) -> FittedSurface:
    """A height field over the PCA plane, bounded by a planar loop of its data."""
    frame, uv = unfold.parameterize(pts, method="pca")
    w = frame.to_local(pts)[:, 2]
    # Duplicates distort every spacing estimate, so the merge radius comes from
    # the mean density over the convex hull instead.
    hull = uv[boundary.convex_loop(uv)] if len(uv) >= 3 else uv
    density_spacing = np.sqrt(abs(boundary.loop_area(hull)) / len(uv)) if len(hull) >= 3 else 0.0
    uv_m, w_m, dup = merge_duplicates(uv, w, radius=max(tol.duplicate_radius * density_spacing, tol.merge_distance))
    if dup["merged"]:
        log.info("surface %r: merged %d duplicate or near-duplicate point(s) (largest height spread %.3g)",
                 spec.name, dup["merged"], dup["max_spread"])
    height = fit_height(uv_m, w_m, method=spec.interpolation, smoothing=spec.smoothing, name=spec.name)
    method = route["boundary"]
    loop = routing.planar_loop(method, uv_m, frame.to_model(np.column_stack([uv_m, w_m])), spec.name)
    loops = () if spec.extend else (frame.to_model(np.column_stack([uv_m[loop], height(uv_m[loop])])),)
    sheet = Sheet(spec.name, marker, spec.role, frame, height, length, loops)
    # An interpolating spline meets its data to rounding: its misfit is a check of the solves, made on an evenly
    # strided sample of the data; with smoothing, the misfit is the fit's and is measured on every point.
    checked = np.arange(len(uv_m))
    if height.smoothing == 0 and len(checked) > FIT_CHECK_SAMPLE:
        checked = checked[:: -(-len(checked) // FIT_CHECK_SAMPLE)]
    residual = np.abs(height(uv_m[checked]) - w_m[checked])
    worst = checked[int(np.argmax(residual))]
    misfit = {"rms": float(np.sqrt(np.mean(residual**2))), "max": float(residual.max()), "points": len(checked),
              "where": frame.to_model(np.array([[*uv_m[worst], w_m[worst]]]))[0]}
    if spec.smoothing == "auto":
        log.info("surface %r: smoothing %.3g chosen by generalized cross-validation (data misfit rms %.3g, max %.3g)",
                 spec.name, height.smoothing, misfit["rms"], misfit["max"])
    return FittedSurface(sheet, uv_m[loop], unfold.planarity(pts), len(pts), boundary.spacing(uv_m), method,
                         dup["merged"], dup["max_spread"], route, smoothing=height.smoothing, fit_misfit=misfit)


def _bounding_candidates(spec: SurfaceSpec, model: Model) -> list[str]:
    """Names of the faults that may bound a surface: its ``bounded_by``, else (horizons) every wall-to-wall fault."""
    if spec.bounded_by is not None:
        return list(spec.bounded_by)
    if spec.role != "horizon":
        return []
    return [s.name for s in model.surfaces if s.role == "fault" and s.extend and s.name != spec.name]


def bound_folds(fitted: list[FittedSurface], sides: dict, *, box: Box, origin, tol: Tolerance) -> list[FittedSurface]:
    """Folded surfaces fitted with their reach pending, extended just far enough: to the walls or across their faults.

    A fold patch of a fault block (its ``sides`` from :func:`fault_blocks`)
    need only cross its bounding faults where it does not reach a wall; a
    folded surface that no fault bounds must reach the walls
    (:func:`foldmesh.surface.routing.reach_faults`).

    Returns
    -------
    list of FittedSurface
        ``fitted`` with the pending ones replaced.
    """
    sheets = [f.sheet for f in fitted]
    out = []
    for k, fit in enumerate(fitted):
        if fit.pending:
            faults = sides.get(k, [])
            cut = (lambda points, faults=faults: ~kept_side(points, faults, sheets)) if faults else None
            if cut is None and fit.sheet.finite:  # a triangulated fold no fault bounds: its own boundary
                fit = replace(fit, pending=False)
            else:
                fit = routing.reach_faults(fit, cut, box=box, origin=origin, tol=tol)
        out.append(fit)
    return out


def fault_blocks(model: Model, sheets, data) -> dict[int, list[tuple[int, float]]]:
    """Which faults bound each surface, and on which side of each its data lie.

    A surface bounded by a fault (a horizon patch of one fault block) is
    extended across the fault and then clipped to its own side.  Given by
    ``bounded_by`` in the model, else found: a horizon whose data lie
    (:data:`FAULT_BLOCK_SHARE`) on one side of a fault that reaches the walls.

    Parameters
    ----------
    model : Model
    sheets : list
        The fitted sheets, in model order.
    data : list of PointCloud or TriSurface
        Each surface's data, in model order.

    Returns
    -------
    dict
        Surface index -> ``[(fault index, side sign), ...]``.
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
        points = data_points(data[k])
        sample = points[:: max(len(points) // SIDE_SAMPLE, 1)]
        for j in candidates:
            side = np.sign(sheets[j].offset(sample))
            share = max(np.mean(side > 0), np.mean(side < 0))
            if spec.bounded_by is not None or share >= FAULT_BLOCK_SHARE:
                out.setdefault(k, []).append((j, 1.0 if np.mean(side > 0) >= 0.5 else -1.0))
                log.info("surface %r is bounded by %r (%.1f %% of its data on one side)",
                         spec.name, sheets[j].name, 100 * share)
    return out


def kept_side(points: np.ndarray, faults: list[tuple[int, float]], sheets) -> np.ndarray:
    """Which of the (n, 3) points lie on the kept side of every bounding fault; shape (n,) bool."""
    keep = np.ones(len(points), dtype=bool)
    for j, sign in faults:
        keep &= sheets[j].offset(points) * sign > 0
    return keep
