"""Simulator defaults and option checks, written once (no sympy, no casadi: cheap to import).

:mod:`symhyd.numeric.simulation` re-exports them; the CLI and the experiment layer read
them from here so that a warm ``symhyd point`` imports no sympy.
"""

from __future__ import annotations

import math

from symhyd.errors import ParameterError

__all__ = [
    "BOUNDARY_CONVENTIONS",
    "DEFAULT_ATOL",
    "DEFAULT_BOUNDARY_TOL",
    "DEFAULT_ESCAPE_RTOL",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RTOL",
    "METHODS",
    "boundary_eps",
    "check_positive",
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
