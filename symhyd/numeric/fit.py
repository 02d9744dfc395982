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
from collections.abc import Sequence

import numpy as np

from symhyd.errors import ParameterError

__all__ = ["fit", "fit_outputs", "fit_linear_outputs", "fit_step", "FIT_KEYS"]

#: Keys of the paper's four outputs y0 = (p+, p-, f, s), in order (any other model: its
#: card's ``fit_output_names``, passed as ``keys``).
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


def fit_outputs(
    y: np.ndarray, y_hat: np.ndarray, keys: Sequence[str] = FIT_KEYS
) -> dict[str, float]:
    """FIT of each output column, keyed by ``keys`` (default the paper's (p+, p-, f, s):
    ``{"p_plus": ..., ..., "s": ...}``; a model card's ``fit_output_names`` for any model).

    Examples
    --------
    >>> import numpy as np
    >>> from symhyd.numeric.fit import fit_outputs
    >>> y = np.array([[0.0], [1.0], [2.0]])
    >>> fit_outputs(y, y, keys=("q",))
    {'q': 100.0}
    """
    keys = tuple(keys)
    y = np.asarray(y, dtype=float)
    y_hat = np.asarray(y_hat, dtype=float)
    if y.ndim != 2 or y.shape[1] != len(keys) or y.shape != y_hat.shape:
        raise ValueError(
            f"y and y_hat must both have shape (N, {len(keys)}), got {y.shape}, {y_hat.shape}"
        )
    if len(y) == 0:
        return {k: math.nan for k in keys}
    # Column-wise :func:`fit`, vectorized (long grids).
    d = y_hat - y
    num = np.sqrt(np.einsum("ij,ij->j", d, d))
    dev = y - y.mean(axis=0)
    den = np.sqrt(np.einsum("ij,ij->j", dev, dev))
    return _ratios(num, den, keys)


def _ratios(num, den, keys: Sequence[str] = FIT_KEYS) -> dict[str, float]:
    out = {}
    for i, k in enumerate(keys):
        out[k] = math.nan if den[i] == 0.0 else float((1.0 - num[i] / den[i]) * 100.0)
    return out


def fit_linear_outputs(
    x: np.ndarray, x_hat: np.ndarray, C: np.ndarray, keys: Sequence[str] = FIT_KEYS
) -> dict[str, float]:
    """FIT of outputs that are linear in the state, y = x Cᵀ and ŷ = x̂ Cᵀ, without forming y.

    Identical to ``fit_outputs(x @ C.T, x_hat @ C.T)``: with e = x̂ − x and the centered
    states x_c, ‖ŷ_i − y_i‖² = c_iᵀ (eᵀe) c_i and ‖y_i − ȳ_i‖² = c_iᵀ (x_cᵀx_c) c_i, where
    c_i is row i of C. Two Gram matrices (4×4) instead of four long output columns: fewer
    passes over a 100k-point grid.

    Parameters
    ----------
    x, x_hat : ndarray (N, n)
        Nominal and linearized states on the grid.
    C : ndarray (k, n)
        Output matrix (the paper's: y0 = (p+, p-, f, s)).
    keys : sequence of str
        Names of the k outputs (default :data:`FIT_KEYS`).
    """
    keys = tuple(keys)
    x = np.asarray(x, dtype=float)
    x_hat = np.asarray(x_hat, dtype=float)
    if x.shape != x_hat.shape or x.ndim != 2 or C.shape != (len(keys), x.shape[1]):
        raise ValueError(f"shapes do not match: x {x.shape}, x_hat {x_hat.shape}, C {C.shape}")
    if len(x) == 0:
        return {k: math.nan for k in keys}
    n = len(x)
    e = x_hat - x
    Ge = e.T @ e
    # Shift by the first sample (removes the large pressure offsets), then center through
    # the Gram matrix: Σ (x − x̄)(x − x̄)ᵀ = Σ x_s x_sᵀ − n m_s m_sᵀ with x_s = x − x[0].
    xs = x - x[0]
    ms = (np.ones(n) @ xs) / n
    Gx = xs.T @ xs - n * np.outer(ms, ms)
    num = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", C, Ge, C), 0.0))
    den = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", C, Gx, C), 0.0))
    return _ratios(num, den, keys)


def fit_step(freq: float) -> float:
    """Default FIT grid step h* = min(1/(200 f*), 0.05) [t*] for the input frequency f*."""
    try:
        f = float(freq)
    except (TypeError, ValueError):
        raise ParameterError(f"freq must be a number, got {freq!r}") from None
    if not math.isfinite(f) or f <= 0:
        raise ParameterError(f"freq = {freq!r} is out of range: allowed f* > 0")
    return min(1.0 / (200.0 * f), 0.05)
