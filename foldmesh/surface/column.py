"""Stage 4, last step: the stratigraphic column applied to the fitted horizons.

The column (``[stratigraphy]``, :class:`foldmesh.model.Stratigraphy`) orders
the horizons youngest first (given, or inferred from where the data of two
horizons overlap in plan) and says how each meets the older ones.  Every
outcome is the operation faults already use (``bounded_by``): a horizon *ends
against* another — it is extended until it meets it and its part on the wrong
side is cut away, the meeting line becoming an edge of the PLC.

* ``erode``: every older horizon ends against the erosional one (its part
  above it is removed); the units between them pinch out where they should.
* ``onlap``: the horizon ends against each older horizon it meets (its part
  below them is removed).
* ``conformable`` (default): where the fits of two horizons would cross inside
  the domain (a data gap, an extension), the one whose data do not constrain
  the crossing ends against the other, so the younger stays on or above the
  older and the unit between them has zero thickness there (no tetrahedra, no
  slivers); no surface moves where its data constrain it.  ``on_crossing =
  "error"`` leaves the crossing to be refused by
  :func:`foldmesh.plc.build.check_horizon_crossings`.

Only horizons that are height fields over a plane (a cloud's :class:`Sheet`,
extended to the walls) take part; folded (Isomap) or triangulated horizons
keep the crossing check.  "Up" on a sheet is the side its normal's z points to.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace

import numpy as np

from foldmesh.errors import ModelError
from foldmesh.io.load import data_points
from foldmesh.model import Box, Model
from foldmesh.surface.fit import kept_side
from foldmesh.surface.sheet import Sheet, working_corners
from foldmesh.tol import COLUMN_FOOTPRINT, COLUMN_NOISE, Tolerance

__all__ = ["Column", "resolve_column", "CONTRADICTION_SHARE", "CONSTRAINED_SHARE", "MIN_OVERLAP"]

log = logging.getLogger(__name__)

#: Share of the overlap where the column's "younger" horizon lies below its "older" one above which the column
#: contradicts the data (an error naming both); below it the disagreement is a local crossing the column resolves.
CONTRADICTION_SHARE = 0.5
#: Share of a horizon's data points (and at least :data:`MIN_CONSTRAINED` points) on the wrong side of the other
#: horizon's fit above which its data constrain a crossing: fewer are noise at the crossing's edge.
CONSTRAINED_SHARE = 0.005
MIN_CONSTRAINED = 3
#: Data points of two horizons that must overlap in plan for their order to be decided from the data.
MIN_OVERLAP = 10
#: Data points of each horizon (evenly strided) whose heights above the other infer the order: the sign of a median
#: over thousands of points does not change with more, and every point costs a spline evaluation (0.8 s per pair of
#: 12,000-point horizons, the demo at refine 35).  The check of a given order uses every point.
INFER_SAMPLE = 2000
#: Sheets steeper than this (|z of the unit normal|) have no up and down: they stay out of the column.
MIN_UPWARD = 0.2


@dataclass(frozen=True, eq=False)
class Column:
    """The column as applied.

    Attributes
    ----------
    order : tuple of str
        The horizons in the column, youngest first.
    inferred : bool
        Whether the order came from the data.
    sides : dict
        Surface index -> ``[(bounding surface index, kept side sign), ...]``:
        the faults' bounds of :func:`foldmesh.surface.fault_blocks` plus the
        horizons each horizon now ends against.
    changes : tuple of dict
        Every horizon that now ends against another or was moved off it:
        ``horizon``, ``against``, ``relation``, ``reason``, ``action`` (what
        was done), ``moved`` (largest move, m; ``min_thickness``), ``area``
        (m², inside the domain, of the part cut away or too close), ``percent``
        (of the horizon's area in the domain), ``where`` (the centre of that
        part, user coordinates) and ``extent`` (its x, y range).
    warnings : tuple of str
    left_out : tuple of str
        Horizons that are not height fields (folded, triangulated, finite):
        they keep the crossing check.
    fitted : tuple of FittedSurface
        The model's surfaces after the column: those moved apart by
        ``min_thickness`` carry their moved sheet.
    """

    order: tuple[str, ...]
    inferred: bool
    sides: dict
    changes: tuple[dict, ...] = ()
    warnings: tuple[str, ...] = ()
    left_out: tuple[str, ...] = field(default_factory=tuple)
    fitted: tuple = ()


@dataclass(eq=False)
class _Horizon:
    index: int
    sheet: Sheet
    up: float
    points: np.ndarray  # data inside the domain, on the kept side of its faults
    spacing: float
    noise: float


def resolve_column(model: Model, fitted, data, sides: dict, box: Box, *, origin, tol: Tolerance) -> Column:
    """Apply the model's stratigraphic column to its fitted horizons.

    Parameters
    ----------
    model : Model
    fitted : list of FittedSurface
        The model's surfaces, in model order.
    data : list of PointCloud or TriSurface
        Their data (local coordinates).
    sides : dict
        From :func:`foldmesh.surface.fault_blocks`; not modified.
    box : Box
        The domain in local coordinates.
    origin : (3,) float
        The local origin: places in messages and in :attr:`Column.changes` are in user coordinates.
    tol : Tolerance

    Raises
    ------
    ModelError
        The given order contradicts the data (the younger horizon lies below
        the older over most of where both have data), or the data of two
        horizons themselves cross (a crossing no order can resolve); both
        horizons and the place are named.
    """
    column = model.stratigraphy
    sheets = [f.sheet for f in fitted]
    sides = {k: list(v) for k, v in sides.items()}
    horizons, left_out = _horizons(model, fitted, data, sides, box)
    names = [sheets[h.index].name for h in horizons]
    given = column.order is not None
    order = [n for n in column.order if n in names] if given else _infer_order(horizons, sheets, tol)
    ranked = sorted(horizons, key=lambda h: order.index(sheets[h.index].name))
    reach = max([s.length for s in sheets] + [model.mesh.refine_length])  # the walls mesh at refine_length
    context = _Context(list(sheets), sides, box, np.asarray(origin, dtype=float), tol,
                       working_corners(box, reach, tol))
    if given:
        _check_order(ranked, context)
    changes, warnings = [], []
    # Erosion and onlap first: a conformable crossing is looked for only where both horizons are kept.
    for i, young in enumerate(ranked):
        relation = column.relation(sheets[young.index].name)
        for old in ranked[i + 1:]:
            if relation == "erode":
                changes += _end_against(old, young, -young.up, "erode", context)
            elif relation == "onlap":
                changes += _end_against(young, old, old.up, "onlap", context)
    if column.on_crossing == "resolve":
        for i, young in enumerate(ranked):
            for old in ranked[i + 1:]:
                if column.relation(sheets[young.index].name) == "conformable" and not context.bound(young, old):
                    change = _resolve_crossing(young, old, context, column.min_thickness)
                    if change:
                        changes.append(change)
                        warnings.append(_warning(change))
    for message in warnings:
        log.warning("%s", message)
    fitted = tuple(replace(f, sheet=context.sheets[k]) if context.sheets[k] is not f.sheet else f
                   for k, f in enumerate(fitted))
    return Column(tuple(order), not given, context.sides, tuple(changes), tuple(warnings), tuple(left_out), fitted)


def _horizons(model: Model, fitted, data, sides: dict, box: Box) -> tuple[list[_Horizon], list[str]]:
    """The horizons that are height fields with an up direction, with their data inside the domain."""
    sheets = [f.sheet for f in fitted]
    horizons, left_out = [], []
    for k, (spec, fit) in enumerate(zip(model.surfaces, fitted)):
        if spec.role != "horizon":
            continue
        sheet = fit.sheet
        normal_z = float(sheet.frame.axes[2, 2]) if isinstance(sheet, Sheet) else 0.0
        if type(sheet) is not Sheet or sheet.height is None or sheet.finite or abs(normal_z) < MIN_UPWARD:
            left_out.append(spec.name)
            continue
        points = data_points(data[k])
        points = points[box.contains(points) & kept_side(points, sides.get(k, []), sheets)]
        noise = fit.fit_misfit["rms"] if fit.fit_misfit else 0.0
        horizons.append(_Horizon(k, sheet, float(np.sign(normal_z)), points, fit.spacing, noise))
    return horizons, left_out


@dataclass(eq=False)
class _Context:
    sheets: list
    sides: dict
    box: Box
    origin: np.ndarray
    tol: Tolerance
    #: The region of the working meshes (the intersection stage's: the column's meshes are made once for both).
    corners: np.ndarray | None = None

    def bound(self, a: _Horizon, b: _Horizon) -> bool:
        """Whether one of the two already ends against the other."""
        return (any(j == b.index for j, _ in self.sides.get(a.index, []))
                or any(j == a.index for j, _ in self.sides.get(b.index, [])))

    def kept(self, points: np.ndarray, *horizons: _Horizon) -> np.ndarray:
        keep = np.ones(len(points), dtype=bool)
        for h in horizons:
            keep &= kept_side(points, self.sides.get(h.index, []), self.sheets)
        return keep

    def name(self, h: _Horizon) -> str:
        return self.sheets[h.index].name

    def user(self, point) -> list:
        return [round(float(v), 2) for v in np.asarray(point) + self.origin]


def _height_above(h: _Horizon, points: np.ndarray) -> np.ndarray:
    """Signed height of (n, 3) points above horizon ``h`` (along its normal, positive up)."""
    return h.sheet.offset(points) * h.up if len(points) else np.zeros(0)


def _overlap(a: _Horizon, b: _Horizon, context: _Context, *, sample: int | None = None) -> np.ndarray:
    """Heights of ``a`` above ``b`` where both have data: a's points over b's data, then b's points under a's.

    With ``sample``, at most that many of each horizon's points in the overlap (evenly strided).
    """
    def near(h: _Horizon, points: np.ndarray) -> np.ndarray:
        covered = h.sheet.distance_to_data(h.sheet.to_uv(points)) <= COLUMN_FOOTPRINT * h.spacing
        points = points[covered & context.kept(points, h)]
        return points[::-(-len(points) // sample)] if sample and len(points) > sample else points

    return np.concatenate([_height_above(b, near(b, a.points)), -_height_above(a, near(a, b.points))])


def _infer_order(horizons: list[_Horizon], sheets, tol: Tolerance) -> list[str]:
    """Youngest first: by how many horizons each lies above where their data overlap, then by median height."""
    context = _Context(sheets, {}, None, np.zeros(3), tol)
    wins = np.zeros(len(horizons))
    for i, a in enumerate(horizons):
        for j in range(i + 1, len(horizons)):
            heights = _overlap(a, horizons[j], context, sample=INFER_SAMPLE)
            if len(heights) >= MIN_OVERLAP:
                above = float(np.median(heights)) > 0
                wins[i if above else j] += 1
    median_z = [float(np.median(h.points[:, 2])) if len(h.points) else 0.0 for h in horizons]
    ranked = sorted(range(len(horizons)), key=lambda k: (-wins[k], -median_z[k]))
    return [sheets[horizons[k].index].name for k in ranked]


def _check_order(ranked: list[_Horizon], context: _Context) -> None:
    """Refuse a given order that the data contradict: a "younger" horizon below an "older" one over most of the overlap."""
    for i, young in enumerate(ranked):
        for old in ranked[i + 1:]:
            heights = _overlap(young, old, context)
            if len(heights) < MIN_OVERLAP:
                continue
            below = float(np.mean(heights < 0))
            if below > CONTRADICTION_SHARE:
                raise ModelError(
                    f"[stratigraphy] order puts {context.name(young)!r} above {context.name(old)!r}, but the data of "
                    f"{context.name(young)!r} lie below {context.name(old)!r} over {100 * below:.0f} % of where both "
                    "have data: swap them in the order (youngest first), or leave order out to infer it")


def _depth_tolerance(a: _Horizon, b: _Horizon, tol: Tolerance) -> float:
    return max(COLUMN_NOISE * (a.noise + b.noise), tol.snap_distance)


def _wrong_side(h: _Horizon, other: _Horizon, sign: float, context: _Context) -> np.ndarray:
    """``h``'s data points on the wrong side of ``other`` (above it for ``sign`` -1, below for +1), beyond noise."""
    points = h.points[context.kept(h.points, other)]
    depth = _depth_tolerance(h, other, context.tol)
    return points[_height_above(other, points) * sign < -depth]


def _constrained(h: _Horizon, wrong: np.ndarray) -> bool:
    return len(wrong) >= max(MIN_CONSTRAINED, CONSTRAINED_SHARE * len(h.points))


def _end_against(h: _Horizon, other: _Horizon, sign: float, relation: str, context: _Context) -> list[dict]:
    """``h`` ends against ``other``, keeping the side ``sign`` of it (up: +1); refused where h's data lie beyond."""
    up = sign * other.up
    wrong = _wrong_side(h, other, up, context)
    if _constrained(h, wrong):
        where = context.user(wrong.mean(axis=0))
        what = "above the erosional" if relation == "erode" else "below the older"
        raise ModelError(
            f"horizons {context.name(h)!r} and {context.name(other)!r}: {len(wrong)} data points of "
            f"{context.name(h)!r} lie {what} horizon {context.name(other)!r} (around {where}), where the column "
            f"({context.name(h if relation == 'onlap' else other)!r} = \"{relation}\") removes them: check the "
            "picks, or the order and relations in [stratigraphy]")
    cut = _cut_area(h, other, up, context)
    context.sides.setdefault(h.index, []).append((other.index, sign))
    return [{"horizon": context.name(h), "against": context.name(other), "relation": relation,
             "reason": f"{relation}: {context.name(h)!r} ends against {context.name(other)!r}",
             "action": f"ends against {context.name(other)!r}", "moved": 0.0, **cut}]


def _resolve_crossing(young: _Horizon, old: _Horizon, context: _Context, thickness: float = 0.0) -> dict | None:
    """Where two conformable horizons' fits cross inside the domain, one ends against the other (or None).

    With ``thickness`` > 0, where they would come closer than it, the one whose data do not constrain the place
    is first moved away from the other (:func:`foldmesh.surface.thickness.push_apart`); where they still cross,
    it ends against the other.
    """
    cut = _cut_area(young, old, +1.0, context, clearance=thickness)
    if cut["area"] <= 0:
        return None
    young_wrong = _wrong_side(young, old, +1.0, context)
    old_wrong = _wrong_side(old, young, -1.0, context)
    if _constrained(young, young_wrong) and _constrained(old, old_wrong):
        raise ModelError(
            f"horizons {context.name(young)!r} and {context.name(old)!r} cross inside the domain near {cut['where']} "
            f"and the data of both constrain the crossing ({len(young_wrong)} points of {context.name(young)!r} "
            f"below {context.name(old)!r}, {len(old_wrong)} of {context.name(old)!r} above {context.name(young)!r}): "
            "no stratigraphic order resolves it; check the picks there, or make one of them erode the other")
    # Where the younger's data hold it down, the older's extension is what is wrong: it moves or ends below.
    h, other, up = (old, young, -1.0) if _constrained(young, young_wrong) else (young, old, 1.0)
    cut = _cut_area(h, other, up, context, clearance=thickness)
    moved = _push(h, other, up, thickness, context) if thickness > 0 else 0.0
    action = f"moved {'up' if up > 0 else 'down'} by at most {moved:.3g}" if moved else ""
    if _cut_area(h, other, up, context)["area"] > 0:
        context.sides.setdefault(h.index, []).append((other.index, other.up * up))
        action = (action + ", then " if action else "") + f"ends against {context.name(other)!r}"
    return {"horizon": context.name(h), "against": context.name(other), "relation": "conformable",
            "reason": f"crossing resolved: {context.name(young)!r} is younger than {context.name(old)!r}",
            "action": action, "moved": moved, **cut}


def _push(h: _Horizon, other: _Horizon, up: float, thickness: float, context: _Context) -> float:
    """Move ``h`` away from ``other`` (up for +1) to keep ``thickness`` where its data allow; the largest move."""
    from foldmesh.surface.thickness import push_apart

    reach = max(s.length for s in context.sheets)
    pushed, moved = push_apart(h.sheet, other.sheet, away=up, thickness=thickness, spacing=h.spacing,
                               corners=context.box.grown(reach).corners,
                               height_above=lambda points: _height_above(other, points))
    h.sheet = pushed
    context.sheets[h.index] = pushed
    return moved


def _cut_area(h: _Horizon, other: _Horizon, up: float, context: _Context, *, clearance: float = 0.0) -> dict:
    """How much of ``h`` inside the domain lies on the wrong side of ``other`` (below it for ``up`` +1, above for -1).

    With ``clearance``: closer than that to ``other``, or on its wrong side.
    """
    sheet = h.sheet
    vertices, triangles = sheet.working_mesh(context.corners, 0.5 * sheet.length)
    centroids = vertices[triangles].mean(axis=1)
    inside = context.box.contains(centroids)
    inside[inside] = context.kept(centroids[inside], h, other)
    triangles = triangles[inside]
    corner = vertices[triangles]
    areas = 0.5 * np.linalg.norm(np.cross(corner[:, 1] - corner[:, 0], corner[:, 2] - corner[:, 0]), axis=1)
    used = np.unique(triangles)  # the working mesh reaches past the walls: only the vertices inside count
    wrong = np.zeros(len(vertices), dtype=bool)
    wrong[used] = _height_above(other, vertices[used]) * up < (clearance if clearance > 0
                                                               else -context.tol.snap_distance)
    share = wrong[triangles].mean(axis=1)
    cut = areas * share
    area = float(cut.sum())
    total = float(areas.sum()) or 1.0
    if area <= 0:
        return {"area": 0.0, "percent": 0.0, "where": None, "extent": None}
    hit = share > 0
    centre = (centroids[inside][hit] * cut[hit, None]).sum(axis=0) / area
    corners = centroids[inside][hit]
    return {"area": area, "percent": 100.0 * area / total, "where": context.user(centre),
            "extent": [context.user(corners.min(axis=0))[:2], context.user(corners.max(axis=0))[:2]]}


def _warning(change: dict) -> str:
    closer = " come closer than min_thickness or" if change["moved"] or "moved" in change["action"] else ""
    what = (f"it now ends against {change['against']!r} there (the unit between them pinches out)"
            if change["action"].startswith("ends") else f"{change['horizon']!r} {change['action']} there")
    return (f"horizons {change['horizon']!r} and {change['against']!r} would{closer} cross inside the domain over "
            f"{change['area']:.4g} m² ({change['percent']:.2f} % of {change['horizon']!r}) near {change['where']} "
            f"(x, y from {change['extent'][0]} to {change['extent'][1]}), where data do not constrain "
            f"{change['horizon']!r}: {what}; set [stratigraphy] on_crossing = \"error\" to refuse such crossings "
            "instead")
