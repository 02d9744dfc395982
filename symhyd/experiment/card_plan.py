"""What the compiled experiment needs of a card, as plain data: a warm worker imports no sympy.

A :class:`~symhyd.models.card.ModelCard` is a sympy object (its declaration), so a process
that builds one imports sympy (about half a second, on the critical path of every sweep's
start: once before the pool's workers fork, once on each Dask worker). The C experiment of
:func:`symhyd.experiment.generic_points.compiled_points` uses only numbers, names and
casadi functions derived from it: θ's order and unity set, x(0)(θ) and the operating point
(as the source ``sympy.lambdify`` printed, kept by :mod:`symhyd.cache`), the state scale,
Ω's margins, the linearization, the right-hand side, the output matrix, the library's key,
the faces of Ω. :class:`CardPlan` holds exactly those; :func:`card_plan` builds it from a
card and :func:`library_plan` keeps a library card's on disk, so that a warm process gets
it without building the card. The plan's functions are the card's own (the same casadi
graphs, the same printed source), so both give the same numbers bit for bit
(``tests/test_paper_sweep_reference.py`` runs the sweep through the plan).

Nothing here imports sympy.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from symhyd.errors import ParameterError

__all__ = [
    "ONE_SIDED",
    "CardPlan",
    "library_plan",
    "linear_rows_of",
    "mapped",
    "reference_rows",
    "stored_plan",
    "theta_special",
]

#: The one-sided opening of a switching state where the AD linearization is taken.
ONE_SIDED = 1e-15


_MAPS: dict = {}


def mapped(fn, k: int):
    """``fn.map(k)`` of a casadi Function, kept for the sizes a process meets again (a
    sweep's chunks have a few; building a map costs about as much as calling it)."""
    key = (id(fn), k)
    hit = _MAPS.get(key)
    if hit is None or hit[0] is not fn:
        if len(_MAPS) > 256:
            _MAPS.clear()
        hit = _MAPS[key] = (fn, fn.map(k))
    return hit[1]


def linear_rows_of(theta, *, symbolic, automatic, operating, switching, n_states, n_inputs,
                   driven, opening=ONE_SIDED):  # fmt: skip
    """(A (k, n, n), B (k, n, m), x_op (k, n), u_op (k, m)) of the linearization at the
    rows of ``theta`` (k, q): ``symbolic(θ) -> (A, B, C, D)`` at (center of Ω, u = 0) if
    given, else ``automatic(x, u, θ)`` (AD) at the reference point: the center of Ω
    (``operating(θ)``), the ``switching`` states that are 0 there at ``opening`` and the
    ``driven`` input at ``opening``. One mapped casadi call each."""
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    k, n, nu = len(theta), n_states, n_inputs
    x_op, u_op = reference_rows(
        theta, operating, switching, n, nu, driven, 0.0 if symbolic is not None else opening
    )
    if symbolic is not None:
        A, B, _, _ = mapped(symbolic, k)(theta.T)
    else:
        A, B, _, _ = mapped(automatic, k)(x_op.T, u_op.T, theta.T)
    A_all = np.array(A, dtype=float).reshape(n, k, n).transpose(1, 0, 2)
    B_all = np.array(B, dtype=float).reshape(n, k, nu).transpose(1, 0, 2)
    return A_all, B_all, x_op, u_op


def reference_rows(theta, operating, switching, n_states, n_inputs, driven, opening):
    """(x_op (k, n), u_op (k, m)) of :func:`linear_rows_of` at the rows of ``theta``."""
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    k = len(theta)
    x_op = _rows(operating, theta, n_states)
    sw = list(switching)
    if sw and opening:
        sub = x_op[:, sw]
        x_op[:, sw] = np.where(sub == 0.0, opening, sub)
    u_op = np.zeros((k, n_inputs))
    if opening:
        u_op[:, driven] = opening
    return x_op, u_op


def _rows(fn, theta: np.ndarray, n: int) -> np.ndarray:
    """``fn(θ)`` (n values; a lambdified function of one vector) at each row of ``theta``
    (k, q), as (k, n): one call on the columns where its arithmetic broadcasts over them
    (a sweep's chunk: 4 ms -> 0.1 ms for 373 rows), else row by row. The first row is
    also evaluated alone and must come out the same, bit for bit, or the rows are."""

    def one(row):
        return np.broadcast_to(np.asarray(fn(row), dtype=float), (n,))

    k = len(theta)
    out = np.empty((k, n))
    try:
        vals = fn(theta.T)
        if len(vals) == n:
            for j, v in enumerate(vals):
                out[:, j] = np.broadcast_to(np.asarray(v, dtype=float), (k,))
            if np.array_equal(out[0], one(theta[0]), equal_nan=True):
                return out
    except (TypeError, ValueError, IndexError):
        pass
    for i in range(k):
        out[i] = one(theta[i])
    return out


def theta_special(name: str, names, unity, values) -> np.ndarray:
    """θ_special in the order ``names``: 1 for the ``unity`` parameters, ``values[n]`` (a
    group's value, keyed by parameter name) for the others; names not in ``names`` are
    ignored. ``name``: the model's, for the error."""
    unity = set(unity)
    missing = [n for n in names if n not in unity and n not in values]
    if missing:
        raise ParameterError(f"model {name!r}: no value for group(s) of {missing}")
    return np.array([1.0 if n in unity else float(values[n]) for n in names], dtype=float)


@dataclass(frozen=True)
class CardPlan:
    """A card's compiled experiment as plain data (picklable; no sympy to use it).

    Attributes
    ----------
    name : str
        The card's name (for messages).
    parameter_names : tuple of str
        θ's order.
    unity : tuple of str
        The unity set (θ_special = 1 there).
    groups : tuple of str
        The experiment's group parameters, in parameter order.
    fit_output_names : tuple of str
        The outputs FIT compares.
    fit_variables : tuple of str
        The data variable of each (``fit_s``, ...).
    amplitude : float
        The driven input's scaled amplitude A_u*.
    n_states, n_inputs, driven_input_index : int
    library_key : str
        The compiled library's key (:func:`symhyd.numeric.rosenbrock.source.model_key`).
    face_names : tuple of str
        Ω's faces, the margins' order.
    open_faces : tuple of bool
        Faces whose margin must be > 0 inside (else >= 0).
    x0_source, operating_source : str
        x(0)(θ) and the center of Ω's box (the operating point) as lambdify printed them.
    x_scale, margins, symbolic, automatic, rhs, output_matrix : casadi.Function or None
        θ -> x_s; (x, θ, x_s, eps) -> margins; the symbolic linearization (None where the
        one-sided gains differ) and the AD one; (x, u, θ) -> f; θ -> C (None: outputs not
        linear in x).
    switching : tuple of int
        States in a condition of the right-hand side.
    output_rows : tuple of int
        The FIT outputs' rows of ``output_matrix``.
    """

    name: str
    parameter_names: tuple
    unity: tuple
    groups: tuple
    fit_output_names: tuple
    fit_variables: tuple
    amplitude: float
    n_states: int
    n_inputs: int
    driven_input_index: int
    library_key: str
    face_names: tuple
    open_faces: tuple
    x0_source: str
    operating_source: str
    x_scale: Any
    margins: Any
    symbolic: Any
    automatic: Any
    rhs: Any
    output_matrix: Any
    switching: tuple
    output_rows: tuple

    @property
    def x0(self):
        """x(0)(*θ) (the card's :meth:`~symhyd.models.card.ModelCard.x0` function)."""
        return _function(self.x0_source, "initial_state")

    @property
    def operating(self):
        """The center of Ω's box as a function of θ (one vector argument)."""
        return _function(self.operating_source, "operating_point")

    def theta_of(self, values) -> np.ndarray:
        """θ_special in parameter order: 1 for unity, the group value otherwise."""
        return theta_special(self.name, self.parameter_names, self.unity, values)

    def inside(self, m: np.ndarray) -> np.ndarray:
        """Row-wise inside test of margins (N, f)."""
        from symhyd.numeric.defaults import inside_margins

        return inside_margins(m, self.open_faces)

    def library(self, general: bool = False, problem_factory=None):
        """The compiled Rosenbrock library, specialised to θ_special (``general``: nothing
        specialised). ``problem_factory()`` builds the scaled problem if its C source is not
        on disk yet."""
        from symhyd.numeric.rosenbrock import load_library
        from symhyd.numeric.signals import Sine

        unity = set(self.unity)
        fixed = (
            () if general else tuple(i for i, n in enumerate(self.parameter_names) if n in unity)
        )
        lib, _ = load_library(self.library_key, Sine, None, problem_factory, fixed)
        return lib

    def linear_all(self, theta: np.ndarray):
        """(A, B, c, Cy) at the k rows of ``theta``: the linearization x̂' = A x̂ + B u + c of
        the driven input, and the FIT outputs' rows of C (None for outputs not linear in
        x); the casadi functions mapped over the rows."""
        k = len(theta)
        A_all, B_full, x_op, u_op = linear_rows_of(
            theta, symbolic=self.symbolic, automatic=self.automatic, operating=self.operating,
            switching=self.switching, n_states=self.n_states, n_inputs=self.n_inputs,
            driven=self.driven_input_index,
        )  # fmt: skip
        f_op = np.array(mapped(self.rhs, k)(x_op.T, u_op.T, theta.T)).T
        c_all = f_op - np.einsum("kij,kj->ki", A_all, x_op) - np.einsum("kij,kj->ki", B_full, u_op)
        B_all = B_full[:, :, self.driven_input_index]
        Cy = None
        if self.output_matrix is not None:
            C = np.array(mapped(self.output_matrix, k)(theta.T))
            Cy = C.reshape(C.shape[0], k, self.n_states).transpose(1, 0, 2)
            Cy = np.ascontiguousarray(Cy[:, list(self.output_rows), :])
        return A_all, B_all, c_all, Cy


@cache
def _function(src: str, kind: str):
    from symhyd.cache import function_of_source

    return function_of_source(src, kind)


_STORED: dict[tuple, CardPlan] = {}


def stored_plan(parts: tuple, build) -> CardPlan:
    """The plan stored on disk under ``parts`` (:mod:`symhyd.cache`), or ``build()``'s.

    ``("library", name)`` keys a library card by name (the cache key holds the code's
    hash, so it is fresh); ``("card", digest)`` a card by its content
    (:func:`symhyd.experiment.generic.store_plan`, which the parent of a sweep calls so
    that its workers find it). Either way a hit builds no card and imports no sympy.
    """
    plan = _STORED.get(parts)
    if plan is None:
        from symhyd.cache import cached

        plan = _STORED[parts] = cached("card_plan", parts, build)
    return plan


def library_plan(name: str, build) -> CardPlan:
    """The plan of the library card ``name`` (:func:`stored_plan`); ``build()`` makes it on
    a miss (:func:`symhyd.experiment.generic.card_plan` of the card)."""
    return stored_plan(("library", name), build)
