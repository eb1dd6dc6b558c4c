"""The stratigraphic column and smoothing = "auto" on generated models with analytic answers (one table each).

``python benchmarks/bench_strata.py`` prints, for the data-gap, angular unconformity and onlap models
(:mod:`foldmesh.datasets.strata`): every unit's volume against the analytic one, what the column changed, the
worst element and the surfaces stage's time; and for a 5000-point cloud with 2 m noise (curved and planar):
the meshed surface's rms error against the true surface with smoothing 0 and "auto", and the time.
"""

from __future__ import annotations

import time

import numpy as np

from foldmesh.datasets import gap_model, onlap_model, unconformity_model
from foldmesh.datatypes import PointCloud
from foldmesh.model import Box, MeshOptions, Model, Stratigraphy, SurfaceSpec, UnitSpec
from foldmesh.pipeline import mesh


def column_rows() -> list[dict]:
    cases = {"gap (default)": gap_model(), "gap, min_thickness 10": gap_model(
        stratigraphy=Stratigraphy(min_thickness=10.0)), "unconformity": unconformity_model(),
        "onlap": onlap_model(), "onlap, undeclared": onlap_model(relations={})}
    rows = []
    for name, (model, truth) in cases.items():
        start = time.perf_counter()
        result = mesh(model)
        seconds = time.perf_counter() - start
        volumes = {m["name"]: m["volume"] for m in result.summary["materials"]}
        errors = {unit: 100 * (volumes[unit] / exact - 1) for unit, exact in truth.volumes.items()}
        changes = "; ".join(f"{c['horizon']}|{c['against']} {c['relation']} {c['area'] / 1e6:.3f} km2"
                            for c in result.summary["stratigraphy"]["changes"])
        quality = result.summary["quality"]
        rows.append({"model": name, "worst unit error %": max(errors.values(), key=abs),
                     "changes": changes, "min dihedral": quality["min_dihedral_deg"]["min"],
                     "surfaces s": result.summary["timings_s"]["surfaces"], "total s": seconds})
    return rows


def smoothing_rows(sigma: float = 2.0, points: int = 5000) -> list[dict]:
    rng = np.random.default_rng(4)
    shapes = {"curved": lambda xy: -400 + 0.02 * xy[:, 0] + 30 * np.sin(xy[:, 0] / 500) * np.cos(xy[:, 1] / 700),
              "planar": lambda xy: -400 + 0.02 * xy[:, 0]}
    rows = []
    for shape, f in shapes.items():
        xy = rng.random((points, 2)) * 3000.0
        cloud = np.column_stack([xy, f(xy) + sigma * rng.standard_normal(points)])
        for smoothing in (0.0, "auto"):
            model = Model("noisy", (SurfaceSpec("H", data=PointCloud(cloud), smoothing=smoothing),),
                          domain=Box((0, 0, -1000), (3000, 3000, 0)), mesh=MeshOptions(refine_length=100.0),
                          units=(UnitSpec("a", 1, ((100, 100, -100),)), UnitSpec("b", 2, ((100, 100, -900),))))
            start = time.perf_counter()
            result = mesh(model)
            seconds = time.perf_counter() - start
            nodes = result.points[np.unique(result.faces[result.facet_markers == 1])]
            inner = np.all((nodes[:, :2] > 100) & (nodes[:, :2] < 2900), axis=1)
            error = nodes[inner, 2] - f(nodes[inner, :2])
            entry = result.summary["surfaces"][0]
            rows.append({"cloud": f"{shape}, sigma {sigma:g} m", "smoothing": str(smoothing),
                         "used": entry["smoothing"]["used"], "rms vs truth m": float(np.sqrt(np.mean(error**2))),
                         "data misfit rms m": entry["misfit"]["rms"], "total s": seconds})
    return rows


def _print(rows: list[dict]) -> None:
    keys = list(rows[0])
    print(" | ".join(keys))
    for row in rows:
        print(" | ".join(f"{row[k]:.4g}" if isinstance(row[k], float) else str(row[k]) for k in keys))
    print()


if __name__ == "__main__":
    _print(column_rows())
    _print(smoothing_rows())
