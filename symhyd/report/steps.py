"""The steps of ``symhyd reproduce``, written once: its ``--help`` and its log number them."""

from __future__ import annotations

#: (short log label, --help description) of each step, in order.
REPRODUCE_STEPS: tuple[tuple[str, str], ...] = (
    ("scalings", "derive and check the scalings (Proposition 1, Examples 1 and 2, fewest groups)"),
    ("Theorem 1", "verify Theorem 1 numerically (original vs nondimensional simulation)"),
    ("sweep", "run the sweep of Section IV in the proposed and the original representation"),
    (
        "Figures 3-5",
        "draw Figures 3-5 (PNG, PDF) and an interactive 3-D view (HTML), on worker "
        "processes while steps 5 and 6 run",
    ),
    (
        "findings and Table I",
        "set the statements of Section IV-C beside what was measured, and write Table I",
    ),
    ("report", "write report.md, with the scaling design of Remark 3 (Figure 6)"),
)


def step_label(number: int) -> str:
    """``"[k/N] label"`` for step ``number`` (1-based), as the log prints it."""
    return f"[{number}/{len(REPRODUCE_STEPS)}] {REPRODUCE_STEPS[number - 1][0]}"


def steps_help() -> str:
    """The numbered list of steps, as ``--help`` prints it."""
    return "\n".join(f"  {k}. {text};" for k, (_, text) in enumerate(REPRODUCE_STEPS, 1))[:-1] + "."
