"""Remark 3's undershoot, the paper's way and the honest way, against an independent loop.

The linearized closed loop u = -F s under a step force F_d on the piston is integrated
here with scipy's solve_ivp, from the paper's equations linearized by hand at the test
state x(0) = (0, 0, P/2, (A+/A-) P/2) with Q±(P/2, u) = C sqrt(P/2) u (READING-NOTES
§4, §5):

    s'  = p_m / M
    p_m' = -D p_m / M + A+ p+ - A- p- + F_d
    p+' = (2 b / L) (C sqrt(P/2) u / A+ - p_m / M)
    p-' = (2 b / L) (p_m / M - C sqrt(P/2) u / A-)

``symhyd design --json`` must report, for F = 0.0345, the undershoot over the whole
horizon as the paper measures it (about 0.2 mm) and beside it the one up to the escape
from Ω = (-L/2, L/2) x R x [0, P]^2 (+20 kN pushes p- above P first).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

#: Remark 3's large-scale cylinder (M, D, L, A+, A-, b, C, P) [SI] and its disturbance [N].
THETA = (100.0, 11000.0, 14.4, 0.0021, 0.0016, 5.3e8, 1.8e-4, 14e6)
F_D = 20000.0


def linear_loop(F, t_end, t_eval):
    """The linearized loop above, integrated tightly; returns (t, x (N, 4))."""
    M, D, L, Ap, Am, b, C, P = THETA
    q = C * math.sqrt(P / 2)

    def rhs(_t, x):
        s, pm, pp, pmi = x
        u = -F * s
        return [
            pm / M,
            -D * pm / M + Ap * pp - Am * pmi + F_D,
            2 * b / L * (q * u / Ap - pm / M),
            2 * b / L * (pm / M - q * u / Am),
        ]

    x0 = [0.0, 0.0, P / 2, Ap / Am * P / 2]
    sol = solve_ivp(rhs, (0, t_end), x0, method="Radau", t_eval=t_eval, rtol=1e-11, atol=1e-9)
    assert sol.success
    return sol.t, sol.y.T


def first_outside(x) -> int:
    M, D, L, Ap, Am, b, C, P = THETA
    out = (np.abs(x[:, 0]) >= L / 2) | (x[:, 2:4] < 0).any(axis=1) | (x[:, 2:4] > P).any(axis=1)
    return int(np.argmax(out)) if out.any() else len(x)


def undershoot(s) -> float:
    # The push is +s (F_d > 0): the undershoot is the excursion below the start.
    return max(0.0, float(np.max(-(s - s[0]))))


@pytest.fixture(scope="module")
def design_json(tmp_path_factory):
    import contextlib
    import io
    from unittest import mock

    import symhyd.plotting
    from symhyd.cli import main

    out = tmp_path_factory.mktemp("design")
    legends = []
    save = symhyd.plotting.save_figure

    def capture(fig, *args, **kwargs):
        # Every legend text of every axes (and inset) of the figure being saved.
        for ax in fig.get_axes():
            leg = ax.get_legend()
            if leg is not None:
                legends.extend(t.get_text() for t in leg.get_texts())
        return save(fig, *args, **kwargs)

    buf = io.StringIO()
    with (
        contextlib.redirect_stdout(buf),
        mock.patch.object(symhyd.plotting, "save_figure", capture),
    ):
        rc = main(
            ["design", "--quick", "--grid-n", "2", "--starts", "2", "--json", "--out", str(out)]
        )
    assert rc == 0
    return json.loads(buf.getvalue()), out, legends


def test_design_json_reports_both_undershoots_of_the_linear_loop(design_json):
    d = design_json[0]
    s2 = d["step2_design"]
    assert s2["theta"] == pytest.approx(list(THETA))
    case = next(c for c in d["cases"] if c["F"] == 0.0345)
    # The design's sample grid, from its horizon (t* units of T_s = sqrt(M L/(b A+))).
    M, D, L, Ap, Am, b, C, P = THETA
    T_s = math.sqrt(M * L / (b * Ap))
    t_end = s2["horizon_star"] * T_s
    t, x = linear_loop(0.0345, t_end, np.linspace(0.0, t_end, d["settings"]["n_time"]))
    whole = undershoot(x[:, 0])
    k = first_outside(x)
    until = undershoot(x[: max(k, 2), 0])
    # The paper's number: about 0.2 mm over the whole horizon.
    assert 0.15e-3 < whole < 0.25e-3
    assert case["undershoot_linear"] > 0
    assert case["undershoot_linear"] == pytest.approx(whole, rel=1e-4)
    assert case["undershoot_linear_mm"] == pytest.approx(1e3 * whole, rel=1e-4)
    assert case["undershoots_linear"] is True
    # Up to the escape: p- passes P long before s turns back, so nothing yet.
    assert 1 < k < len(t) and x[k, 3] > P
    assert case["undershoot_linear_until_escape"] == pytest.approx(until, abs=1e-9)
    assert case["undershoots_linear_until_escape"] is (until > 0)
    assert case["region_linear"]["exit_face"] == "p_minus_high"
    assert case["region_linear"]["exit_time"] == pytest.approx(t[k], rel=1e-9)
    assert "escape" in case["undershoot_linear_span"]
    # The lower gain undershoots in neither measure.
    low = next(c for c in d["cases"] if c["F"] == 0.0128)
    tl, xl = linear_loop(0.0128, t_end, np.linspace(0.0, t_end, d["settings"]["n_time"]))
    assert undershoot(xl[:, 0]) < 1e-9
    assert low["undershoot_linear"] < 1e-9 and low["undershoot_linear_until_escape"] < 1e-9


def test_figure6_legend_says_the_post_escape_part_is_outside_omega(design_json):
    d, out, legends = design_json
    assert (out / "figure6.png").stat().st_size > 10_000
    # Every response here leaves Ω (+20 kN pushes p- above P): the legend says where the
    # drawn part lies, and each label gives both undershoots.
    assert sum("outside Ω" in t for t in legends) >= 2
    high = next(t for t in legends if "linearized" in t and "F = 0.0345" in t)
    case = next(c for c in d["cases"] if c["F"] == 0.0345)
    assert f"{case['undershoot_linear_mm']:.3g} mm (whole horizon)" in high
    assert f"{case['undershoot_linear_until_escape_mm']:.3g} mm until it leaves Ω" in high
    md = (out / "design.md").read_text()
    assert "until escape" in md and "whole horizon" in md
