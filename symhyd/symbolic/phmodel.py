"""A port-Hamiltonian model declared from sympy objects: the value every layer receives.

    dx/dt = (J(x) − R(x)) ∇H(x) + g(x, u) u + drift(x),   y = g(x, u)ᵀ ∇H(x)

States, inputs and parameters carry SI units (parsed with sympy.physics.units); the
declaration is checked for shape, undeclared symbols and dimensional consistency, and
every mistake is one :class:`~symhyd.errors.ParameterError` line naming the symbol.
g may be Piecewise in the input (a valve that switches with the sign of the spool): its
*branches* are found by evaluating the conditions at the input signs (+, −, 0).
The domain Ω is a set of named faces, expressions that stay ≥ 0 inside; a face name is
the escape reason reported by the simulators.

The model is frozen and hashable, so caches key on it. No casadi here.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from symhyd.errors import ParameterError
from symhyd.symbolic.dimensions import check_declaration_dimensions
from symhyd.symbolic.structure import NOT_APPLICABLE, StructureReport
from symhyd.symbolic.units import UnitError, parse_unit
from symhyd.validation import positive_values

__all__ = [
    "NOT_APPLICABLE",
    "Variable",
    "Branch",
    "StructureReport",
    "PortHamiltonianModel",
    "cancel_if_safe",
]


@dataclass(frozen=True)
class Variable:
    """A state, input or parameter with its SI unit.

    Parameters
    ----------
    symbol : sympy.Symbol
        The symbol in the model's expressions (positive for a parameter).
    unit : str
        Parsed with sympy.physics.units, e.g. ``"m**(5/2)/kg**(1/2)"``.
    name : str
        Plain name used in θ mappings, the CLI, JSON and generated code
        (default ``str(symbol)``).
    description : str
        Free text, shown by ``symhyd models``.

    Raises
    ------
    ParameterError
        Where a model declares it: an unparsable unit names the variable.

    Examples
    --------
    >>> import sympy as sp
    >>> import symhyd as sh
    >>> v = sh.Variable(sp.Symbol("A_p", positive=True), "m**2", name="A+")
    >>> v.name, v.unit
    ('A+', 'm**2')
    """

    symbol: sp.Symbol
    unit: str
    name: str = ""
    description: str = ""

    def __post_init__(self) -> None:
        if not self.name:
            object.__setattr__(self, "name", str(self.symbol))

    @property
    def dimension(self) -> tuple:
        """7-vector of SI base-dimension exponents."""
        return parse_unit(self.unit)[1]


@dataclass(frozen=True)
class Branch:
    """One branch of the model's switched (Piecewise) entries.

    Attributes
    ----------
    label : str
        e.g. ``"u > 0"``.
    signs : tuple of (name, int)
        The sign (+1, −1, 0) of each switching variable (an input, or a state in a
        switched drift) that selects this branch.
    pieces : tuple of (Piecewise, expr)
        Each switched Piecewise in the model and the piece chosen on this branch.
    """

    label: str
    signs: tuple
    pieces: tuple = ()

    def sign(self, name: str) -> int | None:
        """The sign of switching variable ``name`` on this branch (None if it does not switch)."""
        return dict(self.signs).get(name)

    def apply(self, expr):
        """``expr`` with every switched Piecewise replaced by this branch's piece."""
        return sp.sympify(expr).xreplace(dict(self.pieces)) if self.pieces else expr


def cancel_if_safe(e):
    """Put a rational entry over one denominator; leave Piecewise entries alone.

    So that V± cancels in J23·∂H/∂p+ exactly as in a hand calculation, while a Piecewise
    keeps the shape the translators and printers expect.
    """
    return e if e.has(sp.Piecewise) else sp.together(sp.expand(e))


def _variables(kind: str, spec) -> tuple[Variable, ...]:
    if spec is None:
        spec = ()
    if isinstance(spec, Mapping):
        items = []
        for sym, val in spec.items():
            if isinstance(val, Variable):
                items.append(val)
            elif isinstance(val, str):
                items.append(Variable(sym, val))
            elif isinstance(val, Sequence) and val and isinstance(val[0], str):
                items.append(Variable(sym, *val))
            else:
                raise ParameterError(
                    f"{kind} {sym}: give its unit as a string (e.g. 'm'), got {val!r}"
                )
    else:
        items = []
        for val in spec:
            if isinstance(val, Variable):
                items.append(val)
            elif isinstance(val, Sequence) and len(val) >= 2:
                items.append(Variable(*val))
            else:
                raise ParameterError(
                    f"{kind}: each entry is a Variable or (symbol, unit), got {val!r}"
                )
    for v in items:
        if not isinstance(v.symbol, sp.Symbol):
            raise ParameterError(f"{kind} {v.symbol!r} is not a sympy Symbol")
        if not isinstance(v.unit, str):
            raise ParameterError(f"{kind} {v.name}: unit must be a string, got {v.unit!r}")
        try:
            parse_unit(v.unit)
        except UnitError as exc:
            raise ParameterError(f"{kind} {v.name}: {exc}") from None
    return tuple(items)


def _matrix(name: str, value, shape: tuple | None = None) -> sp.ImmutableMatrix:
    try:
        m = sp.ImmutableMatrix(value)
    except Exception:
        raise ParameterError(f"{name} must be a sympy Matrix, got {type(value).__name__}") from None
    if shape is not None and m.shape != shape:
        raise ParameterError(f"{name} must be {shape[0]}x{shape[1]}, got {m.shape[0]}x{m.shape[1]}")
    return m


def _expr(what: str, value) -> sp.Expr:
    if isinstance(value, sp.MatrixBase) or not isinstance(value, sp.Expr):
        raise ParameterError(
            f"{what} must be a sympy expression (>= 0 inside), got {type(value).__name__} {value!r}"
        )
    return value


@dataclass(frozen=True)
class PortHamiltonianModel:
    """A port-Hamiltonian model, declared from sympy objects.

    Parameters
    ----------
    name : str
        Identifier, used for generated file names (``<name>_numpy.py``).
    states, inputs, parameters : mapping symbol -> unit, or sequence of Variable
        Declaration order is vector order. Parameter symbols must be positive.
    H : sympy expression
        Energy [J].
    J, R : n×n sympy matrices
        Interconnection (skew) and dissipation; R ⪰ 0 is *checked*, not required.
    g : n×m sympy matrix
        Input matrix, possibly Piecewise in the inputs.
    drift : n×1 sympy matrix, optional
        A non-Hamiltonian part of the right-hand side (zeros when not given).
    domain : mapping face name -> expression, optional
        Ω = {every face expression ≥ 0}; the names are the escape reasons.
    outputs : mapping name -> expression or (expression, unit), optional
        Measured outputs (default: the states with their units).
    description : str
        Free text, shown by ``symhyd models``.

    Raises
    ------
    ParameterError
        One line naming the symbol: an unparsable or dimensionally inconsistent unit, a
        domain face that is not an expression, J or R not n×n, g not n×m, drift not
        n×1, a symbol used but not declared, a parameter not declared positive.

    Examples
    --------
    >>> import sympy as sp
    >>> import symhyd as sh
    >>> m, c, k = sp.symbols("m c k", positive=True)
    >>> q, p, F = sp.symbols("q p F", real=True)
    >>> model = sh.PortHamiltonianModel(
    ...     name="oscillator", states={q: "m", p: "kg*m/s"}, inputs={F: "N"},
    ...     parameters={m: "kg", c: "N*s/m", k: "N/m"},
    ...     H=p**2 / (2 * m) + k * q**2 / 2, J=sp.Matrix([[0, 1], [-1, 0]]),
    ...     R=sp.diag(0, c), g=sp.Matrix([0, 1]))
    >>> model.parameter_names, model.check_structure().ok
    (('m', 'c', 'k'), True)
    """

    name: str
    states: tuple
    inputs: tuple
    parameters: tuple
    H: sp.Expr
    J: sp.ImmutableMatrix
    R: sp.ImmutableMatrix
    g: sp.ImmutableMatrix
    drift: sp.ImmutableMatrix | None = None
    domain: tuple = ()
    outputs: tuple = ()
    description: str = ""

    def __post_init__(self) -> None:
        put = object.__setattr__
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ParameterError(f"model name must be a Python identifier, got {self.name!r}")
        states = _variables("state", self.states)
        inputs = _variables("input", self.inputs)
        params = _variables("parameter", self.parameters)
        put(self, "states", states)
        put(self, "inputs", inputs)
        put(self, "parameters", params)
        n, m = len(states), len(inputs)
        if n == 0:
            raise ParameterError("states: a model needs at least one state")
        seen: dict = {}
        for v in states + inputs + params:
            for key in (v.symbol, v.name):
                if key in seen:
                    what = f"name {key!r}" if isinstance(key, str) else f"symbol {key}"
                    raise ParameterError(
                        f"{what} is declared twice (as {seen[key].name} and {v.name})"
                    )
                seen[key] = v
        for v in params:
            if v.symbol.is_positive is not True:
                raise ParameterError(
                    f"parameter {v.name} must be a positive symbol: "
                    f"sp.Symbol({str(v.symbol)!r}, positive=True)"
                )
        put(self, "H", _expr("H", self.H))
        J = _matrix("J", self.J)
        if J.rows != J.cols:
            raise ParameterError(
                f"J must be square ({n}x{n} for {n} states), got {J.rows}x{J.cols}"
            )
        put(self, "J", _matrix("J", J, (n, n)))
        put(self, "R", _matrix("R", self.R, (n, n)))
        put(self, "g", _matrix("g", self.g, (n, m)))
        drift = sp.zeros(n, 1) if self.drift is None else self.drift
        put(self, "drift", _matrix("drift", drift, (n, 1)))
        dom = self.domain.items() if isinstance(self.domain, Mapping) else (self.domain or ())
        faces = []
        for item in dom:
            face, expr = item
            if not isinstance(face, str) or not face:
                raise ParameterError(f"domain face names must be non-empty strings, got {face!r}")
            faces.append((face, _expr(f"domain face {face!r}", expr)))
        put(self, "domain", tuple(faces))
        if isinstance(self.outputs, Mapping):
            raw = [
                (k, *(v if isinstance(v, tuple | list) else (v,))) for k, v in self.outputs.items()
            ]
        else:
            raw = [tuple(item) for item in self.outputs or ()]
        outputs = []
        for item in raw:
            oname, expr, unit = (*item, None)[:3]
            outputs.append((str(oname), _expr(f"output {oname!r}", expr), unit))
        declared = {v.symbol for v in states + inputs + params}
        self._check_symbols(declared, outputs)
        if not outputs:
            outputs = [(v.name, v.symbol, v.unit) for v in states]
        put(self, "outputs", tuple(check_declaration_dimensions(self, outputs)))

    def _check_symbols(self, declared, outputs) -> None:
        pieces = [("H", self.H), ("J", self.J), ("R", self.R), ("g", self.g), ("drift", self.drift)]
        pieces += [(f"domain face {f!r}", e) for f, e in self.domain]
        pieces += [(f"output {o!r}", e) for o, e, _ in outputs]
        for what, expr in pieces:
            extra = sorted(expr.free_symbols - declared, key=str)
            if extra:
                names = ", ".join(map(str, extra))
                raise ParameterError(
                    f"symbol {names} is used in {what} but not declared as a state, input or parameter"
                )

    # ---- names and vectors --------------------------------------------------------------
    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.states)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.inputs)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.parameters)

    @property
    def face_names(self) -> tuple[str, ...]:
        return tuple(f for f, _ in self.domain)

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(o for o, _, _ in self.outputs)

    @property
    def theta(self) -> tuple[sp.Symbol, ...]:
        """Parameter symbols in declaration order."""
        return tuple(v.symbol for v in self.parameters)

    @cached_property
    def x(self) -> sp.ImmutableMatrix:
        """State symbols as a column."""
        return sp.ImmutableMatrix([v.symbol for v in self.states])

    @cached_property
    def u(self) -> sp.ImmutableMatrix:
        """Input symbols as a column (m×1; 0×1 for a model without inputs)."""
        return sp.ImmutableMatrix(len(self.inputs), 1, [v.symbol for v in self.inputs])

    @cached_property
    def params(self) -> dict[str, sp.Symbol]:
        """Parameter name -> symbol."""
        return {v.name: v.symbol for v in self.parameters}

    def variable(self, key) -> Variable:
        """The state, input or parameter with this name or symbol."""
        for v in self.states + self.inputs + self.parameters:
            if key in (v.name, v.symbol):
                return v
        raise ParameterError(f"{key} is not a state, input or parameter of model {self.name}")

    # ---- derived pieces -----------------------------------------------------------------
    @cached_property
    def F(self) -> sp.ImmutableMatrix:
        """F = J − R."""
        return self.J - self.R

    @cached_property
    def grad_H(self) -> sp.ImmutableMatrix:
        """∇ₓH as a column."""
        return sp.ImmutableMatrix([sp.diff(self.H, xi) for xi in self.x])

    @cached_property
    def rhs(self) -> sp.ImmutableMatrix:
        """f(x, u) = (J − R)∇H + g u + drift, Piecewise kept (n×1)."""
        return self._rhs_of(self.F, self.g, self.drift)

    @cached_property
    def port_output(self) -> sp.ImmutableMatrix:
        """y = gᵀ∇H, power-conjugate to u (m×1)."""
        return sp.ImmutableMatrix(self.g.T * self.grad_H)

    @cached_property
    def output_exprs(self) -> sp.ImmutableMatrix:
        """The declared outputs as a column."""
        return sp.ImmutableMatrix([e for _, e, _ in self.outputs])

    def _rhs_of(self, F, g, drift) -> sp.ImmutableMatrix:
        f = F * self.grad_H + g * self.u + drift
        return sp.ImmutableMatrix(f.applyfunc(cancel_if_safe))

    # ---- branches of a Piecewise g ------------------------------------------------------
    @cached_property
    def branches(self) -> tuple[Branch, ...]:
        """Branches of the Piecewise entries switched by the sign of an input or a state.

        A Piecewise whose conditions compare inputs/states with 0 (u > 0, x_v < 0, ...)
        is *switched*. Each sign pattern of the switching variables in {+, −, 0} selects
        one piece of every switched Piecewise; patterns that select the same pieces are
        one branch. Order: + before − before 0, first variable slowest. A model without
        switched Piecewise has one branch, ``"all"``.
        """
        allowed = set(self.u) | set(self.x)
        pws, switch = [], []
        for mat in (self.J, self.R, self.g, self.drift):
            for e in mat:
                for pw in sorted(e.atoms(sp.Piecewise), key=sp.default_sort_key):
                    conds = set().union(*(sp.sympify(c).free_symbols for _, c in pw.args))
                    if conds and conds <= allowed and pw not in pws:
                        pws.append(pw)
                        switch += [
                            z for z in list(self.u) + list(self.x) if z in conds and z not in switch
                        ]
        if not pws:
            return (Branch("all", ()),)
        switch = [z for z in list(self.u) + list(self.x) if z in switch]
        out, keys = [], set()
        for signs in itertools.product((1, -1, 0), repeat=len(switch)):
            at = dict(zip(switch, signs, strict=True))
            chosen = []
            for pw in pws:
                for piece, cond in pw.args:
                    if sp.sympify(cond).subs(at) == sp.true:
                        chosen.append(piece)
                        break
                else:
                    chosen.append(None)
            if None in chosen:
                continue  # a condition that is not a sign test: not a branch of this kind
            key = tuple(chosen)
            if key in keys:
                continue
            keys.add(key)
            named = tuple((self.variable(z).name, sg) for z, sg in zip(switch, signs, strict=True))
            label = ", ".join(
                f"{n} {'>' if sg > 0 else '<' if sg < 0 else '='} 0" for n, sg in named
            )
            out.append(Branch(label, named, tuple(zip(pws, chosen, strict=True))))
        return tuple(out)

    @property
    def moving_branches(self) -> tuple[Branch, ...]:
        """Branches with every input non-zero (the ones a scaling U > 0 maps to themselves)."""
        return tuple(b for b in self.branches if all(sg for _, sg in b.signs)) or self.branches

    def g_on(self, branch: Branch) -> sp.ImmutableMatrix:
        """g with the branch's pieces."""
        return sp.ImmutableMatrix(self.g.applyfunc(branch.apply))

    def rhs_on(self, branch: Branch) -> sp.ImmutableMatrix:
        """f on one branch (no Piecewise left from g), rational parts cancelled."""
        F = self.F.applyfunc(branch.apply) if branch.pieces else self.F
        return self._rhs_of(F, self.g_on(branch), self.drift_on(branch))

    def drift_on(self, branch: Branch) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix(self.drift.applyfunc(branch.apply))

    # ---- numbers ------------------------------------------------------------------------
    def theta_values(self, theta) -> tuple[float, ...]:
        """θ as floats in declaration order, from a mapping by name or a sequence.

        Raises
        ------
        ParameterError
            Naming a missing, unknown, non-numeric or non-positive parameter.
        """
        if hasattr(theta, "as_tuple") and not isinstance(theta, Mapping):
            theta = theta.as_tuple()
        if isinstance(theta, Mapping):
            by_symbol = {v.symbol: v.name for v in self.parameters}
            theta = {
                by_symbol.get(k, k) if not isinstance(k, str) else k: v for k, v in theta.items()
            }
        units = {v.name: v.unit for v in self.parameters}
        return positive_values(theta, self.parameter_names, units)

    # ---- structure ----------------------------------------------------------------------
    def check_structure(self, samples: int = 200, seed: int = 0) -> StructureReport:
        """Check J skew, R symmetric and ⪰ 0, and the power balance on every branch
        (:func:`symhyd.symbolic.structure.check_structure`).

        Parameters
        ----------
        samples : int
            Random points inside Ω that decide R ⪰ 0 when sympy cannot sign its minors.
        seed : int
            Seed of those points.

        Returns
        -------
        StructureReport
        """
        from symhyd.symbolic.structure import check_structure

        return check_structure(self, samples, seed)
