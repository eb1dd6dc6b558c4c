"""Benchmark: Isomap unfolding and the angular-gap boundary on a recumbent fold, against scikit-learn and alpha shapes.

For each cloud size, each method runs in a fresh child process, which
reports its wall time and its peak memory: the peak resident set
(``ru_maxrss``) and its growth over the same process after the imports.

- ``foldmesh`` unfolding: :func:`foldmesh.unfold.isomap` (pruned k-NN graph,
  landmark Isomap, as-rigid-as-possible refinement) plus the fold-over
  measures (:func:`foldmesh.unfold.map_measures`);
- ``sklearn``: ``sklearn.manifold.Isomap(n_neighbors=10)``, dense (only up to
  ``SKLEARN_LIMIT`` points: it holds n x n matrices);
- ``angular_gap``: :func:`foldmesh.boundary.angular_gap_loop` on the raw 3D
  cloud, against ``alpha``: :func:`foldmesh.boundary.alpha_loop` on the
  cloud's exact unrolled coordinates (a 2D problem the fold does not have).

The map error is the median distance, after the best rigid motion, between
the map and the fold's exact arc-length coordinates, in point spacings.

Run as a script::

    .venv/bin/python benchmarks/bench_unfold.py [points ...]

or import :func:`run`.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

try:
    import foldmesh  # noqa: F401
except ModuleNotFoundError:  # run as a script from a source checkout
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

DEFAULT_SIZES = (10_000, 50_000, 100_000)
SKLEARN_LIMIT = 10_000
TIMEOUT = 900


def _cloud(n: int):
    from foldmesh.datasets.folds import recumbent_fold

    fold = recumbent_fold()
    points = fold.sample(n, noise=2.0, seed=0)
    return fold, points


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kB on Linux


def _child(method: str, n: int) -> dict:
    import numpy as np
    from scipy.linalg import orthogonal_procrustes

    from foldmesh import boundary, unfold

    fold, points = _cloud(n)
    truth = fold.intrinsic(points)
    spacing = float(np.sqrt(fold.area / len(points)))
    base = _rss_mb()
    start = time.perf_counter()
    out = {"method": method, "points": len(points)}
    if method == "foldmesh":
        result = unfold.isomap(points)
        middle = time.perf_counter()
        measures = unfold.map_measures(points[result.mapped], result.uv[result.mapped], result.normals[result.mapped],
                                       tol=1e-9)
        uv = result.uv
        out.update(landmarks=result.stats["landmarks"], injective=measures["injective"],
                   steps={**{k: result.stats[k] for k in ("graph_s", "dijkstra_s", "mds_s", "refine_s")},
                          "measures_s": time.perf_counter() - middle})
    elif method == "sklearn":
        from sklearn.manifold import Isomap

        uv = Isomap(n_neighbors=10, n_components=2).fit_transform(points)
    elif method == "angular_gap":
        loop = boundary.angular_gap_loop(points)
        uv = None
        out["loop"] = len(loop)
    elif method == "alpha":
        loop = boundary.alpha_loop(truth)
        uv = None
        out["loop"] = len(loop)
    else:
        raise ValueError(method)
    out["seconds"] = time.perf_counter() - start
    out["peak_rss_mb"] = _rss_mb()
    out["growth_mb"] = out["peak_rss_mb"] - base
    if uv is not None:
        a, b = truth - truth.mean(axis=0), uv - uv.mean(axis=0)
        rotation, _ = orthogonal_procrustes(b, a)
        out["map_error_spacings"] = float(np.median(np.linalg.norm(b @ rotation - a, axis=1)) / spacing)
    return out


def _spawn(method: str, n: int) -> dict:
    try:
        done = subprocess.run([sys.executable, __file__, "--child", method, str(n)], capture_output=True, text=True,
                              timeout=TIMEOUT, check=False)
    except subprocess.TimeoutExpired:
        return {"method": method, "points": n, "error": f"timeout after {TIMEOUT} s"}
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["killed"])[-1]
        return {"method": method, "points": n, "error": tail[:80]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def format_table(rows: list[dict]) -> str:
    header = f"{'points':>8}  {'method':>12}  {'seconds':>8}  {'peak RSS MB':>11}  {'growth MB':>9}  " \
             f"{'map error':>9}  notes"
    lines = [header]
    for r in rows:
        if "error" in r:
            lines.append(f"{r['points']:>8}  {r['method']:>12}  {'-':>8}  {'-':>11}  {'-':>9}  {'-':>9}  {r['error']}")
            continue
        err = f"{r['map_error_spacings']:.3f}" if "map_error_spacings" in r else "-"
        notes = []
        if "steps" in r:
            notes.append(" ".join(f"{k[:-2]} {v:.2f}" for k, v in r["steps"].items()))
            notes.append(f"{r['landmarks']} landmarks, injective {r['injective']}")
        if "loop" in r:
            notes.append(f"loop of {r['loop']}")
        lines.append(f"{r['points']:>8}  {r['method']:>12}  {r['seconds']:>8.2f}  {r['peak_rss_mb']:>11.0f}  "
                     f"{r['growth_mb']:>9.0f}  {err:>9}  {'; '.join(notes)}")
    return "\n".join(lines)


def run(sizes=DEFAULT_SIZES, *, sklearn: bool = True, echo: bool = True) -> list[dict]:
    """Time unfolding and boundary extraction at each size (fresh process per measurement).

    Returns one dict per (size, method) with ``seconds``, ``peak_rss_mb``,
    ``growth_mb`` and, for the unfoldings, ``map_error_spacings``; with
    ``echo`` the table is printed.
    """
    rows = []
    for n in sizes:
        methods = ["foldmesh"] + (["sklearn"] if sklearn and n <= SKLEARN_LIMIT else []) + ["angular_gap", "alpha"]
        rows.extend(_spawn(method, n) for method in methods)
    if echo:
        print("\nunfolding and boundary of a recumbent fold (fresh process each; map error in point spacings)")
        print(format_table(rows))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sizes", nargs="*", type=int, default=list(DEFAULT_SIZES))
    parser.add_argument("--no-sklearn", action="store_true")
    parser.add_argument("--child", nargs=2, metavar=("METHOD", "N"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(_child(args.child[0], int(args.child[1]))))
        return 0
    run(args.sizes, sklearn=not args.no_sklearn)
    return 0


if __name__ == "__main__":
    sys.exit(main())
