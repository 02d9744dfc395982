"""casadi Functions of a port-Hamiltonian model, built once from its sympy declaration.

Every Function here is produced by :mod:`symhyd.numeric.translate` from the model's sympy
expressions (``model.rhs``, ``model.outputs``, ``model.port_output``, ``model.H``,
``model.domain``); nothing is retyped. Each is built on first use and cached keyed on the
(frozen, hashable) model, so the numeric layer does no sympy work after warm-up.

Signatures (inputs are dense column vectors in the model's declaration order; n states,
m inputs, q parameters, k outputs, f faces)
---------------------------------------------------------------------------
``rhs``            (x[n], u[m], theta[q]) -> (xdot[n]): (J − R)∇H + g u + drift, exact.
    Outside Ω a square root of a negative radicand gives NaN (the model is undefined).
``rhs_guarded``    same signature; every ``sqrt(z)`` is ``sqrt(fmax(z, 1e-300))``, so
    value and derivative stay finite outside Ω (see :mod:`symhyd.numeric.translate`).
    Identical to ``rhs`` inside Ω. The simulator's right-hand side.
``rhs_jacobian``   (x, u, theta) -> (jac_xdot_x[n x n], jac_xdot_u[n x m]): casadi's
    algorithmic derivative of ``rhs``.
``outputs``        (x, theta) -> (y[k]), or (x, u, theta) -> (y) when an output depends on
    an input: the model's declared outputs (default: the states).
``port_output``    (x, u, theta) -> (y[m]): y = gᵀ∇H, power-conjugate to u.
``energy``         (x, theta) -> (H).
``faces``          (x, theta) -> (margin[f]): the domain face expressions, ≥ 0 inside Ω,
    in the order of ``model.domain`` (the escape reasons).
``linearization``  (x, u, theta) -> (A, B, C, D): casadi AD of ``rhs`` and the outputs at a
    numeric operating point.
``linearized``     (theta) -> (A, B, C, D): the symbolic linearization at the center of Ω's
    box (the cylinder: (12), with the valve gain as the one-sided limit at u = 0).
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

from symhyd.errors import ParameterError
from symhyd.numeric.domain import operating_point
from symhyd.numeric.translate import sympy_function

__all__ = [
    "model_inputs",
    "theta_vector",
    "rhs_function",
    "guarded_rhs_function",
    "jacobian_function",
    "output_function",
    "outputs_depend_on_input",
    "port_output_function",
    "energy_function",
    "face_function",
    "linearization_function",
    "linearized_function",
    "output_matrix_function",
    "linear_matrices",
    "output_matrix",
    "outputs",
]


def _syms(variables) -> list:
    return [v.symbol for v in variables]


def model_inputs(model, *, with_u: bool = True) -> list[tuple[str, list]]:
    """The casadi inputs ``[("x", states), ("u", inputs), ("theta", parameters)]`` of a model."""
    ins = [("x", _syms(model.states))]
    if with_u:
        ins.append(("u", _syms(model.inputs)))
    ins.append(("theta", _syms(model.parameters)))
    return ins


def theta_vector(model, theta) -> np.ndarray:
    """θ as a float vector in declaration order (a mapping by name or a sequence).

    Raises
    ------
    ParameterError
        A missing, unknown or non-positive parameter (the model's ``theta_values``).
    """
    return np.asarray(model.theta_values(theta), dtype=float)


@cache
def rhs_function(model) -> ca.Function:
    """``rhs(x, u, theta) -> xdot``: the model's right-hand side (exact translation)."""
    return sympy_function("rhs", model_inputs(model), [("xdot", model.rhs)])


@cache
def guarded_rhs_function(model) -> ca.Function:
    """``rhs_guarded(x, u, theta) -> xdot``: the right-hand side with square-root guards."""
    return sympy_function(
        "rhs_guarded", model_inputs(model), [("xdot", model.rhs)], guard_sqrt=True
    )


@cache
def jacobian_function(model) -> ca.Function:
    """``rhs_jacobian(x, u, theta) -> (jac_xdot_x, jac_xdot_u)`` by casadi AD of ``rhs``."""
    f = rhs_function(model)
    x, u, th = (ca.SX.sym(n, f.size1_in(i)) for i, n in enumerate(("x", "u", "theta")))
    xdot = f(x, u, th)
    return ca.Function(
        "rhs_jacobian",
        [x, u, th],
        [ca.jacobian(xdot, x), ca.jacobian(xdot, u)],
        ["x", "u", "theta"],
        ["jac_xdot_x", "jac_xdot_u"],
    )


def _output_matrix(model):
    import sympy as sp

    return sp.Matrix([e for _, e, _ in model.outputs])


@cache
def outputs_depend_on_input(model) -> bool:
    """True if a declared output depends on an input (then ``outputs`` takes u)."""
    y = _output_matrix(model)
    return any(y.has(s) for s in _syms(model.inputs))


@cache
def output_function(model) -> ca.Function:
    """``outputs(x, theta) -> y`` (or ``(x, u, theta)``, see :func:`outputs_depend_on_input`)."""
    ins = model_inputs(model, with_u=outputs_depend_on_input(model))
    return sympy_function("outputs", ins, [("y", _output_matrix(model))])


@cache
def port_output_function(model) -> ca.Function:
    """``port_output(x, u, theta) -> y``: the port-Hamiltonian output y = gᵀ∇H."""
    return sympy_function("port_output", model_inputs(model), [("y", model.port_output)])


@cache
def energy_function(model) -> ca.Function:
    """``energy(x, theta) -> H``: the energy [J]."""
    return sympy_function("energy", model_inputs(model, with_u=False), [("H", model.H)])


@cache
def face_function(model) -> ca.Function:
    """``faces(x, theta) -> margin``: the domain face expressions (≥ 0 inside Ω).

    Square roots are guarded, so a face stays finite (and signed) outside Ω.
    """
    import sympy as sp

    faces = sp.Matrix([e for _, e in model.domain]) if model.domain else sp.zeros(0, 1)
    return sympy_function(
        "faces", model_inputs(model, with_u=False), [("margin", faces)], guard_sqrt=True
    )


@cache
def linearization_function(model) -> ca.Function:
    """``linearization(x, u, theta) -> (A, B, C, D)`` by casadi AD at an operating point.

    A = ∂f/∂x, B = ∂f/∂u, C = ∂y/∂x, D = ∂y/∂u of the exact right-hand side f and the
    declared outputs y. Where g is Piecewise in u (a valve), the derivative at u = 0 is
    the one of the branch taken at u = 0; pass a small nonzero u for a one-sided gain.
    """
    f, yf = rhs_function(model), output_function(model)
    x = ca.SX.sym("x", f.size1_in(0))
    u = ca.SX.sym("u", f.size1_in(1))
    th = ca.SX.sym("theta", f.size1_in(2))
    xdot = f(x, u, th)
    y = yf(x, u, th) if outputs_depend_on_input(model) else yf(x, th)
    return ca.Function(
        "linearization",
        [x, u, th],
        [ca.jacobian(xdot, x), ca.jacobian(xdot, u), ca.jacobian(y, x), ca.jacobian(y, u)],
        ["x", "u", "theta"],
        ["A", "B", "C", "D"],
    )


@cache
def linearized_function(model, x_op=None, u_op=None) -> ca.Function:
    """``linearized(theta) -> (A, B, C, D)``: the symbolic linearization, translated.

    :func:`symhyd.symbolic.linearization.linearize` at (x_op, u_op) (sympy expressions in
    the parameters; default :func:`symhyd.numeric.domain.operating_point`, the center of
    Ω's box, the cylinder's (0, 0, P/2, P/2), and u = 0). On a switching surface of g (the
    cylinder's valve at u = 0) the input gain is the one-sided limit, which AD cannot give.

    Raises
    ------
    ParameterError
        If the model has no linearization there (one-sided input gains differ).
    """
    if x_op is None and u_op is None:
        # The default point, kept on disk (symhyd.cache): a new process derives nothing.
        from symhyd.cache import cached, model_fingerprint

        def build() -> str:
            return _linearized(model, None, None).serialize()

        return ca.Function.deserialize(cached("linearized", (model_fingerprint(model),), build))
    return _linearized(model, x_op, u_op)


def _linearized(model, x_op, u_op) -> ca.Function:
    from symhyd.symbolic.linearization import linearize

    xo = operating_point(model) if x_op is None else x_op
    try:
        lm = linearize(model, xo, u_op)
    except ValueError as exc:
        raise ParameterError(
            f"x_op: model {model.name!r} has no linearization at {xo}: {exc}"
        ) from None
    return sympy_function(
        "linearized",
        [("theta", _syms(model.parameters))],
        [("A", lm.A), ("B", lm.B), ("C", lm.C), ("D", lm.D)],
    )


def linear_matrices(
    model, theta, x_op=None, u_op=None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Numeric (A, B, C, D) of the model linearized at an operating point.

    Parameters
    ----------
    model : PortHamiltonianModel
    theta : mapping by name or sequence in declaration order
        Parameters (SI units, or θ_special for a nondimensional model).
    x_op, u_op : sequences of floats, optional
        A numeric operating point: (A, B, C, D) by casadi AD there. Omitted: the symbolic
        linearization at :func:`symhyd.numeric.domain.operating_point` (the cylinder:
        the paper's (12) at s = 0, v = 0, p± = P/2, u → 0, one-sided valve gain).

    Returns
    -------
    A : ndarray (n, n), B : ndarray (n,) or (n, m), C : ndarray (k, n), D : ndarray (k,) or (k, m)
        B and D are 1-D for a single-input model.
    """
    th = theta_vector(model, theta)
    if x_op is None:
        mats = linearized_function(model, None, None if u_op is None else tuple(u_op))(th)
    else:
        n, m = len(model.states), len(model.inputs)
        xo = np.asarray(x_op, dtype=float).ravel()
        uo = np.zeros(m) if u_op is None else np.asarray(u_op, dtype=float).ravel()
        if xo.size != n or uo.size != m:
            raise ParameterError(f"x_op needs {n} entries and u_op {m}, got {xo.size}, {uo.size}")
        mats = linearization_function(model)(xo, uo, th)
    A, B, C, D = (np.array(M, dtype=float) for M in mats)
    if len(model.inputs) == 1:
        B, D = B.ravel(), D.ravel()
    return A, B, C, D


@cache
def output_matrix_function(model) -> ca.Function | None:
    # y is often linear in x; then Y = X C(θ)ᵀ is one numpy product instead of N Function
    # calls. Checked symbolically, with a general fallback.
    if outputs_depend_on_input(model):
        return None
    f = output_function(model)
    n, q = f.size1_in(0), f.size1_in(1)
    x = ca.SX.sym("x", n)
    th = ca.SX.sym("theta", q)
    y = f(x, th)
    J = ca.jacobian(y, x)
    if ca.depends_on(J, x) or ca.depends_on(ca.substitute(y, x, ca.SX.zeros(n)), th):
        return None
    return ca.Function("output_matrix", [th], [J], ["theta"], ["C"])


def output_matrix(model, theta) -> np.ndarray:
    """The constant matrix C(θ) with y = C x, for outputs that are linear in x.

    Raises
    ------
    ValueError
        If the model's output map is not linear in x.
    """
    cf = output_matrix_function(model)
    if cf is None:
        raise ValueError(f"the output map y(x) of model {model.name!r} is not linear in x")
    return np.array(cf(theta_vector(model, theta)), dtype=float)


@cache
def _outputs_map(model, n: int) -> ca.Function:
    return output_function(model).map(n)


def outputs(model, x: np.ndarray, theta, u=None) -> np.ndarray:
    """The model's declared outputs along a trajectory.

    Parameters
    ----------
    model : PortHamiltonianModel
    x : ndarray (N, n)
        States in declaration order.
    theta : mapping or sequence
    u : ndarray (N, m), optional
        Inputs, needed only when an output depends on an input.

    Returns
    -------
    ndarray (N, k)
        The outputs (for the cylinder: (p+, p-, f, s) [Pa, Pa, N, m]).
    """
    n, k = len(model.states), len(model.outputs)
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] != n:
        raise ValueError(f"x must have shape (N, {n}), got {x.shape}")
    th = theta_vector(model, theta)
    if len(x) == 0:
        return np.zeros((0, k))
    if output_matrix_function(model) is not None:
        return x @ output_matrix(model, th).T
    if outputs_depend_on_input(model):
        if u is None:
            raise ValueError(f"the outputs of model {model.name!r} depend on u: pass u")
        uu = np.asarray(u, dtype=float).reshape(len(x), -1)
        return np.array(_outputs_map(model, len(x))(x.T, uu.T, th)).T
    return np.array(_outputs_map(model, len(x))(x.T, th)).T
