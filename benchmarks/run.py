"""All benchmarks in one command: ``./run.sh bench`` (or ``python benchmarks/run.py``).

Prints these tables:

1. stage timings of the demo model at two resolutions;
2. the intersection kernel against VTK's vtkIntersectionPolyDataFilter
   (pyvista ``PolyData.intersection``) on two wavy surfaces, as a ratio;
3. Isomap unfolding (time, peak memory) against scikit-learn's Isomap, and
   the angular-gap boundary against the alpha shape, on a recumbent fold;
4. ``foldmesh batch`` with 1 vs 2 Dask workers, and the demo at refine
   100 / 50 / 35 / 25 m against TetGen's own time (:mod:`bench_scale`).
5. element quality and time: TetGen alone, + MMG and the repair, TetGen -O
   (``bench_quality.py``), for the demos at refine 100, 50, 35.
6. folds that end inside the box, folds continued to far walls and folds
   offset by a fault: time, size, volume and fold errors (``bench_folds.py``).
7. the SCEC fault network (six real faults, UTM) at refine 8, 4 and 2 km
   (``bench_scec_network.py``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from foldmesh.datasets import demo_model  # noqa: E402
from foldmesh.pipeline import STAGES, mesh  # noqa: E402


def stage_timings(lengths=(100.0, 50.0)) -> list[dict]:
    rows = []
    for length in lengths:
        points = int(1500 * (100.0 / length) ** 2)
        model, _ = demo_model(refine_length=length, points_per_surface=points)
        start = time.perf_counter()
        result = mesh(model)
        total = time.perf_counter() - start
        rows.append({"refine_length": length, "points": points, "tets": result.summary["counts"]["tets"],
                     **result.summary["timings_s"], "total": total})
    return rows


def print_table(rows: list[dict], columns: list[str], title: str) -> None:
    print(f"\n{title}")
    widths = [max(len(c), 10) for c in columns]
    print("  ".join(c.rjust(w) for c, w in zip(columns, widths)))
    for row in rows:
        cells = []
        for c, w in zip(columns, widths):
            value = row.get(c, "")
            cells.append((f"{value:.3f}" if isinstance(value, float) else str(value)).rjust(w))
        print("  ".join(cells))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes, for a smoke run")
    args = parser.parse_args(argv)
    lengths = (150.0, 100.0) if args.quick else (100.0, 50.0)
    rows = stage_timings(lengths)
    print_table(rows, ["refine_length", "points", "tets", *STAGES, "total"], "demo: stage timings [s]")
    import bench_intersect

    sizes = (20_000, 50_000) if args.quick else (50_000, 200_000)
    bench_intersect.run(sizes=sizes)
    import bench_unfold

    bench_unfold.run((10_000, 50_000) if args.quick else bench_unfold.DEFAULT_SIZES)
    import bench_scale

    bench_scale.main(["--quick"] if args.quick else [])
    import bench_quality

    bench_quality.run((150.0, 100.0) if args.quick else (100.0, 50.0, 35.0))
    import bench_folds

    bench_folds.main(["nappe", "faulted_bounded_by"] if args.quick else [])
    import bench_scec_network

    bench_scec_network.run((8000.0,) if args.quick else (8000.0, 4000.0, 2000.0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
