"""The reproduction report: the paper's claims beside what was measured, one by one.

:func:`reproduce` is what ``symhyd reproduce`` runs: it derives and checks the scalings
(:mod:`symhyd.symbolic.scaling`), verifies Theorem 1 numerically, runs the sweep (paper grid, or
the small grid with ``quick``) in both representations, draws Figures 3-5, writes Table I
and a ``report.md`` with the images into the output directory.

The verdicts on Section IV-C are computed from the sweep dataset by
:func:`evaluate_findings`; nothing is hard-coded. "High" FIT means FIT >=
:data:`HIGH_FIT` percent, and "uniformly" means at least :data:`UNIFORM_FRACTION` of the
points where the numerical existence is achieved. A FIT statement is *reproduced* when
it holds in that absolute sense, *partly reproduced* when only the paper's ordering holds
(the force FIT beats the pressure FITs at >= 3/4 of the frequencies; f* = 0.02 has the
best median pressure FIT among f* <= 0.5; the displacement FIT is higher for A* >= 0.9 at
every frequency), and *not reproduced* otherwise. Each measured cell also names the
slices (P*, D*, A*) where high FIT is rarest, i.e. where a statement fails.

Other parts of symhyd add sections through hooks: a function ``hook(builder, context)``
registered with :func:`register_report_hook`, or a function ``add_report_section(builder,
context)`` in :mod:`symhyd.design.workflow` (picked up automatically), appends to the
:class:`ReportBuilder`.
"""

from __future__ import annotations

import importlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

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
    "reproduce",
    "verify_theorem1",
]

#: FIT [%] at or above which the paper's "lower nonlinearity" (high linearity) is counted.
HIGH_FIT = 80.0
#: Fraction of the existing points that must be high for "uniformly" high.
UNIFORM_FRACTION = 0.9

REPRODUCED, PARTLY, NOT_REPRODUCED, NOT_TESTABLE = (
    "reproduced",
    "partly reproduced",
    "not reproduced",
    "not testable on this grid",
)


# --------------------------------------------------------------------------------------
# Findings of Section IV-C
# --------------------------------------------------------------------------------------
@dataclass
class Finding:
    """One statement of the paper with its measured counterpart.

    Attributes
    ----------
    key : str
        Short identifier.
    statement : str
        What the paper says (Section IV-C), paraphrased closely.
    measured : str
        What the dataset shows, in numbers.
    verdict : str
        ``"reproduced"``, ``"partly reproduced"``, ``"not reproduced"`` or
        ``"not testable on this grid"``.
    details : dict
        The numbers behind the verdict (JSON-friendly).
    """

    key: str
    statement: str
    measured: str
    verdict: str
    details: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {
            "key": self.key,
            "statement": self.statement,
            "measured": self.measured,
            "verdict": self.verdict,
            "details": self.details,
        }


def _near(values, target, rel=0.02):
    values = np.asarray(values, dtype=float)
    i = int(np.argmin(np.abs(values - target)))
    ok = abs(values[i] - target) <= rel * max(abs(target), 1e-12)
    return i, ok


def _freq_label(f) -> str:
    return f"{float(f):g}"


def _frac(mask) -> float:
    mask = np.asarray(mask, dtype=bool)
    return float(mask.mean()) if mask.size else math.nan


def _finding_no_existence_small_Astar(ds, key="A_le_0.5", note="") -> Finding:
    stmt = "No numerical existence for A* <= 0.5, at every frequency f*." + note
    sel = ds["exists"].where(ds["Astar"] <= 0.5 + 1e-9, drop=True)
    if sel.size == 0:
        return Finding(key, stmt, "the grid has no A* <= 0.5", NOT_TESTABLE)
    per_f = {_freq_label(f): int(sel.sel(freq=f).sum()) for f in sel["freq"].values}
    n_per_f = int(sel.isel(freq=0).size)
    total = int(sum(per_f.values()))
    verdict = REPRODUCED if total == 0 else (PARTLY if total < 0.1 * sel.size else NOT_REPRODUCED)
    measured = (
        f"existence at {total} of {int(sel.size)} (point, f*) pairs with A* <= 0.5; "
        + ", ".join(f"f*={f}: {n}/{n_per_f}" for f, n in per_f.items())
    )
    bnd = ds.attrs.get("boundary_convention")
    return Finding(
        key,
        stmt,
        measured + (f" (boundary convention: {bnd})" if bnd else ""),
        verdict,
        {"existing_per_freq": per_f, "points_per_freq": n_per_f, "boundary": bnd},
    )


def _finding_low_freq_large_P(ds) -> Finding:
    stmt = "At the low frequency f* <= 0.001 there is no numerical existence for P* >= 0.07."
    low = ds["freq"].values[ds["freq"].values <= 0.001 + 1e-12]
    if low.size == 0 or ds["Pstar"].values.max() < 0.0699:
        return Finding(
            "lowf_largeP", stmt, "the grid has no f* <= 0.001 or no P* >= 0.07", NOT_TESTABLE
        )
    sel = ds["exists"].sel(freq=low).where(ds["Pstar"] >= 0.0699, drop=True)
    n, total = int(sel.sum()), int(sel.size)
    # The mechanism the paper gives: P* scales the gain, so existence falls as P* grows.
    by_p = {
        f"{p:g}": _frac(ds["exists"].sel(freq=low[0], Pstar=p).values) for p in ds["Pstar"].values
    }
    verdict = REPRODUCED if n == 0 else (PARTLY if n <= 0.1 * total else NOT_REPRODUCED)
    measured = (
        f"existence at {n} of {total} points with P* >= 0.07 at f* = {_freq_label(low[0])}; "
        "existence fraction by P* at that f*: "
        + ", ".join(f"{p}: {100 * v:.0f} %" for p, v in by_p.items())
    )
    return Finding(
        "lowf_largeP",
        stmt,
        measured,
        verdict,
        {"existing": n, "points": total, "fraction_by_Pstar": by_p},
    )


def _high_fraction_per_freq(ds, var, mask=None) -> dict:
    out = {}
    for f in ds["freq"].values:
        ex = ds["exists"].sel(freq=f).values
        fit = ds[var].sel(freq=f).values
        m = ex if mask is None else ex & mask
        vals = fit[m]
        out[_freq_label(f)] = {
            "existing": int(m.sum()),
            "high_fraction": _frac(vals >= HIGH_FIT) if vals.size else math.nan,
            "median": float(np.median(vals)) if vals.size else math.nan,
        }
    return out


def _fmt_pf(per_f: dict) -> str:
    # "f*: share of existing points with high FIT (median FIT)", compact for a table cell.
    parts = []
    for f, d in per_f.items():
        if d["existing"] == 0:
            parts.append(f"{f}: no existence")
        else:
            parts.append(f"{f}: {100 * d['high_fraction']:.0f} % ({d['median']:.0f})")
    return "; ".join(parts)


def _uniform_verdict(fracs: Sequence[float]) -> str:
    fracs = [f for f in fracs if np.isfinite(f)]
    if not fracs:
        return NOT_TESTABLE
    good = sum(f >= UNIFORM_FRACTION for f in fracs)
    if good == len(fracs):
        return REPRODUCED
    return PARTLY if good >= len(fracs) / 2 else NOT_REPRODUCED


def _lowest_slices(ds, var, mask=None) -> tuple[str, dict]:
    """Where high FIT is rarest: per axis, the slice with the lowest share of high FIT."""
    ex = ds["exists"]
    if mask is not None:
        ex = ex & ds["Astar"].isin(ds["Astar"].values[mask])
    hi = (ds[var] >= HIGH_FIT) & ex
    parts, details = [], {}
    for axis, sym in (("Pstar", "P*"), ("Dstar", "D*"), ("Astar", "A*")):
        others = [a for a in ("Dstar", "Astar", "Pstar", "freq") if a != axis]
        n = ex.sum(others).values
        share = np.where(n > 0, hi.sum(others).values / np.maximum(n, 1), np.nan)
        details[axis] = {
            f"{v:g}": (None if np.isnan(x) else float(x))
            for v, x in zip(ds[axis].values, share, strict=True)
        }
        if np.all(np.isnan(share)):
            continue
        i = int(np.nanargmin(share))
        j = int(np.nanargmax(share))
        parts.append(
            f"{sym} = {ds[axis].values[i]:g}: {100 * share[i]:.0f} % (best {sym} = {ds[axis].values[j]:g}: "
            f"{100 * share[j]:.0f} %)"
        )
    return "; ".join(parts), details


def _medians(ds, var, mask=None) -> dict:
    return {f: d["median"] for f, d in _high_fraction_per_freq(ds, var, mask).items()}


def _finding_force_high(ds) -> Finding:
    stmt = (
        "The driving-force FIT is high (lower nonlinearity) at every frequency, uniformly in "
        "D*A*P* space; the force is roughly approximated even where the pressures are not."
    )
    per_f = _high_fraction_per_freq(ds, "fit_force")
    verdict = _uniform_verdict([d["high_fraction"] for d in per_f.values()])
    # Trend reading (partly reproduced): at >= 3/4 of the frequencies the median force FIT
    # beats both median pressure FITs.
    mf = _medians(ds, "fit_force")
    mp = {k: _medians(ds, f"fit_{k}") for k in ("p_plus", "p_minus")}
    beats = {
        f: bool(mf[f] > max(mp["p_plus"][f], mp["p_minus"][f])) for f in mf if np.isfinite(mf[f])
    }
    where, by_axis = _lowest_slices(ds, "fit_force")
    if verdict != REPRODUCED and beats and sum(beats.values()) >= 0.75 * len(beats):
        verdict = PARTLY
    measured = (
        f"share of existing points with FIT(f*) >= {HIGH_FIT:g} % (median FIT) per f*: {_fmt_pf(per_f)}. "
        f"Lowest share by slice: {where}. Median force FIT above both pressure medians at "
        f"{sum(beats.values())} of {len(beats)} frequencies"
    )
    return Finding(
        "force_uniform",
        stmt,
        measured,
        verdict,
        {"per_freq": per_f, "by_axis": by_axis, "beats_pressure": beats},
    )


def _finding_pressure_002(ds) -> Finding:
    stmt = (
        "The pressure FITs (p+*, p-*) are high around f* = 0.02, uniformly in D*A*P* space; "
        "at other frequencies they can be low."
    )
    i, ok = _near(ds["freq"].values, 0.02)
    if not ok:
        return Finding("pressure_0.02", stmt, "the grid has no f* = 0.02", NOT_TESTABLE)
    f02 = _freq_label(ds["freq"].values[i])
    per = {k: _high_fraction_per_freq(ds, f"fit_{k}") for k in ("p_plus", "p_minus")}
    both = [per["p_plus"][f02]["high_fraction"], per["p_minus"][f02]["high_fraction"]]
    # Trend reading: f* = 0.02 has the best median pressure FIT among f* <= 0.5 (at f* = 10
    # the paper itself notes that the pressure changes are small).
    best = {}
    for k, v in per.items():
        cand = {
            f: d["median"] for f, d in v.items() if float(f) <= 0.5 and np.isfinite(d["median"])
        }
        best[k] = max(cand, key=cand.get) if cand else None
    if any(not np.isfinite(b) for b in both):
        verdict = NOT_TESTABLE
    elif all(b >= UNIFORM_FRACTION for b in both):
        verdict = REPRODUCED
    elif all(best[k] == f02 for k in best):
        verdict = PARTLY
    else:
        verdict = NOT_REPRODUCED
    where = "; ".join(
        f"{k}: {_lowest_slices(ds.sel(freq=[ds['freq'].values[i]]), f'fit_{k}')[0]}" for k in per
    )
    measured = (
        f"at f* = {f02}: FIT(p+*) high at {100 * both[0]:.0f} %, FIT(p-*) high at {100 * both[1]:.0f} % "
        f"of existing points; best median among f* <= 0.5: p+* at f* = {best['p_plus']}, p-* at "
        f"f* = {best['p_minus']}. Share high (median) per f*, p+*: {_fmt_pf(per['p_plus'])}. "
        f"p-*: {_fmt_pf(per['p_minus'])}. Lowest share at f* = {f02} by slice: {where}"
    )
    return Finding("pressure_0.02", stmt, measured, verdict, {"per_freq": per, "best_freq": best})


def _finding_displacement_A09(ds) -> Finding:
    stmt = "The displacement FIT is high at every frequency when 0.9 <= A* <= 1.0 (not uniform elsewhere)."
    A = ds["Astar"].values
    if A.max() < 0.9 - 1e-9 or A.min() >= 0.9 - 1e-9:
        return Finding("s_A_ge_0.9", stmt, "the grid needs A* >= 0.9 and A* < 0.9", NOT_TESTABLE)
    sel = A >= 0.9 - 1e-9
    mask = np.broadcast_to(sel[None, :, None], (ds.sizes["Dstar"], A.size, ds.sizes["Pstar"]))
    per_hi = _high_fraction_per_freq(ds, "fit_s", mask)
    per_lo = _high_fraction_per_freq(ds, "fit_s", ~mask)
    verdict = _uniform_verdict([d["high_fraction"] for d in per_hi.values()])
    # Trend reading: A* >= 0.9 has the clearly higher displacement FIT at every frequency.
    higher = {
        f: bool(per_hi[f]["median"] > per_lo[f]["median"])
        for f in per_hi
        if np.isfinite(per_hi[f]["median"]) and np.isfinite(per_lo[f]["median"])
    }
    if verdict != REPRODUCED and higher and all(higher.values()):
        verdict = PARTLY
    where, by_axis = _lowest_slices(ds, "fit_s", sel)
    measured = (
        f"share with FIT(s*) >= {HIGH_FIT:g} % (median) per f*, A* >= 0.9: {_fmt_pf(per_hi)}. "
        f"For comparison, A* < 0.9: {_fmt_pf(per_lo)}. Median higher for A* >= 0.9 at "
        f"{sum(higher.values())} of {len(higher)} frequencies. Lowest share within A* >= 0.9 "
        f"by slice: {where}"
    )
    return Finding(
        "s_A_ge_0.9",
        stmt,
        measured,
        verdict,
        {"A_ge_0.9": per_hi, "A_lt_0.9": per_lo, "by_axis": by_axis, "higher": higher},
    )


def _case_record(ds, case, freq, point_function):
    D, A, P = case
    idx = [
        _near(ds[a].values, v)
        for a, v in (("Dstar", D), ("Astar", A), ("Pstar", P), ("freq", freq))
    ]
    if all(ok for _, ok in idx):
        pt = ds.isel(Dstar=idx[0][0], Astar=idx[1][0], Pstar=idx[2][0], freq=idx[3][0])
        te = float(pt["escape_time"])
        where = "sweep point (D*, A*, P*) = " + ", ".join(
            f"{float(pt[a]):g}" for a in ("Dstar", "Astar", "Pstar")
        )
        return (
            bool(pt["exists"]),
            (te if np.isfinite(te) else None),
            str(pt["escape_reason"].values),
            where,
        )
    if point_function is None:
        return None
    r = point_function(D, A, P, freq)
    reason = getattr(r, "escape_reason", None) or ""
    return bool(r.exists), r.escape_time, reason, "separate run (not on the grid)"


def _finding_case_escape(
    ds, key, case_name, case, freq, reason, bound, face, point_function
) -> Finding:
    stmt = f"{case_name} {case} at f* = {freq:g} leaves Omega through {face} at t* <= {bound:g}."
    rec = _case_record(ds, case, freq, point_function)
    if rec is None:
        return Finding(key, stmt, "the case is not on the grid", NOT_TESTABLE)
    exists, te, why, where = rec
    if exists or te is None:
        measured = f"no escape within the test period ({where})"
        verdict = NOT_REPRODUCED
    else:
        measured = f"escape at t* = {te:.4g} through {why} ({where})"
        verdict = (
            REPRODUCED
            if (why == reason and te <= bound)
            else (PARTLY if why == reason or te <= bound else NOT_REPRODUCED)
        )
    return Finding(
        key, stmt, measured, verdict, {"escape_time": te, "escape_reason": why, "source": where}
    )


def evaluate_findings(
    ds, point_function: Callable | None = None, ds_open_boundary=None
) -> list[Finding]:
    """Measure the paper's statements of Section IV-C on a sweep dataset.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep (:func:`symhyd.experiment.sweep.run_sweep`).
    point_function : callable, optional
        ``f(D*, A*, P*, f*)`` returning a PointResult, used for CASE-a when its point is
        not on the grid (default: none, the statement is then "not testable").
    ds_open_boundary : xarray.Dataset, optional
        A sweep (e.g. the A* = 0.5 slice) with the open boundary convention, where a start
        on the face p-* = P* counts as outside (READING-NOTES §3). Adds finding 1b: the
        A* <= 0.5 statement under that convention.

    Returns
    -------
    list of Finding
        In the paper's order: no existence for A* <= 0.5; none at f* <= 0.001 for
        P* >= 0.07; force FIT uniformly high; pressure FIT high around f* = 0.02;
        displacement FIT high for A* >= 0.9; CASE-a escapes s* -> +1/2 at t* <= 450 at
        f* = 0.001; CASE-a escapes p-* -> P* at t* <= 6.5 at f* = 0.3.
    """
    from symhyd.report.figures import CASES

    case_a = CASES["CASE-a"]
    extra = []
    if ds_open_boundary is not None:
        extra.append(
            _finding_no_existence_small_Astar(
                ds_open_boundary,
                "A_le_0.5_open",
                " (1b: the same, with the open boundary convention: the start p-*(0) = "
                "P*/(2A*) = P* on the face counts as outside)",
            )
        )
    return [
        _finding_no_existence_small_Astar(ds),
        *extra,
        _finding_low_freq_large_P(ds),
        _finding_force_high(ds),
        _finding_pressure_002(ds),
        _finding_displacement_A09(ds),
        _finding_case_escape(
            ds,
            "case_a_0.001",
            "CASE-a",
            case_a,
            0.001,
            "s_upper",
            450.0,
            "s* -> +1/2",
            point_function,
        ),
        _finding_case_escape(
            ds,
            "case_a_0.3",
            "CASE-a",
            case_a,
            0.3,
            "p_minus_high",
            6.5,
            "p-* -> P*",
            point_function,
        ),
    ]


def findings_table(findings: Sequence[Finding]) -> str:
    """The findings as a markdown table: statement | measured | verdict."""
    lines = ["| # | Paper (Section IV-C) | Measured | Verdict |", "|---:|---|---|---|"]
    for i, f in enumerate(findings, 1):
        cell = f.measured.replace("|", "/")
        lines.append(f"| {i} | {f.statement} | {cell} | **{f.verdict}** |")
    return "\n".join(lines)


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
    the built-in sections, followed by ``symhyd.design.workflow.add_report_section`` if it exists.
    """
    if hook not in _HOOKS:
        _HOOKS.append(hook)
    return hook


def report_hooks() -> list[Callable]:
    """Registered hooks plus the optional ones found in symhyd.design.workflow."""
    hooks = list(_HOOKS)
    try:
        design = importlib.import_module("symhyd.design.workflow")
    except ModuleNotFoundError as exc:
        if exc.name != "symhyd.design.workflow":
            raise
        design = None
    fn = getattr(design, "add_report_section", None)
    if callable(fn) and fn not in hooks:
        hooks.append(fn)
    return hooks


# --------------------------------------------------------------------------------------
# symhyd reproduce
# --------------------------------------------------------------------------------------
def _scaling_section(builder: ReportBuilder, ctx: ReproduceContext) -> None:
    from symhyd.models.hydraulic_cylinder import paper
    from symhyd.symbolic import groups

    t0 = time.perf_counter()
    prop1 = paper.proposition1()
    check1 = prop1.check()
    ex1 = paper.example1().check()
    ex2 = paper.example2()
    check2 = ex2.check()
    rank = groups.minimum_group_count(paper.cylinder())
    unity = groups.enumerate_unity_sets(paper.cylinder(), 5)
    admitting = [u for u in unity if u.admits]
    elapsed = time.perf_counter() - t0
    ok = check1.preserved and not ex1.preserved and check2.preserved and rank.min_groups == 3
    ctx.results["scalings"] = {
        "proposition1": prop1.as_dict(),
        "proposition1_preserved": check1.preserved,
        "example1": ex1.as_dict(),
        "example2_preserved": check2.preserved,
        "min_groups": rank.min_groups,
        "unity_sets_admitting": [list(u.unity) for u in admitting],
        "unity_sets_total": len(unity),
        "ok": ok,
        "elapsed_s": elapsed,
    }
    sec = builder.section("Scalings: Proposition 1, Examples 1 and 2, Theorem 1 (symbolic)")
    g = prop1.groups
    sec.append(
        "Derived by `symhyd.symbolic.scaling` from the unity set {M, A+, L, b, C} (not typed in), "
        f"then checked term by term ({elapsed:.1f} s):"
    )
    rows = [
        "| quantity | derived | paper | verdict |",
        "|---|---|---|---|",
        f"| T_s | `{prop1.T}` | sqrt(ML/(bA+)) | derived |",
        f"| X_s | `{', '.join(map(str, prop1.X))}` | diag(L, sqrt(MLbA+), b, b) | derived |",
        f"| U_s | `{prop1.U[0]}` | sqrt(A+^3 L/M)/C | derived |",
        f"| groups | `{', '.join(f'{k} = {v}' for k, v in g.items())}` | D sqrt(L/(MbA+)), A-/A+, P/b | derived |",
        f"| Proposition 1 preserves the structure | {check1.preserved} | yes (Theorem 1) | "
        f"**{REPRODUCED if check1.preserved else NOT_REPRODUCED}** |",
        f"| Example 1 preserves the structure | {ex1.preserved} (breaks in the {ex1.failing_equation}) | "
        f"no, third equation of (1) | **{REPRODUCED if not ex1.preserved else NOT_REPRODUCED}** |",
        f"| Example 2 preserves the structure | {check2.preserved}, groups {', '.join(ex2.groups)} | "
        f"yes, 4 groups | **{REPRODUCED if check2.preserved and len(ex2.groups) == 4 else NOT_REPRODUCED}** |",
        f"| fewest groups of any diagonal scaling | {rank.min_groups} | 3 (D*, A*, P*) | "
        f"**{REPRODUCED if rank.min_groups == 3 else NOT_REPRODUCED}** |",
        f"| unity sets of 5 parameters admitting a preserving scaling | {len(admitting)} of {len(unity)} | "
        "- | measured |",
    ]
    sec.append("\n".join(rows))


THEOREM1_TOLERANCE = 1e-6


def verify_theorem1(thetas=None, freq: float = 0.02, periods: float = 2.0, seed: int = 4) -> dict:
    """Theorem 1 in numbers: the original simulation, scaled, equals the nondimensional one.

    For each θ, the one simulator (:func:`symhyd.numeric.simulation.simulate`) runs the original
    representation (1)(2) at θ from x(0) with u(t) = U_s u*(t/T_s), and the nondimensional
    representation at θ_special(θ*) from X_s⁻¹x(0) with u*; X_s⁻¹x(T_s t*) is compared
    with x*(t*) on the same t* grid.

    Parameters
    ----------
    thetas : sequence of (name, θ), optional
        Default: Figure 2's θ and two random θ (log-uniform factors in [1/2, 2] on
        Figure 2's values, A- <= A+), seeded.
    freq : float
        Test frequency f* of the input A_u* sin(2π f* t*).
    periods : float
        Simulated input periods.

    Returns
    -------
    dict
        ``cases``: per θ the groups, ``max_rel_error`` per state (max |difference| over
        the state's max |value|) and ``ok``; ``tolerance``; ``ok``.
    """
    from symhyd.experiment.point import test_setup
    from symhyd.models import get
    from symhyd.models.hydraulic_cylinder.paper import numeric_scales
    from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA
    from symhyd.numeric.simulation import simulate

    if thetas is None:
        rng = np.random.default_rng(seed)
        thetas = [("Figure 2", FIGURE2_THETA)]
        for i in range(2):
            th = np.asarray(FIGURE2_THETA) * np.exp(rng.uniform(np.log(0.5), np.log(2.0), 8))
            th[4] = min(th[4], th[3])
            thetas.append((f"random θ #{i + 1}", tuple(float(v) for v in th)))
    cases = []
    for name, th in thetas:
        sc = numeric_scales(th)
        groups = (sc["Dstar"], sc["Astar"], sc["Pstar"])
        runs = {}
        for rep in ("original", "nondimensional"):
            st = test_setup(*groups, freq, periods=periods, representation=rep, base_theta=th)
            sim = simulate(get("cylinder"), st["theta"], st["x0"], st["u"], st["t"])
            runs[rep] = (sim, st)
        (so, sto), (sn, _) = runs["original"], runs["nondimensional"]
        n = min(len(so.t), len(sn.t))
        x_scaled = so.x[:n] / np.asarray(sto["X_s"])
        x_star = sn.x[:n]
        err = np.max(np.abs(x_scaled - x_star), axis=0) / np.maximum(
            np.max(np.abs(x_star), axis=0), 1e-300
        )
        ok = bool(np.all(err <= THEOREM1_TOLERANCE)) and so.status == sn.status
        cases.append(
            {
                "name": name,
                "theta": list(th),
                "groups": list(groups),
                "max_rel_error": [float(e) for e in err],
                "status": [so.status, sn.status],
                "ok": ok,
            }
        )
    return {
        "cases": cases,
        "tolerance": THEOREM1_TOLERANCE,
        "freq": freq,
        "ok": all(c["ok"] for c in cases),
    }


def _theorem1_section(builder: ReportBuilder, ctx: ReproduceContext) -> None:
    sec = builder.section("Theorem 1 in numbers")
    res = verify_theorem1()
    ctx.results["theorem1"] = res
    sec.append(
        "The one simulator of the original representation (1)(2) run at θ, and run at "
        "θ_special(θ*) = (1, D*, 1, 1, A*, 1, 1, P*) with the scaled initial state and input "
        f"(f* = {res['freq']:g}); X_s⁻¹x(T_s t*) compared with x*(t*) on the same grid."
    )
    lines = [
        "| θ | (D*, A*, P*) | max relative error per state (s, v, p+, p-) | tolerance | verdict |",
        "|---|---|---|---|---|",
    ]
    for case in res["cases"]:
        errs = ", ".join(f"{e:.1e}" for e in case["max_rel_error"])
        grp = ", ".join(f"{g:.4g}" for g in case["groups"])
        verdict = REPRODUCED if case["ok"] else NOT_REPRODUCED
        lines.append(
            f"| {case['name']} | ({grp}) | {errs} | {res['tolerance']:.0e} | **{verdict}** |"
        )
    sec.append("\n".join(lines))


def _sweep_summary_table(ds) -> str:
    lines = [
        "| f* | existence | median FIT p+* | median FIT p-* | median FIT f* | median FIT s* | "
        "sim time [s] | mean RHS evals |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    n = ds.sizes["Dstar"] * ds.sizes["Astar"] * ds.sizes["Pstar"]
    for f in ds["freq"].values:
        sel = ds.sel(freq=f)
        ex = sel["exists"].values
        meds = []
        for var in ("fit_p_plus", "fit_p_minus", "fit_force", "fit_s"):
            v = sel[var].values[ex]
            v = v[np.isfinite(v)]
            meds.append(f"{np.median(v):.1f}" if v.size else "-")
        rhs = sel["rhs_evals"].values
        rhs = rhs[rhs >= 0]
        lines.append(
            f"| {f:g} | {int(ex.sum())}/{n} | "
            + " | ".join(meds)
            + f" | {float(sel['wall_time'].sum()):.2f} | {rhs.mean() if rhs.size else float('nan'):.0f} |"
        )
    return "\n".join(lines)


def _conventions_text(ds) -> str:
    a = ds.attrs
    return (
        f"- Initial state: {a.get('initial_state_convention')} (READING-NOTES §1).\n"
        f"- Boundary convention of Ω: `{a.get('boundary_convention')}` (READING-NOTES §3).\n"
        f"- Input u*(t*) = A_u* sin(2π f* t*), A_u* = {a.get('amplitude_Au_star')}, test period "
        f"{a.get('test_periods')}/f*.\n"
        f"- Tolerances: rtol = {a.get('rtol')}, atol = {a.get('atol')}.\n"
        f"- FIT: high means FIT >= {HIGH_FIT:g} %; uniformly means at least "
        f"{100 * UNIFORM_FRACTION:.0f} % of the points with existence; Figure 3 clips FIT at "
        "-100 % (colorless: no existence)."
    )


def reproduce(
    out_dir: str | Path = "symhyd-output",
    *,
    quick: bool = False,
    workers: int | None = None,
    progress: bool = True,
    resume: bool = True,
    original: bool = True,
    log: Callable = print,
) -> Path:
    """Reproduce Section IV: scalings, Theorem 1, the sweep, Figures 3-5, Table I, report.

    Parameters
    ----------
    out_dir : path
        Output directory (created): ``report.md``, ``findings.json``, ``summary.json``,
        ``results.nc``, ``results-original.nc``, ``table1.{json,md}``, and
        ``figures/`` (PNG, PDF, HTML).
    quick : bool
        Use the 3 x 3 x 3 small grid (216 simulations per representation) instead of the
        paper's 11 x 11 x 11 (10,648).
    workers : int, optional
        Local worker processes for the sweep (default: all cores).
    progress : bool
        Progress bars.
    resume : bool
        Reuse the sweep results already in ``out_dir`` (same settings).
    original : bool
        Also sweep in the original representation (Table I and the equality check).
    log : callable
        Progress messages.

    Returns
    -------
    Path
        The written ``report.md``.
    """
    from symhyd._version import __version__
    from symhyd.experiment.grid import SweepGrid, paper_grid, small_grid
    from symhyd.experiment.sweep import (
        SweepSettings,
        compare_representations,
        format_table_one,
        recheck_mismatches,
        run_sweep,
        table_one,
        write_table_one,
    )
    from symhyd.report.figures import CASES, case_responses, write_figures

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fig_dir = out_dir / "figures"
    t_start = time.perf_counter()
    ctx = ReproduceContext(out_dir=out_dir, quick=quick, log=log)
    grid = small_grid() if quick else paper_grid()
    builder = ReportBuilder(out_dir, "symhyd: reproduction of the paper's Sections III-IV")
    builder.section(
        "Run",
        f"symhyd {__version__}, `symhyd reproduce{' --quick' if quick else ''}`, "
        f"{time.strftime('%Y-%m-%d %H:%M')}. Grid: {grid.describe()}."
        + (
            " Quick mode: the small grid only; run without --quick for the paper's grid."
            if quick
            else ""
        ),
    )

    log("[1/6] scalings (symbolic) ...")
    _scaling_section(builder, ctx)
    log("[2/6] Theorem 1 (numerical) ...")
    _theorem1_section(builder, ctx)

    def sweep(g, settings, name):
        return run_sweep(
            g, settings, out=out_dir / name, workers=workers, progress=progress, resume=resume
        )

    log(f"[3/6] sweep: {grid.describe()}")
    ds = sweep(grid, SweepSettings(), "results.nc")
    ctx.dataset = ds
    ds_orig = None
    if original:
        log("       the same sweep in the original representation (Table I) ...")
        ds_orig = sweep(grid, SweepSettings(representation="original"), "results-original.nc")
    # READING-NOTES §3: on A* = 0.5 the start p-*(0) = P* lies on the face of Omega; the
    # paper's "no existence for A* <= 0.5" matches the open convention. Sweep that slice.
    a_min = min(grid.Astar)
    log(f"       the A* = {a_min:g} slice with the open boundary convention ...")
    slice_grid = SweepGrid(grid.Dstar, (a_min,), grid.Pstar, grid.freq, f"{grid.name} A*={a_min:g}")
    ds_open = sweep(slice_grid, SweepSettings(boundary="open"), "results-open-boundary.nc")
    sec = builder.section("The sweep")
    sec.append(
        f"{grid.size} simulations in the nondimensional representation: {ds.attrs['computed']} "
        f"computed, {ds.attrs['reused']} reused, {ds.attrs['elapsed_s']:.1f} s wall "
        f"({ds.attrs['executor']})"
        + (
            f"; the reused results were computed in {float(ds.attrs['computed_by_elapsed_s']):.1f} s "
            f"wall ({ds.attrs.get('computed_by_executor')}, {ds.attrs.get('computed_by_created')})"
            if "computed_by_elapsed_s" in ds.attrs
            else ""
        )
        + ". Data: `results.nc`."
    )
    sec.append(_sweep_summary_table(ds))
    sec.append("Conventions:\n\n" + _conventions_text(ds))
    ctx.results["sweep"] = {
        "grid": grid.as_dict(),
        "computed": ds.attrs["computed"],
        "elapsed_s": ds.attrs["elapsed_s"],
        "existence_per_freq": {
            f"{f:g}": int(ds["exists"].sel(freq=f).sum()) for f in ds["freq"].values
        },
    }

    log("[4/6] Figures 3-5 ...")
    responses = case_responses(list(grid.freq))
    written = write_figures(ds, fig_dir, responses=responses, log=log, dpi=100)
    sec = builder.section("Figure 3: numerical existence and FIT in D*A*P* space")
    sec.append(
        "Colored cells: FIT of the linearized model (12) against the nominal model on [0, T_e], "
        "one cell per grid point on the P* = const planes; colorless: no numerical existence. "
        "Shared color scale, clipped at -100 %."
        + (
            " Interactive, rotatable view: [figures/figure3_interactive.html](figures/figure3_interactive.html)."
            if "figure3_interactive" in written
            else ""
        )
    )
    builder.add_figure(
        written["figure3"][0], "Fig. 3, all frequencies (rows) and outputs (columns)"
    )
    for f in grid.freq:
        builder.add_figure(written[f"figure3_f{f:g}"][0], f"Fig. 3 at f* = {f:g}, every P* plane")
    sec = builder.section("Figures 4 and 5: time responses of CASE-a..d")
    sec.append(
        "Cases (D*, A*, P*): "
        + "; ".join(f"{k} = {v}" for k, v in CASES.items())
        + ". Crosses mark the escape point, where the nominal state leaves Ω; in Figure 5 the "
        "dotted lines mark the nominal escape time."
    )
    builder.add_figure(
        written["figure4"][0], "Fig. 4: nondimensional time response (nominal model)"
    )
    builder.add_figure(
        written["figure5"][0], "Fig. 5: nondimensional time response (linearized model)"
    )
    esc = ["| case | f* | escape t*_e | face |", "|---|---:|---:|---|"]
    for (case, f), r in sorted(responses.items()):
        te = "-" if r.escape_time is None else f"{r.escape_time:.4g}"
        esc.append(f"| {case} | {f:g} | {te} | {r.escape_reason or 'none'} |")
    builder.add_table("\n".join(esc))

    log("[5/6] Section IV-C findings and Table I ...")
    findings = evaluate_findings(ds, ds_open_boundary=ds_open)
    ctx.results["findings"] = [f.as_dict() for f in findings]
    sec = builder.section("Section IV-C: the paper's statements beside the measurement")
    sec.append(
        f"Each verdict is computed from `results.nc` ({grid.name} grid). "
        f"High FIT: >= {HIGH_FIT:g} %; uniformly: >= {100 * UNIFORM_FRACTION:.0f} % of the existing points. "
        "Per-frequency cells read `f*: share of existing points with high FIT (median FIT)`. "
        "Partly reproduced: not high in that absolute sense, but ordered as the paper says "
        "(see `symhyd.report.builder`)."
    )
    sec.append(findings_table(findings))
    if quick:
        sec.append(
            "Quick mode: the 3 x 3 x 3 grid is coarse; the verdicts on the paper grid may differ."
        )

    sec = builder.section("Table I: computation time per frequency")
    if ds_orig is not None:
        rows = table_one(ds, ds_orig)
        cmp = compare_representations(ds, ds_orig)
        write_table_one(rows, out_dir / "table1", extra={"comparison": cmp, "grid": grid.name})
        ctx.results["table1"] = {"rows": rows, "comparison": cmp}
        sec.append(
            f"Sum of the per-point {rows[0]['time'].replace('_', ' ')}s of the experiment (nominal simulation, linearized "
            "model and FIT) within D*A*P* space, in the original representation (θ from Figure 2's "
            "(M, A+, L, b, C) and θ*) and in the proposed one (θ_special), next to the paper's "
            "20-sim times."
            + (" On the small grid, each frequency has 27 points instead of 1331." if quick else "")
        )
        sec.append(format_table_one(rows))
        total = rows[-1]
        sec.append(
            f"Measured ratio original/proposed over the grid: {total['ratio']:.2f} (paper: "
            f"{total.get('paper_ratio', float('nan')):.2f}). Both representations run the same "
            "compiled casadi right-hand side with θ as a runtime input, so the unity parameters "
            "of θ_special save no arithmetic here; the paper's factor of about 2 came from its "
            "20-sim models. Per-point work also differs slightly between the two (the physical "
            "time grid, error scaling), which is what this ratio measures."
        )
        text = (
            f"Same results in both representations (Theorem 1 over the grid), at the sweep's "
            f"tolerances: existence mismatches {cmp['exists_mismatches']}, max |ΔFIT| "
            + ", ".join(f"{k} {v:.1e}" for k, v in cmp["max_fit_diff"].items())
            + f" (allowed: {cmp['fit_tol']:g} points, {cmp['fit_tol'] / 100:g} relative where "
            "|FIT| > 100 %; largest difference / allowed: "
            + ", ".join(f"{k} {v:.2g}" for k, v in cmp["max_fit_excess"].items())
            + ")"
        )
        if cmp["ok"]:
            verdict = REPRODUCED
        else:
            log("       rechecking the points where the representations differ ...")
            re = recheck_mismatches(ds, ds_orig, fit_tol=cmp["fit_tol"])
            ctx.results["table1"]["recheck"] = re
            verdict = f"{REPRODUCED} after tightening" if re["ok"] else NOT_REPRODUCED
            text += (
                f". {re['total_mismatched']} points differ; rerun of {re['points']} of them at "
                f"rtol = {re['rtol']:g}, atol = {re['atol']:g} in both representations: existence "
                f"mismatches {re['exists_mismatches']}, max |ΔFIT| "
                + ", ".join(f"{k} {v:.1e}" for k, v in re["max_fit_diff"].items())
                + " (difference / allowed: "
                + ", ".join(f"{k} {v:.2g}" for k, v in re["max_fit_excess"].items())
                + ")"
            )
            if re["ok"]:
                text += " (the differences are integration error: they shrink with the tolerances)"
        sec.append(text + f": **{verdict}**.")
    else:
        sec.append("Skipped (the original-representation sweep was not run).")

    log("[6/6] report ...")
    for hook in report_hooks():
        hook(builder, ctx)
    ctx.results["elapsed_s"] = time.perf_counter() - t_start
    builder.section(
        "Timing", f"Total time of `symhyd reproduce`: {ctx.results['elapsed_s']:.1f} s."
    )
    (out_dir / "findings.json").write_text(json.dumps(ctx.results.get("findings", []), indent=1))
    (out_dir / "summary.json").write_text(
        json.dumps(_jsonable_summary(ctx.results), indent=1, default=str)
    )
    path = builder.write()
    log(f"wrote {path} ({ctx.results['elapsed_s']:.1f} s)")
    return path


def _jsonable_summary(results: dict) -> dict:
    from symhyd.experiment.sweep import _jsonable

    return _jsonable(results)
