"""The one place where identification touches the model.

Everything the fit, the data checks and ``locate`` need from a model goes through
:class:`ModelAdapter`: names and units, the casadi right-hand side and output map, the
state scale used for the decision variables, the region Ω, the groups and scales of the
structure-preserving scaling (as exponent vectors in θ), and a first guess of the
unmeasured states. When the generic ``PortHamiltonianModel`` lands, only this module
changes.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, cached_property

import casadi as ca
import numpy as np

from symhyd.errors import ParameterError

__all__ = ["ModelAdapter", "adapter_for"]

_OUTPUT_LABELS = {"s": "s", "p_plus": "p+", "p_minus": "p−", "f": "f"}


@dataclass(frozen=True, eq=False)
class ModelAdapter:
    """View of a ``PortHamiltonianModel`` for identification (default: the cylinder)."""

    model: object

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

    @property
    def is_cylinder(self) -> bool:
        return self.model.name == "cylinder"

    def nominal_theta(self) -> tuple[float, ...]:
        """A default first guess: Figure 2's θ for the cylinder (other models need --guess)."""
        if not self.is_cylinder:
            raise ParameterError(
                f"--guess: model {self.model.name!r} has no nominal θ; give all of "
                f"{list(self.parameter_names)}"
            )
        from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA

        return FIGURE2_THETA

    def validate_theta(self, theta) -> tuple[float, ...]:
        th = self.model.theta_values(theta)
        if self.is_cylinder:
            from symhyd.models.hydraulic_cylinder.parameters import validate_theta

            return validate_theta(th)
        return th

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
        th = self.validate_theta(theta)
        if self.is_cylinder:
            return f"-L/2 < s < L/2 with L = {th[2]:.4g} m and 0 <= p± <= P = {th[7]:.4g} Pa"
        return "every face of Ω >= 0: " + ", ".join(self.model.face_names)

    @cached_property
    def _scaling(self):
        if not self.is_cylinder:
            return None
        from symhyd.models.hydraulic_cylinder.paper import proposition1

        return proposition1()

    def group_exponents(self) -> dict[str, dict[str, float]]:
        """(D*, A*, P*) as exponent vectors: name -> {parameter: exponent}."""
        from symhyd.symbolic.identifiability import monomial_exponents

        sc = self._scaling
        if sc is None:
            return {}
        return {g: _floats(monomial_exponents(e, self.model)) for g, e in sc.groups.items()}

    def scale_exponents(self) -> dict[str, dict[str, float]]:
        """T_s, X_s (per state) and U_s as exponent vectors."""
        from symhyd.symbolic.identifiability import monomial_exponents

        sc = self._scaling
        if sc is None:
            return {}
        out = {"T_s": _floats(monomial_exponents(sc.T, self.model))}
        for n, e in zip(self.state_names, sc.X, strict=True):
            out[f"X_s[{n}]"] = _floats(monomial_exponents(e, self.model))
        U = sc.U[0] if isinstance(sc.U, tuple) else sc.U
        out["U_s"] = _floats(monomial_exponents(U, self.model))
        return out

    def scale_units(self) -> dict[str, str]:
        units = {"T_s": "s", "U_s": "m"}
        for n, u in zip(self.state_names, self.state_units, strict=True):
            units[f"X_s[{n}]"] = u
        return units

    # ---- first guess of the trajectory ---------------------------------------------
    def initial_states(self, t, y: dict[str, np.ndarray], theta) -> np.ndarray:
        """A state trajectory (N, n) to start the shooting nodes from.

        Measured states are taken from the data. For the cylinder the momentum is
        M ds/dt (smoothed finite differences) when s is measured, and unmeasured pressures
        hold the static balance A+ p+ = A- p- around P/2; other models start the
        unmeasured states at 0.
        """
        n = len(t)
        X = np.zeros((n, self.n_states))
        if not self.is_cylinder:
            for i, name in enumerate(self.state_names):
                if name in y:
                    X[:, i] = y[name]
            return X
        M, D, L, Ap, Am, b, C, P = self.validate_theta(theta)
        if "s" in y:
            s = np.asarray(y["s"], float)
            X[:, 0] = s
            k = max(1, min(n // 50, 5))
            kernel = np.ones(2 * k + 1) / (2 * k + 1)
            s_smooth = np.convolve(np.pad(s, k, mode="edge"), kernel, mode="valid")
            X[:, 1] = M * np.gradient(s_smooth, t)
        X[:, 2] = (
            y["p_plus"]
            if "p_plus" in y
            else (np.asarray(y["p_minus"]) * Am / Ap if "p_minus" in y else P / 2)
        )
        X[:, 3] = y["p_minus"] if "p_minus" in y else X[:, 2] * Ap / Am
        return X

    def data_bounds_guess(self, theta, y: dict[str, np.ndarray], free: set[str]):
        """Adjust a default guess so that the data lie inside Ω (the cylinder: L above the
        stroke used, P above the largest pressure); only parameters in ``free`` move."""
        th = list(self.validate_theta(theta))
        if not self.is_cylinder:
            return tuple(th)
        if "s" in y and "L" in free:
            th[2] = max(th[2], 2.5 * float(np.max(np.abs(y["s"]))))
        pmax = max((float(np.max(y[k])) for k in ("p_plus", "p_minus") if k in y), default=0)
        if "P" in free:
            th[7] = max(th[7], 1.05 * pmax)
        return tuple(th)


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
    """The adapter of ``model`` (default: the paper's cylinder; a name or a model value).

    Adapters are cached per model, so the casadi problems built on them are reused.
    """
    if isinstance(model, ModelAdapter):
        return model
    if model is None or isinstance(model, str):
        from symhyd.models import get, names

        name = model or "cylinder"
        if name not in names():
            raise ParameterError(f"--model {name!r} is not known: allowed {list(names())}")
        model = get(name)
    return _adapter(model)


@cache
def _adapter(model) -> ModelAdapter:
    return ModelAdapter(model)
