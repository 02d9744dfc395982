"""The paper's experiment on a chunk of points in ONE C call (nondimensional representation).

:func:`run_chunk` prepares, per point of (D*, A*, P*, f*), the numbers the experiment
needs (θ_special, the test initial state, the integrator parameters, the sine's zeros,
the linearized model (12) at θ_special with the input's generator, the output matrix),
and calls ``ros_experiment`` of the compiled Rosenbrock library once for the whole chunk
(:mod:`symhyd.numeric.rosenbrock`, ``experiment.c``). In C, per point: the nominal
integration with escape detection, the exact linearized response stepped with its
transition matrix Φ = expm(Ā h) on the same grid, and the FIT sums accumulated in the
dense-output loop. Out come the status, the escape data and the four FITs, not N×4
arrays (the states of a single point are kept on request, for figures).

It computes what :func:`symhyd.paper.experiment.point.run_point` computes with
``representation="nondimensional"`` and the compiled method, with the same model
functions (the casadi translation of the sympy model), the same grid, the same
tolerances and the same escape test. The symbolic inputs (the initial-state function,
the linearization, the output map) come from :mod:`symhyd.cache`, so a warm process
imports no sympy.

The sweep no longer runs :func:`run_chunk`: its chunks are the generic experiment's on the
cylinder's card (:func:`symhyd.experiment.generic_points.compiled_points`, through
:func:`symhyd.paper.experiment.compiled_points.compiled_chunk`). :func:`run_chunk` stays as the
paper's own chunk for the benchmarks (``keep_states``, ``lanes``) and as an independent
oracle in the tests; :class:`ChunkResult` and the mapped casadi pieces serve
:mod:`symhyd.paper.experiment.prepared`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.compiled_experiment import LANES
from symhyd.models.hydraulic_cylinder.parameters import theta_special, validate_groups
from symhyd.numeric.defaults import (
    DEFAULT_ATOL,
    DEFAULT_BOUNDARY_TOL,
    DEFAULT_ESCAPE_RTOL,
    DEFAULT_MAX_STEPS,
    DEFAULT_RTOL,
)
from symhyd.numeric.fit import FIT_KEYS
from symhyd.numeric.signals import Sine
from symhyd.paper.experiment.setup import MODEL, initial_state_function, test_setup

__all__ = ["ChunkResult", "run_chunk", "initial_state_function", "MODEL", "STATUS"]


#: Status names by code of the C experiment (0, 1, then failures).
STATUS = {0: "inside", 1: "escaped"}


@dataclass
class ChunkResult:
    """Results of :func:`run_chunk`, one entry per point (times in t*).

    Attributes
    ----------
    points : ndarray (n, 4)
        (D*, A*, P*, f*).
    status : ndarray of int
        0 inside, 1 escaped, >= 2 the integrator's failure code.
    escape_time : ndarray
        t*_e, NaN where the state stays in Ω.
    escape_face : ndarray of int
        Index into :attr:`face_names`, -1 if none.
    x_escape : ndarray (n, nz)
        State at the escape (NaN if none).
    fit : ndarray (n, 4)
        FIT [%] of (p+, p-, f, s), NaN where undefined.
    n_fit, steps, rhs_evals : ndarray of int
        Grid points in the FIT sums; integrator steps and right-hand-side evaluations.
    fit_step : ndarray
        FIT grid step [t*].
    messages : tuple of str
        The simulator's message per point.
    face_names : tuple of str
        The faces of Ω (escape reasons), in margin order.
    x, x_hat : ndarray (n_fit, nz) or None
        With ``keep_states=True`` (one point): nominal and linearized states on the grid.
    c_seconds : ndarray or None
        Wall time [s] of each point's whole experiment inside the C call (clocked there,
        without the chunk's Python); NaN for a point that did not reach C (a start
        outside Ω). For benchmarks: the per-point cost a chunked sweep pays.
    """

    points: np.ndarray
    status: np.ndarray
    escape_time: np.ndarray
    escape_face: np.ndarray
    x_escape: np.ndarray
    fit: np.ndarray
    n_fit: np.ndarray
    steps: np.ndarray
    rhs_evals: np.ndarray
    fit_step: np.ndarray
    messages: tuple[str, ...]
    face_names: tuple[str, ...]
    x: np.ndarray | None = None
    x_hat: np.ndarray | None = None
    c_seconds: np.ndarray | None = None

    @property
    def exists(self) -> np.ndarray:
        """Numerical existence per point."""
        return self.status == 0

    def escape_reasons(self) -> np.ndarray:
        """The face crossed at each point (object array), "" where none."""
        out = np.full(len(self.status), "", dtype=object)
        escaped = (self.escape_face >= 0) & (self.status == 1)
        out[escaped] = np.array(self.face_names, dtype=object)[self.escape_face[escaped]]
        return out

    def escape_reason(self, i: int) -> str | None:
        """The face crossed at point ``i``, or None."""
        return self.escape_reasons()[i] or None

    def status_name(self, i: int) -> str:
        """``"inside"``, ``"escaped"`` or ``"integrator_failure"``."""
        return STATUS.get(int(self.status[i]), "integrator_failure")

    def fit_dict(self, i: int) -> dict[str, float]:
        """FITs of point ``i`` by output name (:data:`symhyd.numeric.fit.FIT_KEYS`)."""
        return {k: float(v) for k, v in zip(FIT_KEYS, self.fit[i], strict=True)}


# ---------------------------------------------------------------------------------------
# Symbolic inputs, from the disk cache
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Pieces:
    """The casadi Functions and sizes of the library cylinder that the chunk needs."""

    linearized: object  # theta -> (A, B, C, D) of (12)
    output_matrix: object  # theta -> C (y = C x)
    x_scale: object  # theta -> natural state scale
    margins: object  # (x, theta, x_scale, eps) -> face margins
    open_faces: tuple[bool, ...]
    face_names: tuple[str, ...]
    nz: int
    ny: int
    n_theta: int


def _problem():
    from symhyd.models import get
    from symhyd.numeric.problem import scaled_problem

    return scaled_problem(get(MODEL), Sine)


@cache
def _pieces() -> _Pieces:
    """From the disk cache: the model is built (sympy) only the first time ever."""
    import casadi as ca

    from symhyd.cache import cached

    def compute():
        from symhyd.numeric import functions
        from symhyd.numeric import problem as prob

        P = _problem()
        m = P.model
        fns = (
            functions.linearized_function(m),
            functions.output_matrix_function(m),
            prob.scale_function(m),
            prob.margin_function(m),
        )
        return (
            tuple(f.serialize() for f in fns),
            tuple(P.open_faces),
            tuple(P.face_names),
            P.n_x,
            functions.output_function(m).numel_out(0),
            len(m.parameters),
        )

    ser, *rest = cached("chunk_pieces", (f"library:{MODEL}",), compute)
    return _Pieces(*(ca.Function.deserialize(x) for x in ser), *rest)


#: θ entries that θ_special fixes at 1 (the unity parameters M, L, A+, b, C): the C
#: experiment's model functions are specialised to them (issue 14). Read off
#: :func:`~symhyd.models.hydraulic_cylinder.parameters.theta_special` at generic groups,
#: so the choice is written once, there.
UNITY: tuple[int, ...] = tuple(i for i, v in enumerate(theta_special(0.3, 0.7, 0.9)) if v == 1.0)


class _Buffered:
    """A casadi Function mapped over k points, called through preallocated buffers.

    casadi's ``FunctionBuffer`` evaluates without converting arguments (a plain call
    costs ~20 µs of conversions; this ~2 µs). Inputs and outputs are numpy arrays of
    shape (k, entries per point), each point's block in casadi's column-major order.
    """

    def __init__(self, f, k: int):
        import casadi as ca

        # Dense outputs (a Jacobian is sparse), so every entry has its place.
        sx = f.sx_in()
        dense = ca.Function(f.name() + "_dense", sx, [ca.densify(o) for o in f.call(sx)])
        g = dense if k == 1 else dense.map(k)
        self.ins = [np.zeros((k, dense.numel_in(i))) for i in range(dense.n_in())]
        self.outs = [np.zeros((k, dense.numel_out(i))) for i in range(dense.n_out())]
        self.shapes = [dense.size_out(i) for i in range(dense.n_out())]
        self._buf, self._eval = g.buffer()
        for i, a in enumerate(self.ins):
            self._buf.set_arg(i, memoryview(a))
        for i, a in enumerate(self.outs):
            self._buf.set_res(i, memoryview(a))

    def __call__(self, *args) -> list[np.ndarray]:
        for a, v in zip(self.ins, args, strict=True):
            a[...] = np.reshape(v, (len(a), -1)) if np.ndim(v) else v
        self._eval()
        # Per point (rows, cols) from its column-major block.
        k = len(self.outs[0])
        return [
            o.reshape(k, c, r).transpose(0, 2, 1)
            for o, (r, c) in zip(self.outs, self.shapes, strict=True)
        ]


@cache
def _mapped(name: str, k: int) -> _Buffered:
    return _Buffered(getattr(_pieces(), name), k)


# ---------------------------------------------------------------------------------------
# The chunk
# ---------------------------------------------------------------------------------------


def _check_points(points) -> np.ndarray:
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("points must be an (n, 4) array of (D*, A*, P*, f*)") from None
    if pts.ndim == 1:
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 4:
        raise ParameterError(f"points must have shape (n, 4) (D*, A*, P*, f*), got {pts.shape}")
    D, A, P, f = pts.T
    ok = np.isfinite(pts).all(axis=1) & (D > 0) & (A > 0) & (A <= 1) & (P > 0) & (f > 0)
    for D, A, P, f in pts[~ok]:  # the first bad point's own message
        validate_groups(D, A, P)
        if not math.isfinite(f) or f <= 0:
            raise ParameterError(f"freq (f*) = {f!r} is out of range: allowed freq (f*) > 0")
    return pts


def _setups(pts: np.ndarray, representation: str, **options) -> list[dict]:
    """test_setup(grid=False) of every point (``options``: its keywords).

    In the nondimensional representation the time grid and the input depend on f* only:
    they are set up once per distinct f* (a sweep's chunk has a few), and θ_special and
    x(0) per point, the same numbers as test_setup's (the points are validated).
    """
    if representation != "nondimensional":
        return [test_setup(*pt, representation=representation, grid=False, **options) for pt in pts]
    x0_of = initial_state_function("nondimensional")
    by_f: dict = {}
    out = []
    for D, A, P, f in pts.tolist():
        st = by_f.get(f)
        if st is None:
            st = by_f[f] = test_setup(1.0, 1.0, 1.0, f, grid=False, **options)
        theta = theta_special(D, A, P)
        out.append({**st, "theta": theta, "theta_special": theta, "x0": x0_of(D, A, P)})
    return out


def run_chunk(
    points,
    *,
    amplitude: float,
    periods: float,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    boundary_eps: float = DEFAULT_BOUNDARY_TOL,
    escape_rtol: float = DEFAULT_ESCAPE_RTOL,
    max_steps: int = DEFAULT_MAX_STEPS,
    step: float | None = None,
    keep_states: bool = False,
    representation: str = "nondimensional",
    base_theta=None,
    lanes: int = LANES,
) -> ChunkResult:
    """The experiment at every point of a chunk, in one C call.

    Parameters
    ----------
    points : array (n, 4)
        (D*, A*, P*, f*): D* > 0, 0 < A* <= 1, P* > 0, f* > 0 [1/t*].
    amplitude, periods : float
        A_u* and the test period in input periods (T_u* = periods/f*).
    rtol, atol, escape_rtol, max_steps
        As :func:`symhyd.numeric.simulation.simulate` (defaults of :mod:`symhyd.numeric.defaults`).
    boundary_eps : float
        Signed boundary tolerance (+tol: closed Ω, -tol: open;
        :func:`symhyd.numeric.defaults.boundary_eps`); default the closed convention.
    step : float, optional
        FIT grid step [t*]; default :func:`symhyd.numeric.fit.fit_step` (f*), rounded so
        that the grid ends at T_u*.
    keep_states : bool
        Keep the nominal and linearized states of the (single) point (figures).
    representation : {"nondimensional", "original"}
        ``"original"``: each point mapped to a physical θ with ``base_theta``'s
        (M, L, A+, b, C) (:func:`symhyd.paper.experiment.setup.test_setup`), integrated in SI
        units by the *general* model functions (nothing specialised), so that Table I
        compares two genuinely different computations in the same C loop. Results are
        reported in t* either way (t*_e = t_e / T_s).
    base_theta : sequence of 8 floats, optional
        For ``"original"`` (default Figure 2's θ).
    lanes : {1, 2, 3, 4}
        Points integrated at a time by the C loop (:data:`LANES`): with more than 1, the
        steps of that many points are computed together, which fills the core while one step waits on its
        chain of stages. The results are the same numbers with either.

    Returns
    -------
    ChunkResult

    Raises
    ------
    ParameterError
        A point out of range (named), or ``keep_states`` with more than one point.
    symhyd.toolchain.BuildError
        The compiled library cannot be built.
    """
    from symhyd.experiment.compiled_experiment import messages, run_prepared
    from symhyd.numeric.rosenbrock import load_library

    pts = _check_points(points)
    n = len(pts)
    if keep_states and n != 1:
        raise ParameterError(f"keep_states needs a chunk of one point, got {n}")
    if lanes not in (1, 2, 3, 4):
        raise ParameterError(f"lanes must be 1, 2, 3 or 4, got {lanes!r}")
    original = representation == "original"
    pc = _pieces()
    nz, ny = pc.nz, pc.ny

    f_all = pts[:, 3]
    # θ, x(0), the input and the grid length of each point in its representation (the
    # same set-up as the Python path; the C loop makes the grid itself).
    theta_kw = {} if base_theta is None else {"base_theta": base_theta}
    setups = _setups(
        pts, representation, amplitude=amplitude, periods=periods, step=step, **theta_kw
    )
    thetas = np.array([st["theta"] for st in setups], dtype=float)
    x0_start = np.array([st["x0"] for st in setups], dtype=float)
    T_s = np.array([st["T_s"] for st in setups], dtype=float)
    m_all = np.array([st["n_steps"] for st in setups], dtype=np.int_)
    T = T_s * (periods / f_all)  # where test_setup's grid ends [s or t*]
    hs = T / m_all  # the grid step in the representation's time unit
    xs_all = _mapped("x_scale", n)(thetas)[0].reshape(n, nz).copy()
    m0 = _mapped("margins", n)(x0_start, thetas, xs_all, boundary_eps)[0].reshape(n, -1)
    run = np.all(np.where(np.array(pc.open_faces), m0 > 0, m0 >= 0), axis=1)
    # The nondimensional library is specialised to θ_special's unity parameters; the
    # original representation runs the general functions.
    unity = () if original else UNITY
    if run.any() and not np.all(thetas[:, list(unity)] == 1.0):
        raise ValueError("theta_special must fix the unity parameters at 1")

    def linear(idx):
        # The linearized model (12) and the output matrix at every θ of the chunk.
        k = len(idx)
        A_all, B_all, _, D_all = _mapped("linearized", k)(thetas[idx])
        if np.any(D_all):
            raise ValueError("the FIT in C needs outputs without feedthrough (D = 0)")
        return A_all, B_all.reshape(k, nz), _mapped("output_matrix", k)(thetas[idx])[0]

    lib = None
    if run.any():
        lib, _ = load_library(f"library:{MODEL}", Sine, None, _problem, unity)
    c = run_prepared(
        lib,
        theta=thetas,
        x0=x0_start,
        x_scale=xs_all,
        T=T,
        n_steps=m_all,
        signals=[st["u"] for st in setups],
        run=run,
        linear=linear,
        ny=ny,
        boundary_eps=boundary_eps,
        rtol=rtol,
        atol=atol,
        escape_rtol=escape_rtol,
        max_steps=max_steps,
        keep_states=keep_states,
        lanes=lanes,
    )
    status, face, res, counts, n_fit, fit = c.status, c.face, c.res, c.counts, c.n_fit, c.fit
    c_seconds, x_keep, xh_keep = c.c_seconds, c.x_keep, c.xh_keep
    # A start outside Ω (or on it, open convention) escapes at t = 0, as in simulate().
    out0 = np.flatnonzero(~run)
    status[out0], face[out0] = 1, np.argmin(m0[out0], axis=1)
    res[out0, 1], res[out0, 2:] = 0.0, x0_start[out0]
    n_fit[out0] = 1
    te = np.where(status == 1, res[:, 1] * T / T_s, np.nan)  # t*_e
    names = pc.face_names
    msgs = messages(status, run, face, te, res[:, 0], n_fit, hs / T_s, names, boundary_eps)
    x_e = np.where((status == 1)[:, None], res[:, 2:], np.nan)
    if keep_states and not run[0]:
        x_keep = xh_keep = x0_start[:1]
    return ChunkResult(
        points=pts,
        status=status,
        escape_time=te,
        escape_face=face,
        x_escape=x_e,
        fit=fit,
        n_fit=n_fit,
        steps=counts[:, 1].copy(),
        rhs_evals=counts[:, 2].copy(),
        fit_step=hs / T_s,
        messages=tuple(msgs),
        face_names=names,
        x=x_keep,
        x_hat=xh_keep,
        c_seconds=c_seconds,
    )
