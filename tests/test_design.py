"""Remark 3's design workflow, checked against the paper's numbers and independent derivations.

Independent references typed here: the closed-loop polynomial p³ + D* p² + 2(1+A*) p +
sqrt(8P*) F* (READING-NOTES §5), F* = F C sqrt(L M)/A+^(3/2), the group formulas of
Proposition 1, analytic second-order responses and the undershoot numbers of
READING-NOTES §5.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp

from symhyd.models.hydraulic_cylinder.model import BRANCHES, nominal_model
from symhyd.paper.design.closed_loop import (
    closed_loop_rhs,
    disturbance_fstar,
    disturbance_input_vector,
    disturbance_response,
    disturbance_symbol,
    gain_bound,
    gain_F,
    gain_Fstar,
    similarity_error,
    undershoot,
)
from symhyd.paper.design.free_response import FreeResponseObjective, ObjectiveSettings
from symhyd.paper.design.problem import (
    DesignProblem,
    InfeasibleDesign,
    map_constraints,
    physical_design,
)
from symhyd.paper.design.workflow import (
    DesignSettings,
    critical_damping,
    refine_nlp,
    run_design,
    step2,
    step3,
)

D, AP, B = 11000.0, 0.0021, 5.3e8
PAPER_THETA = (100.0, D, 14.4, AP, 0.0016, B, 1.8e-4, 14e6)
SMALL_THETA = (25.0, D, 3.6, AP, 0.0016, B, 1.8e-4, 14e6)
FAST_OBJECTIVE = ObjectiveSettings(n_initial_states=16, n_time=401, horizon=30.0)


# ---- Step 2: the bound and the conversions -------------------------------------------
def _cubic_roots(Ds, As, Ps, Fs):
    # Typed from READING-NOTES §5, independent of symhyd.symbolic.linearization.
    return np.roots([1.0, Ds, 2 * (1 + As), math.sqrt(8 * Ps) * Fs])


def test_gain_bound_at_paper_point_is_about_1_8():
    Fmax = gain_bound(4.1, 0.75, 0.028)
    assert abs(Fmax - 1.8) < 0.05
    # All roots real just below the bound, a complex pair just above it.
    below = _cubic_roots(4.1, 0.75, 0.028, Fmax * (1 - 1e-3))
    above = _cubic_roots(4.1, 0.75, 0.028, Fmax * (1 + 1e-3))
    assert np.max(np.abs(below.imag)) < 1e-9
    assert np.max(np.abs(above.imag)) > 1e-4
    # No positive gain keeps the roots real without enough damping (D*² <= 6(1+A*)).
    assert gain_bound(2.0, 0.75, 0.028) == 0.0


def test_gain_conversion_paper_numbers():
    # F* = F C sqrt(L M) / A+^(3/2) typed independently; L/M = 0.144 at M = 100.
    def typed(F, th):
        M, _, L, Ap, _, _, C, _ = th
        return F * C * math.sqrt(L * M) / Ap**1.5

    for F, expected in ((0.0128, 0.908), (0.0345, 2.45)):
        Fs = gain_Fstar(F, PAPER_THETA)
        assert abs(Fs - expected) < 0.01
        assert Fs == pytest.approx(typed(F, PAPER_THETA), rel=1e-12)
        assert gain_F(Fs, PAPER_THETA) == pytest.approx(F, rel=1e-12)
    # The disturbance scales with the force scale b A+.
    assert disturbance_fstar(20000.0, PAPER_THETA) == pytest.approx(20000.0 / (B * AP), rel=1e-12)
    # Below and above the bound of the simulated design, as the paper says.
    ts = (D * math.sqrt(14.4 / (100 * B * AP)), 0.0016 / AP, 14e6 / B)
    assert gain_Fstar(0.0128, PAPER_THETA) < gain_bound(*ts) < gain_Fstar(0.0345, PAPER_THETA)


def test_critical_damping_matches_formula():
    for A in (0.5, 0.75, 1.0):
        assert critical_damping(A) == pytest.approx(2 * math.sqrt(2 * (1 + A)), rel=1e-12)


# ---- Step 1: the constraint mapping ---------------------------------------------------
def test_mapped_bounds_of_the_paper_problem():
    mb = map_constraints()
    assert mb.Dstar.mapped_lower == 0.0 and math.isinf(mb.Dstar.mapped_upper)
    assert "unbounded" in mb.Dstar.lower_source and "unbounded" in mb.Dstar.upper_source
    assert mb.Astar.mapped_upper == pytest.approx(0.0016 / 0.0021, rel=1e-12)
    assert mb.Astar.mapped_lower == pytest.approx(0.5)  # operating point in Omega
    assert mb.Pstar.mapped_upper == pytest.approx(21e6 / 5.3e8, rel=1e-12)
    assert mb.Pstar.mapped_lower == 0.0
    assert mb.fstar_d == pytest.approx(20000 / (B * AP), rel=1e-12)
    assert mb.Dstar.search_lower == 0.0006 and mb.Dstar.search_upper == 11.2006


def test_mass_bounds_bound_Dstar():
    # D* = D sqrt(L / (M b A+)) typed from Proposition 1.
    mb = map_constraints(DesignProblem(M_min=50.0, M_max=200.0, L_max=20.0))
    assert mb.Dstar.mapped_lower == pytest.approx(D * math.sqrt(5.0 / (200.0 * B * AP)))
    assert mb.Dstar.mapped_upper == pytest.approx(D * math.sqrt(20.0 / (50.0 * B * AP)))
    assert "M <= 200" in mb.Dstar.lower_source and "L/2 >= 2.5" in mb.Dstar.lower_source


def test_physical_design_of_paper_point_is_rounded_paper_answer():
    des = physical_design((4.1, 0.75, 0.028), 100.0, 1.8e-4)
    # READING-NOTES §5: the exact mapping is L/M = 0.155 and P = 14.8e6, the paper rounds.
    assert des.L_over_M == pytest.approx(4.1**2 * B * AP / D**2, rel=1e-12)
    assert abs(des.L_over_M - 0.144) / 0.144 < 0.08
    assert des.A_minus == pytest.approx(0.75 * AP) and des.P == pytest.approx(0.028 * B)


@pytest.mark.parametrize(
    "problem, needle",
    [
        (dict(A_minus_max=0.0008), "A- <= 0.0008"),
        (dict(P_max=11e6), "disturbance holding"),
        (dict(L_min=10.0, L_max=6.0), "contradict"),
        (dict(M_max=1.0), "M <= 1"),
    ],
)
def test_infeasible_problem_names_the_binding_constraint(problem, needle):
    with pytest.raises(InfeasibleDesign, match="infeasible") as exc:
        map_constraints(DesignProblem(**problem))
    assert needle in str(exc.value)


def test_cli_reports_infeasible_problem_in_one_line(capsys):
    from symhyd.cli import main

    assert main(["design", "--A-minus-max", "0.0008"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "binding constraints" in err[0] and "Traceback" not in err[0]


def test_paper_step2_with_a_smaller_cap_area_is_refused_before_step1(capsys):
    # The paper's physical choice has A- = 0.0016 m^2: with A+ = 0.0015 m^2 it is no
    # cylinder (A- <= A+), so Step 2 at it is refused in one line, before the search.
    from symhyd.cli import main

    assert main(["design", "--A-plus", "0.0015"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "A+ = 0.0015" in err[0] and "A+ >= 0.0016" in err[0]
    assert "--step2-design optimum" in err[0]


def test_design_outside_constraints_is_refused():
    with pytest.raises(InfeasibleDesign, match="L/2 >= 2.5"):
        physical_design((4.1, 0.75, 0.028), 10.0, 1.8e-4)  # L = 1.5 m


# ---- Step 1: the objective and the NLP ------------------------------------------------
def test_free_response_conserves_chamber_invariants():
    obj = FreeResponseObjective(FAST_OBJECTIVE)
    x = obj.trajectories((2.0, 0.7, 0.03))  # (K, 4, N), nondimensional
    s, pp, pn = x[:, 0], x[:, 2], x[:, 3]
    # Typed: closed chambers give p+* + ln(1/2 + s*) and p-* + ln(1/2 - s*) constant.
    for inv in (pp + np.log(0.5 + s), pn + np.log(0.5 - s)):
        assert np.max(np.abs(inv - inv[:, :1])) < 1e-7


def test_objective_is_scale_free_and_at_least_one():
    obj = FreeResponseObjective(FAST_OBJECTIVE)
    d = obj.details((4.1, 0.75, 0.028))
    assert all(v >= 1.0 - 1e-12 for v in d["overshoot_per_start"])
    # Lightly damped starts grow more than heavily damped ones (linear analysis).
    assert obj((0.5, 0.75, 0.028)) > obj((4.1, 0.75, 0.028)) > obj((11.0, 0.75, 0.028))


def test_nlp_converges_from_three_starts_to_one_optimum_inside_bounds():
    mb = map_constraints()
    obj = FreeResponseObjective(FAST_OBJECTIVE)
    starts = [(1.0, 0.7, 0.038), (6.0, 0.55, 0.03), (10.0, 0.74, 0.025)]
    res = refine_nlp(obj, mb, starts)
    assert len(res["runs"]) == 3 and all(r["success"] for r in res["runs"])
    assert res["same_optimum"] and res["spread"] < 1e-4
    th = res["theta_star"]
    assert mb.contains(th, rtol=0.0) and mb.feasible(th)
    # The linear analysis predicts: D* at its limit, A* at 1/2; the tie-break puts P* on
    # the holding limit A* P* = F_d/(b A+) (typed).
    assert th[0] == pytest.approx(11.2006, rel=1e-6)
    assert th[1] == pytest.approx(0.5, rel=1e-6)
    assert th[2] == pytest.approx(20000 / (B * AP) / 0.5, rel=1e-6)
    assert abs(res["gradient"]["dJ/dP*"]) < 1e-2  # J is (nearly) flat in P*


# ---- Undershoot definition on analytic responses --------------------------------------
def test_undershoot_of_analytic_second_order_responses():
    t = np.linspace(0.0, 30.0, 300001)
    # Critically damped impulse response t e^{-t}: never crosses 0.
    assert undershoot(t * np.exp(-t), +1) == 0.0
    # Underdamped e^{-at} sin(bt)/b: first negative extremum at bt = pi + atan(b/a).
    a, b = 0.3, 1.2
    h = np.exp(-a * t) * np.sin(b * t) / b
    t1 = (math.pi + math.atan(b / a)) / b
    assert undershoot(h, +1) == pytest.approx(math.exp(-a * t1) / math.hypot(a, b), rel=1e-8)
    assert undershoot(-h, -1) == pytest.approx(undershoot(h, +1), rel=1e-12)
    # Step response overshoot past the final value: exp(-zeta pi / sqrt(1 - zeta^2)).
    zeta, wn = 0.4, 1.0
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (
        np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)
    )
    expected = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert undershoot(y, +1, reference="final") == pytest.approx(expected, rel=1e-5)


# ---- Step 2: disturbance responses (READING-NOTES §5) ---------------------------------
def test_disturbance_port_power_balance():
    m = nominal_model()
    v = m.velocity()
    Fd = disturbance_symbol()
    assert disturbance_input_vector() == sp.Matrix([0, 1, 0, 0])
    for br in BRANCHES:
        f = m.rhs(br) + disturbance_input_vector() * Fd
        dHdt = (m.grad_H.T * f)[0]
        res = sp.simplify(dHdt - (-m.params["D"] * v**2 + m.output(br) * m.u + v * Fd))
        assert res == 0
    assert closed_loop_rhs("nominal").has(Fd)


def test_paper_undershoots_and_region():
    horizon = 200.0
    r = {
        (F, model): disturbance_response(
            model, PAPER_THETA, F, 20000.0, horizon_star=horizon, n_time=3001
        )
        for F in (0.0128, 0.0345)
        for model in ("nominal", "linear")
    }
    assert r[(0.0128, "nominal")].undershoot < 1e-9
    assert r[(0.0128, "linear")].undershoot < 1e-9
    assert r[(0.0345, "nominal")].undershoot < 1e-9
    # The paper's ~0.2 mm undershoot of the linearized loop at the higher gain, over the
    # whole response (computed here from the samples) ...
    lin = r[(0.0345, "linear")]
    whole = max(0.0, float(np.max(-(lin.x[:, 0] - lin.x[0, 0]))))
    assert 0.15e-3 < whole < 0.25e-3 and lin.undershoot == pytest.approx(whole, abs=1e-15)
    # ... happens after that response has left Omega (p- > P): up to the escape, none.
    assert lin.region.exit_face == "p_minus_high" and lin.undershoot_until_escape < 1e-9
    assert "escape" in lin.undershoot_span
    # +20000 N compresses the rod side: p- exceeds P, the nominal model leaves Omega.
    rn = r[(0.0128, "nominal")].region
    assert not rn.stays_in_omega and rn.exit_face == "p_minus_high"
    # -20000 N keeps the pressures in [0, P].
    for model in ("nominal", "linear"):
        neg = disturbance_response(
            model, PAPER_THETA, 0.0128, -20000.0, horizon_star=horizon, n_time=3001
        )
        assert neg.region.stays_in_omega


# ---- Step 3: similarity ----------------------------------------------------------------
@pytest.fixture(scope="module")
def steps23():
    st = DesignSettings(n_time=1501)
    s2 = step2(st, PAPER_THETA)
    return st, s2, step3(st, s2)


def test_step3_small_scale_design(steps23):
    _, _, s3 = steps23
    ss = s3["small_scale"]
    assert ss["M"] == 25.0
    assert ss["L"] == pytest.approx(3.6, rel=1e-9)
    assert ss["A_minus"] == pytest.approx(0.0016, rel=1e-9)
    assert ss["C"] == pytest.approx(1.8e-4) and ss["P"] == pytest.approx(14e6, rel=1e-9)
    assert ss["F"] == pytest.approx(0.0512, rel=1e-3)
    assert ss["F_d"] == pytest.approx(20000.0, rel=1e-12)
    # The paper's L/2 >= 2.5 m is a large-scale constraint: reported, not enforced.
    assert any("L/2 >= 2.5" in v for v in ss["constraint_violations"])


def test_closed_loop_similarity_to_1e_6(steps23):
    st, s2, s3 = steps23
    assert s3["similarity_max_error"] < 1e-6
    assert len(s3["similarity"]) == 4
    # Negative control: keeping the large-scale F (not F*) at the small scale breaks it.
    wrong = disturbance_response(
        "nominal", SMALL_THETA, 0.0128, 20000.0, horizon_star=s2["horizon_star"], n_time=st.n_time
    )
    assert similarity_error(s2["responses"][(0.0128, "nominal", 1)], wrong)["max"] > 1e-2


# ---- The whole workflow, the CLI and the report hook ----------------------------------
def test_cli_json_keys(tmp_path, capsys):
    from symhyd.cli import main

    rc = main(
        ["design", "--quick", "--grid-n", "2", "--starts", "2", "--json", "--out", str(tmp_path)]
    )
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("theta_star", "physical", "Fstar_max", "cases", "small_scale"):
        assert k in d
    for c in d["cases"]:
        for k in ("F", "Fstar", "undershoot_nominal", "undershoot_linear", "region_nominal"):
            assert k in c
    for k in ("M", "L", "A_minus", "C", "P", "F"):
        assert k in d["small_scale"]
    # The quick optimum sits on the D* search limit (the JSON and design.md say so, issue
    # 13 item 7). Its own test response stays in Omega (the default existence constraint),
    # so it is a design; some sampled free responses leave Omega, which is reported.
    assert d["theta_star"][0] == pytest.approx(11.2006, rel=1e-4)
    assert d["box_edge"] and d["box_edge"][0].startswith("D* = 11.2")
    assert d["is_design"] is True and d["existence"]["mode"] == "design"
    assert d["existence"]["design_response"]["exists"]
    assert 0 < d["existence"]["samples"]["fraction"] < 1
    assert d["existence"]["optimum_p_max_over_P"] > 1  # a sample leaves Omega
    md = (tmp_path / "design.md").read_text()
    assert "NOT A DESIGN" not in md and "search-box edge" in md
    assert "sampled free responses" in md
    assert (tmp_path / "figure6.png").stat().st_size > 10000
    assert (tmp_path / "figure6.pdf").exists() and (tmp_path / "design.md").exists()


def test_report_hook_adds_design_section(tmp_path):
    import symhyd.paper.design.outputs as design
    from symhyd.report.builder import ReportBuilder, ReproduceContext, report_hooks

    assert design.add_report_section in report_hooks()
    builder = ReportBuilder(tmp_path)
    ctx = ReproduceContext(out_dir=tmp_path, quick=True, log=lambda *_: None)
    design.add_report_section(builder, ctx)
    text = builder.render()
    assert "Remark 3" in text and "figure6.png" in text
    assert (tmp_path / "figures" / "figure6.png").exists()
    assert ctx.results["design"]["small_scale"]["L"] == pytest.approx(3.6, rel=1e-9)


def test_run_design_quick_matches_paper_step2():
    res = run_design(DesignSettings.quick(grid_n=2, n_starts=2))
    d = res.as_dict()
    lo, hi = map_constraints().lower(), map_constraints().upper()
    assert all(lo[i] <= d["theta_star"][i] <= hi[i] for i in range(3))
    c1, c2 = d["cases"]
    assert not c1["undershoots_nominal"] and not c1["undershoots_linear"]
    # Under +20 kN every response leaves Omega before it could undershoot (p- > P): up to
    # the escape none undershoots, and the span says so; over the whole horizon (the
    # paper's measure) the linearized loop undershoots at the higher gain.
    assert c2["undershoots_linear"] and not c2["undershoots_nominal"]
    assert not c2["undershoots_linear_until_escape"]
    assert not c2["undershoots_nominal_until_escape"]
    for c in (c1, c2):
        assert not c["region_nominal"]["stays_in_omega"]
        assert "escape" in c["undershoot_nominal_span"]
