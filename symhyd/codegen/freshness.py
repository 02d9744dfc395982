"""``symhyd codegen --check``: is ``generated/`` what the current model generates?"""

from __future__ import annotations

import tempfile
from pathlib import Path

from symhyd.codegen.files import write_generated

__all__ = ["stale_files"]


def stale_files(out_dir: Path, model=None) -> dict[str, str]:
    """Regenerate into a temporary folder and compare with ``out_dir`` byte by byte.

    Parameters
    ----------
    out_dir : Path
        The folder to check (normally ``generated/``).
    model : PortHamiltonianModel, str or None
        The model (default: the library cylinder).

    Returns
    -------
    dict of str to str
        Stale file name -> reason (``"missing"`` or ``"differs"``); empty if fresh.
        Files in ``out_dir`` that the generator does not write (build products,
        ``__pycache__``) are ignored.
    """
    out_dir = Path(out_dir)
    stale = {}
    with tempfile.TemporaryDirectory(prefix="symhyd-codegen-check-") as tmp:
        names = write_generated(Path(tmp), model)
        for name in names:
            fresh = (Path(tmp) / name).read_bytes()
            old = out_dir / name
            if not old.is_file():
                stale[name] = "missing"
            elif old.read_bytes() != fresh:
                stale[name] = "differs"
    return stale
