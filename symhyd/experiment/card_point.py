"""The experiment of a card at one point, through Python, and its time responses.

:func:`run_generic_point` runs the experiment of :mod:`symhyd.experiment.generic` at one
point of a card's groups with :func:`symhyd.numeric.simulation.simulate` (CVODES, or the
compiled integrator through Python; any right-hand-side backend), in either
representation: ``"nondimensional"`` at θ_special(groups), or ``"original"`` at a physical
θ (the unity parameters at ``base_theta``, each group solved for its own parameter:
:func:`physical_theta`), simulated in SI units on the time grid T_s t* with the input
U_s u*(t/T_s), and reported in scaled units (t*_e = t_e/T_s, states X_s⁻¹x): Theorem 1
says both give the same numbers. :func:`point_time_responses` gives the same run's
outputs over time (the paper's Figures 4 and 5).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from functools import cache

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.generic import (
    _scaling,
    experiment_groups,
    linearization,
    point_card,
    resolve_values,
    theta_of,
)

__all__ = [
    "GenericPoint",
    "original_base",
    "physical_theta",
    "point_time_responses",
    "run_generic_point",
]

REPRESENTATIONS = ("nondimensional", "original")


@dataclass
class GenericPoint:
    """The experiment at one point of a card's groups (times nondimensional, t*).

    Attributes
    ----------
    model : str
    groups : dict
        Group label (``"K*"``) -> value.
    freq : float
    exists : bool
        Numerical existence on [0, periods/f*].
    escape_time : float or None
    escape_reason : str or None
        Face of Ω crossed.
    fit : dict
        FIT [%] of each of the card's FIT outputs (NaN: undefined).
    status, message : str
        The simulator's.
    steps, rhs_evals : int
        Integrator steps and right-hand-side evaluations of the nominal model (-1: unknown).
    n_fit : int
        Grid points in the FIT (the grid up to the escape).
    fit_step : float
        The FIT grid step [t*].
    representation : str
        ``"nondimensional"`` (θ_special) or ``"original"`` (a physical θ; results in scaled
        units either way).
    boundary : str
        The boundary convention the simulator applied.
    """

    model: str
    groups: dict
    freq: float
    exists: bool
    escape_time: float | None
    escape_reason: str | None
    fit: dict = field(default_factory=dict)
    status: str = ""
    message: str = ""
    steps: int = -1
    rhs_evals: int = -1
    n_fit: int = 0
    fit_step: float = math.nan
    representation: str = "nondimensional"
    boundary: str = "closed"

    def as_dict(self) -> dict:
        """Plain-Python dict (JSON-ready: NaN FITs become None)."""
        d = asdict(self)
        d["fit"] = {k: (None if math.isnan(v) else v) for k, v in self.fit.items()}
        return d

    def to_json(self, **kwargs) -> str:
        return json.dumps(self.as_dict(), allow_nan=False, **kwargs)


def original_base(card, base_theta=None) -> tuple[float, ...]:
    """The θ [SI] whose unity parameters the original representation keeps: ``base_theta``
    (checked), else the card's nominal values.

    Raises
    ------
    ParameterError
        A card without nominal values for some parameter and no ``base_theta``; a
        ``base_theta`` of the wrong length or not all > 0.
    """
    names = card.model.parameter_names
    base = base_theta
    if base is None:
        missing = [n for n in names if n not in card.nominal_values]
        if missing:
            raise ParameterError(
                f"representation = 'original' needs a physical θ: model {card.name!r} has "
                f"no nominal value for {missing}; give them on its card (nominal=...) or "
                f"pass base_theta (θ [SI] in the order {list(names)})"
            )
        base = card.theta()
    base = tuple(float(v) for v in base)
    if len(base) != len(names) or not all(math.isfinite(v) and v > 0 for v in base):
        raise ParameterError(
            f"base_theta = {base!r} is out of range: allowed {len(names)} values > 0 "
            f"({list(names)})"
        )
    return base


@dataclass
class _Run:
    """One simulated point: the point's card, θ_special, u*, the grid t*, the simulator's
    result, the states and the linearized states in scaled units, the time scale T_s."""

    card: object
    values: dict
    theta_star: np.ndarray
    u_star: object
    t_star: np.ndarray
    sim: object
    x_star: np.ndarray
    xhat_star: np.ndarray | None
    T_s: float
    X_s: np.ndarray | None

    @property
    def escape_time(self) -> float | None:
        te = self.sim.escape_time
        return None if te is None else float(te) / self.T_s

    def outputs(self, x_star: np.ndarray, t_star: np.ndarray) -> np.ndarray:
        """The FIT outputs (scaled) of the scaled states ``x_star`` at the times ``t_star``."""
        from symhyd.numeric.functions import outputs

        c = self.card
        m = c.model
        cols = [m.output_names.index(k) for k in c.fit_output_names]
        uu = _input_samples(m, c.driven_input_index, self.u_star, t_star)
        return outputs(m, x_star, self.theta_star, uu)[:, cols]


def _simulate_point(
    card,
    values,
    freq,
    *,
    amplitude=None,
    periods=None,
    rtol=None,
    atol=None,
    boundary="closed",
    method="rosenbrock",
    reduce=None,
    boundary_tol=None,
    fit_step=None,
    representation="nondimensional",
    base_theta=None,
    backend=None,
) -> _Run:
    from symhyd.experiment.defaults import DEFAULT_PERIODS
    from symhyd.numeric import fit as _fit  # (the parameter fit_step shadows the function)
    from symhyd.numeric.signals import sine
    from symhyd.numeric.simulation import DEFAULT_ATOL, DEFAULT_RTOL, simulate

    if representation not in REPRESENTATIONS:
        raise ParameterError(
            f"representation = {representation!r} is unknown: allowed "
            + " or ".join(repr(r) for r in REPRESENTATIONS)
        )
    vals = resolve_values(card, values)
    c = point_card(card, vals, reduce)
    th_star = theta_of(c, vals)
    f = float(freq)
    if not (math.isfinite(f) and f > 0):
        raise ParameterError(f"freq = {freq!r} is out of range: allowed f* > 0")
    T_u = (DEFAULT_PERIODS if periods is None else float(periods)) / f
    h = _fit.fit_step(f) if fit_step is None else float(fit_step)
    t_star = np.linspace(0.0, T_u, max(1, round(T_u / h)) + 1)
    u_star = sine(c.amplitude if amplitude is None else float(amplitude), f)
    m = c.model
    T_s, X_s = 1.0, None
    th, u, t = th_star, u_star, t_star
    if representation == "original":
        if c is not card:
            raise ParameterError(
                "representation = 'original' needs every group > 0 (a group at 0 has no "
                "physical parameter value)"
            )
        th = physical_theta(c, vals, original_base(c, base_theta))
        scales = np.array(_original_functions(c)[1](*th), dtype=float)
        nx = len(m.states)
        T_s, X_s = float(scales[0]), scales[1 : 1 + nx]
        U_s = float(scales[1 + nx + c.driven_input_index])
        # u(t) = U_s u*(t / T_s): Theorem 1's input scaling inverted.
        u, t = u_star.scaled(1.0 / T_s, 1.0 / U_s), T_s * t_star
    x0 = c.x0(th)
    inputs = [0.0] * len(m.inputs)
    inputs[c.driven_input_index] = u
    sim = simulate(
        m,
        th,
        x0,
        u if len(inputs) == 1 else inputs,
        t,
        rtol=DEFAULT_RTOL if rtol is None else rtol,
        atol=DEFAULT_ATOL if atol is None else atol,
        boundary=boundary,
        method=method,
        **({} if boundary_tol is None else {"boundary_tol": float(boundary_tol)}),
        **({} if backend is None else {"backend": backend}),
    )
    n = len(sim.t)
    x_star = sim.x if X_s is None else sim.x / X_s
    xhat_star = None
    if n >= 2:
        A, B, cc = linearization(c, th)
        xhat = _affine_linear_response(A, B, cc, x0, u, t[:n])
        xhat_star = xhat if X_s is None else xhat / X_s
    return _Run(c, vals, th_star, u_star, t_star, sim, x_star, xhat_star, T_s, X_s)


def run_generic_point(card, values: Mapping[str, float], freq: float, **options) -> GenericPoint:
    """The experiment of ``card`` at one point (module docstring), through Python.

    Parameters
    ----------
    card : ModelCard
    values : mapping
        Group values by parameter name, label or coordinate (``{"K*": 0.5}``); groups not
        given take the card's nominal ones.
    freq : float
        f* > 0.
    **options
        amplitude : float, optional
            A_u* (default the card's).
        periods : float, optional
            Test period in input periods (default 5).
        rtol, atol, boundary (default ``"closed"``), method (default ``"rosenbrock"``)
            As :func:`symhyd.numeric.simulation.simulate`.
        reduce : callable, optional
            ``reduce(card, zero) -> card`` for groups at 0 (default
            :func:`~symhyd.experiment.generic.zero_card`).
        boundary_tol : float, optional
            As :func:`~symhyd.numeric.simulation.simulate` (default its own).
        fit_step : float, optional
            The FIT grid step [t*] (default :func:`symhyd.numeric.fit.fit_step` (f*),
            rounded so that the grid ends at periods/f*).
        representation : {"nondimensional", "original"}
            See the module docstring (default ``"nondimensional"``).
        base_theta : sequence of float, optional
            With ``"original"``: θ [SI] whose unity parameters are kept (default the
            card's nominal values).
        backend : optional
            The simulator's right-hand-side backend (default its own, casadi).

    Returns
    -------
    GenericPoint

    Raises
    ------
    ParameterError
        A group, frequency or option out of range (one line naming it).

    Examples
    --------
    >>> from symhyd.models import get_card
    >>> from symhyd.experiment.card_point import run_generic_point
    >>> card = get_card("cylinder-spring-load")
    >>> r = run_generic_point(card, {"D*": 2.0, "A*": 0.8, "P*": 0.05, "K*": 0.0}, 0.3)
    >>> r.exists
    True
    """
    return point_of_run(card, _simulate_point(card, values, freq, **options), freq, options)


def point_of_run(card, r: _Run, freq: float, options: Mapping) -> GenericPoint:
    """The :class:`GenericPoint` of a simulated point (``_simulate_point``'s run): the FITs
    of the nominal against the linearized outputs, escape and counts. The explorer keeps
    the run's trajectories and takes its summary from here, so a click simulates once."""
    from symhyd.numeric.fit import fit_outputs

    sim, c = r.sim, r.card
    n = len(sim.t)
    keys = c.fit_output_names
    fits = {k: math.nan for k in keys}
    if r.xhat_star is not None:
        t = r.t_star[:n]
        fits = fit_outputs(r.outputs(r.x_star, t), r.outputs(r.xhat_star, t), keys)
    labels = {g.parameter: g.label for g in experiment_groups(card)}
    t_star = r.t_star
    return GenericPoint(
        model=card.name,
        groups={labels[k]: v for k, v in r.values.items()},
        freq=float(freq),
        exists=sim.exists,
        escape_time=r.escape_time,
        escape_reason=sim.escape_reason,
        fit={k: float(v) for k, v in fits.items()},
        status=sim.status,
        message=sim.message,
        steps=int(sim.steps),
        rhs_evals=int(sim.rhs_evals),
        n_fit=n,
        fit_step=float(t_star[1] - t_star[0]),
        representation=options.get("representation", "nondimensional"),
        boundary=sim.boundary,
    )


def point_time_responses(card, values: Mapping[str, float], freq: float, **options) -> dict:
    """The scaled outputs over time of :func:`run_generic_point`'s run (same options).

    Returns
    -------
    dict
        ``t`` (t* up to the escape, the escape point appended), ``y`` (N, k) the nominal
        FIT outputs (the card's, scaled); ``t_lin``, ``y_lin`` the linearized model on
        the same span [0, T_e]; ``escape_time`` (t*_e or None) and ``escape_reason``.

    Examples
    --------
    >>> from symhyd.models import get_card
    >>> r = point_time_responses(get_card("cylinder"), {"D": 0.0006, "A-": 0.5, "P": 0.07},
    ...     0.3)
    >>> r["escape_reason"], bool(r["t"][-1] == r["escape_time"])
    ('p_minus_high', True)
    """
    r = _simulate_point(card, values, freq, **options)
    sim = r.sim
    n = len(sim.t)
    t = r.t_star[:n]
    y = r.outputs(r.x_star, t)
    y_lin = y if r.xhat_star is None else r.outputs(r.xhat_star, t)
    te = r.escape_time
    if te is not None and sim.x_escape is not None:
        xe = sim.x_escape if r.X_s is None else sim.x_escape / r.X_s
        y = np.vstack([y, r.outputs(np.atleast_2d(xe), np.array([te]))])
        t = np.append(t, te)
    return {
        "t": t,
        "y": y,
        "t_lin": r.t_star[: len(y_lin)],
        "y_lin": y_lin,
        "escape_time": te,
        "escape_reason": sim.escape_reason,
    }


@cache
def _original_functions(card):
    """(inverse, scales) of the original representation: ``inverse(groups, base)`` solves
    each group for its own parameter (the others at ``base``), ``scales(*theta)`` gives
    (T_s, X_s..., U_s...) of the card's scaling, both lambdified once."""
    import sympy as sp

    sc = _scaling(card)
    m = card.model
    gs = experiment_groups(card)
    syms = sp.symbols(f"g0:{len(gs)}", positive=True)
    inverse = []
    for g, s in zip(gs, syms, strict=True):
        own = m.params[g.parameter]
        inverse.append(sp.solve(sp.Eq(sc.theta_special[g.parameter], s), own, dict=True)[0][own])
    th = list(m.theta)
    return (
        sp.lambdify((syms, th), inverse, modules="math"),
        sp.lambdify(th, [sc.T, *sc.X, *sc.U], modules="math"),
    )


def physical_theta(card, values, base) -> np.ndarray:
    """A physical θ [SI] with the groups ``values``: the original representation's θ.

    Parameters
    ----------
    card : ModelCard
    values : mapping
        One value per group, keyed by parameter name (``{"D": 2.0, "A-": 0.8, "P": 0.05}``).
    base : sequence of float
        θ [SI] in parameter order whose unity parameters are kept.

    Returns
    -------
    ndarray
        θ [SI]: the unity parameters at ``base``, each group solved for its own parameter
        (the card's scaling; the other parameters at ``base``).

    Examples
    --------
    >>> from symhyd.models import get_card
    >>> from symhyd.experiment.card_point import physical_theta
    >>> card = get_card("cylinder")
    >>> th = physical_theta(card, {"D": 2.0, "A-": 0.8, "P": 0.05}, card.theta())
    >>> round(float(th[4] / th[3]), 12), round(float(th[7] / th[5]), 12)  # A-/A+, P/b
    (0.8, 0.05)
    """
    inverse, _ = _original_functions(card)
    gs = experiment_groups(card)
    names = card.model.parameter_names
    th = [float(v) for v in base]
    for g, v in zip(gs, inverse([float(values[g.parameter]) for g in gs], th), strict=True):
        th[names.index(g.parameter)] = float(v)
    return np.array(th, dtype=float)


def _affine_linear_response(A, B, c, x0, signal, t):
    """Exact x̂' = A x̂ + B u + c on a uniform grid, u a signal with a linear generator."""
    import scipy.linalg

    S, w0, cu = signal.generator()
    n, nw = A.shape[0], S.shape[0]
    Z = np.zeros((n + nw + 1, n + nw + 1))
    Z[:n, :n] = A
    Z[:n, n : n + nw] = np.outer(B, cu)
    Z[:n, -1] = c
    Z[n : n + nw, n : n + nw] = S
    h = t[1] - t[0]
    Phi = scipy.linalg.expm(Z * h)
    z = np.concatenate([x0, w0, [1.0]])
    out = np.empty((t.size, n))
    for k in range(t.size):
        out[k] = z[:n]
        z = Phi @ z
    return out


def _input_samples(model, index, signal, t):
    from symhyd.numeric.functions import outputs_depend_on_input

    if not outputs_depend_on_input(model):
        return None
    uu = np.zeros((len(t), len(model.inputs)))
    uu[:, index] = [signal(tk) for tk in t]
    return uu
