"""The sympy expressions that ``symhyd codegen`` turns into C and numpy code.

Everything here is *derived*: the right-hand side, its state Jacobian and the output
maps come from :func:`symhyd.models.hydraulic_cylinder.model.nominal_model`; (A, B, C, D) and the transfer
matrix come from :func:`symhyd.symbolic.linearization.linearized_model`. Nothing is retyped.

Each generated function is described by a :class:`FunctionSpec` (name, argument
symbols, result, units). :func:`source_hash` hashes their ``srepr`` so that every
generated file can say exactly which expressions it was generated from.

No casadi here: this module is part of the symbolic layer.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cache

import sympy as sp

from symhyd.models.hydraulic_cylinder.parameters import PARAMETER_NAMES

__all__ = [
    "FunctionSpec",
    "plain_names",
    "OMEGA",
    "codegen_specs",
    "source_hash",
    "STATE_NAMES",
    "OUTPUT_NAMES",
]

#: Names of the measured outputs y0 = (p+, p-, f, s), in order.
OUTPUT_NAMES: tuple[str, ...] = ("p+", "p-", "f", "s")
#: Names of the state x = (s, p_m, p+, p-), in order.
STATE_NAMES: tuple[str, ...] = ("s", "p_m", "p+", "p-")

#: Angular frequency ω [rad/s] of the transfer-function gain |G(jω)|.
OMEGA = sp.Symbol("omega", positive=True)


@dataclass(frozen=True)
class FunctionSpec:
    """One generated function.

    Attributes
    ----------
    name : str
        Python name in ``generated.hydcyl_numpy``; the C symbol is ``hydcyl_<name>``.
    inputs : tuple of (str, tuple of Symbol)
        Argument names (``"x"``, ``"u"``, ``"theta"``, ``"omega"``) and the symbols
        each argument unpacks into, in order.
    output : str
        Name of the result (``"xdot"``, ``"y0"``, ...), as in the casadi Function.
    expr : sympy.Matrix
        The result as a function of the input symbols. For ``tf_gain`` it is the
        complex G(jω); the gain is its elementwise modulus (``modulus=True``).
    shape : tuple of int
        Shape of the result.
    summary : str
        One line saying what it is, with units.
    modulus : bool
        If True, the function returns |expr| (elementwise).
    """

    name: str
    inputs: tuple
    output: str
    expr: sp.Matrix
    shape: tuple
    summary: str
    modulus: bool = False

    @property
    def argument_names(self) -> tuple[str, ...]:
        return tuple(a for a, _ in self.inputs)


def _plain(sym_name: str) -> str:
    return sym_name.replace("+", "_plus").replace("-", "_minus")


@cache
def plain_names() -> dict[str, str]:
    """sympy symbol name -> identifier used in generated code (θ and x have LaTeX names)."""
    from symhyd.models.hydraulic_cylinder.model import nominal_model

    m = nominal_model()
    names = {th.name: _plain(n) for th, n in zip(m.theta, PARAMETER_NAMES, strict=True)}
    names.update({xi.name: _plain(n) for xi, n in zip(m.x, STATE_NAMES, strict=True)})
    names[m.u.name] = "u"
    names[OMEGA.name] = "omega"
    return names


@cache
def codegen_specs() -> tuple[FunctionSpec, ...]:
    """The functions that are generated, in a fixed order.

    Returns
    -------
    tuple of FunctionSpec
        ``rhs``, ``rhs_jacobian``, ``outputs``, ``port_output``, ``linearized_A``,
        ``linearized_B``, ``linearized_C``, ``linearized_D``, ``tf_gain``.
    """
    from symhyd.models.hydraulic_cylinder.model import nominal_model
    from symhyd.symbolic.linearization import laplace_variable, linearized_model, transfer_matrix

    m = nominal_model()
    lin = linearized_model()
    x, u, th = tuple(m.x), (m.u,), tuple(m.theta)
    X, U, TH, W = ("x", x), ("u", u), ("theta", th), ("omega", (OMEGA,))
    rhs = sp.Matrix(m.rhs())
    jac = rhs.jacobian(m.x)
    y0 = sp.Matrix(m.measured_outputs())
    y = sp.Matrix([m.output()])
    A, B, C, D = (sp.Matrix(M) for M in (lin.A, lin.B, lin.C, lin.D))
    # G(jω) from the symbolic G(p) = C (pI − A)⁻¹ B + D; the C backend builds |G(jω)|
    # independently from (A, B, C, D) in real arithmetic.
    G = sp.Matrix(transfer_matrix(nondimensional=False)).subs(laplace_variable(), sp.I * OMEGA)
    n = A.shape[0]
    return (
        FunctionSpec(
            "rhs",
            (X, U, TH),
            "xdot",
            rhs,
            (4,),
            "Right-hand side dx/dt of the original representation (5) [m/s, N, Pa/s, Pa/s]",
        ),
        FunctionSpec(
            "rhs_jacobian",
            (X, U, TH),
            "jac_xdot_x",
            jac,
            (4, 4),
            "State Jacobian d(dx/dt)/dx of the right-hand side [SI units per unit of x]",
        ),
        FunctionSpec(
            "outputs",
            (X, TH),
            "y0",
            y0,
            (4,),
            "Measured outputs y0 = (p+, p-, f, s) [Pa, Pa, N, m]",
        ),
        FunctionSpec(
            "port_output",
            (X, U, TH),
            "y",
            y,
            (),
            "Power-conjugate output y = g(x, u)^T grad H(x) [W/m]",
        ),
        FunctionSpec(
            "linearized_A",
            (TH,),
            "A",
            A,
            (n, n),
            "State matrix A of the linearized model (12) [SI units]",
        ),
        FunctionSpec(
            "linearized_B",
            (TH,),
            "B",
            B,
            (n, 1),
            "Input matrix B of the linearized model (12) [per m of spool]",
        ),
        FunctionSpec(
            "linearized_C",
            (TH,),
            "C",
            C,
            (C.shape[0], n),
            "Output matrix C of the linearized model for y0 = (p+, p-, f, s)",
        ),
        FunctionSpec(
            "linearized_D",
            (TH,),
            "D",
            D,
            (D.shape[0], 1),
            "Feedthrough D of the linearized model for y0 = (p+, p-, f, s)",
        ),
        FunctionSpec(
            "tf_gain",
            (TH, W),
            "gain",
            G,
            (G.shape[0],),
            "Gain |G(j omega)| of each output of y0 per m of spool, omega in rad/s > 0 "
            "[Pa/m, Pa/m, N/m, m/m]",
            modulus=True,
        ),
    )


@cache
def source_hash() -> str:
    """sha256 of the source expressions (their ``srepr``) and the function layout.

    Returns
    -------
    str
        64 hex digits. It changes whenever the model, the linearization or the list
        of generated functions changes.
    """
    h = hashlib.sha256()
    for spec in codegen_specs():
        h.update(spec.name.encode())
        for arg, syms in spec.inputs:
            h.update(f"{arg}:{','.join(sp.srepr(s) for s in syms)}".encode())
        h.update(f"{spec.output}{spec.shape}{spec.modulus}".encode())
        h.update(sp.srepr(spec.expr).encode())
    return h.hexdigest()
