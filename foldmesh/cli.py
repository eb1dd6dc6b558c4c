"""The ``foldmesh`` command line: ``mesh``, ``batch``, ``demo``, ``compare``, ``report``, ``extract`` and ``info``.

Each subcommand has ``add_args(parser)`` and a handler; tests call
:func:`main` with an argument list.  Results (counts, tables, the paths
written, the command that opens the report) go to stdout; progress, warnings
and errors to stderr (``-q`` silences progress only).  Every failure is one
line on stderr and an exit code, never a raw traceback:

====  ==========================================================================
code  meaning
====  ==========================================================================
0     success
1     ``compare``: the meshers' per-material volumes disagree; ``batch``: some
      tasks failed (the others finished; ``batch.json`` has each one's error)
2     ``foldmesh: error: ...``: a :class:`~foldmesh.errors.FoldmeshError` (bad
      input, a model that cannot be meshed) or a file system error
3     ``foldmesh: internal error: ...``: a bug; the traceback is written to a
      file in the system's temporary folder, whose path the line names
130   ``foldmesh: interrupted`` (Ctrl-C)
====  ==========================================================================
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
import threading
import time
import traceback
from pathlib import Path

from foldmesh import __version__
from foldmesh.errors import FoldmeshError, InputError

__all__ = ["main"]

#: Exit codes (see the module docstring).
EXIT_ERROR, EXIT_INTERNAL, EXIT_INTERRUPTED = 2, 3, 130


class _Reporter:
    """Progress on stderr, one line per stage with its duration (a spinner on a terminal); results on stdout."""

    def __init__(self, quiet: bool = False):
        from rich.console import Console

        # soft_wrap: a long line is left to the terminal, never broken mid-phrase at a guessed width.
        self.console = Console(stderr=True, highlight=False, soft_wrap=True)
        self.out = Console(file=sys.stdout, highlight=False, soft_wrap=True)
        self.quiet = quiet
        self.current: tuple[str, float] | None = None
        self.status = None

    def __call__(self, stage: str, message: str) -> None:
        if self.current and self.current[0] == stage:
            self.note(message)
            return
        self.finish()
        self.current = (stage, time.perf_counter())
        if not self.quiet:
            if self.console.is_terminal:
                self.status = self.console.status(f"[bold]{stage}[/]: {message}")
                self.status.start()
            else:
                self.console.print(f"{stage}: {message}")

    def note(self, message: str) -> None:
        """News from inside the current stage (e.g. TetGen's phase): the spinner's text, or an indented line."""
        if self.quiet:
            return
        stage = self.current[0]
        if self.status is not None:
            self.status.update(f"[bold]{stage}[/]: {message}")
        else:
            self.console.print(f"  {message}")

    def __enter__(self) -> "_Reporter":
        return self

    def __exit__(self, kind, value, tb) -> None:
        self.finish(done=kind is None)

    def finish(self, *, done: bool = True) -> None:
        """Close the current stage; ``done=False`` (it failed) stops the spinner without a "done" line."""
        if self.status is not None:
            self.status.stop()
            self.status = None
        if self.current and done and not self.quiet:
            stage, start = self.current
            self.console.print(f"  [green]done[/] {stage} in {time.perf_counter() - start:.2f} s")
        self.current = None


def _add_common(parser: argparse.ArgumentParser, *, output_required: bool = True) -> None:
    from foldmesh.model import MESHERS, OPTIMIZERS

    parser.add_argument("-o", "--output", type=Path, required=output_required, help="output folder")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    parser.add_argument("--refine-length", type=float, help="override the model's [mesh] refine_length")
    parser.add_argument("--mesher", choices=MESHERS, help="override the model's [mesh] mesher")
    parser.add_argument("--max-elements", type=int, metavar="N",
                        help="override the model's [mesh] max_elements: the largest estimated mesh (tetrahedra + "
                             "surface triangles + well nodes) a run may start")
    parser.add_argument("--optimize", choices=OPTIMIZERS, help="override the model's [mesh] optimize")
    parser.add_argument("--radius-edge-bound", type=float, metavar="R",
                        help="override the model's [mesh] radius_edge_bound: the largest radius-edge ratio the final "
                             "mesh must meet (default max(2, max_radius_edge))")
    parser.add_argument("--format", action="append", metavar="FMT",
                        help="export format(s), repeatable or comma-separated, overriding [export] formats: "
                             "exodus, gmsh, ogs, stl, obj (mesh.vtu, surfaces.vtu and summary.json always)")


def _overridden(model, args):
    """The model with the command line's overrides; the model's own validation checks them."""
    from dataclasses import replace

    options = {}
    if args.refine_length is not None:
        options["refine_length"] = args.refine_length
    if getattr(args, "mesher", None):
        options["mesher"] = args.mesher
    if getattr(args, "max_elements", None) is not None:
        options["max_elements"] = args.max_elements
    if getattr(args, "optimize", None):
        options["optimize"] = args.optimize
    if getattr(args, "radius_edge_bound", None) is not None:
        options["radius_edge_bound"] = args.radius_edge_bound
    if options:
        model = replace(model, mesh=replace(model.mesh, **options))
    if getattr(args, "format", None):
        model = replace(model, export=_formats(args))
    return model


def _run(model, args) -> int:
    from foldmesh.io.output import check_output_folder
    from foldmesh.pipeline import mesh

    model = _overridden(model, args)
    check_output_folder(args.output)  # before minutes of meshing, not after
    with _Reporter(args.quiet) as reporter:
        result = mesh(model, progress=reporter)
        _INTERRUPTS.check()  # an interrupt that a library swallowed still stops the run before it writes
        reporter("write", f"writing {args.output}")
        written = result.write(args.output, formats=model.export)
    _print_summary(reporter, result.summary, written, args.output)
    return 0


def bound_warnings(summary: dict) -> list[str]:
    """One line per quality bound of ``[mesh]`` that the mesh misses (summary.json ``quality.bounds_met``)."""
    bounds = summary.get("quality", {}).get("bounds_met", {})
    lines = []
    for key, what, relation in (("min_dihedral_deg", "min dihedral angle", "below"),
                                ("max_radius_edge", "max radius-edge ratio", "above")):
        b = bounds.get(key)
        if b and not b["met"]:
            lines.append(f"{what} bound {b['bound']:g} missed: worst {b['worst']:.3g}, {b['beyond']} tetrahedra "
                         f"{relation} it (summary.json quality.bounds_met)")
    return lines


def _print_summary(reporter: _Reporter, summary: dict, written, outdir: Path) -> None:
    """The run's results on stdout, its warnings on stderr; ends with the paths and how to see the report."""
    from rich.table import Table

    out = reporter.out
    counts = summary["counts"]
    out.print(f"[bold]{counts['tets']}[/] tetrahedra, {counts['points']} nodes, "
              f"{counts['compartments']} compartments, {counts['faces']} marked faces")
    table = Table(title="materials")
    for column in ("id", "name", "tets", "volume (m³)"):
        table.add_column(column)
    for m in summary["materials"]:
        table.add_row(str(m["material_id"]), m["name"], str(m["tets"]), f"{m['volume']:.6g}")
    out.print(table)
    q = summary["quality"]
    out.print(f"radius-edge ratio max {q['radius_edge_ratio']['max']:.3g}, min dihedral "
              f"{q['min_dihedral_deg']['min']:.3g}°; stages: "
              + ", ".join(f"{k} {v:.2f} s" for k, v in summary["timings_s"].items()))
    for w in summary["warnings"] + bound_warnings(summary):
        reporter.console.print(f"[yellow]warning[/]: {w}")
        _PRINTED_WARNINGS.add(w)
    _print_written(out, written, outdir)


def _print_written(out, written, outdir: Path) -> None:
    """The paths written, then the commands that show the mesh (one line each, never wrapped)."""
    for path in written:
        out.print(f"wrote {path}", markup=False)
    out.print(f"report: foldmesh report {outdir}   (or `foldmesh view {outdir}` to write and open it)",
              markup=False)


def add_mesh_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", type=Path, help="model file (TOML)")
    _add_common(parser)


def run_mesh(args) -> int:
    from foldmesh.model import load_model

    return _run(load_model(args.model), args)


def add_batch_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("models", type=Path, nargs="+", metavar="MODEL", help="model files (TOML)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="output root: OUT/<task>/, OUT/batch.json")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (tcp://host:port); "
                                                               "default: a local cluster for this batch")
    parser.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster "
                                                                 "(default: the number of cores)")
    parser.add_argument("--sweep", action="append", default=[], metavar="mesh.KEY=V1,V2",
                        help="run every model with each value of a [mesh] key (repeatable: all combinations)")
    parser.add_argument("--realizations", type=int, default=0, metavar="N",
                        help="N realizations of each model: surfaces with depth_sigma are perturbed")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the realizations")


def run_batch(args) -> int:
    """Run every task on Dask; exit code 1 when some failed."""
    from foldmesh.batch import BATCH_FILE, parse_sweep, plan_tasks
    from foldmesh.batch import run_batch as run

    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers {args.workers}: must be at least 1")
    if args.scheduler and args.workers is not None:
        raise InputError("--workers applies to the local cluster only; with --scheduler start the workers yourself "
                         "(`dask worker ADDRESS`)")
    if args.seed < 0:
        raise InputError(f"--seed {args.seed}: must be an integer >= 0")
    tasks = plan_tasks(args.models, sweeps=[parse_sweep(s) for s in args.sweep], realizations=args.realizations,
                       seed=args.seed)
    import distributed  # noqa: F401  (sets up its loggers on import: quieten them, or -v shows them)

    logging.getLogger("distributed").setLevel(logging.INFO if args.verbose else logging.ERROR)
    with _BatchProgress(len(tasks), args.quiet) as progress:
        data = run(tasks, args.output, scheduler=args.scheduler, workers=args.workers, progress=progress)
    counts = data["counts"]
    progress.out.print(f"{counts['ok']} meshed, {counts['skipped']} already done, {counts['error']} failed "
                       f"in {data['seconds']:.1f} s on {data['workers']} worker(s); wrote {args.output / BATCH_FILE}")
    if counts["error"]:
        print(f"foldmesh: {counts['error']} of {len(tasks)} tasks failed; see {args.output / BATCH_FILE}",
              file=sys.stderr)
        return 1
    return 0


class _BatchProgress:
    """A progress bar over the tasks and one line per failed task (stderr, rich); ``out``: the results (stdout)."""

    def __init__(self, total: int, quiet: bool):
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self.console = Console(stderr=True, highlight=False, soft_wrap=True)
        self.out = Console(file=sys.stdout, highlight=False, soft_wrap=True)
        self.quiet = quiet
        self.bar = Progress(TextColumn("batch"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                            TextColumn("{task.description}"), console=self.console, disable=quiet)
        self.task = self.bar.add_task("", total=total)

    def __enter__(self) -> "_BatchProgress":
        self.bar.start()
        return self

    def __exit__(self, *exc) -> None:
        self.bar.stop()

    def __call__(self, record: dict, done: int, total: int) -> None:
        self.bar.update(self.task, completed=done, description=f"{record['name']}: {record['status']}")
        if self.quiet:
            return
        if record["status"] == "error":
            self.console.print(f"[red]error[/] {record['name']}: {record['error']}")
        elif not self.console.is_terminal:
            self.console.print(f"[{done}/{total}] {record['name']}: {record['status']} in {record['seconds']:.1f} s"
                               f", {record['tets']} tets ({record['worker']})")


def add_demo_args(parser: argparse.ArgumentParser) -> None:
    _add_common(parser, output_required=False)
    parser.add_argument("name", nargs="?", default="anticline_fault", help="which demo (see --list)")
    parser.add_argument("--list", action="store_true", help="list the demos and exit")
    parser.add_argument("--points", type=int, help="points per surface cloud, for demos made of random clouds")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the generated clouds")


def run_demo(args) -> int:
    import inspect

    from foldmesh.datasets import DEMOS, write_model
    from foldmesh.model import load_model

    if args.list:
        for name, (description, _) in DEMOS.items():
            print(f"{name:16s} {description}")
        return 0
    if args.name not in DEMOS:
        raise InputError(f"unknown demo {args.name!r}; choose one of {sorted(DEMOS)} (foldmesh demo --list)")
    if args.output is None:
        raise InputError("foldmesh demo needs an output folder: -o OUT")
    if getattr(args, "format", None):
        _formats(args)  # fail on a bad --format before writing the demo's inputs
    make = DEMOS[args.name][1]
    kwargs = {"seed": args.seed}
    if args.points is not None:
        if "points_per_surface" not in inspect.signature(make).parameters:
            raise InputError(f"demo {args.name!r} is not made of random clouds; --points does not apply")
        kwargs["points_per_surface"] = args.points
    model, _ = make(**kwargs)
    # The demo goes through the model file like a user's model does; its inputs
    # are kept in OUT/demo_model/ so that they can be edited and meshed again.
    source = write_model(model, args.output / "demo_model")
    return _run(load_model(source), args)


def _formats(args) -> tuple[str, ...]:
    """The ``--format`` values (repeatable, comma-separated), in order, checked against the model's formats."""
    from foldmesh.model import export_formats

    return export_formats([f.strip() for item in args.format for f in item.split(",") if f.strip()], label="--format")


def add_extract_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", type=Path, help="output folder of `foldmesh mesh` (holds surfaces.vtu)")
    parser.add_argument("--surface", required=True, help="name of the surface (as in the model file)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="file to write: .stl, .obj or .vtp")


def run_extract(args) -> int:
    from foldmesh.io.extract import extract_surface

    path, count = extract_surface(args.folder, args.surface, args.output)
    print(f"wrote {count} triangles of {args.surface!r} to {path}")
    return 0


def add_info_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", type=Path, help="a surface (.ts .ply .obj .vtp .xyz ...) or well (.pl .csv) file")


def run_info(args) -> int:
    from foldmesh.report.describe import describe_file, format_description

    print("\n".join(format_description(describe_file(args.file))))
    return 0


def add_compare_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", type=Path, help="model file (TOML)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    parser.add_argument("--refine-length", type=float, help="override the model's [mesh] refine_length")
    parser.add_argument("--max-elements", type=int, metavar="N", help="override the model's [mesh] max_elements")


def run_compare(args) -> int:
    """Mesh with TetGen and TetWild; exit code 1 when per-material volumes disagree."""
    from foldmesh.model import load_model
    from foldmesh.pipeline import compare
    from foldmesh.report import VOLUME_TOLERANCE, write_comparison

    from foldmesh.io.output import check_output_folder

    model = _overridden(load_model(args.model), args)
    check_output_folder(args.output)
    with _Reporter(args.quiet) as reporter:
        comparison = compare(model, progress=reporter)
        written = write_comparison(comparison, args.output, progress=reporter)
    data = comparison.data
    out = reporter.out
    for m in data["materials"]:
        out.print(f"{m['name']:>16s}: TetGen {m['tetgen_volume']:.6g} m³  TetWild {m['tetwild_volume']:.6g} m³  "
                  f"({100 * m['relative_difference']:+.4f} %)", markup=False)
    for path in written:
        out.print(f"wrote {path}", markup=False)
    if not comparison.agree:
        print(f"foldmesh: per-material volumes of TetGen and TetWild differ by up to "
              f"{100 * data['max_relative_volume_difference']:.3g} % (more than {100 * VOLUME_TOLERANCE:g} %); "
              f"see {args.output / 'report.html'}", file=sys.stderr)
        return 1
    return 0


def add_report_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", type=Path, help="output folder of `foldmesh mesh` (mesh.vtu, surfaces.vtu, "
                                                  "summary.json)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")


def run_report(args) -> int:
    from foldmesh.report import write_report

    with _Reporter(args.quiet) as reporter:
        path = write_report(args.folder, progress=reporter)
    reporter.out.print(f"wrote {path}", markup=False)
    return 0


def add_view_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", type=Path, help="output folder of `foldmesh mesh` or `foldmesh compare`")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    parser.add_argument("--no-open", action="store_true", help="only write report.html, do not open a browser")


def run_view(args) -> int:
    """Write ``report.html`` when it is missing or older than the mesh, then open it in the web browser."""
    import webbrowser

    from foldmesh.report import write_report

    page = args.folder / "report.html"
    sources = [args.folder / n for n in ("summary.json", "compare.json") if (args.folder / n).is_file()]
    stale = not page.is_file() or any(p.stat().st_mtime > page.stat().st_mtime for p in sources)
    if stale and not (args.folder / "compare.json").is_file():
        with _Reporter(args.quiet) as reporter:
            page = write_report(args.folder, progress=reporter)
    elif not page.is_file():
        raise InputError(f"{args.folder}: report.html not found; run foldmesh compare again to write it")
    out = _Reporter(quiet=True).out
    if args.no_open or not webbrowser.open(page.resolve().as_uri()):
        out.print(f"open {page.resolve().as_uri()} in a web browser (it needs no server and no network)",
                  markup=False)
    else:
        out.print(f"opened {page}", markup=False)
    return 0


COMMANDS = {
    "mesh": (add_mesh_args, run_mesh, "mesh a model file"),
    "batch": (add_batch_args, run_batch, "mesh many models (files x --sweep x --realizations) on Dask: "
                                         "OUT/<task>/ each, OUT/batch.json"),
    "compare": (add_compare_args, run_compare, "mesh a model with TetGen and with TetWild and compare them "
                                               "(OUT/report.html, OUT/compare.json)"),
    "report": (add_report_args, run_report, "write OUT/report.html for the mesh in a `foldmesh mesh` output folder"),
    "view": (add_view_args, run_view, "write OUT/report.html if needed and open it in the web browser "
                                      "(the interactive 3D view works offline)"),
    "extract": (add_extract_args, run_extract, "write one surface's triangles of a meshed model as STL/OBJ/VTP"),
    "info": (add_info_args, run_info, "print what a data file holds: points, triangles, boundary loops, "
                                      "bounding box, planarity"),
    "demo": (add_demo_args, run_demo, "mesh an embedded demo model (default: an anticline cut by a fault)"),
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


def _write_traceback(exc: BaseException, argv) -> str:
    """Write the traceback of ``exc`` to a new file in the temporary folder; say where (or why not)."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    try:
        handle, path = tempfile.mkstemp(prefix=f"foldmesh-traceback-{stamp}-", suffix=".txt")
        with os.fdopen(handle, "w", encoding="utf-8") as file:
            file.write(f"foldmesh {__version__}, Python {sys.version.split()[0]} on {sys.platform}\n")
            file.write(f"command: foldmesh {' '.join(map(str, sys.argv[1:] if argv is None else argv))}\n\n")
            file.write("".join(traceback.format_exception(exc)))
    except OSError as error:
        return f"traceback not written: {_one_line(error)}"
    return f"traceback written to {path}"


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


#: Warnings a command printed as ``warning: ...`` lines (from summary.json); the held log records repeat them.
_PRINTED_WARNINGS: set[str] = set()


class _HeldWarnings(logging.Handler):
    """Holds the library's warnings until the command ends: printed when it succeeds, dropped when it fails.

    A failed run prints one line, its error; a warning logged on the way
    there (e.g. by a stage that ran before the one that failed) would be a
    second line describing a run that produced nothing.
    """

    def __init__(self):
        super().__init__(level=logging.WARNING)
        self.records: list[logging.LogRecord] = []
        self.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)

    def print_held(self) -> None:
        """Print the held warnings, except those the command printed itself (the summary's ``warning:`` lines)."""
        for record in self.records:
            if record.getMessage() not in _PRINTED_WARNINGS:
                print(self.format(record), file=sys.stderr)
        self.records.clear()


class _Interrupts:
    """Remembers that Ctrl-C (SIGINT) or SIGTERM arrived, and raises KeyboardInterrupt for both.

    An interrupt that lands inside an import (numpy, numba, ...) surfaces as
    some other exception (``ImportError: initialization failed``); the flag
    tells it apart from a bug.
    """

    def __init__(self):
        self.seen = False

    def __call__(self, number, frame):
        self.seen = True
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise KeyboardInterrupt if an interrupt arrived, even if the code it interrupted swallowed it."""
        if self.seen:
            raise KeyboardInterrupt

    def install(self) -> None:
        import signal

        if threading.current_thread() is not threading.main_thread():
            return  # signals can only be handled in the main thread
        for number in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(number) in (signal.default_int_handler, signal.SIG_DFL):
                signal.signal(number, self)


_INTERRUPTS = _Interrupts()


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (see the module docstring)."""
    _INTERRUPTS.seen = False
    _PRINTED_WARNINGS.clear()
    _INTERRUPTS.install()
    args = build_parser().parse_args(argv)
    held = None
    # Python warnings of the libraries (numpy casts on a garbled file, ...) go the same way as foldmesh's own.
    loggers = [logging.getLogger("foldmesh"), logging.getLogger("py.warnings")]
    logging.captureWarnings(True)
    if args.verbose:
        logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    else:
        held = _HeldWarnings()
        for logger in loggers:
            logger.addHandler(held)
            logger.propagate = False
    try:
        code = _handle(args, argv)
        if held is not None and code in (0, 1):
            held.print_held()
        return code
    finally:
        logging.captureWarnings(False)
        if held is not None:
            for logger in loggers:
                logger.removeHandler(held)
                logger.propagate = True


def _handle(args, argv) -> int:
    """The subcommand's exit code, with every error turned into one line (see the module docstring)."""
    try:
        code = args.handler(args)
        _INTERRUPTS.check()
        return code
    except FoldmeshError as exc:
        if _INTERRUPTS.seen:  # e.g. a forked child interrupted too, and its failure arrived first
            print("foldmesh: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        print(f"foldmesh: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("foldmesh: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:
        # The file system refused (permissions, disk full, a folder where a file was expected): not a bug.
        print(f"foldmesh: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_ERROR
    except Exception as exc:  # noqa: BLE001 - the one place that turns a bug into a report instead of a traceback
        if _INTERRUPTS.seen:
            print("foldmesh: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        written = _write_traceback(exc, argv)
        what = ": ".join(filter(None, [type(exc).__name__, _one_line(exc)]))
        print(f"foldmesh: internal error: {what} ({written}; please report it)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
