"""The numeric layer takes the model as a value (issue 9): user-declared models, not the library's.

Two models the library does not ship are declared here through the front-door type:

* the cylinder with a load spring K s (the model of ``shared/examples/user_model.py``);
* a free mass pushed by a force, with a wall, a back wall and a speed limit as Ω.

The references are independent of the port-Hamiltonian code path: the spring model's
equations typed by hand in the paper's variables (v = p_m / M), closed-form escape times
of the free mass, and a scaling of Proposition 1 worked out by hand for Theorem 1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from symhyd.errors import ParameterError
from symhyd.models import get
from symhyd.numeric.functions import (
    energy_function,
    face_function,
    guarded_rhs_function,
    jacobian_function,
    rhs_function,
)
from symhyd.numeric.problem import face_analysis, natural_state_scale, operating_point
from symhyd.numeric.signals import constant, sine
from symhyd.numeric.simulation import simulate
from symhyd.symbolic.phmodel import PortHamiltonianModel

M, D, L, Ap, Am, b, C, P, K = sp.symbols("M D L A_p A_m b C P K", positive=True)
s, pm, pp, pn, u = sp.symbols("s p_m p_p p_n u", real=True)

THETA = {
    "M": 14.0,
    "D": 3200.0,
    "L": 0.075,
    "A_p": 7e-4,
    "A_m": 5.4e-4,
    "b": 5.3e8,
    "C": 1.6e-4,
    "P": 7e6,
    "K": 2.0e5,
}


def spring_model() -> PortHamiltonianModel:
    """The cylinder with a load spring, declared as user_model.py declares it."""
    Vp, Vm = Ap * (L / 2 + s), Am * (L / 2 - s)
    H = pm**2 / (2 * M) - Vp * (b + pp) - Vm * (b + pn) + K * s**2 / 2
    J = sp.Matrix(
        [
            [0, 1, 0, 0],
            [-1, 0, b * Ap / Vp, -b * Am / Vm],
            [0, -b * Ap / Vp, 0, 0],
            [0, b * Am / Vm, 0, 0],
        ]
    )

    def orifice(r, direction):
        return sp.Piecewise(
            (C * sp.sqrt(P - r), direction > 0), (C * sp.sqrt(r), direction < 0), (0, True)
        )

    g = sp.Matrix([0, 0, b * orifice(pp, u) / Vp, -b * orifice(pn, -u) / Vm])
    return PortHamiltonianModel(
        name="cylinder_with_spring",
        states={s: "m", pm: "kg*m/s", pp: "Pa", pn: "Pa"},
        inputs={u: "m"},
        parameters={
            M: "kg",
            D: "N*s/m",
            L: "m",
            Ap: "m**2",
            Am: "m**2",
            b: "Pa",
            C: "m**(5/2)/kg**(1/2)",
            P: "Pa",
            K: "N/m",
        },
        H=H,
        J=J,
        R=sp.diag(0, D, 0, 0),
        g=g,
        domain={
            "s_upper": L / 2 - s,
            "s_lower": L / 2 + s,
            "p_plus_low": pp,
            "p_plus_high": P - pp,
            "p_minus_low": pn,
            "p_minus_high": P - pn,
        },
    )


SPRING = spring_model()


def typed_spring_rhs(x, uu, th):
    """dx/dt of the spring model typed by hand (paper's (1)(2) plus −K s in the force)."""
    s_, pm_, pp_, pn_ = x
    v = pm_ / th["M"]
    Vp = th["A_p"] * (th["L"] / 2 + s_)
    Vm = th["A_m"] * (th["L"] / 2 - s_)
    if uu > 0:
        Qp, Qm = th["C"] * math.sqrt(th["P"] - pp_) * uu, th["C"] * math.sqrt(pn_) * uu
    elif uu < 0:
        Qp, Qm = th["C"] * math.sqrt(pp_) * uu, th["C"] * math.sqrt(th["P"] - pn_) * uu
    else:
        Qp = Qm = 0.0
    return np.array(
        [
            v,
            -th["K"] * s_ - th["D"] * v + th["A_p"] * pp_ - th["A_m"] * pn_,
            th["b"] / Vp * (-th["A_p"] * v + Qp),
            th["b"] / Vm * (th["A_m"] * v - Qm),
        ]
    )


def _random_states(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield np.array(
            [
                rng.uniform(-0.45, 0.45) * THETA["L"],
                THETA["M"] * rng.uniform(-0.3, 0.3),
                rng.uniform(0.02, 0.98) * THETA["P"],
                rng.uniform(0.02, 0.98) * THETA["P"],
            ]
        )


@pytest.mark.parametrize("uu", [2e-5, -3e-5, 0.0])
def test_casadi_rhs_of_a_user_model_matches_the_typed_equations(uu):
    th = [THETA[n] for n in SPRING.parameter_names]
    for x in _random_states(5, seed=3):
        ref = typed_spring_rhs(x, uu, THETA)
        for f in (rhs_function(SPRING), guarded_rhs_function(SPRING)):
            got = np.array(f(x, uu, th), dtype=float).ravel()
            np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-9 * np.abs(ref).max())


def test_casadi_jacobian_and_energy_of_a_user_model():
    th = [THETA[n] for n in SPRING.parameter_names]
    x = next(_random_states(1, seed=9))
    jx, _ = jacobian_function(SPRING)(x, 2e-5, th)
    # Central differences of the typed equations (independent of casadi's AD).
    h = 1e-6 * np.array([THETA["L"], THETA["M"], THETA["P"], THETA["P"]])
    fd = np.column_stack(
        [
            (
                typed_spring_rhs(x + h[k] * e, 2e-5, THETA)
                - typed_spring_rhs(x - h[k] * e, 2e-5, THETA)
            )
            / (2 * h[k])
            for k, e in enumerate(np.eye(4))
        ]
    )
    np.testing.assert_allclose(
        np.array(jx, dtype=float), fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max()
    )
    Vp = THETA["A_p"] * (THETA["L"] / 2 + x[0])
    Vm = THETA["A_m"] * (THETA["L"] / 2 - x[0])
    H = x[1] ** 2 / (2 * THETA["M"]) - Vp * (THETA["b"] + x[2]) - Vm * (THETA["b"] + x[3])
    H += THETA["K"] * x[0] ** 2 / 2
    assert float(energy_function(SPRING)(x, th)) == pytest.approx(H, rel=1e-12)
    faces = np.array(face_function(SPRING)(x, th), dtype=float).ravel()
    L_, P_ = THETA["L"], THETA["P"]
    np.testing.assert_allclose(
        faces, [L_ / 2 - x[0], L_ / 2 + x[0], x[2], P_ - x[2], x[3], P_ - x[3]], rtol=1e-14
    )


def test_faces_are_analyzed_from_the_declaration():
    faces = {f.name: f for f in face_analysis(SPRING)}
    # The walls are where a chamber volume is 0: the right-hand side is singular there.
    assert faces["s_upper"].open and faces["s_lower"].open
    assert not any(faces[n].open for n in faces if n.startswith("p_"))
    assert sp.simplify(faces["s_upper"].bound - L / 2) == 0
    assert sp.simplify(faces["p_plus_high"].bound - P) == 0
    assert [sp.simplify(e) for e in operating_point(SPRING)] == [0, 0, P / 2, P / 2]


def _hand_scaling(th):
    """Proposition 1 for unity (M, L, A_p, b, C), worked out by hand.

    t = T t*, T = sqrt(M L / (b A_p)); s = L s*; p_m = (M L / T) p_m*; p± = b p±*;
    u = U u* with U = A_p L / (T C sqrt(b)) (b/T = b C sqrt(b) U / (A_p L) in dp+/dt).
    """
    T = math.sqrt(th["M"] * th["L"] / (th["b"] * th["A_p"]))
    X = np.array([th["L"], th["M"] * th["L"] / T, th["b"], th["b"]])
    U = th["A_p"] * th["L"] / (T * th["C"] * math.sqrt(th["b"]))
    star = dict.fromkeys(("M", "L", "A_p", "b", "C"), 1.0)
    star["D"] = th["D"] * math.sqrt(th["L"] / (th["M"] * th["b"] * th["A_p"]))
    star["A_m"] = th["A_m"] / th["A_p"]
    star["P"] = th["P"] / th["b"]
    star["K"] = th["K"] * th["L"] / (th["b"] * th["A_p"])
    return T, X, U, star


@pytest.mark.parametrize("method", ["cvodes", "rosenbrock"])
def test_theorem1_for_a_user_model(method):
    T, X, U, star = _hand_scaling(THETA)
    x0 = np.array([0.0, 0.0, THETA["P"] / 2, THETA["A_p"] / THETA["A_m"] * THETA["P"] / 2])
    t = np.linspace(0.0, 0.2, 401)
    if method == "rosenbrock":
        from symhyd.toolchain import BuildError

        try:
            orig = simulate(SPRING, THETA, x0, sine(2e-5, 20.0), t, method=method)
        except BuildError as exc:  # no C compiler here
            pytest.skip(f"compiled integrator unavailable: {exc}")
    else:
        orig = simulate(SPRING, THETA, x0, sine(2e-5, 20.0), t, method=method)
    nd = simulate(SPRING, star, x0 / X, sine(2e-5 / U, 20.0 * T), t / T, method=method)
    assert orig.status == nd.status == "inside"
    err = np.max(np.abs(orig.x / X - nd.x)) / np.max(np.abs(nd.x))
    assert err < 1e-6, err


def test_natural_scale_of_a_user_model_transforms_like_the_state():
    # Covariance of the error weights (the reason Theorem 1 runs take the same steps).
    T, X, U, star = _hand_scaling(THETA)
    np.testing.assert_allclose(
        natural_state_scale(SPRING, THETA) / X, natural_state_scale(SPRING, star), rtol=1e-12
    )
    # The bounded states get their span: L and P.
    xs = natural_state_scale(SPRING, THETA)
    assert xs[0] == pytest.approx(THETA["L"]) and xs[2] == xs[3] == pytest.approx(THETA["P"])


def test_theta_by_name_and_by_order_are_the_same_call():
    x0 = [0.0, 0.0, 3.5e6, 4.0e6]
    t = np.linspace(0, 0.02, 21)
    a = simulate(SPRING, THETA, x0, sine(2e-5, 20.0), t)
    b_ = simulate(SPRING, [THETA[n] for n in SPRING.parameter_names], x0, sine(2e-5, 20.0), t)
    np.testing.assert_array_equal(a.x, b_.x)
    named = simulate(SPRING, THETA, dict(zip(SPRING.state_names, x0, strict=True)), 2e-5, t)
    assert named.exists


# ---- escape through a user model's own faces ------------------------------------------
mass, q_max, v_max = sp.symbols("m q_max v_max", positive=True)
q, p, F = sp.symbols("q p F", real=True)

FREE_MASS = PortHamiltonianModel(
    name="free_mass",
    states={q: "m", p: "kg*m/s"},
    inputs={F: "N"},
    parameters={mass: "kg", q_max: "m", v_max: "m/s"},
    H=p**2 / (2 * mass),
    J=sp.Matrix([[0, 1], [-1, 0]]),
    R=sp.zeros(2, 2),
    g=sp.Matrix([0, 1]),
    domain={"wall": q_max - q, "back_wall": q_max + q, "speed_limit": v_max**2 - (p / mass) ** 2},
)


@pytest.mark.parametrize(
    "theta, force, reason, t_escape",
    [
        # q = F t²/(2m) reaches q_max at t = sqrt(2 m q_max / F) before v = F t/m reaches v_max.
        ({"m": 2.0, "q_max": 0.5, "v_max": 10.0}, 4.0, "wall", math.sqrt(2 * 2.0 * 0.5 / 4.0)),
        # Pushed backwards: the back wall.
        (
            {"m": 2.0, "q_max": 0.5, "v_max": 10.0},
            -4.0,
            "back_wall",
            math.sqrt(2 * 2.0 * 0.5 / 4.0),
        ),
        # A low speed limit is reached first, at t = m v_max / F (a non-affine face).
        ({"m": 2.0, "q_max": 0.5, "v_max": 0.3}, 4.0, "speed_limit", 2.0 * 0.3 / 4.0),
    ],
)
def test_escape_through_a_user_models_faces(theta, force, reason, t_escape):
    r = simulate(FREE_MASS, theta, [0.0, 0.0], constant(force), np.linspace(0.0, 2.0, 201))
    assert r.status == "escaped"
    assert r.escape_reason == reason
    assert r.escape_time == pytest.approx(t_escape, rel=1e-7)
    assert r.y.shape == (len(r.t), 2)  # default outputs: the states


def test_start_outside_a_user_face_escapes_at_t0():
    r = simulate(FREE_MASS, {"m": 1.0, "q_max": 0.5, "v_max": 1.0}, [0.6, 0.0], 0.0, [0.0, 1.0])
    assert (r.status, r.escape_reason, r.escape_time) == ("escaped", "wall", 0.0)


def test_the_model_is_a_value_not_a_name():
    # Names are resolved at the front door and in the commands, not in the numeric layer.
    with pytest.raises(ParameterError, match="model must be a PortHamiltonianModel"):
        simulate("cylinder", [1.0] * 8, [0, 0, 0.5, 0.5], 0.0, [0.0, 1.0])
    r = simulate(
        get("cylinder"), [1, 2, 1, 1, 0.8, 1, 1, 0.05], [0, 0, 0.025, 0.025], 0.0, [0.0, 1.0]
    )
    assert r.exists


def test_a_two_input_model_takes_one_signal_per_input():
    # Two forces on the free mass: q = (F1 + F2) t²/(2m) reaches q_max at sqrt(2 m q_max/(F1 + F2)).
    f1, f2 = sp.symbols("F_1 F_2", real=True)
    two = PortHamiltonianModel(
        name="two_forces",
        states={q: "m", p: "kg*m/s"},
        inputs={f1: "N", f2: "N"},
        parameters={mass: "kg", q_max: "m"},
        H=p**2 / (2 * mass),
        J=sp.Matrix([[0, 1], [-1, 0]]),
        R=sp.zeros(2, 2),
        g=sp.Matrix([[0, 0], [1, 1]]),
        domain={"wall": q_max - q},
    )
    th, t = {"m": 2.0, "q_max": 0.5}, np.linspace(0.0, 2.0, 101)
    want = math.sqrt(2 * 2.0 * 0.5 / 4.0)
    for u_ in ([constant(3.0), constant(1.0)], [constant(3.0), lambda tt: 1.0]):
        r = simulate(two, th, [0.0, 0.0], u_, t)
        assert r.escape_reason == "wall"
        assert r.escape_time == pytest.approx(want, rel=1e-7)
    with pytest.raises(ParameterError, match="one signal per input"):
        simulate(two, th, [0.0, 0.0], constant(3.0), t)


@pytest.mark.parametrize("uu", [3e-4, -2e-4, 0.0])
def test_casadi_functions_of_the_cylinder_match_equations_1_as_printed(uu):
    # The same model-keyed Functions for the library cylinder, against (1)(2) typed from
    # the paper (NominalModel.paper_equations_1, v = p_m / M) at 30 digits.
    from symhyd.models.hydraulic_cylinder.model import nominal_model
    from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA

    cyl, nm = get("cylinder"), nominal_model()
    v = sp.Symbol("v", real=True)
    eq = nm.paper_equations_1(nm.theta, nm.x, nm.u)
    printed = sp.Matrix([eq["ds/dt"], eq["M s''"], eq["dp+/dt"], eq["dp-/dt"]])
    printed = printed.subs(v, nm.x[1] / nm.theta[0])
    rng = np.random.default_rng(17)
    for _ in range(4):
        th = np.asarray(FIGURE2_THETA) * np.exp(rng.uniform(-0.5, 0.5, 8))
        th[4] = min(th[4], th[3])
        x = [rng.uniform(-0.4, 0.4) * th[2], th[0] * rng.uniform(-0.2, 0.2)]
        x += list(rng.uniform(0.05, 0.95, 2) * th[7])
        rep = dict(zip(nm.theta, th, strict=True)) | dict(zip(nm.x, x, strict=True)) | {nm.u: uu}
        rep = {k: sp.Float(float(val), 30) for k, val in rep.items()}
        ref = np.array([float(e) for e in printed.xreplace(rep).evalf(30)])
        got = np.array(rhs_function(cyl)(x, uu, th), dtype=float).ravel()
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
