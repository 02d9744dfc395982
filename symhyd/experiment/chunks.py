"""The one chunk runner of every sweep: a chunk of points on named axes -> its records.

A chunk is a list of tasks ``(flat, *values)``, the values in the order of the axes of a
:class:`~symhyd.experiment.store.RecordLayout`. :func:`run_chunk` runs it (in this
process, in a pool worker or on Dask) through a *point source*, the experiment that
gives the numbers:

* :class:`CardPoints`, the experiment of any card's groups
  (:func:`~symhyd.experiment.generic_points.compiled_points`, or
  :func:`~symhyd.experiment.generic_points.python_points` point by point);
* :class:`PointFunction`, a point function ``fn(*values, **options) -> PointResult``
  (the paper's ``run_point`` on the cylinder card's D*, A*, P*, f*); one that offers a
  whole-chunk C path (``fn.uses_compiled``, ``fn.compiled_chunk``) runs the chunk in
  one C call.

Either way :func:`run_chunk` builds the records of the layout: the axes, existence,
escape, the FITs, the diagnostics, and the chunk's CPU time split as its wall time.
"""

from __future__ import annotations

import contextlib
import json
import math
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from symhyd.experiment.store import (
    FIT_OUTPUTS,
    PAPER_LAYOUT,
    ChunkRecords,
    RecordLayout,
    _jsonable,
)

__all__ = [
    "COMPILED_OPTIONS",
    "CardPoints",
    "ChunkArrays",
    "PointFunction",
    "point_record",
    "run_chunk",
]

#: Name of the frequency axis (every sweep has one).
FREQ = "freq"

# The numerics are not thread-safe (cached casadi integrators hold work memory), and a
# Dask worker may run several tasks in threads: one chunk at a time per process. For
# parallelism on a cluster, start workers with one thread each (dask worker --nthreads 1).
_CHUNK_LOCK = threading.Lock()

#: The records' data variables that are not FITs.
_FIXED = frozenset(
    ("exists", "escape_time", "escape_reason", "steps", "rhs_evals", "wall_time", "cpu_time")
)


@dataclass
class ChunkArrays:
    """What a point source gives for a chunk, one entry a point (times in t*).

    ``fit`` (n, k) in the order of the layout's FIT variables; ``cpu_time`` None when the
    runner is to split the chunk's CPU time as ``wall_time``.
    """

    exists: np.ndarray
    escape_time: np.ndarray
    escape_reason: Sequence
    fit: np.ndarray
    steps: np.ndarray
    rhs_evals: np.ndarray
    wall_time: np.ndarray
    cpu_time: np.ndarray | None = None


def run_chunk(source, options: dict, tasks: Sequence[tuple]) -> ChunkRecords:
    """Run one chunk of tasks ``(flat, *values)`` through ``source``; its records.

    Parameters
    ----------
    source : CardPoints or PointFunction
        The experiment (``layout``, ``run(columns, options)``, optional ``warm_up``).
    options : dict
        The experiment's options.
    tasks : sequence of tuple
        ``(flat, *values)``, values in the order of ``source.layout.axes``.

    Returns
    -------
    ChunkRecords
        On ``source.layout``.

    Examples
    --------
    >>> import numpy as np
    >>> from symhyd.experiment.store import RecordLayout
    >>> def point(x, freq, **options):
    ...     return {"exists": x * freq < 1, "fit": {}}
    >>> layout = RecordLayout(("x", "freq"), (("exists", "bool", False),))
    >>> source = PointFunction(point, layout, fit_keys=())
    >>> run_chunk(source, {}, [(0, 0.5, 1.0), (1, 4.0, 1.0)]).exists.tolist()
    [True, False]
    """
    with _CHUNK_LOCK:
        return _run_chunk_unlocked(source, options, tasks)


def _run_chunk_unlocked(source, options, tasks) -> ChunkRecords:
    warm = getattr(source, "warm_up", None)
    if warm is not None:
        warm(options)
    layout = source.layout
    flat, *cols = (list(c) for c in zip(*tasks, strict=True))
    coords = {a: np.asarray(c, dtype=float) for a, c in zip(layout.axes, cols, strict=True)}
    c0 = time.process_time()
    a = source.run(coords, options)
    cpu = time.process_time() - c0
    wall = np.asarray(a.wall_time, dtype=float)
    if a.cpu_time is None:
        # The chunk's CPU time split in the proportions of its wall time.
        cpu_time = cpu * wall / (float(sum(wall.tolist())) or 1.0)
    else:
        cpu_time = np.asarray(a.cpu_time, dtype=float)
    names = set(layout.names)
    # The FIT variables: every data variable but the fixed ones, in the layout's order.
    fits = [n for n in layout.names if n not in _FIXED]
    columns = {
        "exists": np.asarray(a.exists, dtype=bool),
        "escape_time": np.asarray(a.escape_time, dtype=float),
        "escape_reason": np.asarray([str(x or "") for x in a.escape_reason], dtype=object),
        **{v: np.asarray(a.fit, dtype=float)[:, i] for i, v in enumerate(fits)},
        "steps": np.asarray(a.steps, dtype=np.int64),
        "rhs_evals": np.asarray(a.rhs_evals, dtype=np.int64),
        "wall_time": wall,
        "cpu_time": cpu_time,
    }
    return ChunkRecords(
        np.asarray(flat, dtype=np.int64),
        layout=layout,
        **coords,
        **{k: v for k, v in columns.items() if k in names},
    )


# --------------------------------------------------------------------------------------
# A card's groups
# --------------------------------------------------------------------------------------


def _card(target):
    from symhyd.models import get_card

    return get_card(target) if isinstance(target, str) else target


@dataclass(frozen=True)
class CardPoints:
    """The experiment of a card's groups on named axes (picklable: it goes to the workers).

    Attributes
    ----------
    target : ModelCard or str
        The card, or what loads it (a library name, ``FILE.py:NAME``).
    axes : tuple of str
        Group parameter names and :data:`FREQ`, in array order.
    held : dict
        The groups not on an axis (parameter name -> value).
    reduce : callable, optional
        ``reduce(card, zero) -> card`` for groups at 0.
    dims : tuple of str, optional
        The records' name of each axis (default ``axes``; the paper's ``Dstar`` for ``D``).
    plan_key : str, optional
        The key of the card's stored plan (:func:`symhyd.experiment.generic.store_plan`,
        called by the sweep's parent): a warm worker then runs the compiled chunks on it
        without building the card (no sympy import).
    """

    target: object
    axes: tuple
    held: Mapping = field(default_factory=dict)
    reduce: Callable | None = None
    dims: tuple | None = None
    plan_key: str = ""

    def _plan(self):
        from symhyd.experiment.card_plan import stored_plan

        def build():
            from symhyd.experiment.generic import card_plan

            return card_plan(_card(self.target))

        return stored_plan(("card", self.plan_key), build)

    def _problem(self):
        from symhyd.numeric.problem import scaled_problem
        from symhyd.numeric.signals import Sine

        return scaled_problem(_card(self.target).model, Sine)

    @property
    def layout(self) -> RecordLayout:
        from symhyd.experiment.generic_results import layout_of, layout_of_variables

        axes = tuple(self.dims or self.axes)
        if self.plan_key:
            return layout_of_variables(self._plan().fit_variables, axes)
        return layout_of(_card(self.target), axes)

    def run(self, coords: Mapping[str, np.ndarray], options: dict) -> ChunkArrays:
        cols = [coords[d].tolist() for d in (self.dims or self.axes)]
        points = []
        for values in zip(*cols, strict=True):
            vals = dict(zip(self.axes, values, strict=True))
            f = vals.pop(FREQ)
            points.append(({**self.held, **vals}, f))
        r = None
        if self.plan_key and options.get("method") == "rosenbrock":
            from symhyd.experiment.plan_points import plan_points

            r = plan_points(self._plan(), points, options, self._problem)
        if r is None:
            from symhyd.experiment.generic_points import compiled_points, python_points

            run = compiled_points if options.get("method") == "rosenbrock" else python_points
            r = run(_card(self.target), points, options, self.reduce)
        return ChunkArrays(
            r.exists, r.escape_time, r.escape_reason, r.fit, r.steps, r.rhs_evals, r.wall_time
        )


# --------------------------------------------------------------------------------------
# A point function
# --------------------------------------------------------------------------------------


def _get(result, name, default=None):
    if isinstance(result, Mapping):
        return result.get(name, default)
    return getattr(result, name, default)


def _num(v, default=math.nan) -> float:
    if v is None:
        return default
    try:
        return float(v)
    except (TypeError, ValueError):
        return default


def point_record(result, wall_time: float, fit_keys: Sequence[str]) -> dict:
    """A PointResult (or its ``as_dict()``) as plain numbers: existence, escape, the FIT of
    each of ``fit_keys`` (list ``"fit"``), steps, evaluations, wall time [s]."""
    fit = _get(result, "fit", None) or {}
    reason = _get(result, "escape_reason", None)
    return {
        "exists": bool(_get(result, "exists", False)),
        "escape_time": _num(_get(result, "escape_time", None)),
        "escape_reason": "" if reason is None else str(reason),
        "fit": [
            _num(fit.get(k) if isinstance(fit, Mapping) else getattr(fit, k, None))
            for k in fit_keys
        ],
        "steps": int(_num(_get(result, "steps", None), -1)),
        "rhs_evals": int(_num(_get(result, "rhs_evals", None), -1)),
        "wall_time": _num(_get(result, "wall_time", None), wall_time),
    }


def _function_name(fn: Callable) -> str:
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}"


#: Keyword options that a point function's whole-chunk C path (``fn.compiled_chunk``)
#: takes (backend and method chose the path); the options of one compiled point.
COMPILED_OPTIONS = (
    "amplitude",
    "periods",
    "rtol",
    "atol",
    "boundary",
    "boundary_tol",
    "fit_step",
    "representation",
    "base_theta",
)
_WARMED: set = set()


@dataclass(frozen=True)
class PointFunction:
    """A point function ``fn(*values, **options) -> PointResult`` on the axes of ``layout``.

    Attributes
    ----------
    fn : callable
        Module-level (it is pickled to the workers).
    layout : RecordLayout
        Default :data:`~symhyd.experiment.store.PAPER_LAYOUT` (the cylinder card's layout
        on D*, A*, P*, f*).
    fit_keys : tuple of str
        The FIT outputs of the layout's FIT variables, in their order (default those of
        :data:`~symhyd.experiment.store.PAPER_LAYOUT`).
    warmup : tuple, optional
        A cheap point run once per process and options before any timed point, so that
        one-time set-up (building casadi functions, ~1 s) does not land in the first
        points' wall_time.
    """

    fn: Callable
    layout: RecordLayout = PAPER_LAYOUT
    fit_keys: tuple = tuple(FIT_OUTPUTS)
    warmup: tuple | None = None

    def _in_one_c_call(self, options: dict) -> bool:
        # A point function may offer a whole-chunk C path through two attributes (the
        # paper's run_point does): ``uses_compiled(representation, backend, method)`` and
        # ``compiled_chunk(points, **options)``: the same result per point. Read as
        # attributes, so this generic layer imports no paper module.
        uses = getattr(self.fn, "uses_compiled", None)
        if uses is None or getattr(self.fn, "compiled_chunk", None) is None:
            return False
        return uses(
            options.get("representation", "nondimensional"),
            options.get("backend", "casadi"),
            options.get("method"),
        )

    def warm_up(self, options: dict) -> None:
        if self.warmup is None:
            return
        key = (_function_name(self.fn), json.dumps(_jsonable(options), sort_keys=True))
        if key in _WARMED:
            return
        _WARMED.add(key)
        names = self.layout.axes
        with contextlib.suppress(Exception):  # a failing warm-up shows again on a real point
            self.run({a: np.asarray([v]) for a, v in zip(names, self.warmup, strict=True)}, options)

    def run(self, coords: Mapping[str, np.ndarray], options: dict) -> ChunkArrays:
        points = list(zip(*(coords[a].tolist() for a in self.layout.axes), strict=True))
        if self._in_one_c_call(options):
            run = self.fn.compiled_chunk(
                points, **{k: options[k] for k in COMPILED_OPTIONS if k in options}
            )
            r = run.result
            return ChunkArrays(
                r.exists, r.escape_time, r.escape_reasons(), r.fit, r.steps, r.rhs_evals,
                run.wall_time,
            )  # fmt: skip
        recs, cpu = [], []
        for values in points:
            t0, c0 = time.perf_counter(), time.process_time()
            result = self.fn(*values, **options)
            c1 = time.process_time()
            recs.append(point_record(result, time.perf_counter() - t0, self.fit_keys))
            cpu.append(c1 - c0)
        n, k = len(recs), len(self.fit_keys)
        return ChunkArrays(
            np.array([r["exists"] for r in recs], dtype=bool),
            np.array([r["escape_time"] for r in recs], dtype=float),
            [r["escape_reason"] for r in recs],
            np.array([r["fit"] for r in recs], dtype=float).reshape(n, k),
            np.array([r["steps"] for r in recs], dtype=np.int64),
            np.array([r["rhs_evals"] for r in recs], dtype=np.int64),
            np.array([r["wall_time"] for r in recs], dtype=float),
            np.asarray(cpu, dtype=float),
        )
