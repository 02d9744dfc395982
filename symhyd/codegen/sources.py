"""The sympy expressions that the code generator turns into C and numpy code, for any model.

Everything here is *derived* from a :class:`~symhyd.symbolic.phmodel.PortHamiltonianModel`:
the right-hand side, its state Jacobian, the outputs, the port output, the energy and the
face expressions of Ω come from the model; (A, B, C, D) and the transfer-function gain
come from :func:`symhyd.symbolic.linearization.linearize` at the center of Ω's box
(:func:`operating_point`). Nothing is retyped.

Each generated function is a :class:`FunctionSpec` (name, argument symbols, result,
units). :func:`source_hash` hashes their ``srepr`` so that every generated file says
exactly which expressions it was generated from.

Two versions of the right-hand side and its Jacobian, in both backends
-----------------------------------------------------------------------
``rhs``, ``rhs_jacobian``
    Exact: outside Ω a square root of a negative radicand gives NaN (the model is not
    defined there; the valve's sqrt(P − p+) at p+ > P).
``rhs_guarded``, ``rhs_jacobian_guarded``
    Every radicand floored at ``SQRT_FLOOR`` = 1e-300: finite everywhere, equal to the
    exact ones inside Ω (the simulator's right-hand side; ``load_generated_rhs``).
"""

from __future__ import annotations

import hashlib
import keyword
import re
from dataclasses import dataclass
from functools import cache

import sympy as sp

from symhyd.numeric.domain import operating_point
from symhyd.numeric.translate import SQRT_FLOOR

__all__ = [
    "FunctionSpec",
    "OMEGA",
    "SQRT_FLOOR",
    "c_prefix",
    "codegen_specs",
    "operating_point",
    "plain_names",
    "source_hash",
    "source_lines",
]

#: Angular frequency ω [rad/s] of the transfer-function gain |G(jω)|.
OMEGA = sp.Symbol("omega", nonnegative=True)


@dataclass(frozen=True)
class FunctionSpec:
    """One generated function.

    Attributes
    ----------
    name : str
        Python name in ``<prefix>_numpy``; the C symbol is ``<prefix>_<name>``.
    inputs : tuple of (str, tuple of Symbol)
        Argument names (``"x"``, ``"u"``, ``"theta"``, ``"omega"``) and the symbols each
        argument unpacks into, in order.
    output : str
        Name of the result (``"xdot"``, ``"y"``, ...), as in the casadi Function.
    expr : sympy.Matrix
        The result as a function of the input symbols. For ``tf_gain`` it is the complex
        G(jω); the gain is its elementwise modulus (``modulus=True``).
    shape : tuple of int
        Shape of the result.
    summary : str
        One line saying what it is, with units.
    modulus : bool
        If True, the function returns |expr| (elementwise).
    guarded : bool
        Square roots guarded (radicand floored at ``SQRT_FLOOR``).
    at_zero : sympy.Matrix or None
        For ``tf_gain``: the value returned at ω = 0 (the limit ω → 0+, ∞ for an
        output with a pole at 0), instead of the 0/0 of the formula.
    """

    name: str
    inputs: tuple
    output: str
    expr: sp.Matrix
    shape: tuple
    summary: str
    modulus: bool = False
    guarded: bool = False
    at_zero: sp.Matrix | None = None

    @property
    def argument_names(self) -> tuple[str, ...]:
        return tuple(a for a, _ in self.inputs)


def default_model():
    """The model generated when none is given: the library's default (``generated/``)."""
    from symhyd.models import resolve

    return resolve(None)


def as_model(model):
    """``model``, or the cylinder for None (names are resolved by the commands)."""
    if model is None:
        return default_model()
    if not hasattr(model, "domain") or not hasattr(model, "rhs"):
        raise ValueError(f"model must be a PortHamiltonianModel or None, got {model!r}")
    return model


def c_prefix(model) -> str:
    """File and C-symbol prefix: the card's code name, else the model's name (the library
    cylinder's card says ``hydcyl``)."""
    from symhyd.models import card_of

    return card_of(model).code_prefix


def _identifier(name: str) -> str:
    s = name.replace("+", "_plus").replace("-", "_minus")
    s = re.sub(r"\W", "_", s)
    if not s or s[0].isdigit():
        s = "_" + s
    return s + "_" if keyword.iskeyword(s) or s in ("numpy", "SQRT_FLOOR") else s


@cache
def plain_names(model) -> dict[sp.Symbol, str]:
    """Symbol -> identifier used in generated code (from the variables' plain names)."""
    names = {v.symbol: _identifier(v.name) for v in model.states + model.inputs + model.parameters}
    names[OMEGA] = "omega"
    if len(set(names.values())) != len(names):
        raise ValueError(f"model {model.name}: two variables map to the same identifier")
    return names


def _poly_coeffs(expr, p) -> list:
    # Coefficients, lowest power first, each put over one denominator (small expressions).
    poly = sp.Poly(sp.expand(expr), p)
    return [sp.cancel(c) for c in reversed(poly.all_coeffs())]


def _transfer(A, B, C, D):
    """G(p) = N(p)/d(p) + D per output (single input), and the ω → 0+ limit of |G(jω)|.

    d(p) = det(pI − A) and N = C adj(pI − A) B as polynomials in p with simplified
    coefficients: cheap for any model (no cancellation of the whole rational function),
    and the order of vanishing of N_k and d at p = 0 gives the limit at ω = 0:
    +∞ if N_k vanishes to a lower order than d (a pole at 0), else the finite ratio.
    """
    from symhyd.symbolic.linearization import laplace_variable

    p = laplace_variable()
    n = A.rows
    M = p * sp.eye(n) - A
    d = _poly_coeffs(M.det(method="berkowitz"), p)
    N = C * M.adjugate(method="berkowitz") * B
    r = next(i for i, c in enumerate(d) if c != 0)
    G, at0 = [], []
    den = sum(c * p**i for i, c in enumerate(d))
    for k in range(N.rows):
        nk = _poly_coeffs(N[k], p) if N[k] != 0 else [sp.Integer(0)]
        num = sum(c * p**i for i, c in enumerate(nk))
        G.append(num / den + D[k])
        low = next((i for i, c in enumerate(nk) if c != 0), None)
        if low is not None and low < r:
            at0.append(sp.oo)
        elif low == r:
            at0.append(sp.Abs(sp.cancel(nk[r] / d[r] + D[k])))
        else:
            at0.append(sp.Abs(D[k]))
    return sp.Matrix(G), sp.Matrix(at0)


def _linear_specs(model, TH, n, m, k):
    from symhyd.symbolic.linearization import laplace_variable, linearize

    try:
        lm = linearize(model, operating_point(model))
    except (ValueError, NotImplementedError, TypeError):
        return ()
    A, B, C, D = (sp.Matrix(M) for M in (lm.A, lm.B, lm.C, lm.D))
    if any(M.has(*[v.symbol for v in model.states + model.inputs]) for M in (A, B, C, D)):
        return ()
    where = ", ".join(
        f"{v.name} = {x}" for v, x in zip(model.states, operating_point(model), strict=True)
    )
    specs = [
        FunctionSpec(
            "linearized_A",
            (TH,),
            "A",
            A,
            (n, n),
            f"State matrix A of the model linearized at {where}, u = 0",
        ),
        FunctionSpec(
            "linearized_B",
            (TH,),
            "B",
            B,
            (n, m),
            "Input matrix B of the linearized model [per unit input]",
        ),
        FunctionSpec(
            "linearized_C", (TH,), "C", C, (k, n), "Output matrix C of the linearized model"
        ),
        FunctionSpec(
            "linearized_D", (TH,), "D", D, (k, m), "Feedthrough D of the linearized model"
        ),
    ]
    if m == 1:
        G, at0 = _transfer(A, B, C, D)
        units = ", ".join(f"{u}/{model.inputs[0].unit}" for _, _, u in model.outputs)
        specs.append(
            FunctionSpec(
                "tf_gain",
                (TH, ("omega", (OMEGA,))),
                "gain",
                G.subs(laplace_variable(), sp.I * OMEGA),
                (k,),
                f"Gain |G(j omega)| of each output per unit input, omega in rad/s >= 0; at "
                f"omega = 0 the limit omega -> 0+ (inf for an output with a pole at 0) [{units}]",
                modulus=True,
                at_zero=at0,
            )
        )
    return tuple(specs)


@cache
def codegen_specs(model) -> tuple[FunctionSpec, ...]:
    """The functions that are generated for a model, in a fixed order.

    Returns
    -------
    tuple of FunctionSpec
        ``rhs``, ``rhs_guarded``, ``rhs_jacobian``, ``rhs_jacobian_guarded``,
        ``outputs``, ``port_output``, ``energy``, ``faces``, and where the model has a
        linearization at :func:`operating_point`: ``linearized_A`` ... ``linearized_D``
        and (single input) ``tf_gain``.
    """
    x = tuple(v.symbol for v in model.states)
    u = tuple(v.symbol for v in model.inputs)
    th = tuple(v.symbol for v in model.parameters)
    n, m, k = len(x), len(u), len(model.outputs)
    X, U, TH = ("x", x), ("u", u), ("theta", th)
    su = ", ".join(v.unit for v in model.states)
    rhs = sp.Matrix(model.rhs)
    jac = rhs.jacobian(x)
    y = sp.Matrix([e for _, e, _ in model.outputs])
    y_args = (X, U, TH) if any(y.has(s) for s in u) else (X, TH)
    out_names = ", ".join(name for name, _, _ in model.outputs)
    out_units = ", ".join(str(unit) for _, _, unit in model.outputs)
    faces = sp.Matrix([e for _, e in model.domain]) if model.domain else sp.zeros(0, 1)
    exact = "exact: NaN outside Omega where a square-root radicand is negative"
    guarded = f"square roots guarded (radicand floored at {SQRT_FLOOR:g}): finite everywhere"
    specs = [
        FunctionSpec(
            "rhs", (X, U, TH), "xdot", rhs, (n,), f"Right-hand side dx/dt, {exact} [{su} per s]"
        ),
        FunctionSpec(
            "rhs_guarded",
            (X, U, TH),
            "xdot",
            rhs,
            (n,),
            f"Right-hand side dx/dt, {guarded} [{su} per s]",
            guarded=True,
        ),
        FunctionSpec(
            "rhs_jacobian",
            (X, U, TH),
            "jac_xdot_x",
            jac,
            (n, n),
            f"State Jacobian d(dx/dt)/dx, {exact}",
        ),
        FunctionSpec(
            "rhs_jacobian_guarded",
            (X, U, TH),
            "jac_xdot_x",
            jac,
            (n, n),
            f"State Jacobian d(dx/dt)/dx, {guarded}",
            guarded=True,
        ),
        FunctionSpec("outputs", y_args, "y", y, (k,), f"Outputs ({out_names}) [{out_units}]"),
        FunctionSpec(
            "port_output",
            (X, U, TH),
            "y",
            sp.Matrix(model.port_output),
            () if m == 1 else (m,),
            "Power-conjugate output y = g(x, u)^T grad H(x) [W per unit input]",
        ),
        FunctionSpec("energy", (X, TH), "H", sp.Matrix([model.H]), (), "Energy H(x) [J]"),
        FunctionSpec(
            "faces",
            (X, TH),
            "margin",
            faces,
            (faces.rows,),
            "Face expressions of Omega (" + ", ".join(model.face_names) + "), >= 0 inside",
        ),
    ]
    return tuple(specs) + _linear_specs(model, TH, n, m, k)


def source_lines(model) -> tuple[str, ...]:
    """The 'Generated from' lines of the file headers."""
    return (
        f"the PortHamiltonianModel {model.name!r} (right-hand side, Jacobian, outputs, energy,",
        "  faces) and symhyd.symbolic.linearization (A, B, C, D and G(j omega), if present).",
    )


@cache
def source_hash(model) -> str:
    """sha256 of the source expressions (their ``srepr``) and the function layout.

    Returns
    -------
    str
        64 hex digits. It changes whenever the model, the linearization or the list
        of generated functions changes.
    """
    h = hashlib.sha256()
    for spec in codegen_specs(model):
        h.update(spec.name.encode())
        for arg, syms in spec.inputs:
            h.update(f"{arg}:{','.join(sp.srepr(s) for s in syms)}".encode())
        h.update(f"{spec.output}{spec.shape}{spec.modulus}{spec.guarded}".encode())
        h.update(sp.srepr(spec.expr).encode())
        if spec.at_zero is not None:
            h.update(sp.srepr(spec.at_zero).encode())
    return h.hexdigest()
