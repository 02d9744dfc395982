"""C source of the compiled Rosenbrock integrator: casadi's model functions + driver.c.

The model functions are *not* retyped: they are the casadi Functions of the scaled,
frozen-outside-Ω problem that the CVODES path integrates
(:meth:`symhyd.numeric.problem.ScaledProblem.scaled_functions`). From them casadi's AD gives
the Jacobian ∂f/∂z and ∂f/∂τ; casadi's CodeGenerator writes rhs, jac and the face
margins to C. A header generated here from the problem's sizes (states, faces, the
parameter layout, the open faces) and the tableau precedes ``driver.c``, which is a
real C file shipped as package data.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache
from importlib import resources

from symhyd.numeric.rosenbrock.lanes import LANE_PRELUDE, lane_function, share_reciprocals
from symhyd.numeric.rosenbrock.tableaus import DEFAULT_TABLEAU, TABLEAUS, tableau_source

__all__ = [
    "PREFIX",
    "LibrarySource",
    "ModelFunctions",
    "driver_source",
    "generated_source",
    "library_source",
    "library_source_for",
    "model_functions",
    "model_block",
    "model_key",
]

PREFIX = "symhyd_ros"


@dataclass(frozen=True)
class ModelFunctions:
    """The compiled integrator's model functions and the sizes the driver needs.

    Attributes
    ----------
    rhs, jac, margins : casadi.Function
        ``rhs(z[nz], tau, p) -> dz/dtau``; ``jac(z, tau, p) -> (dz/dtau, d/dz (nz x nz,
        dense, column-major), d/dtau)``; ``margins(z, p) -> m[nm]`` (face order).
    rhs_u, input : casadi.Function
        ``rhs_u(z, u[nu], p) -> dz/dtau`` and ``input(tau, p) -> u``: rhs with the signal
        apart (rhs = rhs_u(z, input(tau, p), p), the same operations); the driver's
        stages call these.
    nz, nm : int
        States and faces of Ω.
    x_scale_offset : int
        Where x_scale starts in the parameter vector p.
    strict : tuple of bool
        Per face: open (margin > 0 inside) or closed (>= 0).
    ny : int
        Measured outputs (the FIT's y = C x).
    """

    rhs: object
    jac: object
    margins: object
    rhs_u: object
    input: object
    nz: int
    nm: int
    x_scale_offset: int
    strict: tuple[bool, ...]
    ny: int


@cache
def model_key(model) -> str:
    """A stable text key of a model for the disk cache: ``model:<sha256>`` of its full
    sympy declaration (:func:`symhyd.cache.model_fingerprint`).

    The numeric layer does not consult the models registry; a caller that knows it holds
    a library model may key its library by name instead (``library:<name>``, as
    :mod:`symhyd.paper.experiment.chunk` does), which :func:`symhyd.cache.code_fingerprint`
    keeps fresh.
    """
    from symhyd.cache import model_fingerprint

    return f"model:{model_fingerprint(model)}"


@cache
def model_functions(problem, unity: tuple[int, ...] = ()) -> ModelFunctions:
    """The :class:`ModelFunctions` of a :class:`symhyd.numeric.problem.ScaledProblem`.

    ``unity``: indices of θ (in the parameter vector) fixed at 1, as θ_special fixes the
    unity parameters of a scaling. casadi folds them into the expressions before code
    generation (x·1 → x, constants combined), so the specialised functions compute less;
    nothing is retyped. The library built from them ignores those entries of p.
    """
    import casadi as ca

    from symhyd.numeric.functions import output_function

    _, jac0, marg0 = problem.scaled_functions()
    rhs_u0, input0 = problem.input_split_functions()
    lay = problem.layout
    z = ca.SX.sym("z", problem.n_x)
    tau = ca.SX.sym("tau")
    p = ca.SX.sym("p", lay.size)
    u = ca.SX.sym("u", input0.numel_out(0))
    # jac0 gives (f, df/dz, df/dtau); rhs0's f is the same expression.
    outs = [*jac0(z, tau, p), marg0(z, p), rhs_u0(z, u, p), input0(tau, p)]
    if unity:
        th = p[lay.theta]
        fixed = ca.vertcat(*[th[i] for i in unity])
        outs = ca.substitute(outs, [fixed], [ca.DM.ones(len(unity))])
    f, fz, ft, m, fu, uf = outs
    rhs = ca.Function(f"{PREFIX}_rhs", [z, tau, p], [f], ["z", "tau", "p"], ["f"])
    rhs_u = ca.Function(f"{PREFIX}_rhs_u", [z, u, p], [fu], ["z", "u", "p"], ["f"])
    inp = ca.Function(f"{PREFIX}_input", [tau, p], [uf], ["tau", "p"], ["u"])
    jac = ca.Function(
        f"{PREFIX}_jac", [z, tau, p], [f, fz, ft], ["z", "tau", "p"], ["f", "dfdz", "dfdtau"]
    )
    marg = ca.Function(f"{PREFIX}_margins", [z, p], [m], ["z", "p"], ["m"])
    return ModelFunctions(
        rhs,
        jac,
        marg,
        rhs_u,
        inp,
        problem.n_x,
        len(problem.face_names),
        lay.x_scale.start,
        tuple(problem.open_faces),
        output_function(problem.model).numel_out(0),
    )


def driver_source() -> str:
    """The text of ``driver.c``, ``experiment.c`` and ``simulate.c`` (package data)."""
    pkg = resources.files("symhyd.numeric.rosenbrock")
    return "".join(pkg.joinpath(f).read_text() for f in ("driver.c", "experiment.c", "simulate.c"))


def _generator_size(signal_cls: type) -> int:
    # The linear experiment augments the state with the input's exact linear generator.
    try:  # a signal of the class with every constructor argument 1 (Sine(1, 1, 1), ...)
        gen = signal_cls(*([1.0] * signal_cls.n_params)).generator()
    except (TypeError, ValueError, AttributeError):
        gen = None
    return 0 if gen is None else len(gen[1])


def _header(mf: ModelFunctions, tableau: str, nw: int) -> str:
    fns = (mf.rhs_u, mf.input, mf.jac, mf.margins)
    lines = [
        "/* ---- generated by symhyd.numeric.rosenbrock.source from the model's sizes ---- */",
        f"#define NZ {mf.nz}",
        f"#define NM {mf.nm}",
        f"#define NY {mf.ny}",
        f"#define NU {mf.input.numel_out(0)}",
        f"#define NW {nw}",
        f"#define P_XSCALE {mf.x_scale_offset}",
        f"#define NP {mf.rhs_u.numel_in(2)}",
        f"#define SZ_ARG {max(f.sz_arg() for f in fns)}",
        f"#define SZ_RES {max(f.sz_res() for f in fns)}",
        f"#define SZ_IW {max(f.sz_iw() for f in fns)}",
        f"#define SZ_W {max(f.sz_w() for f in fns)}",
        f"#define ROS_RHS_U {PREFIX}_rhs_u",
        f"#define ROS_INPUT {PREFIX}_input",
        f"#define ROS_JAC {PREFIX}_jac",
        f"#define ROS_MARGINS {PREFIX}_margins",
        "static const int FACE_STRICT[NM] = {" + ", ".join(str(int(s)) for s in mf.strict) + "};",
        tableau_source(TABLEAUS[tableau]),
    ]
    return "\n".join(lines) + "\n"


@cache
def generated_source(problem, tableau: str | None = None, unity: tuple[int, ...] = ()) -> str:
    """C source of the compiled integrator of a scaled problem (model code + driver).

    ``unity``: θ entries fixed at 1 (:func:`model_functions`).
    """
    import casadi as ca

    tableau = tableau or DEFAULT_TABLEAU
    mf = model_functions(problem, unity)
    cg = ca.CodeGenerator(
        f"{PREFIX}.c",
        {
            "casadi_int": "long long int",
            "casadi_real": "double",
            "main": False,
            "mex": False,
            "with_header": False,
            "with_export": False,
            "verbose": False,
        },
    )
    for f in (mf.rhs_u, mf.input, mf.jac, mf.margins):
        cg.add(f)
    code = share_reciprocals(cg.dump())
    lanes = _on_lanes(mf, code)
    return (
        model_block(code, lanes)
        + _header(mf, tableau, _generator_size(problem.signal_cls))
        + (_LANES_ON if lanes else "")
        + driver_source()
    )


# The lane functions where the CPU has 4-double vectors (AVX: any -march=native build on
# a CPU of the last decade). Without them (the portable build's SSE2) GCC splits each
# vector operation and the masks lane by lane: 1.3x slower on the 40 bench points than the
# scalar functions, so that build keeps those (the same numbers either way).
_LANES_ON = (
    "#if defined(__AVX__)\n"
    f"#define ROS_RHS_V4 {PREFIX}_rhs_u_v4\n#define ROS_JAC_V4 {PREFIX}_jac_v4\n"
    "#endif\n"
)


def model_block(code: str, lanes: str | None = None) -> str:
    """casadi's generated ``code`` (and lane functions of it, ``lanes``) as the library
    compiles it: the prelude, the stage functions inlined."""
    return _PRELUDE + _inline_stage_functions(code) + (LANE_PRELUDE + lanes if lanes else "")


def _on_lanes(mf: ModelFunctions, code: str) -> str | None:
    """rhs_u and jac on four lanes (:func:`~symhyd.numeric.rosenbrock.lanes.lane_function`),
    or None (the driver then calls the scalar functions lane by lane).

    Each lane gives the scalar function's numbers, bit for bit (``tests/test_chunk.py``
    compares one lane with four): IEEE arithmetic is the same on a vector lane, and the
    code has no compiler's choice left in it (its shared reciprocals are written out,
    :func:`~symhyd.numeric.rosenbrock.lanes.share_reciprocals`)."""
    out = []
    for f in (mf.rhs_u, mf.jac):
        sparsities = [f.sparsity_in(k) for k in range(f.n_in())]
        sparsities += [f.sparsity_out(k) for k in range(f.n_out())]
        if not all(sp.is_dense() for sp in sparsities):
            return None
        name = f.name()
        text = lane_function(code, name, f"{name}_v4", f.n_in(), f.n_out())
        if text is None:
            return None
        out.append(text)
    return "".join(out)


# The model divides by the same parameters (pressure bound, state scales, chamber
# volumes) several times: share_reciprocals writes x / y -> x * (1 / y) out (what
# -freciprocal-math, which was applied to the model code before, let gcc choose: 2-3% on
# the experiment), so that no compiler's choice decides the numbers and the scalar and
# lane functions agree bit for bit.
# casadi's fmax/fmin (the clamps and sqrt guards of the model code) call libm's through
# the PLT: gcc inlines fmax only under -ffinite-math-only, which would also drop the
# driver's isfinite tests. These inline versions keep C99's semantics (a NaN argument
# yields the other one). 2-4% on the experiment in an A/B, identical results.
# Macros (GNU statement expressions, each argument evaluated once).
_PRELUDE = """#include <math.h>
#define fmax(x, y) ({ double fx_ = (x), fy_ = (y); (fx_ < fy_ || fx_ != fx_) ? fy_ : fx_; })
#define fmin(x, y) ({ double fx_ = (x), fy_ = (y); (fy_ < fx_ || fx_ != fx_) ? fy_ : fx_; })
"""


def _inline_stage_functions(text: str) -> str:
    """casadi's generated code with the stage functions (rhs_u, input) and casadi's
    helpers always inlined into the driver.

    The text is casadi's (nothing retyped; its shared reciprocals written out); only the
    linkage changes. Inlined, the two lanes' right-hand sides of ros_step2 sit side by
    side in one instruction stream (no call, no argument arrays), which the core overlaps
    better: 1.19 -> 1.23-1.26x over the library before lanes in an in-process A/B on the
    40 bench points, the same numbers.
    """
    inline = "static inline __attribute__((always_inline)) "
    for name in (f"{PREFIX}_rhs_u", f"{PREFIX}_input"):
        text = text.replace(f"\nint {name}(", f"\n{inline}int {name}(")
    text = re.sub(r"^static int (casadi_f\d+)\(", inline + r"int \1(", text, flags=re.M)
    return re.sub(r"^casadi_real (casadi_\w+)\(", inline + r"casadi_real \1(", text, flags=re.M)


@dataclass(frozen=True)
class LibrarySource:
    """The C source of one library and the sizes its caller needs (plain data)."""

    text: str
    nz: int
    nm: int
    ny: int
    face_names: tuple[str, ...]


_SOURCES: dict = {}


def library_source_for(
    key: str, signal_cls: type, tableau: str, problem_factory, unity: tuple[int, ...] = ()
) -> LibrarySource:
    """The :class:`LibrarySource` of the model keyed ``key`` (:func:`model_key`).

    From the disk cache (:mod:`symhyd.cache`) when it was generated before, so a warm
    process loads the library without building the model (no sympy import);
    ``problem_factory()`` builds the :class:`~symhyd.numeric.problem.ScaledProblem` on a miss.
    """
    from symhyd.cache import cached

    memo = (key, signal_cls.kind, tableau, unity)
    if memo not in _SOURCES:

        def compute():
            problem = problem_factory()
            mf = model_functions(problem, unity)
            text = generated_source(problem, tableau, unity)
            return (text, mf.nz, mf.nm, mf.ny, tuple(problem.face_names))

        _SOURCES[memo] = LibrarySource(
            *cached("rosenbrock_source", (key, signal_cls.kind, tableau, unity), compute)
        )
    return _SOURCES[memo]


def library_source(problem, tableau: str | None = None) -> LibrarySource:
    """:func:`library_source_for` a scaled problem."""
    tableau = tableau or DEFAULT_TABLEAU
    return library_source_for(
        model_key(problem.model), problem.signal_cls, tableau, lambda: problem
    )
