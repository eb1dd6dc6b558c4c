"""Benchmark: foldmesh's intersection kernel against VTK's vtkIntersectionPolyDataFilter.

Two wavy surfaces, each a gridded graph z = f(x, y) over a 10 km square, cross
each other transversally along long curves.  The second grid is rotated so
that the two meshes share no edge directions.  Run as a script::

    .venv/bin/python benchmarks/bench_intersect.py [triangles-per-mesh ...]

or import :func:`run` from a benchmark runner.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyvista as pv

try:
    from foldmesh.geometry.intersect import chain_segments, intersect_meshes
except ModuleNotFoundError:  # run as a script from a source checkout
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from foldmesh.geometry.intersect import chain_segments, intersect_meshes

SIDE = 10_000.0
DEFAULT_SIZES = (50_000, 200_000)


def grid_surface(triangles: int, height, *, angle: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A square grid of about ``triangles`` triangles, rotated by ``angle``, lifted to z = height(x, y).

    Returns vertices (n, 3) and faces (m, 3).
    """
    n = max(1, int(round(np.sqrt(triangles / 2))))
    u = np.linspace(-0.55 * SIDE, 0.55 * SIDE, n + 1)
    gu, gv = (g.ravel() for g in np.meshgrid(u, u, indexing="ij"))
    x = SIDE / 2 + np.cos(angle) * gu - np.sin(angle) * gv
    y = SIDE / 2 + np.sin(angle) * gu + np.cos(angle) * gv
    index = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.concatenate([np.c_[a, b, c], np.c_[a, c, d]])
    return np.c_[x, y, height(x, y)], faces


def fold(x, y):
    return 100.0 * np.sin(x / 300.0) * np.cos(y / 200.0)


def inclined_wave(x, y):
    return 0.02 * (x - SIDE / 2) + 40.0 * np.sin((x + 2.0 * y) / 700.0)


def polydata(vertices: np.ndarray, faces: np.ndarray) -> pv.PolyData:
    cells = np.c_[np.full(len(faces), 3), faces].ravel()
    return pv.PolyData(vertices, cells)


def line_length(lines: pv.PolyData) -> float:
    """Total length of the line cells of a PolyData."""
    if lines.n_cells == 0:
        return 0.0
    return float(lines.compute_cell_sizes(length=True, area=False, volume=False)["Length"].sum())


def polylines_length(polylines) -> float:
    total = 0.0
    for points, closed in polylines:
        if closed:
            points = np.vstack([points, points[:1]])
        total += float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
    return total


def _foldmesh(va, fa, vb, fb, tol):
    start = time.perf_counter()
    segments, _ = intersect_meshes(va, fa, vb, fb, tol=tol)
    middle = time.perf_counter()
    polylines = chain_segments(segments, tol=tol)
    end = time.perf_counter()
    return segments, polylines, middle - start, end - middle


def warm_up() -> float:
    """Seconds of the first call on tiny meshes: numba compilation, or loading it from the cache."""
    start = time.perf_counter()
    va, fa = grid_surface(50, fold)
    vb, fb = grid_surface(50, inclined_wave, angle=0.5)
    _foldmesh(va, fa, vb, fb, 1e-10 * SIDE)
    return time.perf_counter() - start


def compile_seconds() -> float:
    """Seconds of the first call in a fresh process with an empty numba cache: the JIT compile time."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        child = subprocess.run(
            [sys.executable, __file__, "--warm-up-only"], env=env, capture_output=True, text=True, check=True
        )
    return float(child.stdout.split()[-1])


def _best(function, repeat: int, seconds):
    """The result of the fastest of ``repeat`` calls of ``function``, ``seconds(result)`` being its time."""
    return min((function() for _ in range(max(1, repeat))), key=seconds)


def run(sizes=DEFAULT_SIZES, *, vtk: bool = True, repeat: int = 3, echo: bool = True) -> list[dict]:
    """Time both kernels on pairs of surfaces of ``sizes`` triangles each (best of ``repeat``).

    Returns one dict per size with the triangle counts, the seconds of
    foldmesh (intersection, chaining, both), of VTK, their ratio and the total
    intersection length each found; the first also carries ``compile_s`` (JIT
    compile in a fresh process) and ``warmup_s`` (first call here, which may
    load the compiled code from numba's cache).  With ``echo`` the table is
    printed.
    """
    compile_s, warmup_s = compile_seconds(), warm_up()
    rows = []
    for size in sizes:
        va, fa = grid_surface(size, fold)
        vb, fb = grid_surface(size, inclined_wave, angle=0.5)
        tol = 1e-10 * float(np.linalg.norm(np.ptp(np.vstack([va, vb]), axis=0)))
        segments, polylines, t_intersect, t_chain = _best(
            lambda: _foldmesh(va, fa, vb, fb, tol), repeat, lambda result: result[2] + result[3]
        )
        row = {
            "triangles": (len(fa), len(fb)),
            "foldmesh_intersect_s": t_intersect,
            "foldmesh_chain_s": t_chain,
            "foldmesh_s": t_intersect + t_chain,
            "segments": len(segments),
            "polylines": len(polylines),
            "length_foldmesh": polylines_length(polylines),
        }
        if vtk:
            lines, row["vtk_s"] = _best(lambda: _vtk(va, fa, vb, fb), repeat, lambda result: result[1])
            row["length_vtk"] = line_length(lines)
            row["ratio"] = row["vtk_s"] / row["foldmesh_s"]
        rows.append(row)
    if rows:
        rows[0].update(compile_s=compile_s, warmup_s=warmup_s)
    if echo:
        print(format_table(rows))
    return rows


def _vtk(va, fa, vb, fb):
    mesh_a, mesh_b = polydata(va, fa), polydata(vb, fb)
    start = time.perf_counter()
    lines, _, _ = mesh_a.intersection(mesh_b, split_first=False, split_second=False)
    return lines, time.perf_counter() - start


def format_table(rows: list[dict]) -> str:
    header = (
        f"{'triangles':>15} {'foldmesh s':>11} {'(isect+chain)':>15} {'VTK s':>9} {'VTK/foldmesh':>13} "
        f"{'length foldmesh':>17} {'length VTK':>17} {'rel. diff':>10} {'polylines':>9}"
    )
    lines = [header, "-" * len(header)]
    for row in rows:
        na, nb = row["triangles"]
        vtk_s, ratio, length_vtk = row.get("vtk_s", np.nan), row.get("ratio", np.nan), row.get("length_vtk", np.nan)
        diff = abs(row["length_foldmesh"] - length_vtk) / row["length_foldmesh"] if row["length_foldmesh"] else np.nan
        split = f"{row['foldmesh_intersect_s']:.3f}+{row['foldmesh_chain_s']:.3f}"
        lines.append(
            f"{f'{na}x{nb}':>15} {row['foldmesh_s']:>11.3f} {split:>15} {vtk_s:>9.2f} {ratio:>13.1f} "
            f"{row['length_foldmesh']:>17.6f} {length_vtk:>17.6f} {diff:>10.1e} {row['polylines']:>9d}"
        )
    if rows and "compile_s" in rows[0]:
        lines.append(
            f"numba JIT compile (first call, fresh process, empty cache): {rows[0]['compile_s']:.2f} s; "
            f"first call with the cache: {rows[0]['warmup_s']:.2f} s; timings are the best of repeated runs"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sizes", nargs="*", type=int, default=list(DEFAULT_SIZES), help="triangles per mesh")
    parser.add_argument("--no-vtk", action="store_true", help="time foldmesh only")
    parser.add_argument("--repeat", type=int, default=3, help="runs per timing, the best is kept")
    parser.add_argument("--warm-up-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.warm_up_only:
        print(f"{warm_up():.6f}")
        return 0
    run(args.sizes, vtk=not args.no_vtk, repeat=args.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
