"""The linearized model (12), solved exactly, and its frequency response.

The linearized model d x̂/dt = A x̂ + B u, ŷ0 = C x̂ + D u (matrices from
:func:`symhyd.numeric.functions.linear_matrices`, i.e. translated from the symbolic
linearization) is linear, so on a uniform grid it needs no integrator: with a named
input signal, which has an exact linear generator w' = S w, u = c·w, the augmented
system z = (x̂, w) is autonomous, z' = Ā z, and z(t0 + k h) = Φᵏ z(t0) with
Φ = expm(Ā h). The rows Φᵏ z(t0) are formed by doubling (rows [m, 2m) are rows [0, m)
times (Φᵐ)ᵀ), so an N-point response costs log2(N) vectorized products and squarings,
not an N-step Python loop. No eigendecomposition is used: A has a double zero eigenvalue and is
nearly defective near critical damping, where eigenvectors are ill-conditioned.

Other inputs (callables) use the exact discretization for an input that is linear
between grid points (first-order hold), stepped in a loop.

Frequency response: :func:`frequency_response` evaluates G(jω) = C (jωI − A)⁻¹B + D at
given frequencies from the casadi matrices, in real arithmetic
([[−A, −ωI], [ωI, −A]] [z_r; z_i] = [B; 0], G = C z + D) with casadi's sparse LU
(``csparse``, pivoting): a symbolic solve without pivoting loses ~4 digits in SI units,
where the entries of A span 13 orders of magnitude. :func:`to_statespace` returns
a python-control ``StateSpace`` (python-control is a dependency of symhyd).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import scipy.linalg

from symhyd.errors import ParameterError
from symhyd.numeric.functions import linear_matrices, theta_vector
from symhyd.numeric.signals import as_signal

__all__ = [
    "LinearResponse",
    "linear_response",
    "frequency_response",
    "tf_gains",
    "to_statespace",
]


class LinearResponse:
    """Response of the linearized model on a grid.

    Attributes
    ----------
    t : ndarray (N,)
    x : ndarray (N, 4)
        x̂ = (ŝ, p̂_m, p̂+, p̂-).
    y : ndarray (N, 4)
        ŷ0 = (p̂+, p̂-, f̂, ŝ).
    u : ndarray (N,)
        The input on the grid.
    """

    def __init__(self, t, x, u, C, D):
        self.t, self.x, self.u = t, x, u
        self._C, self._D = C, D
        self._y = None

    @property
    def y(self) -> np.ndarray:
        """ŷ0 = C x̂ + D u (computed on first access)."""
        if self._y is None:
            y = self.x @ self._C.T
            if np.any(self._D):
                y = y + np.outer(self.u, self._D)
            self._y = y
        return self._y


def _powers_apply(Phi: np.ndarray, z0: np.ndarray, n: int) -> np.ndarray:
    """Rows Φᵏ z0 for k = 0..n-1, by doubling: rows [m, 2m) are rows [0, m) times (Φᵐ)ᵀ.

    log2(n) matrix products of growing blocks and log2(n) squarings of Φ: no per-row
    Python loop, and each row is reached through at most log2(n) products.
    """
    m = Phi.shape[0]
    Z = np.empty((n, m))
    Z[0] = z0
    have, Pm = 1, Phi
    while have < n:
        take = min(have, n - have)
        np.matmul(Z[:take], Pm.T, out=Z[have : have + take])
        have += take
        if have < n:
            Pm = Pm @ Pm
    return Z


def _check_uniform(t) -> tuple[np.ndarray, float]:
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2 or not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
        raise ParameterError("t_grid must be a strictly increasing 1-D array of >= 2 times")
    h = (t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(np.diff(t) - h)) > 1e-9 * max(h, abs(t[-1])):
        raise ParameterError("t_grid must be uniform for the exact linear response")
    return t, h


def linear_response(model, theta, x0, u, t_grid, *, matrices=None) -> LinearResponse:
    """Exact response of a single-input model's linearization on a uniform grid.

    Parameters
    ----------
    model : PortHamiltonianModel
        Its :func:`~symhyd.numeric.functions.linear_matrices` (the cylinder: (12)).
    theta : mapping or sequence
        Parameters (the cylinder: θ_special for the nondimensional version).
    x0 : sequence of n floats
        x̂(t0) (the paper uses x̂(0) = x(0)).
    u : Signal, float or callable
        Input; named signals are solved exactly, callables with a first-order hold.
    t_grid : 1-D array
        Uniform, strictly increasing times.
    matrices : tuple (A, B, C, D), optional
        Precomputed :func:`~symhyd.numeric.functions.linear_matrices` (θ), to save the call.

    Returns
    -------
    LinearResponse
    """
    A, B, C, D = linear_matrices(model, theta) if matrices is None else matrices
    nx = A.shape[0]
    if B.ndim != 1:
        raise ParameterError(
            f"u: the linear response needs a single-input model, {model.name} has {B.shape[1]}"
        )
    t, h = _check_uniform(t_grid)
    x0 = np.asarray(x0, dtype=float).ravel()
    if x0.size != nx or not np.all(np.isfinite(x0)):
        raise ParameterError(f"x0 must be {nx} finite numbers, got {x0!r}")
    sig = as_signal(u)
    n = t.size
    gen = sig.generator()
    if gen is not None:
        S, w0, c = gen
        nw = S.shape[0]
        Abar = np.zeros((nx + nw, nx + nw))
        Abar[:nx, :nx] = A
        Abar[:nx, nx:] = np.outer(B, c)
        Abar[nx:, nx:] = S
        # Generator state at t0.
        w_t0 = scipy.linalg.expm(S * t[0]) @ w0 if t[0] != 0 else w0
        Phi = scipy.linalg.expm(Abar * h)
        Z = _powers_apply(Phi, np.concatenate([x0, w_t0]), n)
        X = Z[:, :nx]
        uu = Z[:, nx:] @ c
    else:
        # First-order hold: exact for u linear between grid points.
        m = np.zeros((nx + 2, nx + 2))
        m[:nx, :nx], m[:nx, nx] = A * h, B * h
        m[nx, nx + 1] = 1.0
        E = scipy.linalg.expm(m)
        Phi, G0, G1 = E[:nx, :nx], E[:nx, nx], E[:nx, nx + 1]
        uu = np.asarray(sig(t), dtype=float)
        X = np.empty((n, nx))
        X[0] = x0
        du = np.diff(uu)
        for k in range(n - 1):
            X[k + 1] = Phi @ X[k] + G0 * uu[k] + G1 * du[k]
    return LinearResponse(t, X, uu, C, D)


def frequency_response(model, theta, frequencies) -> np.ndarray:
    """G(jω) of a single-input model's linearization at ω = 2π f (real arithmetic).

    Parameters
    ----------
    model : PortHamiltonianModel
    theta : mapping or sequence
    frequencies : float or array
        f [Hz] (or [1/t*] at θ_special); must be > 0 (G has a pole at 0).

    Returns
    -------
    ndarray (n_freq, k) complex
        One column per output per unit input (the cylinder: (p+, p-, f, s) [Pa/m, Pa/m,
        N/m, m/m]).
    """
    th = theta_vector(model, theta)
    f = np.atleast_1d(np.asarray(frequencies, dtype=float))
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ParameterError("frequencies must be finite and > 0 [Hz or 1/t*]")
    A, B, C, D = linear_matrices(model, th)
    n = A.shape[0]
    rhs = ca.DM(np.concatenate([B, np.zeros(n)]))
    out = np.empty((f.size, C.shape[0]), dtype=complex)
    eye = np.eye(n)
    for i, fi in enumerate(f):
        w = 2.0 * math.pi * fi
        M = ca.DM(np.block([[-A, -w * eye], [w * eye, -A]]))
        z = np.array(ca.solve(M, rhs, "csparse")).ravel()
        out[i] = C @ (z[:n] + 1j * z[n:]) + D
    return out


def tf_gains(model, theta, frequencies) -> np.ndarray:
    """|G(jω)| at ω = 2π f: the gain of each output per unit input, shape (n_freq, k)."""
    return np.abs(frequency_response(model, theta, frequencies))


def to_statespace(model, theta):
    """A single-input model's linearization (the cylinder: (12)) as a python-control ``StateSpace``.

    States, input and outputs named as in the model. Needs python-control, a dependency of
    symhyd (``pip install control`` where it is missing).

    Raises
    ------
    ImportError
        With the install hint, if python-control is missing.
    """
    try:
        import control
    except ImportError:
        raise ImportError(
            "to_statespace needs python-control, a dependency of symhyd: pip install control"
        ) from None
    A, B, C, D = linear_matrices(model, theta)
    return control.ss(
        A,
        B.reshape(-1, 1),
        C,
        D.reshape(-1, 1),
        states=list(model.state_names),
        inputs=list(model.input_names),
        outputs=list(model.output_names),
    )
