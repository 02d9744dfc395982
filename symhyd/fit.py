"""The paper's FIT ratio (Section IV-A) between the nominal and the linearized outputs.

FIT(y) = (1 − ‖ŷ − y‖ / ‖y − ȳ‖) × 100 [%], sums over the samples of a uniform grid on
[0, T_e]; ȳ is the mean of the nominal output y. 100 is a perfect fit, 0 means the
linearized model is no better than the constant ȳ, and FIT can be negative.

A constant nominal output (‖y − ȳ‖ = 0, e.g. a single sample when the state leaves Ω at
t = 0) makes the ratio undefined: :func:`fit` returns NaN then (reported as ``null`` in
JSON). This is a definition, not an error.

Grid step
---------
:func:`fit_step` gives the default step h* = min(1/(200 f*), 0.05): 200 samples per
input period, and at least 60 per period of the linearized resonance (f_r* < 1/π, so its
period exceeds π). ``tests/test_fit.py`` checks that halving h changes the FITs of the
paper's cases by less than 0.5 points.
"""

from __future__ import annotations

import math

import numpy as np

from .parameters import ParameterError

__all__ = ["fit", "fit_outputs", "fit_step", "FIT_KEYS"]

#: Keys of the four outputs y0 = (p+, p-, f, s), in order.
FIT_KEYS: tuple[str, ...] = ("p_plus", "p_minus", "force", "s")


def fit(y, y_hat) -> float:
    """The FIT ratio [%] of ``y_hat`` against ``y`` (equal-length 1-D arrays).

    Returns NaN when ``y`` is constant (the ratio is undefined).
    """
    y = np.asarray(y, dtype=float).ravel()
    y_hat = np.asarray(y_hat, dtype=float).ravel()
    if y.shape != y_hat.shape:
        raise ValueError(f"y and y_hat must have the same length, got {y.size} and {y_hat.size}")
    if y.size == 0:
        return math.nan
    den = np.linalg.norm(y - y.mean())
    if den == 0.0:
        return math.nan
    return float((1.0 - np.linalg.norm(y_hat - y) / den) * 100.0)


def fit_outputs(y: np.ndarray, y_hat: np.ndarray) -> dict[str, float]:
    """FIT of each output column (p+, p-, f, s): ``{"p_plus": ..., ..., "s": ...}``."""
    y = np.asarray(y, dtype=float)
    y_hat = np.asarray(y_hat, dtype=float)
    if y.ndim != 2 or y.shape[1] != 4 or y.shape != y_hat.shape:
        raise ValueError(f"y and y_hat must both have shape (N, 4), got {y.shape}, {y_hat.shape}")
    if len(y) == 0:
        return {k: math.nan for k in FIT_KEYS}
    # Column-wise :func:`fit`, vectorized (long grids).
    num = np.sqrt(np.einsum("ij,ij->j", y_hat - y, y_hat - y))
    dev = y - y.mean(axis=0)
    den = np.sqrt(np.einsum("ij,ij->j", dev, dev))
    out = {}
    for i, k in enumerate(FIT_KEYS):
        out[k] = math.nan if den[i] == 0.0 else float((1.0 - num[i] / den[i]) * 100.0)
    return out


def fit_step(freq: float) -> float:
    """Default FIT grid step h* = min(1/(200 f*), 0.05) [t*] for the input frequency f*."""
    try:
        f = float(freq)
    except (TypeError, ValueError):
        raise ParameterError(f"freq must be a number, got {freq!r}") from None
    if not math.isfinite(f) or f <= 0:
        raise ParameterError(f"freq = {freq!r} is out of range: allowed f* > 0")
    return min(1.0 / (200.0 * f), 0.05)
