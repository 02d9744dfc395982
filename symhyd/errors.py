"""Errors shared by every layer.

:class:`ParameterError` is the one error the command line turns into a single line and
exit code 2: its message names the parameter (or option) and the allowed range.
"""

from __future__ import annotations

__all__ = ["ParameterError"]


class ParameterError(ValueError):
    """A parameter is outside its allowed range. The message names it and the range."""
