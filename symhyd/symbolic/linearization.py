"""Linearization of any port-Hamiltonian model at an operating point, and transfer matrices.

d x̂/dt = A x̂ + B û,  ŷ = C x̂ + D û,  with x̂ = x − x_op, û = u − u_op.

A switched input path needs care (READING-NOTES §4). When u_op sits on a switching
surface of a Piecewise g (the cylinder's valve B(r, u) at u = 0, where B(r, 0) = 0 by
definition), the derivative ∂(g u)/∂u taken *at* u_op is 0 and the linearized model
loses its input. The input gain is then the one-sided limit
lim_{u_k → u_op,k ±} (f(x_op, u) − f(x_op, u_op)) / (u_k − u_op,k) on each branch; the
limits must agree (for the cylinder at p± = P/2 they do: C sqrt(P/2)), else it is an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = ["LinearModel", "linearize", "transfer_matrix", "laplace_variable"]


def laplace_variable() -> sp.Symbol:
    """The Laplace variable p (the paper's notation)."""
    return sp.Symbol("p")


@dataclass(frozen=True)
class LinearModel:
    """d x̂/dt = A x̂ + B û, ŷ = C x̂ + D û around (x_op, u_op).

    Attributes
    ----------
    A : Matrix (n×n), B : Matrix (n×m), C : Matrix (k×n), D : Matrix (k×m)
        In the model's parameter symbols.
    x_op : Matrix
        The operating state.
    u_op : Matrix or None
        The operating input (zeros when None).
    """

    A: sp.Matrix
    B: sp.Matrix
    C: sp.Matrix
    D: sp.Matrix
    x_op: sp.Matrix
    u_op: sp.Matrix | None = None


def linearize(model, x_op, u_op=None, outputs=None) -> LinearModel:
    """Linearize ``model`` at (x_op, u_op).

    Parameters
    ----------
    model : PortHamiltonianModel
    x_op : sequence of sympy expressions
        One entry per state (may involve the parameters, e.g. P/2).
    u_op : sequence, optional
        One entry per input (default zeros).
    outputs : Matrix, optional
        Output expressions (default: the model's declared outputs).

    Returns
    -------
    LinearModel
        A = ∂f/∂x, B from ∂f/∂u or, on a switching surface, from the one-sided limits,
        C = ∂y/∂x, D = ∂y/∂u, all at the operating point and simplified.

    Raises
    ------
    ValueError
        If the one-sided input gains differ (the model has no linearization there).
    """
    x_op = sp.Matrix(list(x_op))
    u_op = sp.zeros(len(model.inputs), 1) if u_op is None else sp.Matrix(list(u_op))
    at = dict(zip(model.x, x_op, strict=True))
    at_u = dict(zip(model.u, u_op, strict=True))
    branches = model.moving_branches
    f_ref = model.rhs_on(branches[0])
    A = f_ref.subs(at_u).jacobian(model.x).subs(at).applyfunc(sp.simplify)
    cols = []
    for k, uk in enumerate(model.u):
        name = model.inputs[k].name
        switched = any(b.sign(name) is not None for b in branches)
        if not switched or u_op[k] != 0:
            # A smooth input path: the ordinary derivative on the branch holding u_op.
            br = _branch_at(model, u_op) if switched else branches[0]
            fb = model.rhs_on(br)
            cols.append(fb.diff(uk).subs(at_u).subs(at).applyfunc(sp.simplify))
            continue
        rest = {u: v for u, v in at_u.items() if u != uk}
        limits = []
        for br in branches:
            direction = "+" if br.sign(name) > 0 else "-"
            fb = model.rhs_on(br).subs(rest).subs(at)
            f0 = fb.subs(uk, 0)
            limits.append(
                (fb - f0).applyfunc(lambda e, d=direction, v=uk: sp.limit(e / v, v, 0, d))
            )
        for other in limits[1:]:
            if (limits[0] - other).applyfunc(sp.simplify) != sp.zeros(len(model.states), 1):
                raise ValueError(
                    f"one-sided input gains of {name} differ at the operating point: "
                    "the model has no linearization there"
                )
        cols.append(limits[0].applyfunc(sp.simplify))
    B = sp.Matrix.hstack(*cols) if cols else sp.zeros(len(model.states), 0)
    y = sp.Matrix(model.output_exprs if outputs is None else outputs)
    Cy = y.jacobian(model.x).subs(at_u).subs(at)
    Dy = y.jacobian(model.u).subs(at_u).subs(at) if len(model.inputs) else sp.zeros(y.rows, 0)
    return LinearModel(A=A, B=B, C=Cy, D=Dy, x_op=x_op, u_op=u_op)


def _branch_at(model, u_op):
    signs = {
        v.name: (1 if val > 0 else -1 if val < 0 else 0)
        for v, val in zip(model.inputs, u_op, strict=True)
    }
    for br in model.branches:
        if all(signs.get(n, sg) == sg for n, sg in br.signs):
            return br
    return model.branches[0]


def transfer_matrix(lm: LinearModel, p: sp.Symbol | None = None) -> sp.Matrix:
    """G(p) = C (pI − A)⁻¹ B + D, simplified rational functions of the Laplace variable."""
    p = laplace_variable() if p is None else p
    G = lm.C * (p * sp.eye(lm.A.rows) - lm.A).LUsolve(lm.B) + lm.D
    return G.applyfunc(lambda e: sp.factor(sp.cancel(e)))
