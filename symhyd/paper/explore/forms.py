"""The page's form input, checked like the command line's.

Every callback argument arrives from the browser as text, a number or None, and may be
anything (a hand-made request need not come from the page). These functions turn it into
validated floats or raise :class:`symhyd.errors.ParameterError` with one line naming the
field and its allowed range; the page shows that line.
"""

from __future__ import annotations

import math
from functools import cache

from symhyd.errors import ParameterError

__all__ = [
    "FREQ_RANGE",
    "AMPLITUDE_RANGE",
    "number",
    "point_inputs",
    "log_slider",
    "figure2_text",
    "DISPLAY_UNITS",
]

#: f* the page accepts (log10 slider ends); the CLI's own time-grid limit also applies.
FREQ_RANGE = (1e-3, 10.0)

#: A_u* the page accepts.
AMPLITUDE_RANGE = (1e-4, 0.5)

#: Units the "My cylinder" form shows by default, per SI unit of a parameter.
DISPLAY_UNITS = {"m": "mm", "m^2": "cm^2", "Pa": "bar"}

_MAX_TEXT = 64


def number(name: str, value, lo: float | None = None, hi: float | None = None) -> float:
    """``value`` (number or text) as a finite float in [lo, hi].

    Raises
    ------
    ParameterError
        Not a number, not finite, or out of range (naming ``name``).

    Examples
    --------
    >>> number("D*", " 4.1 ", lo=0)
    4.1
    """
    if isinstance(value, bool) or value is None:
        raise ParameterError(f"{name}: give a number")
    if isinstance(value, str):
        if len(value) > _MAX_TEXT:
            raise ParameterError(f"{name}: at most {_MAX_TEXT} characters")
        value = value.strip()
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} = {str(value)[:_MAX_TEXT]!r} is not a number") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} = {value!r} must be finite")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ParameterError(f"{name} = {v:g} is out of range: allowed [{lo:g}, {hi:g}]")
    return v


def log_slider(name: str, value, rng: tuple[float, float]) -> float:
    """A log10 slider position as the value 10^position, within ``rng``."""
    lo, hi = rng
    e = number(f"{name} (log10)", value, math.log10(lo) - 1e-9, math.log10(hi) + 1e-9)
    return min(max(10.0**e, lo), hi)


def point_inputs(dstar, astar, pstar, freq_log, amp_log) -> tuple[float, ...]:
    """(D*, A*, P*, f*, A_u*) from the point form, checked as ``symhyd point`` checks them.

    Raises
    ------
    ParameterError
    """
    from symhyd.models.hydraulic_cylinder.parameters import validate_groups

    D, A, P = (number(n, v) for n, v in (("D*", dstar), ("A*", astar), ("P*", pstar)))
    D, A, P = validate_groups(D, A, P)
    f = log_slider("f*", freq_log, FREQ_RANGE)
    amp = log_slider("A_u*", amp_log, AMPLITUDE_RANGE)
    return D, A, P, f, amp


@cache
def figure2_text() -> dict:
    """Figure 2's cylinder as the form shows it: each value in a readable unit ("75 mm").

    Derived from the model's nominal θ and parameter units (no value typed here).

    Examples
    --------
    >>> figure2_text()["L"], figure2_text()["b"]
    ('75 mm', '5300 bar')
    """
    from symhyd.numeric.model_access import model_access
    from symhyd.quantities import unit_registry

    ad = model_access(None)
    ureg = unit_registry()
    out = {}
    for name, v in zip(ad.parameter_names, ad.nominal_theta(), strict=True):
        si = ad.parameter_units[name]
        shown = DISPLAY_UNITS.get(si)
        if shown is None:
            out[name] = f"{v:g}"
            continue
        from decimal import Decimal

        q = ureg.Quantity(Decimal(repr(v)), si.replace("^", "**")).to(shown.replace("^", "**"))
        out[name] = f"{float(q.magnitude):.6g} {shown}"
    return out
