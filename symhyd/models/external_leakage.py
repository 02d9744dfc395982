"""``cylinder-external-leakage``: the paper's cylinder with a leak out of each chamber.

Physics: laminar leaks to the drain (at pressure 0), Q_e± = C_e p± [m^3/s], so
dp±/dt gains −b C_e p±/V±.

Where it sits: in **R**, with the entries R[p±, p±] = −b C_e p±/V±², which are
*negative*: the structure report says R is not positive semidefinite, and that is the
finding, not a bug. Why no R ⪰ 0 exists: the term adds ∇Hᵀ w = (−V+)(−b C_e p+/V+) +
(−V−)(−b C_e p−/V−) = b C_e (p+ + p−) ≥ 0 to dH/dt, while any R ⪰ 0 contributes
−∇Hᵀ R ∇H ≤ 0, and J contributes 0. With the paper's H (linear in the pressures,
∂H/∂p± = −V± < 0) draining fluid *raises* H, so the nominal H is not a dissipation
inequality's storage function for this model. (A drift column would hide the same sign
in a place the structure check does not look; R shows it.)

Scaling: one new group, C_e* = T_s b C_e/(A+ L) = C_e sqrt(M b/(A+^3 L)); C_e = 0 is the
paper's model.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from symhyd.models.additions import chamber_volumes, extend, symbol
from symhyd.models.card import ModelCard
from symhyd.models.hydraulic_cylinder.card import variant_card
from symhyd.models.hydraulic_cylinder.model import cylinder
from symhyd.symbolic.phmodel import PortHamiltonianModel, Variable

NAME = "cylinder-external-leakage"
DESCRIPTION = "cylinder + external leakage Q = C_e p+- out of each chamber (R not PSD)"
C_e = Variable(
    sp.Symbol("C_e", positive=True),
    "m**3/(s*Pa)",
    "C_e",
    "external leakage coefficient of each chamber (to drain at 0 Pa)",
)
PARAMETERS = (C_e,)


def add_external_leakage(
    model: PortHamiltonianModel, name: str = NAME, description: str = DESCRIPTION
) -> PortHamiltonianModel:
    """``model`` + the chamber-to-drain leaks, placed in R (not PSD; see the module docstring)."""
    Vp, Vm = chamber_volumes(model)
    b = symbol(model, "b")
    pp, pn = symbol(model, "p_plus"), symbol(model, "p_minus")
    ce = C_e.symbol
    return extend(
        model,
        name=name,
        parameters=PARAMETERS,
        R={
            ("p_plus", "p_plus"): -b * ce * pp / Vp**2,
            ("p_minus", "p_minus"): -b * ce * pn / Vm**2,
        },
        description=description,
    )


@cache
def model() -> PortHamiltonianModel:
    """The registered ``cylinder-external-leakage`` model."""
    return add_external_leakage(cylinder())


@cache
def card() -> ModelCard:
    """The card of ``cylinder-external-leakage``: the cylinder's (Figure 2, Proposition 1, the test state);
    the added parameters have no nominal value."""
    return variant_card(model())
