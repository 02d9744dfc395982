"""``cylinder-spring-load``: the paper's cylinder driving a load spring K.

Physics: a spring K [N/m] between the piston and the frame, relaxed at s = 0 (mid-stroke),
so M s'' gains −K s.

Where it sits: in **H**, which gains the stored spring energy K s²/2; the force −K s then
comes out of the existing J entry J[p_m, s] = −1 acting on ∂H/∂s. J, R and the drift are
unchanged, and the power balance dH/dt = −D v² + yᵀu still holds with the new H. The test
initial state (s = 0, force balance A+ p+ = A− p−) is still an equilibrium.

Scaling: one new group. The energy scale is b A+ L and s scales with L, so
K* = K L²/(b A+ L) = K L/(b A+); K = 0 is the paper's model.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from symhyd.models.additions import extend, symbol
from symhyd.models.card import ModelCard
from symhyd.models.hydraulic_cylinder.card import variant_card
from symhyd.models.hydraulic_cylinder.model import cylinder
from symhyd.symbolic.phmodel import PortHamiltonianModel, Variable

NAME = "cylinder-spring-load"
DESCRIPTION = "cylinder + load spring K s (energy K s^2/2 in H)"
K = Variable(sp.Symbol("K", positive=True), "N/m", "K", "load spring stiffness")
PARAMETERS = (K,)


def add_spring_load(
    model: PortHamiltonianModel, name: str = NAME, description: str = DESCRIPTION
) -> PortHamiltonianModel:
    """``model`` + a load spring, placed in H (see the module docstring)."""
    s = symbol(model, "s")
    return extend(
        model, name=name, parameters=PARAMETERS, H=K.symbol * s**2 / 2, description=description
    )


@cache
def model() -> PortHamiltonianModel:
    """The registered ``cylinder-spring-load`` model."""
    return add_spring_load(cylinder())


@cache
def card() -> ModelCard:
    """The card of ``cylinder-spring-load``: the cylinder's (Figure 2, Proposition 1, the test state);
    the added parameters have no nominal value."""
    return variant_card(model())
