"""python-control targets: NonlinearIOSystem, operating points, linearization, Bode gains.

Truths: the symbolic linearized model (12) (sympy, symhyd.symbolic.linearization); the
paper's equations (1)(2), typed in below and differentiated by central differences; the
transfer-function matrix printed in the paper (READING-NOTES §4), typed in below; the
equilibrium conditions of (1) with a closed valve (v = 0, A+ p+ = A- p-); and
symhyd.simulate (CVODES) for the nonlinear response.
"""

import math

import numpy as np
import pytest
import sympy as sp

control = pytest.importorskip("control")

from symhyd.errors import ParameterError  # noqa: E402
from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA, theta_special  # noqa: E402
from symhyd.numeric.control_systems import (  # noqa: E402
    bode_figure,
    bode_gains,
    linearize,
    operating_point,
    to_nlsys,
)
from symhyd.numeric.model_access import model_access  # noqa: E402

ACC = model_access()  # the cylinder: names, scales and simulate, whatever the model API


def paper_rhs(x, u, th):
    """Equations (1)(2) of the paper as printed, x = (s, p_m, p+, p-), v = p_m / M."""
    M, D, L, Ap, Am, b, C, P = th
    s, pm, pp, pn = x
    v = pm / M
    Bp = C * math.sqrt(P - pp) if u > 0 else C * math.sqrt(pp)  # B(p+, +u)
    Bn = C * math.sqrt(P - pn) if -u > 0 else C * math.sqrt(pn)  # B(p-, -u)
    Qp, Qn = Bp * u, Bn * u
    return np.array(
        [
            v,
            -D * v + Ap * pp - Am * pn,
            b / (Ap * (L / 2 + s)) * (-Ap * v + Qp),
            b / (Am * (L / 2 - s)) * (Am * v - Qn),
        ]
    )


def central_jacobian(x, u, th):
    xs = ACC.state_scale(th)
    A = np.empty((4, 4))
    for j in range(4):
        h = 1e-6 * xs[j]
        e = np.zeros(4)
        e[j] = h
        A[:, j] = (paper_rhs(x + e, u, th) - paper_rhs(x - e, u, th)) / (2 * h)
    return A


def test_paper_point_equals_symbolic_model_12():
    from symhyd.models.hydraulic_cylinder.linear import linearized_model
    from symhyd.models.hydraulic_cylinder.model import nominal_model

    lm, th_sym = linearized_model(), nominal_model().theta
    for th in (FIGURE2_THETA, theta_special(0.0006, 0.5, 0.07)):
        sys = linearize(None, th)  # default point (0, 0, P/2, P/2), u = 0, both branches agree
        for name in "ABCD":
            want = np.array(
                sp.Matrix(getattr(lm, name)).subs(dict(zip(th_sym, th, strict=True))), dtype=float
            )
            got = np.asarray(getattr(sys, name))
            assert np.allclose(got, want, rtol=1e-12, atol=0), name
        assert sys.state_labels == list(ACC.state_names) and len(sys.state_labels) == 4
        assert sys.input_labels == ["u"] and sys.output_labels == list(ACC.output_names)
        assert sys.output_labels[2:] == ["f", "s"]


@pytest.mark.parametrize("D,A,P", [(4.1, 0.75, 0.028), (6.0, 0.5, 0.07), (0.0006, 0.9, 0.07)])
def test_bode_gains_reproduce_the_printed_transfer_matrix(D, A, P):
    sys = linearize(None, theta_special(D, A, P), [0.0, 0.0, P / 2, P / 2])
    f = np.array([0.003, 0.02, 0.1, 0.3, 1.0, 10.0])
    p = 2j * np.pi * f
    k = np.sqrt(8 * P) / (p**2 + D * p + 2 * (1 + A))
    printed = np.column_stack(
        [
            k * (p**2 + D * p - 2 * (1 - A)) / (2 * p),
            k * (-(p**2) - D * p - 2 * (1 - A)) / (2 * A * p),
            k * (p + D),
            k / p,
        ]
    )
    assert np.allclose(bode_gains(sys, f), np.abs(printed), rtol=1e-10, atol=0)


def test_closed_valve_equilibrium_at_s0_and_its_linearization():
    th = FIGURE2_THETA
    M, D, L, Ap, Am, b, C, P = th
    s0 = 0.2 * L
    op = operating_point(None, th, s0=s0, guess=[0.0, 1.0, 0.4 * P, 0.4 * P])
    s, pm, pp, pn = op.x
    assert s == s0 and op.inside and op.u == 0.0
    assert abs(pm) <= 1e-9 * math.sqrt(M * L * Ap * P)  # v = 0
    assert abs(Ap * pp - Am * pn) <= 1e-9 * Ap * P  # force balance of (1)
    assert np.max(np.abs(paper_rhs(op.x, 0.0, th))) <= 1e-6
    Vp, Vm = Ap * (L / 2 + s0), Am * (L / 2 - s0)
    for branch in ("pos", "neg"):
        sys = linearize(None, th, op, branch=branch)
        assert np.allclose(sys.A, central_jacobian(op.x, 0.0, th), rtol=1e-6, atol=1e-9)
        # One-sided limits of (2): u -> 0+ opens P -> chamber +, chamber - -> tank; u -> 0-
        # the other way.
        if branch == "pos":
            want = [0, 0, b / Vp * C * math.sqrt(P - pp), -b / Vm * C * math.sqrt(pn)]
        else:
            want = [0, 0, b / Vp * C * math.sqrt(pp), -b / Vm * C * math.sqrt(P - pn)]
        assert np.allclose(np.asarray(sys.B).ravel(), want, rtol=1e-12, atol=0)
    with pytest.raises(ParameterError, match="branch"):
        linearize(None, th, op)  # p+ != P - p+ here: the two limits differ


def test_linearization_with_the_valve_open_matches_central_differences():
    th = FIGURE2_THETA
    P = th[7]
    x = np.array([-0.01, 0.3, 0.45 * P, 0.55 * P])
    u = 2e-4
    sys = linearize(None, th, x, u)
    assert np.allclose(sys.A, central_jacobian(x, u, th), rtol=1e-6, atol=1e-9)
    h = 1e-9
    B_fd = (paper_rhs(x, u + h, th) - paper_rhs(x, u - h, th)) / (2 * h)
    assert np.allclose(np.asarray(sys.B).ravel(), B_fd, rtol=1e-6, atol=1e-9)
    with pytest.raises(ParameterError, match="contradicts"):
        linearize(None, th, x, u, branch="neg")


def test_nlsys_input_output_response_matches_simulate():
    th = FIGURE2_THETA
    P, Ap, Am = th[7], th[3], th[4]
    x0 = np.array([0.0, 0.0, P / 2, Ap / Am * P / 2])
    t = np.linspace(0.0, 0.05, 501)
    u = 2e-4 * np.sin(2 * np.pi * 10.0 * t)
    sys = to_nlsys(None, th)
    assert sys.state_labels == list(ACC.state_names) and sys.output_labels[2] == "f"
    xs = ACC.state_scale(th)
    resp = control.input_output_response(
        sys,
        t,
        u,
        x0,
        solve_ivp_method="LSODA",
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12 * xs},
    )
    # simulate with the same input: sampled on the grid, linear in between.
    ref = ACC.simulate(th, x0, lambda tt: np.interp(tt, t, u), t)
    assert ref.status == "inside"
    err = np.max(np.abs(resp.states.T - ref.x) / xs)
    assert err < 1e-6, err
    assert np.allclose(resp.outputs[2], Ap * resp.states[2] - Am * resp.states[3])


def test_bode_figure_has_units(tmp_path):
    sys = linearize()
    fig = bode_figure(sys, np.logspace(0, 3, 50), units=["Pa/m", "Pa/m", "N/m", "m/m"])
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert f"|G_{ACC.output_names[0]}| [Pa/m]" in labels
    assert any("[deg]" in lab for lab in labels)
    assert fig.axes[-1].get_xlabel() == "frequency f [Hz]"
    fig.savefig(tmp_path / "bode.png")


# ---- models from a user's file: two inputs, no input ----------------------------------------
@pytest.fixture(scope="module")
def user_cards(tmp_path_factory):
    from handover_models import write

    from symhyd.models import get_card

    path = write(tmp_path_factory.mktemp("user"))
    return {name: get_card(f"{path}:{name}") for name in ("msd2", "osc")}


def test_two_input_linearization_equals_the_hand_derived_one(user_cards):
    # q' = p/m + w, p' = -(k q + k3 q^3) - c p/m + F; y = (q, p/m). By hand:
    # A = [[0, 1/m], [-(k + 3 k3 q^2), -c/m]], B = [[0, 1], [1, 0]] (columns F, w),
    # C = [[1, 0], [0, 1/m]], D = 0.
    card = user_cards["msd2"]
    m, c, k, k3 = card.theta()
    x_op, u_op = [0.05, 0.3], [1.0, -0.2]
    sys = linearize(card, None, x_op, u_op)
    q = x_op[0]
    assert np.allclose(sys.A, [[0, 1 / m], [-(k + 3 * k3 * q**2), -c / m]], rtol=1e-14, atol=0)
    assert np.array_equal(sys.B, [[0.0, 1.0], [1.0, 0.0]])
    assert np.allclose(sys.C, [[1, 0], [0, 1 / m]], rtol=1e-15, atol=0)
    assert np.array_equal(sys.D, np.zeros((2, 2)))
    assert sys.input_labels == ["F", "w"] and sys.output_labels == ["q", "v"]
    # The default point: the center of Omega's box, 0 here (no faces), u = 0.
    sys0 = linearize(card)
    assert np.allclose(sys0.A, [[0, 1 / m], [-k, -c / m]], rtol=1e-15, atol=0)
    # Gains per input: |G_qF(0)| = 1/k (a static force on the spring), |G_qw(0)| = c/k.
    g_F, g_w = (bode_gains(sys0, [1e-6], input=j)[0, 0] for j in (0, 1))
    assert g_F == pytest.approx(1 / k, rel=1e-9) and g_w == pytest.approx(c / k, rel=1e-6)
    fig = bode_figure(sys0, np.logspace(-1, 1, 20), units=["m/(m/s)", "(m/s)/(m/s)"], input=1)
    assert "|G_q| [m/(m/s)]" in [ax.get_ylabel() for ax in fig.axes]
    with pytest.raises(ParameterError, match="input = 2"):
        bode_gains(sys0, [1.0], input=2)


def test_two_input_operating_point_and_nlsys(user_cards):
    card = user_cards["msd2"]
    m, c, k, k3 = card.theta()
    F0, w0 = 3.0, 0.1
    op = operating_point(card, u=[F0, w0])
    # By hand: p = -m w0 and k q + k3 q^3 = F0 + c w0 (one real root: the spring hardens).
    roots = np.roots([k3, 0.0, k, -(F0 + c * w0)])
    q = float(roots[np.abs(roots.imag) < 1e-12].real[0])
    assert op.x == pytest.approx([q, -m * w0], rel=1e-10)
    assert list(op.u) == [F0, w0] and op.inside
    sys = to_nlsys(card)
    assert sys.input_labels == ["F", "w"] and sys.state_labels == ["q", "p"]
    x, u = np.array([0.02, -0.1]), np.array([0.5, 0.05])
    want = [x[1] / m + u[1], -(k * x[0] + k3 * x[0] ** 3) - c * x[1] / m + u[0]]
    assert np.allclose(sys.dynamics(0.0, x, u), want, rtol=1e-14, atol=0)
    with pytest.raises(ParameterError, match="one per input"):
        linearize(card, None, [0.0, 0.0], 1.0)


def test_autonomous_model_systems(user_cards):
    card = user_cards["osc"]
    m, c, k = card.theta()
    sys = linearize(card)
    assert sys.B.shape == (2, 0) and sys.ninputs == 0
    assert np.allclose(sys.A, [[0, 1 / m], [-k, -c / m]], rtol=1e-15, atol=0)
    # Free response of the nonlinear system (here linear) against the closed form.
    nl = to_nlsys(card)
    t = np.linspace(0.0, 2.0, 201)
    q0 = 0.1
    resp = control.input_output_response(
        nl, t, np.zeros((0, t.size)), [q0, 0.0], solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-13}
    )
    sig, wd = c / (2 * m), math.sqrt(k / m - (c / (2 * m)) ** 2)
    q = q0 * np.exp(-sig * t) * (np.cos(wd * t) + sig / wd * np.sin(wd * t))
    assert np.max(np.abs(resp.outputs - q)) < 1e-8
    lin = control.initial_response(sys, t, [q0, 0.0])
    assert np.max(np.abs(lin.outputs - q)) < 1e-8
