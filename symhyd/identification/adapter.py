"""The one place where identification touches the model, through its card.

Everything the fit, the data checks and ``locate`` need from a model goes through
:class:`ModelAdapter`: names and units, the casadi right-hand side and output map, the
state scale used for the decision variables, the region Ω, the groups and scales of the
structure-preserving scaling (as exponent vectors in θ, from the card's unity set), the
nominal first guess (the card's nominal values) and a first guess of the unmeasured
states. Nothing here knows a model by its name: what differs between models is on the
card (:mod:`symhyd.models.card`) or follows from the equations.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, cached_property

import casadi as ca
import numpy as np
import sympy as sp

from symhyd.errors import ParameterError

__all__ = ["ModelAdapter", "adapter_for", "DATA_MARGIN"]

_OUTPUT_LABELS = {"s": "s", "p_plus": "p+", "p_minus": "p−", "f": "f"}

#: A default guess is moved so that every face of Ω that the measured data reach holds with
#: this factor of room on the parameter that bounds it (e.g. P >= 1.05 max p).
DATA_MARGIN = 1.05


@dataclass(frozen=True, eq=False)
class ModelAdapter:
    """View of a model and its card for identification.

    Parameters
    ----------
    card : ModelCard
        The model with its nominal values and unity set.
    """

    card: object

    @property
    def model(self):
        return self.card.model

    # ---- names and units ----------------------------------------------------------
    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(self.model.parameter_names)

    @cached_property
    def parameter_units(self) -> dict[str, str]:
        return {v.name: v.unit for v in self.model.parameters}

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(self.model.state_names)

    @property
    def state_units(self) -> tuple[str, ...]:
        return tuple(v.unit for v in self.model.states)

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(name for name, *_ in self.model.outputs)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(self.model.input_names)

    def output_unit(self, name: str) -> str:
        return {n: unit for n, _, unit in self.model.outputs}[name]

    def output_label(self, name: str) -> str:
        return _OUTPUT_LABELS.get(name, name)

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_params(self) -> int:
        return len(self.parameter_names)

    def nominal_theta(self) -> tuple[float, ...]:
        """A default first guess: the card's nominal values (all of them needed)."""
        missing = [n for n in self.parameter_names if n not in self.card.nominal_values]
        if missing:
            raise ParameterError(
                f"--guess: model {self.model.name!r} has no nominal value for {missing}; give "
                "them as --guess " + ",".join(f"{n}=..." for n in missing)
            )
        return self.card.theta()

    def validate_theta(self, theta) -> tuple[float, ...]:
        return self.model.theta_values(theta)

    # ---- casadi functions -----------------------------------------------------------
    def rhs(self) -> ca.Function:
        """``(x, u, theta) -> xdot`` with guarded square roots (finite outside Ω)."""
        from symhyd.numeric.functions import guarded_rhs_function

        return guarded_rhs_function(self.model)

    def output_function(self, names: tuple[str, ...]) -> ca.Function:
        """``(x, theta) -> y`` for the named outputs, in that order."""
        return _output_function(self.model, tuple(names))

    def linear_matrices(self, theta):
        from symhyd.numeric.functions import linear_matrices

        return linear_matrices(self.model, theta)

    # ---- scales, region, groups -----------------------------------------------------
    def state_scale(self, theta) -> np.ndarray:
        """Per-state scale of the decision variables (transforms like the state)."""
        from symhyd.numeric.problem import natural_state_scale

        return np.asarray(natural_state_scale(self.model, theta), dtype=float)

    def outside_faces(self, x, theta) -> list[str]:
        """Names of the faces of Ω that the state ``x`` violates."""
        from symhyd.numeric.functions import face_function

        m = np.array(face_function(self.model)(np.asarray(x, float), self.validate_theta(theta)))
        return [f for f, v in zip(self.model.face_names, m.ravel(), strict=True) if v < 0]

    def region_text(self, theta) -> str:
        """Ω's faces at θ, e.g. ``s_upper: L/2 - s >= 0 with L = 0.1``."""
        th = dict(zip(self.model.theta, self.validate_theta(theta), strict=True))
        parts = []
        for face, expr in self.model.domain:
            used = sorted(expr.free_symbols & set(th), key=str)
            vals = ", ".join(f"{self.model.variable(s).name} = {th[s]:.4g}" for s in used)
            parts.append(f"{face}: {expr} >= 0" + (f" with {vals}" if vals else ""))
        return "; ".join(parts) or "no faces (Ω is everything)"

    @cached_property
    def _scaling(self):
        from symhyd.symbolic.scaling import derive_scaling

        try:
            return derive_scaling(self.model, unity=self.card.unity_set())
        except ParameterError:
            return None  # no structure-preserving scaling: no groups to report

    def group_exponents(self) -> dict[str, dict[str, float]]:
        """The groups of the card's scaling as exponent vectors: name -> {parameter: e}."""
        from symhyd.symbolic.identifiability import monomial_exponents

        sc = self._scaling
        if sc is None:
            return {}
        return {g: _floats(monomial_exponents(e, self.model)) for g, e in sc.groups.items()}

    def scale_exponents(self) -> dict[str, dict[str, float]]:
        """T_s, X_s (per state) and U_s (per input) as exponent vectors."""
        from symhyd.symbolic.identifiability import monomial_exponents

        sc = self._scaling
        if sc is None:
            return {}
        out = {"T_s": _floats(monomial_exponents(sc.T, self.model))}
        for n, e in zip(self.state_names, sc.X, strict=True):
            out[f"X_s[{n}]"] = _floats(monomial_exponents(e, self.model))
        for n, e in zip(self.input_names, _as_tuple(sc.U), strict=True):
            out[self._u_label(n)] = _floats(monomial_exponents(e, self.model))
        return out

    def _u_label(self, name: str) -> str:
        return "U_s" if len(self.input_names) == 1 else f"U_s[{name}]"

    def scale_units(self) -> dict[str, str]:
        units = {"T_s": "s"}
        for v in self.model.inputs:
            units[self._u_label(v.name)] = v.unit
        for n, u in zip(self.state_names, self.state_units, strict=True):
            units[f"X_s[{n}]"] = u
        return units

    # ---- first guess of the trajectory ---------------------------------------------
    def initial_states(self, t, y: dict[str, np.ndarray], theta) -> np.ndarray:
        """A state trajectory (N, n) to start the shooting nodes from.

        In order: a measured state is its data; an unmeasured state that a measured output
        gives linearly (f = A+ p+ − A− p− with p+ measured gives p−) is solved from it; an
        unmeasured state that enters a measured state's equation linearly (s' = p_m/M) is
        solved from that state's smoothed derivative; every other state is the card's
        initial state at θ (the cylinder's: P/2 and A+P/(2A−) in the chambers).
        """
        th = self.validate_theta(theta)
        n = len(t)
        X = np.zeros((n, self.n_states))
        known: dict = {}
        xs = list(self.model.x)
        for i, name in enumerate(self.state_names):
            if name in y:
                X[:, i] = y[name]
                known[xs[i]] = i
        subs_th = dict(zip(self.model.theta, th, strict=True))
        x0 = np.asarray(self.card.x0(th), dtype=float)
        outs = {name: e for name, e, _ in self.model.outputs}
        for name, vals in y.items():
            if name in self.state_names:
                continue
            e = sp.sympify(outs[name]).xreplace(subs_th)
            free = [x for x in e.free_symbols if x in xs and x not in known]
            if len(free) != 1 or not sp.Poly(e, free[0]).degree() == 1:
                continue
            target = free[0]
            sol = sp.solve(sp.Eq(e, sp.Symbol("_y")), target)
            if len(sol) != 1 or any(
                s not in known for s in sol[0].free_symbols - {sp.Symbol("_y")}
            ):
                continue
            f = sp.lambdify([sp.Symbol("_y"), *known], sol[0], "numpy")
            j = xs.index(target)
            X[:, j] = f(np.asarray(vals, float), *[X[:, k] for k in known.values()])
            known[target] = j
        rhs = self.model.rhs_on(self.model.branches[0]) if self.model.inputs else None
        for i in list(known.values()):
            if rhs is None or self.state_names[i] not in y:
                continue
            e = sp.sympify(rhs[i]).xreplace(subs_th)
            free = [x for x in e.free_symbols if x in xs and x not in known]
            if len(free) != 1 or e.has(*self.model.u) or sp.Poly(e, free[0]).degree() != 1:
                continue
            target = free[0]
            a, b = sp.Poly(e, target).all_coeffs()
            if b.free_symbols - set(known) or a.free_symbols - set(known):
                continue
            k = max(1, min(n // 50, 5))
            kernel = np.ones(2 * k + 1) / (2 * k + 1)
            sm = np.convolve(np.pad(X[:, i], k, mode="edge"), kernel, mode="valid")
            dx = np.gradient(sm, t)
            cols = [X[:, j] for j in known.values()]
            fa = sp.lambdify(list(known), a, "numpy")
            fb = sp.lambdify(list(known), b, "numpy")
            j = xs.index(target)
            X[:, j] = (dx - fb(*cols)) / fa(*cols)
            known[target] = j
        for j, x in enumerate(xs):
            if x not in known:
                X[:, j] = x0[j]
        return X

    def data_bounds_guess(self, theta, y: dict[str, np.ndarray], free: set[str]):
        """Adjust a default guess so that the data lie inside Ω: every face that only the
        measured states and one free parameter enter (P − p+ >= 0, L/2 − s >= 0) gets that
        parameter raised to :data:`DATA_MARGIN` times the value where the data touch it
        (the cylinder: P above the largest pressure); only parameters in ``free`` move."""
        th = list(self.validate_theta(theta))
        measured = {
            x: np.asarray(y[n], float)
            for n, x in zip(self.state_names, self.model.x, strict=True)
            if n in y
        }
        by_symbol = dict(zip(self.model.theta, range(len(th)), strict=True))
        for _face, expr in self.model.domain:
            pars = [p for p in expr.free_symbols if p in by_symbol]
            states = [x for x in expr.free_symbols if x in self.model.x]
            if len(pars) != 1 or not states or any(x not in measured for x in states):
                continue
            p = pars[0]
            j = by_symbol[p]
            if self.parameter_names[j] not in free:
                continue
            root = sp.solve(expr, p)
            if len(root) != 1 or not sp.diff(expr, p).is_positive:
                continue
            f = sp.lambdify(states, root[0], "numpy")
            need = float(np.max(f(*[measured[x] for x in states])))
            if np.isfinite(need) and need > 0:
                th[j] = max(th[j], DATA_MARGIN * need)
        return tuple(th)


def _as_tuple(U):
    return tuple(U) if isinstance(U, tuple | list) else (U,)


def _floats(d) -> dict[str, float]:
    return {k: float(v) for k, v in d.items()}


@cache
def _output_function(model, names: tuple[str, ...]) -> ca.Function:
    import sympy as sp

    from symhyd.numeric.translate import sympy_function

    exprs = {name: expr for name, expr, *_ in model.outputs}
    unknown = [n for n in names if n not in exprs]
    if unknown:
        raise ParameterError(f"outputs: unknown name(s) {unknown}; allowed {list(exprs)}")
    y = sp.Matrix([exprs[n] for n in names])
    return sympy_function(
        "outputs_" + "_".join(names),
        [("x", list(model.x)), ("theta", list(model.theta))],
        [("y", y)],
    )


def adapter_for(model=None) -> ModelAdapter:
    """The adapter of ``model``: a library name, ``FILE.py:NAME``, a model or a card
    (default: the library's default model, the paper's cylinder).

    Adapters are cached per card, so the casadi problems built on them are reused.
    """
    if isinstance(model, ModelAdapter):
        return model
    from symhyd.models import card_of

    return _adapter(card_of(model))


@cache
def _adapter(card) -> ModelAdapter:
    return ModelAdapter(card)
