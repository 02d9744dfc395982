"""The paper's experiment at one point of D*A*P* space (Section IV-A/B).

At (D*, A*, P*) and an input frequency f*:

* test initial state x*(0) = X_s⁻¹ x(0) (READING-NOTES §1), derived symbolically from
  Proposition 1's scaling (= (0, 0, P*/2, P*/(2A*))), not typed in;
* test signal u*(t*) = A_u* sin(2π f* t*), A_u* = 0.01, test period [0, 5/f*];
* the nominal model (numerical existence: the root-found escape time t*_e and the face
  crossed), the linearized model (12) solved exactly from x̂(0) = x(0);
* FIT of each output (p+, p-, f, s) on the uniform grid of step ≈ h* (:func:`symhyd.numeric.fit.fit_step`)
  over [0, T_e], T_e = t_e or 5/f*.

The paper's point is the generic experiment's on the cylinder's card (the groups D, A-,
P are D*, A*, P*); this module keeps the paper's signature and its options:

* the compiled method, nondimensional: the prepared experiment
  (:func:`symhyd.paper.experiment.prepared.experiment_for`);
* the compiled method, original representation: the generic chunk on the card
  (:func:`symhyd.paper.experiment.compiled_points.run_points_compiled`);
* CVODES or the generated backend: the generic point through Python
  (:func:`symhyd.experiment.card_point.run_generic_point`); :func:`time_responses` takes
  its outputs over time (:func:`~symhyd.experiment.card_point.point_time_responses`).

``representation="nondimensional"`` simulates at θ_special(θ*) = (1, D*, 1, 1, A*, 1, 1, P*).
``representation="original"`` maps θ* to a physical θ (``base_theta``'s M, L, A+, b, C; D,
A-, P solved), simulates in SI units (time grid T_s t*, input U_s u*(t/T_s), state x(0)),
and reports in nondimensional units (t*_e = t_e/T_s, outputs of X_s⁻¹x): both
representations must agree (Theorem 1).

:func:`run_point` does no sympy work after the first call (everything it needs is built
once and cached), so a sweep can call it thousands of times per process.
"""

from __future__ import annotations

import time
import warnings
from functools import cache

from symhyd.experiment.point_result import PointResult
from symhyd.models.hydraulic_cylinder.parameters import (
    FIGURE2_THETA,
    ParameterError,
)

# A warm compiled run imports no sympy: nothing here imports the simulator.
from symhyd.numeric.fit import FIT_KEYS
from symhyd.paper.experiment.compiled_points import (
    check_options,
    check_points,
    compiled_chunk,
    run_points_compiled,
)
from symhyd.paper.experiment.settings import (
    DEFAULT_AMPLITUDE,
    DEFAULT_BACKEND,
    DEFAULT_BOUNDARY,
    DEFAULT_PERIODS,
    REPRESENTATIONS,
)

# The experiment's inputs (re-exported: run_point's public API).
from symhyd.paper.experiment.setup import (
    check_time_grid,
    test_setup,
)

__all__ = [
    "REPRESENTATIONS",
    "DEFAULT_POINT_METHOD",
    "default_point_method",
    "PointResult",
    "run_point",
    "time_responses",
    "test_setup",
    "DEFAULT_AMPLITUDE",
    "DEFAULT_PERIODS",
    "DEFAULT_BOUNDARY",
    "check_time_grid",
]


def _on_the_card(
    Dstar,
    Astar,
    Pstar,
    freq,
    *,
    amplitude,
    periods,
    representation,
    base_theta,
    rtol,
    atol,
    boundary,
    boundary_tol,
    fit_step,
    backend,
    method,
):
    """The paper's point as the generic experiment's on the cylinder's card, through
    Python: ``(card, group values, f*, options of run_generic_point)``, checked."""
    from symhyd.experiment.generic import experiment_groups
    from symhyd.models import get_card
    from symhyd.paper.experiment.setup import MODEL, _check_representation

    _check_representation(representation)
    ((D, A, P, f),), amp, per, h = check_points(
        [(Dstar, Astar, Pstar, freq)], amplitude, periods, fit_step
    )
    boundary, tol, rtol, atol = check_options(boundary, boundary_tol, rtol, atol)
    rhs = backend
    if backend == "generated":
        from symhyd.codegen import load_generated_rhs

        rhs = load_generated_rhs()
    if method is None:
        # The compiled method brings its own (casadi-translated) right-hand side.
        method = default_point_method() if backend == "casadi" else "cvodes"
    card = get_card(MODEL)
    # The paper's point is (D*, A*, P*): the card's groups in their order.
    values = dict(zip((g.parameter for g in experiment_groups(card)), (D, A, P), strict=True))
    options = {
        "amplitude": amp,
        "periods": per,
        "rtol": rtol,
        "atol": atol,
        "boundary": boundary,
        "boundary_tol": tol,
        "fit_step": h,
        "method": method,
        "representation": representation,
        "base_theta": base_theta,
        "backend": rhs,
    }
    return card, values, f, options


#: Integration method of :func:`run_point` (and so of the sweep and ``symhyd point``):
#: the compiled Rosenbrock (Rodas5P) of :mod:`symhyd.numeric.rosenbrock`. Measured with
#: ``python benchmarks/bench_point.py`` (40 points, rtol 1e-9, atol 1e-11, shared 2-core
#: machine, final runs): 3.2-3.3 ms per experiment against 12.8-12.9 ms with CVODES;
#: median ratio vs scipy odeint 5.2-5.8 against 1.4 (vs solve_ivp 35 against 8). The
#: full paper sweep takes 21-23 s against 72 s, with the same existence and escape faces
#: at all 10,648 points, escape times within 1.4e-6 and FITs within 0.03 points of CVODES;
#: escape times are more accurate (worst 1.9e-8 against 5e-7 for CVODES, 60 escapes,
#: reference rtol 1e-12). The accuracy tests of the simulator (Theorem 1 at 1e-6, escape times and
#: faces, FIT convergence) pass with it. ``method="cvodes"`` stays available.
DEFAULT_POINT_METHOD = "rosenbrock"


@cache
def default_point_method() -> str:
    """The method :func:`run_point` uses when none is given (checked once per process).

    :data:`DEFAULT_POINT_METHOD`; if that is ``"rosenbrock"`` and the compiled integrator
    cannot be built here (no C compiler, compile error), ``"cvodes"`` with a
    ``RuntimeWarning`` naming the reason. An explicit ``method="rosenbrock"`` raises
    instead.
    """
    if DEFAULT_POINT_METHOD != "rosenbrock":
        return DEFAULT_POINT_METHOD
    from symhyd.numeric.rosenbrock import load_library
    from symhyd.numeric.signals import Sine
    from symhyd.paper.experiment.chunk import MODEL, UNITY, _problem
    from symhyd.toolchain import BuildError

    try:
        # The library run_point's compiled path uses (specialised to theta_special).
        load_library(f"library:{MODEL}", Sine, None, _problem, UNITY)
    except BuildError as exc:
        reason = str(exc).splitlines()[0]
        warnings.warn(
            f"the compiled integrator is not available ({reason}); using CVODES",
            RuntimeWarning,
            stacklevel=4,
        )
        return "cvodes"
    return "rosenbrock"


#: Keyword options of :func:`run_point` and their defaults.
_RUN_DEFAULTS = {
    "amplitude": DEFAULT_AMPLITUDE,
    "periods": DEFAULT_PERIODS,
    "representation": "nondimensional",
    "base_theta": FIGURE2_THETA,
    "rtol": None,
    "atol": None,
    "boundary": None,
    "boundary_tol": None,
    "fit_step": None,
    "backend": DEFAULT_BACKEND,
    "method": None,
}


def run_point(
    Dstar,
    Astar,
    Pstar,
    freq,
    *,
    amplitude=DEFAULT_AMPLITUDE,
    periods=DEFAULT_PERIODS,
    representation="nondimensional",
    base_theta=FIGURE2_THETA,
    rtol=None,
    atol=None,
    boundary=None,
    boundary_tol=None,
    fit_step=None,
    backend=DEFAULT_BACKEND,
    method=None,
) -> PointResult:
    """Run the paper's experiment at one point (D*, A*, P*) and frequency f*.

    Parameters
    ----------
    Dstar, Astar, Pstar : float
        D* > 0, 0 < A* <= 1, P* > 0.
    freq : float
        f* > 0 [1/t*].
    amplitude : float
        A_u* (default 0.01).
    periods : float
        Test period in input periods, T_u* = periods/f* (default 5).
    representation : {"nondimensional", "original"}
        See the module docstring.
    base_theta : sequence of 8 floats
        For ``"original"``: the θ whose (M, L, A+, b, C) are kept (default Figure 2's).
    rtol, atol, boundary, boundary_tol : optional
        Passed to :func:`symhyd.numeric.simulation.simulate` (None: its defaults, ``"closed"``).
    fit_step : float, optional
        FIT grid step [t*]; default :func:`symhyd.numeric.fit.fit_step` (f*) (rounded so that the
        grid ends at 5/f*).
    backend : {"casadi", "generated"}
        Right-hand-side backend of the simulator.
    method : {"cvodes", "rosenbrock"}, optional
        Integration method of :func:`symhyd.numeric.simulation.simulate`. Default
        :func:`default_point_method`: :data:`DEFAULT_POINT_METHOD` = ``"rosenbrock"``
        (the compiled Rodas5P, about 3.5x faster than CVODES per experiment), or
        ``"cvodes"`` with a warning where it cannot be compiled (no C compiler);
        ``"cvodes"`` for ``backend="generated"``.

    Returns
    -------
    PointResult
        ``exists``, ``escape_time`` [t*] and ``escape_reason`` (the face of Ω), and
        ``fit``, the FIT [%] of each output (p+, p-, f, s) of the linearized model (12).

    Raises
    ------
    ParameterError
        For a group, frequency, option or tolerance outside its range (one line naming it).

    Examples
    --------
    >>> from symhyd.paper import run_point
    >>> r = run_point(0.0006, 0.5, 0.07, 0.001)   # CASE-a: leaves Ω through s* = +1/2
    >>> r.exists, round(r.escape_time, 1), r.escape_reason
    (False, 288.3, 's_upper')
    """
    if representation == "nondimensional" and uses_compiled_experiment(
        representation, backend, method
    ):
        # The prepared experiment of these options (made once, kept in a small cache).
        from symhyd.paper.experiment.prepared import experiment_for

        return experiment_for(
            amplitude=amplitude,
            periods=periods,
            rtol=rtol,
            atol=atol,
            boundary=boundary,
            boundary_tol=boundary_tol,
            fit_step=fit_step,
        )(Dstar, Astar, Pstar, freq)
    if uses_compiled_experiment(representation, backend, method):
        return run_points_compiled(
            [(Dstar, Astar, Pstar, freq)],
            amplitude=amplitude,
            periods=periods,
            rtol=rtol,
            atol=atol,
            boundary=boundary,
            boundary_tol=boundary_tol,
            fit_step=fit_step,
            representation=representation,
            base_theta=base_theta,
        )[0]
    # CVODES, the generated backend: the generic experiment's point on the cylinder's card.
    from symhyd.experiment.card_point import run_generic_point

    t0 = time.perf_counter()
    card, values, f, options = _on_the_card(
        Dstar,
        Astar,
        Pstar,
        freq,
        amplitude=amplitude,
        periods=periods,
        representation=representation,
        base_theta=base_theta,
        rtol=rtol,
        atol=atol,
        boundary=boundary,
        boundary_tol=boundary_tol,
        fit_step=fit_step,
        backend=backend,
        method=method,
    )
    r = run_generic_point(card, values, f, **options)
    wall = time.perf_counter() - t0
    return PointResult(
        Dstar=float(Dstar),
        Astar=float(Astar),
        Pstar=float(Pstar),
        freq=float(freq),
        exists=r.exists,
        escape_time=r.escape_time,
        escape_reason=r.escape_reason,
        # The card's FIT outputs (p+, p-, f, s) under the paper's names.
        fit=dict(zip(FIT_KEYS, (r.fit[k] for k in card.fit_output_names), strict=True)),
        steps=r.steps,
        rhs_evals=r.rhs_evals,
        wall_time=wall,
        status=r.status,
        message=r.message,
        representation=representation,
        boundary=r.boundary,
        n_fit=r.n_fit,
        fit_step=r.fit_step,
        timings={"experiment": wall},
    )


def uses_compiled_experiment(
    representation: str = "nondimensional", backend: str = "casadi", method: str | None = None
) -> bool:
    """True if :func:`run_point` with these options runs the whole experiment in C.

    The casadi backend with the compiled method (the default where a C compiler is
    found, :func:`default_point_method`), in either representation (the original one on
    the general model functions, the nondimensional one on functions specialised to
    θ_special): then :func:`run_points_compiled` gives the same results for many points
    in one C call.
    """
    if method is None and backend == "casadi":
        method = default_point_method()
    return method == "rosenbrock" and representation in REPRESENTATIONS and backend == "casadi"


# The whole-chunk C path, offered to the generic executors (symhyd.experiment.executors)
# as attributes, so that they need not import this paper module to find it.
run_point.uses_compiled = uses_compiled_experiment
run_point.compiled_chunk = compiled_chunk


def time_responses(Dstar, Astar, Pstar, freq, **options) -> dict:
    """Nondimensional time responses for Figures 4 and 5.

    Parameters
    ----------
    Dstar, Astar, Pstar, freq : float
        As :func:`run_point`.
    **options
        Any keyword option of :func:`run_point` (amplitude, periods, rtol, atol,
        boundary, boundary_tol, fit_step, representation, base_theta, backend, method).

    Returns
    -------
    dict
        ``t`` (t* up to the escape, the escape point appended), ``y`` (N, 4) nominal
        (p+*, p-*, f*, s*); ``t_lin``, ``y_lin`` the linearized model on the same span
        [0, T_e]; ``escape_time`` (t*_e or None) and ``escape_reason``.
    """
    from symhyd.experiment.card_point import point_time_responses

    unknown = sorted(set(options) - set(_RUN_DEFAULTS))
    if unknown:
        raise ParameterError(f"unknown option(s) {unknown}: allowed {sorted(_RUN_DEFAULTS)}")
    card, values, f, opts = _on_the_card(Dstar, Astar, Pstar, freq, **{**_RUN_DEFAULTS, **options})
    # The card's outputs (p+, p-, f, s) are the paper's y0, in its order.
    return point_time_responses(card, values, f, **opts)
