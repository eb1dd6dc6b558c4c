"""Per-surface routing: PCA plane + alpha shape, or angular-gap boundary + Isomap unfolding.

Part of fitting a surface (it chains the boundary and unfold stages for one
surface): :func:`foldmesh.surface.fit.fit_surface` calls :func:`choose` and,
for folded surfaces, :func:`fit_folded`.

The rule (``unfold = "auto"``, ``boundary = "auto"``): PCA + alpha shape
when the planarity ratio s3/s2 is below 0.5 *and* the projection onto the
best-fit plane is one-to-one (:func:`foldmesh.unfold.map_measures` on the
data triangulated in the plane); otherwise angular gap + Isomap.  A
projection that folds over is re-routed even when the ratio says planar.
The decision and the numbers behind it are logged and reported per surface
in ``summary.json`` under ``routing``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from foldmesh import boundary, unfold
from foldmesh.errors import SurfaceError, UnfoldError
from foldmesh.geometry.neighbors import neighbourhood, orient_normals, surface_graph
from foldmesh.geometry.intersect import self_intersections
from foldmesh.geometry.segments import segment_crossings
from foldmesh.geometry.resample import subdivide_loop
from foldmesh.surface.continuation import continue_map
from foldmesh.surface.fitted import FittedSurface
from foldmesh.surface.mapped import MappedSheet, fit_map
from foldmesh.surface.sheet import BOX_FACE_NAMES
from foldmesh.surface.triangulate import grid_mesh
from foldmesh.tol import Tolerance

__all__ = ["choose", "fit_folded", "unfold_cloud", "CloudUnfolding", "folded_sheet", "finite_folded_sheet", "reach_faults", "planar_loop", "PLANARITY_LIMIT", "EXTENSIONS"]

log = logging.getLogger(__name__)

#: s3/s2 below this is "projection-compatible" (the paper's rule).
PLANARITY_LIMIT = 0.5
#: How far (in refine lengths) a folded surface may be extended past its data to reach the walls: tried in
#: turn, the first that takes the sheet past every wall it heads for is kept.  Beyond the data the lift is
#: continued in the map (:mod:`foldmesh.surface.continuation`), so a long extension keeps the fold's shape.
EXTENSIONS = (1.0, 2.0, 3.0, 5.0, 7.0, 10.0)
#: Clouds smaller than this are planar by fiat (too few points to measure a fold).
MIN_MEASURED = 10
#: The outline lies this many refine lengths beyond the working mesh.
OUTLINE_MARGIN = 1.5


def _rounded(measures: dict) -> dict:
    return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in measures.items()}


def choose(points: np.ndarray, *, unfold_method: str = "auto", boundary_method: str = "auto",
           name: str = "surface", tol: Tolerance) -> dict:
    """Decide how one surface cloud is parameterized and bounded.

    Parameters
    ----------
    points : (n, 3) float
    unfold_method : {"auto", "pca", "isomap"}
    boundary_method : {"auto", "convex", "alpha", "angular_gap"}
    name : str
    tol : Tolerance

    Returns
    -------
    dict
        ``unfold`` ("pca" or "isomap"), ``boundary``, ``planarity_ratio``,
        ``projection`` (fold-over measures of the PCA projection, when it was
        tested) and ``reason``.

    Raises
    ------
    UnfoldError
        ``unfold = "pca"`` was asked for but the projection folds over.
    """
    _check_choice("unfold", unfold_method, ("auto", "pca", "isomap"), name)
    _check_choice("boundary", boundary_method, ("auto", "convex", "alpha", "angular_gap"), name)
    ratio = unfold.planarity(points)
    decision = {"unfold": None, "boundary": None, "planarity_ratio": float(ratio), "projection": None,
                "requested": {"unfold": unfold_method, "boundary": boundary_method}}
    if unfold_method == "isomap":
        decision.update(unfold="isomap", reason="unfold = \"isomap\" in the model")
    elif unfold_method == "auto" and ratio >= PLANARITY_LIMIT:
        decision.update(unfold="isomap", reason=f"planarity ratio s3/s2 = {ratio:.3f} >= {PLANARITY_LIMIT}")
    elif len(points) < MIN_MEASURED:
        decision.update(unfold="pca", reason=f"{len(points)} points: too few to unfold or to test the projection")
    else:
        measures = _projection_measures(points, tol)
        decision["projection"] = _rounded(measures)
        if measures["injective"]:
            decision.update(unfold="pca", reason=f"planarity ratio s3/s2 = {ratio:.3f} < {PLANARITY_LIMIT} and the "
                                                 "projection is one-to-one")
        elif unfold_method == "pca":
            raise UnfoldError(f"surface {name!r}: unfold = \"pca\", but its projection onto the best-fit plane folds "
                              f"over ({_describe(measures)}); a PCA plane would mesh it wrongly: use unfold = "
                              '"auto" or "isomap"')
        else:
            decision.update(unfold="isomap", reason=f"the projection folds over ({_describe(measures)}) although "
                                                    f"s3/s2 = {ratio:.3f} < {PLANARITY_LIMIT}")
    if boundary_method == "auto":
        decision["boundary"] = "alpha" if decision["unfold"] == "pca" else "angular_gap"
    else:
        decision["boundary"] = boundary_method
    log.info("surface %r: %s + %s boundary (%s)", name, "PCA plane" if decision["unfold"] == "pca" else "Isomap",
             decision["boundary"], decision["reason"])
    return decision


def _check_choice(key: str, value: str, choices: tuple[str, ...], name: str) -> None:
    if value not in choices:
        raise SurfaceError(f"surface {name!r}: {key} = {value!r} is not one of {list(choices)}")


def _describe(measures: dict) -> str:
    return (f"{100 * measures['flipped_fraction']:.1f} % of the data triangles flipped, "
            f"{100 * measures['long_edge_fraction']:.1f} % joining distant points, "
            f"{measures['self_intersections']} self-intersections")


def _projection_measures(points: np.ndarray, tol: Tolerance) -> dict:
    hood = neighbourhood(points)
    graph = surface_graph(points, hood)
    normals = orient_normals(hood.normals, graph)
    frame, uv = unfold.parameterize(points, method="pca")
    return unfold.map_measures(points, uv, normals, tol=tol.intersect_distance, aligned_fraction=graph.aligned_fraction)


def planar_loop(method: str, uv: np.ndarray, xyz: np.ndarray, name: str) -> np.ndarray:
    """Boundary loop of a PCA-routed surface, as indices into its (merged) points.

    ``uv`` (n, 2) are the points in the plane, ``xyz`` (n, 3) the same points in
    3D (for the angular gap, which needs no plane).
    """
    if method == "convex":
        return boundary.convex_loop(uv)
    if method == "angular_gap":
        loop = boundary.angular_gap_loop(xyz, name=name)
        return loop if boundary.loop_area(uv[loop]) > 0 else loop[::-1]
    return boundary.alpha_loop(uv)


# --- folded surfaces -------------------------------------------------------------------------


def _merge_3d(points: np.ndarray, radius: float) -> tuple[np.ndarray, dict]:
    pairs = cKDTree(points).query_pairs(radius, output_type="ndarray") if radius > 0 else np.zeros((0, 2), int)
    if len(pairs) == 0:
        return points, {"merged": 0, "max_spread": 0.0}
    n = len(points)
    _, labels = connected_components(coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)),
                                     directed=False)
    counts = np.bincount(labels)
    merged = np.column_stack([np.bincount(labels, points[:, k]) for k in range(3)]) / counts[:, None]
    spread = float(np.max(np.linalg.norm(points - merged[labels], axis=1)))
    return merged, {"merged": int(n - len(counts)), "max_spread": spread}


def _simple(loop: np.ndarray, eps: float) -> bool:
    segs = np.stack([loop, np.roll(loop, -1, axis=0)], axis=1)
    hits = segment_crossings(segs, segs, eps=eps)
    if len(hits) == 0:
        return True
    i, j = hits[:, 0].astype(int), hits[:, 1].astype(int)
    gap = np.abs(i - j)
    return not np.any((gap > 1) & (gap < len(loop) - 1))


def _region(method: str, points: np.ndarray, uv: np.ndarray, hood, name: str, tol: Tolerance) -> tuple[np.ndarray, str]:
    """The data region's loop in the map (CCW) and how it was found."""
    if method == "angular_gap":
        loop = boundary.angular_gap_loop(points, hood=hood, name=name)
        loop_uv = uv[loop]
        simple = _simple(loop_uv, tol.snap_distance)
        # The loop runs through boundary points, so about half of those fall
        # outside it; a point outside and more than a sampling length away
        # means the loop cuts the map.
        outside = ~boundary.points_in_loop(uv, loop_uv)
        dense, _ = boundary.resample_loop(loop_uv, 0.25 * hood.spacing)
        far, _ = cKDTree(dense).query(uv[outside])
        stray = float(np.count_nonzero(far > hood.sampling)) / len(uv)
        if simple and stray <= 0.01:
            return (loop_uv if boundary.loop_area(loop_uv) > 0 else loop_uv[::-1]), "angular_gap"
        log.warning("surface %r: the angular-gap loop %s in the unfolded map; using the alpha shape of the unfolded "
                    "points instead", name, "crosses itself" if not simple else
                    f"leaves {100 * stray:.1f} % of the points outside")
        method = "alpha"
    loop = boundary.convex_loop(uv) if method == "convex" else boundary.alpha_loop(uv)
    return uv[loop], method


def _boundary_vertices(triangles: np.ndarray) -> np.ndarray:
    """Vertices on edges used by one triangle."""
    edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    n = int(triangles.max()) + 1
    keys, counts = np.unique(edges[:, 0] * n + edges[:, 1], return_counts=True)
    single = keys[counts == 1]
    return np.unique(np.concatenate([single // n, single % n]))


def _outline(region: np.ndarray, sheet_like, reach: float, length: float) -> np.ndarray:
    """A simple CCW loop around the region grown by ``reach``: alpha shape of a fine grid, resampled."""
    step = 0.5 * length
    lower, upper = region.min(axis=0) - reach - 2 * step, region.max(axis=0) + reach + 2 * step
    grid, _ = grid_mesh(lower, upper, step)
    inside = grid[sheet_like.region_mask(grid, reach)]
    loop = inside[boundary.alpha_loop(inside)]
    points, _ = boundary.resample_loop(loop, length)
    return points if boundary.loop_area(points) > 0 else points[::-1]


@dataclass(frozen=True, eq=False)
class CloudUnfolding:
    """A surface cloud unfolded to a one-to-one map, bounded and lifted (:func:`unfold_cloud`).

    Attributes
    ----------
    points : (m, 3) float
        The mapped, merged data.
    uv : (m, 2) float
        Their map coordinates.
    region : (k, 2) float
        The data region in the map, a CCW loop.
    lift : SurfaceMap
        x, y, z as functions of the map.
    boundary : str
        The boundary method used.
    duplicates_merged : int
    duplicate_spread : float
    spacing : float
        Point spacing.
    numbers : dict
        Measures and timings of the unfolding, as reported in summary.json.
    """

    points: np.ndarray
    uv: np.ndarray
    region: np.ndarray
    lift: object
    boundary: str
    duplicates_merged: int
    duplicate_spread: float
    spacing: float
    numbers: dict


def unfold_cloud(points: np.ndarray, *, name: str = "surface", boundary_method: str = "angular_gap",
                 interpolation: str = "tps", smoothing: float = 0.0, tol: Tolerance | None = None) -> CloudUnfolding:
    """Unfold one surface cloud: merge duplicates, Isomap, check it is one-to-one, bound it, fit the lift.

    Parameters
    ----------
    points : (n, 3) float
    name : str
    boundary_method : {"angular_gap", "alpha", "convex"}
        How the data region is found; an angular-gap loop that is not a
        simple loop around the unfolded points falls back to the alpha shape.
    interpolation : {"tps", "idw"}
        How the lift from the map to 3D is fitted.
    smoothing : float
        Thin-plate spline smoothing of the lift.
    tol : Tolerance, optional
        By default from the points' bounding box.

    Returns
    -------
    CloudUnfolding

    Raises
    ------
    UnfoldError
        The graph falls apart or the unfolding is not one-to-one; the message
        names the surface and the measure.
    """
    points = np.asarray(points, dtype=float)
    tol = tol or Tolerance.from_points(points)
    first = neighbourhood(points)
    merged, dup = _merge_3d(points, max(tol.duplicate_radius * first.sampling, tol.merge_distance))
    if dup["merged"]:
        log.info("surface %r: merged %d duplicate or near-duplicate point(s)", name, dup["merged"])
    hood = neighbourhood(merged, k=boundary.GAP_NEIGHBOURS)
    result = unfold.isomap(merged, hood=hood, name=name)
    keep = result.mapped
    pts, uv, normals = merged[keep], result.uv[keep], result.normals[keep]
    measures = unfold.map_measures(pts, uv, normals, tol=tol.intersect_distance,
                                   aligned_fraction=result.graph.aligned_fraction)
    numbers = {**_rounded(measures), **{k: v for k, v in result.stats.items() if k != "pruned"},
               "pruned_edges": result.graph.pruned}
    if not measures["injective"]:
        raise UnfoldError(
            f"surface {name!r}: its Isomap unfolding is not one-to-one ({_describe(measures)}; "
            f"{100 * result.graph.aligned_fraction:.1f} % of neighbour edges run along the normal): the limbs are "
            "too close for the point spacing, or the surface is not a single sheet: sample it more densely than "
            "its limb separation, or split it at the hinge into separate surfaces"
        )
    sub_hood = hood if keep.all() else neighbourhood(pts, k=boundary.GAP_NEIGHBOURS)
    region, method = _region(boundary_method, pts, uv, sub_hood, name, tol)
    lift = fit_map(uv, pts, method=interpolation, smoothing=smoothing, name=name)
    return CloudUnfolding(pts, uv, region, lift, method, dup["merged"], dup["max_spread"], float(result.spacing),
                          numbers)


def folded_sheet(points: np.ndarray, *, name: str = "surface", length: float, boundary_method: str = "angular_gap",
                 marker: int = 1, role: str = "horizon", smoothing: float = 0.0,
                 tol: Tolerance | None = None) -> MappedSheet:
    """A :class:`~foldmesh.MappedSheet` of a folded cloud on its own, not fitted to a domain.

    Its working mesh covers the data region (no extension) and its outline
    lies :data:`OUTLINE_MARGIN` lengths beyond it.  See :func:`unfold_cloud`.
    """
    fit = unfold_cloud(points, name=name, boundary_method=boundary_method, smoothing=smoothing, tol=tol)
    probe = MappedSheet(name, marker, role, length, fit.points, fit.uv, fit.region, fit.lift,
                                0.0, fit.region)
    outline = _outline(fit.region, probe, OUTLINE_MARGIN * length, length)
    return MappedSheet(name, marker, role, length, fit.points, fit.uv, fit.region, fit.lift,
                               0.0, outline)


def finite_folded_sheet(name: str, marker: int, role: str, length: float, fit: CloudUnfolding) -> MappedSheet:
    """A folded sheet that ends at its own boundary: the data region's loop, lifted, is its free edge.

    Its working mesh is the region triangulated up to that loop
    (:meth:`MappedSheet.working_mesh`), so intersection lines that leave the
    sheet end on the loop, which becomes a line of the network with their
    ends as shared nodes -- as for a finite planar fault.
    """
    probe = MappedSheet(name, marker, role, length, fit.points, fit.uv, fit.region, fit.lift, 0.0, fit.region)
    return MappedSheet(name, marker, role, length, fit.points, fit.uv, fit.region, fit.lift, 0.0, fit.region,
                       loops=(probe.lift(fit.region),))


def fit_folded(spec, points: np.ndarray, *, marker: int, length: float, box, origin, tol: Tolerance,
               decision: dict, may_be_bounded: bool = False) -> FittedSurface:
    """Fit a folded surface for the pipeline: :func:`unfold_cloud`, then extend it to reach the walls.

    Parameters
    ----------
    spec : SurfaceSpec
    points : (n, 3) float
        The cloud in the pipeline's local coordinates.
    marker : int
    length : float
        Target edge length.
    box : Box
        The domain in local coordinates.
    origin : (3,) float
        Local origin (for messages in model coordinates).
    tol : Tolerance
    decision : dict
        From :func:`choose`; completed with the unfolding's numbers.
    may_be_bounded : bool
        Faults may bound the surface (``bounded_by``, or wall-to-wall faults
        in the model): the sheet is kept at the longest extension, its reach
        decided by :func:`reach_faults` once the faults are known
        (``FittedSurface.pending``).

    Returns
    -------
    FittedSurface
        With ``routing`` holding ``decision``.

    Raises
    ------
    UnfoldError
        The unfolding is not one-to-one, or the lifted surface intersects
        itself (the message says which).
    SurfaceError
        The surface's data end inside the domain, too far from a wall to
        extend it.

    With ``extend = false`` the sheet is finite (:func:`finite_folded_sheet`):
    it ends at its data region's loop inside the volume.
    """
    name = spec.name
    fit = unfold_cloud(points, name=name, boundary_method=decision["boundary"], interpolation=spec.interpolation,
                       smoothing=spec.smoothing, tol=tol)
    decision["isomap"] = fit.numbers
    decision["boundary"] = fit.boundary
    pending = spec.extend and may_be_bounded
    if not spec.extend:
        sheet, reach = finite_folded_sheet(name, marker, spec.role, length, fit), 0.0
    elif pending:  # its reach is decided once the faults that may bound it are known (reach_faults)
        sheet, reach = _longest_sheet(name, marker, spec.role, length, fit), EXTENSIONS[-1] * length
    else:
        sheet, reach = _reaching_sheet(name, marker, spec.role, length, fit.points, fit.uv, fit.region,
                                       fit.lift, box, origin, tol)
    decision["extension"] = reach
    if not pending:
        _check_lifted(sheet, reach, box, origin, tol)
    decision["isomap"]["working_mesh_self_intersections"] = 0
    return FittedSurface(sheet, fit.region, decision["planarity_ratio"], len(points), fit.spacing,
                         fit.boundary, fit.duplicates_merged, fit.duplicate_spread, decision,
                         pending=pending, unfolding=fit)


def _check_lifted(sheet: MappedSheet, reach: float, box, origin, tol: Tolerance) -> None:
    """Refuse a working mesh that intersects itself: in its extension (:func:`_refuse_folded_back_extension`) or not."""
    vertices, triangles = sheet.working_mesh(None, 0.5 * sheet.length)
    crossing = self_intersections(vertices, triangles, tol=tol.intersect_distance)
    if len(crossing):
        _refuse_folded_back_extension(sheet, crossing, reach, box, origin)
        where = vertices[triangles[crossing[0, 0]]].mean(axis=0) + origin
        raise UnfoldError(f"surface {sheet.name!r}: the surface lifted from its unfolding intersects itself near "
                          f"{where.round(2).tolist()} ({len(crossing)} triangle pairs); the limbs are too close for "
                          "the point spacing or the data are too noisy there: sample it more densely, smooth it "
                          "(smoothing = ...), or split it at the hinge")


def _longest_sheet(name, marker, role, length, fit: CloudUnfolding) -> MappedSheet:
    """The sheet at the longest extension in :data:`EXTENSIONS`, continued in the map."""
    lift = continue_map(fit.lift, fit.region, length)
    reach = EXTENSIONS[-1] * length
    probe = MappedSheet(name, marker, role, length, fit.points, fit.uv, fit.region, lift, reach, fit.region)
    outline = _outline(fit.region, probe, reach + OUTLINE_MARGIN * length, length)
    return MappedSheet(name, marker, role, length, fit.points, fit.uv, fit.region, lift, reach, outline)


def reach_faults(fitted: FittedSurface, cut, *, box, origin, tol: Tolerance) -> FittedSurface:
    """A folded surface whose data end at faults, extended just far enough to reach the walls or cross the faults.

    Parameters
    ----------
    fitted : FittedSurface
        From :func:`fit_folded` with ``pending`` set.
    cut : callable or None
        ``cut(points (n, 3)) -> (n,) bool``: which points lie beyond the
        surface's bounding faults (on their far side), where the sheet is
        clipped away; ``None``: no fault bounds it, it must reach the walls.
    box : Box
    origin : (3,) float
    tol : Tolerance

    Raises
    ------
    SurfaceError
        Even crossing its faults, the sheet cannot reach a wall (as in
        :func:`fit_folded`).
    UnfoldError
        The extended sheet intersects itself.
    """
    sheet, fit = fitted.sheet, fitted.unfolding
    length = sheet.length
    new, reach = _reaching_sheet(sheet.name, sheet.marker, sheet.role, sheet.length, fit.points, fit.uv,
                                 fit.region, fit.lift, box, origin, tol, cut=cut)
    _check_lifted(new, reach, box, origin, tol)
    routing = dict(fitted.routing or {})
    routing["extension"] = reach
    if "isomap" in routing:
        routing["isomap"] = {**routing["isomap"], "working_mesh_self_intersections": 0}
    return replace(fitted, sheet=new, routing=routing, pending=False)


def _refuse_folded_back_extension(sheet: MappedSheet, crossing: np.ndarray, reach: float, box, origin) -> None:
    """Raise if a self-intersection of the working mesh involves its extension beyond the data.

    ``crossing`` (p, 2) are pairs of working-mesh triangles that intersect;
    the place named is the crossing nearest the middle of the ``box``.
    """
    grid_uv, vertices, triangles = sheet.parameter_mesh()
    beyond = ~sheet.region_mask(grid_uv[triangles].mean(axis=1), 0.0)
    hit = beyond[crossing].any(axis=1)
    if not hit.any():
        return
    places = vertices[triangles[crossing[hit]]].mean(axis=(1, 2))
    middle = 0.5 * (np.asarray(box.lower) + np.asarray(box.upper))
    where = places[np.argmin(np.linalg.norm(places - middle, axis=1))] + origin
    raise SurfaceError(
        f"surface {sheet.name!r}: extended {reach:.4g} past its data to reach the domain walls, its continuation "
        f"folds back onto the sheet itself near {where.round(2).tolist()} ({int(hit.sum())} triangle pairs of the "
        "extension cross the sheet): the limbs converge beyond the data — give data up to the walls there, or "
        "move the walls inside the data, or set extend = false to keep the fold finite")


def _reaching_sheet(name, marker, role, length, pts, uv, region, lift, box, origin, tol, cut=None):
    """The sheet with the smallest extension (in :data:`EXTENSIONS` lengths) whose working mesh leaves the box.

    Its lift is continued beyond the data in the map (:func:`continue_map`).
    ``cut`` (points -> bool) marks rim points beyond bounding faults, which
    need not leave the box.
    """
    lift = continue_map(lift, region, length)
    for factor in EXTENSIONS:
        reach = factor * length
        probe = MappedSheet(name, marker, role, length, pts, uv, region, lift, reach, region)
        vertices, triangles = probe.working_mesh(None, 0.5 * length)
        rim = _boundary_vertices(triangles)
        # The sheet must leave the box with room for the lines to reach a little past the walls.
        inside = box.contains(vertices[rim], tol=tol.wall_clearance * length)
        if cut is not None and inside.any():
            inside[inside] = ~cut(vertices[rim[inside]])
        if not inside.any():
            outline = _outline(region, probe, reach + OUTLINE_MARGIN * length, length)
            sheet = MappedSheet(name, marker, role, length, pts, uv, region, lift, reach, outline,
                                        _cache=probe._cache)
            if factor > EXTENSIONS[0]:
                log.info("surface %r: extended %.3g past its data to reach the domain walls", name, reach)
            return sheet, reach
    # Which wall the sheet was heading for: from the data's edge, continue it
    # towards each rim vertex left inside the box until it meets a wall.
    grid_uv = probe._cache["last"][0][rim[inside]]
    start = vertices[rim[inside]]
    dense = subdivide_loop(region, 0.1 * length)
    _, nearest = cKDTree(dense).query(grid_uv)
    base = lift(dense[nearest])
    heading = start - base
    heading /= np.maximum(np.linalg.norm(heading, axis=1), 1e-300)[:, None]
    lo, hi = np.asarray(box.lower), np.asarray(box.upper)
    with np.errstate(divide="ignore", invalid="ignore"):
        ahead = np.where(heading > 0, (hi - base) / heading, np.where(heading < 0, (lo - base) / heading, np.inf))
    axis = np.argmin(ahead, axis=1)
    distance = ahead[np.arange(len(start)), axis]
    deepest = int(np.argmax(distance))
    wall = 2 * int(axis[deepest]) + int(heading[deepest, axis[deepest]] > 0)  # the order of BOX_FACE_NAMES
    raise SurfaceError(
        f"surface {name!r}: its data end inside the domain near {(base[deepest] + origin).round(2).tolist()}, "
        f"about {distance[deepest]:.4g} short of the wall {BOX_FACE_NAMES[wall]}; a folded "
        f"surface is extended at most {EXTENSIONS[-1]:g} refine lengths ({EXTENSIONS[-1] * length:.4g}) past its "
        "data: extend the data past that wall, or move the wall inside the data"
    )
