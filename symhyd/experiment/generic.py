"""The paper's experiment for any model, read from its card.

The groups are the parameters that the card's structure-preserving scaling leaves
(``derive_scaling(card.model, card.unity_set())``; its θ_special maps every unity parameter
to 1 and every other one to its group). A point of the experiment is one value per group
and a test frequency f*; the model runs at θ = θ_special(groups), i.e. in its scaled
representation (Theorem 1), so every number below is nondimensional:

* initial state: the card's x(0) expression evaluated at θ_special, which *is* X_s⁻¹ x(0)
  (Theorem 1; for the cylinder (0, 0, P*/2, P*/(2A*)));
* input: A_u* sin(2π f* t*) on the card's driven input (amplitude ``card.amplitude``), the
  other inputs 0, on [0, periods/f*];
* the nonlinear model by :func:`symhyd.numeric.simulation.simulate` (numerical existence,
  escape face and time);
* the linearized model at the center of Ω's box (:func:`symhyd.numeric.domain.operating_point`)
  and u = 0: the symbolic linearization that :func:`symhyd.numeric.functions.linear_matrices`
  gives by default (one-sided limits on a switching surface; for the cylinder exactly the
  paper's (12), so the cylinder card's experiment is the paper chunk's, bit for bit). Where
  the one-sided gains differ (no symbolic linearization), AD with the driven input and the
  states in a switching condition of the right-hand side at a 1e-15 opening: the gain at
  u → 0⁺. Solved exactly from x̂(0) = x(0), affine term included;
* FIT of the card's outputs over [0, T_e].

A group at 0 removes its parameter: the model runs with it substituted by 0
(:func:`zero_card`); a 0 that makes the right-hand side singular is refused.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache

import numpy as np
import sympy as sp

from symhyd.errors import ParameterError
from symhyd.experiment.card_plan import (
    ONE_SIDED,
    CardPlan,
    linear_rows_of,
    reference_rows,
    theta_special,
)

__all__ = [
    "ONE_SIDED",
    "Group",
    "card_plan",
    "store_plan",
    "experiment_groups",
    "default_group_values",
    "group_of",
    "linear_rows",
    "linearization",
    "reference_point",
    "symbolic_linearization",
    "resolve_values",
    "theta_of",
    "zero_card",
    "card_limit",
]


@dataclass(frozen=True)
class Group:
    """One group of a card's experiment.

    Attributes
    ----------
    parameter : str
        The parameter it replaces in θ_special (``"A-"``).
    label : str
        The scaling's group name (``"A*"``).
    coord : str
        Its coordinate name in a results file (``"Astar"``).
    formula : str
        The group as a monomial of the parameters (``"A_{-}/A_{+}"``).
    """

    parameter: str
    label: str
    coord: str
    formula: str


def _coord_name(label: str) -> str:
    stem = label[:-1] if label.endswith("*") else label
    return re.sub(r"\W", "_", stem) + "star"


def _scaling(card):
    # The card's scaling, derived once for every layer (the one adapter's).
    from symhyd.numeric.model_groups import card_scaling

    sc, why = card_scaling(card)
    if sc is None:
        raise ParameterError(why)
    return sc


@cache
def _group_facts(card) -> tuple[tuple[tuple[str, str, str, str], ...], str]:
    # The groups as plain strings and why there are none (""), kept on disk
    # (symhyd.cache): a warm worker derives no scaling (about 1 s of sympy for the
    # cylinder). They depend on the model and the card's unity set only, so a user model
    # from a file is keyed the same way.
    from symhyd.cache import cached, model_fingerprint

    def compute():
        from symhyd.numeric.model_groups import card_scaling
        from symhyd.symbolic.scaling import group_names

        sc, why = card_scaling(card)
        if sc is None:
            return (), why
        unity = set(sc.unity or ())
        nonunity = [n for n in card.model.parameter_names if n not in unity]
        labels = group_names(nonunity)
        rows = tuple(
            (n, labels[n], _coord_name(labels[n]), str(sc.theta_special[n])) for n in nonunity
        )
        return rows, ""

    # The declared unity set (None: derived, then by the model alone).
    unity = None if card.unity is None else tuple(card.unity)
    return cached("experiment_groups", (model_fingerprint(card.model), unity), compute)


@cache
def experiment_groups(card) -> tuple[Group, ...]:
    """The groups of ``card``'s experiment, in parameter order.

    Parameters
    ----------
    card : ModelCard

    Returns
    -------
    tuple of Group

    Examples
    --------
    >>> from symhyd.models import get_card
    >>> from symhyd.experiment.generic import experiment_groups
    >>> [g.label for g in experiment_groups(get_card("cylinder-spring-load"))]
    ['D*', 'A*', 'P*', 'K*']
    """
    rows, why = _group_facts(card)
    if why:
        raise ParameterError(why)
    return tuple(Group(*r) for r in rows)


def group_of(card, text: str) -> Group:
    """The group that ``text`` names: its parameter (``K``, ``A-``), its label (``K*``,
    ``A*``), its coordinate (``Kstar``) or the parameter with a star (``A-*``).

    Raises
    ------
    ParameterError
        Naming the groups the card has.
    """
    key = str(text).strip()
    for g in experiment_groups(card):
        if key in (g.parameter, g.label, g.coord, g.parameter + "*", g.parameter + "star"):
            return g
    raise ParameterError(
        f"group {key}: model {card.name!r} has the groups "
        f"{[g.label for g in experiment_groups(card)]}"
    )


def default_group_values(card) -> dict[str, float]:
    """Each group's value at the card's nominal parameters (groups whose formula uses a
    parameter without a nominal value are left out), keyed by parameter name."""
    sc = _scaling(card)
    nominal = card.nominal_values
    subs = {card.model.params[k]: v for k, v in nominal.items()}
    out = {}
    for g in experiment_groups(card):
        expr = sc.theta_special[g.parameter]
        if expr.free_symbols <= set(subs):
            out[g.parameter] = float(expr.xreplace(subs))
    return out


def resolve_values(card, given: Mapping[str, float] | None, free=()) -> dict[str, float]:
    """One value per group (keyed by parameter name): ``given`` over the card's nominal
    groups; the groups in ``free`` (axes) need none.

    Raises
    ------
    ParameterError
        A group the card lacks, a negative or non-finite value, or a group with neither a
        given nor a nominal value (the message names it).
    """
    out = default_group_values(card)
    for raw, value in (given or {}).items():
        g = group_of(card, raw)
        out[g.parameter] = check_group_value(g, value)
    free = {group_of(card, f).parameter for f in free}
    missing = [
        g.label
        for g in experiment_groups(card)
        if g.parameter not in out and g.parameter not in free
    ]
    if missing:
        raise ParameterError(
            f"model {card.name!r}: group(s) {missing} have no value (the card has no nominal "
            "value for their parameters): give --group "
            + ",".join(f"{m}=..." for m in missing)
            + " or sweep them with --axis"
        )
    return out


def check_group_value(g: Group, value) -> float:
    """``value`` as a float >= 0 (one line naming the group otherwise)."""
    if isinstance(value, bool):
        raise ParameterError(f"group {g.label} = {value!r} is a bool: allowed a number")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"group {g.label} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0:
        raise ParameterError(f"group {g.label} = {value!r} is out of range: allowed >= 0")
    return v


@cache
def zero_card(card, zero: tuple[str, ...]):
    """``card`` with the parameters in ``zero`` set to 0 and removed from its model.

    Raises
    ------
    ParameterError
        If a 0 makes the right-hand side or an output singular (division by the group).
    """
    from symhyd.models.card import ModelCard
    from symhyd.symbolic.phmodel import PortHamiltonianModel

    if not zero:
        return card
    model = card.model
    subs = {model.params[z]: sp.S.Zero for z in zero}

    def mat(m):
        return sp.ImmutableMatrix(m).xreplace(subs)

    bad = sp.ImmutableMatrix(model.rhs).xreplace(subs).has(sp.zoo, sp.nan, sp.oo, -sp.oo)
    if bad:
        labels = {g.parameter: g.label for g in experiment_groups(card)}
        raise ParameterError(
            f"group {', '.join(labels.get(z, z) for z in zero)} = 0 is out of range for model "
            f"{card.name!r}: the right-hand side is singular there (allowed > 0)"
        )
    reduced = PortHamiltonianModel(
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
    x0 = [sp.sympify(e).xreplace(subs) for e in card.initial_state_exprs()]
    return ModelCard(
        reduced,
        nominal={k: v for k, v in card.nominal_values.items() if k not in zero},
        nominal_source=card.nominal_source,
        unity=card.unity_set(),
        initial_state=x0,
        driven_input=reduced.input_names[card.driven_input_index],
        amplitude=card.amplitude,
        fit_outputs=card.fit_output_names,
        fit_variables=card.fit_variables,
        description=card.description,
    )


def point_card(card, values: Mapping[str, float], reduce=None):
    """The card a point runs on: ``card`` with its zero groups removed (``reduce(card,
    zero)`` if given, else :func:`card_limit`)."""
    zero = tuple(k for k, v in values.items() if v == 0.0)
    if not zero:
        return card
    return (reduce or card_limit)(card, zero)


def card_limit(card, zero: tuple[str, ...]):
    """The card at the limit of the parameters in ``zero`` -> 0: a parameter the card names
    singular (:attr:`~symhyd.models.card.ModelCard.singular_limits`, a lag's τ) gives the
    card of its limit; the other zeros are substituted (:func:`zero_card`)."""
    for z in zero:
        limit = card.singular_limit(z)
        if limit is not None:
            rest = tuple(x for x in zero if x != z and x in limit.model.parameter_names)
            return card_limit(limit, rest) if rest else limit
    return zero_card(card, zero)


def theta_of(card, values: Mapping[str, float]) -> np.ndarray:
    """θ_special in ``card``'s parameter order: 1 for unity, the group value otherwise
    (values keyed by parameter name; names the model lacks are ignored)."""
    return theta_special(card.name, card.model.parameter_names, card.unity_set(), values)


@cache
def _switching_states(model) -> tuple[int, ...]:
    # States in a condition of the right-hand side (a valve's sign of opening): AD exactly
    # on the switching surface gives the one-sided gain of neither side. Kept on disk: a
    # warm process does not build the right-hand side's sympy expressions for it.
    from symhyd.cache import cached, model_fingerprint

    return cached("switching_states", (model_fingerprint(model),), lambda: _switching(model))


def _switching(model) -> tuple[int, ...]:
    syms = set()
    for e in sp.ImmutableMatrix(model.rhs):
        for pw in e.atoms(sp.Piecewise):
            for _, c in pw.args:
                syms |= getattr(c, "free_symbols", set())
        for fn in (sp.sign, sp.Heaviside, sp.Abs):
            for a in e.atoms(fn):
                syms |= a.free_symbols
    return tuple(i for i, v in enumerate(model.states) if v.symbol in syms)


def operating_build(model):
    """``build`` of the center of Ω's box as a function of θ (one vector argument), for
    :func:`symhyd.cache.cached_function`."""

    def build():
        from symhyd.numeric.domain import operating_point

        return [list(model.theta)], list(operating_point(model))

    return build


@cache
def _operating_function(model):
    from symhyd.cache import cached_function, model_fingerprint

    # math, not numpy: a scalar call per point, without lambdify's numpy namespace (~0.15 s
    # once per process); its source kept on disk, so a warm process derives no Ω box.
    return cached_function("operating_point", (model_fingerprint(model),), operating_build(model))


def reference_point(
    card, theta: np.ndarray, opening: float = ONE_SIDED
) -> tuple[np.ndarray, np.ndarray]:
    """(x_op, u_op) of the AD linearization at the rows of ``theta`` (k, q) -> (k, n), (k, m).

    x_op: the center of Ω's box, the switching states that are 0 there at ``opening``
    (1e-15); u_op: the driven input at ``opening``, the others 0.
    """
    model = card.model
    return reference_rows(
        theta, _operating_function(model), _switching_states(model), len(model.states),
        len(model.inputs), card.driven_input_index, opening,
    )  # fmt: skip


@cache
def symbolic_linearization(model):
    """The casadi function ``theta -> (A, B, C, D)`` of the symbolic linearization at the
    center of Ω's box and u = 0 (:func:`symhyd.numeric.functions.linearized_function`), or
    None where the one-sided gains differ (then :func:`linearization` uses AD at the
    opening)."""
    from symhyd.numeric.functions import linearized_function

    try:
        return linearized_function(model)
    except ParameterError:
        return None


def linear_rows(card, theta: np.ndarray):
    """(A (k, n, n), B (k, n, m), x_op (k, n), u_op (k, m)) of the linearization at the rows
    of ``theta`` (k, q): the symbolic one at (center of Ω, u = 0), else AD at
    :func:`reference_point`; one mapped casadi call each."""
    from symhyd.numeric.functions import linearization_function

    m = card.model
    symbolic = symbolic_linearization(m)
    return linear_rows_of(
        theta, symbolic=symbolic,
        automatic=linearization_function(m) if symbolic is None else None,
        operating=_operating_function(m), switching=_switching_states(m),
        n_states=len(m.states), n_inputs=len(m.inputs), driven=card.driven_input_index,
    )  # fmt: skip


@cache
def card_plan(card) -> CardPlan:
    """The :class:`~symhyd.experiment.card_plan.CardPlan` of ``card``: what its compiled
    experiment needs, as plain data (derived pieces from :mod:`symhyd.cache`)."""
    from symhyd.cache import function_source, model_fingerprint
    from symhyd.experiment.generic_results import fit_variables
    from symhyd.numeric.domain import margin_function, scale_function
    from symhyd.numeric.functions import (
        linearization_function,
        output_matrix_function,
        rhs_function,
    )
    from symhyd.numeric.problem import scaled_problem
    from symhyd.numeric.rosenbrock.source import model_key
    from symhyd.numeric.signals import Sine

    m = card.model
    problem = scaled_problem(m, Sine)
    symbolic = symbolic_linearization(m)
    names = list(m.output_names)
    return CardPlan(
        name=card.name,
        parameter_names=tuple(m.parameter_names),
        unity=tuple(card.unity_set()),
        groups=tuple(g.parameter for g in experiment_groups(card)),
        fit_output_names=tuple(card.fit_output_names),
        fit_variables=fit_variables(card),
        amplitude=float(card.amplitude),
        n_states=len(m.states),
        n_inputs=len(m.inputs),
        driven_input_index=int(card.driven_input_index),
        library_key=model_key(m),
        face_names=tuple(problem.face_names),
        open_faces=tuple(bool(b) for b in problem.open_faces),
        x0_source=x0_source(card),
        operating_source=function_source(
            "operating_point", (model_fingerprint(m),), operating_build(m)
        ),
        x_scale=scale_function(m),
        margins=margin_function(m),
        symbolic=symbolic,
        automatic=linearization_function(m) if symbolic is None else None,
        rhs=rhs_function(m),
        output_matrix=output_matrix_function(m),
        switching=tuple(_switching_states(m)),
        output_rows=tuple(names.index(o) for o in card.fit_output_names),
    )


def store_plan(card) -> str:
    """Store ``card``'s :func:`card_plan` on disk and return its key, a digest of what the
    plan depends on (the model's declaration, the card's x(0), unity set, driven input,
    amplitude and FIT outputs): a process given the key gets the plan without the card
    (:func:`symhyd.experiment.card_plan.stored_plan`)."""
    import hashlib

    from symhyd.cache import model_fingerprint
    from symhyd.experiment.card_plan import stored_plan
    from symhyd.experiment.generic_results import fit_variables

    declared = None if card.initial_state is None else _srepr(card.initial_state)
    parts = (
        model_fingerprint(card.model), declared, tuple(card.unity_set()), card.name,
        card.driven_input_index, repr(float(card.amplitude)), tuple(card.fit_output_names),
        fit_variables(card),
    )  # fmt: skip
    digest = hashlib.sha256(repr(parts).encode()).hexdigest()
    stored_plan(("card", digest), lambda: card_plan(card))
    return digest


def _srepr(exprs) -> str:
    return sp.srepr(tuple(sp.sympify(e) for e in exprs))


def x0_source(card) -> str:
    """The source of the card's x(0)(θ) (:meth:`~symhyd.models.card.ModelCard.x0`: the same
    ``math`` lambdify of :meth:`~symhyd.models.card.ModelCard.initial_state_exprs`), kept
    on disk (:mod:`symhyd.cache`): keyed by the model and the card's declared x(0) (None:
    derived from the model alone)."""
    from symhyd.cache import function_source, model_fingerprint

    m = card.model
    declared = None if card.initial_state is None else _srepr(card.initial_state)

    def build():
        return list(m.theta), list(card.initial_state_exprs())

    return function_source("initial_state", (model_fingerprint(m), declared), build)


def linearization(card, theta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, c) of x̂' = A x̂ + B u + c (module docstring; B: the driven input's column;
    c = f(x_op, u_op) − A x_op − B u_op). For the cylinder this is the paper's (12).

    Parameters
    ----------
    card : ModelCard
    theta : sequence of float
        θ in parameter order.

    Returns
    -------
    A : ndarray (n, n), B : ndarray (n,), c : ndarray (n,)
    """
    from symhyd.numeric.functions import rhs_function

    th = np.asarray(card.model.theta_values(tuple(theta)), dtype=float)
    A_all, B_all, x_op, u_op = linear_rows(card, th[None])
    A, B_full = A_all[0], B_all[0]
    f_op = np.array(rhs_function(card.model)(x_op[0], u_op[0], th), dtype=float).ravel()
    c = f_op - A @ x_op[0] - B_full @ u_op[0]
    return A, B_full[:, card.driven_input_index], c
