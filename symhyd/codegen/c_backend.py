"""Generate the C library ``generated/hydcyl.c`` / ``hydcyl.h`` with casadi's CodeGenerator.

Each :class:`~symhyd.codegen.sources.FunctionSpec` is translated from sympy to a casadi
SX Function by :mod:`symhyd.numeric.translate` (the same translator that builds the in-process
Functions of :mod:`symhyd.numeric.functions`) and exported under the C name
``hydcyl_<name>``. For the right-hand side, casadi's Jacobian and first-order
forward/reverse derivatives are exported as well (``jac_hydcyl_rhs``,
``fwd1_hydcyl_rhs``, ``adj1_hydcyl_rhs``): ``casadi.external`` picks them up, so
CVODES gets exact derivatives instead of finite differences.

The gain |G(jω)| is built here in real arithmetic from the translated (A, B, C, D):
z = (jωI − A)⁻¹B = z_r + j z_i solves the real 8×8 system
[[−A, −ωI], [ωI, −A]] [z_r; z_i] = [B; 0] (equilibrated, with one refinement step), and
|G| = |C z + D| elementwise. This is independent of the symbolic G(jω) printed into the
numpy module; the tests compare both with sympy.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import casadi as ca

from symhyd.codegen.headers import file_header
from symhyd.codegen.sources import FunctionSpec
from symhyd.numeric.translate import sympy_function, to_casadi

__all__ = [
    "C_PREFIX",
    "C_SOURCE_NAME",
    "C_HEADER_NAME",
    "CODEGEN_OPTIONS",
    "c_functions",
    "c_name",
    "c_sources",
]

#: Prefix of every exported C function, and the base name of the files.
C_PREFIX = "hydcyl"
C_SOURCE_NAME = f"{C_PREFIX}.c"
C_HEADER_NAME = f"{C_PREFIX}.h"

#: Fixed CodeGenerator options: the output must not depend on casadi's defaults drifting.
CODEGEN_OPTIONS = {
    "casadi_int": "long long int",
    "casadi_real": "double",
    "cpp": False,
    "indent": 2,
    "main": False,
    "mex": False,
    "verbose": False,
    "with_export": True,
    "with_header": True,
    "with_mem": False,
}


def c_name(spec_name: str) -> str:
    """C symbol of a generated function: ``hydcyl_<name>``."""
    return f"{C_PREFIX}_{spec_name}"


def _equilibrated_solve(M: ca.SX, r: ca.SX) -> ca.SX:
    # casadi's symbolic SX solve does not pivot: on the raw system (entries from 1e-4
    # to 1e10 in SI units) it was measured to lose up to 4 digits at Figure 2's θ. Row and column scaling by
    # the largest entry (computed at run time), then one step of iterative refinement,
    # give about 1e-15 relative over omega* = omega T_s in [1e-3, 600].
    rows = ca.vertcat(*[1 / ca.mmax(ca.fabs(M[i, :])) for i in range(M.shape[0])])
    M1 = ca.diag(rows) @ M
    cols = ca.vertcat(*[1 / ca.mmax(ca.fabs(M1[:, j])) for j in range(M.shape[1])])
    M2 = M1 @ ca.diag(cols)
    r2 = ca.diag(rows) @ r
    y = ca.solve(M2, r2)
    y = y + ca.solve(M2, r2 - M2 @ y)
    return ca.diag(cols) @ y


def _tf_gain_function(name: str, by_name: dict[str, FunctionSpec]) -> ca.Function:
    ((_, theta_syms),) = by_name["linearized_A"].inputs
    theta = ca.SX.sym("theta", len(theta_syms))
    omega = ca.SX.sym("omega")
    sym_map = {s: theta[k] for k, s in enumerate(theta_syms)}
    A, B, C, D = (to_casadi(by_name[f"linearized_{k}"].expr, sym_map) for k in ("A", "B", "C", "D"))
    n = A.shape[0]
    eye = ca.SX.eye(n)
    # (jωI − A)(z_r + j z_i) = B, split into real and imaginary parts.
    block = ca.vertcat(ca.horzcat(-A, -omega * eye), ca.horzcat(omega * eye, -A))
    z = _equilibrated_solve(block, ca.vertcat(B, ca.SX.zeros(n, 1)))
    g_re = C @ z[:n] + D
    g_im = C @ z[n:]
    gain = ca.sqrt(g_re**2 + g_im**2)
    return ca.Function(name, [theta, omega], [gain], ["theta", "omega"], ["gain"])


def _wrap(name: str, f: ca.Function) -> ca.Function:
    # Same expression graph as the in-process Function, under the exported C name.
    args = [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in())]
    return ca.Function(name, args, f.call(args), f.name_in(), f.name_out())


def c_functions(specs: tuple[FunctionSpec, ...]) -> list[ca.Function]:
    """Build the casadi Functions that go into the C library, in a fixed order.

    ``hydcyl_rhs`` is the simulator's default right-hand side,
    :func:`symhyd.numeric.functions.guarded_rhs_function` (square roots guarded, identical
    inside Ω), so that ``backend="generated"`` computes exactly what the in-process
    backend computes. ``hydcyl_rhs_jacobian`` carries the same guard.

    Parameters
    ----------
    specs : tuple of FunctionSpec
        :func:`symhyd.codegen.sources.codegen_specs`.

    Returns
    -------
    list of casadi.Function
        ``hydcyl_<name>`` for every spec, plus the derivatives of ``hydcyl_rhs``.
    """
    from symhyd.numeric import functions as numeric_model

    by_name = {s.name: s for s in specs}
    funcs: list[ca.Function] = []
    for spec in specs:
        if spec.name == "tf_gain":
            funcs.append(_tf_gain_function(c_name(spec.name), by_name))
            continue
        if spec.name == "rhs":
            f = _wrap(c_name("rhs"), numeric_model.guarded_rhs_function())
            funcs += [f, f.jacobian(), f.forward(1), f.reverse(1)]
            continue
        funcs.append(
            sympy_function(
                c_name(spec.name),
                [(a, list(syms)) for a, syms in spec.inputs],
                [(spec.output, spec.expr)],
                guard_sqrt=spec.name == "rhs_jacobian",
            )
        )
    return funcs


def c_sources(specs: tuple[FunctionSpec, ...], source_hash: str) -> dict[str, str]:
    """Return ``{"hydcyl.c": text, "hydcyl.h": text}`` for the C library.

    Parameters
    ----------
    specs : tuple of FunctionSpec
        The functions to generate.
    source_hash : str
        Hash of the source expressions, written into each file's header.

    Returns
    -------
    dict of str to str
        File name -> file text, each starting with the 'generated' header.
    """
    cg = ca.CodeGenerator(C_SOURCE_NAME, dict(CODEGEN_OPTIONS))
    for f in c_functions(specs):
        cg.add(f)
    tool = f"casadi {ca.__version__} CodeGenerator (symhyd.codegen.c_backend)"
    names = ", ".join(c_name(s.name) for s in specs)
    out = {}
    with tempfile.TemporaryDirectory(prefix="symhyd-cg-") as tmp:
        cg.generate(str(Path(tmp)) + "/")
        for fname, what in (
            (C_SOURCE_NAME, f"C library of the model functions: {names}."),
            (C_HEADER_NAME, f"Declarations for {C_SOURCE_NAME}."),
        ):
            text = (Path(tmp) / fname).read_text()
            out[fname] = file_header("/*", source_hash, tool, what) + text
    return out
