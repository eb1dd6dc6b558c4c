"""Text point files: ``.xyz``, ``.csv`` and ``.txt``.

One point per row, x y z in the first three columns (further columns are
ignored).  The separator (comma, semicolon, or blanks and tabs) is detected
from the first row of numbers; ``#`` starts a comment and blank lines are
skipped.  Rows before the first row of numbers are header lines; when one of
them names the columns (x/y/z, easting/northing/elevation, depth, any case,
units in brackets allowed) those columns are used, in any order.

The rows are parsed by :func:`numpy.loadtxt` (compiled code: 0.5 to 2 s for a
million rows, depending on digits and columns).  Only when it fails is the file scanned row by row in
Python, to name the line that is wrong.
"""

from __future__ import annotations

import io
import itertools
import logging
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foldmesh.datatypes import PointCloud, Polyline
from foldmesh.errors import InputError
from foldmesh.io.registry import (
    MIN_POLYLINE_POINTS,
    MIN_SURFACE_POINTS,
    check_count,
    check_file,
    default_name,
    is_number,
    read_text,
    register_format,
)

__all__ = ["read", "read_polyline", "read_array"]

logger = logging.getLogger(__name__)

EXTENSIONS = (".xyz", ".csv", ".txt")

#: Header names accepted for each axis, in order of preference.  A depth
#: column is used as z unchanged: its sign is the user's to fix.
COLUMN_NAMES = {
    "x": ("x", "easting", "east"),
    "y": ("y", "northing", "north"),
    "z": ("z", "elevation", "elev", "height", "depth"),
}

_FIRST_TOKEN = re.compile(r"[^\s,;]+")
_ANY_SEPARATOR = re.compile(r"[,;\s]+")
_UNIT_SUFFIX = re.compile(r"\s*[\[(][^\])]*[\])]\s*$")  # "X [m]", "z(m)"
_UNIT_TOKEN = re.compile(r"^[\[(][^\])]*[\])]$")  # "(m)" after splitting on blanks
# numpy.loadtxt with a delimiter takes a line of blanks (or blanks before a
# comment) for a row with one empty field; such lines are skippable.
_BLANK_PREFIX = re.compile(r"^[ \t]+(?=#|$)", re.MULTILINE)
_SEPARATOR_NAMES = {",": "comma", ";": "semicolon", None: "blank"}


@dataclass(frozen=True)
class _Layout:
    """Where the numbers start and how to split them."""

    start: int  # offset in the text of the first row of numbers
    first_line: int  # its 1-based line number
    separator: str | None  # None: blanks and tabs
    columns: tuple[int, int, int]  # 0-based columns of x, y, z
    header_lines: int


def _separator(row: str) -> str | None:
    if ";" in row:
        return ";"
    if "," in row:
        return ","
    return None


def _split(row: str, separator: str | None) -> list[str]:
    return row.split(separator) if separator else row.split()


def _header_names(header: str, separator: str | None) -> list[str]:
    tokens = _split(header, separator)
    if len(tokens) == 1:  # header separated differently from the rows
        tokens = _ANY_SEPARATOR.split(header)
    if separator is None:
        tokens = [token for token in tokens if not _UNIT_TOKEN.match(token)]
    return [_UNIT_SUFFIX.sub("", token.strip().strip("\"'")).strip().lower() for token in tokens]


def _columns(headers: list[tuple[int, str]], first_row: str, separator: str | None, file: Path) -> tuple[int, int, int]:
    """Columns of x, y, z: named by the last header line that names any, else 0, 1, 2."""
    for line, header in reversed(headers):
        names = _header_names(header, separator)
        found = {}
        for axis, candidates in COLUMN_NAMES.items():
            matches = [names.index(candidate) for candidate in candidates if candidate in names]
            if matches:
                found[axis] = matches[0]
        if not found:
            continue
        if len(found) < 3:
            missing = ", ".join(axis for axis in COLUMN_NAMES if axis not in found)
            raise InputError(
                f"{file}: line {line}: header {header!r} names a column for "
                f"{', '.join(found)} but none for {missing}; name the columns x, y, z "
                "(or easting, northing, elevation), or delete the header to use the first three columns"
            )
        n_columns = len(_split(first_row, separator))
        # Blanks inside a name ("point id") would shift every name after it.
        if separator is None and len(names) > n_columns:
            raise InputError(
                f"{file}: line {line}: header {header!r} has {len(names)} names but the rows have "
                f"{n_columns} columns, so the columns cannot be matched to the names; "
                "use names without blanks (e.g. point_id), or delete the header to use the first three columns"
            )
        columns = (found["x"], found["y"], found["z"])
        if names[columns[2]] == "depth":
            logger.info("%s: column 'depth' is used as z without changing its sign", file)
        return columns
    return (0, 1, 2)


def _layout(text: str, file: Path) -> _Layout:
    """Skip comments and header lines; detect separator and columns."""
    headers: list[tuple[int, str]] = []
    position, line = 0, 0
    while position < len(text):
        end = text.find("\n", position)
        end = len(text) if end < 0 else end
        line += 1
        content = text[position:end].split("#", 1)[0].strip()
        if content:
            first = _FIRST_TOKEN.search(content)
            if first is not None and is_number(first.group()):
                separator = _separator(content)
                columns = _columns(headers, content, separator, file)
                return _Layout(position, line, separator, columns, len(headers))
            headers.append((line, content))
        position = end + 1
    raise InputError(
        f"{file}: no row of numbers found ({line} lines, {len(headers)} of them text); "
        "the file must hold one point per row as x y z numbers"
    )


def _rows(body: str, layout: _Layout) -> Iterator[tuple[int, str]]:
    """``(line number, content)`` of every data row, as numpy.loadtxt sees them."""
    for offset, row in enumerate(body.split("\n")):
        content = row.split("#", 1)[0]
        if content.strip():
            yield layout.first_line + offset, content.strip()


def _raise_bad_row(body: str, layout: _Layout, file: Path) -> None:
    """Raise InputError naming the first malformed row; return if there is none."""
    needed = max(layout.columns) + 1
    where = ", ".join(f"{axis} in column {column + 1}" for axis, column in zip("xyz", layout.columns))
    for line, content in _rows(body, layout):
        tokens = _split(content, layout.separator)
        if len(tokens) < needed:
            raise InputError(
                f"{file}: line {line}: {content!r} has {len(tokens)} column{'s' if len(tokens) != 1 else ''} "
                f"({_SEPARATOR_NAMES[layout.separator]} separated), expected at least {needed} ({where}); "
                "fix or delete the row"
            )
        for axis, column in zip("xyz", layout.columns):
            token = tokens[column].strip()
            if not is_number(token):
                hint = " (write decimals with '.', not ',')" if "," in token else ""
                raise InputError(
                    f"{file}: line {line}: {axis} value {token!r} in {content!r} is not a number{hint}; "
                    "fix or delete the row"
                )


def _loadtxt(body: str, layout: _Layout) -> np.ndarray:
    return np.loadtxt(
        io.StringIO(body),
        dtype=np.float64,
        comments="#",
        delimiter=layout.separator,
        usecols=layout.columns,
        ndmin=2,
    )


def read_array(path, *, minimum: int = MIN_SURFACE_POINTS, what: str = "surface") -> np.ndarray:
    """The x, y, z rows of a text file, in file order.

    Parameters
    ----------
    path : path-like
    minimum : int
        Fewest rows accepted.
    what : str
        What the rows are (``"surface"``, ``"well"``), for the messages.

    Returns
    -------
    (n, 3) float64
        A new array.

    Raises
    ------
    ~foldmesh.errors.MissingFileError
        The file does not exist.
    InputError
        A row is malformed (the message names its line), has NaN or infinite
        values, or there are fewer than ``minimum`` rows.
    """
    file = check_file(path)
    text = read_text(file)
    layout = _layout(text, file)
    body = text[layout.start :]
    try:
        points = _loadtxt(body, layout)
    except ValueError as exc:
        _raise_bad_row(body, layout, file)
        # Every row is well formed, so the failure came from lines of blanks.
        try:
            points = _loadtxt(_BLANK_PREFIX.sub("", body), layout)
        except ValueError:
            raise InputError(f"{file}: the rows cannot be read as numbers: {exc}") from exc
    finite = np.isfinite(points).all(axis=1)
    if not finite.all():
        first = int(np.argmin(finite))
        line, content = next(itertools.islice(_rows(body, layout), first, None))
        count = len(finite) - int(finite.sum())
        raise InputError(
            f"{file}: line {line}: {content!r} has a NaN or infinite coordinate "
            f"({count} such row{'s' if count != 1 else ''} in the file); remove or fill the rows"
        )
    check_count(len(points), file, minimum=minimum, what=what)
    logger.debug(
        "%s: %d rows, %s separated, %d header lines, x y z in columns %s",
        file,
        len(points),
        _SEPARATOR_NAMES[layout.separator],
        layout.header_lines,
        layout.columns,
    )
    return points


def read(path, *, name: str | None = None) -> PointCloud:
    """Read a text point file as a :class:`~foldmesh.datatypes.PointCloud`.

    Parameters
    ----------
    path : path-like
    name : str, optional
        Name of the cloud; the file stem by default.
    """
    return PointCloud(read_array(path, minimum=MIN_SURFACE_POINTS, what="surface"), name=default_name(path, name))


def read_polyline(path, *, name: str | None = None) -> Polyline:
    """Read a well trajectory: x, y, z rows in order along the well.

    Parameters
    ----------
    path : path-like
    name : str, optional
        Name of the polyline; the file stem by default.
    """
    points = read_array(path, minimum=MIN_POLYLINE_POINTS, what="well")
    return Polyline(points, closed=False, name=default_name(path, name))


register_format("xyz", EXTENSIONS, read, polyline_reader=read_polyline)
