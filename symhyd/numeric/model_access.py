"""The one adapter between a model and the hand-over targets (FMU, python-control).

Everything :mod:`symhyd.codegen.fmu` and :mod:`symhyd.numeric.control_systems` need from a
model goes through :class:`ModelAccess`: names, units and descriptions of parameters,
states, input, outputs and domain faces; the casadi Functions of the right-hand side,
the outputs and the face margins; the C source of the compiled Rosenbrock integrator;
the simulator. Today it wraps the paper's cylinder (the only model on this branch);
when the generic ``PortHamiltonianModel`` lands, only :func:`model_access` changes.

Nothing here retypes an equation: the functions are the ones the simulator integrates
(:mod:`symhyd.numeric.functions`, :func:`symhyd.numeric.simulation.region_margins`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from symhyd.errors import ParameterError

__all__ = ["ModelAccess", "Variable", "model_access", "MODEL_NAMES"]

#: Names :func:`model_access` resolves (the model library, once it lands, adds its own).
MODEL_NAMES: tuple[str, ...] = ("cylinder",)


@dataclass(frozen=True)
class Variable:
    """A named quantity of a model.

    Attributes
    ----------
    name : str
        Plain name (``"A+"``, ``"p_m"``).
    unit : str
        SI unit, in the notation of :mod:`symhyd.quantities` (``"N*s/m"``, ``"m^2"``).
    description : str
        What it is, in words.
    """

    name: str
    unit: str
    description: str = ""


@dataclass(frozen=True)
class ModelAccess:
    """What the hand-over targets read from a model (see the module docstring).

    Attributes
    ----------
    name : str
        Model name (``"cylinder"``).
    parameters, states, outputs : tuple of Variable
        In vector order.
    input : Variable
        The single input (the spool displacement u [m] for the cylinder).
    faces : tuple of str
        Names of the domain faces of Ω, in the order of :meth:`margins_function`.
    open_faces : tuple of bool
        Per face: inside needs margin > 0 (open, where the right-hand side is singular:
        the cylinder's walls) or margin >= 0 (closed).
    integrator_entry : str
        C name of the compiled Rosenbrock integrator's entry point.
    default_theta : tuple of float
        Default parameter values [SI] (Figure 2 of the paper for the cylinder).
    """

    name: str
    parameters: tuple[Variable, ...]
    states: tuple[Variable, ...]
    input: Variable
    outputs: tuple[Variable, ...]
    faces: tuple[str, ...]
    open_faces: tuple[bool, ...]
    default_theta: tuple[float, ...]
    integrator_entry: str = "symhyd_ros_integrate"

    # ---- names --------------------------------------------------------------------
    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.parameters)

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.states)

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.outputs)

    def theta(self, values=None) -> tuple[float, ...]:
        """Validated θ (SI floats) from None (the default), a ``Theta``, or text, a mapping
        or a sequence whose entries may carry units (:func:`symhyd.quantities.theta_with_units`).
        Text ``name=value`` or a mapping may name only some parameters: the others keep
        their defaults.
        """
        from symhyd.models.hydraulic_cylinder.parameters import Theta
        from symhyd.quantities import split_theta_text, theta_with_units

        if values is None:
            values = self.default_theta
        if isinstance(values, Theta):
            return values.as_tuple()
        if isinstance(values, str):
            values = split_theta_text(values, len(self.parameters), self.parameter_names)
        if isinstance(values, dict):
            # Parameters not given keep their defaults (Figure 2).
            values = {**dict(zip(self.parameter_names, self.default_theta, strict=True)), **values}
        return theta_with_units(values)

    # ---- casadi Functions -----------------------------------------------------------
    def rhs_function(self) -> ca.Function:
        """``(x, u, theta) -> xdot``: the right-hand side with square-root guards."""
        from symhyd.numeric.functions import guarded_rhs_function

        return guarded_rhs_function()

    def output_function(self) -> ca.Function:
        """``(x, u, theta) -> y``: the measured outputs (u unused where they do not need it)."""
        return _output_function()

    def margins_function(self) -> ca.Function:
        """``(x, theta, eps) -> m``: normalized face margins, > 0 (s) / >= 0 (p) inside."""
        return _margins_function()

    def state_scale_function(self) -> ca.Function:
        """``(theta) -> x_scale``: :meth:`state_scale` as a casadi Function (for C)."""
        return _state_scale_function()

    def fmu_name(self, variable: Variable) -> str:
        """Identifier of a variable in an FMU (no ``+``/``-``; ``f`` is ``force``)."""
        name = {"f": "force"}.get(variable.name, variable.name)
        return name.replace("+", "_plus").replace("-", "_minus")

    def state_scale(self, theta) -> np.ndarray:
        """Natural per-state scales (the FMU's nominal values, the error weights)."""
        from symhyd.numeric.simulation import natural_state_scale

        return natural_state_scale(theta)

    def test_initial_state(self, theta) -> np.ndarray:
        """The paper's test initial state x(0) = (0, 0, P/2, (A+/A-) P/2) at θ."""
        return np.array(_initial_state()(*self.theta(theta)), dtype=float)

    def linearization_point(self, theta) -> np.ndarray:
        """The point of the paper's linearization (12): s = 0, v = 0, p+ = p- = P/2."""
        from symhyd.symbolic.linearization import linearized_model

        return _lambdified_point(tuple(linearized_model().x_op))(*self.theta(theta))

    def simulate(self, theta, x0, u, t_grid, **options):
        """:func:`symhyd.numeric.simulation.simulate` for this model."""
        from symhyd.numeric.simulation import simulate

        return simulate(theta, x0, u, t_grid, **options)

    # ---- compiled Rosenbrock integrator --------------------------------------------
    def integrator_source(self, signal_cls: type) -> str:
        """C source of the compiled Rosenbrock integrator (model code + driver).

        The exported entry point is ``symhyd_ros_integrate``; its parameter vector is
        laid out as :meth:`integrator_layout` says.
        """
        from symhyd.numeric.compiled_integrator import generated_source

        return generated_source(signal_cls)

    def integrator_layout(self) -> dict[str, int]:
        """Offsets in the integrator's parameter vector (theta, x_scale, t0, T, eps, freeze,
        signal) and its sizes."""
        from symhyd.numeric.simulation import _N_FIXED

        n_th, n_x = len(self.parameters), len(self.states)
        return {
            "theta": 0,
            "x_scale": n_th,
            "t0": n_th + n_x,
            "T": n_th + n_x + 1,
            "eps": n_th + n_x + 2,
            "freeze": n_th + n_x + 3,
            "signal": _N_FIXED,
            "n_states": n_x,
            "n_faces": len(self.faces),
        }

    # ---- nondimensional representation ---------------------------------------------
    def groups(self, theta=None) -> dict[str, float]:
        """The structure-preserving groups (D*, A*, P*) of θ (Proposition 1)."""
        from symhyd.symbolic.scaling import numeric_scales

        sc = numeric_scales(self.theta(theta))
        return {"D*": sc["Dstar"], "A*": sc["Astar"], "P*": sc["Pstar"]}

    def group_theta_map(self) -> tuple[str | float, ...]:
        """θ_special in terms of the groups: per θ entry a group name or the constant 1."""
        from symhyd.models.hydraulic_cylinder.parameters import theta_special

        probe = theta_special(2.0, 0.5, 3.0)  # distinct values identify the slots
        names = {2.0: "D*", 0.5: "A*", 3.0: "P*"}
        return tuple(names.get(v, v) for v in probe)


@cache
def _initial_state():
    import sympy as sp

    from symhyd.models.hydraulic_cylinder.model import nominal_model
    from symhyd.symbolic.linearization import test_initial_state

    return sp.lambdify(list(nominal_model().theta), list(test_initial_state()), "math")


@cache
def _output_function() -> ca.Function:
    from symhyd.numeric.functions import output_function

    f = output_function()
    x, u, th = ca.SX.sym("x", 4), ca.SX.sym("u"), ca.SX.sym("theta", 8)
    return ca.Function("outputs", [x, u, th], [f(x, th)], ["x", "u", "theta"], ["y"])


@cache
def _state_scale_function() -> ca.Function:
    # natural_state_scale (L, sqrt(M L A+ P), P, P) for casadi arguments; a test checks
    # that the two agree.
    th = ca.SX.sym("theta", 8)
    M, L, Ap, P = th[0], th[2], th[3], th[7]
    xs = ca.vertcat(L, ca.sqrt(M * L * Ap * P), P, P)
    return ca.Function("xscale", [th], [xs], ["theta"], ["x_scale"])


@cache
def _lambdified_point(expr: tuple):
    import sympy as sp

    from symhyd.models.hydraulic_cylinder.model import nominal_model

    f = sp.lambdify(list(nominal_model().theta), list(expr), "math")
    return lambda *th: np.array(f(*th), dtype=float)


@cache
def _margins_function() -> ca.Function:
    from symhyd.numeric.simulation import region_margins

    x, th, eps = ca.SX.sym("x", 4), ca.SX.sym("theta", 8), ca.SX.sym("eps")
    m = ca.vertcat(*region_margins(x[0], x[2], x[3], th[2], th[7], eps))
    return ca.Function("margins", [x, th, eps], [m], ["x", "theta", "eps"], ["m"])


@cache
def _cylinder() -> ModelAccess:
    from symhyd.models.hydraulic_cylinder.parameters import (
        FIGURE2_THETA,
        PARAMETER_DESCRIPTIONS,
        PARAMETER_NAMES,
        PARAMETER_UNITS,
    )
    from symhyd.numeric.simulation import ESCAPE_REASONS

    params = tuple(
        Variable(n, PARAMETER_UNITS[n], PARAMETER_DESCRIPTIONS[n]) for n in PARAMETER_NAMES
    )
    states = (
        Variable("s", "m", "piston displacement from mid-stroke"),
        Variable("p_m", "kg*m/s", "momentum M v of the moving mass"),
        Variable("p+", "Pa", "cap-side chamber pressure"),
        Variable("p-", "Pa", "rod-side chamber pressure"),
    )
    outputs = (
        Variable("p+", "Pa", "cap-side chamber pressure"),
        Variable("p-", "Pa", "rod-side chamber pressure"),
        Variable("f", "N", "driving force A+ p+ - A- p-"),
        Variable("s", "m", "piston displacement"),
    )
    return ModelAccess(
        name="cylinder",
        parameters=params,
        states=states,
        input=Variable("u", "m", "spool displacement of the servo valve"),
        outputs=outputs,
        faces=ESCAPE_REASONS,
        open_faces=tuple(f.startswith("s_") for f in ESCAPE_REASONS),
        default_theta=tuple(FIGURE2_THETA),
    )


def model_access(model=None) -> ModelAccess:
    """The :class:`ModelAccess` of a model.

    Parameters
    ----------
    model : None, str or model object
        None or ``"cylinder"``: the paper's nominal cylinder. A model object of the
        cylinder (``nominal_model()``) is accepted too.

    Raises
    ------
    ParameterError
        An unknown model name (the message lists the known ones).
    """
    if model is None or model == "cylinder":
        return _cylinder()
    if isinstance(model, ModelAccess):
        return model
    from symhyd.models.hydraulic_cylinder.model import NominalModel

    if isinstance(model, NominalModel):
        return _cylinder()
    raise ParameterError(f"model = {model!r} is not known: allowed {list(MODEL_NAMES)}")


def finite_positive(name: str, value) -> float:
    """A finite float > 0, else a ParameterError naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise ParameterError(f"{name} = {value!r} is out of range: it must be finite and > 0")
    return v
