"""Where does a physical cylinder sit on the (D*, A*, P*) map?

:func:`locate` maps θ to its groups and scales (Proposition 1), runs the paper's
experiment at that point for each test frequency f* (numerical existence and the FIT of
the linearized model (12) per output: the experiment on the model's card,
:meth:`symhyd.design.map_model.MapModel.run_points`; the paper's ``run_point`` bit for bit),
converts f* to the physical frequency f = f*/T_s [Hz] and the amplitude A_u* to
A_u = A_u* U_s [m], and closes with a plain verdict. With a sweep file it also lists the neighbouring grid
points (the corners of the grid cell that contains the point, per frequency).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.defaults import DEFAULT_AMPLITUDE
from symhyd.experiment.grid import PAPER_FREQUENCIES
from symhyd.identification.results import jsonable
from symhyd.numeric.model_access import model_access

__all__ = [
    "locate",
    "LocateResult",
    "FrequencyRow",
    "verdict",
    "per_output_bands",
    "DEFAULT_FIT_THRESHOLD",
    "REASON_TEXT",
]

#: FIT [%] that counts as "the linearized model follows the nominal one".
DEFAULT_FIT_THRESHOLD = 80.0

#: Plain words for the faces of Ω.
REASON_TEXT = {
    "s_upper": "the piston reaches the end of the stroke (s -> +L/2)",
    "s_lower": "the piston reaches the end of the stroke (s -> -L/2)",
    "p_plus_low": "the cap chamber empties (p+ -> 0)",
    "p_minus_low": "the rod chamber empties (p- -> 0)",
    "p_plus_high": "the cap pressure reaches the supply pressure (p+ -> P)",
    "p_minus_high": "the rod pressure reaches the supply pressure (p- -> P)",
}


#: A row that did not exist without leaving Ω (no escape face): the integrator failed.
_FAILED = "the integrator failed (no escape face)"


def escape_text(row) -> str:
    """A frequency row's escape column: empty when it exists, the face and time [s] when it
    escaped, :data:`_FAILED` when it neither exists nor left Ω."""
    if row.exists:
        return ""
    if row.escape_time_s is None:
        return _FAILED
    return f"{row.escape_reason} at {row.escape_time_s:.3g} s"


@dataclass(frozen=True)
class FrequencyRow:
    """The experiment at one test frequency.

    Attributes
    ----------
    fstar : float
        f* [1/t*].
    f_hz : float
        f = f*/T_s [Hz].
    exists : bool
        Numerical existence on [0, 5/f*].
    escape_time_s : float or None
        t_e = T_s t*_e [s].
    escape_reason : str or None
    fit : dict
        FIT [%] per output (p_plus, p_minus, force, s); None where undefined.
    """

    fstar: float
    f_hz: float
    exists: bool
    escape_time_s: float | None
    escape_reason: str | None
    fit: dict

    def min_fit(self, outputs=None) -> float:
        vals = [
            v
            for k, v in self.fit.items()
            if (outputs is None or k in outputs) and v is not None and math.isfinite(v)
        ]
        return min(vals) if vals else -math.inf

    def as_dict(self) -> dict:
        return {
            "fstar": self.fstar,
            "f_hz": self.f_hz,
            "exists": self.exists,
            "escape_time_s": self.escape_time_s,
            "escape_reason": self.escape_reason,
            "fit": dict(self.fit),
        }


@dataclass
class LocateResult:
    """Result of :func:`locate`."""

    theta: dict
    groups: dict
    scales: dict
    amplitude_star: float
    amplitude_m: float
    fit_threshold: float
    frequencies: list
    verdict: str
    neighbours: list | None = None
    wall_time: float = 0.0
    notes: list = field(default_factory=list)

    def as_dict(self) -> dict:
        d = {
            "theta": dict(self.theta),
            "groups": dict(self.groups),
            "scales": dict(self.scales),
            "amplitude_star": self.amplitude_star,
            "amplitude_m": self.amplitude_m,
            "fit_threshold": self.fit_threshold,
            "frequencies": [r.as_dict() for r in self.frequencies],
            "verdict": self.verdict,
            "wall_time": self.wall_time,
        }
        if self.neighbours is not None:
            d["neighbours"] = self.neighbours
        if self.notes:
            d["notes"] = list(self.notes)
        return d

    def to_json(self, **kw) -> str:
        return json.dumps(jsonable(self.as_dict()), allow_nan=False, **kw)

    def text(self) -> str:
        """A short human-readable table and the verdict."""
        g = self.groups
        s = self.scales
        lines = [
            f"D* = {g['D*']:.4g}, A* = {g['A*']:.4g}, P* = {g['P*']:.4g}",
            f"T_s = {s['T_s']:.4g} s, U_s = {s['U_s']:.4g} m, X_s = ("
            + ", ".join(f"{s[k]:.4g}" for k in s if k.startswith("X_s"))
            + ")",
            f"input amplitude A_u* = {self.amplitude_star:g} (A_u = {self.amplitude_m:.3g} m)",
            f"{'f*':>8} {'f [Hz]':>10} {'exists':>7} "
            f"{'FIT p+':>8} {'FIT p-':>8} {'FIT f':>8} {'FIT s':>8}  escape",
        ]
        for r in self.frequencies:
            fits = [r.fit.get(k) for k in ("p_plus", "p_minus", "force", "s")]
            fs = " ".join(f"{v:8.1f}" if v is not None else f"{'-':>8}" for v in fits)
            esc = escape_text(r)
            lines.append(f"{r.fstar:8g} {r.f_hz:10.4g} {str(r.exists):>7} {fs}  {esc}")
        if self.neighbours:
            lines.append(f"neighbouring grid points ({len(self.neighbours)}):")
            for nb in self.neighbours:
                ex = "".join("E" if e["exists"] else "." for e in nb["frequencies"])
                lines.append(
                    f"  D*={nb['Dstar']:.4g} A*={nb['Astar']:.4g} P*={nb['Pstar']:.4g}  "
                    f"existence by f*: {ex}"
                )
        lines.append(self.verdict)
        return "\n".join(lines)


def groups_and_scales(theta, model=None) -> tuple[dict, dict]:
    """(D*, A*, P*) and (T_s, X_s[...], U_s) of a physical θ (monomials of Proposition 1)."""
    ad = model_access(model)
    th = ad.model.theta_values(theta)
    return ad.groups(th), ad.scales(th)


def locate(
    theta: Mapping[str, float] | Sequence[float],
    *,
    model=None,
    frequencies: Sequence[float] = PAPER_FREQUENCIES,
    amplitude: float = DEFAULT_AMPLITUDE,
    fit_threshold: float = DEFAULT_FIT_THRESHOLD,
    results=None,
    verdict_outputs: Sequence[str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> LocateResult:
    """Place a physical cylinder on the map (see the module docstring).

    Parameters
    ----------
    theta : mapping name -> value or sequence of 8 floats
        (M, D, L, A+, A-, b, C, P) [SI].
    model : optional
        Default: the paper's cylinder.
    frequencies : sequence of float
        Test frequencies f* (default the paper's eight).
    amplitude : float
        A_u* (default 0.01, the map's).
    fit_threshold : float
        FIT [%] for the verdict (default 80).
    results : path-like, optional
        A sweep NetCDF file (``symhyd sweep``); its neighbouring grid points are listed.
    verdict_outputs : sequence of str, optional
        Outputs the verdict's band is judged on (default all: p_plus, p_minus, force, s).
    progress : callable, optional

    Returns
    -------
    LocateResult
    """
    t0 = time.perf_counter()
    say = progress or (lambda _m: None)
    ad = model_access(model)
    if isinstance(theta, Mapping):
        unknown = [n for n in theta if n not in ad.parameter_names]
        missing = [n for n in ad.parameter_names if n not in theta]
        if unknown or missing:
            raise ParameterError(
                f"--theta: unknown {unknown} / missing {missing}; give all of "
                f"{list(ad.parameter_names)}"
            )
        theta = [theta[n] for n in ad.parameter_names]
    th = ad.model.theta_values(theta)
    freqs = [float(f) for f in frequencies]
    if not freqs or any(not (math.isfinite(f) and f > 0) for f in freqs):
        raise ParameterError(f"--freq: every f* must be finite and > 0, got {frequencies!r}")
    if not (math.isfinite(fit_threshold) and -1e6 < fit_threshold <= 100):
        raise ParameterError(f"--fit-threshold = {fit_threshold!r} is out of range: <= 100")
    allowed = ("p_plus", "p_minus", "force", "s")
    if verdict_outputs is not None:
        verdict_outputs = tuple(verdict_outputs)
        bad = [o for o in verdict_outputs if o not in allowed]
        if bad or not verdict_outputs:
            raise ParameterError(
                f"--verdict-outputs: unknown or empty {bad}; allowed {list(allowed)}"
            )
    from symhyd.design.map_model import from_card
    from symhyd.numeric.fit import FIT_KEYS

    groups, scales = groups_and_scales(th, model)
    Ts, Us = scales["T_s"], scales["U_s"]
    # The experiment on the model's card at all of its groups (for the cylinder the paper's
    # run_point, bit for bit); the FIT keyed as the paper's map names the card's outputs.
    mm = from_card(ad.card)
    point = mm.group_values(th)
    freqs = sorted(freqs)
    for f in freqs:
        say(f"locate: f* = {f:g} (f = {f / Ts:.4g} Hz)")
    rows = []
    # All frequencies in one C call (each point's result is the one it gives alone).
    runs = mm.run_points([point] * len(freqs), freqs, amplitude=amplitude)
    for f, pr in zip(freqs, runs, strict=True):
        rows.append(
            FrequencyRow(
                fstar=f,
                f_hz=f / Ts,
                exists=bool(pr.exists),
                escape_time_s=None if pr.escape_time is None else pr.escape_time * Ts,
                escape_reason=pr.escape_reason,
                fit={k: _none(v) for k, v in zip(FIT_KEYS, pr.fit.values(), strict=True)},
            )
        )
    res = LocateResult(
        theta=dict(zip(ad.parameter_names, th, strict=True)),
        groups=groups,
        scales=scales,
        amplitude_star=float(amplitude),
        amplitude_m=float(amplitude) * Us,
        fit_threshold=float(fit_threshold),
        frequencies=rows,
        verdict=verdict(rows, fit_threshold, amplitude, amplitude * Us, verdict_outputs)
        + " "
        + per_output_bands(rows, fit_threshold),
    )
    if results is not None:
        res.neighbours = neighbours(results, groups)
    res.wall_time = time.perf_counter() - t0
    return res


def _none(v):
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _hz(f):
    return f"{f:.3g}"


def _why(rows, outputs=None) -> str:
    """The reason for failing rows: the escape face if any, else the worst FIT."""
    esc = [r for r in rows if not r.exists]
    if esc:
        reasons = list(
            dict.fromkeys(
                REASON_TEXT.get(r.escape_reason, str(r.escape_reason))
                if r.escape_reason
                else _FAILED
                for r in esc
            )
        )
        return " / ".join(reasons)
    worst = min(rows, key=lambda r: r.min_fit(outputs))
    keys = [k for k in worst.fit if outputs is None or k in outputs]
    out = min(keys, key=lambda k: worst.fit[k] if worst.fit[k] is not None else math.inf)
    return f"the linearization is poor (FIT of {out} down to {worst.min_fit(outputs):.0f} %)"


def verdict(
    rows: Sequence[FrequencyRow],
    threshold: float,
    amp_star: float,
    amp_m: float,
    outputs=None,
    unit: str = "m",
) -> str:
    """One plain sentence from the per-frequency rows (sorted by f*), judged on ``outputs``
    (default all); ``amp_m`` is the physical amplitude in ``unit``."""
    good = [r.exists and r.min_fit(outputs) >= threshold for r in rows]
    amp = f"at this input amplitude (A_u* = {amp_star:g}, A_u = {amp_m:.3g} {unit})"
    if outputs is not None:
        amp += f" for {', '.join(outputs)}"
    if not any(good):
        return (
            f"The linearized model does not reach FIT >= {threshold:g} % at any tested "
            f"frequency ({_hz(rows[0].f_hz)}-{_hz(rows[-1].f_hz)} Hz) {amp}: "
            f"{_why(rows, outputs)}."
        )
    i0 = good.index(True)
    i1 = len(good) - 1 - good[::-1].index(True)
    band = rows[i0 : i1 + 1]
    holes = [r for r, g in zip(band, good[i0 : i1 + 1], strict=True) if not g]
    s = (
        f"The linearized model follows the nominal one with FIT >= {threshold:g} % in the band "
        f"{_hz(rows[i0].f_hz)}-{_hz(rows[i1].f_hz)} Hz (f* = {rows[i0].fstar:g}-"
        f"{rows[i1].fstar:g}) {amp}"
    )
    if holes:
        s += (
            " except at "
            + ", ".join(f"{_hz(r.f_hz)} Hz" for r in holes)
            + f", where {_why(holes, outputs)}"
        )
    below, above = rows[:i0], rows[i1 + 1 :]
    parts = []
    if below:
        parts.append(f"it fails below {_hz(rows[i0].f_hz)} Hz, where {_why(below, outputs)}")
    if above:
        parts.append(f"it fails above {_hz(rows[i1].f_hz)} Hz, where {_why(above, outputs)}")
    if parts:
        s += "; " + "; ".join(parts)
    return s + "."


def per_output_bands(rows: Sequence[FrequencyRow], threshold: float) -> str:
    """Where each output alone reaches the threshold, e.g. "force: 0.594-59.4 Hz"."""
    keys = list(dict.fromkeys(k for r in rows for k in r.fit))
    parts = []
    for k in keys:
        ok = [r for r in rows if r.exists and r.fit.get(k) is not None and r.fit[k] >= threshold]
        where = ", ".join(f"{_hz(r.f_hz)}" for r in ok) + " Hz" if ok else "at no tested frequency"
        parts.append(f"{k}: {where}")
    return f"Per output, FIT >= {threshold:g} % at: " + "; ".join(parts) + "."


def neighbours(path, groups: dict) -> list:
    """Corners of the sweep's grid cell around (D*, A*, P*), with existence and FIT per f*.

    On an axis where the point lies outside the grid, the nearest end is used (and the
    point is flagged ``outside_grid``).
    """
    from symhyd.experiment.store import FIT_OUTPUTS, open_results

    ds = open_results(path)
    picks = {}
    outside = False
    for axis, g in (("Dstar", "D*"), ("Astar", "A*"), ("Pstar", "P*")):
        vals = np.asarray(ds[axis].values, dtype=float)
        v = groups[g]
        if v <= vals[0] or v >= vals[-1]:
            outside = outside or not (vals[0] <= v <= vals[-1])
            picks[axis] = [int(np.argmin(np.abs(vals - v)))]
        else:
            k = int(np.searchsorted(vals, v))
            picks[axis] = [k - 1, k]
    out = []
    freqs = np.asarray(ds["freq"].values, dtype=float)
    for i in picks["Dstar"]:
        for j in picks["Astar"]:
            for k in picks["Pstar"]:
                sub = ds.isel(Dstar=i, Astar=j, Pstar=k)
                fr = []
                for m, f in enumerate(freqs):
                    cell = sub.isel(freq=m)
                    fr.append(
                        {
                            "fstar": float(f),
                            "exists": bool(cell["exists"].values),
                            "fit": {o: _none(cell[var].values) for o, var in FIT_OUTPUTS.items()},
                        }
                    )
                out.append(
                    {
                        "Dstar": float(ds["Dstar"].values[i]),
                        "Astar": float(ds["Astar"].values[j]),
                        "Pstar": float(ds["Pstar"].values[k]),
                        "outside_grid": outside,
                        "frequencies": fr,
                    }
                )
    return out
