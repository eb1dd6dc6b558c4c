"""Smooth, seeded random fields on the plane: the depth perturbations of a model's realizations.

A stationary Gaussian field with the Gaussian covariance
``sigma**2 * exp(-r**2 / (2 * correlation_length**2))`` is drawn as a sum of
random Fourier modes (the spectral method of Shinozuka): ``m`` wave vectors
from the covariance's spectrum (normal, standard deviation
``1 / correlation_length`` per component) and uniform phases,

    f(x) = sigma * sqrt(2 / m) * sum_j cos(k_j . x + phi_j).

Its covariance is exactly the Gaussian one in expectation over the draws; it
is smooth (every derivative exists), defined everywhere (so any point of a
cloud or a triangulated surface gets a value), and depends only on the seed:
the same seed gives the same field on any machine.
"""

from __future__ import annotations

import zlib

import numpy as np

__all__ = ["depth_field", "field_seed", "FIELD_MODES"]

#: Fourier modes per field: the field's one-point distribution is a sum of this many cosines (close to normal; the
#: sample variance of the modes is within ~1/sqrt(2 m) ~ 4 % of sigma**2 for one draw).
FIELD_MODES = 256
#: Points per block when evaluating a field (bounds the (block, modes) work array to ~16 MB).
_BLOCK = 8192


def field_seed(seed: int, index: int, name: str) -> np.random.SeedSequence:
    """The seed of one surface's field in realization ``index`` of an ensemble drawn with ``seed``.

    The surface's name enters through a CRC-32 (stable across processes,
    unlike ``hash``), so each surface gets its own field.
    """
    return np.random.SeedSequence([int(seed), int(index), zlib.crc32(name.encode("utf-8"))])


def depth_field(xy: np.ndarray, *, sigma: float, correlation_length: float,
                seed: np.random.SeedSequence | int, modes: int = FIELD_MODES) -> np.ndarray:
    """Values of a smooth random field with Gaussian covariance at (n, 2) points; shape (n,).

    Parameters
    ----------
    xy : (n, 2) float
        Horizontal coordinates (model units; the run's local frame).
    sigma : float
        Standard deviation of the field.
    correlation_length : float
        ``l`` of the covariance ``sigma**2 exp(-r**2 / (2 l**2))``: values
        ``l`` apart correlate by ``exp(-1/2) ~ 0.61``.
    seed : SeedSequence or int
        See :func:`field_seed`.
    modes : int
        Number of Fourier modes.
    """
    rng = np.random.default_rng(seed)
    waves = rng.normal(0.0, 1.0 / correlation_length, size=(modes, 2))
    phases = rng.uniform(0.0, 2.0 * np.pi, size=modes)
    xy = np.asarray(xy, dtype=float)
    out = np.empty(len(xy))
    for start in range(0, len(xy), _BLOCK):
        block = xy[start:start + _BLOCK]
        # Written out instead of block @ waves.T: a BLAS product may sum in an order that depends on the machine.
        angle = block[:, :1] * waves[:, 0] + block[:, 1:2] * waves[:, 1] + phases
        out[start:start + _BLOCK] = np.cos(angle).sum(axis=1)
    return sigma * np.sqrt(2.0 / modes) * out
