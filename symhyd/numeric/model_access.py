"""The one adapter between a model and the hand-over targets (FMU, python-control).

Everything :mod:`symhyd.codegen.fmu` and :mod:`symhyd.numeric.control_systems` need from a
model goes through :class:`ModelAccess`: names, units and descriptions of parameters,
states, input, outputs and domain faces; the casadi Functions of the right-hand side,
the outputs and the face margins; the C source of the compiled Rosenbrock integrator;
the simulator. It is built from any :class:`~symhyd.symbolic.phmodel.PortHamiltonianModel`
(a library name, or a model object; default: the paper's cylinder).

Nothing here retypes an equation: the functions are the ones the simulator integrates
(:mod:`symhyd.numeric.functions`, :mod:`symhyd.numeric.problem`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import casadi as ca
import numpy as np

from symhyd.errors import ParameterError

__all__ = ["ModelAccess", "Variable", "model_access"]


@dataclass(frozen=True)
class Variable:
    """A named quantity of a model: plain ``name``, SI ``unit``, ``description``."""

    name: str
    unit: str
    description: str = ""


@dataclass(frozen=True)
class ModelAccess:
    """What the hand-over targets read from a model (see the module docstring).

    Attributes
    ----------
    model : PortHamiltonianModel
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
    default_theta : tuple of float or None
        Default parameter values [SI]: the nominal values of the model's card (Figure 2
        for the library cylinder), None for a parameter without one.
    integrator_entry : str
        C name of the compiled Rosenbrock integrator's entry point.
    """

    model: object = field(repr=False)
    name: str
    parameters: tuple[Variable, ...]
    states: tuple[Variable, ...]
    input: Variable
    outputs: tuple[Variable, ...]
    faces: tuple[str, ...]
    open_faces: tuple[bool, ...]
    default_theta: tuple
    integrator_entry: str = "ros_integrate"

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

    def fmu_name(self, variable: Variable) -> str:
        """Identifier of a variable in an FMU (no ``+``/``-``; ``f`` is ``force``)."""
        name = {"f": "force"}.get(variable.name, variable.name)
        return name.replace("+", "_plus").replace("-", "_minus")

    def theta(self, values=None) -> tuple[float, ...]:
        """Validated θ (SI floats) from None (the defaults), or text, a mapping or a
        sequence whose entries may carry units (:func:`symhyd.quantities.theta_with_units`).
        Text ``name=value`` or a mapping may name only some parameters: the others keep
        their defaults.
        """
        from symhyd.quantities import split_theta_text, theta_with_units

        defaults = dict(zip(self.parameter_names, self.default_theta, strict=True))
        if values is None:
            values = {}
        if isinstance(values, str):
            values = split_theta_text(values, len(self.parameters), self.parameter_names)
        if isinstance(values, dict):
            # Parameters not given keep their defaults (Figure 2 for the cylinder's).
            values = {**{k: v for k, v in defaults.items() if v is not None}, **values}
            missing = [n for n in self.parameter_names if n not in values]
            if missing:
                raise ParameterError(
                    f"model {self.name!r} has no default value for parameter(s) {missing}: "
                    "give them in theta"
                )
        return theta_with_units(values, self.model)

    # ---- casadi Functions -----------------------------------------------------------
    def rhs_function(self) -> ca.Function:
        """``(x, u, theta) -> xdot``: the right-hand side with square-root guards."""
        from symhyd.numeric.functions import guarded_rhs_function

        return guarded_rhs_function(self.model)

    def output_function(self) -> ca.Function:
        """``(x, u, theta) -> y``: the measured outputs (u unused where they do not need it)."""
        return _output_function(self.model)

    def margins_function(self) -> ca.Function:
        """``(x, theta, eps) -> m``: normalized face margins (> 0 open / >= 0 closed inside)."""
        return _margins_function(self.model)

    def state_scale_function(self) -> ca.Function:
        """``(theta) -> x_scale``: :meth:`state_scale` as a casadi Function (for C)."""
        return _state_scale_function(self.model)

    def state_scale(self, theta) -> np.ndarray:
        """Natural per-state scales (the FMU's nominal values, the error weights)."""
        from symhyd.numeric.problem import natural_state_scale

        return natural_state_scale(self.model, self.theta(theta))

    def test_initial_state(self, theta) -> np.ndarray:
        """The paper's test initial state x(0) = (0, 0, P/2, (A+/A-) P/2), further states 0
        (the cylinder family); zeros for a model without those parameters."""
        th = dict(zip(self.parameter_names, self.theta(theta), strict=True))
        n = len(self.states)
        if {"P", "A+", "A-"} <= set(th) and n >= 4:
            P = th["P"]
            return np.array([0.0, 0.0, P / 2, th["A+"] / th["A-"] * P / 2] + [0.0] * (n - 4))
        return np.zeros(n)

    def linearization_point(self, theta) -> np.ndarray:
        """The point of the paper's linearization (12): s = 0, v = 0, p+ = p- = P/2."""
        x = self.test_initial_state(theta)
        if len(x) >= 4:
            x[3] = x[2]
        return x

    def simulate(self, theta, x0, u, t_grid, **options):
        """:func:`symhyd.numeric.simulation.simulate` for this model."""
        from symhyd.numeric.simulation import simulate

        return simulate(self.model, self.theta(theta), x0, u, t_grid, **options)

    # ---- compiled Rosenbrock integrator --------------------------------------------
    def integrator_source(self, signal_cls: type) -> str:
        """C source of the compiled Rosenbrock integrator (model code + driver), entry
        point :attr:`integrator_entry`, parameter vector as :meth:`integrator_layout`."""
        from symhyd.numeric.problem import scaled_problem
        from symhyd.numeric.rosenbrock.source import generated_source

        return generated_source(scaled_problem(self.model, signal_cls))

    def integrator_layout(self) -> dict[str, int]:
        """Offsets in the integrator's parameter vector (theta, x_scale, t0, T, eps, freeze,
        signal) and its sizes."""
        from symhyd.numeric.problem import ParameterLayout

        lay = ParameterLayout(len(self.parameters), len(self.states), 0)
        return {
            "theta": lay.theta.start,
            "x_scale": lay.x_scale.start,
            "t0": lay.t0,
            "T": lay.T,
            "eps": lay.eps,
            "freeze": lay.freeze,
            "signal": lay.signal.start,
            "n_states": len(self.states),
            "n_faces": len(self.faces),
        }

    # ---- nondimensional representation (the cylinder's Proposition 1) ---------------
    def groups(self, theta=None) -> dict[str, float]:
        """The structure-preserving groups (D*, A*, P*) of θ (Proposition 1)."""
        self._cylinder_only("the nondimensional representation")
        from symhyd.models.hydraulic_cylinder.paper import numeric_scales

        sc = numeric_scales(self.theta(theta))
        return {"D*": sc["Dstar"], "A*": sc["Astar"], "P*": sc["Pstar"]}

    def group_theta_map(self) -> tuple[str | float, ...]:
        """θ_special in terms of the groups: per θ entry a group name or the constant 1."""
        self._cylinder_only("the nondimensional representation")
        from symhyd.models.hydraulic_cylinder.parameters import theta_special

        probe = theta_special(2.0, 0.5, 3.0)  # distinct values identify the slots
        names = {2.0: "D*", 0.5: "A*", 3.0: "P*"}
        return tuple(names.get(v, v) for v in probe)

    def _cylinder_only(self, what: str) -> None:
        if self.name != "cylinder":
            raise ParameterError(
                f"{what} is available for the model 'cylinder' only, not {self.name!r}"
            )


@cache
def _output_function(model) -> ca.Function:
    from symhyd.numeric.functions import output_function, outputs_depend_on_input

    f = output_function(model)
    n, m, q = len(model.states), len(model.inputs), len(model.parameters)
    x, u, th = ca.SX.sym("x", n), ca.SX.sym("u", m), ca.SX.sym("theta", q)
    y = f(x, u, th) if outputs_depend_on_input(model) else f(x, th)
    return ca.Function("outputs", [x, u, th], [y], ["x", "u", "theta"], ["y"])


@cache
def _state_scale_function(model) -> ca.Function:
    from symhyd.numeric.problem import scale_function

    f = scale_function(model)
    th = ca.SX.sym("theta", len(model.parameters))
    xs = f(th)
    # No scale rule for a state (0): weight it by 1, as natural_state_scale does.
    xs = ca.if_else(xs > 0, xs, 1.0)
    return ca.Function("xscale", [th], [xs], ["theta"], ["x_scale"])


@cache
def _margins_function(model) -> ca.Function:
    from symhyd.numeric.problem import margin_function

    n, q = len(model.states), len(model.parameters)
    x, th, eps = ca.SX.sym("x", n), ca.SX.sym("theta", q), ca.SX.sym("eps")
    m = margin_function(model)(x, th, _state_scale_function(model)(th), eps)
    return ca.Function("margins", [x, th, eps], [m], ["x", "theta", "eps"], ["m"])


def _var(v) -> Variable:
    return Variable(v.name, v.unit, getattr(v, "description", "") or v.name)


@cache
def _access(model) -> ModelAccess:
    from symhyd.models import card_of
    from symhyd.numeric.problem import face_analysis

    if len(model.inputs) != 1:
        raise ParameterError(
            f"model {model.name!r} has {len(model.inputs)} inputs: the FMU and python-control "
            "targets handle models with one input"
        )
    # Nominal values travel with the model's card; a parameter without one gets none (never
    # another model's value by a matching name).
    nominal = card_of(model).nominal_values
    faces = face_analysis(model)
    return ModelAccess(
        model=model,
        name=model.name,
        parameters=tuple(_var(v) for v in model.parameters),
        states=tuple(_var(v) for v in model.states),
        input=_var(model.inputs[0]),
        outputs=tuple(Variable(n, u, n) for n, _, u in model.outputs),
        faces=tuple(f.name for f in faces),
        open_faces=tuple(bool(f.open) for f in faces),
        default_theta=tuple(nominal.get(n) for n in model.parameter_names),
    )


def model_access(model=None) -> ModelAccess:
    """The :class:`ModelAccess` of a model.

    Parameters
    ----------
    model : None, str, PortHamiltonianModel or ModelAccess
        None: the paper's cylinder; a name from the model library (``symhyd models``).

    Raises
    ------
    ParameterError
        An unknown model name (the message lists the known ones).
    """
    if isinstance(model, ModelAccess):
        return model
    from symhyd.models import resolve

    return _access(resolve(model))
