"""Design results that leave Ω are never shown as designs (issue 13, item 7).

Independent truths: Ω itself (0 <= p± <= P, |s| < L/2), checked in the test on the raw
trajectories with numpy; the mapped bound A* <= A-_max/A+ = 0.0016/0.0021 typed from the
paper; the undershoot recomputed here from the samples before the first one outside Ω.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from symhyd.paper.design.closed_loop import disturbance_response
from symhyd.paper.design.problem import DesignProblem, InfeasibleDesign, map_constraints

PAPER_THETA = (100.0, 11000.0, 14.4, 0.0021, 0.0016, 5.3e8, 1.8e-4, 14e6)


def _small(seed: int, **kw):
    from symhyd.paper.design.settings import DesignSettings, ObjectiveSettings

    obj = ObjectiveSettings(n_initial_states=3, seed=seed, n_time=201, horizon=30.0)
    return DesignSettings(grid_n=2, n_starts=1, objective=obj, **kw)


def _pressures_over_P(objective, th) -> np.ndarray:
    x = objective.trajectories(th)  # (K, 4, n): s*, v*, p+*, p-*
    return x[:, 2:4, :] / th[2]


def test_existence_is_a_constraint_of_step1():
    from symhyd.paper.design.search import step1

    # Seed 0, three starts, no holding constraint: at A* = 0.5 a pressure leaves [0, P*],
    # at larger A* it does not, while the objective alone prefers the lowest A*.
    pr = DesignProblem(require_disturbance_holding=False)
    free = step1(_small(0, existence="off", problem=pr))
    p_free = _pressures_over_P(free["objective"], free["theta_star"])
    assert p_free.max() > 1.0  # the objective's own optimum leaves Ω
    assert not free["existence"]["optimum_stays_in_omega"]
    s1 = step1(_small(0, existence="all-samples", problem=pr))
    p = _pressures_over_P(s1["objective"], s1["theta_star"])
    assert p.min() >= 0.0 and p.max() <= 1.0 + 1e-9
    assert s1["existence"]["optimum_stays_in_omega"] and s1["existence"]["feasible_in_box"]
    assert s1["theta_star"][1] > free["theta_star"][1] + 0.01  # pushed to a larger A*
    assert s1["nlp"]["active"]["existence"] == "active"


def test_no_feasible_point_is_reported_and_refused_for_step2():
    from symhyd.paper.design.search import step1
    from symhyd.paper.design.workflow import run_design

    # The old constraint, every sampled free response in Ω, is infeasible (READING-NOTES
    # §6); seed 4: some start leaves Ω everywhere in the box.
    s1 = step1(_small(4, existence="all-samples"))
    assert not s1["existence"]["feasible_in_box"]
    assert not s1["existence"]["optimum_stays_in_omega"]
    assert s1["existence"]["least_p_max_over_P_on_grid"] > 1.0
    with pytest.raises(InfeasibleDesign, match="numerical existence"):
        run_design(_small(4, existence="all-samples", step2_design="optimum"))


def _test_response_faces(th, f: float) -> tuple[float, float, float, bool]:
    """The design's own test response, simulated here: (max |s*|, min p*/P*, max p*/P*,
    whether the samples cover the whole test period; the simulator stops at an escape)."""
    from symhyd.models import get
    from symhyd.models.hydraulic_cylinder.parameters import theta_special
    from symhyd.numeric.signals import sine
    from symhyd.numeric.simulation import simulate

    D, A, P = th
    x0 = (0.0, 0.0, P / 2, P / (2 * A))  # X_s^-1 x(0), READING-NOTES §1
    t = np.linspace(0.0, 5.0 / f, 20001)  # test period [0, 5/f*]
    x = simulate(get("cylinder"), theta_special(D, A, P), x0, sine(0.01, f), t).x
    faces = np.abs(x[:, 0]).max(), x[:, 2:4].min() / P, x[:, 2:4].max() / P
    return (*(float(v) for v in faces), len(x) == len(t))


def test_default_optimum_is_a_design_whose_own_response_stays_in_omega():
    from symhyd.paper.design.search import step1
    from symhyd.paper.design.settings import DesignSettings

    assert DesignSettings().existence == "design"
    s1 = step1(_small(0))
    ex = s1["existence"]
    th = s1["theta_star"]
    assert ex["feasible_in_box"] and ex["optimum_stays_in_omega"]
    assert ex["frequencies"] == [0.002, 0.003, 0.02, 0.1, 0.3, 0.5, 10.0]
    # Holding 20 kN needs A* P* >= F_d/(b A+) (typed); the bounds hold.
    assert th[1] * th[2] >= 20000.0 / (5.3e8 * 0.0021) * (1 - 1e-9)
    assert 0.5 <= th[1] <= 0.0016 / 0.0021 and th[2] <= 21e6 / 5.3e8
    # Independent check: Ω = (-1/2, 1/2) x R x [0, P*]^2 on the simulated samples.
    for f in ex["frequencies"]:
        s_max, p_min, p_max, whole = _test_response_faces(th, f)
        assert whole and s_max < 0.5 and p_min >= 0.0 and p_max <= 1.0, f
    # The samples' escape is reported, not a constraint: recount it here with numpy.
    p = _pressures_over_P(s1["objective"], th)
    escaped = int(((p < 0) | (p > 1)).any(axis=(1, 2)).sum())
    assert ex["samples"]["n_escaped"] == escaped
    assert ex["samples"]["fraction"] == pytest.approx(escaped / p.shape[0])


def test_unconstrained_optimum_fails_the_design_existence_at_f_0002():
    """The objective alone (quick settings: K = 12) picks A* = 1/2 on the holding limit,
    whose test response reaches the end stop at f* = 0.002: the constraint moves θ*."""
    from symhyd.paper.design.search import step1
    from symhyd.paper.design.settings import DesignSettings

    free = step1(DesignSettings.quick(grid_n=2, n_starts=0, existence="off"))
    th = free["theta_star"]
    assert th[1] == pytest.approx(0.5, abs=1e-6)
    assert not free["existence"]["optimum_stays_in_omega"]  # "off": still reported
    s_max, _, _, whole = _test_response_faces(th, 0.002)
    assert not whole and s_max > 0.499  # stops on its way to s* = +1/2 (simulated here)


def test_cli_all_samples_is_not_a_design_and_refused_for_step2(capsys):
    import json

    from symhyd.cli import main

    fast = ["design", "--quick", "--grid-n", "2", "--starts", "0", "--existence", "all-samples"]
    assert main([*fast, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["is_design"] is False and not d["existence"]["feasible_in_box"]
    assert d["existence"]["grid_points_samples_in_omega"] == 0
    rc = main([*fast, "--step2-design", "optimum"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "numerical existence" in err[0]


def test_paper_reading_gives_the_paper_point():
    from symhyd.paper.design.search import step1
    from symhyd.paper.design.settings import DesignSettings

    # K = 12 starts (quick): with only 3 the plateau's onset is not yet resolved.
    s1 = step1(DesignSettings.quick(grid_n=2, n_starts=0, reading="paper"))
    D, A, P = s1["theta_star"]
    # READING-NOTES §6, typed: A* = the largest 0.5 + 0.05 k <= 0.0016/0.0021; P* = the
    # smallest 1.4e-5 + 0.007 k >= F_d/(b A+)/A*; D* near the paper's 4.1.
    A_exp = max(a for a in 0.5 + 0.05 * np.arange(11) if a <= 0.0016 / 0.0021)
    P_lim = 20000.0 / (5.3e8 * 0.0021) / A_exp
    P_exp = min(q for q in 1.4e-5 + 0.007 * np.arange(11) if q >= P_lim)
    assert A == pytest.approx(A_exp) and A == pytest.approx(0.75)
    assert P == pytest.approx(P_exp) and P == pytest.approx(0.028, abs=2e-5)
    assert D == pytest.approx(4.1, abs=0.1)
    assert s1["reading"]["objective_theta_star"][0] > 10  # the objective's own optimum
    assert s1["existence"]["optimum_stays_in_omega"]  # the paper point's response exists
    assert s1["box_edge"] == []


def test_search_box_edge_is_named():
    from symhyd.paper.design.search import search_box_edges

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
    until = max(0.0, float(np.max(-(s - s[0]))))
    assert r.undershoot_until_escape == pytest.approx(until, abs=1e-15)
    whole = max(0.0, float(np.max(-(r.x[:, 0] - r.x[0, 0]))))
    # The whole-horizon value (the paper's) also counts the motion outside Ω.
    assert r.undershoot == pytest.approx(whole, abs=1e-15) and whole > until
    assert "escape" in r.undershoot_span and f"{r.t[k]:.3g}" in r.undershoot_span


def test_figure6_marks_every_escape():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from symhyd.paper.design.outputs import _plot_response

    r = disturbance_response("nominal", PAPER_THETA, 0.0128, 20000.0, horizon_star=60.0)
    k = _first_outside(r.x, PAPER_THETA)
    fig, ax = plt.subplots()
    _plot_response(ax, r.t, 1e3 * r.x[:, 0], r, "-", "k", 1.4, "x")
    crosses = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 1 and crosses[0].get_xdata()[0] == pytest.approx(r.t[k])
    solid = ax.get_lines()[0]
    assert len(solid.get_xdata()) == k  # full strength only while in Ω
    plt.close(fig)
