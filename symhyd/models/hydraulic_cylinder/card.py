"""The card of the paper's cylinder and of its library variants.

What the workflow needs beyond the equations, written once: Figure 2's values as the
nominal ones, Proposition 1's unity set, the test initial state of Section IV-A
x(0) = (0, 0, P/2, (A+/A-) P/2) as an expression (added states start at 0), the spool as
the driven input with the paper's A_u* = 0.01, and FIT over y0 = (p+, p-, f, s).
"""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import sympy as sp

from symhyd.models.card import ModelCard
from symhyd.models.hydraulic_cylinder.model import cylinder
from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA, PARAMETER_NAMES
from symhyd.symbolic.phmodel import PortHamiltonianModel

__all__ = ["PROPOSITION1_UNITY", "card", "variant_card"]

#: Proposition 1: the parameters made unity by the structure-preserving scaling.
PROPOSITION1_UNITY: tuple[str, ...] = ("M", "A+", "L", "b", "C")

#: The outputs y0 of Section IV-A that FIT compares.
FIT_OUTPUTS: tuple[str, ...] = ("p_plus", "p_minus", "f", "s")
#: The paper file's names of their FITs (the force's is ``fit_force``, not ``fit_f``).
FIT_VARIABLES = {"p_plus": "fit_p_plus", "p_minus": "fit_p_minus", "f": "fit_force", "s": "fit_s"}

#: File prefix of the library cylinder's generated code (generated/hydcyl.c, ...).
CODE_NAME = "hydcyl"

FIGURE2_SOURCE = "Figure 2 of the paper (identified parameters of the experimental setup)"


def _test_state(model: PortHamiltonianModel) -> tuple[sp.Expr, ...]:
    p = model.params
    P, Ap, Am = p["P"], p["A+"], p["A-"]
    base = (sp.Integer(0), sp.Integer(0), P / 2, Ap / Am * P / 2)
    return base + (sp.Integer(0),) * (len(model.states) - len(base))


def variant_card(
    model: PortHamiltonianModel, description: str = "", singular_limits=None
) -> ModelCard:
    """The card of the cylinder or a model that extends it (added parameters get no nominal
    value; added states start at 0; the driven input is the model's first: the spool, or its
    reference for the servo valve).

    Parameters
    ----------
    model : PortHamiltonianModel
        The cylinder, or the cylinder plus terms (:func:`symhyd.models.additions.extend`).
    description : str
        One line for listings.
    singular_limits : mapping, optional
        :attr:`ModelCard.singular_limits` (the servo valve's τ -> 0).

    Returns
    -------
    ModelCard
    """
    return ModelCard(
        model,
        nominal=dict(zip(PARAMETER_NAMES, FIGURE2_THETA, strict=True)),
        nominal_source=FIGURE2_SOURCE,
        unity=PROPOSITION1_UNITY,
        initial_state=_test_state(model),
        amplitude=0.01,
        fit_outputs=FIT_OUTPUTS,
        fit_variables=FIT_VARIABLES,
        description=description or model.description,
        singular_limits=singular_limits,
    )


@cache
def card() -> ModelCard:
    """The card of the library model ``cylinder`` (the paper's nominal model (5)).

    Returns
    -------
    ModelCard

    Examples
    --------
    >>> from symhyd.models.hydraulic_cylinder.card import card
    >>> c = card()
    >>> c.unity_set()
    ('M', 'A+', 'L', 'b', 'C')
    >>> [float(v) for v in c.x0(c.theta())]
    [0.0, 0.0, 3500000.0, 4537037.037037037]
    """
    return replace(variant_card(cylinder()), code_name=CODE_NAME)
