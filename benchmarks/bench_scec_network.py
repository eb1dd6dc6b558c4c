"""Benchmark: the six SCEC Community Fault Model faults meshed as one fault network, at several refine lengths.

The faults of ``data/scec_cfm/`` (UTM metres; Newport-Inglewood split into its eight pieces) are meshed in one
box around them (1 km margin, top at sea level), each as a finite fault (``extend = false``).  For each refine
length the table gives the outcome (``ok`` or the error's class), the stage timings and the counts, for the six
faults, the five without Newport-Inglewood, and each of the three pairs that meet.

Run as a script::

    .venv/bin/python benchmarks/bench_scec_network.py [--lengths 8000 4000 2000] [--quick]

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

import numpy as np  # noqa: E402

from foldmesh.errors import FoldmeshError  # noqa: E402
from foldmesh.io import read  # noqa: E402
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec  # noqa: E402

SCEC = Path(__file__).resolve().parents[1] / "data" / "scec_cfm"
FILES = {"Compton": "CLEP-LABS", "Elysian": "CLEP-PHLS", "Whittier": "WHIT", "Newport": "NIRC", "COYT": "COYT",
         "PuenteLA": "PHTS-LABS"}
NETWORKS = {"six faults": tuple(FILES), "five (no Newport)": tuple(n for n in FILES if n != "Newport"),
            "Whittier x COYT": ("Whittier", "COYT"), "Elysian x Whittier": ("Elysian", "Whittier"),
            "Compton x Newport": ("Compton", "Newport")}
MARGIN = 1000.0


def network_model(names, length: float) -> Model:
    surfaces = {}
    for name in names:
        (path,) = [p for p in SCEC.glob("*.ts") if FILES[name] in p.name]
        surfaces[name] = read(path, name=name)
    points = np.vstack([s.vertices for s in surfaces.values()])
    lower, upper = np.floor(points.min(axis=0) - MARGIN), np.ceil(points.max(axis=0) + MARGIN)
    upper[2] = 0.0
    specs = tuple(SurfaceSpec(n, role="fault", extend=False, data=s) for n, s in surfaces.items())
    return Model("scec_network", specs, domain=Box(tuple(lower), tuple(upper)), mesh=MeshOptions(refine_length=length))


def run(lengths=(8000.0, 4000.0, 2000.0), networks=tuple(NETWORKS)) -> list[dict]:
    from foldmesh.pipeline import mesh

    rows = []
    for label in networks:
        names = NETWORKS[label]
        for length in lengths:
            start = time.perf_counter()
            row = {"network": label, "refine_length": length}
            try:
                result = mesh(network_model(names, length))
            except FoldmeshError as exc:
                row.update(status=type(exc).__name__, total=time.perf_counter() - start)
                row["error"] = str(exc)[:160]
            else:
                timings = result.summary["timings_s"]
                row.update(status="ok", surfaces=len(result.summary["surfaces"]) - 6,
                           plc_triangles=result.summary["counts"]["plc_triangles"],
                           tets=result.summary["counts"]["tets"], intersect=timings.get("intersect", 0.0),
                           conform=timings.get("conform", 0.0), volume=timings.get("volume", 0.0),
                           optimize=timings.get("optimize", 0.0), total=time.perf_counter() - start)
            rows.append(row)
    columns = ["network", "refine_length", "status", "surfaces", "plc_triangles", "tets", "intersect", "conform",
               "volume", "optimize", "total"]
    print("\nSCEC CFM fault network (Los Angeles basin, UTM), wall times [s]")
    widths = [max(len(c), 10) for c in columns]
    widths[0] = 19
    print("  ".join(c.rjust(w) for c, w in zip(columns, widths)))
    for row in rows:
        cells = [(f"{row.get(c, ''):.1f}" if isinstance(row.get(c), float) else str(row.get(c, ""))).rjust(w)
                 for c, w in zip(columns, widths)]
        print("  ".join(cells))
    for row in rows:
        if row["status"] != "ok":
            print(f"  {row['network']} at {row['refine_length']:g}: {row['error']}")
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lengths", type=float, nargs="+", default=[8000.0, 4000.0, 2000.0])
    parser.add_argument("--quick", action="store_true", help="8 km only")
    parser.add_argument("--networks", nargs="+", choices=tuple(NETWORKS), default=tuple(NETWORKS),
                        help="which networks and pairs (default: all)")
    args = parser.parse_args(argv)
    run([8000.0] if args.quick else args.lengths, args.networks)
    return 0


if __name__ == "__main__":
    sys.exit(main())
