"""Remark 3's scaling design, end to end: Steps 1-3 and Figure 6, with readable output.

Usage::

    python scripts/design_optimization.py              # the paper's case, full (~10 s)
    python scripts/design_optimization.py --quick      # small grid (~5 s)
    python scripts/design_optimization.py --out design-out --json

All options of ``symhyd design`` are accepted (``symhyd design --help``); this script is
a thin wrapper so that the workflow can be run from a checkout without installing.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from symhyd.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(["design", *sys.argv[1:]], prog=Path(__file__).name))
