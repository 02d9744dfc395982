"""``identify`` on a model whose non-identifiable direction is not a scaling.

The two-compartment model (tests/test_identifiability_rank.py) from y = x1: only
k01 + k21, k02 + k12 and k12 k21 are identifiable (the transfer function's
coefficients). The record is simulated here with scipy (the linear ODE, not symhyd's
integrator) at a known θ, so those three numbers are the truth.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from test_identifiability_rank import two_compartment

from symhyd.identification.data import from_arrays
from symhyd.identification.fit import identify
from symhyd.identification.results import UNIDENTIFIABLE

TRUTH = {"k01": 0.5, "k21": 0.8, "k12": 0.3, "k02": 0.2}


def _u(t):
    return 1.0 + 0.5 * np.sin(0.7 * t) + 0.3 * np.sin(2.1 * t)


@pytest.fixture(scope="module")
def fit():
    th = TRUTH
    A = np.array([[-(th["k01"] + th["k21"]), th["k12"]], [th["k21"], -(th["k02"] + th["k12"])]])
    t = np.linspace(0.0, 20.0, 801)
    sol = solve_ivp(
        lambda s, x: A @ x + np.array([_u(s), 0.0]),
        (0.0, 20.0),
        [0.4, 0.1],
        t_eval=t,
        rtol=1e-11,
        atol=1e-13,
    )
    noise = 1e-4 * np.random.default_rng(0).standard_normal(t.size)
    m = two_compartment()
    data = from_arrays(t, _u(t), {"y": sol.y[0] + noise}, model=m)
    guess = {"k01": 0.4, "k21": 1.0, "k12": 0.25, "k02": 0.3}
    return identify(data, model=m, guess=guess, starts=2)


def test_no_interval_for_any_parameter_and_the_reason_is_given(fit):
    assert fit.identifiability.verdict == "not identifiable: 1 direction"
    for e in fit.theta.values():
        assert e.status == UNIDENTIFIABLE and e.ci95 is None and e.value is None
        assert "not a scaling" in e.note


def test_identifiable_combinations_are_estimated_with_intervals(fit):
    truth = {
        "k12*k21": TRUTH["k12"] * TRUTH["k21"],
        "k01 + k21": TRUTH["k01"] + TRUTH["k21"],
        "k02 + k12": TRUTH["k02"] + TRUTH["k12"],
    }
    assert set(fit.combinations) == set(truth)
    for name, v in truth.items():
        e = fit.combinations[name]
        assert abs(e.value - v) < 4 * e.stderr + 1e-9, name
        assert e.covers(v) or abs(e.value - v) < 4 * e.stderr


def test_json_says_why(fit):
    d = json.loads(fit.to_json())
    assert d["identifiability_verdict"] == "not identifiable: 1 direction"
    assert d["rank_test"]["nonscaling_directions"] == 1
    assert all(d["ci95"][n] is None for n in TRUTH)
    assert set(d["notes"]) == set(TRUTH)
