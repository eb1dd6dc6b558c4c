"""GOCAD ASCII objects: triangulated surfaces (TSurf, ``.ts``) and lines (PLine, ``.pl``).

A GOCAD file holds one or more objects, each from a ``GOCAD <type> <version>``
line to an ``END`` line.  Of each object this reader uses

* ``VRTX id x y z`` and ``PVRTX id x y z p...`` (vertices, with the values of
  the ``PROPERTIES`` named in the object, ``ESIZES`` columns each,
  ``NO_DATA_VALUES`` read as NaN);
* ``ATOM id ref`` / ``PATOM id ref ...``: a second id of an existing vertex.
  GOCAD uses them where two ``TFACE`` (or ``ILINE``) parts share a border;
  here they resolve to the same vertex, so the parts are joined along it;
* ``TRGL i j k`` (TSurf) and ``SEG i j`` (PLine), by vertex id;
* ``TFACE`` / ``ILINE``: start of a part (recorded per triangle or segment);
* ``ZPOSITIVE Depth``: z counts downwards, so z is negated (foldmesh's z is
  up).  ``ZPOSITIVE Elevation`` (the default) keeps z.  The ``kind`` inside
  ``PROPERTY_CLASS_HEADER Z`` is not used: GOCAD itself goes by ``ZPOSITIVE``.

``BSTONE`` and ``BORDER`` lines (corner and border vertices that GOCAD can
recompute from the triangles), headers, coordinate-system blocks, property
class headers and any other keyword are skipped.

Several objects in one file (a modeller's export of several faults, for
instance) are read by :func:`read` as **one** surface: the vertices of all
TSurf objects in file order, their triangles renumbered, other object types
ignored.  To treat them separately, :func:`read_objects` returns every
object with its name from its ``HEADER``; each can be passed to a model as
``SurfaceSpec(name, data=obj.surface())``.

Parsing is vectorised as in :mod:`foldmesh.io.obj`: the rows of each
keyword are collected by one regular expression and converted by
``numpy.loadtxt``; only an error is looked up line by line, so that the
message names the file, the line and its text.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from foldmesh.datatypes import Polyline, TriSurface
from foldmesh.errors import InputError
from foldmesh.io.registry import (
    MIN_POLYLINE_POINTS,
    as_surface,
    check_count,
    check_file,
    default_name,
    is_number,
    read_text,
    register_format,
)

__all__ = ["GocadObject", "read", "read_objects", "read_polyline", "read_lines"]

logger = logging.getLogger(__name__)

SURFACE_EXTENSIONS = (".ts",)
LINE_EXTENSIONS = (".pl",)

_START = re.compile(r"^[ \t]*GOCAD[ \t]+(\S+)[^\n]*$", re.MULTILINE)
_END = re.compile(r"^[ \t]*END[ \t]*$", re.MULTILINE)
_ROW = re.compile(r"^[ \t]*(VRTX|PVRTX|ATOM|PATOM|TRGL|SEG|TFACE|ILINE)\b[ \t]*([^\n]*)", re.MULTILINE)
_HEADER = re.compile(r"^[ \t]*HEADER[ \t]*\{([^}]*)\}", re.MULTILINE)
_HEADER_NAME = re.compile(r"^[ \t]*name[ \t]*:[ \t]*(.*?)[ \t]*$", re.MULTILINE)
_KEYWORD_LINE = {key: re.compile(rf"^[ \t]*{key}[ \t]+([^\n]*?)[ \t]*$", re.MULTILINE)
                 for key in ("ZPOSITIVE", "PROPERTIES", "ESIZES", "NO_DATA_VALUES")}

_VERTEX_KEYS = ("VRTX", "PVRTX")
_ATOM_KEYS = ("ATOM", "PATOM")


@dataclass(frozen=True)
class GocadObject:
    """One object of a GOCAD ASCII file.

    Parameters
    ----------
    kind : str
        The object type of its ``GOCAD`` line: ``TSurf``, ``PLine``, ...
    name : str
        ``name`` from its ``HEADER`` block (the file stem and a number if none).
    vertices : (n, 3) float
        One row per ``VRTX`` / ``PVRTX`` line, in file order; z up.
    faces : (m, 3) int
        Triangles (``TRGL``) as 0-based rows of ``vertices``; empty for lines.
    segments : (s, 2) int
        Line segments (``SEG``, or consecutive vertices of each ``ILINE`` part
        when a file has no ``SEG``); empty for surfaces.
    parts : (m,) or (s,) int
        Index of the ``TFACE`` / ``ILINE`` part of each triangle or segment.
    properties : dict
        Property name -> (n,) float (or (n, esize) for vector properties);
        NaN where a vertex has no value.
    zpositive : str
        ``"Elevation"`` or ``"Depth"`` as stored (z is already flipped for Depth).
    line : int
        1-based line of its ``GOCAD`` line in the file.
    """

    kind: str
    name: str
    vertices: np.ndarray
    faces: np.ndarray
    segments: np.ndarray
    parts: np.ndarray
    properties: dict = field(default_factory=dict)
    zpositive: str = "Elevation"
    line: int = 1

    def surface(self, name: str | None = None) -> TriSurface:
        """The object as a :class:`~foldmesh.datatypes.TriSurface` (TSurf objects)."""
        return TriSurface(self.vertices, self.faces, name=self.name if name is None else name)


# --------------------------------------------------------------------------- objects


@dataclass(frozen=True)
class _Block:
    """Text of one object and where it sits in the file."""

    kind: str
    text: str
    first_line: int  # 1-based line of the GOCAD line
    index: int  # position among the file's objects


def _blocks(text: str, file: Path) -> list[_Block]:
    starts = list(_START.finditer(text))
    if not starts:
        first = next((line.strip() for line in text.split("\n") if line.strip()), "")
        raise InputError(
            f"{file}: not a GOCAD ASCII file (no 'GOCAD TSurf 1' or 'GOCAD PLine 1' line; the file starts with "
            f"{first[:60]!r}); export the object from GOCAD/SKUA, Petrel or PZero as a GOCAD ASCII file"
        )
    ends = [m.start() for m in _END.finditer(text)]
    blocks = []
    for index, start in enumerate(starts):
        stop = starts[index + 1].start() if index + 1 < len(starts) else len(text)
        end = next((e for e in ends if start.end() <= e < stop), None)
        line = text.count("\n", 0, start.start()) + 1
        if end is None:
            where = (f"before the next GOCAD line (line {text.count(chr(10), 0, stop) + 1})"
                     if index + 1 < len(starts) else f"before the end of the file (line {text.count(chr(10)) + 1})")
            raise InputError(
                f"{file}: line {line}: the GOCAD {start.group(1)} object that starts here has no END line "
                f"{where}; the file is truncated or two files were joined — export it again"
            )
        blocks.append(_Block(start.group(1), text[start.start():end], line, index))
    return blocks


def _line_number(block: _Block, offset: int) -> int:
    return block.first_line + block.text.count("\n", 0, offset)


def _row_error(block: _Block, file: Path, rows: list, row: int, problem: str) -> InputError:
    """InputError naming the line of the ``row``-th data row of ``block``."""
    match = list(_ROW.finditer(block.text))[rows[row]]
    content = block.text[match.start():match.end()].strip()
    return InputError(f"{file}: line {_line_number(block, match.start())}: {content!r} {problem}")


def _keyword(block: _Block, key: str) -> str | None:
    match = _KEYWORD_LINE[key].search(block.text)
    return match.group(1) if match else None


def _numbers(rests: list[str], columns: int, block: _Block, file: Path, rows: list, what: str,
             *, integer: bool, first: int = 0) -> np.ndarray:
    """``columns`` numbers from each row (starting at token ``first``), as (k, columns)."""
    if not rests:
        return np.zeros((0, columns), dtype=np.int64 if integer else np.float64)
    try:
        values = np.loadtxt(rests, dtype=np.float64, usecols=range(first, first + columns), ndmin=2, comments=None)
    except ValueError:
        values = None
    if values is not None:
        if not integer:
            return values
        if np.all(values == np.round(values)) and np.all(np.abs(values) < 2**62):
            return values.astype(np.int64)
    for k, rest in enumerate(rests):
        tokens = rest.split()[first:first + columns]
        if len(tokens) < columns or not all(is_number(t) for t in tokens) or (
                integer and not all(t.lstrip("+-").isdigit() for t in tokens)):
            raise _row_error(block, file, rows, k, f"is not {what}; fix or delete the line (is the file truncated?)")
    raise AssertionError("unreachable")  # pragma: no cover


def _parse(block: _Block, file: Path, *, fallback_name: str) -> GocadObject:
    matches = _ROW.findall(block.text)
    key_tuple, rests = zip(*matches) if matches else ((), ())
    keys = np.array(key_tuple, dtype=object)
    rows_of = {key: np.flatnonzero(keys == key) for key in ("VRTX", "PVRTX", "ATOM", "PATOM", "TRGL", "SEG")}

    vertex_rows = np.sort(np.concatenate([rows_of[k] for k in _VERTEX_KEYS]))
    atom_rows = np.sort(np.concatenate([rows_of[k] for k in _ATOM_KEYS]))
    vertex_values = _numbers([rests[r] for r in vertex_rows], 4, block, file, vertex_rows,
                             "a vertex 'VRTX id x y z' (an integer id and three numbers)", integer=False)
    ids = vertex_values[:, 0]
    if np.any(ids != np.round(ids)):
        bad = int(np.flatnonzero(ids != np.round(ids))[0])
        raise _row_error(block, file, vertex_rows, bad, "has a vertex id that is not an integer; fix the line")
    ids = ids.astype(np.int64)
    vertices = vertex_values[:, 1:4].copy()
    atoms = _numbers([rests[r] for r in atom_rows], 2, block, file, atom_rows,
                     "an 'ATOM id vertex_id' line (two integer ids)", integer=True)

    zpositive = (_keyword(block, "ZPOSITIVE") or "Elevation").strip()
    if zpositive.lower() == "depth":
        vertices[:, 2] = -vertices[:, 2]
    elif zpositive.lower() != "elevation":
        match = _KEYWORD_LINE["ZPOSITIVE"].search(block.text)
        raise InputError(f"{file}: line {_line_number(block, match.start())}: ZPOSITIVE {zpositive!r} is neither "
                         "'Elevation' nor 'Depth'; fix the line")

    lookup = _IdLookup(ids, atoms, block, file, vertex_rows, atom_rows)
    properties = _properties(block, file, rests, keys, vertex_rows, len(vertices))
    header = _HEADER.search(block.text)
    name_match = _HEADER_NAME.search(header.group(1)) if header else None
    name = name_match.group(1).strip() if name_match and name_match.group(1).strip() else fallback_name

    part_of_row = np.cumsum(np.isin(keys, ("TFACE", "ILINE"))) - 1
    part_of_row = np.maximum(part_of_row, 0)
    tri_rows = rows_of["TRGL"]
    tri_ids = _numbers([rests[r] for r in tri_rows], 3, block, file, tri_rows,
                       "a triangle 'TRGL i j k' (three integer vertex ids)", integer=True)
    faces = lookup(tri_ids, tri_rows, "triangle")
    seg_rows = rows_of["SEG"]
    seg_ids = _numbers([rests[r] for r in seg_rows], 2, block, file, seg_rows,
                       "a segment 'SEG i j' (two integer vertex ids)", integer=True)
    segments = lookup(seg_ids, seg_rows, "segment")
    if block.kind.lower() == "tsurf":
        parts = part_of_row[tri_rows]
        segments = np.zeros((0, 2), dtype=np.int64)
    else:
        parts = part_of_row[seg_rows]
        if len(seg_rows) == 0 and block.kind.lower() == "pline":
            segments, parts = _consecutive(lookup, ids, atoms, vertex_rows, atom_rows, part_of_row)
    for array in (vertices, faces, segments, parts):
        array.setflags(write=False)
    logger.debug("%s: GOCAD %s %r: %d vertices, %d triangles, %d segments, %d ATOMs",
                 file, block.kind, name, len(vertices), len(faces), len(segments), len(atoms))
    return GocadObject(block.kind, name, vertices, faces, segments, parts, properties, zpositive, block.first_line)


class _IdLookup:
    """Vertex id (``VRTX`` or ``ATOM``) -> 0-based vertex row."""

    def __init__(self, ids, atoms, block, file, vertex_rows, atom_rows):
        self.block, self.file = block, file
        all_ids = np.concatenate([ids, atoms[:, 0]])
        rows = np.concatenate([vertex_rows, atom_rows])
        order = np.argsort(all_ids, kind="stable")
        self.sorted = all_ids[order]
        twice = np.flatnonzero(self.sorted[1:] == self.sorted[:-1])
        if twice.size:
            first, second = np.sort(rows[order[[twice[0], twice[0] + 1]]])
            raise _row_error(block, file, [first, second], 1,
                             f"defines vertex id {self.sorted[twice[0]]} a second time (first on the line of "
                             f"{self._text(first)!r}); give every vertex its own id")
        self.order = order
        # Each entry points at a vertex row, or (ATOMs) at another entry until resolved.
        n = len(ids)
        target = np.concatenate([np.arange(n), np.full(len(atoms), -1)])
        ref = self._entries(atoms[:, 1]) if len(atoms) else np.zeros(0, dtype=np.int64)
        missing = np.flatnonzero(ref < 0)
        if missing.size:
            raise _row_error(block, file, atom_rows, int(missing[0]),
                             f"refers to vertex id {atoms[missing[0], 1]}, which this object does not define; "
                             "the file is truncated or corrupt — export it again")
        pointer = ref.copy()
        for _ in range(len(atoms) + 1):
            pending = pointer >= n
            if not pending.any():
                break
            pointer[pending] = ref[pointer[pending] - n]
        else:
            raise _row_error(block, file, atom_rows, int(np.flatnonzero(pointer >= n)[0]),
                             "is part of a cycle of ATOMs that never reaches a VRTX; fix the file")
        target[n:] = pointer
        self.target = target

    def _text(self, row: int) -> str:
        match = list(_ROW.finditer(self.block.text))[row]
        return self.block.text[match.start():match.end()].strip()

    def _entries(self, query: np.ndarray) -> np.ndarray:
        """Entry (VRTX rows first, then ATOMs) of each id, -1 if undefined."""
        if len(self.sorted) == 0:
            return np.full(query.shape, -1, dtype=np.int64)
        pos = np.minimum(np.searchsorted(self.sorted, query), len(self.sorted) - 1)
        return np.where(self.sorted[pos] == query, self.order[pos], -1)

    def __call__(self, query: np.ndarray, rows, what: str) -> np.ndarray:
        if query.size == 0:
            return np.zeros(query.shape, dtype=np.int64)
        entry = self._entries(query)
        bad = np.flatnonzero((entry < 0).any(axis=1))
        if bad.size:
            unknown = int(query[bad[0]][entry[bad[0]] < 0][0])
            span = (f"ids {self.sorted.min()}..{self.sorted.max()}" if len(self.sorted) else "no vertices")
            raise _row_error(self.block, self.file, rows, int(bad[0]),
                             f"uses vertex id {unknown}, which this object does not define ({span}); "
                             "a face index out of range: the file is truncated or corrupt — export it again")
        return self.target[entry]


def _consecutive(lookup, ids, atoms, vertex_rows, atom_rows, part_of_row):
    """Segments joining consecutive vertices of each ILINE part (files without SEG lines)."""
    rows = np.concatenate([vertex_rows, atom_rows])
    order = np.argsort(rows)
    rows = rows[order]
    vertex = lookup(np.concatenate([ids, atoms[:, 0]])[order][:, None], rows, "vertex")[:, 0]
    same = part_of_row[rows[1:]] == part_of_row[rows[:-1]]
    return np.column_stack([vertex[:-1], vertex[1:]])[same], part_of_row[rows[1:]][same]


def _properties(block, file, rests, keys, vertex_rows, n) -> dict:
    names_text = _keyword(block, "PROPERTIES")
    if not names_text:
        return {}
    names = names_text.split()
    sizes_text = _keyword(block, "ESIZES")
    sizes = [int(s) for s in sizes_text.split()] if sizes_text else [1] * len(names)
    if len(sizes) != len(names):
        sizes = [1] * len(names)
    width = int(sum(sizes))
    values = np.full((n, width), np.nan)
    pv = np.flatnonzero(keys[vertex_rows] == "PVRTX")
    if pv.size:
        rows = vertex_rows[pv]
        values[pv] = _numbers([rests[r] for r in rows], width, block, file, rows,
                              f"a 'PVRTX id x y z' line with {width} property value(s) ({' '.join(names)})",
                              integer=False, first=4)
    no_data = _keyword(block, "NO_DATA_VALUES")
    if no_data:
        fill = np.array([float(v) for v in no_data.split() if is_number(v)][: len(names)])
        columns = np.repeat(np.arange(len(names)), sizes)
        for k in range(len(fill)):
            mine = values[:, columns == k]
            mine[mine == fill[k]] = np.nan
            values[:, columns == k] = mine
    out, start = {}, 0
    for name, size in zip(names, sizes):
        column = values[:, start:start + size]
        out[name] = column[:, 0].copy() if size == 1 else column.copy()
        start += size
    return out


# --------------------------------------------------------------------------- public API


def read_objects(path) -> tuple[GocadObject, ...]:
    """Every object of a GOCAD ASCII file, in file order.

    Parameters
    ----------
    path : path-like
        A ``.ts``, ``.pl`` (or other GOCAD ASCII) file.

    Returns
    -------
    tuple of GocadObject

    Raises
    ------
    ~foldmesh.errors.MissingFileError
        The file does not exist.
    InputError
        Not a GOCAD file; an object without END (truncated file); a malformed
        data line; a triangle, segment or ATOM referring to an undefined
        vertex id; a vertex id defined twice.  The message names the file,
        the line and its text.
    """
    file = check_file(path)
    text = read_text(file)
    blocks = _blocks(text, file)
    return tuple(_parse(b, file, fallback_name=f"{file.stem}_{b.index + 1}") for b in blocks)


def _of_kind(objects, kind: str, file: Path, what: str) -> list[GocadObject]:
    mine = [o for o in objects if o.kind.lower() == kind.lower()]
    if not mine:
        kinds = sorted({o.kind for o in objects})
        raise InputError(f"{file}: holds no GOCAD {kind} object (it holds {', '.join(kinds)}); {what}")
    skipped = [o for o in objects if o.kind.lower() != kind.lower()]
    if skipped:
        logger.warning("%s: ignored %d GOCAD object(s) of type %s", file, len(skipped),
                       ", ".join(sorted({o.kind for o in skipped})))
    return mine


def read(path, *, name: str | None = None) -> TriSurface:
    """Read the TSurf objects of a GOCAD ``.ts`` file as one TriSurface.

    Parameters
    ----------
    path : path-like
    name : str, optional
        Name of the result; the file stem by default.

    Returns
    -------
    TriSurface
        Vertices of all TSurf objects in file order (z up), triangles as
        0-based rows.  ``ATOM`` ids share the vertex they name, so parts that
        GOCAD split along a border are joined there.

    Raises
    ------
    InputError
        See :func:`read_objects`; also a file without TSurf objects or
        without triangles.
    """
    file = check_file(path)
    objects = _of_kind(read_objects(file), "TSurf", file,
                       "a surface source must hold triangles; use a PLine file as a [[well]] source")
    offsets = np.cumsum([0] + [len(o.vertices) for o in objects])
    vertices = np.vstack([o.vertices for o in objects])
    faces = np.vstack([o.faces + offset for o, offset in zip(objects, offsets)])
    if len(faces) == 0:
        raise InputError(f"{file}: the TSurf object(s) have no TRGL triangles; export the surface with its triangles")
    return as_surface(vertices, faces, path=file, name=default_name(file, name))


def read_lines(path) -> list[Polyline]:
    """Every connected line of the PLine objects of a file, as Polylines.

    Segments of all ILINE parts are joined where they share a vertex (or an
    ATOM of it); each connected piece that is a simple chain becomes one
    Polyline, ordered from its end with the smaller vertex row (closed when it
    is a ring).  Pieces are listed by their first vertex row.

    Raises
    ------
    InputError
        A piece branches (a vertex joins more than two segments).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components, depth_first_order

    file = check_file(path)
    objects = _of_kind(read_objects(file), "PLine", file, "a well must be a GOCAD PLine (.pl) or x, y, z rows")
    offsets = np.cumsum([0] + [len(o.vertices) for o in objects])
    vertices = np.vstack([o.vertices for o in objects])
    segments = np.vstack([o.segments + offset for o, offset in zip(objects, offsets)])
    segments = segments[segments[:, 0] != segments[:, 1]]
    segments = np.unique(np.sort(segments, axis=1), axis=0)
    n = len(vertices)
    degree = np.bincount(segments.ravel(), minlength=n)
    if np.any(degree > 2):
        v = int(np.flatnonzero(degree > 2)[0])
        raise InputError(f"{file}: the line branches at vertex {vertices[v].tolist()} ({degree[v]} segments meet "
                         "there); a well must be one unbranched line — split the branches into separate files")
    graph = coo_matrix((np.ones(len(segments)), (segments[:, 0], segments[:, 1])), shape=(n, n)).tocsr()
    _, labels = connected_components(graph, directed=False)
    used = degree > 0
    lines = []
    for label in np.unique(labels[used]):
        members = np.flatnonzero(labels == label)
        ends = members[degree[members] == 1]
        start = int(ends.min()) if ends.size else int(members.min())
        # Breadth-first from an end walks a chain in order; depth-first walks a ring once around.
        walk = breadth_first_order if ends.size else depth_first_order
        order = walk(graph, start, directed=False, return_predecessors=False)
        lines.append(Polyline(vertices[order], closed=not ends.size, name=f"{file.stem}_{len(lines) + 1}"))
    return lines


def read_polyline(path, *, name: str | None = None) -> Polyline:
    """Read a well trajectory from a GOCAD PLine file: one unbranched line.

    Parameters
    ----------
    path : path-like
    name : str, optional
        Name of the polyline; the file stem by default.

    Raises
    ------
    InputError
        See :func:`read_lines`; also a file whose segments form several
        separate lines (:func:`read_lines` returns them all), or fewer than
        two points.
    """
    file = check_file(path)
    lines = read_lines(file)
    if len(lines) != 1:
        raise InputError(f"{file}: holds {len(lines)} separate lines, but a well is one line; keep one well per "
                         "file (foldmesh.io.gocad.read_lines returns all of them)")
    line = lines[0]
    check_count(len(line.points), file, minimum=MIN_POLYLINE_POINTS, what="well")
    return Polyline(line.points, closed=line.closed, name=default_name(file, name))


register_format("gocad-tsurf", SURFACE_EXTENSIONS, read)
register_format("gocad-pline", LINE_EXTENSIONS, None, polyline_reader=read_polyline)
