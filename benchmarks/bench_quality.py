"""Element quality: TetGen alone, TetGen + MMG + repair, and TetGen's own optimisation, in one run.

``python benchmarks/bench_quality.py [--lengths 100 50 35] [--demos NAME ...]`` (also part of
``./run.sh bench``).  For every demo and refine length it meshes the PLC once with TetGen (timed), optimises that
mesh with ``optimize = "mmg"`` (timed), and meshes the same PLC again with TetGen's own optimisation (``optimize =
"tetgen"``: ``q<ratio>/<min_dihedral>O10/7``, timed), and prints one table: tets, TetGen's time (the volume stage's
wall time, and ``mesher_s``: TetGen's own call), the optimisation's time and its ratio to TetGen's own call, min
dihedral / max radius-edge for the three meshes, and the optimised mesh's tets below ``min_dihedral``
(``n_below``) and above the radius-edge bound (``n_above``); TetGen's own optimisation (with the dihedral bound)
is killed after 10 times TetGen's plain time (``--tetgen-opt-limit 0`` skips it).  Run heavy sizes with
``nice -n 10``; the load average is printed before and after.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

from foldmesh import volume  # noqa: E402
from foldmesh.datasets import DEMOS  # noqa: E402
from foldmesh.errors import MeshingError  # noqa: E402
from foldmesh.geometry.sizing import max_tet_volume  # noqa: E402
from foldmesh.geometry.quality import dihedral_angles, radius_edge_ratio  # noqa: E402
from foldmesh.pipeline import mesh  # noqa: E402

COLUMNS = ["demo", "refine", "tets", "tetgen_s", "mesher_s", "mmg_s", "mmg/mesher", "tets_mmg", "dih_tetgen",
           "dih_mmg", "n_below", "re_tetgen", "re_mmg", "n_above", "tetgenO_s", "dih_tetgenO", "re_tetgenO", "fallback"]


def _quality(points, tets) -> tuple[float, float]:
    return float(dihedral_angles(points, tets).min()), float(radius_edge_ratio(points, tets).max())


def _beyond(points, tets, options) -> tuple[int, int]:
    """Tets below the dihedral bound and above the radius-edge bound the final mesh must meet."""
    bound = getattr(options, "radius_edge_bound", None) or max(2.0, options.max_radius_edge)
    return (int(np.sum(dihedral_angles(points, tets).min(axis=1) < options.min_dihedral)),
            int(np.sum(radius_edge_ratio(points, tets) > bound)))


def _demo(name: str, length: float):
    kwargs = {"refine_length": length}
    if name == "anticline_fault":
        kwargs["points_per_surface"] = int(1500 * (100.0 / length) ** 2)
    return DEMOS[name][1](**kwargs)[0]


def run_one(name: str, length: float, *, tetgen_opt_limit: float = 10.0) -> dict:
    """One row: the demo at ``length`` meshed (TetGen timed), optimised (MMG + repair, timed), and its PLC meshed
    again with TetGen's own optimisation (killed after ``tetgen_opt_limit`` times TetGen's plain time)."""
    captured = {}
    real_mesh, real_opt = volume.mesh_volume, volume.optimize_volume

    def timed_mesh(plc, options, **kw):
        start = time.perf_counter()
        out = real_mesh(plc, options, **kw)
        captured.update(tetgen_s=time.perf_counter() - start, plc=plc, options=options)
        return out

    def timed_opt(vm, plc, options, **kw):
        start = time.perf_counter()
        out = real_opt(vm, plc, options, **kw)
        captured.update(mmg_s=time.perf_counter() - start, before=_quality(vm.points, vm.tets),
                        fallback=out.method != "mmg", tets=len(vm.tets), mesher_s=vm.mesher_seconds)
        return out

    volume.mesh_volume, volume.optimize_volume = timed_mesh, timed_opt
    try:
        model = _demo(name, length)
        optimised = mesh(model)
    finally:
        volume.mesh_volume, volume.optimize_volume = real_mesh, real_opt
    dih_mmg, re_mmg = _quality(optimised.points, optimised.tets)
    options, plc = captured["options"], captured["plc"]
    below, above = _beyond(optimised.points, optimised.tets, options)
    row = {"demo": name, "refine": model.mesh.refine_length, "tets": captured["tets"],
           "tetgen_s": captured["tetgen_s"], "mesher_s": captured["mesher_s"], "mmg_s": captured["mmg_s"],
           "mmg/mesher": captured["mmg_s"] / captured["mesher_s"], "tets_mmg": len(optimised.tets),
           "dih_tetgen": captured["before"][0], "dih_mmg": dih_mmg, "n_below": below,
           "re_tetgen": captured["before"][1], "re_mmg": re_mmg, "n_above": above, "fallback": str(captured["fallback"])}
    limit = tetgen_opt_limit * captured["tetgen_s"]
    if limit <= 0:
        row.update(tetgenO_s="-", dih_tetgenO="-", re_tetgenO="-")
        return row
    start = time.perf_counter()
    try:
        own = volume.tetrahedralize(plc, max_radius_edge=options.max_radius_edge,
                                    max_volume=options.max_volume or max_tet_volume(options.refine_length),
                                    min_dihedral=options.min_dihedral, timeout=limit)
        row.update(tetgenO_s=time.perf_counter() - start, **dict(zip(("dih_tetgenO", "re_tetgenO"),
                                                                     _quality(own.points, own.tets))))
    except MeshingError:
        row.update(tetgenO_s=f">{limit:.0f}", dih_tetgenO="-", re_tetgenO="-")
    return row


def print_table(rows: list[dict]) -> None:
    print("\nelement quality: TetGen, TetGen + MMG + repair, TetGen -O (times in s, dihedral in degrees)")
    widths = [max(len(c), 9) for c in COLUMNS]
    print("  ".join(c.rjust(w) for c, w in zip(COLUMNS, widths)))
    for row in rows:
        cells = [(f"{row[c]:.3g}" if isinstance(row[c], float) else str(row[c])).rjust(w)
                 for c, w in zip(COLUMNS, widths)]
        print("  ".join(cells))


def run(lengths=(100.0, 50.0, 35.0), demos=tuple(DEMOS), *, tetgen_opt_limit: float = 10.0) -> list[dict]:
    print("load average at start: " + " ".join(f"{x:.2f}" for x in os.getloadavg()), flush=True)
    rows = []
    for length in lengths:
        for name in demos:
            row = run_one(name, length, tetgen_opt_limit=tetgen_opt_limit)
            rows.append(row)
            print(f"  {name} at {row['refine']:g}: {row['tets']} tets, TetGen {row['tetgen_s']:.2f} s, "
                  f"optimisation {row['mmg_s']:.2f} s, TetGen -O {row['tetgenO_s']}", flush=True)
    print_table(rows)
    print("load average at end: " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lengths", type=float, nargs="+", default=[100.0, 50.0, 35.0])
    parser.add_argument("--demos", nargs="+", default=list(DEMOS))
    parser.add_argument("--tetgen-opt-limit", type=float, default=10.0,
                        help="kill TetGen's own optimisation after this many times TetGen's plain time (0: skip it)")
    args = parser.parse_args(argv)
    run(tuple(args.lengths), tuple(args.demos), tetgen_opt_limit=args.tetgen_opt_limit)
    return 0


if __name__ == "__main__":
    sys.exit(main())
