"""The foldmesh error hierarchy.

Every error the library raises on purpose is a :class:`FoldmeshError`.  Each
subclass also derives from the matching built-in exception so that callers who
catch ``ValueError`` or ``RuntimeError`` keep working.  Messages say what was
given, what was expected and how to fix it.
"""

from __future__ import annotations

__all__ = [
    "FoldmeshError",
    "InputError",
    "MissingFileError",
    "ModelError",
    "SurfaceError",
    "UnfoldError",
    "IntersectionError",
    "PLCError",
    "MeshingError",
]


class FoldmeshError(Exception):
    """Base class of every error raised by foldmesh."""


class InputError(FoldmeshError, ValueError):
    """A data file or an array given to foldmesh is unusable."""


class MissingFileError(InputError, FileNotFoundError):
    """A data file named by the model (or passed to a reader) does not exist.

    It is an :class:`InputError` (hence a ``ValueError``) and also a
    ``FileNotFoundError``, so either ``except`` clause catches it.
    """


class ModelError(InputError):
    """The model file (TOML) is malformed or inconsistent."""


class SurfaceError(FoldmeshError, ValueError):
    """A surface cannot be built from its data (boundary, fit, triangulation)."""


class UnfoldError(SurfaceError):
    """A surface cannot be mapped injectively to a parameter plane."""


class IntersectionError(FoldmeshError, RuntimeError):
    """Surfaces intersect in a way the model does not allow."""


class PLCError(FoldmeshError, RuntimeError):
    """The assembled piecewise linear complex fails a check."""


class MeshingError(FoldmeshError, RuntimeError):
    """The volume mesher failed or returned an unusable mesh."""
