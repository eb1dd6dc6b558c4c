"""Validation of arrays at the public edge of the geometry kernels (as pyvista's ``_validation``)."""

from __future__ import annotations

import numpy as np

from foldmesh.errors import InputError

__all__ = ["as_points", "as_chain", "as_length", "as_fixed"]


def as_points(points, name: str, *, dims: tuple[int, ...] = (2,)) -> np.ndarray:
    """Validated float copy of an ``(n, d)`` array with ``d`` in ``dims``."""
    try:
        array = np.array(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric array of shape (n, {dims[0]}); cannot convert it: {exc}") from exc
    if array.ndim != 2 or array.shape[1] not in dims:
        widths = " or ".join(str(d) for d in dims)
        raise InputError(f"{name} must have shape (n, {widths}), got {array.shape}; pass one point per row")
    if not np.all(np.isfinite(array)):
        bad = int(np.count_nonzero(~np.all(np.isfinite(array), axis=1)))
        raise InputError(f"{name} has {bad} rows with NaN or infinite coordinates; remove or repair them")
    return array



def as_chain(loop, name: str, *, dims: tuple[int, ...] = (2,), minimum: int = 3) -> np.ndarray:
    array = as_points(loop, name, dims=dims)
    if len(array) < minimum:
        kind = "loop" if minimum == 3 else "polyline"
        raise InputError(f"{name} must have at least {minimum} vertices to form a {kind}, got {len(array)}")
    return array



def as_length(value, name: str) -> float:
    try:
        length = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a positive length, got {value!r}") from exc
    if not (np.isfinite(length) and length > 0):
        raise InputError(f"{name} must be a positive finite length, got {value!r}")
    return length



def as_fixed(fixed, k: int) -> np.ndarray:
    """Sorted distinct vertex indices in ``0..k-1`` (negative indices count from the end)."""
    if fixed is None:
        return np.zeros(0, dtype=np.int64)
    array = np.asarray(fixed)
    if array.size == 0:
        return np.zeros(0, dtype=np.int64)
    if array.ndim != 1 or not np.issubdtype(array.dtype, np.integer):
        raise InputError(
            f"fixed must be a 1D array of integer vertex indices, got dtype {array.dtype} and shape {array.shape}"
        )
    if array.min() < -k or array.max() >= k:
        raise InputError(f"fixed indices must lie in 0..{k - 1}, got values from {array.min()} to {array.max()}")
    return np.unique(np.mod(array.astype(np.int64), k))
