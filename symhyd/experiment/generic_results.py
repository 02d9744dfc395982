"""The results of a sweep of any model's groups: a chunk's and the grid's, and the file.

:func:`layout_of` gives the records one chunk of :mod:`symhyd.experiment.generic_sweep`
returns (and its checkpoint holds); :class:`GenericSweep` the whole grid, written to NetCDF
with the card, the group formulas and the per-point diagnostics (:data:`DIAGNOSTICS`).
The FIT variables take the card's names (:meth:`~symhyd.models.card.ModelCard.fit_variable`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from symhyd.errors import ParameterError
from symhyd.experiment.store import DATA_VARS, RecordLayout, _chunk_from_dataset, grid_dataset

__all__ = [
    "DIAGNOSTICS",
    "FREQ",
    "GenericSweep",
    "fit_variables",
    "layout_of",
    "parse_axis",
    "read_previous",
]

#: Name of the frequency axis.
FREQ = "freq"

#: Per-point diagnostics of a sweep: name -> (fill value, units, long_name), as the paper file.
DIAGNOSTICS: dict[str, tuple] = {
    k: (DATA_VARS[k][1], *DATA_VARS[k][2:]) for k in ("steps", "rhs_evals", "wall_time", "cpu_time")
}


def fit_variables(card) -> tuple[str, ...]:
    """The data variable of each of the card's FIT outputs (``fit_s``, ...)."""
    return tuple(card.fit_variable(k) for k in card.fit_output_names)


def layout_of(card, axes: tuple[str, ...]) -> RecordLayout:
    """The records of a sweep of ``card`` over ``axes``: existence, escape, FITs, diagnostics.

    Examples
    --------
    >>> from symhyd.models import get_card
    >>> layout_of(get_card("cylinder"), ("D", "freq")).names[:3]
    ('exists', 'escape_time', 'escape_reason')
    """
    return layout_of_variables(fit_variables(card), axes)


def layout_of_variables(fit_variables: tuple[str, ...], axes: tuple[str, ...]) -> RecordLayout:
    """:func:`layout_of` from the FIT outputs' data variables (no card needed)."""
    fits = tuple((v, "float", math.nan) for v in fit_variables)
    diag = tuple(
        (k, "int" if isinstance(f, int) else "float", f) for k, (f, _, _) in DIAGNOSTICS.items()
    )
    head = (
        ("exists", "bool", False),
        ("escape_time", "float", math.nan),
        ("escape_reason", "str", ""),
    )
    return RecordLayout(tuple(axes), (*head, *fits, *diag))


@dataclass
class GenericSweep:
    """A grid over groups of a card and test frequencies.

    Attributes
    ----------
    model : str
        The model's name (a library model's registry name).
    model_spec : str
        What loads the card again (a library name or ``FILE.py:NAME``; ``""`` for a card
        given by value).
    card : dict
        :meth:`ModelCard.as_dict`.
    groups : tuple of Group
        Every group of the card's scaling.
    axes : dict
        Axis (group parameter name or ``"freq"``) -> values, in array order.
    held : dict
        Groups not swept (parameter name -> value).
    fit_outputs : tuple of str
        The outputs of the last axis of ``fit``.
    exists, escape_time, escape_reason, fit : ndarray
        Results (escape_time NaN: no escape; escape_reason None: none; fit [%]).
    diagnostics : dict
        Per point (:data:`DIAGNOSTICS`): integrator steps, right-hand-side evaluations,
        wall-clock and CPU time [s].
    fit_variables : tuple of str
        The data variable of each FIT output in the file (the card's
        :meth:`~symhyd.models.card.ModelCard.fit_variable`).
    representation : str
        ``"nondimensional"`` (θ_special) or ``"original"`` (a physical θ; results in scaled
        units either way).
    computed, reused : int
    elapsed_s : float
    executor, settings_key : str
    options : dict
        The experiment's settings (amplitude, periods, tolerances, method), recorded so that
        a later command simulates a point as this sweep did.
    """

    model: str
    model_spec: str
    card: dict
    groups: tuple
    axes: dict
    held: dict
    fit_outputs: tuple
    exists: np.ndarray
    escape_time: np.ndarray
    escape_reason: np.ndarray
    fit: np.ndarray
    computed: int = 0
    reused: int = 0
    elapsed_s: float = 0.0
    executor: str = "serial"
    settings_key: str = ""
    long_names: dict = field(default_factory=dict)
    diagnostics: dict = field(default_factory=dict)
    fit_variables: tuple = ()
    representation: str = "nondimensional"
    options: dict = field(default_factory=dict)

    def coord(self, axis: str) -> str:
        """The coordinate name of an axis (``"K"`` -> ``"Kstar"``)."""
        if axis == FREQ:
            return FREQ
        return next(g.coord for g in self.groups if g.parameter == axis)

    def label(self, axis: str) -> str:
        """The group label of an axis (``"K"`` -> ``"K*"``)."""
        if axis == FREQ:
            return "f*"
        return next(g.label for g in self.groups if g.parameter == axis)

    def to_dataset(self):
        """An :class:`xarray.Dataset` with the axes as coordinates (units "1")."""
        formulas = {g.parameter: f"{g.label} = {g.formula}" for g in self.groups}
        formulas[FREQ] = "f*, test frequency of the input A_u* sin(2 pi f* t*)"
        formulas.update(self.long_names)
        dims = tuple(self.coord(a) for a in self.axes)
        coords = {
            self.coord(a): (np.asarray(v, dtype=float), formulas[a]) for a, v in self.axes.items()
        }
        reason = np.where(self.escape_reason == None, "", self.escape_reason)  # noqa: E711
        names = self.fit_variables or tuple(f"fit_{k}" for k in self.fit_outputs)
        arrays = {
            "exists": np.asarray(self.exists, dtype=bool),
            "escape_time": self.escape_time,
            "escape_reason": reason.astype(str),
            **{var: self.fit[..., i] for i, var in enumerate(names)},
            **{k: self.diagnostics[k] for k in DIAGNOSTICS if k in self.diagnostics},
        }
        described = {
            "escape_reason": "face of Omega crossed at t*_e; '' if none",
            **{
                var: f"FIT of the linearized {k} against the nominal {k} on [0, T_e]"
                for k, var in zip(self.fit_outputs, names, strict=True)
            },
        }
        groups = {
            g.coord: {"parameter": g.parameter, "label": g.label, "formula": g.formula}
            for g in self.groups
        }
        attrs = {
            "model": self.model,
            "model_spec": self.model_spec,
            "card": json.dumps(self.card),
            "groups": json.dumps(groups),
            "fit_outputs": json.dumps(list(self.fit_outputs)),
            "fit_variables": json.dumps(list(names)),
            **{f"held_{self.coord(k)}": v for k, v in self.held.items()},
            "computed": self.computed,
            "reused": self.reused,
            "elapsed_s": self.elapsed_s,
            "executor": self.executor,
            "settings_key": self.settings_key,
            "representation": self.representation,
            # What a later command needs to simulate a point as this sweep did.
            "experiment_options": json.dumps(self.options),
        }
        return grid_dataset(dims, coords, arrays, attrs, described)

    def to_netcdf(self, path) -> Path:
        """Write :meth:`to_dataset` to ``path`` (NetCDF4, atomically, CF attributes)."""
        from symhyd.experiment.store import write_results

        return write_results(self.to_dataset(), path)


def parse_axis(text: str) -> tuple[str, list[float]]:
    """``"K*=0:5:11"`` (START:STOP:NUM, ends included), ``"c=0.01:1:9:log"`` (NUM values
    spaced evenly in log) or ``"K*=0,0.5,5"`` -> ``("K*", [values])``; the name is resolved
    against a card later.

    Raises
    ------
    ParameterError
        A malformed specification (one line naming ``--axis``).
    """
    if "=" not in text:
        raise ParameterError(f"--axis {text!r}: write NAME=START:STOP:NUM[:log] or NAME=V1,V2,...")
    name, spec = (s.strip() for s in text.split("=", 1))
    try:
        if ":" in spec:
            parts = spec.split(":")
            log = len(parts) == 4 and parts[3].strip().lower() == "log"
            if len(parts) not in (3, 4) or (len(parts) == 4 and not log):
                raise ValueError
            start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 1 or start > stop or (log and start <= 0):
                raise ValueError
            values = list(np.geomspace(start, stop, n) if log else np.linspace(start, stop, n))
        else:
            values = [float(v) for v in spec.split(",") if v.strip()]
    except ValueError:
        raise ParameterError(
            f"--axis {text!r}: {name} must be START:STOP:NUM (NUM >= 1, START <= STOP), "
            "START:STOP:NUM:log (START > 0) or a comma list of numbers"
        ) from None
    if not values or not name:
        raise ParameterError(f"--axis {text!r}: no values")
    return name, values


def read_previous(out: Path, keys, layout: RecordLayout, dims):
    """A finished ``out`` of the same settings and its points as one chunk of records
    (``keys``: the settings key and its aliases; ``dims``: the file's dimension of each
    axis); refused (one line) if it holds other settings. Its grid may differ: the sweep
    reuses its points by value."""
    import xarray as xr

    try:
        with xr.open_dataset(out, engine="netcdf4") as ds:
            ds.load()
    except Exception:  # noqa: BLE001 - any unreadable file: refuse with one line
        raise ParameterError(
            f"--out {str(out)!r} exists but is not a readable sweep; rerun with "
            f"--no-resume to overwrite it, or choose another --out"
        ) from None
    if ds.attrs.get("settings_key") not in keys or tuple(ds["exists"].dims) != tuple(dims):
        raise ParameterError(
            f"--out {str(out)!r} holds results of other settings (model, axes, groups, "
            f"tolerances, ...); rerun with --no-resume to overwrite it, or choose another --out"
        )
    return ds, _chunk_from_dataset(ds, layout, dims)
