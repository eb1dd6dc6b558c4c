"""The output folder of a run: mesh.vtu, surfaces.vtu (:mod:`foldmesh.io.vtu`), summary.json, the export formats.

All files of one run are first written into a hidden temporary folder next
to their destination and then renamed into place (:func:`staging_folder`,
:func:`move_into_place`), so a failed run leaves no partial output files;
the reports write their pages the same way.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import socket
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from foldmesh.errors import InputError
from foldmesh.io.ogs import surface_file_stems, write_boundary_meshes, write_well_meshes
from foldmesh.io.vtu import write_mesh_vtu, write_surfaces_vtu, write_wells_vtu

__all__ = ["write_result", "write_mesh_vtu", "write_surfaces_vtu", "write_wells_vtu", "EXPORTERS", "Export",
           "staging_folder", "move_into_place", "write_json", "check_output_folder", "clean_stale", "RUN_OUTPUTS",
           "STAGING_PREFIX"]


def write_result(result, outdir, *, formats=("vtu",)) -> list[Path]:
    """Write a :class:`~foldmesh.pipeline.MeshResult` into ``outdir`` atomically; returns the written paths.

    ``mesh.vtu``, ``surfaces.vtu`` and ``summary.json`` are always written;
    ``formats`` adds any of :data:`EXPORTERS` (``"exodus"`` -> ``mesh.exo``,
    ``"gmsh"`` -> ``mesh.msh``, ``"ogs"`` -> ``ogs/<surface>.vtu``, ``"stl"`` /
    ``"obj"`` -> ``surfaces/<surface>.stl`` / ``.obj``).  Everything is written
    into a hidden folder first and renamed into place only when all writers
    succeeded; the folders ``ogs/`` and ``surfaces/`` are replaced whole, and
    the outputs of formats not chosen this time (an older ``mesh.exo``,
    ``mesh.msh``, ``ogs/``, ``surfaces/``) are removed, so the folder never
    mixes two meshes.  ``summary.json`` lists the files, the time each format
    took and the file sizes (``export``).

    Raises
    ------
    InputError
        An unknown format; the message lists the choices.
    """
    chosen = _formats(formats)
    outdir = Path(outdir)
    with staging_folder(outdir) as staging:
        files, timings = [], {}
        job = Export(result)
        for name in chosen:
            start = time.perf_counter()
            files += [f for f in EXPORTERS[name](job, staging) if f not in files]
            timings[name] = round(time.perf_counter() - start, 4)
        summary = dict(result.summary)
        summary["files"] = files + ["summary.json"]
        summary["export"] = {"formats": list(chosen), "timings_s": timings,
                             "bytes": {f: (staging / f).stat().st_size for f in files}}
        write_json(staging / "summary.json", summary)
        return move_into_place(staging, outdir, summary["files"], stale=RUN_OUTPUTS)


def _formats(formats) -> list[str]:
    if isinstance(formats, str):
        formats = [formats]
    unknown = sorted(set(formats) - set(EXPORTERS))
    if unknown:
        raise InputError(f"export format(s) {unknown} are not available; choose from {list(EXPORTERS)} "
                         "(mesh.vtu, surfaces.vtu and summary.json are always written)")
    return ["vtu"] + [f for f in dict.fromkeys(formats) if f != "vtu"]


#: What each format writes at the top of the output folder; left-overs of an older run are removed.
_OUTPUTS = ("mesh.exo", "mesh.msh", "ogs", "surfaces", "wells.vtu")
#: Everything a foldmesh run may have written at the top of an output folder (mesh, report, compare): a new run
#: removes what of it it does not write, so the folder never describes two runs.
RUN_OUTPUTS = ("mesh.vtu", "surfaces.vtu", "summary.json", *_OUTPUTS, "report.html", "compare.json", "tetgen", "tetwild")
#: Prefix of the staging folders; one that belongs to no live process is removed by the next run.
STAGING_PREFIX = ".foldmesh-"
#: In a staging folder: who owns it (pid, process start time, host).
_OWNER = ".owner.json"
#: In a staging folder: the switch into place has begun (what moves, what goes); a dead run's switch is finished.
_JOURNAL = ".commit.json"
#: Seconds after which a staging folder without an owner file (its run died while creating it) is stale.
_UNOWNED_AGE = 60.0


def check_output_folder(outdir) -> Path:
    """``outdir`` as a Path, after checking that it is (or can become) a writable folder.

    Called before meshing, so that a bad ``-o`` fails at once rather than
    after the whole mesh was computed.

    Raises
    ------
    InputError
        ``outdir`` or a folder above it is a file, or the folder cannot be
        created or written.
    """
    outdir = Path(outdir)
    if outdir.exists() and not outdir.is_dir():
        raise InputError(f"output folder {str(outdir)!r} is an existing file, not a folder: name a folder "
                         "(it is created if missing)")
    parent = outdir
    while not parent.exists():
        parent = parent.parent if parent.parent != parent else None
        if parent is None:
            break
    if parent is not None and not parent.is_dir():
        raise InputError(f"output folder {str(outdir)!r} cannot be created: {str(parent)!r} is a file, not a "
                         "folder; choose another path")
    if parent is not None and not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"output folder {str(outdir)!r} cannot be written: no permission to write in "
                         f"{str(parent)!r}; choose another path")
    return outdir


@contextmanager
def staging_folder(outdir) -> Iterator[Path]:
    """A hidden temporary folder inside ``outdir`` (created if missing), removed on exit with what it still holds.

    Files are written into it and then renamed into place with
    :func:`move_into_place`, so a failed run leaves no partial output files.
    It records its owner (pid and process start time), so that the next run
    into ``outdir`` removes it if its run was killed (:func:`clean_stale`);
    a live run's staging folder is never touched.
    """
    outdir = check_output_folder(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    clean_stale(outdir)
    staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=outdir))
    try:
        _write_atomic(staging / _OWNER, json.dumps(_owner()))
        yield staging
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def move_into_place(staging: Path, outdir: Path, files: list[str], *, stale=()) -> list[Path]:
    """Rename what ``files`` names from ``staging`` into ``outdir``; returns the paths in ``outdir``.

    Parameters
    ----------
    staging : Path
        From :func:`staging_folder` on ``outdir``.
    outdir : Path
    files : list of str
        Relative names; ``"ogs/a.vtu"`` moves the whole folder ``ogs``, which
        replaces an older ``outdir/ogs`` whole (so a folder never mixes two
        runs), a single file is renamed over the old one.
    stale : sequence of str
        Top-level names of earlier outputs that are removed when this run
        does not write them.

    The switch holds an exclusive lock on ``outdir`` (two runs switch one
    after the other, never interleaved) and is journaled: if the process
    dies during it, the next run into ``outdir`` finishes it from the
    complete staging folder, so the folder ends holding one run's files.
    """
    outdir = Path(outdir)
    tops = list(dict.fromkeys(f.split("/", 1)[0] for f in files))
    gone = [name for name in stale if name not in tops]
    with _locked(outdir):
        _write_atomic(staging / _JOURNAL, json.dumps({"tops": tops, "stale": gone}))
        _switch(staging, outdir, tops, gone)
    return [outdir / f for f in files]


def _switch(staging: Path, outdir: Path, tops: list[str], gone: list[str]) -> None:
    """The renames of :func:`move_into_place`; repeatable (a name no longer in ``staging`` has moved already)."""
    for name in tops:
        if not (staging / name).exists():
            continue
        if (outdir / name).is_dir():
            # The old folder is left in staging and removed with it.
            os.replace(outdir / name, staging / f".old-{name}")
        os.replace(staging / name, outdir / name)
    for name in gone:
        if (outdir / name).exists() or (outdir / name).is_symlink():
            os.replace(outdir / name, staging / f".old-{name}")


def clean_stale(outdir) -> list[Path]:
    """Remove the staging folders in ``outdir`` whose run is dead; finish their switch if it had begun.

    A staging folder is stale when its owner process no longer runs (or is
    another process with the same pid: the start time differs), or when it
    has no owner file and is older than a minute.  Returns the removed folders.
    """
    outdir = Path(outdir)
    removed = []
    if not outdir.is_dir():
        return removed
    with _locked(outdir):
        for staging in sorted(outdir.glob(f"{STAGING_PREFIX}*")):
            if not staging.is_dir() or _alive(staging):
                continue
            journal = _read_json(staging / _JOURNAL)
            if journal is not None:
                _switch(staging, outdir, list(journal.get("tops", [])), list(journal.get("stale", [])))
            shutil.rmtree(staging, ignore_errors=True)
            removed.append(staging)
    return removed


@contextmanager
def _locked(outdir: Path):
    """An exclusive advisory lock on the folder itself (no lock file is left behind); none where unsupported."""
    try:
        import fcntl
    except ImportError:  # Windows: no advisory locks on folders
        yield
        return
    handle = os.open(outdir, os.O_RDONLY)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield
    finally:
        os.close(handle)  # closing releases the lock


def _owner() -> dict:
    return {"pid": os.getpid(), "start": _start_time(os.getpid()), "host": socket.gethostname()}


def _start_time(pid: int) -> str | None:
    """The process's start time in clock ticks since boot (Linux), which tells a reused pid apart."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]


def _alive(staging: Path) -> bool:
    """Whether the run that owns ``staging`` may still be running."""
    owner = _read_json(staging / _OWNER)
    if owner is None:
        try:
            return time.time() - staging.stat().st_mtime < _UNOWNED_AGE
        except OSError:
            return False
    if owner.get("host") != socket.gethostname():
        return True  # a run on another machine sharing the folder: not ours to judge
    pid = owner.get("pid")
    if not isinstance(pid, int):
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # exists, owned by someone else
    start = owner.get("start")
    return start is None or _start_time(pid) in (None, start)


def _read_json(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _write_atomic(path: Path, text: str) -> None:
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


def write_json(path, data) -> None:
    """``data`` as indented JSON; numpy scalars and arrays become numbers and lists, paths strings."""
    Path(path).write_text(json.dumps(data, indent=2, default=_json_default))


# --- exporters: each writes into the staging folder and returns the relative file names --------


class Export:
    """One result being exported: what the writers share, computed once."""

    def __init__(self, result):
        self.result = result
        self.material_names = {m["material_id"]: m["name"] for m in result.materials}

    @functools.cached_property
    def sides(self):
        """:class:`~foldmesh.io.sides.BulkSides` of the marked faces (OGS, Exodus and Gmsh use the same)."""
        from foldmesh.io.sides import bulk_sides

        r = self.result
        return bulk_sides(r.points, r.tets, r.faces, r.facet_markers, r.face_tets)


def export_vtu(job: Export, staging: Path) -> list[str]:
    """``mesh.vtu`` and ``surfaces.vtu``."""
    result = job.result
    write_mesh_vtu(staging / "mesh.vtu", result.points, result.tets, result.material_ids, job.material_names)
    write_surfaces_vtu(staging / "surfaces.vtu", result.points, result.faces, result.facet_markers,
                       result.face_tets, result.surface_names)
    segments = getattr(result, "well_segments", None) or {}
    if not segments:
        return ["mesh.vtu", "surfaces.vtu"]
    write_wells_vtu(staging / "wells.vtu", result.points, segments)
    return ["mesh.vtu", "surfaces.vtu", "wells.vtu"]


def export_exodus(job: Export, staging: Path) -> list[str]:
    """``mesh.exo``: element block per material, side set per surface, node set per well."""
    from foldmesh.io.exodus import write_exodus

    result, sides = job.result, job.sides
    side_sets = []
    for marker in np.unique(result.facet_markers):
        sel = result.facet_markers == marker
        side_sets.append((int(marker), result.surface_names.get(int(marker), f"surface_{int(marker)}"),
                          sides.bulk[sel], sides.exodus_sides[sel]))
    wells = getattr(result, "well_nodes", None) or {}
    node_sets = [(name, np.asarray(nodes, dtype=np.int64)) for name, nodes in wells.items()]
    write_exodus(staging / "mesh.exo", result.points, result.tets, result.material_ids, job.material_names,
                 side_sets, node_sets, title=f"foldmesh {result.summary.get('model', {}).get('name', '')}".strip())
    return ["mesh.exo"]


def export_gmsh(job: Export, staging: Path) -> list[str]:
    """``mesh.msh`` (Gmsh 4.1): physical groups per material (3D), surface (2D) and well (1D)."""
    from foldmesh.io.gmsh import write_gmsh

    result = job.result
    faces = job.sides.nodes  # wound outward from the bulk tetrahedron
    write_gmsh(staging / "mesh.msh", result.points, result.tets, result.material_ids, job.material_names,
               faces, result.facet_markers, result.surface_names,
               wells=getattr(result, "well_segments", None) or {})
    return ["mesh.msh"]


def export_ogs(job: Export, staging: Path) -> list[str]:
    """``ogs/<surface>.vtu``: boundary meshes with bulk node, element and face ids; ``ogs/wells/<well>.vtu``."""
    result = job.result
    paths = write_boundary_meshes(staging / "ogs", result.points, result.material_ids, result.facet_markers,
                                  job.sides, result.surface_names)
    wells = getattr(result, "well_segments", None) or {}
    well_paths = write_well_meshes(staging / "ogs" / "wells", result.points, result.tets, wells) if wells else []
    return [f"ogs/{p.name}" for p in paths] + [f"ogs/wells/{p.name}" for p in well_paths]


def _export_triangles(extension: str):
    def export(job: Export, staging: Path) -> list[str]:
        from foldmesh.io.extract import surface_triangles, write_triangles

        result = job.result
        (staging / "surfaces").mkdir(exist_ok=True)
        stems = surface_file_stems({int(m): result.surface_names.get(int(m), f"surface_{int(m)}")
                                    for m in np.unique(result.facet_markers)})
        faces = job.sides.nodes
        files = []
        for marker, stem in stems.items():
            vertices, triangles = surface_triangles(result.points, faces[result.facet_markers == marker])
            write_triangles(staging / "surfaces" / f"{stem}{extension}", vertices, triangles)
            files.append(f"surfaces/{stem}{extension}")
        return files

    export.__doc__ = f"``surfaces/<surface>{extension}``: each surface's triangles."
    return export


#: Export format -> writer(Export, staging_folder) -> relative file names.  "vtu" is always written.
EXPORTERS = {
    "vtu": export_vtu,
    "exodus": export_exodus,
    "gmsh": export_gmsh,
    "ogs": export_ogs,
    "stl": _export_triangles(".stl"),
    "obj": _export_triangles(".obj"),
}


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} to JSON")
