"""Original vs nondimensional representation: equality over a grid and Table I.

:func:`table_one` compares the per-frequency computation times of two sweeps, one in the
proposed nondimensional representation and one in the original representation
(``representation="original"``: each θ* mapped to a physical θ with Figure 2's
(M, A+, L, b, C)). :func:`compare_representations` checks that both give the same
existence and FIT.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.chunks import point_record
from symhyd.experiment.grid import AXES
from symhyd.experiment.store import FIT_OUTPUTS, _atomic_write_text, _jsonable
from symhyd.paper.experiment.settings import REPRESENTATIONS, SweepSettings

#: Table I of the paper (20-sim): f* -> (seconds in original, seconds in proposed).
PAPER_TABLE_I: dict[float, tuple[float, float]] = {
    0.001: (6942.0, 3131.0),
    0.002: (9028.0, 4777.0),
    0.003: (8242.0, 3909.0),
    0.02: (3295.0, 1722.0),
    0.1: (1675.0, 841.0),
    0.3: (1205.0, 572.0),
    0.5: (695.0, 486.0),
    10.0: (374.0, 272.0),
}


def _default_point_function() -> Callable:
    """The experiment a sweep runs when none is given (imported here, above point.py)."""
    from symhyd.paper.experiment.point import run_point

    return run_point


def fit_excess(fit_a, fit_b, fit_tol: float = 1e-3):
    """|FIT_a - FIT_b| in units of the allowed difference; <= 1 means "equal".

    The allowed difference is ``fit_tol`` [% points] for |FIT| <= 100 % and grows in
    proportion beyond, fit_tol * |FIT|/100: a FIT of -14000 % (the linearized model's
    error 140 times the output's spread) is then compared to 1e-5 relative, as the FITs
    in [-100, 100] % are. NaN where either FIT is undefined.
    """
    a, b = np.asarray(fit_a, dtype=float), np.asarray(fit_b, dtype=float)
    allowed = fit_tol * np.maximum(1.0, np.abs(a) / 100.0)
    return np.abs(a - b) / allowed


def compare_representations(ds_nondim, ds_original, fit_tol: float = 1e-3) -> dict:
    """Check that two sweeps of the same grid agree (Theorem 1 over a whole grid).

    Parameters
    ----------
    ds_nondim, ds_original : xarray.Dataset
        Sweeps in the nondimensional and the original representation.
    fit_tol : float
        Allowed FIT difference [% points] where both exist (scaled up for |FIT| > 100 %,
        see :func:`fit_excess`).

    Returns
    -------
    dict
        ``exists_mismatches`` (count), ``max_fit_diff`` per output [% points] and
        ``max_fit_excess`` per output (difference / allowed) over the points where both
        sweeps agree on existence, ``max_escape_time_rel_diff``, and ``ok`` (same
        existence everywhere and every FIT within its allowed difference).
    """
    for a in AXES:
        if not np.allclose(ds_nondim[a].values, ds_original[a].values):
            raise ParameterError(f"the two sweeps have different {a} coordinates")
    ex_a = ds_nondim["exists"].values.astype(bool)
    ex_b = ds_original["exists"].values.astype(bool)
    mism = int(np.sum(ex_a != ex_b))
    same = ex_a == ex_b
    diffs, excess = {}, {}
    for key, var in FIT_OUTPUTS.items():
        fa, fb = ds_nondim[var].values[same], ds_original[var].values[same]
        d, x = np.abs(fa - fb), fit_excess(fa, fb, fit_tol)
        ok = np.isfinite(d)
        diffs[key] = float(d[ok].max()) if ok.any() else 0.0
        excess[key] = float(x[ok].max()) if ok.any() else 0.0
    te_a, te_b = ds_nondim["escape_time"].values, ds_original["escape_time"].values
    both = np.isfinite(te_a) & np.isfinite(te_b)
    rel = np.abs(te_a - te_b)[both] / np.maximum(np.abs(te_a[both]), 1e-300)
    return {
        "points": int(ex_a.size),
        "exists_mismatches": mism,
        "max_fit_diff": diffs,
        "max_fit_excess": excess,
        "max_escape_time_rel_diff": float(rel.max()) if rel.size else 0.0,
        "fit_tol": fit_tol,
        "ok": mism == 0 and all(v <= 1.0 for v in excess.values()),
    }


def mismatched_points(ds_nondim, ds_original, fit_tol: float = 1e-3) -> list[tuple]:
    """(D*, A*, P*, f*) where the two representations differ, the worst first.

    A point differs if its existence differs or any FIT differs by more than allowed
    (:func:`fit_excess` > 1).
    """
    ex_a = ds_nondim["exists"].values.astype(bool)
    # Severity: existence mismatches first (inf), then the largest FIT excess.
    severity = np.where(ex_a != ds_original["exists"].values.astype(bool), np.inf, 0.0)
    for var in FIT_OUTPUTS.values():
        x = fit_excess(ds_nondim[var].values, ds_original[var].values, fit_tol)
        severity = np.fmax(severity, np.where(np.isfinite(x), x, 0.0))
    coords = [ds_nondim[a].values for a in AXES]
    idx = np.argwhere(severity > 1.0)
    idx = idx[np.argsort(-severity[tuple(idx.T)], kind="stable")]
    return [tuple(float(c[i]) for c, i in zip(coords, row, strict=True)) for row in idx]


def recheck_mismatches(
    ds_nondim,
    ds_original,
    settings: SweepSettings | None = None,
    *,
    fit_tol: float = 1e-3,
    tighten: float = 0.01,
    max_points: int = 200,
    point_function: Callable | None = None,
) -> dict:
    """Rerun the points where the representations differ, at tighter tolerances.

    If the difference is integration error (not a difference of the models), it shrinks
    with the tolerances; this measures that on the mismatching points only.

    Parameters
    ----------
    ds_nondim, ds_original : xarray.Dataset
        The two sweeps.
    settings : SweepSettings, optional
        The settings of the sweeps (representation is overridden).
    fit_tol : float
        FIT tolerance [% points].
    tighten : float
        Factor applied to rtol and atol for the rerun.
    max_points : int
        Rerun at most this many points, the worst first.
    point_function : callable, optional
        Default :func:`symhyd.paper.experiment.point.run_point`.

    Returns
    -------
    dict
        ``points`` (rerun), ``total_mismatched``, ``rtol``, ``atol``, and after the rerun
        ``exists_mismatches``, ``max_fit_diff`` and ``max_fit_excess`` (per output) and
        ``ok``.
    """
    fn = point_function or _default_point_function()
    settings = settings or SweepSettings()
    resolved = settings.resolved(fn)
    rtol = (resolved.get("rtol") or 1e-8) * tighten
    atol = (resolved.get("atol") or 1e-10) * tighten
    pts = mismatched_points(ds_nondim, ds_original, fit_tol)
    todo = pts[:max_points]
    mism, diffs, excess = 0, dict.fromkeys(FIT_OUTPUTS, 0.0), dict.fromkeys(FIT_OUTPUTS, 0.0)
    for D, A, P, f in todo:
        res = []
        for rep in REPRESENTATIONS:
            kw = {**settings.point_kwargs(), "representation": rep, "rtol": rtol, "atol": atol}
            rec = point_record(fn(D, A, P, f, **kw), math.nan, tuple(FIT_OUTPUTS))
            res.append({**rec, **dict(zip(FIT_OUTPUTS.values(), rec["fit"], strict=True))})
        mism += res[0]["exists"] != res[1]["exists"]
        for key, var in FIT_OUTPUTS.items():
            d = abs(res[0][var] - res[1][var])
            if math.isfinite(d):
                diffs[key] = max(diffs[key], d)
                excess[key] = max(excess[key], float(fit_excess(res[0][var], res[1][var], fit_tol)))
    return {
        "total_mismatched": len(pts),
        "points": len(todo),
        "rtol": rtol,
        "atol": atol,
        "exists_mismatches": int(mism),
        "max_fit_diff": diffs,
        "max_fit_excess": excess,
        "ok": mism == 0 and all(v <= 1.0 for v in excess.values()),
    }


def _time_var(ds, time: str | None) -> str:
    if time is not None:
        if time not in ("cpu_time", "wall_time"):
            raise ParameterError(f"time = {time!r} is unknown: allowed 'cpu_time' or 'wall_time'")
        return time
    ok = "cpu_time" in ds and bool(np.isfinite(ds["cpu_time"].values).all())
    return "cpu_time" if ok else "wall_time"


def table_one(ds_nondim, ds_original=None, time: str | None = None) -> list[dict]:
    """Table I: the computation time per frequency in each representation.

    The time of a frequency is the sum, over the grid, of the per-point time of the
    experiment (as the paper sums the computation times within D*A*P* space).

    Parameters
    ----------
    ds_nondim : xarray.Dataset
        Sweep in the proposed (nondimensional) representation.
    ds_original : xarray.Dataset, optional
        The same sweep in the original representation.
    time : {"cpu_time", "wall_time"}, optional
        Which per-point time to sum. Default: ``cpu_time`` when both sweeps have it (the
        process time of each point, which other programs on a shared machine disturb far
        less than the wall time), else ``wall_time``.

    Returns
    -------
    list of dict
        One row per frequency plus a ``"total"`` row, with ``freq``, ``original_s``,
        ``proposed_s``, ``ratio`` (original / proposed), ``time`` (which time), and the
        paper's ``paper_original_s``, ``paper_proposed_s``, ``paper_ratio`` where f* is in
        Table I.
    """
    var = _time_var(ds_nondim, time)
    if ds_original is not None and time is None and _time_var(ds_original, None) != var:
        var = "wall_time"
    rows = []
    t_nd = ds_nondim[var].sum(dim=("Dstar", "Astar", "Pstar")).values
    t_or = (
        ds_original[var].sum(dim=("Dstar", "Astar", "Pstar")).values
        if ds_original is not None
        else np.full_like(t_nd, np.nan)
    )
    for f, a, b in zip(ds_nondim["freq"].values, t_or, t_nd, strict=True):
        paper = PAPER_TABLE_I.get(float(f"{f:.12g}"))
        rows.append(_table_row(float(f), float(a), float(b), paper, var))
    paper_tot = None
    if all(float(f"{f:.12g}") in PAPER_TABLE_I for f in ds_nondim["freq"].values):
        paper_tot = tuple(
            sum(PAPER_TABLE_I[float(f"{f:.12g}")][i] for f in ds_nondim["freq"].values)
            for i in (0, 1)
        )
    rows.append(_table_row("total", float(np.sum(t_or)), float(np.sum(t_nd)), paper_tot, var))
    return rows


def _table_row(freq, t_orig, t_prop, paper, var) -> dict:
    ratio = t_orig / t_prop if t_prop > 0 and math.isfinite(t_orig) else math.nan
    row = {"freq": freq, "original_s": t_orig, "proposed_s": t_prop, "ratio": ratio, "time": var}
    if paper is not None:
        row.update(
            paper_original_s=paper[0], paper_proposed_s=paper[1], paper_ratio=paper[0] / paper[1]
        )
    return row


def format_table_one(rows: list[dict]) -> str:
    """Table I as a markdown table (measured beside the paper's 20-sim times)."""

    def fmt(v, spec=".3f"):
        return (
            "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)
        )

    lines = [
        "| f* | original [s] | proposed [s] | ratio orig/prop | paper original [s] | paper proposed [s] | paper ratio |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        f = r["freq"] if isinstance(r["freq"], str) else f"{r['freq']:g}"
        lines.append(
            f"| {f} | {fmt(r['original_s'])} | {fmt(r['proposed_s'])} | {fmt(r['ratio'], '.2f')} | "
            f"{fmt(r.get('paper_original_s'), '.0f')} | {fmt(r.get('paper_proposed_s'), '.0f')} | "
            f"{fmt(r.get('paper_ratio'), '.2f')} |"
        )
    return "\n".join(lines)


def write_table_one(
    rows: list[dict], stem: str | os.PathLike, extra: dict | None = None
) -> tuple[Path, Path]:
    """Save Table I as ``<stem>.json`` and ``<stem>.md``; return both paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    js, md = stem.with_suffix(".json"), stem.with_suffix(".md")
    what = rows[0].get("time", "wall_time") if rows else "wall_time"
    payload = {"rows": rows, "time": f"sum of per-point {what} [s]", **(extra or {})}
    _atomic_write_text(js, json.dumps(_jsonable(payload), indent=1))
    text = (
        f"# Table I: computation time per frequency (sum of per-point {what})\n\n"
        + format_table_one(rows)
        + "\n"
    )
    _atomic_write_text(md, text)
    return js, md
