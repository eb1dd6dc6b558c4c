"""Scale: a batch on Dask with 1 vs 2 workers, and the demo at four refine lengths against TetGen's own time.

``python benchmarks/bench_scale.py`` (``--quick``: a smaller batch and refine
100/50 only; ``--refine 100,50,35,25`` picks the lengths) prints two tables:

1. ``foldmesh batch`` of 8 demo-sized models (the demo at refine 100 with
   8 seeds) on a LocalCluster of 1 and of 2 workers: wall time, speed-up,
   and the per-task overhead of Dask (batch wall time minus the tasks' own
   mesh + write time, per task) against a plain ``foldmesh mesh`` process
   per model (imports, numba cache loading, the run).
2. The demo at each refine length in a fresh process: tets, stage timings,
   TetGen's own call (``mesher_s`` in summary.json), and the share of the
   wall time spent outside it, and outside TetGen and the optimisation
   (MMG is a mesher call of its own, measured in issue 14's benchmark).
   Refine 25 makes 2.9 M tets and needs ~2.5 GB: run it once, with ``nice``.
3. Cold start: the demo in a fresh process with an empty numba cache (a
   ``pip install`` and nothing else: every kernel compiles in the run), the
   first run after ``./run.sh setup`` (which compiles the kernels once), and a
   warm run, each with its difference to the warm run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from foldmesh.datasets import demo_model, write_model  # noqa: E402


def _models(folder: Path, count: int) -> list[Path]:
    paths = []
    for seed in range(count):
        model, _ = demo_model(refine_length=100.0, seed=seed)
        paths.append(write_model(replace(model, name=f"demo_s{seed}"), folder / f"demo_s{seed}"))
    return paths


def _cli(*args, check: bool = True, env=None) -> float:
    """Wall time of ``foldmesh ARGS`` in a fresh process (``check=False``: a batch with failed tasks is measured too)."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "foldmesh.cli", *map(str, args)], check=check, cwd=ROOT,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    return time.perf_counter() - start


def batch_rows(count: int) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory(prefix="foldmesh-bench-") as tmp:
        models = _models(Path(tmp) / "models", count)
        _cli("mesh", models[0], "-o", Path(tmp) / "warm", "-q")  # numba cache and file cache warm
        plain = [_cli("mesh", m, "-o", Path(tmp) / "plain" / m.parent.name, "-q") for m in models[:2]]
        for workers in (1, 2):
            out = Path(tmp) / f"batch{workers}"
            wall = _cli("batch", *models, "-o", out, "--workers", workers, "-q", check=False)
            data = json.loads((out / "batch.json").read_text())
            own = sum(r["seconds"] for r in data["tasks"])
            rows.append({"workers": workers, "tasks": count, "wall_s": wall, "tasks_s": own,
                         "overhead_per_task_s": (wall - own / workers) / count,
                         "plain_mesh_s": sum(plain) / len(plain),
                         "ok": data["counts"]["ok"], "failed": data["counts"]["error"]})
    rows[1]["speed_up"] = rows[0]["wall_s"] / rows[1]["wall_s"]
    return rows


def refine_rows(lengths) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory(prefix="foldmesh-bench-") as tmp:
        for length in lengths:
            points = int(1500 * (100.0 / length) ** 2)
            out = Path(tmp) / f"r{length:g}"
            wall = _cli("demo", "-o", out, "-q", "--refine-length", length, "--points", points)
            summary = json.loads((out / "summary.json").read_text())
            tetgen = summary["mesher_s"]
            rows.append({"refine": length, "points": points, "tets": summary["counts"]["tets"], "wall_s": wall,
                         **summary["timings_s"], "write": sum(summary["export"]["timings_s"].values()),
                         "tetgen": tetgen, "outside_tetgen": wall - tetgen,
                         "outside/tetgen": (wall - tetgen) / tetgen,
                         "outside_both/tetgen": (wall - tetgen - summary["timings_s"].get("optimize", 0.0)) / tetgen})
    return rows


def cold_rows(repeats: int = 2) -> list[dict]:
    """The demo (refine 100) with an empty numba cache, after the set-up's warm-up, and warm; best of ``repeats``."""
    times: dict[str, list[float]] = {"empty cache (pip install only)": [], "first run after ./run.sh setup": [],
                                     "warm": []}
    setup = []
    with tempfile.TemporaryDirectory(prefix="foldmesh-bench-") as tmp:
        for k in range(repeats):
            for case in times:
                cache = Path(tmp) / f"numba-{k}-{len(times[case])}-{case.split()[0]}"
                env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
                if case != "empty cache (pip install only)":
                    start = time.perf_counter()
                    subprocess.run([sys.executable, "-m", "foldmesh.geometry.warmup"], check=True, cwd=ROOT,
                                   env=env, stdout=subprocess.DEVNULL)
                    setup.append(time.perf_counter() - start)
                if case == "warm":
                    _cli("demo", "-o", Path(tmp) / "w", "-q", env=env)
                times[case].append(_cli("demo", "-o", Path(tmp) / f"o{k}", "-q", env=env))
    warm = min(times["warm"])
    rows = [{"case": case, "wall_s": min(t), "minus_warm_s": min(t) - warm} for case, t in times.items()]
    rows.append({"case": "set-up warm-up (python -m foldmesh.geometry.warmup)", "wall_s": min(setup),
                 "minus_warm_s": float("nan")})
    return rows


def print_table(rows: list[dict], title: str) -> None:
    columns = list(dict.fromkeys(k for row in rows for k in row))
    print(f"\n{title}")
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        cells = [f"{row[c]:.3f}" if isinstance(row.get(c), float) else str(row.get(c, "")) for c in columns]
        print("| " + " | ".join(cells) + " |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 models in the batch, refine 100 and 50 only")
    parser.add_argument("--refine", help="comma-separated refine lengths (default 100,50,35,25)")
    parser.add_argument("--skip-batch", action="store_true")
    parser.add_argument("--skip-cold", action="store_true")
    args = parser.parse_args(argv)
    if not args.skip_batch:
        print_table(batch_rows(4 if args.quick else 8), "foldmesh batch on a LocalCluster (demo at refine 100)")
    lengths = [float(v) for v in args.refine.split(",")] if args.refine else (
        [100.0, 50.0] if args.quick else [100.0, 50.0, 35.0, 25.0])
    print_table(refine_rows(lengths), "demo by refine length: stage timings [s], TetGen's own call, time outside it")
    if not args.skip_cold:
        print_table(cold_rows(), "cold start: the demo at refine 100 in a fresh process [s] (best of 2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
