"""Generate a model's C library ``<prefix>.c`` / ``<prefix>.h`` with casadi's CodeGenerator.

Each :class:`~symhyd.codegen.sources.FunctionSpec` is translated from sympy to a casadi
SX Function by :mod:`symhyd.numeric.translate` (the same translator that builds the in-process
Functions of :mod:`symhyd.numeric.functions`) and exported under the C name
``<prefix>_<name>``. For the right-hand sides (exact and guarded), casadi's Jacobian and
first-order forward/reverse derivatives are exported as well (``jac_<prefix>_rhs``,
``fwd1_<prefix>_rhs``, ``adj1_<prefix>_rhs``, and the same for ``rhs_guarded``):
``casadi.external`` picks them up, so CVODES gets exact derivatives.

The gain |G(jω)| is built here in real arithmetic from the translated (A, B, C, D):
z = (jωI − A)⁻¹B = z_r + j z_i solves the real 2n×2n system
[[−A, −ωI], [ωI, −A]] [z_r; z_i] = [B; 0] (equilibrated, with one refinement step), and
|G| = |C z + D| elementwise; at ω = 0 it returns the spec's limit value. This is
independent of the symbolic G(jω) printed into the numpy module; the tests compare both
with sympy.

The header gets an include guard and a comment block documenting, for every function,
the argument layout (names, sizes, units, order of the entries) and the sparsity of each
result (casadi's compressed-column pattern; the Jacobians are sparse).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import casadi as ca

from symhyd.codegen.headers import file_header
from symhyd.codegen.sources import FunctionSpec, c_prefix, plain_names, source_lines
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

#: Prefix, source and header of the library cylinder's generated code (generated/).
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


def c_name(spec_name: str, prefix: str = C_PREFIX) -> str:
    """C symbol of a generated function: ``<prefix>_<name>``."""
    return f"{prefix}_{spec_name}"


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
    spec = by_name["tf_gain"]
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
    # ω = 0: the solve is singular for a model with a pole at 0; return the documented
    # limit instead (if_else evaluates both, but the branch not taken is multiplied out).
    at0 = to_casadi(spec.at_zero, sym_map)
    gain = ca.if_else(omega == 0, at0, gain)
    return ca.Function(name, [theta, omega], [gain], ["theta", "omega"], ["gain"])


def _wrap(name: str, f: ca.Function) -> ca.Function:
    # Same expression graph as the in-process Function, under the exported C name.
    args = [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in())]
    return ca.Function(name, args, f.call(args), f.name_in(), f.name_out())


def c_functions(model, specs: tuple[FunctionSpec, ...], prefix: str) -> list[ca.Function]:
    """Build the casadi Functions that go into the C library, in a fixed order.

    ``<prefix>_rhs`` is :func:`symhyd.numeric.functions.rhs_function` and
    ``<prefix>_rhs_guarded`` is :func:`~symhyd.numeric.functions.guarded_rhs_function`
    (the simulator's right-hand side), so that the compiled guarded function computes
    exactly what the in-process backend computes.

    Returns
    -------
    list of casadi.Function
        ``<prefix>_<name>`` for every spec, plus the derivatives of the right-hand sides.
    """
    from symhyd.numeric import functions as numeric_functions

    by_name = {s.name: s for s in specs}
    funcs: list[ca.Function] = []
    for spec in specs:
        if spec.name == "tf_gain":
            funcs.append(_tf_gain_function(c_name(spec.name, prefix), by_name))
            continue
        if spec.name in ("rhs", "rhs_guarded"):
            src = (
                numeric_functions.guarded_rhs_function
                if spec.guarded
                else numeric_functions.rhs_function
            )
            f = _wrap(c_name(spec.name, prefix), src(model))
            funcs += [f, f.jacobian(), f.forward(1), f.reverse(1)]
            continue
        funcs.append(
            sympy_function(
                c_name(spec.name, prefix),
                [(a, list(syms)) for a, syms in spec.inputs],
                [(spec.output, spec.expr)],
                guard_sqrt=spec.guarded,
            )
        )
    return funcs


def _sparsity_text(sp_: ca.Sparsity) -> str:
    r, c = sp_.size1(), sp_.size2()
    if sp_.is_dense():
        return f"dense {r}x{c}, column-major" if c > 1 else f"dense {r}"
    rows, cols = sp_.get_triplet()
    pairs = " ".join(f"({i},{j})" for i, j in zip(rows, cols, strict=True))
    return f"sparse {r}x{c}, {sp_.nnz()} nonzeros stored column by column at (row,col): {pairs}"


def _layout_comment(model, specs, funcs, prefix: str) -> str:
    names = plain_names(model)
    units = {v.symbol: v.unit for v in model.states + model.inputs + model.parameters}
    by_c = {f.name(): f for f in funcs}
    lines = [
        f"Argument layout of the {prefix}_* functions (casadi calling convention:",
        "  int f(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);",
        "  arg[i] points to input i, a dense column vector; res[j] to output j, stored in",
        "  its sparsity pattern (compressed column; f_sparsity_out(j) gives it at run time).",
        "Exact vs guarded: rhs and rhs_jacobian are exact, NaN outside Omega where a",
        "  square-root radicand is negative; rhs_guarded and rhs_jacobian_guarded floor",
        "  every radicand at 1e-300 (finite everywhere, equal inside Omega). The numpy",
        "  module has the same functions under the same names with the same behaviour.",
    ]
    for spec in specs:
        f = by_c[c_name(spec.name, prefix)]
        lines.append(f"{prefix}_{spec.name}: {spec.summary}.")
        for i, (arg, syms) in enumerate(spec.inputs):
            entries = ", ".join(f"{names[s]} [{units.get(s, 'rad/s')}]" for s in syms)
            if not syms:
                lines.append(f"  arg[{i}] {arg}[0]: no entries (the model has none; pass NULL)")
                continue
            lines.append(f"  arg[{i}] {arg}[{len(syms)}] = ({entries})")
        for j in range(f.n_out()):
            lines.append(f"  res[{j}] {f.name_out(j)}: {_sparsity_text(f.sparsity_out(j))}")
        if spec.name.startswith("rhs_jacobian"):
            nz = [
                f"({i},{j})"
                for j in range(spec.expr.cols)
                for i in range(spec.expr.rows)
                if spec.expr[i, j] != 0
            ]
            lines.append(f"  sparsity: {len(nz)} structurally nonzero entries (row,col), others 0:")
            lines.append("    " + " ".join(nz))
    return "/*\n" + "".join(f" * {ln}\n" for ln in lines) + " */\n"


def c_sources(model, specs: tuple[FunctionSpec, ...], source_hash: str) -> dict[str, str]:
    """Return ``{"<prefix>.c": text, "<prefix>.h": text}`` for a model's C library.

    Parameters
    ----------
    model : PortHamiltonianModel
    specs : tuple of FunctionSpec
        :func:`symhyd.codegen.sources.codegen_specs` (model).
    source_hash : str
        Hash of the source expressions, written into each file's header.

    Returns
    -------
    dict of str to str
        File name -> file text, each starting with the 'generated' header.
    """
    prefix = c_prefix(model)
    src_name, hdr_name = f"{prefix}.c", f"{prefix}.h"
    cg = ca.CodeGenerator(src_name, dict(CODEGEN_OPTIONS))
    funcs = c_functions(model, specs, prefix)
    for f in funcs:
        cg.add(f)
    tool = f"casadi {ca.__version__} CodeGenerator (symhyd.codegen.c_backend)"
    names = ", ".join(c_name(s.name, prefix) for s in specs)
    sources = source_lines(model)
    out = {}
    with tempfile.TemporaryDirectory(prefix="symhyd-cg-") as tmp:
        cg.generate(str(Path(tmp)) + "/")
        c_text = (Path(tmp) / src_name).read_text()
        h_text = (Path(tmp) / hdr_name).read_text()
    what_c = f"C library of the model functions: {names}."
    out[src_name] = file_header("/*", source_hash, tool, what_c, sources) + c_text
    guard = f"{prefix.upper()}_H"
    out[hdr_name] = (
        file_header("/*", source_hash, tool, f"Declarations for {src_name}.", sources)
        + f"#ifndef {guard}\n#define {guard}\n"
        + _layout_comment(model, specs, funcs, prefix)
        + h_text
        + f"\n#endif /* {guard} */\n"
    )
    return out
