"""Sweeps of a library variant: its experiment on a grid of (D*, A*, P*, f*) and extra groups.

The sweep of any card's groups (:func:`symhyd.experiment.generic_sweep.run_generic_sweep`:
chunks in C, local workers, checkpoints in ``<out>.partial/``, resume, worker-loss
recovery) on the variant's card, with the axes D*, A*, P*, f* and the swept extra groups in
that order, the other extra groups at :data:`~symhyd.paper.experiment.variants.GROUP_DEFAULTS`
and tau* = 0 as the variant without the servo valve
(the card's singular limit, :func:`symhyd.experiment.generic.card_limit`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symhyd.paper.experiment.variants import (
    DEFAULT_VARIANT_METHOD,
    GROUP_FORMULAS,
    group_key,
    registry_name,
    resolve_groups,
)

__all__ = ["AXES", "VariantSweep", "run_variant_sweep"]

AXES = ("Dstar", "Astar", "Pstar", "freq")
#: The generic sweep's axis (a group's parameter) of each of the paper's axes.
_PAPER_AXES = {"Dstar": "D", "Astar": "A-", "Pstar": "P", "freq": "freq"}


@dataclass
class VariantSweep:
    """A grid over (D*, A*, P*, f*) and extra-group axes of one variant.

    Attributes
    ----------
    model : str
    axes : dict
        Axis name -> values, in array order: ``Dstar, Astar, Pstar, freq`` then the extra
        group axes (group name without the star).
    held : dict
        Extra groups not swept, at their values.
    exists : ndarray of bool
    escape_time : ndarray of float (NaN: no escape)
    escape_reason : ndarray of object (str or None)
    fit : ndarray (..., 4) of float
        FIT [%] of p_plus, p_minus, force (the card's ``f``), s.
    computed, reused : int
        Points computed by this run, and taken from a checkpoint or an earlier ``out``.
    elapsed_s : float
    executor : str
    settings_key : str
    generic : GenericSweep
        The sweep of the variant's card that computed it (its file format).
    """

    model: str
    axes: dict
    held: dict
    exists: np.ndarray
    escape_time: np.ndarray
    escape_reason: np.ndarray
    fit: np.ndarray
    computed: int = 0
    reused: int = 0
    elapsed_s: float = 0.0
    executor: str = "serial"
    settings_key: str = ""
    generic: object = None

    def to_dataset(self):
        """An :class:`xarray.Dataset` with the axes as coordinates (units "1"): the generic
        sweep's (the card, its group formulas and the model spec in the attributes)."""
        return self.generic.to_dataset()

    def to_netcdf(self, path) -> Path:
        """Write :meth:`to_dataset` to ``path`` (NetCDF4, atomically, CF attributes)."""
        return self.generic.to_netcdf(path)


def run_variant_sweep(
    model,
    Dstar: Sequence[float],
    Astar: Sequence[float],
    Pstar: Sequence[float],
    freq: Sequence[float],
    group_axes: Mapping[str, Sequence[float]] | None = None,
    groups: Mapping[str, float] | None = None,
    *,
    out: str | os.PathLike | None = None,
    workers: int = 1,
    resume: bool = True,
    chunk_size: int | None = None,
    progress=None,
    **options,
) -> VariantSweep:
    """:func:`~symhyd.paper.experiment.variants.run_variant_point` on the full grid of the axes.

    Parameters
    ----------
    model : PortHamiltonianModel or str
    Dstar, Astar, Pstar, freq : sequences of float
    group_axes : mapping group name -> values, optional
        Swept extra groups (``{"K*": [0, 0.5, 5]}``).
    groups : mapping, optional
        Extra groups held fixed (others at :data:`~symhyd.paper.experiment.variants.GROUP_DEFAULTS`).
    out, workers, resume, chunk_size, progress
        As :func:`~symhyd.experiment.generic_sweep.run_generic_sweep`.
    **options
        amplitude, periods, rtol, atol, boundary, method (default
        :data:`~symhyd.paper.experiment.variants.DEFAULT_VARIANT_METHOD`: a chunk's experiment in
        one C call per reduced model).

    Returns
    -------
    VariantSweep

    Raises
    ------
    ParameterError
        Bad groups, workers, chunk_size or out, a grid too large for memory, an ``out`` or
        a checkpoint of other settings, or another sweep writing ``out``.
    KeyboardInterrupt
        On Ctrl-C or SIGTERM; the finished chunks stay checkpointed, so a rerun resumes.
    """
    from symhyd.experiment.generic_sweep import run_generic_sweep
    from symhyd.models import card_of, get, names

    card = card_of(model)
    full = card.model
    name = registry_name(full)
    swept = {group_key(k): [float(v) for v in vs] for k, vs in (group_axes or {}).items()}
    held = resolve_groups(full, groups)
    for k, vs in swept.items():
        for v in vs:  # names and values checked up front
            resolve_groups(full, {k: v})
        held.pop(k, None)
    paper = {"Dstar": Dstar, "Astar": Astar, "Pstar": Pstar, "freq": freq}
    axes = {_PAPER_AXES[a]: [float(v) for v in vs] for a, vs in paper.items()}
    axes.update(swept)
    options = {**options, "method": options.get("method") or DEFAULT_VARIANT_METHOD}
    # A library model goes to the workers by name (they load its card once), another by value.
    target = name if name in names() and get(name) == full else card
    sw = run_generic_sweep(
        target,
        axes,
        held,
        out=out,
        workers=workers,
        resume=resume,
        chunk_size=chunk_size,
        progress=progress,
        long_names={k: v for k, v in GROUP_FORMULAS.items() if k in swept},
        **options,
    )
    back = {v: k for k, v in _PAPER_AXES.items()}
    return VariantSweep(
        model=name,
        axes={back.get(k, k): v for k, v in sw.axes.items()},
        held=dict(sw.held),
        exists=sw.exists,
        escape_time=sw.escape_time,
        escape_reason=sw.escape_reason,
        fit=sw.fit,
        computed=sw.computed,
        reused=sw.reused,
        elapsed_s=sw.elapsed_s,
        executor=sw.executor,
        settings_key=sw.settings_key,
        generic=sw,
    )
