"""``cylinder-servo-valve``: the paper's cylinder behind a first-order servo valve.

Physics: the spool no longer follows the command instantly. Its displacement x_v [m] is
a fifth state with first-order dynamics tau dx_v/dt = u_ref − x_v (time constant tau [s]),
the spool *reference* u_ref [m] is the input, and the Bernoulli flows (2) are driven by
x_v instead of u: Q+ = B(p+, +x_v) x_v, Q− = B(p−, −x_v) x_v.

Where it sits:

* the valve flows move from g u to the **drift**: they are the base model's g(x, u) u with
  u replaced by the state x_v. They cannot be a J or R entry, because ∂H/∂x_v = 0 (the
  spool stores no energy in this model), so no matrix times ∇H reaches them;
* the spool lag −x_v/tau is **drift** too, and the reference enters through
  g = (0, 0, 0, 0, 1/tau)ᵀ. The port output gᵀ∇H = 0: the reference carries no power,
  and the hydraulic supply power now shows up as ∇Hᵀ drift;
* H, J, R are the base model's, padded with a zero row/column for x_v.

The lag is monotone, so |x_v(t)| never exceeds max(|x_v(0)|, sup |u_ref|): the spool's
limits are those of its reference (no separate spool-stroke stop is modelled).

Scaling: the spool scales like the input (U_s), so the lag keeps its form only with the
same scale for x_v and u_ref; one new group, tau* = tau/T_s = tau sqrt(b A+/(M L)).
tau → 0 is the paper's model (a singular limit: the variants layer runs the cylinder
there).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from symhyd.models.additions import extend
from symhyd.models.card import ModelCard
from symhyd.models.hydraulic_cylinder.card import card as cylinder_card
from symhyd.models.hydraulic_cylinder.card import variant_card
from symhyd.models.hydraulic_cylinder.model import cylinder
from symhyd.symbolic.phmodel import PortHamiltonianModel, Variable

NAME = "cylinder-servo-valve"
DESCRIPTION = (
    "cylinder + first-order servo valve: spool x_v is a state, its reference u_ref the input"
)
tau = Variable(sp.Symbol("tau", positive=True), "s", "tau", "spool time constant")
x_v = Variable(sp.Symbol("x_v", real=True), "m", "x_v", "spool displacement")
u_ref = Variable(sp.Symbol("u_ref", real=True), "m", "u_ref", "spool reference (command)")
PARAMETERS = (tau,)


def add_servo_valve(
    model: PortHamiltonianModel, name: str = NAME, description: str = DESCRIPTION
) -> PortHamiltonianModel:
    """``model`` + first-order spool dynamics (see the module docstring)."""
    (u,) = (v.symbol for v in model.inputs)
    flows = (sp.Matrix(model.g) * sp.Matrix([u])).subs(u, x_v.symbol)
    names = [v.name for v in model.states]
    drift = {nm: flows[i] for i, nm in enumerate(names) if flows[i] != 0}
    drift["x_v"] = -x_v.symbol / tau.symbol
    g = sp.zeros(len(names) + 1, 1)
    g[len(names), 0] = 1 / tau.symbol
    return extend(
        model,
        name=name,
        parameters=PARAMETERS,
        states=(x_v,),
        inputs=(u_ref,),
        g=g,
        drift=drift,
        description=description,
    )


@cache
def model() -> PortHamiltonianModel:
    """The registered ``cylinder-servo-valve`` model."""
    return add_servo_valve(cylinder())


@cache
def card() -> ModelCard:
    """The card of ``cylinder-servo-valve``: the cylinder's (Figure 2, Proposition 1, the test state);
    the added parameters have no nominal value. τ -> 0 is a singular limit: the spool follows
    its reference (u = x_v), which is the cylinder itself."""
    return variant_card(model(), singular_limits={"tau": cylinder_card})
