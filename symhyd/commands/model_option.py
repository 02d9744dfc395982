"""The ``--model`` option of every command: a library name or a model in the user's file.

``--model cylinder-spring-load`` names a library model (``symhyd models``);
``--model my_model.py:duffing`` names a model, a card, or a function returning either, in
the user's file (:func:`symhyd.models.card.load_model`). The text is checked when the
command line is read, so a bad file or name is one line and exit 2 before any work.
"""

from __future__ import annotations

import argparse

__all__ = ["MODEL_HELP", "add_model_option", "group_values", "model_spec"]

#: What ``--model`` accepts, for every command's help.
MODEL_HELP = "a library model (symhyd models) or FILE.py:NAME (a model or card in your file)"


def model_spec(text: str) -> str:
    """argparse ``type=`` of ``--model``: the text, once it names a model that loads.

    Parameters
    ----------
    text : str
        A registered name or ``FILE.py:NAME``.

    Returns
    -------
    str
        ``text`` unchanged (commands resolve it with :func:`symhyd.models.get_card`).

    Raises
    ------
    argparse.ArgumentTypeError
        An unknown name, or a file that does not give a model (one line).
    """
    from symhyd.errors import ParameterError
    from symhyd.models import get_card, names
    from symhyd.models.card import is_file_spec

    if not is_file_spec(text):
        if text not in names():
            raise argparse.ArgumentTypeError(
                f"unknown model {text!r}: allowed {list(names())} or FILE.py:NAME"
            )
        return text
    try:
        get_card(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix(f"--model {text!r}: ")) from None
    return text


def add_model_option(
    parser: argparse.ArgumentParser, *, default: str | None = None, what: str = ""
) -> None:
    """Add ``--model`` (checked by :func:`model_spec`) to a command's parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    default : str, optional
        The command's default (None: the library's default model, the paper's cylinder).
    what : str
        What the command does with it, appended to the help.
    """
    parser.add_argument(
        "--model",
        metavar="NAME|FILE.py:NAME",
        type=model_spec,
        default=default,
        help=f"{MODEL_HELP}; default: the paper's cylinder" + (f"; {what}" if what else ""),
    )


def group_values(text: str | None, option: str = "--group") -> dict[str, float]:
    """``--group c=0.1,K=2`` as ``{"c": 0.1, "K": 2.0}`` (group names as the user wrote
    them; the card resolves them).

    Raises
    ------
    ParameterError
        A pair that is not NAME=VALUE, a name given twice, or a value that is not a number
        (one line naming ``option``).

    Examples
    --------
    >>> group_values("c=0.1,K=2")
    {'c': 0.1, 'K': 2.0}
    """
    from symhyd.errors import ParameterError
    from symhyd.validation import name_value_pairs

    out = {}
    for name, value in name_value_pairs(text, option, "c=0.1").items():
        try:
            out[name] = float(value)
        except ValueError:
            raise ParameterError(f"{option} {name} must be a number, got {value!r}") from None
    return out
