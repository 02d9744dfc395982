"""Where does a physical design of any model sit on its map of groups?

The generic counterpart of :mod:`symhyd.identification.locate` (the paper's cylinder on
the D*A*P* map): θ -> the groups and scales of the card's own scaling
(:func:`symhyd.design.map_model.from_card`); for each test frequency f* the generic
experiment at those groups (:func:`symhyd.experiment.card_point.run_generic_point`:
existence, escape face and time, FIT of the card's outputs), f* in Hz (f = f*/T_s) and the
escape time in seconds (T_s t*_e); a plain verdict. The model comes from a generic sweep
file (``results``, whose neighbouring grid nodes are listed too) or from ``model``.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from symhyd.errors import ParameterError
from symhyd.identification.locate import (
    DEFAULT_FIT_THRESHOLD,
    FrequencyRow,
    _none,
    escape_text,
    per_output_bands,
    verdict,
)
from symhyd.identification.results import jsonable

__all__ = ["GenericLocateResult", "locate_any"]


@dataclass
class GenericLocateResult:
    """Result of :func:`locate_any` (``as_dict`` is the JSON form).

    Attributes
    ----------
    model : str
    theta : dict
        [SI].
    groups : dict
        Group label (``"c*"``) -> value.
    scales : dict
        Scale (``"T_s"``, ``"X_s[q]"``, ``"U_s"``) -> value [SI].
    amplitude_star, amplitude : float
        A_u* and A_u = A_u* U_s in ``amplitude_unit``.
    frequencies : list of FrequencyRow
    verdict : str
    neighbours : list or None
        The grid nodes of the map's cell around the point, with existence and FIT per f*.
    """

    model: str
    theta: dict
    groups: dict
    scales: dict
    amplitude_star: float
    amplitude: float
    amplitude_unit: str
    fit_threshold: float
    frequencies: list
    verdict: str
    neighbours: list | None = None
    wall_time: float = 0.0
    notes: list = field(default_factory=list)

    def as_dict(self) -> dict:
        d = {
            "model": self.model,
            "theta": dict(self.theta),
            "groups": dict(self.groups),
            "scales": dict(self.scales),
            "amplitude_star": self.amplitude_star,
            "amplitude": self.amplitude,
            "amplitude_unit": self.amplitude_unit,
            "fit_threshold": self.fit_threshold,
            "frequencies": [r.as_dict() for r in self.frequencies],
            "verdict": self.verdict,
            "wall_time": self.wall_time,
        }
        if self.neighbours is not None:
            d["neighbours"] = self.neighbours
        return d

    def to_json(self, **kw) -> str:
        return json.dumps(jsonable(self.as_dict()), allow_nan=False, **kw)

    def text(self) -> str:
        """A short human-readable table and the verdict."""
        outs = list(dict.fromkeys(k for r in self.frequencies for k in r.fit))
        lines = [
            f"model {self.model}: " + ", ".join(f"{k} = {v:.4g}" for k, v in self.groups.items()),
            ", ".join(f"{k} = {v:.4g}" for k, v in self.scales.items()),
            f"input amplitude A_u* = {self.amplitude_star:g} (A_u = {self.amplitude:.3g} "
            f"{self.amplitude_unit})",
            f"{'f*':>8} {'f [Hz]':>10} {'exists':>7} "
            + " ".join(f"{'FIT ' + k:>10}" for k in outs)
            + "  escape",
        ]
        for r in self.frequencies:
            fs = " ".join(
                f"{r.fit[k]:10.1f}" if r.fit.get(k) is not None else f"{'-':>10}" for k in outs
            )
            esc = escape_text(r)
            lines.append(f"{r.fstar:8g} {r.f_hz:10.4g} {str(r.exists):>7} {fs}  {esc}")
        if self.neighbours:
            lines.append(f"neighbouring grid points ({len(self.neighbours)}):")
            for nb in self.neighbours:
                ex = "".join("E" if e["exists"] else "." for e in nb["frequencies"])
                at = ", ".join(f"{k} = {v:.4g}" for k, v in nb["groups"].items())
                lines.append(f"  {at}  existence by f*: {ex}")
        lines.append(self.verdict)
        return "\n".join(lines)


def locate_any(
    theta: Mapping[str, float],
    *,
    results=None,
    model=None,
    frequencies: Sequence[float] | None = None,
    amplitude: float | None = None,
    fit_threshold: float = DEFAULT_FIT_THRESHOLD,
    verdict_outputs: Sequence[str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> GenericLocateResult:
    """Place a physical design of any model on its map (see the module docstring).

    Parameters
    ----------
    theta : mapping
        Every parameter of the model [SI], > 0.
    results : path or GroupMap, optional
        A generic sweep file: the model, the experiment's options and (default) the test
        frequencies come from it, and its neighbouring grid nodes are listed.
    model : ModelCard, str, optional
        The model (``FILE.py:NAME`` or a library name); with ``results`` optional (it must
        be the file's).
    frequencies : sequence of float, optional
        Test frequencies f* (default: the map's; required without ``results``).
    amplitude : float, optional
        A_u* (default: the map's experiment, else the card's).
    fit_threshold : float
        FIT [%] for the verdict.
    verdict_outputs : sequence of str, optional
        Outputs the verdict is judged on (default all of the card's FIT outputs).
    progress : callable, optional

    Returns
    -------
    GenericLocateResult

    Raises
    ------
    ParameterError
        Unknown or missing parameters, a model that is not the map's, no frequencies, a
        threshold above 100, an unknown verdict output (one line each).

    Examples
    --------
    >>> from symhyd.identification.locate_any import locate_any
    >>> r = locate_any({"M": 14, "D": 3200, "L": 0.075, "A+": 7e-4, "A-": 5.4e-4,
    ...                 "b": 5.3e8, "C": 1.6e-4, "P": 7e6, "K": 1e3},
    ...                model="cylinder-spring-load", frequencies=[0.3])
    >>> sorted(r.groups)
    ['A*', 'D*', 'K*', 'P*']
    """
    from symhyd.design.group_map import GroupMap
    from symhyd.design.map_file import map_model_for
    from symhyd.design.map_model import from_card
    from symhyd.models import card_of

    t0 = time.perf_counter()
    say = progress or (lambda _m: None)
    gmap = None
    if results is not None:
        gmap = results if isinstance(results, GroupMap) else GroupMap.open(results, "--results")
        if not gmap.is_generic:
            raise ParameterError(
                f"--results {gmap.source!r} is the paper's D*A*P* map: locate it without "
                "--model FILE.py:NAME"
            )
        mm = map_model_for(gmap, model)
    elif model is not None:
        mm = from_card(card_of(model))
    else:
        raise ParameterError("locate: give --results (a generic sweep file) or --model")
    th = mm.theta_mapping(theta)
    settings = gmap.settings() if gmap is not None else {}
    if amplitude is not None:
        settings["amplitude"] = float(amplitude)
    amp = float(settings.get("amplitude", mm.card.amplitude))
    if frequencies is None:
        if gmap is None:
            raise ParameterError("--freq: give the test frequencies f* (no --results map)")
        frequencies = list(gmap.freqs)
    freqs = sorted(float(f) for f in frequencies)
    if not freqs or any(not (math.isfinite(f) and f > 0) for f in freqs):
        raise ParameterError(f"--freq: every f* must be finite and > 0, got {frequencies!r}")
    if not (math.isfinite(fit_threshold) and -1e6 < fit_threshold <= 100):
        raise ParameterError(f"--fit-threshold = {fit_threshold!r} is out of range: <= 100")
    outputs = tuple(mm.card.fit_output_names)
    if verdict_outputs is not None:
        verdict_outputs = tuple(verdict_outputs)
        bad = [o for o in verdict_outputs if o not in outputs]
        if bad or not verdict_outputs:
            raise ParameterError(
                f"--verdict-outputs: unknown or empty {bad}; allowed {list(outputs)}"
            )
    groups = mm.group_values(th)
    scales = mm.scale_values(th)
    Ts = scales["T_s"]
    model_ = mm.card.model
    driven = model_.input_names[mm.card.driven_input_index]
    ukey = "U_s" if len(model_.inputs) == 1 else f"U_s[{driven}]"
    rows = []
    for f in freqs:
        say(f"locate: f* = {f:g} (f = {f / Ts:.4g} Hz)")
        pr = mm.run_point(groups, f, **settings)
        te = pr.escape_time
        rows.append(
            FrequencyRow(
                fstar=f,
                f_hz=f / Ts,
                exists=bool(pr.exists),
                escape_time_s=None if te is None else te * Ts,
                escape_reason=pr.escape_reason,
                fit={k: _none(v) for k, v in pr.fit.items()},
            )
        )
    unit = mm.scale_units.get(ukey, "")
    sentence = verdict(rows, fit_threshold, amp, amp * scales[ukey], verdict_outputs, unit=unit)
    res = GenericLocateResult(
        model=mm.name,
        theta=th,
        groups={mm.group_symbols[g]: v for g, v in groups.items()},
        scales=scales,
        amplitude_star=amp,
        amplitude=amp * scales[ukey],
        amplitude_unit=unit,
        fit_threshold=float(fit_threshold),
        frequencies=rows,
        verdict=sentence + " " + per_output_bands(rows, fit_threshold),
    )
    if gmap is not None:
        res.neighbours = _neighbours(gmap, mm, groups)
    res.wall_time = time.perf_counter() - t0
    return res


def _neighbours(gmap, mm, groups: dict) -> list:
    """The grid nodes of the cell around the point (the nearest end outside the grid)."""
    import itertools

    picks, outside = [], False
    for name, vals in zip(gmap.names, gmap.axes, strict=True):
        v = groups[name]
        if len(vals) == 1 or v <= vals[0] or v >= vals[-1]:
            outside = outside or not (vals[0] * (1 - 1e-9) <= v <= vals[-1] * (1 + 1e-9))
            picks.append([int(np.argmin(np.abs(vals - v)))])
        else:
            k = int(np.searchsorted(vals, v))
            picks.append([k - 1, k])
    out = []
    for idx in itertools.product(*picks):
        fr = []
        for m, f in enumerate(gmap.freqs):
            cell = (*idx, m)
            fr.append(
                {
                    "fstar": float(f),
                    "exists": bool(gmap.data["exists"][cell] >= 0.5),
                    "fit": {
                        o: _none(gmap.data[gmap.quantities[o]][cell]) for o in gmap.fit_outputs()
                    },
                }
            )
        at = {
            mm.group_symbols[n]: float(a[i])
            for n, a, i in zip(gmap.names, gmap.axes, idx, strict=True)
        }
        out.append({"groups": at, "outside_grid": outside, "frequencies": fr})
    return out
