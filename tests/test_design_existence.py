"""Design results that leave Ω are never shown as designs (issue 13, item 7).

Independent truths: Ω itself (0 <= p± <= P, |s| < L/2), checked in the test on the raw
trajectories with numpy; the mapped bound A* <= A-_max/A+ = 0.0016/0.0021 typed from the
paper; the undershoot recomputed here from the samples before the first one outside Ω.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from symhyd.design.closed_loop import disturbance_response
from symhyd.design.problem import DesignProblem, InfeasibleDesign, map_constraints

PAPER_THETA = (100.0, 11000.0, 14.4, 0.0021, 0.0016, 5.3e8, 1.8e-4, 14e6)


def _small(seed: int, **kw):
    from symhyd.design.settings import DesignSettings, ObjectiveSettings

    obj = ObjectiveSettings(n_initial_states=3, seed=seed, n_time=201, horizon=30.0)
    return DesignSettings(grid_n=2, n_starts=1, objective=obj, **kw)


def _pressures_over_P(objective, th) -> np.ndarray:
    x = objective.trajectories(th)  # (K, 4, n): s*, v*, p+*, p-*
    return x[:, 2:4, :] / th[2]


def test_existence_is_a_constraint_of_step1():
    from symhyd.design.search import step1

    # Seed 0, three starts, no holding constraint: at A* = 0.5 a pressure leaves [0, P*],
    # at larger A* it does not, while the objective alone prefers the lowest A*.
    pr = DesignProblem(require_disturbance_holding=False)
    free = step1(_small(0, require_existence=False, problem=pr))
    p_free = _pressures_over_P(free["objective"], free["theta_star"])
    assert p_free.max() > 1.0  # the objective's own optimum leaves Ω
    assert not free["existence"]["optimum_stays_in_omega"]
    s1 = step1(_small(0, problem=pr))
    p = _pressures_over_P(s1["objective"], s1["theta_star"])
    assert p.min() >= 0.0 and p.max() <= 1.0 + 1e-9
    assert s1["existence"]["optimum_stays_in_omega"] and s1["existence"]["feasible_in_box"]
    assert s1["theta_star"][1] > free["theta_star"][1] + 0.01  # pushed to a larger A*
    assert s1["nlp"]["active"]["existence"] == "active"


def test_no_feasible_point_is_reported_and_refused_for_step2():
    from symhyd.design.search import step1
    from symhyd.design.workflow import run_design

    s1 = step1(_small(4))  # seed 4: some start leaves Ω everywhere in the box
    assert not s1["existence"]["feasible_in_box"]
    assert not s1["existence"]["optimum_stays_in_omega"]
    assert s1["existence"]["least_p_max_over_P_on_grid"] > 1.0
    with pytest.raises(InfeasibleDesign, match="numerical existence"):
        run_design(_small(4, step2_design="optimum"))


def test_search_box_edge_is_named():
    from symhyd.design.search import search_box_edges

    bounds = map_constraints(DesignProblem())
    assert abs(bounds.Astar.mapped_upper - 0.0016 / 0.0021) < 1e-12  # A- <= 0.0016 m^2
    edge = search_box_edges((bounds.Dstar.search_upper, 0.6, 0.03), bounds)
    assert len(edge) == 1 and edge[0].startswith("D* = 11.2006 at the upper search limit")
    # A constraint, not the box, sets A*'s upper end: not an edge. An interior D*: none.
    assert search_box_edges((5.0, bounds.Astar.search_upper, 0.03), bounds) == []
    moved = map_constraints(replace(DesignProblem(), search_Dstar=(0.0006, 50.0)))
    assert "D* = 50" in search_box_edges((50.0, 0.6, 0.03), moved)[0]


def _first_outside(x, theta) -> int:
    # Ω = (-L/2, L/2) x R x [0, P]^2, typed here.
    L, P = theta[2], theta[7]
    out = (np.abs(x[:, 0]) >= L / 2) | (x[:, 2:4] < 0).any(axis=1) | (x[:, 2:4] > P).any(axis=1)
    return int(np.argmax(out)) if out.any() else len(x)


def test_undershoot_only_up_to_the_escape_and_labelled():
    r = disturbance_response("linear", PAPER_THETA, 0.0345, 20000.0, horizon_star=60.0)
    k = _first_outside(r.x, PAPER_THETA)
    assert 1 < k < len(r.t)  # +20 kN pushes p- above P: the response leaves Ω
    s = r.x[:k, 0]
    assert r.undershoot == pytest.approx(max(0.0, float(np.max(-(s - s[0])))), abs=1e-15)
    whole = max(0.0, float(np.max(-(r.x[:, 0] - r.x[0, 0]))))
    assert whole > r.undershoot  # the old value counted the motion outside Ω
    assert "escape" in r.undershoot_span and f"{r.t[k]:.3g}" in r.undershoot_span


def test_figure6_marks_every_escape():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from symhyd.design.outputs import _plot_response

    r = disturbance_response("nominal", PAPER_THETA, 0.0128, 20000.0, horizon_star=60.0)
    k = _first_outside(r.x, PAPER_THETA)
    fig, ax = plt.subplots()
    _plot_response(ax, r.t, 1e3 * r.x[:, 0], r, "-", "k", 1.4, "x")
    crosses = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 1 and crosses[0].get_xdata()[0] == pytest.approx(r.t[k])
    solid = ax.get_lines()[0]
    assert len(solid.get_xdata()) == k  # full strength only while in Ω
    plt.close(fig)
