"""Checking a vector of positive physical parameters (pure Python, shared by every model).

One place for the messages the command line shows: each names the parameter and its
allowed range (finite and > 0, in its unit).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from symhyd.errors import ParameterError

__all__ = ["about", "name_value_pairs", "positive_values"]


def positive_values(
    values: Sequence[float] | Mapping[str, float], names: Sequence[str], units: Mapping[str, str]
) -> tuple[float, ...]:
    """``values`` (a sequence in ``names`` order, or a mapping by name) as positive floats.

    Raises
    ------
    ParameterError
        Unknown or missing names, a wrong count, a non-number, or a value that is not
        finite and > 0; the message names the parameter and its unit.
    """
    names = tuple(names)
    if isinstance(values, Mapping):
        unknown = sorted(set(values) - set(names), key=str)
        if unknown:
            raise ParameterError(f"unknown parameter name(s) {unknown}; expected {list(names)}")
        missing = [n for n in names if n not in values]
        if missing:
            raise ParameterError(f"missing parameter(s) {missing}")
        values = [values[n] for n in names]
    vals = list(values)
    if len(vals) != len(names):
        raise ParameterError(
            f"theta needs exactly {len(names)} values ({', '.join(names)}), got {len(vals)}"
        )
    out = []
    for name, v in zip(names, vals, strict=True):
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ParameterError(f"parameter {name} must be a number, got {v!r}") from None
        if not math.isfinite(f) or f <= 0.0:
            raise ParameterError(
                f"parameter {name} = {v!r} is out of range: it must be finite and > 0 "
                f"[{units[name]}]"
            )
        out.append(f)
    return tuple(out)


def name_value_pairs(text: str | None, option: str, example: str = "NAME=VALUE") -> dict[str, str]:
    """``"A+=8e-4, L=0.1"`` -> ``{"A+": "8e-4", "L": "0.1"}``: the one NAME=VALUE splitter.

    Values stay strings: each caller converts them (numbers, groups, quantities with units)
    and names the option in its own messages. Empty items are skipped.

    Raises
    ------
    ParameterError
        An item without ``=`` or without a name, naming ``option`` and showing ``example``.
    """
    out: dict[str, str] = {}
    for item in (text or "").split(","):
        item = item.strip()
        if not item:
            continue
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ParameterError(f"{option}: {item!r} is not NAME=VALUE (e.g. {example})")
        out[name] = value.strip()
    return out


class about:
    """``with about("--theta"):`` -- a :class:`ParameterError` raised inside that names no
    option gets ``--theta: `` in front, so the command line's one line names it.

    Examples
    --------
    >>> try:
    ...     with about("--theta"):
    ...         raise ParameterError("unknown parameter 'Q'")
    ... except ParameterError as exc:
    ...     print(exc)
    --theta: unknown parameter 'Q'
    """

    def __init__(self, option: str):
        self.option = option

    def __enter__(self) -> None:
        return None

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is not None and issubclass(exc_type, ParameterError) and "--" not in str(exc):
            raise ParameterError(f"{self.option}: {exc}") from None
        return False
