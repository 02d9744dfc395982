"""``cylinder-extended``: every addition of Remark 1 at once.

The paper's cylinder + internal leakage (J) + external leakage (R, not PSD) + smooth
Coulomb friction (drift) + a load spring (H) + a first-order servo valve (spool state,
flows and lag in the drift). Built by composing the single additions, each written once in
its own module; the servo valve comes last because it turns the input into a state.

Parameters: M, D, L, A+, A-, b, C, P, C_i, C_e, F_c, v_s, K, tau; states s, p_m, p+, p−, x_v;
input u_ref. Groups: the paper's three plus C_i*, C_e*, F_c*, v_s*, K*, tau* (nine).
"""

from __future__ import annotations

from functools import cache

from symhyd.models.card import ModelCard
from symhyd.models.coulomb_friction import add_coulomb_friction
from symhyd.models.external_leakage import add_external_leakage
from symhyd.models.hydraulic_cylinder.card import variant_card
from symhyd.models.hydraulic_cylinder.model import cylinder
from symhyd.models.internal_leakage import add_internal_leakage
from symhyd.models.servo_valve import add_servo_valve
from symhyd.models.spring_load import add_spring_load
from symhyd.symbolic.phmodel import PortHamiltonianModel

NAME = "cylinder-extended"
DESCRIPTION = "cylinder + internal/external leakage + Coulomb friction + load spring + servo valve"


def add_all_but_servo(model: PortHamiltonianModel, name: str = NAME) -> PortHamiltonianModel:
    """``model`` + leaks, friction and spring (the extended model's tau -> 0 limit)."""
    m = add_internal_leakage(model, name, DESCRIPTION)
    m = add_external_leakage(m, name, DESCRIPTION)
    m = add_coulomb_friction(m, name, DESCRIPTION)
    return add_spring_load(m, name, DESCRIPTION)


def add_all(model: PortHamiltonianModel, name: str = NAME) -> PortHamiltonianModel:
    """``model`` + all five additions of Remark 1."""
    return add_servo_valve(add_all_but_servo(model, name), name, DESCRIPTION)


@cache
def model() -> PortHamiltonianModel:
    """The registered ``cylinder-extended`` model."""
    return add_all(cylinder())


@cache
def card() -> ModelCard:
    """The card of ``cylinder-extended``: the cylinder's (Figure 2, Proposition 1, the test state);
    the added parameters have no nominal value. τ -> 0 is a singular limit: the model with
    every addition but the servo valve (u = x_v)."""
    return variant_card(model(), singular_limits={"tau": _without_servo_card})


@cache
def _without_servo_card() -> ModelCard:
    return variant_card(add_all_but_servo(cylinder()))
