"""python-control as a first-class target: nonlinear systems, operating points, linearizations.

- :func:`to_nlsys` — the nonlinear model as a ``control.NonlinearIOSystem`` with named
  states, inputs (any number, none for an autonomous model) and outputs
  (``control.input_output_response`` simulates it).
- :func:`operating_point` — an equilibrium f(x, u) = 0 near a guess, with chosen states
  pinned (e.g. the piston at s0 with the valve closed).
- :func:`linearize` — ``control.StateSpace`` at any (x_op, u_op), with named signals.
- :func:`bode_gains` / :func:`bode_figure` — |G(jω)| of a linearization, as numbers and as
  a figure with units on the axes.

The valve at u = 0 (READING-NOTES §4): the flows are B(r, u)·u with B depending on the
sign of u only, and B(r, 0) = 0, so the automatic derivative ∂f/∂u *at* u = 0 is 0 and
the linearization would lose its input. :func:`linearize` keeps the one-sided limit
lim_{u→0±} (f(x, u) − f(x, 0))/u instead, which is the derivative on the branch taken
at u = ±tiny. The branch is an explicit argument: ``branch="pos"`` (spool opening
towards u > 0), ``"neg"``, or ``None``, which is accepted only where both one-sided
limits agree (as at p± = P/2, the point of the paper's (12)). With several inputs the
limit is taken per input column (input j -> 0±, the others at their operating values),
for every input that is 0 at the operating point.

All model access goes through :func:`symhyd.numeric.model_access.model_access`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from symhyd.errors import ParameterError
from symhyd.numeric.model_access import ModelAccess, model_access

__all__ = [
    "BRANCHES",
    "OperatingPoint",
    "bode_figure",
    "bode_gains",
    "input_gain",
    "linearize",
    "operating_point",
    "to_nlsys",
]

#: Valve branches of the one-sided input gain at u = 0 (None: both, if they agree).
BRANCHES = ("pos", "neg", None)
#: Where a one-sided derivative is taken: far below any physical spool displacement, far
#: above underflow (the valve term is linear in u on each side, so its value is exact).
_U_SIDE = 1e-200


def _evaluator(acc: ModelAccess):
    f, y = acc.rhs_function(), acc.output_function()
    return (
        lambda x, u, th: np.asarray(f(x, u, th), dtype=float).ravel(),
        lambda x, u, th: np.asarray(y(x, u, th), dtype=float).ravel(),
    )


def _u_vector(acc: ModelAccess, u, what: str = "u_op") -> np.ndarray:
    # A number is accepted for a single-input model; otherwise one value per input.
    m = len(acc.inputs)
    if u is None:
        return np.zeros(m)
    v = np.atleast_1d(np.asarray(u, dtype=float)).ravel()
    if v.shape != (m,) or not np.all(np.isfinite(v)):
        raise ParameterError(
            f"{what} must be {m} finite number(s), one per input {list(acc.input_names)}: "
            + repr(u)
        )
    return v


def to_nlsys(model=None, theta=None, *, name: str | None = None):
    """The nonlinear model as a python-control ``NonlinearIOSystem``.

    Parameters
    ----------
    model : optional
        Default: the paper's cylinder.
    theta : optional
        Parameters (SI numbers, a mapping with units, or None for Figure 2).
    name : str, optional
        System name (default: the model's).

    Returns
    -------
    control.NonlinearIOSystem
        States, inputs and outputs named as the model's (the cylinder: states
        ``s, p_m, p+, p-`` [m, kg m/s, Pa, Pa], input ``u`` [m], outputs ``p+, p-, f, s``
        [Pa, Pa, N, m]); no inputs for an autonomous model. The right-hand side is the
        simulator's (guarded square roots); it is not frozen outside Ω, so check the
        region yourself (``symhyd.simulate`` reports the escape).

    Examples
    --------
    >>> from symhyd.numeric.control_systems import to_nlsys
    >>> sys = to_nlsys()
    >>> sys.ninputs, sys.noutputs, sys.input_labels
    (1, 4, ['u'])
    """
    import control

    acc = model_access(model)
    th = np.asarray(_theta(acc, theta), dtype=float)
    f, y = _evaluator(acc)
    m = len(acc.inputs)

    def updfcn(t, x, u, params):
        return f(x, np.atleast_1d(u)[:m], th)

    def outfcn(t, x, u, params):
        return y(x, np.atleast_1d(u)[:m], th)

    return control.nlsys(
        updfcn,
        outfcn,
        states=list(acc.state_names),
        inputs=list(acc.input_names),
        outputs=list(acc.output_names),
        name=name or acc.name,
    )


@dataclass(frozen=True)
class OperatingPoint:
    """An equilibrium of the model.

    Attributes
    ----------
    x : ndarray
        State [SI], in the model's state order.
    u : float or ndarray
        Input [SI]: a float for a single-input model, else one value per input.
    theta : tuple
        Parameters [SI].
    residual : float
        max_i |f_i(x, u)| / x_scale_i [1/s]: how far from an equilibrium.
    inside : bool
        x is inside Ω (closed boundary).
    state_names : tuple of str
    """

    x: np.ndarray
    u: float
    theta: tuple
    residual: float
    inside: bool
    state_names: tuple

    def as_dict(self) -> dict:
        return {
            "x": dict(zip(self.state_names, map(float, self.x), strict=True)),
            "u": self.u,
            "residual": self.residual,
            "inside": self.inside,
        }


def operating_point(
    model=None,
    theta=None,
    *,
    s0: float | None = None,
    u=None,
    fix: dict | None = None,
    guess=None,
    tol: float = 1e-12,
    max_iter: int = 50,
) -> OperatingPoint:
    """An equilibrium f(x, u) = 0 near ``guess``, with some states pinned.

    The equilibria of a closed valve form a family (the chamber pressures only need the
    force balance A+ p+ = A- p-), so the solution is the one a minimum-norm Newton
    iteration (Gauss-Newton with the pseudo-inverse, in scaled states) reaches from the
    guess: the nearest equilibrium to first order.

    Parameters
    ----------
    model, theta : optional
        Default: the cylinder at Figure 2.
    s0 : float, optional
        Value of the first state (the cylinder's piston position s [m]): shorthand for
        ``fix={<first state>: s0}``.
    u : float or sequence, optional
        Input held at the equilibrium [SI], one value per input (default 0: the
        cylinder's valve closed).
    fix : dict, optional
        State name -> value [SI] kept fixed.
    guess : sequence, optional
        Start of the iteration (default: the paper's test state x(0), with the fixed
        states set).
    tol : float
        Convergence: residual (scaled by the state scales, per unit time) below tol.

    Returns
    -------
    OperatingPoint

    Raises
    ------
    ParameterError
        Unknown state names, or no convergence (the message says how far it got).
    """
    acc = model_access(model)
    th = np.asarray(_theta(acc, theta), dtype=float)
    uv = _u_vector(acc, u, "u")
    fix = dict(fix or {})
    if s0 is not None:
        fix[acc.state_names[0]] = float(s0)
    unknown = sorted(set(fix) - set(acc.state_names))
    if unknown:
        raise ParameterError(f"fix: unknown state name(s) {unknown}; allowed {acc.state_names}")
    x = np.array(acc.test_initial_state(th) if guess is None else guess, dtype=float)
    idx = {n: i for i, n in enumerate(acc.state_names)}
    for n, v in fix.items():
        x[idx[n]] = float(v)
    free = [i for i, n in enumerate(acc.state_names) if n not in fix]
    xs = acc.state_scale(th)
    F = acc.rhs_function()
    xsym = ca.SX.sym("x", len(x))
    J = ca.Function("state_jacobian", [xsym], [ca.jacobian(F(xsym, uv, th), xsym)])
    res = math.inf
    for _ in range(max_iter):
        fx = np.asarray(F(x, uv, th), dtype=float).ravel()
        res = float(np.max(np.abs(fx / xs)))
        if res <= tol:
            break
        # Scaled Gauss-Newton step on the free states (minimum norm: lstsq).
        Jx = np.asarray(J(x), dtype=float)[:, free] * xs[free] / xs[:, None]
        dz = np.linalg.lstsq(Jx, -fx / xs, rcond=1e-12)[0]
        x[free] += dz * xs[free]
    else:
        raise ParameterError(
            f"operating_point did not converge in {max_iter} iterations "
            f"(scaled residual {res:.3g} > tol = {tol}); give another guess or fix"
        )
    margins = np.asarray(acc.margins_function()(x, th, 1e-9), dtype=float).ravel()
    inside = all(
        (mk > 0) if is_open else (mk >= 0)
        for mk, is_open in zip(margins, acc.open_faces, strict=True)
    )
    u_out = float(uv[0]) if uv.size == 1 else uv.copy()
    return OperatingPoint(x.copy(), u_out, tuple(map(float, th)), res, inside, acc.state_names)


def input_gain(model, theta, x_op, u_op=None, branch: str | None = None) -> np.ndarray:
    """∂f/∂u at (x_op, u_op); for an input at 0 the one-sided limit of the chosen branch.

    Parameters
    ----------
    model, theta
        As :func:`linearize`.
    x_op : sequence of float
        State [SI].
    u_op : float or sequence, optional
        Inputs [SI] (default 0), one per input (a float for a single-input model).
    branch : {None, "pos", "neg"}
        Side of the limit for the inputs that are 0 (see the module docstring).

    Returns
    -------
    ndarray
        Shape (n,) for a single-input model, (n, m) otherwise (column j: ∂f/∂u_j).

    Raises
    ------
    ParameterError
        ``branch`` not in :data:`BRANCHES`; a branch given at u_op ≠ 0 that is not the
        sign of u_op; or ``branch=None`` at an input 0 where the two one-sided limits
        differ (the message gives both).
    """
    acc = model_access(model)
    th = np.asarray(_theta(acc, theta), dtype=float)
    if branch not in BRANCHES:
        raise ParameterError(f"branch = {branch!r} is not known: allowed {list(BRANCHES)}")
    uo = _u_vector(acc, u_op)
    n, m = len(acc.states), len(acc.inputs)
    usym = ca.SX.sym("u", m)
    x = np.asarray(x_op, dtype=float)
    dfdu = ca.Function("dfdu", [usym], [ca.jacobian(acc.rhs_function()(x, usym, th), usym)])
    nonzero = uo[uo != 0.0]
    if branch is not None and nonzero.size and np.any((nonzero > 0) != (branch == "pos")):
        raise ParameterError(
            f"branch = {branch!r} contradicts u_op = {u_op!r}: away from u = 0 the "
            "branch is the sign of u (leave branch=None)"
        )
    B = np.zeros((n, m))
    for j in range(m):

        def at(v, j=j):
            w = uo.copy()
            w[j] = v
            return np.asarray(dfdu(w), dtype=float)[:, j]

        if uo[j] != 0.0:
            B[:, j] = at(uo[j])
            continue
        pos, neg = at(_U_SIDE), at(-_U_SIDE)
        if branch == "pos":
            B[:, j] = pos
        elif branch == "neg":
            B[:, j] = neg
        else:
            scale = np.maximum(np.abs(pos), np.abs(neg))
            if not np.all(np.abs(pos - neg) <= 1e-12 * np.where(scale > 0, scale, 1.0)):
                name = acc.input_names[j]
                raise ParameterError(
                    f"branch = None at {name} = 0, but the one-sided input gains differ here "
                    f"({name} -> 0+: {pos.tolist()}, {name} -> 0-: {neg.tolist()}); choose "
                    "branch='pos' or 'neg'"
                )
            B[:, j] = 0.5 * (pos + neg)
    return B[:, 0] if m == 1 else B


def linearize(model=None, theta=None, x_op=None, u_op=None, *, branch: str | None = None):
    """The linearization at (x_op, u_op) as a python-control ``StateSpace``.

    d(δx)/dt = A δx + B δu, δy = C δx + D δu with A = ∂f/∂x, C = ∂y/∂x, D = ∂y/∂u and
    B = ∂f/∂u (at u_op = 0: the one-sided limit of ``branch``; see the module docstring).

    Parameters
    ----------
    model, theta : optional
        Default: the cylinder at Figure 2.
    x_op : sequence or OperatingPoint, optional
        Default: (0, 0, P/2, P/2) for the cylinder at θ, the point of the paper's (12).
        An :class:`OperatingPoint` supplies its input too. For other models: the center
        of Ω's box (:meth:`ModelAccess.linearization_point`).
    u_op : float or sequence, optional
        Inputs at the operating point [SI] (default 0), one per input.
    branch : {None, "pos", "neg"}

    Returns
    -------
    control.StateSpace
        Named states, inputs and outputs as :func:`to_nlsys` (B is n×m, D is k×m);
        ``sys.name`` is ``"<model>_linearized[_<branch>]"``.

    Examples
    --------
    >>> from symhyd.numeric.control_systems import linearize
    >>> G = linearize()  # the cylinder at Figure 2, the paper's (12)
    >>> G.A.shape, G.B.shape, G.input_labels
    ((4, 4), (4, 1), ['u'])
    """
    acc = model_access(model)
    if isinstance(x_op, OperatingPoint):
        theta = x_op.theta if theta is None else theta
        u_op = x_op.u
        x_op = x_op.x
    th = np.asarray(_theta(acc, theta), dtype=float)
    if x_op is None:
        x_op = acc.linearization_point(th)
    x = np.asarray(x_op, dtype=float)
    n = len(acc.states)
    if x.shape != (n,) or not np.all(np.isfinite(x)):
        raise ParameterError(f"x_op must be {n} finite numbers {acc.state_names}, got {x_op!r}")
    uo = _u_vector(acc, u_op)
    m = len(acc.inputs)
    xsym, usym = ca.SX.sym("x", n), ca.SX.sym("u", m)
    F, Y = acc.rhs_function(), acc.output_function()
    y = Y(xsym, usym, th)
    # A at u_op itself: the valve terms B(x, u) u and their x-derivatives vanish as u -> 0.
    jac = ca.Function(
        "linearization",
        [xsym, usym],
        [ca.jacobian(F(xsym, usym, th), xsym), ca.jacobian(y, xsym), ca.jacobian(y, usym)],
    )
    A, C, D = (np.asarray(M, dtype=float) for M in jac(x, uo))
    B = input_gain(acc, th, x, uo, branch).reshape(n, m)
    return _state_space(
        A,
        B,
        C,
        D.reshape(len(acc.outputs), m),
        states=list(acc.state_names),
        inputs=list(acc.input_names),
        outputs=list(acc.output_names),
        name=f"{acc.name}_linearized" + (f"_{branch}" if branch else ""),
    )


def _state_space(A, B, C, D, *, inputs, **names):
    import control

    if B.shape[1] > 0 or D.shape[0] == 0:
        return control.ss(A, B, C, D, inputs=inputs, **names)
    # No inputs (an autonomous model): python-control 0.10 stores an empty D as 0 x 0 and
    # then refuses k x 0 (python-control#1176). Build it with a zero placeholder input and
    # drop that input again.
    sys = control.ss(A, np.zeros((A.shape[0], 1)), C, np.zeros((C.shape[0], 1)), **names)
    sys.B, sys.D = B, D
    sys.set_inputs(0)
    return sys


def bode_gains(sys, frequencies, input: int = 0) -> np.ndarray:
    """|G(j 2π f)| of a StateSpace per output, shape (n_freq, n_outputs).

    Parameters
    ----------
    sys : control.StateSpace
    frequencies : array
        f [Hz] (or [1/t*] for a nondimensional system), > 0.
    input : int
        Index of the input (default the first).
    """
    f = np.atleast_1d(np.asarray(frequencies, dtype=float))
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ParameterError("frequencies must be finite and > 0 [Hz or 1/t*]")
    resp = sys.frequency_response(2.0 * math.pi * f)
    mag = np.asarray(resp.magnitude)  # (n_out, n_in, n_freq)
    if not 0 <= input < mag.shape[1]:
        raise ParameterError(f"input = {input!r} is out of range: 0 .. {mag.shape[1] - 1}")
    return mag[:, input, :].T


def bode_figure(sys, frequencies, *, units=None, title: str | None = None, input: int = 0):
    """A Bode magnitude/phase figure of every output of ``sys`` (matplotlib Figure).

    Parameters
    ----------
    sys : control.StateSpace
    frequencies : array
        f [Hz] or [1/t*].
    units : sequence of str, optional
        Unit of each output per unit input (axis labels), e.g. ``("Pa/m", ...)``.
    title : str, optional
        Figure title (default: the system's name).
    input : int
        Index of the input (default the first).
    """
    import matplotlib.pyplot as plt

    f = np.atleast_1d(np.asarray(frequencies, dtype=float))
    resp = sys.frequency_response(2.0 * math.pi * f)
    if not 0 <= input < sys.ninputs:
        raise ParameterError(f"input = {input!r} is out of range: 0 .. {sys.ninputs - 1}")
    mag, phase = np.asarray(resp.magnitude)[:, input, :], np.asarray(resp.phase)[:, input, :]
    names = sys.output_labels
    units = list(units) if units is not None else ["1"] * len(names)
    fig, axes = plt.subplots(2, len(names), figsize=(3.2 * len(names), 5), squeeze=False)
    for k, name in enumerate(names):
        axes[0, k].loglog(f, mag[k])
        axes[0, k].set_ylabel(f"|G_{name}| [{units[k]}]")
        axes[1, k].semilogx(f, np.degrees(np.unwrap(phase[k])))
        axes[1, k].set_ylabel(f"arg G_{name} [deg]")
        axes[1, k].set_xlabel("frequency f [Hz]")
        axes[0, k].grid(True, which="both", alpha=0.3)
        axes[1, k].grid(True, which="both", alpha=0.3)
    fig.suptitle(title or sys.name)
    fig.tight_layout()
    return fig


def _theta(acc: ModelAccess, theta):
    return acc.theta(theta)
