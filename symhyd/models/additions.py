"""Add physics to a port-Hamiltonian model without retyping it (Remark 1's missing effects).

A library variant is the paper's cylinder *plus* terms: a new parameter, a term of H, an
entry of J or R, a drift column, or a new state. :func:`extend` takes the base model's
declaration (H, J, R, g, drift, domain, outputs, variables) and returns a new
:class:`~symhyd.symbolic.phmodel.PortHamiltonianModel` with the increments added, so the base
equations are written exactly once (in :mod:`symhyd.models.hydraulic_cylinder`).

Helpers read the base model's *physics* from its declaration instead of retyping it:
:func:`chamber_volumes` gives V± = −∂H/∂p± (H is linear in the pressures) and
:func:`velocity` gives v = ∂H/∂p_m (the co-energy of the momentum).
"""

from __future__ import annotations

import sympy as sp

from symhyd.symbolic.phmodel import PortHamiltonianModel, Variable

__all__ = [
    "chamber_volumes",
    "extend",
    "symbol",
    "velocity",
]


def symbol(model: PortHamiltonianModel, name: str) -> sp.Symbol:
    """The sympy symbol of the state, input or parameter called ``name`` in ``model``."""
    for var in (*model.states, *model.inputs, *model.parameters):
        if var.name == name:
            return var.symbol
    raise KeyError(f"model {model.name!r} has no variable named {name!r}")


def _grad(model: PortHamiltonianModel, state: str) -> sp.Expr:
    return sp.diff(model.H, symbol(model, state))


def chamber_volumes(model: PortHamiltonianModel) -> tuple[sp.Expr, sp.Expr]:
    """V+(s), V−(s) [m^3] read from the cylinder's energy: V± = −∂H/∂p±.

    The paper's H = p_m²/(2M) − V+(b + p+) − V−(b + p−) is linear in p±, so the pressure
    efforts ∂H/∂p± are the (negative) chamber volumes; every hydraulic addition uses them.
    """
    return -_grad(model, "p_plus"), -_grad(model, "p_minus")


def velocity(model: PortHamiltonianModel) -> sp.Expr:
    """Piston velocity v = ∂H/∂p_m [m/s] (= p_m/M for the paper's kinetic energy)."""
    return _grad(model, "p_m")


def _index(model: PortHamiltonianModel, state: str) -> int:
    return [v.name for v in model.states].index(state)


def _pad(matrix: sp.Matrix, n: int, m: int | None = None) -> sp.Matrix:
    """Embed ``matrix`` top-left in an n x m zero matrix (new states come last)."""
    m = matrix.shape[1] if m is None else m
    out = sp.zeros(n, m)
    out[: matrix.shape[0], : matrix.shape[1]] = matrix
    return out


def extend(
    base: PortHamiltonianModel,
    *,
    name: str,
    parameters: tuple[Variable, ...] = (),
    states: tuple[Variable, ...] = (),
    inputs: tuple[Variable, ...] | None = None,
    H: sp.Expr = sp.S.Zero,
    J: dict[tuple[str, str], sp.Expr] | None = None,
    R: dict[tuple[str, str], sp.Expr] | None = None,
    drift: dict[str, sp.Expr] | None = None,
    g: sp.Matrix | None = None,
    description: str = "",
) -> PortHamiltonianModel:
    """A new model = ``base`` + the given increments.

    Parameters
    ----------
    base : PortHamiltonianModel
        The model to extend (not modified; models are values).
    name : str
        Registry name of the new model.
    parameters, states : tuple of Variable
        Appended after the base's (declaration order = vector order).
    inputs : tuple of Variable, optional
        Replace the base's inputs (then ``g`` must be given); default: keep them.
    H : sympy expression
        Added to the base energy [J].
    J, R : dict (state name, state name) -> expression
        Entries added to J and R (give both (i, j) and (j, i) for off-diagonal ones).
    drift : dict state name -> expression
        Added to the drift column [state unit / s].
    g : Matrix, optional
        Replaces the (padded) input matrix, n x m for the new state and input counts.
    description : str
        One-line description.
    """
    n = len(base.states) + len(states)
    all_states = (*base.states, *states)
    names = [v.name for v in all_states]

    def added(base_matrix, entries):
        out = _pad(sp.Matrix(base_matrix), n, n)
        for (i, j), expr in (entries or {}).items():
            out[names.index(i), names.index(j)] += expr
        return out

    drift_col = _pad(sp.Matrix(base.drift), n, 1)
    for state, expr in (drift or {}).items():
        drift_col[names.index(state), 0] += expr
    if inputs is None:
        inputs = base.inputs
        g = _pad(sp.Matrix(base.g), n) if g is None else g
    elif g is None:
        raise ValueError("new inputs need a new g")
    return PortHamiltonianModel(
        # The model's own name is an identifier (generated file names); the registry's has dashes.
        name=name.replace("-", "_"),
        states=all_states,
        inputs=tuple(inputs),
        parameters=(*base.parameters, *parameters),
        H=base.H + H,
        J=added(base.J, J),
        R=added(base.R, R),
        g=sp.Matrix(g),
        drift=drift_col,
        domain=base.domain,
        outputs=base.outputs,
        description=description,
    )
