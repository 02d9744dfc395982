"""Errors shared by every layer.

:class:`ParameterError` is the one error the command line turns into a single line and
exit code 2: its message names the parameter (or option) and the allowed range.
"""

from __future__ import annotations

__all__ = ["ParameterError"]


class ParameterError(ValueError):
    """A parameter is outside its allowed range. The message names it and the range.

    The command line prints the message as one line and exits with code 2.

    Examples
    --------
    >>> import symhyd as sh
    >>> try:
    ...     sh.sine(0.01, -1.0)
    ... except sh.ParameterError as exc:
    ...     print("frequency" in str(exc))
    True
    """
