"""What ``--model`` text names, read without importing sympy (``symhyd point`` starts light)."""

from __future__ import annotations

__all__ = ["is_file_spec"]


def is_file_spec(text: str) -> bool:
    """Whether ``--model`` text names a user's file (``FILE.py`` or ``FILE.py:NAME``).

    Examples
    --------
    >>> is_file_spec("my_model.py:duffing"), is_file_spec("cylinder")
    (True, False)
    """
    head = text.rsplit(":", 1)[0] if ":" in text else text
    return head.endswith(".py")
