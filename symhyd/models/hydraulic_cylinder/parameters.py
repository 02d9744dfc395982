"""Physical parameters of the nominal hydraulic cylinder: names, units, validation.

The parameter vector is θ = (M, D, L, A+, A-, b, C, P), in this order everywhere in
symhyd (the paper's order). This module is pure Python and numpy: no sympy, no casadi.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from symhyd.errors import ParameterError
from symhyd.validation import positive_values

__all__ = [
    "PARAMETER_NAMES",
    "PARAMETER_UNITS",
    "PARAMETER_DESCRIPTIONS",
    "FIGURE2_THETA",
    "Theta",
    "ParameterError",
    "as_theta",
    "theta_special",
    "validate_theta",
    "validate_groups",
]

#: Order of the physical parameter vector θ, as in the paper.
PARAMETER_NAMES: tuple[str, ...] = ("M", "D", "L", "A+", "A-", "b", "C", "P")

#: SI unit of each parameter.
PARAMETER_UNITS: dict[str, str] = {
    "M": "kg",
    "D": "N*s/m",
    "L": "m",
    "A+": "m^2",
    "A-": "m^2",
    "b": "Pa",
    "C": "sqrt(m^5/kg)",
    "P": "Pa",
}

PARAMETER_DESCRIPTIONS: dict[str, str] = {
    "M": "moving mass",
    "D": "viscous damping constant",
    "L": "stroke",
    "A+": "cap-side piston area",
    "A-": "rod-side piston area",
    "b": "bulk modulus",
    "C": "valve flow gain",
    "P": "source (supply) pressure",
}

#: Figure 2 of the paper: (M, D, L, A+, A-, b, C, P) in SI units.
FIGURE2_THETA: tuple[float, ...] = (14.0, 3200.0, 0.075, 7.0e-4, 5.4e-4, 5.3e8, 1.6e-4, 7e6)


@dataclass(frozen=True)
class Theta:
    """Physical parameter vector θ = (M, D, L, A+, A-, b, C, P).

    Parameters
    ----------
    M : float
        Moving mass [kg].
    D : float
        Viscous damping constant [N s/m].
    L : float
        Stroke [m].
    A_plus : float
        Cap-side piston area A+ [m^2].
    A_minus : float
        Rod-side piston area A- [m^2], 0 < A- <= A+.
    b : float
        Bulk modulus [Pa].
    C : float
        Valve flow gain [sqrt(m^5/kg)].
    P : float
        Source pressure [Pa].

    Raises
    ------
    ParameterError
        For a value that is not a finite positive number, or A- > A+.

    Examples
    --------
    >>> from symhyd.paper import Theta
    >>> theta = Theta.figure2()
    >>> theta.as_dict()["A-"], theta.M
    (0.00054, 14.0)
    """

    M: float
    D: float
    L: float
    A_plus: float
    A_minus: float
    b: float
    C: float
    P: float

    def __post_init__(self) -> None:
        validate_theta(self.as_tuple())

    def as_tuple(self) -> tuple[float, ...]:
        """Return θ as a tuple in the order of :data:`PARAMETER_NAMES`."""
        return (self.M, self.D, self.L, self.A_plus, self.A_minus, self.b, self.C, self.P)

    def as_array(self) -> np.ndarray:
        """Return θ as a float array of shape (8,)."""
        return np.asarray(self.as_tuple(), dtype=float)

    def as_dict(self) -> dict[str, float]:
        """Return θ as ``{name: value}`` with the paper's names (``"A+"``, ``"A-"``)."""
        return dict(zip(PARAMETER_NAMES, self.as_tuple(), strict=True))

    @classmethod
    def from_sequence(cls, values: Sequence[float]) -> Theta:
        """Build θ from 8 values in the order (M, D, L, A+, A-, b, C, P)."""
        return cls(*validate_theta(values))

    @classmethod
    def figure2(cls) -> Theta:
        """The identified parameters of the paper's Figure 2."""
        return cls(*FIGURE2_THETA)


def validate_theta(values: Sequence[float] | Mapping[str, float]) -> tuple[float, ...]:
    """Check a physical parameter vector and return it as a tuple of floats.

    Parameters
    ----------
    values : sequence of 8 floats or mapping
        (M, D, L, A+, A-, b, C, P) in SI units, or a mapping with those names.

    Returns
    -------
    tuple of float
        The validated θ.

    Raises
    ------
    ParameterError
        With a message that names the offending parameter and its allowed range:
        a wrong count, a non-finite or non-positive value, or A- > A+.
    """
    out = positive_values(values, PARAMETER_NAMES, PARAMETER_UNITS)
    if out[4] > out[3]:
        raise ParameterError(
            f"parameter A- = {out[4]!r} is out of range: it must satisfy 0 < A- <= A+ = {out[3]!r}"
        )
    return tuple(out)


def as_theta(values: Theta | Sequence[float] | Mapping[str, float]) -> tuple[float, ...]:
    """Return a validated θ tuple from a :class:`Theta`, a sequence or a mapping."""
    if isinstance(values, Theta):
        return values.as_tuple()
    return validate_theta(values)


def validate_groups(Dstar: float, Astar: float, Pstar: float) -> tuple[float, float, float]:
    """Check nondimensional groups (D*, A*, P*).

    Raises
    ------
    ParameterError
        If D* <= 0, A* outside (0, 1] or P* <= 0 (each named with its range).
    """
    checks = (
        ("D*", Dstar, "D* > 0"),
        ("A*", Astar, "0 < A* <= 1"),
        ("P*", Pstar, "P* > 0"),
    )
    out = []
    for name, v, rng in checks:
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ParameterError(f"{name} must be a number, got {v!r}") from None
        if not math.isfinite(f) or f <= 0.0 or (name == "A*" and f > 1.0):
            raise ParameterError(f"{name} = {v!r} is out of range: allowed {rng}")
        out.append(f)
    return tuple(out)  # type: ignore[return-value]


def theta_special(Dstar: float, Astar: float, Pstar: float) -> tuple[float, ...]:
    """θ_special(θ*) = (1, D*, 1, 1, A*, 1, 1, P*) of Theorem 1.

    The original-representation simulator evaluated at this θ *is* the nondimensional
    model (3)(4); see :func:`symhyd.symbolic.scaling.derive_scaling`.

    Parameters
    ----------
    Dstar : float
        D* = D sqrt(L/(M b A+)) > 0 [1].
    Astar : float
        A* = A-/A+, 0 < A* <= 1 [1].
    Pstar : float
        P* = P/b > 0 [1].

    Returns
    -------
    tuple of 8 floats
        (M, D, L, A+, A-, b, C, P) of the nondimensional model.

    Raises
    ------
    ParameterError
        For a group outside its range (the message names it).

    Examples
    --------
    >>> from symhyd.paper import theta_special
    >>> theta_special(0.38, 0.77, 0.013)
    (1.0, 0.38, 1.0, 1.0, 0.77, 1.0, 1.0, 0.013)
    """
    Dstar, Astar, Pstar = validate_groups(Dstar, Astar, Pstar)
    return (1.0, Dstar, 1.0, 1.0, Astar, 1.0, 1.0, Pstar)


def _iter_names(names: Iterable[str]) -> list[str]:
    names = list(names)
    bad = [n for n in names if n not in PARAMETER_NAMES]
    if bad:
        raise ParameterError(f"unknown parameter name(s) {bad}; expected {list(PARAMETER_NAMES)}")
    return names
