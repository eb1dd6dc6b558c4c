"""Fuzz campaign: generated bad inputs, degenerate geometry, huge sizes and interrupted runs, each in a child process.

``python benchmarks/fuzz.py --cases 500`` (or ``./run.sh fuzz``) generates the
cases (seeded), runs each as ``foldmesh ...`` in its own process with a
timeout and a memory limit, and prints one table of outcomes per family:

- ``mesh``: exit 0 with ``mesh.vtu`` and ``summary.json`` written;
- ``error``: exit 2 with exactly one line ``foldmesh: error: ...`` on stderr and
  nothing left in the output folder;
- ``interrupted``: a run stopped by SIGINT: exit 130, one line, nothing left;
  or stopped by SIGKILL, after which the next run into the folder left it clean;
- ``crash``: killed by a signal it was not sent; ``hang``: past the timeout;
- ``traceback``: a Python traceback or an internal error (exit 3), or any other
  exit code; ``leftover``: staging folders or partial files left behind.

The campaign passes when crash, hang, traceback and leftover are all 0 (exit
code 0; else 1).  ``tests/test_fuzz.py`` runs a small sample of the same
cases in CI.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

BOX = (0.0, 0.0, -1000.0, 2000.0, 1500.0, 0.0)
OUTCOMES = ("mesh", "error", "interrupted", "crash", "hang", "traceback", "leftover")
FAILURES = ("crash", "hang", "traceback", "leftover")
#: Address-space limit of each case's process: a run that plans past its estimate fails instead of eating the machine.
MEMORY_LIMIT = 6 * 2**30
TIMEOUT = 240.0
#: Seconds: a run that exits 0 this soon after its signal had finished (the CLI checks for an interrupt after its
#: last output and exits 130 if one arrived before); one that runs on for longer ignored the signal.
FINISHING = 1.0


@dataclass
class Case:
    """One generated case: ``make(folder)`` writes its inputs and returns the foldmesh arguments."""

    family: str
    name: str
    make: object
    interrupt: tuple | None = None  # (signal, seconds after start)
    extra: dict = field(default_factory=dict)


# --- data ----------------------------------------------------------------------------------------------------


def horizon(rng, z=-500.0, n=300, noise=2.0, box=BOX, tilt=0.05):
    xy = rng.random((n, 2)) * [box[3] - box[0], box[4] - box[1]] + [box[0], box[1]]
    return np.column_stack([xy, z + tilt * (xy[:, 0] - box[0]) + rng.normal(0, noise, n)])


def fault(rng, x=1000.0, n=300, box=BOX):
    yz = rng.random((n, 2)) * [box[4] - box[1], box[5] - box[2]] + [box[1], box[2]]
    return np.column_stack([x + 0.3 * (yz[:, 1] - box[2]) + rng.normal(0, 1, n), yz])


def write_xyz(path: Path, points, *, header="x y z", delimiter=" "):
    np.savetxt(path, points, header=header, comments="", delimiter=delimiter)


def triangulated(rng, n=120, z=-500.0):
    from scipy.spatial import Delaunay

    pts = horizon(rng, z=z, n=n, noise=1.0)
    return pts, Delaunay(pts[:, :2]).simplices.astype(np.int64)


def write_surface_file(path: Path, rng, kind: str):
    """A valid surface file of ``kind`` (an extension) at ``path``."""
    import trimesh

    if kind in (".xyz", ".csv", ".txt"):
        write_xyz(path, horizon(rng), delimiter="," if kind == ".csv" else " ")
        return
    vertices, faces = triangulated(rng)
    if kind in (".ply", ".obj", ".stl"):
        mesh = trimesh.Trimesh(vertices, faces, process=False)
        encoding = {"encoding": str(rng.choice(["ascii", "binary"]))} if kind == ".ply" else {}
        data = mesh.export(file_type=kind[1:], **encoding)
        path.write_bytes(data.encode() if isinstance(data, str) else data)
    elif kind in (".vtp", ".vtk"):
        import pyvista as pv

        poly = pv.PolyData(vertices, np.column_stack([np.full(len(faces), 3), faces]).ravel())
        poly.save(str(path), binary=bool(rng.integers(2)))
    elif kind == ".ts":
        rows = ["GOCAD TSurf 1", "HEADER {", "name: h", "}", "TFACE"]
        rows += [f"VRTX {i + 1} {x} {y} {z}" for i, (x, y, z) in enumerate(vertices)]
        rows += [f"TRGL {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
        path.write_text("\n".join(rows + ["END"]) + "\n")


def corrupt(data: bytes, rng) -> bytes:
    """One random corruption: truncation, flipped bytes, a garbage line, NaN, a huge number, an empty file."""
    kind = rng.integers(7)
    if kind == 0:
        return data[: int(len(data) * rng.random())]
    if kind == 1:
        out = bytearray(data)
        for _ in range(int(rng.integers(1, 20))):
            out[int(rng.integers(len(out)))] = int(rng.integers(256))
        return bytes(out)
    lines = data.split(b"\n")
    k = int(rng.integers(len(lines)))
    if kind == 2:
        lines[k] = bytes(rng.integers(32, 127, int(rng.integers(1, 60))).astype(np.uint8))
    elif kind == 3:
        lines[k] = lines[k].replace(b"1", b"nan", 1).replace(b"2", b"inf", 1)
    elif kind == 4:
        lines[k] = lines[k] + b" 1e308 -1e308"
    elif kind == 5:
        return b""
    else:
        lines.insert(k, lines[k])
    return b"\n".join(lines)


def ply_header_case(rng, path: Path):
    """A PLY whose header lies: more vertices, a negative or huge count, a garbage format, the wrong byte order."""
    import trimesh

    vertices, faces = triangulated(rng)
    data = trimesh.exchange.ply.export_ply(trimesh.Trimesh(vertices, faces, process=False), encoding="binary")
    count = f"element vertex {len(vertices)}".encode()
    lie = rng.integers(5)
    if lie == 0:
        data = data.replace(count, f"element vertex {len(vertices) + 50}".encode())
    elif lie == 1:
        data = data.replace(count, b"element vertex -7")
    elif lie == 2:
        data = data.replace(count, b"element vertex 1000000000000")
    elif lie == 3:
        data = data.replace(b"format binary_little_endian 1.0", b"format \xff\xfe garbage 9")
    else:
        data = data.replace(b"binary_little_endian", b"binary_big_endian")
    path.write_bytes(data)


# --- models -----------------------------------------------------------------------------------------------


def model_text(surfaces, *, mesh="refine_length = 300.0", units=None, wells="", box=BOX, name="fuzz"):
    body = f'[model]\nname = "{name}"\n[domain]\nbox = {[float(v) for v in box]}\n[mesh]\n{mesh}\n'
    for surface in surfaces:
        body += "[[surface]]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in surface.items())
    body += wells
    if units is None:
        cx, cy = 0.5 * (box[0] + box[3]), 0.5 * (box[1] + box[4])
        units = [{"name": "deep", "material_id": 1, "seed": [cx, cy, box[2] + 0.1 * (box[5] - box[2])]}]
    for unit in units:
        body += "[[unit]]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in unit.items())
    return body


def simple_model(folder: Path, rng, *, points=None, mesh="refine_length = 300.0", units=None, wells="",
                 box=BOX, extra_surface=None) -> Path:
    write_xyz(folder / "top.xyz", horizon(rng, box=box) if points is None else points)
    surfaces = [{"name": "top", "source": "top.xyz", **(extra_surface or {})}]
    (folder / "model.toml").write_text(model_text(surfaces, mesh=mesh, units=units, wells=wells, box=box))
    return folder / "model.toml"


def mesh_args(model: Path, folder: Path) -> list[str]:
    return ["mesh", str(model), "-o", str(folder / "out"), "-q"]


# --- families: each returns a list of cases --------------------------------------------------------------------


def readers(rng, n):
    kinds = [".xyz", ".csv", ".txt", ".ply", ".obj", ".stl", ".vtp", ".vtk", ".ts"]
    cases = []
    for i in range(n):
        kind = kinds[i % len(kinds)]
        seed = int(rng.integers(2**31))

        def make(folder, kind=kind, seed=seed, i=i):
            r = np.random.default_rng(seed)
            path = folder / f"data{kind}"
            write_surface_file(path, r, kind)
            if i % 4:  # three in four corrupted, the rest as written
                path.write_bytes(corrupt(path.read_bytes(), r))
            if i % 3 == 0:
                (folder / "model.toml").write_text(model_text([{"name": "s", "source": path.name}]))
                return mesh_args(folder / "model.toml", folder)
            return ["info", str(path)]

        cases.append(Case("readers", f"{kind}#{i}", make))
    return cases


def ply_headers(rng, n):
    def make(folder, seed):
        ply_header_case(np.random.default_rng(seed), folder / "s.ply")
        (folder / "model.toml").write_text(model_text([{"name": "s", "source": "s.ply"}]))
        return mesh_args(folder / "model.toml", folder)

    return [Case("ply_header", f"ply#{i}", lambda f, s=int(rng.integers(2**31)): make(f, s)) for i in range(n)]


def nonfinite(rng, n):
    def make(folder, seed, what):
        r = np.random.default_rng(seed)
        pts = horizon(r)
        rows = r.integers(len(pts), size=int(r.integers(1, 5)))
        pts[rows, int(r.integers(3))] = [np.nan, np.inf, -np.inf][what % 3]
        return mesh_args(simple_model(folder, r, points=pts), folder)

    return [Case("nonfinite", f"nan#{i}", lambda f, s=int(rng.integers(2**31)), i=i: make(f, s, i)) for i in range(n)]


def duplicates(rng, n):
    def make(folder, seed, what):
        r = np.random.default_rng(seed)
        if what == 0:  # one point repeated
            pts = np.tile(horizon(r, n=1), (int(r.integers(3, 50)), 1))
        elif what == 1:  # two distinct points
            pts = np.repeat(horizon(r, n=2), int(r.integers(2, 20)), axis=0)
        elif what == 2:  # collinear
            t = r.random(int(r.integers(3, 100)))
            pts = np.column_stack([2000 * t, 1500 * t, -500 + 0 * t])
        elif what == 3:  # every row twice
            pts = np.repeat(horizon(r), 2, axis=0)
        else:  # same x, y twice with different z
            pts = horizon(r)
            pts = np.vstack([pts, pts + [0, 0, float(r.uniform(-5, 5))]])
        return mesh_args(simple_model(folder, r, points=pts), folder)

    return [Case("duplicates", f"dup#{i}", lambda f, s=int(rng.integers(2**31)), i=i: make(f, s, i % 5))
            for i in range(n)]


def geometry(rng, n):
    """Surfaces on, near or tangent to a domain face; coincident and crossing horizons; data outside the box."""
    def make(folder, seed, what):
        r = np.random.default_rng(seed)
        gap = float(10.0 ** r.uniform(-9, 1.5))
        if what == 0:  # a horizon on or just below the top or bottom face
            z = float(r.choice([-gap, -1000 + gap]))
            pts = horizon(r, z=z, noise=0.0, tilt=0.0)
        elif what == 1:  # a fault on or near an x face
            write_xyz(folder / "top.xyz", horizon(r))
            x = float(r.choice([gap, 2000 - gap]))
            write_xyz(folder / "f.xyz", np.column_stack([np.full(300, x), r.random((300, 2)) * [1500, 1000] - [0, 1000]]))
            (folder / "model.toml").write_text(model_text([{"name": "top", "source": "top.xyz"},
                                                           {"name": "f", "source": "f.xyz", "role": "fault"}]))
            return mesh_args(folder / "model.toml", folder)
        elif what == 2:  # a dome whose crest touches the top face tangentially
            xy = r.random((400, 2)) * [2000, 1500]
            pts = np.column_stack([xy, -((xy[:, 0] - 1000) ** 2 + (xy[:, 1] - 750) ** 2) / 2000.0 - gap * (gap > 1)])
        elif what == 3:  # two horizons at the same place, or nearly
            a = horizon(r, noise=0.0)
            write_xyz(folder / "top.xyz", a)
            write_xyz(folder / "b.xyz", a + [0, 0, gap * float(r.choice([0, 1]))])
            (folder / "model.toml").write_text(model_text([{"name": "top", "source": "top.xyz"},
                                                           {"name": "b", "source": "b.xyz"}]))
            return mesh_args(folder / "model.toml", folder)
        elif what == 4:  # crossing horizons
            write_xyz(folder / "top.xyz", horizon(r, tilt=0.2, z=-700))
            write_xyz(folder / "b.xyz", horizon(r, tilt=-0.2, z=-300))
            (folder / "model.toml").write_text(model_text([{"name": "top", "source": "top.xyz"},
                                                           {"name": "b", "source": "b.xyz"}]))
            return mesh_args(folder / "model.toml", folder)
        else:  # data outside the box, or spanning far past it
            pts = horizon(r) + [0, 0, float(r.choice([5000.0, -5000.0, 0.0]))]
            pts[:, :2] *= float(r.choice([1.0, 100.0]))
        return mesh_args(simple_model(folder, r, points=pts), folder)

    return [Case("geometry", f"geo#{i}", lambda f, s=int(rng.integers(2**31)), i=i: make(f, s, i % 6))
            for i in range(n)]


def scales(rng, n):
    """The simple model scaled (1e-6 .. 1e9) and moved (UTM and beyond), refine length scaled or not."""
    def make(folder, seed):
        r = np.random.default_rng(seed)
        scale = float(10.0 ** r.uniform(-6, 9))
        offset = np.array([5.5e5, 7.8e6, -1e4]) * float(r.choice([0, 1, 1e3]))
        box = tuple((np.array(BOX).reshape(2, 3) * scale + offset).ravel())
        pts = horizon(r) * scale + offset
        length = 300.0 * scale * float(r.choice([1.0, 1.0, 1e-3, 10.0]))
        cx, cy, cz = (np.array(box[:3]) + np.array(box[3:])) / 2
        units = [{"name": "deep", "material_id": 1, "seed": [float(cx), float(cy), float(box[2] + 0.1 * (box[5] - box[2]))]}]
        path = folder / "model.toml"
        write_xyz(folder / "top.xyz", pts)
        path.write_text(model_text([{"name": "top", "source": "top.xyz"}], mesh=f"refine_length = {float(length)!r}",
                                   units=units, box=box))
        return mesh_args(path, folder)

    return [Case("scales", f"scale#{i}", lambda f, s=int(rng.integers(2**31)): make(f, s)) for i in range(n)]


BAD_VALUES = [-1, 0, 1e-9, 1e-3, 1, 5, 1e4, 1e9, 1e300, "nan", "inf", "-inf", '"abc"', "true", "[]", "{}",
              2147483648, -2147483649, 10**18]


def values(rng, n):
    """A model with one key set to a random value (mesh options, surface and unit fields, seeds, names)."""
    keys = [("mesh", "refine_length"), ("mesh", "min_angle"), ("mesh", "max_radius_edge"), ("mesh", "max_volume"),
            ("mesh", "max_elements"), ("mesh", "mesher"), ("surface", "smoothing"), ("surface", "refine_length"),
            ("surface", "name"), ("surface", "role"), ("unit", "material_id"), ("unit", "name"), ("unit", "seed"),
            ("well", "refine_length"), ("mesh", "unknown_key"), ("surface", "boundary")]

    def make(folder, seed):
        r = np.random.default_rng(seed)
        table, key = keys[int(r.integers(len(keys)))]
        value = BAD_VALUES[int(r.integers(len(BAD_VALUES)))]
        if key == "name":
            value = r.choice(['""', '"   "', '"domain_top"', '"ok"'])
        if key == "seed":
            value = r.choice(["[1000, 750, 5000]", "[1000, 750, -500]", "[1, 2]", '"x"', "[1000, 750, -999.9]"])
        text = repr(value) if not isinstance(value, str) else value
        write_xyz(folder / "top.xyz", horizon(r))
        np.savetxt(folder / "w.csv", [[1000, 750, 0], [1100, 760, -500], [1200, 800, -1000]], delimiter=",",
                   header="x,y,z", comments="")
        tables = {"mesh": {"refine_length": "300.0"}, "surface": {"name": '"top"', "source": '"top.xyz"'},
                  "well": {"name": '"w"', "source": '"w.csv"'},
                  "unit": {"name": '"deep"', "material_id": "1", "seed": "[1000, 750, -900]"}}
        tables[table][key] = text
        body = f'[model]\nname = "v"\n[domain]\nbox = {list(BOX)}\n[mesh]\n'
        body += "".join(f"{k} = {v}\n" for k, v in tables["mesh"].items())
        for name in ("surface", "well", "unit"):
            body += f"[[{name}]]\n" + "".join(f"{k} = {v}\n" for k, v in tables[name].items())
        (folder / "model.toml").write_text(body)
        return mesh_args(folder / "model.toml", folder)

    return [Case("values", f"val#{i}", lambda f, s=int(rng.integers(2**31)): make(f, s)) for i in range(n)]


def seeds(rng, n):
    """Seeds on a surface, two units in one compartment, seeds outside the box."""
    def make(folder, seed, what):
        r = np.random.default_rng(seed)
        pts = horizon(r, noise=0.0, tilt=0.0)
        units = [{"name": "a", "material_id": 1, "seed": [1000, 750, -900]}]
        if what == 0:
            units.append({"name": "b", "material_id": 2, "seed": [500, 500, -800]})  # same compartment as a
        elif what == 1:
            units.append({"name": "b", "material_id": 2, "seed": [1000, 750, -500]})  # on the surface
        elif what == 2:
            units.append({"name": "b", "material_id": 2, "seed": [1000, 750, 10]})  # outside
        else:
            units.append({"name": "b", "material_id": 2, "seed": [1000, 750, -100]})  # valid
        return mesh_args(simple_model(folder, r, points=pts, units=units), folder)

    return [Case("seeds", f"seed#{i}", lambda f, s=int(rng.integers(2**31)), i=i: make(f, s, i % 4))
            for i in range(n)]


def sizes(rng, n):
    """Refine lengths and volumes that cannot finish: refused by the size estimate."""
    options = ["refine_length = 5.0", "refine_length = 2.0", "refine_length = 1e-3", "refine_length = 1e-9",
               "refine_length = 300.0\nmax_volume = 1e-3", "refine_length = 300.0\nmax_elements = 10",
               "refine_length = 0.5"]

    def make(folder, seed, what):
        r = np.random.default_rng(seed)
        wells = ""
        if what == len(options):  # a well with a tiny refine length
            np.savetxt(folder / "w.csv", [[1000, 750, 0], [1000, 750, -1000]], delimiter=",", header="x,y,z",
                       comments="")
            wells = '[[well]]\nname = "w"\nsource = "w.csv"\nrefine_length = 1e-3\n'
            return mesh_args(simple_model(folder, r, wells=wells), folder)
        return mesh_args(simple_model(folder, r, mesh=options[what]), folder)

    return [Case("sizes", f"size#{i}", lambda f, s=int(rng.integers(2**31)), i=i: make(f, s, i % (len(options) + 1)))
            for i in range(n)]


def outputs(rng, n):
    """-o naming an existing file, a path below a file; re-meshing over an older run with a report."""
    def make(folder, seed, what):
        r = np.random.default_rng(seed)
        model = simple_model(folder, r)
        if what == 0:
            (folder / "out").write_text("not a folder")
        elif what == 1:
            (folder / "file").write_text("x")
            return ["mesh", str(model), "-o", str(folder / "file" / "sub"), "-q"]
        else:  # an older run's report.html and a dead run's staging folder
            (folder / "out" / ".foldmesh-dead").mkdir(parents=True)
            (folder / "out" / ".foldmesh-dead" / ".owner.json").write_text(json.dumps({"pid": 2**22 + 7, "start": "1",
                                                                                        "host": os.uname()[1]}))
            (folder / "out" / "report.html").write_text("<html>old</html>")
        return mesh_args(model, folder)

    return [Case("outputs", f"out#{i}", lambda f, s=int(rng.integers(2**31)), i=i: make(f, s, i % 3))
            for i in range(n)]


def interrupts(rng, n):
    """A run stopped by SIGINT (Ctrl-C) or SIGKILL at a random moment; after a kill, the next run must clean up."""
    def make(folder, seed):
        r = np.random.default_rng(seed)
        return mesh_args(simple_model(folder, r, mesh="refine_length = 80.0"), folder)

    cases = []
    for i in range(n):
        sig = signal.SIGINT if i % 2 == 0 else signal.SIGKILL
        cases.append(Case("interrupt", f"int#{i}", lambda f, s=int(rng.integers(2**31)): make(f, s),
                          interrupt=(sig, float(rng.uniform(1.0, 9.0)))))
    return cases


FAMILIES = {"readers": (readers, 0.22), "ply_header": (ply_headers, 0.06), "nonfinite": (nonfinite, 0.05),
            "duplicates": (duplicates, 0.07), "geometry": (geometry, 0.16), "scales": (scales, 0.1),
            "values": (values, 0.14), "seeds": (seeds, 0.05), "sizes": (sizes, 0.05), "outputs": (outputs, 0.04),
            "interrupt": (interrupts, 0.06)}


def generate(count: int, seed: int = 0) -> list[Case]:
    """``count`` cases over all families (shares in :data:`FAMILIES`), deterministic for a seed."""
    rng = np.random.default_rng(seed)
    cases = []
    for name, (family, share) in FAMILIES.items():
        cases += family(rng, max(1, round(share * count)))
    return cases


# --- running ---------------------------------------------------------------------------------------------------


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    # A campaign started in the background (nohup, `cmd &`) inherits an ignored SIGINT: give the case the
    # disposition of a terminal's foreground job, so that the interrupt family really interrupts.
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    os.nice(5)


def _staging(folder: Path) -> list[Path]:
    return [p for p in folder.rglob(".foldmesh-*")]


def _foldmesh(argv, *, timeout):
    command = [sys.executable, "-m", "foldmesh.cli", *argv]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_limit_memory, start_new_session=True)


def classify(code: int | None, err: str, folder: Path, *, sent=None) -> str:
    """The outcome of one finished run (see the module docstring)."""
    lines = [line for line in err.strip().splitlines() if line.strip()]
    out = folder / "out"
    if code is None:
        return "hang"
    if "Traceback" in err or code == 3:
        return "traceback"
    if code < 0:
        return "interrupted" if sent is not None and -code == sent else "crash"
    if code == 130 and sent == signal.SIGINT:
        ok = len(lines) == 1 and lines[0] == "foldmesh: interrupted" and not _staging(folder)
        return "interrupted" if ok else "leftover"
    if code == 0:
        if _staging(folder):
            return "leftover"
        return "mesh" if (out / "mesh.vtu").exists() or "info" in err or not out.exists() else "traceback"
    if code == 2:
        one = len(lines) == 1 and lines[0].startswith("foldmesh: error:")
        if not one:
            return "traceback"
        left = [p for p in out.rglob("*")] if out.is_dir() else []
        return "leftover" if left or _staging(folder) else "error"
    return "traceback"


def run_case(case: Case, root: Path, *, timeout: float = TIMEOUT) -> dict:
    folder = Path(tempfile.mkdtemp(prefix=f"{case.family}-", dir=root))
    argv = case.make(folder)
    start = time.perf_counter()
    process = _foldmesh(argv, timeout=timeout)
    sent = None
    try:
        if case.interrupt:
            sent, delay = case.interrupt
            try:
                process.wait(timeout=delay)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, sent) if sent == signal.SIGINT else process.send_signal(sent)
                signalled = time.perf_counter()
            else:
                sent = None  # it had finished before the signal was due
        _, err = process.communicate(timeout=timeout)
        code = process.returncode
        if sent is not None and code == 0 and time.perf_counter() - signalled < FINISHING:
            sent = None  # the run had written and printed everything: the signal landed while Python shut down
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        code, err = None, ""
    outcome = classify(code, err, folder, sent=sent)
    if outcome == "mesh" and case.family == "outputs" and (folder / "out" / "report.html").exists():
        outcome = "leftover"  # the older run's report survived
    if case.interrupt and sent == signal.SIGKILL and outcome == "interrupted":
        # The next run into the folder must remove what the killed one left.
        again = _foldmesh(argv, timeout=timeout)
        _, err2 = again.communicate(timeout=timeout)
        outcome = "interrupted" if again.returncode in (0, 2) and not _staging(folder) else "leftover"
    elif case.interrupt and code == 0:
        outcome = "mesh" if sent is None else "traceback"  # finished before the signal, or ignored it
    seconds = time.perf_counter() - start
    result = {"family": case.family, "name": case.name, "outcome": outcome, "code": code, "seconds": seconds,
              "error": (err.strip().splitlines() or [""])[-1][:300]}
    if outcome not in FAILURES:
        shutil.rmtree(folder, ignore_errors=True)
    else:
        result["folder"] = str(folder)
    return result


def campaign(cases, *, jobs: int = 2, root: Path | None = None, progress=None) -> list[dict]:
    root = Path(root or tempfile.mkdtemp(prefix="foldmesh-fuzz-"))
    root.mkdir(parents=True, exist_ok=True)
    results = []
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        for result in pool.map(lambda c: run_case(c, root), cases):
            results.append(result)
            if progress:
                progress(result)
    return results


def table(results: list[dict]) -> str:
    families = list(dict.fromkeys(r["family"] for r in results))
    counts = {f: Counter(r["outcome"] for r in results if r["family"] == f) for f in families}
    header = "| family | cases | " + " | ".join(OUTCOMES) + " |"
    rows = [header, "|" + "---|" * (len(OUTCOMES) + 2)]
    for f in families + ["total"]:
        c = Counter(r["outcome"] for r in results) if f == "total" else counts[f]
        rows.append(f"| {f} | {sum(c.values())} | " + " | ".join(str(c.get(o, 0)) for o in OUTCOMES) + " |")
    return "\n".join(rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--root", type=Path, help="folder for the cases' files (kept for failures)")
    parser.add_argument("--json", type=Path, help="write every case's outcome here")
    parser.add_argument("--family", action="append", choices=sorted(FAMILIES), help="run only these families")
    args = parser.parse_args(argv)
    cases = [c for c in generate(args.cases, args.seed) if not args.family or c.family in args.family]
    start = time.perf_counter()

    done = Counter()

    def show(r):
        done["n"] += 1
        if done["n"] % 25 == 0:
            print(f"  {done['n']}/{len(cases)} cases, {time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
        if r["outcome"] in FAILURES:
            print(f"  {r['outcome'].upper()}: {r['family']} {r['name']} (code {r['code']}): {r['error']} "
                  f"[{r.get('folder')}]", file=sys.stderr, flush=True)

    results = campaign(cases, jobs=args.jobs, root=args.root, progress=show)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    print(f"\nfuzz campaign: {len(results)} cases, seed {args.seed}, {time.perf_counter() - start:.0f} s\n")
    print(table(results))
    failed = sum(r["outcome"] in FAILURES for r in results)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
