"""Seeded horizon models for the stratigraphic column, with analytic unit volumes.

* :func:`gap_model`: two horizons with a 1 km data hole in both; the unit
  between them thins towards the hole and pinches out inside it, so their
  exact thin-plate splines cross there.
* :func:`unconformity_model`: two tilted horizons eroded by a flat one (an
  angular unconformity); the older horizons have data only below it.
* :func:`onlap_model`: a flat horizon onlapping a dipping one; its data stop
  where it meets it.

Each returns ``(model, truth)``; ``truth.volumes`` maps unit name to its exact
volume and ``truth.heights`` horizon name to its height function
``z(xy)`` ((n, 2) -> (n,)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foldmesh.datatypes import PointCloud
from foldmesh.model import Box, MeshOptions, Model, Stratigraphy, SurfaceSpec, UnitSpec

__all__ = ["StrataTruth", "gap_model", "unconformity_model", "onlap_model"]


@dataclass(frozen=True, eq=False)
class StrataTruth:
    """The analytic answer of a generated model: unit volumes and each horizon's height function."""

    volumes: dict
    heights: dict


def _cloud(rng, f, extent, n, keep=None) -> np.ndarray:
    xy = rng.random((6 * n, 2)) * extent
    if keep is not None:
        xy = xy[keep(xy)]
    xy = xy[:n]
    return np.column_stack([xy, f(xy)])


def _volumes(thickness: dict, extent, cells: int = 2000) -> dict:
    """Midpoint-rule volumes of the given thickness functions over the box's plan (exact to ~1e-6 relative)."""
    gx = (np.arange(cells) + 0.5) * extent[0] / cells
    gy = (np.arange(cells // 4) + 0.5) * extent[1] / (cells // 4)
    xy = np.stack(np.meshgrid(gx, gy), axis=-1).reshape(-1, 2)
    cell = extent[0] * extent[1] / len(xy)
    return {name: float(np.sum(f(xy)) * cell) for name, f in thickness.items()}


def _model(name, surfaces, extent, depth, seeds, length, column, offset) -> Model:
    offset = np.asarray(offset, dtype=float)
    units = tuple(UnitSpec(unit, k + 1, (tuple(np.add(p, offset)),)) for k, (unit, p) in enumerate(seeds.items()))
    box = Box(tuple(np.add((0.0, 0.0, -depth), offset)), tuple(np.add((extent[0], extent[1], 0.0), offset)))
    return Model(name, tuple(SurfaceSpec(n, data=PointCloud(p + offset), **kw) for n, p, kw in surfaces),
                 domain=box, mesh=MeshOptions(refine_length=length), units=units, stratigraphy=column)


def gap_model(*, points: int = 1500, hole: float = 1000.0, refine_length: float = 250.0, offset=(0.0, 0.0, 0.0),
              stratigraphy: Stratigraphy | None = None, seed: int = 0, **surface) -> tuple[Model, StrataTruth]:
    """Two horizons over 4 x 4 km with a data hole of diameter ``hole`` in both, at the centre.

    ``Y`` (younger) dips gently; ``O`` lies ``t(r) = clip(0.1 (r - 300), 0, 100)`` m below it (``r`` the distance
    from the hole's centre): the unit thins towards the hole and pinches out inside it, where the splines of the two
    horizons, continuing the thinning, cross.  ``surface`` options go to both SurfaceSpecs.
    """
    extent = np.array([4000.0, 4000.0])
    centre = extent / 2

    def top(xy):
        return -400.0 + 0.02 * xy[:, 0]

    def thickness(xy):
        return np.clip(0.1 * (np.linalg.norm(xy - centre, axis=1) - 300.0), 0.0, 100.0)

    def base(xy):
        return top(xy) - thickness(xy)

    rng = np.random.default_rng(seed)
    outside = lambda xy: np.linalg.norm(xy - centre, axis=1) > hole / 2  # noqa: E731
    surfaces = [("Y", _cloud(rng, top, extent, points, outside), surface),
                ("O", _cloud(rng, base, extent, points, outside), surface)]
    seeds = {"top": (100.0, 100.0, -100.0), "middle": (100.0, 100.0, -450.0), "bottom": (100.0, 100.0, -900.0)}
    volumes = _volumes({"top": lambda xy: -top(xy), "middle": thickness, "bottom": lambda xy: base(xy) + 1000.0},
                       extent)
    model = _model("gap", surfaces, extent, 1000.0, seeds, refine_length, stratigraphy or Stratigraphy(), offset)
    return model, StrataTruth(volumes, {"Y": top, "O": base})


def unconformity_model(*, points: int = 900, refine_length: float = 150.0, offset=(0.0, 0.0, 0.0),
                       seed: int = 1) -> tuple[Model, StrataTruth]:
    """An angular unconformity over 4 x 1 km: ``A`` and ``B`` dip 0.15 along x and ``E`` (z = -400) erodes them.

    ``A`` is eroded for x > 2667 m, ``B`` for x > 3667 m; their data lie below ``E`` only.  Units: ``cover`` (above
    E), ``U1`` (E to A), ``U2`` (A to B, below E), ``U3`` (below B).
    """
    extent = np.array([4000.0, 1000.0])

    def erosion(xy):
        return np.full(len(xy), -400.0)

    def upper(xy):
        return -500.0 + 0.15 * (xy[:, 0] - 2000.0)

    def lower(xy):
        return -650.0 + 0.15 * (xy[:, 0] - 2000.0)

    rng = np.random.default_rng(seed)
    surfaces = [("E", _cloud(rng, erosion, extent, points), {}),
                ("A", _cloud(rng, upper, extent, points, lambda xy: upper(xy) < -400.0), {}),
                ("B", _cloud(rng, lower, extent, points, lambda xy: lower(xy) < -400.0), {})]
    seeds = {"cover": (2000.0, 500.0, -100.0), "U1": (500.0, 500.0, -500.0), "U2": (500.0, 500.0, -800.0),
             "U3": (500.0, 500.0, -980.0)}
    thickness = {"cover": lambda xy: -erosion(xy),
                 "U1": lambda xy: np.maximum(erosion(xy) - upper(xy), 0.0),
                 "U2": lambda xy: np.minimum(erosion(xy), upper(xy)) - np.minimum(erosion(xy), lower(xy)),
                 "U3": lambda xy: np.minimum(erosion(xy), lower(xy)) + 1000.0}
    column = Stratigraphy(order=("E", "A", "B"), relations={"E": "erode"})
    model = _model("unconformity", surfaces, extent, 1000.0, seeds, refine_length, column, offset)
    return model, StrataTruth(_volumes(thickness, extent), {"E": erosion, "A": upper, "B": lower})


def onlap_model(*, points: int = 900, refine_length: float = 150.0, offset=(0.0, 0.0, 0.0),
                relations: dict | None = None, seed: int = 2) -> tuple[Model, StrataTruth]:
    """A flat horizon ``Y`` (z = -400) onlapping ``O`` (dipping 0.2 along x, undulating along y), over 4 x 1 km.

    ``Y``'s data stop where it meets ``O`` (x ~ 2500 m).  Units: ``cover`` (above both), ``fill`` (Y to O, where Y is
    above O), ``base`` (below O).  ``relations`` default to ``{"Y": "onlap"}``.
    """
    extent = np.array([4000.0, 1000.0])

    def flat(xy):
        return np.full(len(xy), -400.0)

    def older(xy):
        return -700.0 + 0.2 * (xy[:, 0] - 1000.0) + 20.0 * np.sin(xy[:, 1] / 300.0)

    rng = np.random.default_rng(seed)
    surfaces = [("Y", _cloud(rng, flat, extent, points, lambda xy: older(xy) < -400.0), {}),
                ("O", _cloud(rng, older, extent, points), {})]
    seeds = {"cover": (500.0, 500.0, -100.0), "fill": (500.0, 500.0, -600.0), "base": (500.0, 500.0, -950.0)}
    thickness = {"cover": lambda xy: -np.maximum(flat(xy), older(xy)),
                 "fill": lambda xy: np.maximum(flat(xy) - older(xy), 0.0),
                 "base": lambda xy: older(xy) + 1000.0}
    column = Stratigraphy(relations={"Y": "onlap"} if relations is None else relations)
    model = _model("onlap", surfaces, extent, 1000.0, seeds, refine_length, column, offset)
    return model, StrataTruth(_volumes(thickness, extent), {"Y": flat, "O": older})
