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

__all__ = ["ModelAdapter", "adapter_for", "OUTPUT_UNITS"]

#: SI units of the measurable outputs (CSV columns).
OUTPUT_UNITS = {"s": "m", "p_plus": "Pa", "p_minus": "Pa", "force": "N"}
_OUTPUT_LABELS = {"s": "s", "p_plus": "p+", "p_minus": "p−", "force": "f"}


@dataclass(frozen=True, eq=False)
class ModelAdapter:
    """View of a model for identification (default: the paper's cylinder)."""

    model: object

    # ---- names and units ----------------------------------------------------------
    @cached_property
    def parameter_names(self) -> tuple[str, ...]:
        from symhyd.models.hydraulic_cylinder.parameters import PARAMETER_NAMES

        return PARAMETER_NAMES

    @cached_property
    def parameter_units(self) -> dict[str, str]:
        from symhyd.models.hydraulic_cylinder.parameters import PARAMETER_UNITS

        return dict(PARAMETER_UNITS)

    @property
    def state_names(self) -> tuple[str, ...]:
        return ("s", "p_m", "p_plus", "p_minus")

    @property
    def state_units(self) -> tuple[str, ...]:
        return ("m", "kg*m/s", "Pa", "Pa")

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(OUTPUT_UNITS)

    def output_unit(self, name: str) -> str:
        return OUTPUT_UNITS[name]

    def output_label(self, name: str) -> str:
        return _OUTPUT_LABELS.get(name, name)

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_params(self) -> int:
        return len(self.parameter_names)

    def nominal_theta(self) -> tuple[float, ...]:
        """A default first guess: Figure 2's θ for the cylinder."""
        from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA

        return FIGURE2_THETA

    def validate_theta(self, theta) -> tuple[float, ...]:
        from symhyd.models.hydraulic_cylinder.parameters import validate_theta

        return validate_theta(theta)

    # ---- casadi functions -----------------------------------------------------------
    def rhs(self) -> ca.Function:
        """``(x, u, theta) -> xdot`` with guarded square roots (finite outside Ω)."""
        from symhyd.numeric.functions import guarded_rhs_function

        return guarded_rhs_function()

    def output_function(self, names: tuple[str, ...]) -> ca.Function:
        """``(x, theta) -> y`` for the named outputs, in that order."""
        return _output_function(tuple(names))

    def linear_matrices(self, theta):
        from symhyd.numeric.functions import linear_matrices

        return linear_matrices(theta)

    # ---- scales, region, groups -----------------------------------------------------
    def state_scale(self, theta) -> np.ndarray:
        """Per-state scale of the decision variables (transforms like the state)."""
        from symhyd.numeric.simulation import natural_state_scale

        return natural_state_scale(theta)

    def outside_faces(self, x, theta) -> list[str]:
        """Names of the faces of Ω that the state ``x`` violates (closed convention)."""
        from symhyd.numeric.simulation import ESCAPE_REASONS, region_margins

        th = self.validate_theta(theta)
        m = region_margins(x[0], x[2], x[3], th[2], th[7], 0.0)
        bad = []
        for k, (face, v) in enumerate(zip(ESCAPE_REASONS, m, strict=True)):
            if (v <= 0) if k < 2 else (v < 0):
                bad.append(face)
        return bad

    def region_text(self, theta) -> str:
        th = self.validate_theta(theta)
        return f"-L/2 < s < L/2 with L = {th[2]:.4g} m and 0 <= p± <= P = {th[7]:.4g} Pa"

    @cached_property
    def _scaling(self):
        from symhyd.symbolic.scaling import proposition1

        return proposition1()

    def group_exponents(self) -> dict[str, dict[str, float]]:
        """(D*, A*, P*) as exponent vectors: name -> {parameter: exponent}."""
        from symhyd.symbolic.identifiability import monomial_exponents

        return {g: _floats(monomial_exponents(e)) for g, e in self._scaling.groups.items()}

    def scale_exponents(self) -> dict[str, dict[str, float]]:
        """T_s, X_s (per state) and U_s as exponent vectors."""
        from symhyd.symbolic.identifiability import monomial_exponents

        sc = self._scaling
        out = {"T_s": _floats(monomial_exponents(sc.T))}
        for n, e in zip(self.state_names, sc.X, strict=True):
            out[f"X_s[{n}]"] = _floats(monomial_exponents(e))
        out["U_s"] = _floats(monomial_exponents(sc.U))
        return out

    def scale_units(self) -> dict[str, str]:
        units = {"T_s": "s", "U_s": "m"}
        for n, u in zip(self.state_names, self.state_units, strict=True):
            units[f"X_s[{n}]"] = u
        return units

    # ---- first guess of the trajectory ---------------------------------------------
    def initial_states(self, t, y: dict[str, np.ndarray], theta) -> np.ndarray:
        """A state trajectory (N, 4) to start the shooting nodes from.

        Measured states are taken from the data; the momentum is M ds/dt (smoothed finite
        differences) when s is measured, else 0; unmeasured pressures hold the static
        balance A+ p+ = A- p- around P/2.
        """
        M, D, L, Ap, Am, b, C, P = self.validate_theta(theta)
        n = len(t)
        X = np.zeros((n, 4))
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
        """Adjust a default guess so that the data lie inside Ω (L above the stroke used,
        P above the largest pressure); only parameters in ``free`` move."""
        th = list(self.validate_theta(theta))
        if "s" in y and "L" in free:
            th[2] = max(th[2], 2.5 * float(np.max(np.abs(y["s"]))))
        pmax = max((float(np.max(y[k])) for k in ("p_plus", "p_minus") if k in y), default=0)
        if "P" in free:
            th[7] = max(th[7], 1.05 * pmax)
        return tuple(th)


def _floats(d) -> dict[str, float]:
    return {k: float(v) for k, v in d.items()}


@cache
def _output_function(names: tuple[str, ...]) -> ca.Function:
    from symhyd.models.hydraulic_cylinder.model import nominal_model
    from symhyd.numeric.translate import sympy_function
    from symhyd.symbolic.identifiability import output_expressions

    m = nominal_model()
    exprs = output_expressions(m)
    unknown = [n for n in names if n not in exprs]
    if unknown:
        raise ParameterError(f"outputs: unknown name(s) {unknown}; allowed {list(exprs)}")
    import sympy as sp

    y = sp.Matrix([exprs[n] for n in names])
    return sympy_function(
        "outputs_" + "_".join(names), [("x", list(m.x)), ("theta", list(m.theta))], [("y", y)]
    )


def adapter_for(model=None) -> ModelAdapter:
    """The adapter of ``model`` (default: the paper's cylinder; a name or a model value).

    Adapters are cached per model, so the casadi problems built on them are reused.
    """
    if isinstance(model, ModelAdapter):
        return model
    if model is None or isinstance(model, str):
        if isinstance(model, str) and model not in ("cylinder", "hydraulic_cylinder"):
            raise ParameterError(f"--model {model!r} is not known: allowed ['cylinder']")
        from symhyd.models.hydraulic_cylinder.model import nominal_model

        model = nominal_model()
    # Keyed by identity: the cylinder's sympy model is not hashable.
    ad = _ADAPTERS.get(id(model))
    if ad is None or ad.model is not model:
        ad = _ADAPTERS[id(model)] = ModelAdapter(model)
    return ad


_ADAPTERS: dict[int, ModelAdapter] = {}
