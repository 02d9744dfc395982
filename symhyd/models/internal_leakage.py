"""``cylinder-internal-leakage``: the paper's cylinder with a leak across the piston.

Physics: a laminar leak Q_i = C_i (p+ − p−) [m^3/s] from the cap chamber to the rod
chamber, so dp+/dt gains −b Q_i/V+ and dp−/dt gains +b Q_i/V−.

Where it sits: in **J**, as the state-dependent skew pair
J[p+, p−] = −J[p−, p+] = b C_i (p+ − p−)/(V+ V−). Why: the paper's energy is linear in
the pressures, ∂H/∂p± = −V±, so J ∇H gives exactly (−b Q_i/V+, +b Q_i/V−) in the pressure
rows, and the term adds nothing to dH/dt (∇Hᵀ J ∇H = 0): with this H the leak is
*power-neutral*. Its true dissipation (the throttling loss Q_i (p+ − p−) ≥ 0) would only
show in a storage function quadratic in the pressures, which the nominal model does not
use. No drift, no R entry; the structure report stays clean.

Scaling: one new group. With Proposition 1's T_s = sqrt(M L/(b A+)) and pressure scale b,
C_i* = T_s b C_i/(A+ L) = C_i sqrt(M b/(A+^3 L)); C_i = 0 is the paper's model.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from symhyd.models.additions import chamber_volumes, extend, symbol
from symhyd.models.card import ModelCard
from symhyd.models.hydraulic_cylinder.card import variant_card
from symhyd.models.hydraulic_cylinder.model import cylinder
from symhyd.symbolic.phmodel import PortHamiltonianModel, Variable

NAME = "cylinder-internal-leakage"
DESCRIPTION = "cylinder + internal leakage Q = C_i (p+ - p-) across the piston"
C_i = Variable(
    sp.Symbol("C_i", positive=True),
    "m**3/(s*Pa)",
    "C_i",
    "internal (cross-piston) leakage coefficient",
)
PARAMETERS = (C_i,)


def add_internal_leakage(
    model: PortHamiltonianModel, name: str = NAME, description: str = DESCRIPTION
) -> PortHamiltonianModel:
    """``model`` + the cross-piston leak, placed in J (see the module docstring)."""
    Vp, Vm = chamber_volumes(model)
    b = symbol(model, "b")
    pp, pn = symbol(model, "p_plus"), symbol(model, "p_minus")
    a = b * C_i.symbol * (pp - pn) / (Vp * Vm)
    return extend(
        model,
        name=name,
        parameters=PARAMETERS,
        J={("p_plus", "p_minus"): a, ("p_minus", "p_plus"): -a},
        description=description,
    )


@cache
def model() -> PortHamiltonianModel:
    """The registered ``cylinder-internal-leakage`` model."""
    return add_internal_leakage(cylinder())


@cache
def card() -> ModelCard:
    """The card of ``cylinder-internal-leakage``: the cylinder's (Figure 2, Proposition 1, the test state);
    the added parameters have no nominal value."""
    return variant_card(model())
