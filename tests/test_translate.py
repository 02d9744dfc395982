"""The sympy -> casadi translator agrees with sympy's own evaluation."""

import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from symhyd.models.hydraulic_cylinder.model import nominal_model
from symhyd.numeric.translate import SQRT_FLOOR, TranslationError, sympy_function, to_casadi

RNG = np.random.default_rng(20240607)


def _random_theta():
    # Log-uniform around Figure 2's magnitudes, A- <= A+.
    M, D, L = 10 ** RNG.uniform(0, 2), 10 ** RNG.uniform(2, 4), 10 ** RNG.uniform(-2, 0)
    Ap = 10 ** RNG.uniform(-4, -2)
    Am = Ap * RNG.uniform(0.3, 1.0)
    b, C, P = 10 ** RNG.uniform(8, 9), 10 ** RNG.uniform(-5, -3), 10 ** RNG.uniform(6, 7.3)
    return [M, D, L, Ap, Am, b, C, P]


def _random_state(theta):
    L, P = theta[2], theta[7]
    return [
        RNG.uniform(-0.45, 0.45) * L,
        RNG.normal() * theta[0] * 0.1,
        RNG.uniform(0, P),
        RNG.uniform(0, P),
    ]


def _sympy_value(expr, subs):
    return complex(sp.N(expr.subs(subs), 30))


@pytest.mark.parametrize("u_sign", [1, -1, 0])
def test_rhs_matches_sympy(u_sign):
    m = nominal_model()
    f = sympy_function(
        "rhs", [("x", list(m.x)), ("u", [m.u]), ("theta", list(m.theta))], [("xdot", m.rhs())]
    )
    for _ in range(8):
        th = _random_theta()
        x = _random_state(th)
        u = u_sign * 10 ** RNG.uniform(-5, -2)
        got = np.array(f(x, u, th)).ravel()
        subs = dict(zip(m.theta, th, strict=True)) | dict(zip(m.x, x, strict=True)) | {m.u: u}
        ref = np.array([_sympy_value(e, subs).real for e in m.rhs()])
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-300)


def test_jacobian_and_output_match_sympy():
    m = nominal_model()
    rhs = m.rhs("pos")
    jac = rhs.jacobian(m.x)
    ins = [("x", list(m.x)), ("u", [m.u]), ("theta", list(m.theta))]
    f = sympy_function("j", ins, [("jac", jac), ("y", m.output())])
    # casadi's own Jacobian of the translated rhs (what CVODES uses) must agree too.
    x = ca.SX.sym("x", 4)
    u = ca.SX.sym("u")
    th = ca.SX.sym("theta", 8)
    smap = dict(zip(m.x, [x[i] for i in range(4)], strict=True))
    smap |= {m.u: u} | dict(zip(m.theta, [th[i] for i in range(8)], strict=True))
    jac_ad = ca.Function("jad", [x, u, th], [ca.jacobian(to_casadi(m.rhs(), smap), x)])
    for _ in range(5):
        th_v = _random_theta()
        x_v = _random_state(th_v)
        u_v = 10 ** RNG.uniform(-5, -2)
        J, y = (np.array(v) for v in f(x_v, u_v, th_v))
        subs = dict(zip(m.theta, th_v, strict=True)) | dict(zip(m.x, x_v, strict=True))
        subs[m.u] = u_v
        J_ref = np.array([[_sympy_value(e, subs).real for e in row] for row in jac.tolist()])
        np.testing.assert_allclose(J, J_ref, rtol=1e-11, atol=1e-300)
        np.testing.assert_allclose(np.array(jac_ad(x_v, u_v, th_v)), J_ref, rtol=1e-11)
        assert y.item() == pytest.approx(_sympy_value(m.output(), subs).real, rel=1e-12)


def test_elementary_functions_and_logic():
    a, b = sp.symbols("a b", real=True)
    exprs = [
        sp.sin(a) * sp.exp(b) + sp.log(1 + a**2) - sp.atan2(a, b),
        sp.Abs(a - b) + sp.Max(a, b, 0) - sp.Min(a, 1),
        sp.Piecewise((a, sp.And(a > 0, b < 1)), (b, sp.Or(sp.Eq(a, 0), sp.Not(b > 2))), (1, True)),
        a ** sp.Rational(3, 2) + a ** sp.Rational(-1, 2) + a**-3 + a**b + sp.pi * sp.E,
        sp.tanh(a) + sp.cosh(b) - sp.sign(a - 1),
    ]
    f = sympy_function("e", [("v", [a, b])], [(f"e{i}", e) for i, e in enumerate(exprs)])
    for va, vb in [(0.3, 0.7), (1.7, -0.4), (2.0, 3.0), (0.5, 2.5)]:
        got = [float(v) for v in f([va, vb])]
        ref = [float(e.subs({a: va, b: vb})) for e in exprs]
        np.testing.assert_allclose(got, ref, rtol=1e-13)


def test_sqrt_guard_is_finite_outside_and_exact_inside():
    z = sp.Symbol("z", real=True)
    zs = ca.SX.sym("z")
    e = to_casadi(sp.sqrt(z), {z: zs}, guard_sqrt=True)
    f = ca.Function("f", [zs], [e, ca.jacobian(e, zs)])
    val, der = (float(v) for v in f(-1.0))
    assert val == pytest.approx(math.sqrt(SQRT_FLOOR)) and der == 0.0
    val, der = (float(v) for v in f(4.0))
    assert val == 2.0 and der == 0.25


def test_unknown_symbol_and_function_raise():
    a = sp.Symbol("a")
    with pytest.raises(TranslationError, match="a"):
        to_casadi(a + 1, {})
    g = sp.Function("g")
    with pytest.raises(TranslationError, match="g"):
        to_casadi(g(a), {a: ca.SX.sym("a")})


def test_infinite_limits_translate_to_inf():
    # Documented limit values (tf_gain at omega = 0) are +-inf, not "complex constants".
    f = sympy_function("lim", [("x", [sp.Symbol("x")])], [("y", sp.Matrix([sp.oo, -sp.oo]))])
    assert list(np.array(f(0.0)).ravel()) == [math.inf, -math.inf]
