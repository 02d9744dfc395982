"""Print a model's pure-numpy module ``<prefix>_numpy.py`` with sympy's code printers.

The module holds the same functions as the C library, under the same names and with the
same behaviour (see :func:`symhyd.codegen.sources.codegen_specs`; ``rhs`` exact, NaN
outside Ω where a radicand is negative, ``rhs_guarded`` floored). It imports only
numpy, so programs can use the model without sympy or casadi. Every function broadcasts:
scalars in give arrays of the documented shape; arrays in (trailing dimensions) give
stacked results.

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
from symhyd.codegen.sources import SQRT_FLOOR, FunctionSpec, c_prefix, plain_names, source_lines

__all__ = ["numpy_module_name", "numpy_module_source"]


def numpy_module_name(model) -> str:
    """File name of the generated module: ``<prefix>_numpy.py``."""
    return f"{c_prefix(model)}_numpy.py"


def _arg_docs(model) -> dict:
    names = plain_names(model)

    def listing(vs):
        return ", ".join(names[v.symbol] for v in vs), ", ".join(v.unit for v in vs)

    (xs, xu), (us, uu), (ts, tu) = (
        listing(v) for v in (model.states, model.inputs, model.parameters)
    )
    u_shape = "(...)" if len(model.inputs) == 1 else f"({len(model.inputs)}, ...)"
    u_doc = (f"u : array_like, shape {u_shape}", f"Input ({us}) [{uu}].")
    if not model.inputs:
        u_doc = ("u : None or empty array_like", "No input: the model has none (unused).")
    return {
        "x": (f"x : array_like, shape ({len(model.states)}, ...)", f"State ({xs}) [{xu}]."),
        "u": u_doc,
        "theta": (
            f"theta : array_like, shape ({len(model.parameters)}, ...)",
            f"Parameters ({ts}) [{tu}].",
        ),
        "omega": ("omega : array_like, shape (...)", "Angular frequency [rad/s], >= 0."),
    }


class _ModelPrinter(NumPyPrinter):
    """NumPyPrinter with plain identifiers, a scalar-and-array Piecewise, guarded roots."""

    guard = False

    def __init__(self, names: dict):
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
        return self._names.get(expr, expr.name)

    def _print_Pow(self, expr, rational=False):
        base, ex = expr.args
        if self.guard and ex.is_Rational and ex.q == 2:
            # The guard of symhyd.numeric.translate: sqrt(max(z, SQRT_FLOOR)).
            root = f"numpy.sqrt(numpy.maximum({self._print(base)}, SQRT_FLOOR))"
            if ex.p == 1:
                return root
            return f"{root}**{ex.p}" if ex.p > 0 else f"(1.0/{root}**{-ex.p})"
        return super()._print_Pow(expr, rational=rational)

    def _print_Infinity(self, expr):
        return "numpy.inf"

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


def _function_source(spec: FunctionSpec, printer: _ModelPrinter, arg_docs: dict) -> str:
    printer.guard = spec.guarded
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
        head, body = arg_docs[a]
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
    top = f"\n\ndef {spec.name}({args}):\n" + "\n".join(doc) + "\n"
    if not entries:
        # An empty result (no inputs, no faces): zeros of the documented shape, with the
        # trailing dimensions of the first array argument that has entries.
        first = next((a for a, syms in spec.inputs if syms), None)
        tail = f" + numpy.shape(numpy.asarray({first}))[1:]" if first else ""
        return top + f"    return numpy.zeros({spec.shape!r}{tail})\n"
    body = []
    for a, syms in spec.inputs:
        names = [printer.doprint(s) for s in syms]
        if not names:
            continue  # an argument with no entries (no inputs): accepted, unused
        if len(names) > 1 or a in ("x", "theta"):
            lhs = ", ".join(names) + ("," if len(names) == 1 else "")
            body.append(f"    {lhs} = numpy.asarray({a}, dtype=float)")
        else:
            body.append(f"    {names[0]} = numpy.asarray({a}, dtype=float)")
    body.append('    with numpy.errstate(invalid="ignore", divide="ignore"):')
    for sym, e in subexprs:
        body.append(f"        {printer.doprint(sym)} = {printer.doprint(e)}")
    packed = ",\n".join(f"                {printer.doprint(e)}" for e in reduced)
    if spec.at_zero is not None:
        # omega = 0: the documented limit value, not the formula's 0/0 (spec.at_zero).
        zero = ", ".join(printer.doprint(e) for e in spec.at_zero)
        body.append(
            f"        _gain = _pack(\n            [\n{packed},\n            ],\n            {spec.shape!r},\n        )"
        )
        body.append(f"        _at_zero = _pack([{zero}], {spec.shape!r})")
        body.append(
            "        _at_zero = _at_zero.reshape(_at_zero.shape + (1,) * (_gain.ndim - _at_zero.ndim))"
        )
        body.append("        return numpy.where(numpy.asarray(omega) == 0, _at_zero, _gain)")
        return f"\n\ndef {spec.name}({args}):\n" + "\n".join(doc) + "\n" + "\n".join(body) + "\n"
    body.append(
        f"        return _pack(\n            [\n{packed},\n            ],\n            {spec.shape!r},\n        )"
    )
    return f"\n\ndef {spec.name}({args}):\n" + "\n".join(doc) + "\n" + "\n".join(body) + "\n"


def numpy_module_source(model, specs: tuple[FunctionSpec, ...], source_hash: str) -> str:
    """Return the text of ``<prefix>_numpy.py``.

    Parameters
    ----------
    model : PortHamiltonianModel
    specs : tuple of FunctionSpec
        The functions to print (:func:`symhyd.codegen.sources.codegen_specs` (model)).
    source_hash : str
        Hash of the source expressions, written into the header and ``SOURCE_HASH``.

    Returns
    -------
    str
        Python source that imports only numpy.
    """
    names_of = plain_names(model)
    printer = _ModelPrinter(names_of)
    header = file_header(
        "#",
        source_hash,
        f"sympy {sp.__version__} NumPyPrinter (symhyd.codegen.numpy_backend)",
        "Pure-numpy model functions; importable without sympy or casadi.",
        source_lines(model),
    )
    names = [s.name for s in specs]
    listing = textwrap.fill("Functions: " + ", ".join(names) + ".", width=88)
    arg_docs = _arg_docs(model)
    args = textwrap.fill(
        "Arguments: "
        + "; ".join(f"{a} = {arg_docs[a][1][:-1]}" for a in ("x", "u", "theta") if arg_docs[a])
        + "; omega [rad/s]. Trailing array dimensions broadcast.",
        width=88,
    )
    doc = (
        f'"""The model {model.name!r} as pure numpy functions (generated).\n\n'
        f"{listing}\n{args}\n"
        "No input validation happens here (validate theta upstream, e.g. with\n"
        "PortHamiltonianModel.theta_values).\n\n"
        "Exact vs guarded (the C library has the same names and behaviour): rhs and\n"
        "rhs_jacobian are exact and return NaN outside Omega where a square-root radicand is\n"
        "negative; rhs_guarded and rhs_jacobian_guarded floor every radicand at SQRT_FLOOR,\n"
        "finite everywhere and equal to the exact ones inside Omega.\n"
        "Piecewise branches are numpy.where, which evaluates every branch; warnings from\n"
        "the branch not taken are silenced.\n"
        '"""\n'
    )
    all_list = textwrap.indent(textwrap.fill(", ".join(repr(n) for n in names), width=84), "    ")
    consts = (
        "\nimport numpy\n\n"
        f"__all__ = [\n{all_list},\n]\n\n"
        f"SOURCE_HASH = {source_hash!r}\n"
        f"MODEL_NAME = {model.name!r}\n"
        f"THETA_NAMES = {tuple(model.parameter_names)!r}\n"
        f"STATE_NAMES = {tuple(model.state_names)!r}\n"
        f"INPUT_NAMES = {tuple(model.input_names)!r}\n"
        f"OUTPUT_NAMES = {tuple(model.output_names)!r}\n"
        f"FACE_NAMES = {tuple(model.face_names)!r}\n"
        f"SQRT_FLOOR = {SQRT_FLOOR!r}\n"
    )
    funcs = "".join(_function_source(s, printer, arg_docs) for s in specs)
    return header + doc + consts + _PACK + funcs
