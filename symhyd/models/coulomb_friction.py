"""``cylinder-coulomb-friction``: the paper's cylinder with smooth Coulomb friction.

Physics: a friction force F_c tanh(v/v_s) [N] opposing the piston velocity v, a smooth
sign(v) with regularization velocity v_s; dp_m/dt gains −F_c tanh(v/v_s).

Where it sits: in the **drift**, drift[p_m] = −F_c tanh(v/v_s) with v = ∂H/∂p_m. It is
dissipative, ∇Hᵀ drift = −F_c v tanh(v/v_s) ≤ 0, so it *could* be the R entry
R[p_m, p_m] = F_c tanh(v/v_s)/v ≥ 0; but that entry is 0/0 at v = 0, which is exactly the
test initial state (v(0) = 0), and any layer evaluating R numerically would get NaN. The
drift form is finite and smooth everywhere (tanh is bounded, its slope at 0 is 1/v_s).

Scaling: two new groups. The momentum scale is sqrt(M L b A+), the velocity scale L/T_s,
so F_c* = F_c/(b A+) (force over the stall force b A+) and v_s* = v_s T_s/L =
v_s sqrt(M/(L b A+)); F_c = 0 is the paper's model (v_s* then does not matter).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from symhyd.models.additions import extend, velocity
from symhyd.models.card import ModelCard
from symhyd.models.hydraulic_cylinder.card import variant_card
from symhyd.models.hydraulic_cylinder.model import cylinder
from symhyd.symbolic.phmodel import PortHamiltonianModel, Variable

NAME = "cylinder-coulomb-friction"
DESCRIPTION = "cylinder + Coulomb friction F_c tanh(v/v_s) on the piston (smooth at v = 0)"
F_c = Variable(sp.Symbol("F_c", positive=True), "N", "F_c", "Coulomb friction force")
v_s = Variable(sp.Symbol("v_s", positive=True), "m/s", "v_s", "friction regularization velocity")
PARAMETERS = (F_c, v_s)


def add_coulomb_friction(
    model: PortHamiltonianModel, name: str = NAME, description: str = DESCRIPTION
) -> PortHamiltonianModel:
    """``model`` + smooth Coulomb friction, placed in the drift (see the module docstring)."""
    v = velocity(model)
    return extend(
        model,
        name=name,
        parameters=PARAMETERS,
        drift={"p_m": -F_c.symbol * sp.tanh(v / v_s.symbol)},
        description=description,
    )


@cache
def model() -> PortHamiltonianModel:
    """The registered ``cylinder-coulomb-friction`` model."""
    return add_coulomb_friction(cylinder())


@cache
def card() -> ModelCard:
    """The card of ``cylinder-coulomb-friction``: the cylinder's (Figure 2, Proposition 1, the test state);
    the added parameters have no nominal value."""
    return variant_card(model())
