"""Print the pure-numpy module ``generated/hydcyl_numpy.py`` with sympy's code printers.

The module holds the same functions as the C library (see
:func:`symhyd.codegen.sources.codegen_specs`). It imports only numpy, so programs can
use the model without sympy or casadi. Every function broadcasts: scalars in give
arrays of the documented shape; arrays in (trailing dimensions) give stacked results.

Piecewise expressions (the valve branches of B(r, u)) become nested ``numpy.where``,
which works for scalars and arrays alike. ``numpy.where`` evaluates every branch, so
the branch not taken may take the square root of a negative number; such warnings
are silenced inside the generated functions (the result of the branch taken is
unaffected, and a NaN in the result still shows a branch taken outside its domain).
"""

from __future__ import annotations

import textwrap

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from symhyd.codegen.headers import file_header
from symhyd.codegen.sources import OUTPUT_NAMES, STATE_NAMES, FunctionSpec, plain_names
from symhyd.models.hydraulic_cylinder.parameters import PARAMETER_NAMES, PARAMETER_UNITS

__all__ = ["NUMPY_MODULE_NAME", "numpy_module_source"]

#: File name of the generated module inside ``generated/``.
NUMPY_MODULE_NAME = "hydcyl_numpy.py"

_ARG_DOCS = {
    "x": (
        "x : array_like, shape (4, ...)",
        "State (s, p_m, p+, p-) [m, kg m/s, Pa, Pa].",
    ),
    "u": (
        "u : array_like, shape (...)",
        "Spool displacement [m]; its sign picks the valve branch.",
    ),
    "theta": (
        "theta : array_like, shape (8, ...)",
        "Parameters (M, D, L, A+, A-, b, C, P) ["
        + ", ".join(PARAMETER_UNITS[n] for n in PARAMETER_NAMES)
        + "].",
    ),
    "omega": ("omega : array_like, shape (...)", "Angular frequency [rad/s], > 0."),
}


class _HydcylPrinter(NumPyPrinter):
    """NumPyPrinter with plain identifiers and a scalar-and-array Piecewise."""

    def __init__(self, names: dict[str, str]):
        super().__init__(
            {
                "fully_qualified_modules": True,
                "inline": True,
                "allow_unknown_functions": False,
                "strict": True,
            }
        )
        self._names = names

    def _print_Symbol(self, expr):
        return self._names.get(expr.name, expr.name)

    def _print_Piecewise(self, expr):
        # Nested numpy.where instead of numpy.select: the same code for 0-d and n-d input.
        *pairs, last = expr.args
        if last.cond == sp.true:
            code = self._print(last.expr)
        else:
            code = f"numpy.where({self._print(last.cond)}, {self._print(last.expr)}, numpy.nan)"
        for e, c in reversed(pairs):
            code = f"numpy.where({self._print(c)}, {self._print(e)}, {code})"
        return code


_PACK = '''

def _pack(entries, shape):
    """Broadcast the entries against each other and stack them into ``shape + (...)``."""
    arrays = numpy.broadcast_arrays(*(numpy.asarray(e, dtype=float) for e in entries))
    return numpy.stack(arrays).reshape(tuple(shape) + arrays[0].shape)
'''


def _function_source(spec: FunctionSpec, printer: _HydcylPrinter) -> str:
    entries = list(spec.expr)
    # Canonical order and fixed symbol names keep the printed text identical on reruns.
    subexprs, reduced = sp.cse(
        entries, symbols=sp.numbered_symbols("_c"), order="canonical", list=True
    )
    if spec.modulus:
        reduced = [sp.Abs(e) for e in reduced]
    args = ", ".join(spec.argument_names)
    doc = [f'    """{spec.summary}.', "", "    Parameters", "    ----------"]
    for a in spec.argument_names:
        head, body = _ARG_DOCS[a]
        doc += [f"    {head}", f"        {body}"]
    shape = "(" + ", ".join([str(n) for n in spec.shape] + ["..."]) + ")"
    doc += [
        "",
        "    Returns",
        "    -------",
        f"    {spec.output} : numpy.ndarray, shape {shape}",
        f"        {spec.summary}.",
        '    """',
    ]
    body = []
    for a, syms in spec.inputs:
        names = [printer.doprint(s) for s in syms]
        if a == "x" or a == "theta":
            body.append(f"    {', '.join(names)} = numpy.asarray({a}, dtype=float)")
        else:
            body.append(f"    {names[0]} = numpy.asarray({a}, dtype=float)")
    body.append('    with numpy.errstate(invalid="ignore", divide="ignore"):')
    for sym, e in subexprs:
        body.append(f"        {printer.doprint(sym)} = {printer.doprint(e)}")
    packed = ",\n".join(f"                {printer.doprint(e)}" for e in reduced)
    body.append(
        f"        return _pack(\n            [\n{packed},\n            ],\n            {spec.shape!r},\n        )"
    )
    return f"\n\ndef {spec.name}({args}):\n" + "\n".join(doc) + "\n" + "\n".join(body) + "\n"


def numpy_module_source(specs: tuple[FunctionSpec, ...], source_hash: str) -> str:
    """Return the text of ``generated/hydcyl_numpy.py``.

    Parameters
    ----------
    specs : tuple of FunctionSpec
        The functions to print (:func:`symhyd.codegen.sources.codegen_specs`).
    source_hash : str
        Hash of the source expressions, written into the header and ``SOURCE_HASH``.

    Returns
    -------
    str
        Python source that imports only numpy.
    """
    printer = _HydcylPrinter(plain_names())
    header = file_header(
        "#",
        source_hash,
        f"sympy {sp.__version__} NumPyPrinter (symhyd.codegen.numpy_backend)",
        "Pure-numpy model functions; importable without sympy or casadi.",
    )
    names = [s.name for s in specs]
    listing = textwrap.fill("Functions: " + ", ".join(names) + ".", width=88)
    doc = (
        '"""The nominal hydraulic cylinder as pure numpy functions (generated).\n\n'
        f"{listing}\n"
        "Arguments: x = (s, p_m, p+, p-), u = spool displacement, theta = (M, D, L, A+, A-,\n"
        "b, C, P), omega [rad/s]; all SI. Trailing array dimensions broadcast. No input\n"
        "validation happens here: use symhyd.models.hydraulic_cylinder.parameters.validate_theta upstream.\n"
        "Piecewise valve branches are numpy.where, which evaluates both branches; warnings\n"
        "from the branch not taken are silenced.\n"
        '"""\n'
    )
    all_list = textwrap.indent(textwrap.fill(", ".join(repr(n) for n in names), width=84), "    ")
    consts = (
        "\nimport numpy\n\n"
        f"__all__ = [\n{all_list},\n]\n\n"
        f"SOURCE_HASH = {source_hash!r}\n"
        f"THETA_NAMES = {tuple(PARAMETER_NAMES)!r}\n"
        f"STATE_NAMES = {tuple(STATE_NAMES)!r}\n"
        f"OUTPUT_NAMES = {tuple(OUTPUT_NAMES)!r}\n"
    )
    funcs = "".join(_function_source(s, printer) for s in specs)
    return header + doc + consts + _PACK + funcs
