"""The ``foldmesh`` command line: ``demo`` and ``mesh`` subcommands.

Each subcommand has ``add_args(parser)`` and a handler; tests call
:func:`main` with an argument list.  Library errors become one line on
stderr and exit code 2; there is no traceback for bad input.
"""

from __future__ import annotations

import argparse
import logging
import sys
import tempfile
import time
from pathlib import Path

from foldmesh import __version__
from foldmesh.errors import FoldmeshError

__all__ = ["main"]


class _Reporter:
    """Prints one line per stage with its duration (rich if available and a terminal)."""

    def __init__(self, quiet: bool = False):
        from rich.console import Console

        self.console = Console(stderr=True, highlight=False)
        self.quiet = quiet
        self.current: tuple[str, float] | None = None
        self.status = None

    def __call__(self, stage: str, message: str) -> None:
        self.finish()
        self.current = (stage, time.perf_counter())
        if not self.quiet:
            if self.console.is_terminal:
                self.status = self.console.status(f"[bold]{stage}[/]: {message}")
                self.status.start()
            else:
                self.console.print(f"{stage}: {message}")

    def finish(self) -> None:
        if self.status is not None:
            self.status.stop()
            self.status = None
        if self.current and not self.quiet:
            stage, start = self.current
            self.console.print(f"  [green]done[/] {stage} in {time.perf_counter() - start:.2f} s")
        self.current = None


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    parser.add_argument("--refine-length", type=float, help="override the model's [mesh] refine_length")


def _run(model, args) -> int:
    from dataclasses import replace

    from foldmesh.pipeline import mesh

    if args.refine_length is not None:
        if not args.refine_length > 0:
            raise FoldmeshError(f"--refine-length {args.refine_length} must be a positive length")
        model = replace(model, mesh=replace(model.mesh, refine_length=args.refine_length))
    reporter = _Reporter(args.quiet)
    try:
        result = mesh(model, progress=reporter)
        reporter("write", f"writing {args.output}")
        written = result.write(args.output)
    finally:
        reporter.finish()
    if not args.quiet:
        _print_summary(reporter.console, result.summary, written)
    return 0


def _print_summary(console, summary: dict, written) -> None:
    from rich.table import Table

    counts = summary["counts"]
    console.print(f"[bold]{counts['tets']}[/] tetrahedra, {counts['points']} nodes, "
                  f"{counts['compartments']} compartments, {counts['faces']} marked faces")
    table = Table(title="materials")
    for column in ("id", "name", "tets", "volume"):
        table.add_column(column)
    for m in summary["materials"]:
        table.add_row(str(m["material_id"]), m["name"], str(m["tets"]), f"{m['volume']:.6g}")
    console.print(table)
    q = summary["quality"]
    console.print(f"radius-edge ratio max {q['radius_edge_ratio']['max']:.3g}, min dihedral "
                  f"{q['min_dihedral_deg']['min']:.3g} deg; stages: "
                  + ", ".join(f"{k} {v:.2f}s" for k, v in summary["timings_s"].items()))
    for w in summary["warnings"]:
        console.print(f"[yellow]warning[/]: {w}")
    for path in written:
        console.print(f"wrote {path}")


def add_mesh_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", type=Path, help="model file (TOML)")
    _add_common(parser)


def run_mesh(args) -> int:
    from foldmesh.model import load_model

    return _run(load_model(args.model), args)


def add_demo_args(parser: argparse.ArgumentParser) -> None:
    _add_common(parser)
    parser.add_argument("--points", type=int, default=1500, help="points per surface cloud (default 1500)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the generated clouds")


def run_demo(args) -> int:
    from foldmesh.datasets import demo_model, write_model
    from foldmesh.model import load_model

    model, _ = demo_model(points_per_surface=args.points, seed=args.seed)
    # The demo goes through the model file like a user's model does; its inputs
    # are kept in OUT/demo_model/ so that they can be edited and meshed again.
    source = write_model(model, args.output / "demo_model")
    return _run(load_model(source), args)


COMMANDS = {
    "mesh": (add_mesh_args, run_mesh, "mesh a model file"),
    "demo": (add_demo_args, run_demo, "mesh the embedded demo model (anticline cut by a fault)"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="foldmesh", description="Geological point clouds to tetrahedral meshes.")
    parser.add_argument("--version", action="version", version=f"foldmesh {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log every step")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (add_args, handler, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        add_args(p)
        p.set_defaults(handler=handler)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.handler(args)
    except FoldmeshError as exc:
        print(f"foldmesh: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
