"""The model card: a model plus what the workflow needs to know beyond its equations.

A :class:`ModelCard` travels with a model through every layer (experiment, sweep, map,
identification, hand-over). It holds, besides the :class:`PortHamiltonianModel` itself:

* the default **unity set** of its scaling (or ``None``: derive one from the model);
* the experiment's **initial state** as expressions of the parameters (or ``None``: the
  operating point at u = 0, solved from the declaration);
* the **driven input** of the experiment and its **amplitude** in scaled units;
* the **outputs** that FIT compares (default: the model's declared outputs);
* optional **nominal parameter values** [SI] with their **source**.

Library models and models in a user's file get theirs the same way: a library module
returns its card, and :func:`load_model` reads ``FILE.py:NAME`` where NAME is a model, a
card, or a function returning either. Nothing here knows a model by its name, and a
parameter never gets a value by matching its name: a value missing from the card is an
error that names the parameter (:meth:`ModelCard.theta`).
"""

from __future__ import annotations

import importlib.util
import math
import sys
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import sympy as sp

from symhyd.errors import ParameterError
from symhyd.symbolic.phmodel import PortHamiltonianModel

__all__ = ["DEFAULT_AMPLITUDE", "ModelCard", "as_card", "is_file_spec", "known_card", "load_model"]

#: Scaled amplitude of the experiment's input when a card does not give one (the paper's
#: A_u* = 0.01, Section IV-B).
DEFAULT_AMPLITUDE = 0.01


@dataclass(frozen=True)
class ModelCard:
    """A model and what the workflow needs to know about it beyond its equations.

    Parameters
    ----------
    model : PortHamiltonianModel
        The declaration (H, J, R, g, drift, Ω, units, outputs).
    nominal : mapping of str to float, optional
        Nominal parameter values [SI], keyed by parameter name. Parameters left out have no
        nominal value: a command that needs one asks for it.
    nominal_source : str
        Where the nominal values come from (a paper's figure, a data sheet).
    unity : sequence of str, optional
        The default unity set of the structure-preserving scaling (parameter names made 1).
        ``None``: derive one (:meth:`unity_set`).
    initial_state : sequence of sympy expressions, optional
        The experiment's x(0), one expression per state in the model's parameters.
        ``None``: the operating point at u = 0 (:meth:`initial_state_exprs`).
    driven_input : str, optional
        Name of the input the experiment drives. ``None``: the model's first input.
    amplitude : float
        Amplitude of the driven input in scaled units (A_u*), > 0.
    fit_outputs : sequence of str, optional
        Names of the declared outputs that FIT compares. ``None``: all declared outputs.
    description : str
        One line for listings.
    code_name : str, optional
        File and C-symbol prefix of the model's generated code. ``None``: the model's name.
    fit_variables : mapping of str to str, optional
        Name of a FIT output's data variable in a results file (output name -> variable
        name); outputs left out get ``fit_<output>`` (:meth:`fit_variable`).

    Examples
    --------
    >>> import sympy as sp
    >>> import symhyd as sh
    >>> from symhyd.models.card import ModelCard
    >>> m, c, k = sp.symbols("m c k", positive=True)
    >>> q, p, F = sp.symbols("q p F", real=True)
    >>> model = sh.PortHamiltonianModel(
    ...     name="msd", states={q: "m", p: "kg*m/s"}, inputs={F: "N"},
    ...     parameters={m: "kg", c: "N*s/m", k: "N/m"},
    ...     H=p**2 / (2 * m) + k * q**2 / 2, J=sp.Matrix([[0, 1], [-1, 0]]),
    ...     R=sp.diag(0, c), g=sp.Matrix([0, 1]), outputs={"q": (q, "m")})
    >>> card = ModelCard(model, nominal={"m": 1.0, "c": 0.4, "k": 4.0}, nominal_source="test")
    >>> card.theta()
    (1.0, 0.4, 4.0)
    >>> card.x0(card.theta()).tolist()
    [0.0, 0.0]
    """

    model: PortHamiltonianModel
    nominal: Mapping[str, float] = field(default_factory=dict)
    nominal_source: str = ""
    unity: Sequence[str] | None = None
    initial_state: Sequence[Any] | None = None
    driven_input: str | None = None
    amplitude: float = DEFAULT_AMPLITUDE
    fit_outputs: Sequence[str] | None = None
    description: str = ""
    code_name: str | None = None
    fit_variables: Mapping[str, str] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.model, PortHamiltonianModel):
            raise ParameterError(
                f"a model card needs a PortHamiltonianModel, got {type(self.model).__name__}"
            )
        names = self.model.parameter_names
        nominal = dict(self.nominal or {})
        unknown = [k for k in nominal if k not in names]
        if unknown:
            raise ParameterError(
                f"model {self.model.name!r}: nominal values for unknown parameter(s) {unknown}; "
                f"its parameters are {list(names)}"
            )
        for key, value in nominal.items():
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise ParameterError(
                    f"model {self.model.name!r}: nominal {key} must be a number, got {value!r}"
                ) from None
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(
                    f"model {self.model.name!r}: nominal {key} must be finite and > 0, got {v!r}"
                )
            nominal[key] = v
        # Frozen and hashable: a tuple of pairs in parameter order.
        object.__setattr__(self, "nominal", tuple((n, nominal[n]) for n in names if n in nominal))
        if self.unity is not None:
            unity = tuple(str(u) for u in self.unity)
            bad = [u for u in unity if u not in names]
            if bad or len(set(unity)) != len(unity):
                raise ParameterError(
                    f"model {self.model.name!r}: unity set {list(unity)} must name distinct "
                    f"parameters of {list(names)}"
                )
            object.__setattr__(self, "unity", unity)
        if self.initial_state is not None:
            x0 = tuple(sp.sympify(e) for e in self.initial_state)
            if len(x0) != len(self.model.states):
                raise ParameterError(
                    f"model {self.model.name!r}: initial_state has {len(x0)} entries, the model "
                    f"has {len(self.model.states)} states"
                )
            extra = set().union(*(e.free_symbols for e in x0)) - set(self.model.theta)
            if extra:
                raise ParameterError(
                    f"model {self.model.name!r}: initial_state may use parameters only, "
                    f"not {sorted(map(str, extra))}"
                )
            object.__setattr__(self, "initial_state", x0)
        inputs = self.model.input_names
        if self.driven_input is not None and self.driven_input not in inputs:
            raise ParameterError(
                f"model {self.model.name!r}: driven_input {self.driven_input!r} is not one of "
                f"its inputs {list(inputs)}"
            )
        amp = float(self.amplitude)
        if not (math.isfinite(amp) and amp > 0):
            raise ParameterError(f"model {self.model.name!r}: amplitude must be > 0, got {amp!r}")
        object.__setattr__(self, "amplitude", amp)
        if self.fit_outputs is not None:
            fits = tuple(str(o) for o in self.fit_outputs)
            bad = [o for o in fits if o not in self.model.output_names]
            if bad:
                raise ParameterError(
                    f"model {self.model.name!r}: fit_outputs {bad} are not declared outputs "
                    f"{list(self.model.output_names)}"
                )
            object.__setattr__(self, "fit_outputs", fits)
        if self.fit_variables is not None:
            names = dict(self.fit_variables)
            bad = [o for o in names if o not in self.fit_output_names]
            if bad:
                raise ParameterError(
                    f"model {self.model.name!r}: fit_variables names {bad}, which are not FIT "
                    f"outputs {list(self.fit_output_names)}"
                )
            # Frozen and hashable: pairs in FIT-output order.
            pairs = tuple((o, str(names[o])) for o in self.fit_output_names if o in names)
            object.__setattr__(self, "fit_variables", pairs)

    # ---- what the card says ---------------------------------------------------------
    @property
    def name(self) -> str:
        """The model's name."""
        return self.model.name

    @property
    def code_prefix(self) -> str:
        """File and C-symbol prefix of generated code (:attr:`code_name` or the name)."""
        return self.code_name or self.model.name

    @property
    def nominal_values(self) -> dict[str, float]:
        """Nominal values [SI] by parameter name (only the parameters that have one)."""
        return dict(self.nominal)

    def theta(self, values: Mapping[str, float] | None = None) -> tuple[float, ...]:
        """θ [SI] in parameter order: ``values`` over the card's nominal values.

        Parameters
        ----------
        values : mapping of str to float, optional
            Values that override (or supply) the nominal ones.

        Returns
        -------
        tuple of float

        Raises
        ------
        ParameterError
            A parameter with neither a given nor a nominal value (the message names it),
            or a name the model does not have.
        """
        given = dict(values or {})
        unknown = [k for k in given if k not in self.model.parameter_names]
        if unknown:
            raise ParameterError(
                f"model {self.name!r} has no parameter(s) {unknown}; its parameters are "
                f"{list(self.model.parameter_names)}"
            )
        merged = {**self.nominal_values, **given}
        missing = [n for n in self.model.parameter_names if n not in merged]
        if missing:
            raise ParameterError(
                f"model {self.name!r} has no nominal value for parameter(s) {missing}: "
                "give them (e.g. --theta " + ",".join(f"{n}=..." for n in missing) + ")"
            )
        return tuple(float(merged[n]) for n in self.model.parameter_names)

    def unity_set(self) -> tuple[str, ...]:
        """The unity set: the card's, else the first structure-preserving one derived.

        Raises
        ------
        ParameterError
            When no unity set of the model's rank admits a structure-preserving scaling.
        """
        if self.unity is not None:
            return tuple(self.unity)
        return _derived_unity(self.model)

    def initial_state_exprs(self) -> tuple[sp.Expr, ...]:
        """x(0) as expressions of the parameters: the card's, else the operating point at
        u = 0 (states the equilibrium leaves free are 0).

        Raises
        ------
        ParameterError
            When the model has no real operating point at u = 0 that sympy can solve for.
        """
        if self.initial_state is not None:
            return tuple(self.initial_state)
        return _operating_point(self.model)

    def x0(self, theta: Sequence[float]):
        """x(0) [SI] at θ (parameter order): :meth:`initial_state_exprs` evaluated.

        Parameters
        ----------
        theta : sequence of float
            Parameter values in the model's order.

        Returns
        -------
        numpy.ndarray
            One value per state.
        """
        import numpy as np

        f = _x0_function(self.model, self.initial_state_exprs())
        return np.asarray(f(*[float(v) for v in theta]), dtype=float).reshape(-1)

    @property
    def driven_input_index(self) -> int:
        """Index of the driven input in the model's inputs (0 by default).

        Raises
        ------
        ParameterError
            For a model without inputs.
        """
        if not self.model.inputs:
            raise ParameterError(f"model {self.name!r} has no inputs to drive")
        if self.driven_input is None:
            return 0
        return self.model.input_names.index(self.driven_input)

    @property
    def fit_output_names(self) -> tuple[str, ...]:
        """The outputs FIT compares (all declared outputs by default)."""
        if self.fit_outputs is not None:
            return tuple(self.fit_outputs)
        return tuple(self.model.output_names)

    def fit_variable(self, output: str) -> str:
        """The data variable of ``output``'s FIT in a results file (``fit_<output>`` unless
        the card names it, as the paper's file names the FIT of ``f`` ``fit_force``)."""
        return dict(self.fit_variables or ()).get(output, f"fit_{output}")

    def as_dict(self) -> dict:
        """A JSON-ready summary (recorded in results files, printed by ``symhyd models``)."""
        try:
            x0 = [str(e) for e in self.initial_state_exprs()]
        except ParameterError as exc:
            x0 = f"not derived: {exc}"
        return {
            "model": self.name,
            "description": self.description or self.model.description,
            "parameters": list(self.model.parameter_names),
            "nominal": self.nominal_values,
            "nominal_source": self.nominal_source,
            "unity": list(self.unity) if self.unity is not None else "derive",
            "initial_state": x0,
            "driven_input": self.model.input_names[self.driven_input_index]
            if self.model.inputs
            else None,
            "amplitude": self.amplitude,
            "fit_outputs": list(self.fit_output_names),
            **({"fit_variables": dict(self.fit_variables)} if self.fit_variables else {}),
        }


@cache
def _x0_function(model: PortHamiltonianModel, exprs: tuple):
    return sp.lambdify(list(model.theta), list(exprs), modules="math")


@cache
def _derived_unity(model: PortHamiltonianModel) -> tuple[str, ...]:
    from symhyd.symbolic.groups import enumerate_unity_sets

    # Prefer unity sets of the storage and supply parameters, so that the dissipation ones
    # (in R or the drift) stay as groups, as D* does for the cylinder and d* = d/sqrt(m k)
    # for the mass-damper-spring; ties keep the enumeration's order.
    dissipative = {
        str(sym)
        for sym in sp.Matrix(model.R).free_symbols
        | (sp.Matrix(model.drift).free_symbols if model.drift is not None else set())
        if sym in set(model.theta)
    }
    admitting = [tuple(str(u) for u in r.unity) for r in enumerate_unity_sets(model) if r.admits]
    if admitting:
        return min(admitting, key=lambda unity: len(dissipative.intersection(unity)))
    raise ParameterError(
        f"model {model.name!r}: no unity set admits a structure-preserving scaling; "
        "give one (unity=...)"
    )


@cache
def _operating_point(model: PortHamiltonianModel) -> tuple[sp.Expr, ...]:
    x = list(model.x)
    f = sp.Matrix(model.rhs).subs({u: 0 for u in model.u})
    f = f.applyfunc(lambda e: sp.piecewise_fold(e))
    try:
        solutions = sp.solve(list(f), x, dict=True)
    except (NotImplementedError, ValueError, TypeError):
        solutions = []
    if not solutions and all(e == 0 for e in f.subs({v: 0 for v in x})):
        return tuple(sp.Integer(0) for _ in x)
    for sol in solutions:
        point = [sp.sympify(sol.get(v, 0)).subs({w: 0 for w in x}) for v in x]
        if all(e.is_real is not False for e in point):
            return tuple(sp.simplify(e) for e in point)
    raise ParameterError(
        f"model {model.name!r}: no operating point at u = 0 could be solved for; give the "
        "card an initial_state"
    )


# ---- registry of cards and loading a user's file -------------------------------------
# Keyed by the model object, not its value: two files may declare equal equations with
# different cards (nominal values, unity set), and a bare model must get the card it came
# with, never another file's. id() plus a weak reference, so a freed model's id reused by a
# new object is not mistaken for it.
_CARDS: dict[int, tuple[weakref.ref, ModelCard]] = {}


def _remember(card: ModelCard) -> ModelCard:
    key = id(card.model)
    entry = _CARDS.get(key)
    if entry is None or entry[0]() is not card.model:
        _CARDS[key] = (
            weakref.ref(card.model, lambda _, k=key, cards=_CARDS: cards.pop(k, None)),
            card,
        )
        return card
    return entry[1] if entry[1] == card else card


def known_card(model: PortHamiltonianModel) -> ModelCard | None:
    """The card a model arrived with (through a library factory or :func:`load_model`).

    By identity first. A model built again with equal equations gets the card of its equal
    only when every remembered card of an equal model is the same card; otherwise None
    (the caller then uses the library's card or a default one).
    """
    entry = _CARDS.get(id(model))
    if entry is not None and entry[0]() is model:
        return entry[1]
    equal = [c for ref, c in list(_CARDS.values()) if ref() is not None and c.model == model]
    if equal and all(c == equal[0] for c in equal[1:]):
        return equal[0]
    return None


def as_card(value: Any, origin: str = "value") -> ModelCard:
    """A card from a model, a card, or a callable returning either (``origin`` names it in
    the error)."""
    if callable(value) and not isinstance(value, (ModelCard, PortHamiltonianModel)):
        try:
            value = value()
        except ParameterError:
            raise
        except Exception as exc:  # a user's function: report it in one line
            raise ParameterError(
                f"{origin}: calling it failed: {type(exc).__name__}: {exc}"
            ) from None
    if isinstance(value, ModelCard):
        return _remember(value)
    if isinstance(value, PortHamiltonianModel):
        return known_card(value) or ModelCard(value)
    raise ParameterError(
        f"{origin} is a {type(value).__name__}, not a PortHamiltonianModel, a ModelCard or a "
        "function returning one"
    )


def is_file_spec(text: str) -> bool:
    """Whether ``--model`` text names a user's file (``FILE.py`` or ``FILE.py:NAME``)."""
    head = text.rsplit(":", 1)[0] if ":" in text else text
    return head.endswith(".py")


def load_model(spec: str) -> ModelCard:
    """The card of the model named by ``FILE.py:NAME`` (or ``FILE.py`` with one model).

    NAME is a model, a card, or a function returning either. The file runs as a module of
    its own (its folder is not added to ``sys.path``).

    Parameters
    ----------
    spec : str
        ``path/to/file.py:NAME``; ``path/to/file.py`` takes the file's only model or card.

    Returns
    -------
    ModelCard

    Raises
    ------
    ParameterError
        A missing or unreadable file, an error while running it, a missing name, or a
        value that is not a model (one line naming ``--model``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from symhyd.models.card import load_model
    >>> src = '''
    ... import sympy as sp, symhyd as sh
    ... m, k = sp.symbols("m k", positive=True); q, p, F = sp.symbols("q p F", real=True)
    ... def spring():
    ...     return sh.PortHamiltonianModel(name="spring", states={q: "m", p: "kg*m/s"},
    ...         inputs={F: "N"}, parameters={m: "kg", k: "N/m"},
    ...         H=p**2/(2*m) + k*q**2/2, J=sp.Matrix([[0, 1], [-1, 0]]), R=sp.zeros(2),
    ...         g=sp.Matrix([0, 1]))
    ... '''
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "my_model.py"
    >>> _ = path.write_text(src)
    >>> load_model(f"{path}:spring").name
    'spring'
    """
    text = str(spec)
    if ":" in text and text.rsplit(":", 1)[0].endswith(".py"):
        file, name = text.rsplit(":", 1)
    else:
        file, name = text, None
    path = Path(file).expanduser()
    if not file.endswith(".py"):
        raise ParameterError(f"--model {text!r}: expected FILE.py:NAME or a library model name")
    if not path.is_file():
        raise ParameterError(f"--model {text!r}: no such file {str(path)!r}")
    module = _load_file(path.resolve(), path.stat().st_mtime_ns)
    if name:
        if not hasattr(module, name):
            found = sorted(_candidates(module))
            raise ParameterError(
                f"--model {text!r}: {path.name} has no name {name!r}"
                + (f"; models there: {found}" if found else "")
            )
        return as_card(getattr(module, name), f"--model {text!r}")
    found = _candidates(module)
    if len(found) != 1:
        raise ParameterError(
            f"--model {text!r}: name the model as {file}:NAME"
            + (f" (candidates: {sorted(found)})" if found else f" ({path.name} defines none)")
        )
    return as_card(next(iter(found.values())), f"--model {text!r}")


def _candidates(module) -> dict[str, Any]:
    return {
        k: v
        for k, v in vars(module).items()
        if isinstance(v, (ModelCard, PortHamiltonianModel)) and not k.startswith("_")
    }


@cache
def _load_file(path: Path, mtime_ns: int):
    # One module per (file, version): a user's edited file is read again.
    mod_name = f"symhyd_user_model_{abs(hash((str(path), mtime_ns)))}"
    spec = importlib.util.spec_from_file_location(mod_name, path)
    if spec is None or spec.loader is None:
        raise ParameterError(f"--model: cannot read {str(path)!r} as a Python file")
    module = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = module
    try:
        spec.loader.exec_module(module)
    except ParameterError as exc:
        del sys.modules[mod_name]
        raise ParameterError(f"--model {path.name}: {exc}") from None
    except SyntaxError as exc:
        del sys.modules[mod_name]
        raise ParameterError(
            f"--model {path.name}: syntax error at line {exc.lineno}: {exc.msg}"
        ) from None
    except BaseException as exc:  # a user's file: any failure is one line
        del sys.modules[mod_name]
        if isinstance(exc, KeyboardInterrupt):
            raise
        raise ParameterError(
            f"--model {path.name}: running it failed: {type(exc).__name__}: {exc}"
        ) from None
    return module
