"""The paper's experiment on a library variant: (D*, A*, P*) plus the variant's extra groups.

A variant (``symhyd models``) is the paper's cylinder plus parameters (C_i, C_e, F_c, v_s,
tau, K). Under Proposition 1's scaling each added parameter becomes one group (C_i*, ...),
so a point of the variant's experiment is (D*, A*, P*, f*) and the extra groups. The
experiment is the one of any model's card (:mod:`symhyd.experiment.generic`, the variant's
card: the cylinder's test state, the spool as driven input, FIT of (p+, p−, f, s)); what
this module adds is the library's knowledge of its variants:

* groups not given are held at :data:`GROUP_DEFAULTS` (0 for C_i*, C_e*, F_c*, K* and tau*:
  the paper's model; v_s* = 1e-4), since a 0 cannot be a card's nominal value;
* tau* = 0 (a singular limit of the lag) runs the variant without the servo valve
  (:func:`variant_reduce`); any other group at 0 is the parameter substituted by 0.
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
    "variant_reduce",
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
        For a model that is not the cylinder or an extension of it, a group the model
        does not have, or a negative / non-finite value.
    """
    missing = [n for n in _BASE if n not in model.parameter_names]
    if missing:
        raise ParameterError(
            f"model {model.name!r} is not the cylinder or one of its variants (no parameter(s) "
            f"{missing}): sweep its own groups with symhyd sweep --model ... --axis GROUP=..."
        )
    extra = extra_groups(model)
    out = {n: GROUP_DEFAULTS[n] for n in extra if n in GROUP_DEFAULTS}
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
    unset = [f"{n}*" for n in extra if n not in out]
    if unset:
        raise ParameterError(
            f"model {model.name!r}: group(s) {unset} have no default value: give --group "
            + ",".join(f"{n}=..." for n in unset)
        )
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


def variant_reduce(card, zero: tuple[str, ...]):
    """The card a variant's point runs on when the groups in ``zero`` are 0 (the
    ``reduce`` of :func:`symhyd.experiment.generic.point_card`).

    A parameter in :data:`_SINGULAR_AT_ZERO` (tau) also removes its state: the library
    model without that addition is run instead (the lag's tau -> 0 limit is u = x_v); the
    other zeros are substituted (:func:`symhyd.experiment.generic.zero_card`).
    """
    from symhyd.experiment.generic import zero_card

    if any(z in _SINGULAR_AT_ZERO for z in zero):
        card = _without_servo(card.model)
        zero = tuple(z for z in zero if z not in _SINGULAR_AT_ZERO)
    return zero_card(card, zero) if zero else card


@cache
def reduced_model(model, zero: tuple[str, ...]):
    """``model`` with the parameters in ``zero`` set to 0 and removed (:func:`variant_reduce`)."""
    from symhyd.models import card_of

    return variant_reduce(card_of(model), tuple(zero)).model


@cache
def _without_servo(model):
    """The card of the library model with the same additions as ``model`` but the servo."""
    from symhyd.models import get_card

    if model.name == "cylinder_servo_valve":
        return get_card("cylinder")
    if model.name == "cylinder_extended":
        from symhyd.models.extended import add_all_but_servo
        from symhyd.models.hydraulic_cylinder.card import variant_card
        from symhyd.models.hydraulic_cylinder.model import cylinder

        return variant_card(add_all_but_servo(cylinder()))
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
        :func:`symhyd.paper.experiment.point.test_setup`: 0.01 and 5).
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
    from symhyd.experiment.card_point import run_generic_point
    from symhyd.models import card_of, resolve

    card = card_of(model)
    full = resolve(card)
    g = resolve_groups(full, groups)
    r = run_generic_point(
        card,
        {"D": Dstar, "A-": Astar, "P": Pstar, **g},
        freq,
        amplitude=amplitude,
        periods=periods,
        rtol=rtol,
        atol=atol,
        boundary=boundary,
        method=method,
        reduce=variant_reduce,
    )
    return VariantPoint(
        model=registry_name(full),
        Dstar=float(Dstar),
        Astar=float(Astar),
        Pstar=float(Pstar),
        freq=float(freq),
        groups=g,
        exists=r.exists,
        escape_time=r.escape_time,
        escape_reason=r.escape_reason,
        fit=_paper_fit_keys(r.fit),
        status=r.status,
        message=r.message,
    )


def _paper_fit_keys(fit: dict) -> dict:
    # The variant's card names the outputs (p_plus, p_minus, f, s); VariantPoint keeps the
    # paper's FIT keys (p_plus, p_minus, force, s), in the same order.
    from symhyd.numeric.fit import FIT_KEYS

    return dict(zip(FIT_KEYS, fit.values(), strict=True))


def reference_point(model, theta) -> tuple[np.ndarray, np.ndarray]:
    """(x_op, u_op) of :func:`linearization` at θ (parameter order or by name): (0, 0, P/2,
    P/2), the spool (if any) and u at the one-sided opening 1e-15
    (:func:`symhyd.experiment.generic.reference_point`)."""
    from symhyd.experiment.generic import reference_point as ref
    from symhyd.models import card_of

    m = card_of(model).model
    x_op, u_op = ref(card_of(model), np.asarray(m.theta_values(theta), dtype=float)[None])
    return x_op[0], u_op[0]


def linearization(model, theta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, c) of x̂' = A x̂ + B u + c: the model linearized at the paper's reference point
    (:func:`symhyd.experiment.generic.linearization` on the variant's card: AD at the
    one-sided opening, READING-NOTES §4). For the cylinder this is the paper's (12).
    """
    from symhyd.experiment.generic import linearization as lin
    from symhyd.models import card_of

    card = card_of(model)
    return lin(card, card.model.theta_values(theta))


def test_state(model, theta) -> np.ndarray:
    """The paper's test state x(0) = (0, 0, P/2, (A+/A-) P/2) (Section IV-A), spool at rest:
    the variant card's initial state. Evaluated at θ_special this *is* X_s⁻¹ x(0) =
    (0, 0, P*/2, P*/(2A*)) by Theorem 1 (READING-NOTES §1)."""
    from symhyd.models import card_of

    card = card_of(model)
    return card.x0(card.model.theta_values(theta))


def registry_name(model) -> str:
    """The registry name of a library model (its own name for a model not in the registry)."""
    from symhyd.models import get, names

    for n in names():
        if n.replace("-", "_") == model.name and get(n) == model:
            return n
    return model.name


test_state.__test__ = False  # not a pytest test
