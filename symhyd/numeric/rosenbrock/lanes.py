"""casadi's scalar C of a function, evaluated on four lanes at once (SIMD across points).

The compiled integrator steps up to four independent points together
(``ros_steps`` in ``driver.c``). Their right-hand sides at a stage are four copies of
the same straight-line code on different numbers, and the model's divisions and square
roots, whose units are slow and not pipelined, make each copy a long chain. Written on
vectors of four doubles (GCC's vector extension), one instruction does the work of the
four lanes: a ``vdivpd`` of four doubles costs about what one ``vdivsd`` does.

:func:`lane_function` rewrites casadi's generated code of one function, statement by
statement, into such a vector function. Nothing is retyped: every statement keeps its
operation and its operands, and IEEE arithmetic (+ - * / sqrt) and comparisons give the
same bits on a vector lane as on a scalar, so each lane computes exactly what the
scalar function computes. Any other call (``sin``, ``exp``, casadi's helpers) is applied
lane by lane, through the same scalar function. A statement of any other form (casadi's
work vector, loops) leaves the function scalar: :func:`lane_function` returns None and
the driver calls the scalar function once per lane, as before.
"""

from __future__ import annotations

import re

__all__ = ["LANE_PRELUDE", "lane_function", "share_reciprocals"]

#: Types and helpers of the lane functions (before them in the library's source).
#: ``ros_v4m`` is four doubles; ``ros_v4b`` their comparison masks (all ones or zero).
LANE_PRELUDE = r"""
typedef double ros_v4m __attribute__((vector_size(32), may_alias));
typedef long long ros_v4b __attribute__((vector_size(32), may_alias));
#define ROS_BC(x) ((ros_v4m){(x), (x), (x), (x)})
/* A comparison's mask as casadi's bool-valued double: 1.0 or +0.0. */
#define ROS_B2D(m) ((ros_v4m)((ros_v4b)(m) & (ros_v4b)ROS_BC(1.0)))
/* c ? a : b, lane by lane, on a mask. */
#define ROS_SEL(m, a, b) ((ros_v4m)(((ros_v4b)(a) & (m)) | ((ros_v4b)(b) & ~(m))))
#define ROS_NZ(a) ((a) != ROS_BC(0.0))
/* The prelude's fmax/fmin (C99: a NaN argument yields the other one), lane by lane. */
#define ROS_FMAX(x, y) ({ ros_v4m fx_ = (x), fy_ = (y); \
  ROS_SEL((fx_ < fy_) | (fx_ != fx_), fy_, fx_); })
#define ROS_FMIN(x, y) ({ ros_v4m fx_ = (x), fy_ = (y); \
  ROS_SEL((fy_ < fx_) | (fx_ != fx_), fy_, fx_); })
/* A scalar function of one or two arguments, lane by lane. */
#define ROS_MAP1(f, a) ({ ros_v4m a_ = (a); (ros_v4m){f(a_[0]), f(a_[1]), f(a_[2]), f(a_[3])}; })
#define ROS_MAP2(f, a, b) ({ ros_v4m a_ = (a), b_ = (b); \
  (ros_v4m){f(a_[0], b_[0]), f(a_[1], b_[1]), f(a_[2], b_[2]), f(a_[3], b_[3])}; })
/* sqrt is correctly rounded everywhere: the vector instruction where there is one. */
#if defined(__AVX__)
#define ROS_SQRT(a) ((ros_v4m)__builtin_ia32_sqrtpd256((a)))
#else
#define ROS_SQRT(a) ROS_MAP1(sqrt, a)
#endif
"""

_V = r"a\d+"
_NUM = r"[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)"
_O = rf"(?:{_V}|{_NUM})"  # an operand: a variable or a number
_BIN = re.compile(rf"^({_V})=\(({_O})([-+*/])({_O})\);$")
_CMP = re.compile(rf"^({_V})=\(({_O})(<=|>=|==|!=|<|>)({_O})\);$")
_LOGIC = re.compile(rf"^({_V})=\(({_O})(&&|\|\|)({_O})\);$")
_NOT = re.compile(rf"^({_V})=\(!({_O})\);$")
_NEG = re.compile(rf"^({_V})=\(-({_V})\);$")
_SEL = re.compile(rf"^({_V})=\(({_O})\?({_O}):({_O})\);$")
_CONST = re.compile(rf"^({_V})=({_NUM});$")
_COPY = re.compile(rf"^({_V})=({_V});$")
_ARG = re.compile(rf"^({_V})=arg\[(\d+)\]\? arg\[\2\]\[(\d+)\] : 0;$")
_RES = re.compile(rf"^if \(res\[(\d+)\]!=0\) res\[\1\]\[(\d+)\]=({_V});$")
_CALL1 = re.compile(rf"^({_V})=([A-Za-z_]\w*)\(({_O})\);$")
_CALL2 = re.compile(rf"^({_V})=([A-Za-z_]\w*)\(({_O}),({_O})\);$")
_DECL = re.compile(rf"^casadi_real {_V}(?:, {_V})*;$")

_SPECIAL2 = {
    "casadi_fmax": "ROS_FMAX",
    "casadi_fmin": "ROS_FMIN",
    "fmax": "ROS_FMAX",
    "fmin": "ROS_FMIN",
}


def _o(x: str) -> str:
    """An operand on four lanes: a number broadcast, a variable as it is."""
    return x if re.fullmatch(_V, x) else f"ROS_BC({x})"


def _body(fn: str) -> re.Pattern:
    """casadi's C function ``fn`` (a regular expression): its head, body and closing."""
    return re.compile(rf"(\bint {fn}\([^)]*\)\s*\{{\n)(.*?)(\n\}})", re.S)


def _statements(body: str) -> list[str]:
    return [s.strip() for s in body.splitlines()]


def _function_body(code: str, name: str) -> list[str] | None:
    """The statements of casadi's ``name`` (through its one-line wrapper), or None."""
    wrapper = re.search(
        rf"\bint {re.escape(name)}\([^)]*\)\s*\{{\s*return (casadi_f\d+)\(arg, res, iw, w, mem\);",
        code,
    )
    body = wrapper and _body(wrapper[1]).search(code)
    return _statements(body[2]) if body else None


def _statement(s: str) -> str | None:
    """One statement on four lanes, or None if it is of no known form."""
    if _DECL.match(s):
        return s.replace("casadi_real", "ros_v4m", 1)
    if s == "return 0;":
        return ""
    if m := _ARG.match(s):
        return f"{m[1]}=x{m[2]}[{m[3]}];"
    if m := _RES.match(s):
        return f"r{m[1]}[{m[2]}]={m[3]};"
    if m := _CONST.match(s):
        return f"{m[1]}=ROS_BC({m[2]});"
    if _COPY.match(s) or _NEG.match(s):
        return s
    if m := _BIN.match(s):
        return f"{m[1]}=({_o(m[2])}{m[3]}{_o(m[4])});"
    if m := _CMP.match(s):
        return f"{m[1]}=ROS_B2D({_o(m[2])}{m[3]}{_o(m[4])});"
    if m := _LOGIC.match(s):
        op = "&" if m[3] == "&&" else "|"
        return f"{m[1]}=ROS_B2D(ROS_NZ({_o(m[2])}){op}ROS_NZ({_o(m[4])}));"
    if m := _NOT.match(s):
        return f"{m[1]}=ROS_B2D({_o(m[2])}==ROS_BC(0.0));"
    if m := _SEL.match(s):
        return f"{m[1]}=ROS_SEL(ROS_NZ({_o(m[2])}),{_o(m[3])},{_o(m[4])});"
    if m := _CALL1.match(s):
        if m[2] == "sqrt":
            return f"{m[1]}=ROS_SQRT({_o(m[3])});"
        return f"{m[1]}=ROS_MAP1({m[2]},{_o(m[3])});"
    if m := _CALL2.match(s):
        fn = _SPECIAL2.get(m[2])
        if fn:
            return f"{m[1]}={fn}({_o(m[3])},{_o(m[4])});"
        return f"{m[1]}=ROS_MAP2({m[2]},{_o(m[3])},{_o(m[4])});"
    return None


_LHS = re.compile(rf"^({_V})=")


def _values(body: list[str]):
    """Per statement, the value each variable holds before it (a key: the same key, the
    same number): an input entry read again is the same value (``arg[k][i]``, constant
    during a call), a copy is its source's value; anything else is a value of its own."""
    val: dict[str, object] = {}
    for n, s in enumerate(body):
        yield val
        lhs = _LHS.match(s)
        if lhs is None:
            continue
        if m := _ARG.match(s):
            key = ("arg", m[2], m[3])
        elif m := _COPY.match(s):
            key = val.get(m[2], m[2])
        else:
            key = ("stmt", n)
        val = {**val, lhs[1]: key}


def _shared_reciprocals(body: list[str]) -> list[str] | None:
    """The statements with each value that divides two or more times inverted once.

    ``x / d`` and ``y / d`` of one value d (:func:`_values`: casadi reuses its variables
    and reads an input entry again where it needs it) become ``r = 1. / d``, ``x * r``,
    ``y * r``: what -freciprocal-math lets the compiler do where it judges it worth it,
    written out, so that the scalar and the lane functions compute the same numbers on
    any compiler. None if a statement is of no known form (the body then stays as casadi
    wrote it).
    """
    if any(s and _statement(s) is None for s in body):
        return None
    divisors = []
    for s, val in zip(body, _values(body), strict=True):
        m = _BIN.match(s)
        divisors.append(
            val.get(m[4], m[4]) if m and m[3] == "/" and re.fullmatch(_V, m[4]) else None
        )
    counts: dict = {}
    for d in divisors:
        if d is not None:
            counts[d] = counts.get(d, 0) + 1
    shared = [d for d, n in counts.items() if n > 1]
    if not shared:
        return body
    top = max(int(v[1:]) for s in body for v in re.findall(_V, s))
    names = {d: f"a{top + 1 + i}" for i, d in enumerate(shared)}
    made, out = set(), ["casadi_real " + ", ".join(names.values()) + ";"]
    for s, d in zip(body, divisors, strict=True):
        if d in names:
            m = _BIN.match(s)
            r = names[d]
            if d not in made:
                out.append(f"{r}=(1./{m[4]});")
                made.add(d)
            s = f"{m[1]}=({m[2]}*{r});"
        out.append(s)
    return out


def share_reciprocals(code: str) -> str:
    r"""casadi's generated ``code`` with each straight-line function's repeated divisors
    inverted once (:func:`_shared_reciprocals`); other functions as they are.

    Examples
    --------
    >>> code = (
    ...     "static int casadi_f0(const casadi_real** arg, casadi_real** res, "
    ...     "casadi_int* iw, casadi_real* w, int mem) {\n"
    ...     "  casadi_real a0, a1, a2;\n"
    ...     "  a0=arg[0]? arg[0][0] : 0;\n"
    ...     "  a1=arg[0]? arg[0][1] : 0;\n"
    ...     "  a2=(a0/a1);\n"
    ...     "  a1=(a1/a1);\n"
    ...     "  if (res[0]!=0) res[0][0]=a2;\n"
    ...     "  return 0;\n"
    ...     "}\n"
    ... )
    >>> print(share_reciprocals(code).split("{", 1)[1])  # doctest: +NORMALIZE_WHITESPACE
      casadi_real a3;
      casadi_real a0, a1, a2;
      a0=arg[0]? arg[0][0] : 0;
      a1=arg[0]? arg[0][1] : 0;
      a3=(1./a1);
      a2=(a0*a3);
      a1=(a1*a3);
      if (res[0]!=0) res[0][0]=a2;
      return 0;
    }
    """

    def rewrite(m: re.Match) -> str:
        new = _shared_reciprocals(_statements(m[2]))
        return m[0] if new is None else m[1] + "\n".join("  " + s for s in new if s) + m[3]

    return _body(r"casadi_f\d+").sub(rewrite, code)


def lane_function(code: str, name: str, lane_name: str, n_in: int, n_out: int) -> str | None:
    """C of ``lane_name(x0, .., x{n_in-1}, r0, .., r{n_out-1})``: casadi's function
    ``name`` in ``code`` on four lanes, or None if a statement is of no known form.

    Each argument is an array of ``ros_v4m`` (entry i of input k on lane l is
    ``xk[i][l]``), dense as casadi's nonzeros of the function's inputs and outputs.

    Examples
    --------
    >>> code = '''int f(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
    ...   return casadi_f0(arg, res, iw, w, mem);
    ... }
    ... static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
    ...   casadi_real a0, a1;
    ...   a0=arg[0]? arg[0][0] : 0;
    ...   a1=sqrt(a0);
    ...   a1=(a0/a1);
    ...   if (res[0]!=0) res[0][0]=a1;
    ...   return 0;
    ... }'''
    >>> print(lane_function(code, "f", "f_v4", 1, 1))  # doctest: +NORMALIZE_WHITESPACE
    static inline __attribute__((always_inline)) void f_v4(const ros_v4m* restrict x0,
        ros_v4m* restrict r0) {
      ros_v4m a0, a1;
      a0=x0[0];
      a1=ROS_SQRT(a0);
      a1=(a0/a1);
      r0[0]=a1;
    }
    """
    body = _function_body(code, name)
    if body is None:
        return None
    out = []
    for s in body:
        if not s:
            continue
        v = _statement(s)
        if v is None:
            return None
        if v:
            out.append("  " + v)
    params = [f"const ros_v4m* restrict x{k}" for k in range(n_in)]
    params += [f"ros_v4m* restrict r{k}" for k in range(n_out)]
    head = f"static inline __attribute__((always_inline)) void {lane_name}({', '.join(params)}) {{"
    return "\n".join([head, *out, "}"]) + "\n"
