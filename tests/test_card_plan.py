"""The reference point of a plan's linearization at many θ at once (card_plan.reference_rows).

The operating point is a lambdified function of one θ vector. A chunk evaluates it once on
all its rows where its arithmetic broadcasts; a function that does not broadcast, or that
broadcasts to something else (a sum over the whole array), must still give what it gives
row by row.
"""

from __future__ import annotations

import math

import numpy as np

from symhyd.experiment.card_plan import reference_rows

THETA = np.array([[1.0, 2.0, 0.5], [3.0, 0.25, 4.0], [0.1, 7.0, 2.0]])


def _row_by_row(fn, theta, n):
    return np.array([np.broadcast_to(np.asarray(fn(t), dtype=float), (n,)) for t in theta])


def test_broadcasting_not_broadcasting_and_wrongly_broadcasting_operating_points():
    def center(th):  # broadcasts: constants and elementwise arithmetic
        a, b, c = th
        return [0, (1 / 2) * a * b / c, np.sqrt(c)]

    def scalar_only(th):  # math.* needs one number per call
        return [0.0, math.sqrt(th[0]), th[1]]

    def summed(th):  # broadcasts, but to the sum over every row
        return [th.sum(), 0.0, 1.0]

    for fn in (center, scalar_only, summed):
        x_op, u_op = reference_rows(THETA, fn, (0,), 3, 2, 1, 1e-15)
        expected = _row_by_row(fn, THETA, 3)
        expected[:, 0] = np.where(expected[:, 0] == 0.0, 1e-15, expected[:, 0])
        assert np.array_equal(x_op, expected), fn.__name__
        assert np.array_equal(u_op, [[0.0, 1e-15]] * 3)
    # at the center of Ω (no opening: the symbolic linearization) nothing is moved
    x_op, u_op = reference_rows(THETA, center, (0,), 3, 2, 1, 0.0)
    assert np.array_equal(x_op, _row_by_row(center, THETA, 3)) and not u_op.any()
