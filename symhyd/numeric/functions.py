"""casadi Functions of the nominal model, built once from the sympy model.

Every Function here is produced by :mod:`symhyd.numeric.translate` from
:func:`symhyd.models.hydraulic_cylinder.model.nominal_model` or :func:`symhyd.symbolic.linearization.linearized_model`;
nothing is retyped. Each is built on first use and cached for the process
(``functools.cache``), so the numeric layer does no sympy work after warm-up.

Signatures (inputs are dense column vectors, in the paper's order)
------------------------------------------------------------------
``rhs``            (x[4], u, theta[8]) -> (xdot[4])
    dx/dt of the original representation (5) / (1)(2); x = (s, p_m, p+, p-) [m, kg m/s,
    Pa, Pa], u the spool displacement [m], theta = (M, D, L, A+, A-, b, C, P) in SI.
    This is the backend contract: ``symhyd.codegen.load_generated_rhs()`` returns a
    casadi Function with exactly this signature, and :func:`symhyd.numeric.simulation.simulate`
    (``backend="generated"``) uses it in place of :func:`guarded_rhs_function`.
``rhs_guarded``    same signature; every ``sqrt(z)`` is ``sqrt(fmax(z, 1e-300))``, so
    value and derivative stay finite outside Ω (see :mod:`symhyd.numeric.translate`). Identical
    to ``rhs`` inside Ω. The simulator's default backend.
``rhs_jacobian``   (x[4], u, theta[8]) -> (jac_xdot_x[4x4], jac_xdot_u[4])
    casadi's algorithmic derivative of the translated ``rhs`` (the tests compare it to
    the translated sympy Jacobian).
``outputs``        (x[4], theta[8]) -> (y0[4]): y0 = (p+, p-, f, s) [Pa, Pa, N, m].
``port_output``    (x[4], u, theta[8]) -> (y): y = gᵀ∇H [W/m], power-conjugate to u.
``energy``         (x[4], theta[8]) -> (H): the energy H [J].
``linearized``     (theta[8]) -> (A[4x4], B[4], C[4x4], D[4]): the linearized model (12),
    d x̂/dt = A x̂ + B u, ŷ0 = C x̂ + D u, in absolute coordinates.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

from symhyd.models.hydraulic_cylinder.parameters import as_theta
from symhyd.numeric.translate import sympy_function

__all__ = [
    "rhs_function",
    "guarded_rhs_function",
    "jacobian_function",
    "output_function",
    "port_output_function",
    "energy_function",
    "linearized_function",
    "linear_matrices",
    "output_matrix",
    "outputs",
]


def _inputs(with_u: bool = True):
    from symhyd.models.hydraulic_cylinder.model import nominal_model

    m = nominal_model()
    ins = [("x", list(m.x))]
    if with_u:
        ins.append(("u", [m.u]))
    ins.append(("theta", list(m.theta)))
    return m, ins


@cache
def rhs_function() -> ca.Function:
    """``rhs(x, u, theta) -> xdot``: the model's right-hand side (exact translation)."""
    m, ins = _inputs()
    return sympy_function("rhs", ins, [("xdot", m.rhs())])


@cache
def guarded_rhs_function() -> ca.Function:
    """``rhs_guarded(x, u, theta) -> xdot``: the right-hand side with square-root guards."""
    m, ins = _inputs()
    return sympy_function("rhs_guarded", ins, [("xdot", m.rhs())], guard_sqrt=True)


@cache
def jacobian_function() -> ca.Function:
    """``rhs_jacobian(x, u, theta) -> (jac_xdot_x, jac_xdot_u)`` by casadi AD of ``rhs``."""
    f = rhs_function()
    x, u, th = (ca.SX.sym(n, f.size1_in(i)) for i, n in enumerate(("x", "u", "theta")))
    xdot = f(x, u, th)
    return ca.Function(
        "rhs_jacobian",
        [x, u, th],
        [ca.jacobian(xdot, x), ca.jacobian(xdot, u)],
        ["x", "u", "theta"],
        ["jac_xdot_x", "jac_xdot_u"],
    )


@cache
def output_function() -> ca.Function:
    """``outputs(x, theta) -> y0`` with y0 = (p+, p-, f, s)."""
    m, ins = _inputs(with_u=False)
    return sympy_function("outputs", ins, [("y0", m.measured_outputs())])


@cache
def port_output_function() -> ca.Function:
    """``port_output(x, u, theta) -> y``: the port-Hamiltonian output y = gᵀ∇H."""
    m, ins = _inputs()
    return sympy_function("port_output", ins, [("y", m.output())])


@cache
def energy_function() -> ca.Function:
    """``energy(x, theta) -> H``: the energy of (5) [J]."""
    m, ins = _inputs(with_u=False)
    return sympy_function("energy", ins, [("H", m.H)])


@cache
def linearized_function() -> ca.Function:
    """``linearized(theta) -> (A, B, C, D)`` of the linearized model (12)."""
    from symhyd.models.hydraulic_cylinder.model import nominal_model
    from symhyd.symbolic.linearization import linearized_model

    lm = linearized_model()
    th = list(nominal_model().theta)
    return sympy_function(
        "linearized",
        [("theta", th)],
        [("A", lm.A), ("B", lm.B), ("C", lm.C), ("D", lm.D)],
    )


def linear_matrices(theta) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Numeric (A, B, C, D) of the linearized model (12) at θ.

    Parameters
    ----------
    theta : sequence of 8 floats
        (M, D, L, A+, A-, b, C, P) in SI units (or θ_special for the nondimensional model).

    Returns
    -------
    A : ndarray (4, 4) [1/s], B : ndarray (4,), C : ndarray (4, 4), D : ndarray (4,)
    """
    A, B, C, D = linearized_function()(np.asarray(as_theta(theta)))
    return (
        np.array(A, dtype=float),
        np.array(B, dtype=float).ravel(),
        np.array(C, dtype=float),
        np.array(D, dtype=float).ravel(),
    )


@cache
def _output_matrix_function() -> ca.Function | None:
    # y0 is linear in x for this model; then Y = X C(θ)ᵀ is one numpy product instead of
    # N Function calls. Checked symbolically, with a general fallback.
    f = output_function()
    x = ca.SX.sym("x", 4)
    th = ca.SX.sym("theta", 8)
    y = f(x, th)
    J = ca.jacobian(y, x)
    if ca.depends_on(J, x) or ca.depends_on(ca.substitute(y, x, ca.SX.zeros(4)), th):
        return None
    return ca.Function("output_matrix", [th], [J], ["theta"], ["C"])


def output_matrix(theta) -> np.ndarray:
    """The constant matrix C(θ) with y0 = C x (y0 is linear in x for this model).

    Raises
    ------
    ValueError
        If the model's output map is not linear in x.
    """
    cf = _output_matrix_function()
    if cf is None:
        raise ValueError("the output map y0(x) is not linear in x")
    return np.array(cf(np.asarray(as_theta(theta))), dtype=float)


@cache
def _outputs_map(n: int) -> ca.Function:
    return output_function().map(n)


def outputs(x: np.ndarray, theta) -> np.ndarray:
    """Measured outputs y0 = (p+, p-, f, s) along a trajectory.

    Parameters
    ----------
    x : ndarray (N, 4)
        States (s, p_m, p+, p-).
    theta : sequence of 8 floats

    Returns
    -------
    ndarray (N, 4)
        (p+, p-, f, s) [Pa, Pa, N, m] (nondimensional at θ_special).
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] != 4:
        raise ValueError(f"x must have shape (N, 4), got {x.shape}")
    th = np.asarray(as_theta(theta))
    if len(x) == 0:
        return np.zeros((0, 4))
    if _output_matrix_function() is not None:
        return x @ output_matrix(th).T
    return np.array(_outputs_map(len(x))(x.T, th)).T
