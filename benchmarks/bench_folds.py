"""Benchmark: folds that end inside the box, folds continued to far walls, folds offset by a fault.

Each case is a generated model with analytic answers (``foldmesh.datasets.folds``),
meshed end to end; the table gives its wall time, its size, the largest unit
volume error against the analytic volumes, the largest distance of a fold
vertex from the analytic fold and how far the fold was extended past its data.

- ``nappe``: a recumbent fold wholly inside the box (limbs 100 m apart over
  1 km, 8,000 points, ``extend = false``): one unit, the fold a two-sided
  internal facet with its whole boundary free;
- ``nappe_noisy``: the same with 2 m of noise along the normal (vertex error
  then measures the noise, not the method);
- ``axis_6L``: the ``recumbent_fold`` demo's fold whose data stop six refine
  lengths short of both y walls, continued along its axis;
- ``faulted_*``: the fold cut across by a vertical fault and offset 100 m,
  a patch per block (``bounded_by``, detected, triangulated source).

Run as a script::

    .venv/bin/python benchmarks/bench_folds.py [case ...]

or import :func:`run`.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

try:
    import foldmesh  # noqa: F401
except ModuleNotFoundError:  # run as a script from a source checkout
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from foldmesh.datasets.folds import faulted_fold_model, finite_fold_model, recumbent_fold_model
from foldmesh.model import Box
from foldmesh.pipeline import mesh


def _cases():
    return {
        "nappe": lambda: finite_fold_model(),
        "nappe_noisy": lambda: finite_fold_model(noise=2.0, seed=5),
        "axis_6L": lambda: recumbent_fold_model(box=Box((0.0, 0.0, -1000.0), (2000.0, 2400.0, 0.0)), y_gap=600.0),
        "faulted_bounded_by": lambda: faulted_fold_model(),
        "faulted_detected": lambda: faulted_fold_model(bounded=False),
        "faulted_triangulated": lambda: faulted_fold_model(triangulated=True, bounded=False),
    }


def _fold_error(result, truth, folds) -> float:
    """Largest distance of the fold's vertices from the analytic fold (the east patch shifted back up)."""
    worst = 0.0
    for marker, surface in result.surface_names.items():
        if surface not in folds:
            continue
        points = result.points[np.unique(result.faces[result.facet_markers == marker])]
        if surface == "fold_east":
            points = points + [0.0, 0.0, 100.0]
        intrinsic = truth.fold.intrinsic(points)
        worst = max(worst, float(np.linalg.norm(points - truth.fold.at(intrinsic[:, 0], intrinsic[:, 1]),
                                                axis=1).max()))
    return worst


def run(names=None) -> list[dict]:
    """Mesh each case; one row per case."""
    rows = []
    for name, make in _cases().items():
        if names and name not in names:
            continue
        model, truth = make()
        start = time.perf_counter()
        result = mesh(model)
        seconds = time.perf_counter() - start
        volumes = {m["name"]: m["volume"] for m in result.summary["materials"]}
        error = max(abs(volumes.get(k, 0.0) - v) / v for k, v in truth.unit_volumes.items())
        folds = [e for e in result.summary["surfaces"] if e.get("unfold") == "isomap"]
        rows.append({"case": name, "seconds": seconds, "tets": result.summary["counts"]["tets"],
                     "volume_error_pct": 100 * error,
                     "fold_vertex_error": _fold_error(result, truth, {e["name"] for e in folds}),
                     "extension": max(e["extension"]["max_distance_to_data"] for e in folds),
                     "finite": any(e.get("finite") for e in folds)})
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", help=f"any of {list(_cases())} (default: all)")
    rows = run(parser.parse_args(argv).cases)
    print(f"{'case':22} {'s':>7} {'tets':>8} {'vol err %':>10} {'fold err m':>11} {'extension m':>12} finite")
    for r in rows:
        print(f"{r['case']:22} {r['seconds']:7.1f} {r['tets']:8d} {r['volume_error_pct']:10.3f} "
              f"{r['fold_vertex_error']:11.3f} {r['extension']:12.1f} {r['finite']}")


if __name__ == "__main__":
    main()
