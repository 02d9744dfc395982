"""What the map tools (design region, tolerance) read about a model.

``symhyd design-region`` and ``symhyd tolerance`` read a sweep map of the
nondimensional groups and translate between physical parameters and groups. Everything
they need from the model goes through :class:`MapModel`:

* the parameter names, units and nominal order;
* the groups and scales as monomials (exponent tables), read off the model's scaling;
* θ -> groups and scales, groups (+ some fixed parameters) -> physical θ;
* the one-point experiment at a group point, used to confirm what the map says by direct
  simulation: the one experiment of the model's card (:mod:`symhyd.experiment.card_point`; in C
  by :func:`symhyd.experiment.generic_points.compiled_points`) for every model. For the
  cylinder it is the paper's :func:`symhyd.paper.experiment.point.run_point`, bit for bit.

:func:`map_model` wraps the paper's cylinder (Proposition 1) and the library models;
:func:`from_card` any model card, with the groups of its own scaling (the groups a generic
sweep file records).
The names, units, groups and scales come from the one adapter between a layer and a model,
:class:`symhyd.numeric.model_access.ModelAccess` (:func:`from_scaling`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cache

from symhyd.errors import ParameterError
from symhyd.experiment.chunks import COMPILED_OPTIONS
from symhyd.numeric.model_groups import monomial_value  # the adapter's (re-exported)

__all__ = [
    "MapModel",
    "map_model",
    "from_scaling",
    "from_card",
    "parse_assignments",
    "monomial_value",
    "monomial_label",
]


@dataclass(frozen=True)
class MapModel:
    """What the map tools know about a model (see the module docstring).

    Attributes
    ----------
    name : str
        Model name (for outputs).
    parameters : tuple of str
        Parameter names in the model's order, e.g. ``("M", "D", ..., "P")``.
    units : dict
        Parameter name -> SI unit string.
    groups : dict
        Group name (``"Dstar"``, ...) -> {parameter: exponent}; each group is the monomial
        Π θ_j^e_j.
    group_symbols : dict
        Group name -> printed symbol (``"D*"``).
    group_axes : tuple of str
        Group names in the order of the sweep axes.
    scales : dict
        Scale name (``"T_s"``, ``"X_s[s]"``, ..., ``"U_s"``) -> {parameter: exponent}
        (a constant factor, if any, in ``scale_factors``).
    scale_units : dict
        Scale name -> SI unit.
    scale_factors : dict
        Scale name -> constant factor of the monomial (1 for Proposition 1).
    point_function : callable
        ``f(*groups, freq, **options)``: the one-point experiment (the card's, giving a
        :class:`~symhyd.experiment.card_point.GenericPoint`: ``exists``, ``escape_time``,
        ``escape_reason``, ``fit``, ...).
    model : object
        The wrapped model value.
    simulates_physical : bool
        The point function can also simulate a physical θ in physical units
        (``representation="original", base_theta=...``); otherwise a direct check runs at
        the groups (the same experiment by Theorem 1).
    card : object
        The model card (None for the paper's MapModels).
    """

    name: str
    parameters: tuple[str, ...]
    units: dict
    groups: dict
    group_symbols: dict
    group_axes: tuple[str, ...]
    scales: dict
    scale_units: dict
    scale_factors: dict = field(default_factory=dict)
    point_function: object = None
    model: object = None
    simulates_physical: bool = True
    card: object = None

    # ---- parameters --------------------------------------------------------------
    def check_names(self, names, what: str = "parameter") -> None:
        """Raise a one-line ParameterError for names the model does not have."""
        bad = [n for n in names if n not in self.parameters]
        if bad:
            raise ParameterError(
                f"unknown {what} {', '.join(repr(b) for b in bad)}; the {self.name} has "
                f"{', '.join(self.parameters)}"
            )

    def theta_mapping(self, theta) -> dict[str, float]:
        """θ as {name: value}, validated: every parameter given, finite and > 0."""
        if not isinstance(theta, Mapping):
            vals = list(theta)
            if len(vals) != len(self.parameters):
                raise ParameterError(
                    f"theta needs {len(self.parameters)} values ({', '.join(self.parameters)}), "
                    f"got {len(vals)}"
                )
            theta = dict(zip(self.parameters, vals, strict=True))
        self.check_names(theta)
        missing = [n for n in self.parameters if n not in theta]
        if missing:
            raise ParameterError(
                f"theta is missing {', '.join(missing)}: give all of {', '.join(self.parameters)}"
            )
        out = {}
        for n in self.parameters:
            v = _positive_float(n, theta[n], self.units[n])
            out[n] = v
        return out

    def theta_tuple(self, theta) -> tuple[float, ...]:
        m = self.theta_mapping(theta)
        return tuple(m[n] for n in self.parameters)

    # ---- groups and scales -------------------------------------------------------
    def group_values(self, theta) -> dict[str, float]:
        """The groups of a physical θ (mapping or sequence)."""
        m = self.theta_mapping(theta)
        return {g: monomial_value(e, m) for g, e in self.groups.items()}

    def scale_values(self, theta) -> dict[str, float]:
        """The scales of a physical θ [SI]."""
        m = self.theta_mapping(theta)
        return {
            s: self.scale_factors.get(s, 1.0) * monomial_value(e, m) for s, e in self.scales.items()
        }

    def group_determines(self, fixed) -> dict[str, dict[str, Fraction]]:
        """For each group, the monomial in the *free* parameters it fixes.

        With the parameters in ``fixed`` given, group g = c · Π_free θ_j^e_j, so a value
        of g fixes the free monomial Π_free θ_j^e_j. It is normalized so that its
        leading exponent is +1 (D* with D, A+, b fixed fixes L/M, not (L/M)^(1/2)).
        """
        self.check_names(fixed, "fixed parameter")
        out = {}
        for g, e in self.groups.items():
            free = {n: x for n, x in e.items() if n not in fixed}
            if free:
                lead = next(iter(free.values()))
                out[g] = {n: x / lead for n, x in free.items()}
            else:
                out[g] = {}
        return out

    def physical_family(self, group_point: Mapping[str, float], fixed: Mapping[str, float]):
        """Values of the free monomials (see :meth:`group_determines`) at a group point."""
        det = self.group_determines(fixed)
        out = {}
        for g, mono in det.items():
            if not mono:
                continue
            e = self.groups[g]
            lead = e[next(iter(mono))]
            const = monomial_value({n: x for n, x in e.items() if n in fixed}, fixed)
            out[monomial_label(mono)] = (group_point[g] / const) ** (1.0 / float(lead))
        return out

    def own_parameters(self) -> dict[str, str]:
        """For each group, a parameter that enters no other group (D for D*, A- for A*, P for
        P*): changing it moves that group alone."""
        out = {}
        for g, e in self.groups.items():
            others = {n for h, f in self.groups.items() if h != g for n in f}
            own = [n for n in e if n not in others]
            if not own:
                raise ParameterError(f"group {g} has no parameter of its own; cannot solve for it")
            # Prefer the parameter with exponent +1 (then the solve is a plain ratio).
            out[g] = sorted(own, key=lambda n: (e[n] != 1, self.parameters.index(n)))[0]
        return out

    def physical_from_groups(self, group_point: Mapping[str, float], base_theta) -> dict:
        """A physical θ with the given groups: each group's own parameter is solved from its
        monomial, every other parameter is kept from ``base_theta``."""
        th = self.theta_mapping(base_theta)
        for g, own in self.own_parameters().items():
            e = self.groups[g]
            rest = monomial_value({n: x for n, x in e.items() if n != own}, th)
            th[own] = (float(group_point[g]) / rest) ** (1.0 / float(e[own]))
        return th

    # ---- experiment --------------------------------------------------------------
    def run_point(self, group_point: Mapping[str, float], freq: float, **options):
        """The one-point experiment at a group point (direct simulation)."""
        args = [float(group_point[g]) for g in self.group_axes]
        return self.point_function(*args, float(freq), **options)

    def run_points(self, group_points, freqs, **options) -> list:
        """:meth:`run_point` at each ``(group_points[i], freqs[i])``: one C call where the
        point function can take many points (the card's), else one call per point.

        Parameters
        ----------
        group_points : sequence of mapping
            Group values keyed by axis name (``{"Dstar": 2.0, ...}``).
        freqs : sequence of float
            f* of each point.
        **options
            As :meth:`run_point` (amplitude, periods, rtol, atol, boundary, method, ...).

        Returns
        -------
        list
            One result per point, each the one the point gives alone.

        Examples
        --------
        >>> from symhyd.design.map_model import map_model
        >>> mm = map_model()
        >>> a, b = mm.run_points([{"Dstar": 0.0006, "Astar": 0.5, "Pstar": 0.07}] * 2, [0.001, 0.3])
        >>> a.escape_reason, round(a.escape_time, 1), b.escape_reason
        ('s_upper', 288.3, 'p_minus_high')
        """
        group_points, freqs = list(group_points), [float(f) for f in freqs]
        many = getattr(self.point_function, "many", None)
        params = getattr(self.point_function, "params", None)
        if many is None or params is None:
            return [
                self.run_point(g, f, **options) for g, f in zip(group_points, freqs, strict=True)
            ]
        values = [
            {p: float(g[a]) for p, a in zip(params, self.group_axes, strict=True)}
            for g in group_points
        ]
        return many(values, freqs, **options)


def monomial_label(exponents: Mapping[str, Fraction]) -> str:
    """A readable monomial: ``{"L": 1, "M": -1}`` -> ``"L/M"``."""
    num, den = [], []
    for n, e in exponents.items():
        e = Fraction(e)
        a = abs(e)
        term = n if a == 1 else f"{n}^({a})" if a.denominator != 1 else f"{n}^{a}"
        (num if e > 0 else den).append(term)
    top = "*".join(num) or "1"
    if not den:
        return top
    return f"{top}/{den[0]}" if len(den) == 1 else f"{top}/({'*'.join(den)})"


def parse_assignments(text: str, what: str = "--theta") -> dict[str, str]:
    """Parse ``NAME=VALUE,NAME=VALUE`` (values kept as strings); errors name the item."""
    out = {}
    for item in (t.strip() for t in str(text).split(",")):
        if not item:
            continue
        if "=" not in item:
            raise ParameterError(f"{what}: {item!r} is not NAME=VALUE")
        k, v = (s.strip() for s in item.split("=", 1))
        if not k:
            raise ParameterError(f"{what}: {item!r} has no parameter name")
        if k in out:
            raise ParameterError(f"{what}: parameter {k!r} given twice")
        out[k] = v
    if not out:
        raise ParameterError(f"{what}: no NAME=VALUE given")
    return out


def _positive_float(name: str, v, unit: str) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"parameter {name} must be a number, got {v!r}") from None
    if not math.isfinite(f) or f <= 0:
        raise ParameterError(f"parameter {name} = {v!r} is out of range: need > 0 [{unit}]")
    return f


def _axis_name(group: str) -> str:
    """The sweep coordinate of a group: ``"D*"`` -> ``"Dstar"``."""
    return group.replace("*", "star")


def from_scaling(model, scaling=None, *, name: str | None = None, point_function=None) -> MapModel:
    """A :class:`MapModel` of a model and one of its scalings (default: its card's).

    The names, units and the groups' and scales' exponent tables are the one adapter's
    (:class:`symhyd.numeric.model_access.ModelAccess`; for another scaling, the same
    :func:`symhyd.numeric.model_groups.scaling_tables` read off it), not typed again here.

    Parameters
    ----------
    model : str, PortHamiltonianModel, ModelCard or ModelAccess
        Anything :func:`symhyd.numeric.model_access.model_access` takes.
    scaling : Scaling, optional
        A scaling of the model; None: the one of the card's unity set.
    name : str, optional
        Name for outputs (default: the model's).
    point_function : callable, optional
        The one-point experiment at a group point (:meth:`MapModel.run_point`).

    Returns
    -------
    MapModel

    Examples
    --------
    >>> mm = from_scaling("cylinder")
    >>> mm.group_axes, mm.group_symbols["Dstar"]
    (('Dstar', 'Astar', 'Pstar'), 'D*')
    """
    from symhyd.numeric.model_access import model_access
    from symhyd.numeric.model_groups import scaling_tables

    acc = model_access(model)
    tab = acc.scaling_tables() if scaling is None else scaling_tables(acc.model, scaling)
    groups = {_axis_name(g): dict(e) for g, e in tab.groups.items()}
    return MapModel(
        name=name or acc.name,
        parameters=acc.parameter_names,
        units=acc.parameter_units,
        groups=groups,
        group_symbols={_axis_name(g): g for g in tab.groups},
        group_axes=tuple(groups),
        scales={k: dict(e) for k, e in tab.scales.items()},
        scale_units=dict(tab.scale_units),
        scale_factors=dict(tab.scale_factors),
        point_function=point_function,
        model=acc.model,
    )


#: Options of the one-point experiment that the card's point function passes on: those of
#: the compiled point (:data:`symhyd.experiment.chunks.COMPILED_OPTIONS`) and the method.
_POINT_OPTIONS = (*COMPILED_OPTIONS, "method")


@dataclass(frozen=True)
class _CardPoint:
    """The one experiment of a card (:mod:`symhyd.experiment.generic`), called with the
    groups in axis order: ``f(*groups, freq, **options) -> GenericPoint``.

    The compiled Rodas5P (the default, ``method="rosenbrock"``) runs the point through
    :func:`symhyd.experiment.generic_points.compiled_points`, in either representation (the
    cylinder's card gives the paper's :func:`~symhyd.paper.experiment.point.run_point` bit for
    bit); another method through :func:`symhyd.experiment.card_point.run_generic_point`.

    Attributes
    ----------
    card : ModelCard
    params : tuple of str
        The parameter whose group each axis is (the card's
        :func:`~symhyd.experiment.generic.experiment_groups`), in axis order.
    labels : tuple of str
        Those groups' labels (``"D*"``), in axis order.
    fit_keys : tuple of str or None
        The names under which the result reports the card's FIT outputs, in their order (a
        map file that names them otherwise); None: the card's own names.
    reduce : callable or None
        ``reduce(card, zero) -> card`` for groups at 0 (None: the generic
        :func:`~symhyd.experiment.generic.zero_card`).
    """

    card: object
    params: tuple
    labels: tuple
    fit_keys: tuple | None = None
    reduce: object = None

    def __call__(self, *args, **options):
        *groups, freq = args
        values = dict(zip(self.params, (float(g) for g in groups), strict=True))
        return self.many([values], [freq], **options)[0]

    def many(self, values, freqs, **options) -> list:
        """The points ``(values[i], freqs[i])`` (values keyed by parameter), in one C call."""
        from symhyd.experiment.card_point import GenericPoint, run_generic_point
        from symhyd.experiment.generic_points import compiled_points

        opts = {k: options[k] for k in _POINT_OPTIONS if options.get(k) is not None}
        method = opts.pop("method", "rosenbrock")
        card = self.card
        labels = dict(zip(self.params, self.labels, strict=True))
        keys = self.fit_keys or card.fit_output_names
        if method != "rosenbrock":
            if opts.get("representation", "nondimensional") != "nondimensional":
                raise ParameterError(
                    f"representation = {opts['representation']!r} needs method = 'rosenbrock' "
                    f"(the compiled experiment); got method = {method!r}"
                )
            opts.pop("representation", None)
            opts.pop("base_theta", None)
            out = []
            for v, f in zip(values, freqs, strict=True):
                r = run_generic_point(card, v, f, method=method, reduce=self.reduce, **opts)
                r.fit = dict(zip(keys, r.fit.values(), strict=True))
                out.append(r)
            return out
        a = compiled_points(
            card, [(v, float(f)) for v, f in zip(values, freqs, strict=True)], opts, self.reduce
        )
        out = []
        for i, (v, f) in enumerate(zip(values, freqs, strict=True)):
            te = float(a.escape_time[i])
            out.append(
                GenericPoint(
                    model=card.name,
                    groups={labels[k]: x for k, x in v.items()},
                    freq=float(f),
                    exists=bool(a.exists[i]),
                    escape_time=None if math.isnan(te) else te,
                    escape_reason=a.escape_reason[i] or None,
                    fit=dict(zip(keys, (float(x) for x in a.fit[i]), strict=True)),
                    status=a.status_name(i),
                    message=str(a.message[i]),
                    steps=int(a.steps[i]),
                    rhs_evals=int(a.rhs_evals[i]),
                    n_fit=int(a.n_fit[i]),
                    fit_step=float(a.fit_step[i]),
                )
            )
        return out


def _paper_format(card, name: str, *, simulates_physical: bool, reduce=None) -> MapModel:
    """The MapModel of a card whose map files are the paper's format (FIT named p_plus,
    p_minus, force, s: :data:`symhyd.numeric.fit.FIT_KEYS`, in the order of the card's FIT
    outputs; no card recorded), its points run by the card's experiment (:class:`_CardPoint`)."""
    import dataclasses

    from symhyd.numeric.fit import FIT_KEYS

    mm = from_card(card)
    return dataclasses.replace(
        mm,
        name=name,
        point_function=dataclasses.replace(mm.point_function, fit_keys=FIT_KEYS, reduce=reduce),
        simulates_physical=simulates_physical,
        card=None,
    )


@cache
def _cylinder() -> MapModel:
    from symhyd.models import DEFAULT, get_card

    # The cylinder's card holds Proposition 1's unity set: its scaling is Proposition 1, and
    # its experiment is the paper's (bit for bit; tests/test_map_model_card_point.py).
    return _paper_format(get_card(DEFAULT), "hydraulic cylinder (paper)", simulates_physical=True)


@cache
def _library(name: str) -> MapModel:
    from symhyd.models import get_card

    # The variants' cards hold Proposition 1's unity set: D*, A*, P* as for the cylinder,
    # one group per added parameter, and their singular limit (tau* = 0). Their maps' checks
    # run in the groups (the physical corners of a variant have no card nominal values to
    # fall back on).
    return _paper_format(get_card(name), name, simulates_physical=False)


def from_card(card) -> MapModel:
    """The :class:`MapModel` of a model card: the groups of its own scaling.

    The groups are those of the generic experiment
    (:func:`symhyd.experiment.generic.experiment_groups`), keyed by their coordinate name in
    a sweep file (``"cstar"``), in the card's parameter order; the direct simulations run
    :func:`symhyd.experiment.card_point.run_generic_point`.

    Parameters
    ----------
    card : ModelCard

    Returns
    -------
    MapModel

    Raises
    ------
    ParameterError
        If the card's model has no scaling of its unity set, or a group with a constant
        factor (the map tools read groups as pure monomials).

    Examples
    --------
    >>> from symhyd.models import get_card
    >>> from symhyd.design.map_model import from_card
    >>> mm = from_card(get_card("cylinder-spring-load"))
    >>> mm.group_axes
    ('Dstar', 'Astar', 'Pstar', 'Kstar')
    >>> sorted((k, str(v)) for k, v in mm.groups["Kstar"].items())
    [('A+', '-1'), ('K', '1'), ('L', '1'), ('b', '-1')]
    """
    from symhyd.experiment.generic import experiment_groups
    from symhyd.numeric.model_access import model_access

    # The groups' monomials are the one adapter's, by the parameter each group replaces.
    acc = model_access(card)
    tab = acc.scaling_tables()
    group_of = dict(zip(acc.parameter_names, tab.theta_map, strict=True))
    model = card.model
    groups, labels, params = {}, {}, []
    for g in experiment_groups(card):
        name = group_of[g.parameter]
        table, factor = dict(tab.groups[name]), tab.group_factors[name]
        if not math.isclose(factor, 1.0, rel_tol=1e-12):
            raise ParameterError(
                f"model {card.name!r}: group {g.label} = {g.formula} has the constant factor "
                f"{factor:g}; the map tools need pure monomials"
            )
        groups[g.coord], labels[g.coord] = table, g.label
        params.append(g.parameter)
    base = from_scaling(acc, name=card.name)
    coords = tuple(groups)
    return MapModel(
        name=card.name,
        parameters=base.parameters,
        units=base.units,
        groups=groups,
        group_symbols=labels,
        group_axes=coords,
        scales=base.scales,
        scale_units=base.scale_units,
        scale_factors=base.scale_factors,
        point_function=_CardPoint(card, tuple(params), tuple(labels.values())),
        model=model,
        simulates_physical=False,
        card=card,
    )


def _is_default(name: str) -> bool:
    # A registered name whose card is the default model's (the paper's cylinder): the
    # registry says which, not the name's spelling.
    from symhyd.models import get_card, names

    return name in names() and get_card(name) is get_card(None)


def map_model(model=None) -> MapModel:
    """The :class:`MapModel` of ``model`` (default: the paper's cylinder).

    Parameters
    ----------
    model : MapModel, ModelCard, str or None
        ``None`` or ``"cylinder"`` for the paper's cylinder; a MapModel is returned as is;
        another library name for the paper's experiment on that variant; a card or
        ``FILE.py:NAME`` for :func:`from_card`.
    """
    if model is None or (isinstance(model, str) and _is_default(model)):
        return _cylinder()
    if isinstance(model, MapModel):
        return model
    from symhyd.models import names
    from symhyd.models.card import ModelCard, is_file_spec

    if isinstance(model, str) and model in names():
        return _library(model)
    if isinstance(model, ModelCard):
        return from_card(model)
    if isinstance(model, str) and is_file_spec(model):
        from symhyd.models import get_card

        return from_card(get_card(model))
    raise ParameterError(
        f"model {model!r} is not supported by the map tools; allowed: {', '.join(names())}"
    )
