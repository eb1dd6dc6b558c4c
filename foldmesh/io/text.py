"""Fast fixed-format text output of numeric tables (Gmsh, OBJ)."""

from __future__ import annotations

import numpy as np

__all__ = ["format_rows"]


def format_rows(fmt: str, rows: np.ndarray) -> str:
    """``rows`` (n, w) formatted with the per-row printf format ``fmt``, in one C-level call.

    ``np.savetxt`` formats row by row in Python; repeating the row format and
    applying it once to the flat values is several times faster.
    """
    rows = np.asarray(rows)
    if len(rows) == 0:
        return ""
    return (fmt * len(rows)) % tuple(rows.ravel().tolist())
