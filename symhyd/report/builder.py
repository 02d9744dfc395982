"""The reproduction report: :class:`ReportBuilder` (Markdown with figures) and its hooks.

:func:`symhyd.report.reproduce.reproduce` (``symhyd reproduce``) fills it. Other parts
of symhyd add sections through hooks: a function ``hook(builder, context)`` registered
with :func:`register_report_hook`; the design section
(:func:`symhyd.paper.design.outputs.add_report_section`) is always added.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from symhyd.paper.design.outputs import add_report_section as add_design_section
from symhyd.report.findings import (  # noqa: F401 - re-exported
    HIGH_FIT,
    NOT_REPRODUCED,
    NOT_TESTABLE,
    PARTLY,
    REPRODUCED,
    UNIFORM_FRACTION,
    Finding,
    evaluate_findings,
    findings_table,
)

__all__ = [
    "HIGH_FIT",
    "UNIFORM_FRACTION",
    "Finding",
    "ReportBuilder",
    "ReproduceContext",
    "evaluate_findings",
    "findings_table",
    "register_report_hook",
    "report_hooks",
]


# --------------------------------------------------------------------------------------
# The report builder and hooks
# --------------------------------------------------------------------------------------
@dataclass
class ReportBuilder:
    """A markdown report assembled section by section.

    Attributes
    ----------
    out_dir : Path
        Where ``report.md`` and the images go; image links are relative to it.
    title : str
        The report's first heading.
    """

    out_dir: Path
    title: str = "symhyd reproduction report"
    _sections: list = field(default_factory=list)

    def section(self, heading: str, *paragraphs: str) -> list[str]:
        """Start a section; returns its list of markdown blocks (append to it)."""
        blocks = [p for p in paragraphs if p]
        self._sections.append((heading, blocks))
        return blocks

    def add_text(self, text: str) -> None:
        """Append a paragraph to the last section."""
        self._current().append(text)

    def add_figure(self, path: str | Path, caption: str) -> None:
        """Append an image (path inside ``out_dir``) with a caption to the last section."""
        rel = Path(path)
        try:
            rel = rel.resolve().relative_to(Path(self.out_dir).resolve())
        except ValueError:
            pass
        self._current().append(f"![{caption}]({rel.as_posix()})\n\n*{caption}*")

    def add_table(self, markdown: str) -> None:
        """Append a markdown table to the last section."""
        self._current().append(markdown)

    def _current(self) -> list[str]:
        if not self._sections:
            self.section("Results")
        return self._sections[-1][1]

    @property
    def headings(self) -> list[str]:
        return [h for h, _ in self._sections]

    def render(self) -> str:
        """The whole report as markdown."""
        out = [f"# {self.title}", ""]
        for heading, blocks in self._sections:
            out += [f"## {heading}", ""]
            for b in blocks:
                out += [b, ""]
        return "\n".join(out)

    def write(self, name: str = "report.md") -> Path:
        """Write the report into ``out_dir``; returns its path."""
        path = Path(self.out_dir) / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.render())
        return path


@dataclass
class ReproduceContext:
    """What a report hook may use.

    Attributes
    ----------
    out_dir : Path
        Output directory.
    quick : bool
        True for ``--quick`` (small grid): hooks should keep their own work short.
    dataset : xarray.Dataset or None
        The nondimensional sweep.
    results : dict
        Everything computed so far (JSON-friendly summaries by section).
    log : callable
        Progress messages.
    """

    out_dir: Path
    quick: bool
    dataset: object = None
    results: dict = field(default_factory=dict)
    log: Callable = print


_HOOKS: list[Callable] = []


def register_report_hook(hook: Callable) -> Callable:
    """Register ``hook(builder, context)`` to append sections to the reproduction report.

    Returns ``hook``, so it works as a decorator. Hooks run in registration order, after
    the built-in sections, followed by ``symhyd.paper.design.outputs.add_report_section``.
    """
    if hook not in _HOOKS:
        _HOOKS.append(hook)
    return hook


def report_hooks() -> list[Callable]:
    """Registered hooks, then the design section (:func:`symhyd.paper.design.outputs.add_report_section`)."""
    hooks = list(_HOOKS)
    if add_design_section not in hooks:
        hooks.append(add_design_section)
    return hooks
