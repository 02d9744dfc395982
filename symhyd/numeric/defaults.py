"""Simulator defaults and option checks, written once (no sympy, no casadi: cheap to import).

:mod:`symhyd.numeric.simulation` re-exports them; the CLI and the experiment layer read
them from here so that a warm ``symhyd point`` imports no sympy.
"""

from __future__ import annotations

import math

import numpy as np

from symhyd.errors import ParameterError

__all__ = [
    "BOUNDARY_CONVENTIONS",
    "DEFAULT_ATOL",
    "DEFAULT_BOUNDARY_TOL",
    "DEFAULT_ESCAPE_RTOL",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RTOL",
    "ERROR_CONTROLS",
    "METHODS",
    "boundary_eps",
    "check_positive",
    "error_control_for",
]

#: Relative tolerance (see the table in :mod:`symhyd.numeric.simulation`).
DEFAULT_RTOL = 1e-9
#: Absolute tolerance, in units of the per-state scale x_scale.
DEFAULT_ATOL = 1e-11
#: Tolerance of the closed faces' normalized margins.
DEFAULT_BOUNDARY_TOL = 1e-9
#: Maximum integrator steps between two output times.
DEFAULT_MAX_STEPS = 100_000
#: Relative accuracy of the root-found escape time in t_e − t0.
DEFAULT_ESCAPE_RTOL = 1e-9
#: Boundary conventions; "paper" is an alias of "open".
BOUNDARY_CONVENTIONS: tuple[str, ...] = ("closed", "open", "paper")
#: Error weights of the compiled integrator, in the order of its C flag (driver.c
#: ``run_t.errw``): "mixed" atol + rtol |x_i|; "running-max" the absolute part capped at
#: rtol times the largest |x_i| reached so far (Gear's DIFSUB/EPISODE YMAX). The default
#: of simulate()/Simulator when atol is not given (see error_control_for).
ERROR_CONTROLS: tuple[str, ...] = ("mixed", "running-max")
#: Integration methods: casadi's CVODES (BDF), or the compiled Rosenbrock (Rodas5P) of
#: :mod:`symhyd.numeric.rosenbrock` (named signals only).
METHODS: tuple[str, ...] = ("cvodes", "rosenbrock")


def check_positive(name, value, upper=None) -> float:
    """A finite number in (0, upper) (or > 0), else ParameterError naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0 or (upper is not None and v >= upper):
        rng = f"0 < {name} < {upper}" if upper is not None else f"{name} > 0"
        raise ParameterError(f"{name} = {value!r} is out of range: allowed {rng}")
    return v


def boundary_eps(boundary: str, tol: float) -> float:
    """Signed tolerance of the closed faces: +tol ("closed"), −tol ("open", "paper")."""
    if boundary not in BOUNDARY_CONVENTIONS:
        raise ParameterError(
            f"boundary = {boundary!r} is not known: allowed {list(BOUNDARY_CONVENTIONS)}"
        )
    return tol if boundary == "closed" else -tol


def inside_margins(m, open_faces) -> np.ndarray:
    """Row-wise inside test of margins ``m`` (N, f): > 0 on the open faces, >= 0 on the
    others.

    Examples
    --------
    >>> inside_margins([[1.0, 0.0], [0.0, 1.0]], (False, True)).tolist()  # 0 on an open face
    [False, True]
    """
    m = np.atleast_2d(m)
    ok = np.ones(len(m), dtype=bool)
    for k, is_open in enumerate(open_faces):
        ok &= (m[:, k] > 0) if is_open else (m[:, k] >= 0)
    return ok


def error_control_for(method: str, atol, error_control) -> tuple[str, float]:
    """(error control, absolute tolerance) that ``method`` runs with (checked).

    ``error_control=None`` (the default of :func:`~symhyd.numeric.simulation.simulate`):
    ``"running-max"`` for the compiled Rodas5P when ``atol`` is not given, else
    ``"mixed"`` (an explicit ``atol`` is the classic test atol + rtol |x_i|, and CVODES
    through casadi takes one absolute tolerance for the scaled state only). ``atol=None``
    is :data:`DEFAULT_ATOL` (the cap of the running-max weights).

    Examples
    --------
    >>> error_control_for("rosenbrock", None, None)
    ('running-max', 1e-11)
    >>> error_control_for("rosenbrock", 1e-8, None)
    ('mixed', 1e-08)
    >>> error_control_for("cvodes", None, None)
    ('mixed', 1e-11)
    """
    if error_control is not None and error_control not in ERROR_CONTROLS:
        raise ParameterError(
            f"error_control = {error_control!r} is not known: allowed {list(ERROR_CONTROLS)} "
            "or None (default)"
        )
    if error_control == "running-max" and method != "rosenbrock":
        raise ParameterError(
            "error_control = 'running-max' needs method = 'rosenbrock' (CVODES takes one "
            "absolute tolerance per state, fixed before the run); use 'mixed'"
        )
    if error_control is None:
        error_control = "running-max" if atol is None and method == "rosenbrock" else "mixed"
    return error_control, check_positive("atol", DEFAULT_ATOL if atol is None else atol)
