"""The paper's experiment on a library variant: (D*, A*, P*) plus the variant's extra groups.

A variant (``symhyd models``) is the paper's cylinder plus parameters (C_i, C_e, F_c, v_s,
tau, K). Under Proposition 1's scaling each added parameter becomes one group (C_i*, ...),
so a point of the variant's experiment is (D*, A*, P*, f*) and the extra groups; every
other parameter is unity (θ_special). The experiment is the paper's (Section IV-A/B):

* initial state: the cylinder's X_s⁻¹ x(0) (from :func:`symhyd.experiment.point.test_setup`,
  derived there, not typed), the spool (if any) at rest;
* input A_u* sin(2π f* t*) on [0, 5/f*] (the spool *reference* for the servo valve);
* the nonlinear model by :func:`symhyd.numeric.simulation.simulate` (numerical existence,
  escape time and face);
* the linearized model: the variant linearized by AD at the paper's reference point
  (s, p_m, p±) = (0, 0, P*/2, P*/2), spool 0, u → 0⁺ (one-sided valve gain, READING-NOTES
  §4): for the cylinder this is the paper's (12); for a variant it is (12) plus the
  linearized additions (leaks, friction slope F_c*/v_s*, spring, spool lag). Solved exactly
  from x̂(0) = x(0) (affine term included);
* FIT of (p+, p−, f, s) over [0, T_e].

Groups not given are held at :data:`GROUP_DEFAULTS`: 0 for C_i*, C_e*, F_c*, K* and tau*
(the paper's model), v_s* = 1e-4. A group at 0 is the paper's cylinder: the run uses the
variant's declaration with that parameter substituted by 0 (:func:`reduced_model`), and for
tau* = 0 (a singular limit of the lag) the variant without the servo valve.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from functools import cache

import numpy as np

from symhyd.errors import ParameterError
from symhyd.limits import MAX_SWEEP_POINTS

__all__ = [
    "GROUP_DEFAULTS",
    "GROUP_FORMULAS",
    "DEFAULT_VARIANT_METHOD",
    "VariantPoint",
    "extra_groups",
    "group_key",
    "groups_help",
    "linearization",
    "parse_group_axis",
    "parse_groups",
    "reduced_model",
    "reference_point",
    "registry_name",
    "resolve_groups",
    "run_variant_point",
    "test_state",
]

#: Default value of each extra group when a point or sweep does not give it. 0 is the paper's
#: model; v_s* only matters when F_c* > 0 (1e-4: about 4.5 mm/s at Figure 2's scales, where
#: L/T_s = 45 m/s).
GROUP_DEFAULTS: dict[str, float] = {
    "C_i": 0.0,
    "C_e": 0.0,
    "F_c": 0.0,
    "v_s": 1e-4,
    "K": 0.0,
    "tau": 0.0,
}

#: Closed form of each group under Proposition 1 (for axis labels and NetCDF attributes).
GROUP_FORMULAS: dict[str, str] = {
    "C_i": "C_i* = C_i sqrt(M b/(A+^3 L)), internal leakage",
    "C_e": "C_e* = C_e sqrt(M b/(A+^3 L)), external leakage",
    "F_c": "F_c* = F_c/(b A+), Coulomb friction force",
    "v_s": "v_s* = v_s sqrt(M/(L b A+)), friction regularization velocity",
    "K": "K* = K L/(b A+), load spring",
    "tau": "tau* = tau sqrt(b A+/(M L)), spool time constant",
}

#: Integration method of the variants' experiment, as of the paper cylinder's: the compiled
#: Rosenbrock method (a sweep then runs each chunk's whole experiment in C).
DEFAULT_VARIANT_METHOD = "rosenbrock"

#: The cylinder's parameters: everything else in a library model is an extra group.
_BASE = ("M", "D", "L", "A+", "A-", "b", "C", "P")
#: Parameters whose value 0 removes a state (the singular limit is the model without it).
_SINGULAR_AT_ZERO = {"tau": "x_v"}
#: Small spool/valve opening for the one-sided gain at u -> 0+ (READING-NOTES §4).
_ONE_SIDED = 1e-15


def group_key(name: str) -> str:
    """``"K*"``, ``"Kstar"`` or ``"K"`` -> ``"K"``."""
    for suffix in ("*", "star"):
        if name.endswith(suffix) and name[: -len(suffix)] in GROUP_DEFAULTS:
            return name[: -len(suffix)]
    return name


def extra_groups(model) -> tuple[str, ...]:
    """Names of the model's parameters beyond the cylinder's 8 (its extra groups)."""
    return tuple(n for n in model.parameter_names if n not in _BASE)


def resolve_groups(model, groups: Mapping[str, float] | None) -> dict[str, float]:
    """The model's extra groups: given ones (``"K*"`` or ``"K"``) over :data:`GROUP_DEFAULTS`.

    Raises
    ------
    ParameterError
        For a group the model does not have, or a negative / non-finite value.
    """
    extra = extra_groups(model)
    out = {n: GROUP_DEFAULTS[n] for n in extra}
    for raw, value in (groups or {}).items():
        key = group_key(raw)
        if key not in extra:
            raise ParameterError(
                f"--group/--axis {raw}: model {model.name} has the extra groups "
                f"{[g + '*' for g in extra] or 'none'}"
            )
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"--group/--axis {raw} must be a number, got {value!r}") from None
        if not math.isfinite(v) or v < 0:
            raise ParameterError(f"--group/--axis {raw} = {value!r} is out of range: allowed >= 0")
        if key == "v_s" and v == 0:
            raise ParameterError(
                "--group/--axis v_s* = 0 is out of range: allowed > 0 (tanh(v/v_s))"
            )
        out[key] = v
    return out


def parse_groups(text: str | None) -> dict[str, float]:
    """``"K*=0.5,C_i*=0.01"`` -> ``{"K": 0.5, "C_i": 0.01}`` (values checked later)."""
    from symhyd.validation import name_value_pairs

    out: dict[str, float] = {}
    for name, value in name_value_pairs(text, "--group", "K*=0.5").items():
        try:
            out[group_key(name)] = float(value)
        except ValueError:
            raise ParameterError(f"--group {name} must be a number, got {value!r}") from None
    return out


def parse_group_axis(text: str) -> tuple[str, list[float]]:
    """``"K*=0:5:11"`` (START:STOP:NUM, ends included, as the sweep's other axes) or
    ``"K*=0,0.5,5"`` -> ``("K", [values])``; values checked by :func:`resolve_groups`."""
    if "=" not in text:
        raise ParameterError(f"--axis {text!r}: write NAME=START:STOP:NUM or NAME=V1,V2,...")
    name, spec = (s.strip() for s in text.split("=", 1))
    try:
        if ":" in spec:
            start, stop, num = spec.split(":")
            n = int(num)
            # NUM within the sweep's limit before linspace allocates (symhyd/limits.py).
            if n < 1 or n > MAX_SWEEP_POINTS or float(start) > float(stop):
                raise ValueError
            values = list(np.linspace(float(start), float(stop), n))
        else:
            values = [float(v) for v in spec.split(",") if v.strip()]
    except ValueError:
        raise ParameterError(
            f"--axis {text!r}: {name} must be START:STOP:NUM (1 <= NUM <= "
            f"{MAX_SWEEP_POINTS:.3g}, START <= STOP) "
            "or a comma list of numbers"
        ) from None
    if not values:
        raise ParameterError(f"--axis {text!r}: no values")
    return group_key(name), values


@cache
def reduced_model(model, zero: tuple[str, ...]):
    """``model`` with the parameters in ``zero`` set to 0 and removed from its parameters.

    A parameter in :data:`_SINGULAR_AT_ZERO` (tau) also removes its state: the library
    model without that addition is built instead (the lag's tau -> 0 limit is u = x_v).
    """
    import sympy as sp

    from symhyd.symbolic.phmodel import PortHamiltonianModel

    if not zero:
        return model
    if any(z in _SINGULAR_AT_ZERO for z in zero):
        model = _without_servo(model)
        zero = tuple(z for z in zero if z not in _SINGULAR_AT_ZERO)
        if not zero:
            return model
    subs = {model.params[z]: sp.S.Zero for z in zero}

    def mat(m):
        return sp.ImmutableMatrix(m).xreplace(subs)

    return PortHamiltonianModel(
        name=model.name + "_without_" + "_".join(zero),
        states=model.states,
        inputs=model.inputs,
        parameters=tuple(v for v in model.parameters if v.name not in zero),
        H=model.H.xreplace(subs),
        J=mat(model.J),
        R=mat(model.R),
        g=mat(model.g),
        drift=mat(model.drift),
        domain=tuple((f, e.xreplace(subs)) for f, e in model.domain),
        outputs=tuple((o, e.xreplace(subs), u) for o, e, u in model.outputs),
        description=f"{model.description} with {', '.join(zero)} = 0",
    )


def _without_servo(model):
    """The library model with the same additions as ``model`` except the servo valve."""
    from symhyd.models import get

    if model.name == "cylinder_servo_valve":
        return get("cylinder")
    if model.name == "cylinder_extended":
        from symhyd.models.extended import add_all_but_servo
        from symhyd.models.hydraulic_cylinder.model import cylinder

        return add_all_but_servo(cylinder())
    raise ParameterError(f"tau* = 0: model {model.name} has no servo valve to remove")


@dataclass
class VariantPoint:
    """The experiment at one point of a variant (all times nondimensional, t*).

    Attributes
    ----------
    model : str
        Registry name.
    Dstar, Astar, Pstar, freq : float
    groups : dict
        The extra groups used (name without the star -> value).
    exists : bool
        Numerical existence on [0, 5/f*].
    escape_time : float or None
    escape_reason : str or None
        Face crossed (``s_upper``, ``p_minus_high``, ...).
    fit : dict
        FIT [%] of ``p_plus``, ``p_minus``, ``force``, ``s`` over [0, T_e].
    status, message : str
        The simulator's.
    """

    model: str
    Dstar: float
    Astar: float
    Pstar: float
    freq: float
    groups: dict
    exists: bool
    escape_time: float | None
    escape_reason: str | None
    fit: dict = field(default_factory=dict)
    status: str = ""
    message: str = ""

    def as_dict(self) -> dict:
        """Plain-Python dict (JSON-ready: NaN FITs become None; groups named with a star)."""
        d = asdict(self)
        d["groups"] = {f"{k}*": v for k, v in self.groups.items()}
        d["fit"] = {k: (None if math.isnan(v) else v) for k, v in self.fit.items()}
        return d

    def to_json(self, **kwargs) -> str:
        return json.dumps(self.as_dict(), allow_nan=False, **kwargs)


def groups_help() -> str:
    """One line listing the extra groups and their defaults (for --help texts)."""
    return ", ".join(f"{k}*={v:g}" for k, v in GROUP_DEFAULTS.items())


def _theta(model, Dstar, Astar, Pstar, groups) -> dict[str, float]:
    th = {n: 1.0 for n in model.parameter_names}
    th.update({"D": Dstar, "A-": Astar, "P": Pstar})
    th.update({k: v for k, v in groups.items() if k in th})
    return th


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


def run_variant_point(
    model,
    Dstar: float,
    Astar: float,
    Pstar: float,
    freq: float,
    groups: Mapping[str, float] | None = None,
    *,
    amplitude: float | None = None,
    periods: float | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    boundary: str = "closed",
    method: str = DEFAULT_VARIANT_METHOD,
) -> VariantPoint:
    """The paper's experiment on a library variant at (D*, A*, P*, f*) and its extra groups.

    Parameters
    ----------
    model : PortHamiltonianModel or str
        A library model (``symhyd models``) or its name.
    Dstar, Astar, Pstar, freq : float
        D* > 0, 0 < A* <= 1, P* > 0, f* > 0.
    groups : mapping, optional
        Extra groups by name (``"K*"`` or ``"K"``); missing ones at :data:`GROUP_DEFAULTS`.
    amplitude, periods : float, optional
        A_u* and the test period in input periods (defaults of
        :func:`symhyd.experiment.point.test_setup`: 0.01 and 5).
    rtol, atol : float, optional
        Simulator tolerances (its defaults).
    boundary : {"closed", "open"}
        Boundary convention of Ω.
    method : {"rosenbrock", "cvodes"}
        Integration method of :func:`~symhyd.numeric.simulation.simulate` (default
        :data:`DEFAULT_VARIANT_METHOD`, the compiled Rodas5P; its first use per reduced
        model builds the model's C library, ~3 s, kept on disk).

    Returns
    -------
    VariantPoint
    """
    from symhyd.experiment.point import DEFAULT_AMPLITUDE, DEFAULT_PERIODS
    from symhyd.models import resolve
    from symhyd.numeric.fit import FIT_KEYS, fit_outputs, fit_step
    from symhyd.numeric.functions import outputs
    from symhyd.numeric.signals import sine
    from symhyd.numeric.simulation import DEFAULT_ATOL, DEFAULT_RTOL, simulate

    full = resolve(model)
    name = registry_name(full)
    g = resolve_groups(full, groups)
    zero = tuple(k for k, v in g.items() if v == 0.0)
    m = reduced_model(full, zero)
    th = _theta(m, Dstar, Astar, Pstar, g)
    x0 = test_state(m, th)
    f = float(freq)
    # The paper's test period [0, 5/f*] on the FIT grid of step ~ fit_step(f*), as symhyd point.
    T_u = (DEFAULT_PERIODS if periods is None else periods) / f
    t = np.linspace(0.0, T_u, max(1, round(T_u / fit_step(f))) + 1)
    u = sine(DEFAULT_AMPLITUDE if amplitude is None else amplitude, f)
    sim = simulate(
        m,
        th,
        x0,
        u,
        t,
        rtol=DEFAULT_RTOL if rtol is None else rtol,
        atol=DEFAULT_ATOL if atol is None else atol,
        boundary=boundary,
        method=method,
    )
    n = len(sim.t)
    fits = {k: math.nan for k in FIT_KEYS}
    if n >= 2:
        A, B, c = linearization(m, th)
        xhat = _affine_linear_response(A, B, c, x0, u, t[:n])
        y = outputs(m, sim.x, th)
        y_hat = outputs(m, xhat, th)
        fits = fit_outputs(y, y_hat)
    te = sim.escape_time
    return VariantPoint(
        model=name,
        Dstar=float(Dstar),
        Astar=float(Astar),
        Pstar=float(Pstar),
        freq=float(freq),
        groups=g,
        exists=sim.exists,
        escape_time=None if te is None else float(te),
        escape_reason=sim.escape_reason,
        fit={k: float(v) for k, v in fits.items()},
        status=sim.status,
        message=sim.message,
    )


def reference_point(model, P) -> tuple[np.ndarray, np.ndarray]:
    """(x_op, u_op) of :func:`linearization`: (0, 0, P/2, P/2), extra states and u at the
    one-sided opening 1e-15. ``P`` may be an array (then one row per value)."""
    P = np.asarray(P, dtype=float)
    n_extra = len(model.states) - 4
    x_op = np.zeros((*P.shape, 4 + n_extra))
    x_op[..., 2] = x_op[..., 3] = P / 2
    x_op[..., 4:] = _ONE_SIDED
    return x_op, np.full((*P.shape, len(model.inputs)), _ONE_SIDED)


def linearization(model, theta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, c) of x̂' = A x̂ + B u + c: the model linearized at the paper's reference point.

    The point is (s, p_m, p+, p−) = (0, 0, P/2, P/2), extra states 0, u = 0; derivatives by
    AD at a 1e-15 opening of the valve/spool (the one-sided gain C sqrt(P/2), READING-NOTES
    §4; AD exactly at 0 gives B = 0). c = f(x_op, u_op) − A x_op − B u_op (0 for the library
    models, whose additions vanish or are linear at the point). For the cylinder this is (12).
    """
    from symhyd.numeric.functions import linear_matrices

    th = dict(zip(model.parameter_names, model.theta_values(theta), strict=True))
    x_op, u_op = reference_point(model, th["P"])
    A, B, _, _ = linear_matrices(model, th, x_op, u_op)
    B = np.ravel(B)
    f_op = np.asarray(_rhs_value(model, x_op, u_op, th), dtype=float).ravel()
    return A, B, f_op - A @ x_op - B * u_op[0]


def test_state(model, theta) -> np.ndarray:
    """The paper's test state x(0) = (0, 0, P/2, (A+/A-) P/2) (Section IV-A), spool at rest.

    Evaluated at θ_special (unity M, L, A+, b, C, so X_s = I) this *is* X_s⁻¹ x(0) =
    (0, 0, P*/2, P*/(2A*)) by Theorem 1 (READING-NOTES §1), not the printed A* P*/2.
    """
    th = dict(zip(model.parameter_names, model.theta_values(theta), strict=True))
    P, ratio = th["P"], th["A+"] / th["A-"]
    return np.array([0.0, 0.0, P / 2, ratio * P / 2] + [0.0] * (len(model.states) - 4))


def _rhs_value(model, x, u, theta):
    from symhyd.numeric.functions import rhs_function, theta_vector

    return rhs_function(model)(x, u, theta_vector(model, theta))


def registry_name(model) -> str:
    """The registry name of a library model (its own name for a model not in the registry)."""
    from symhyd.models import get, names

    for n in names():
        if n.replace("-", "_") == model.name and get(n) == model:
            return n
    return model.name


test_state.__test__ = False  # not a pytest test
