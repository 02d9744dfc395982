"""Input signals u(t) for the simulator: named signals and callables.

A *named* signal (:func:`sine`, :func:`constant`) is evaluated inside the integrator:
its casadi expression in time is part of the integrated dynamics, and its numbers are
integrator parameters, so one integrator serves every amplitude and frequency and the
solver sees the exact input between output times (no sampling). The same signal also
has an exact linear generator (w' = S w, u = c·w), which
:mod:`symhyd.numeric.linear_response` uses to solve the linearized model exactly.

Any other callable ``u(t) -> float`` is accepted too (:class:`FunctionSignal`); it is
sampled on the output grid and interpolated linearly between output times, which is
slower (the solver restarts at every output time) and only as accurate as the grid.

Units: amplitude in the unit of u (m for the spool in the original representation,
1 for u*), frequency in Hz (or 1/t* for the nondimensional model).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from symhyd.errors import ParameterError

__all__ = ["Signal", "Sine", "Constant", "FunctionSignal", "sine", "constant", "as_signal"]


def _finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} = {value!r} is out of range: it must be finite")
    return v


class Signal:
    """Base class of input signals.

    Subclasses define ``kind`` (the integrator cache key), :meth:`parameters`,
    :meth:`casadi_expr`, :meth:`__call__` and :meth:`scaled`; named signals also define
    :meth:`generator`.
    """

    kind: ClassVar[str] = "signal"
    #: Number of numeric parameters passed to the integrator.
    n_params: ClassVar[int] = 0

    def parameters(self) -> np.ndarray:
        """Numeric parameters of the signal, in the order :meth:`casadi_expr` expects."""
        raise NotImplementedError

    @staticmethod
    def casadi_expr(t, p):
        """casadi expression of u at time ``t`` with parameters ``p`` (SX or MX).

        A static method: the integrator is built per signal *class*, and the numbers of
        a particular signal enter as parameters (:meth:`parameters`).
        """
        raise NotImplementedError

    def __call__(self, t):
        """u(t) for a float or an array of times."""
        raise NotImplementedError

    def scaled(self, time_scale: float, amplitude_scale: float) -> Signal:
        """The signal u*(t*) = u(time_scale · t*) / amplitude_scale.

        With ``time_scale = T_s`` and ``amplitude_scale = U_s`` this is the
        nondimensional input of Theorem 1; with ``1/T_s`` and ``1/U_s`` it maps back.
        """
        raise NotImplementedError

    def generator(self):
        """Exact linear generator (S, w0, c): w' = S w, w(0) = w0, u(t) = c·w(t).

        Returns None if the signal has none (callables).
        """
        return None


@dataclass(frozen=True)
class Sine(Signal):
    """u(t) = amplitude · sin(2π · frequency · t + phase).

    Parameters
    ----------
    amplitude : float
        Amplitude [m] (or [1] for u*).
    frequency : float
        Frequency [Hz] (or [1/t*]); must be > 0.
    phase : float, default 0
        Phase [rad].
    """

    amplitude: float
    frequency: float
    phase: float = 0.0

    kind: ClassVar[str] = "sine"
    n_params: ClassVar[int] = 3

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _finite("amplitude", self.amplitude))
        f = _finite("frequency", self.frequency)
        if f <= 0:
            raise ParameterError(
                f"frequency = {self.frequency!r} is out of range: it must be > 0 [Hz or 1/t*]"
            )
        object.__setattr__(self, "frequency", f)
        object.__setattr__(self, "phase", _finite("phase", self.phase))

    def parameters(self) -> np.ndarray:
        return np.array([self.amplitude, 2.0 * math.pi * self.frequency, self.phase])

    @staticmethod
    def casadi_expr(t, p):
        import casadi as ca  # here: a compiled run builds no casadi expression

        return p[0] * ca.sin(p[1] * t + p[2])

    def __call__(self, t):
        return self.amplitude * np.sin(2.0 * math.pi * self.frequency * np.asarray(t) + self.phase)

    def scaled(self, time_scale: float, amplitude_scale: float) -> Sine:
        return Sine(self.amplitude / amplitude_scale, self.frequency * time_scale, self.phase)

    def generator(self):
        w = 2.0 * math.pi * self.frequency
        S = np.array([[0.0, w], [-w, 0.0]])
        w0 = np.array([math.sin(self.phase), math.cos(self.phase)])
        return S, w0, np.array([self.amplitude, 0.0])


@dataclass(frozen=True)
class Constant(Signal):
    """u(t) = value (a step at t = 0 when the state starts at rest)."""

    value: float

    kind: ClassVar[str] = "constant"
    n_params: ClassVar[int] = 1

    def __post_init__(self):
        object.__setattr__(self, "value", _finite("value", self.value))

    def parameters(self) -> np.ndarray:
        return np.array([self.value])

    @staticmethod
    def casadi_expr(t, p):
        return p[0] + 0 * t

    def __call__(self, t):
        return np.full(np.shape(t), self.value) if np.ndim(t) else self.value

    def scaled(self, time_scale: float, amplitude_scale: float) -> Constant:
        return Constant(self.value / amplitude_scale)

    def generator(self):
        return np.zeros((1, 1)), np.ones(1), np.array([self.value])


@dataclass(frozen=True)
class FunctionSignal(Signal):
    """A user callable u(t) -> float, sampled on the output grid (linear in between)."""

    fn: Callable

    kind: ClassVar[str] = "function"

    def __post_init__(self):
        if not callable(self.fn):
            raise ParameterError(f"u must be callable or a named signal, got {self.fn!r}")

    def parameters(self) -> np.ndarray:
        return np.zeros(0)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        if t.ndim == 0:
            return float(self.fn(float(t)))
        return np.array([float(self.fn(float(ti))) for ti in t])

    def scaled(self, time_scale: float, amplitude_scale: float) -> FunctionSignal:
        fn = self.fn
        return FunctionSignal(lambda t: fn(time_scale * t) / amplitude_scale)


def sine(amplitude: float, frequency: float, phase: float = 0.0) -> Sine:
    """The test signal u(t) = amplitude · sin(2π frequency t + phase) [m, Hz, rad]."""
    return Sine(amplitude, frequency, phase)


def constant(value: float) -> Constant:
    """A constant input u(t) = value [m]."""
    return Constant(value)


def as_signal(u) -> Signal:
    """A :class:`Signal` from a Signal, a number (constant) or a callable u(t)."""
    if isinstance(u, Signal):
        return u
    if isinstance(u, (int, float, np.floating, np.integer)) and not isinstance(u, bool):
        return Constant(float(u))
    if callable(u):
        return FunctionSignal(u)
    raise ParameterError(
        f"u must be a named signal (sine, constant), a number or a callable u(t), got {u!r}"
    )
