"""Remark 1's library models: physics terms, structure reports, groups worked out by hand.

Every expected value here is typed in from a hand derivation (below), never read back
from the code under test.

Hand derivation of the groups (Proposition 1's scales, from the paper's proof):
    T_s = sqrt(M L/(b A+)),  X_s = diag(L, sqrt(M L b A+), b, b),  U_s = sqrt(A+^3 L/M)/C.
Put t = T_s t*, x = X_s x*, u = U_s u* into dx/dt = f and multiply by T_s X_s^-1; a term keeps
the paper's form with unity M = L = A+ = b = C = 1 iff its coefficient is a group:
* internal leak, dp+/dt ∋ −b C_i (p+ − p−)/(A+ (L/2 + s)): Δp = b Δp*, s = L s*, so the
  scaled term is −(T_s/b)·b C_i b Δp*/(A+ L (1/2 + s*)) = −(T_s b C_i/(A+ L)) Δp*/(1/2 + s*):
  C_i* = T_s b C_i/(A+ L) = C_i sqrt(M b/(A+^3 L)). The p− row gives T_s b C_i/(A− L) = C_i*/A*,
  which the unity form b/A−' = 1/A* reproduces.
* external leak, the same algebra with p± for Δp: C_e* = C_e sqrt(M b/(A+^3 L)).
* friction, dp_m/dt ∋ −F_c tanh(v/v_s), v = p_m/M: T_s/X_s[p_m] = 1/(b A+), so F_c* = F_c/(b A+);
  v = sqrt(M L b A+) p_m*/M = (L/T_s) p_m*, and unity M makes v* = p_m*, so
  v_s* = v_s T_s/L = v_s sqrt(M/(L b A+)).
* spring, dp_m/dt ∋ −K s = −K L s*, times 1/(b A+): K* = K L/(b A+).
* servo valve: the spool scales like the input (x_v = U_s x_v*); (u_ref − x_v)/tau becomes
  (T_s/U_s) U_s (u_ref* − x_v*)/tau: tau* = tau/T_s = tau sqrt(b A+/(M L)).
Minimum group count: the diagonal scalings that keep the form have 5 free log-scales (T, S,
the momentum scale, ONE pressure scale because both orifices see the same P, and U, which the
spool must share with its reference); the 8 base parameters already use all 5 (the paper's
3 = 8 − 5), and every added parameter adds one group: 4 for C_i, C_e, K, tau; 5 for F_c, v_s;
9 for the extended model (14 − 5).
"""

from __future__ import annotations

import math
import random

import pytest
import sympy as sp

import symhyd
from symhyd.models import get
from symhyd.symbolic.units import parse_unit

VARIANTS = (
    "cylinder-internal-leakage",
    "cylinder-external-leakage",
    "cylinder-coulomb-friction",
    "cylinder-servo-valve",
    "cylinder-spring-load",
    "cylinder-extended",
)
ALL = ("cylinder", *VARIANTS)
UNITY = ("M", "L", "A+", "b", "C")

#: Added parameters of each model (hand list).
EXTRA = {
    "cylinder": (),
    "cylinder-internal-leakage": ("C_i",),
    "cylinder-external-leakage": ("C_e",),
    "cylinder-coulomb-friction": ("F_c", "v_s"),
    "cylinder-servo-valve": ("tau",),
    "cylinder-spring-load": ("K",),
    "cylinder-extended": ("C_i", "C_e", "F_c", "v_s", "K", "tau"),
}
MIN_GROUPS = {name: 3 + len(extra) for name, extra in EXTRA.items()}


def hand_groups(model) -> dict[str, sp.Expr]:
    """θ_special by hand: name -> closed form (see the module docstring)."""
    p = model.params
    M, D, L, Ap, Am, b, C, P = (p[n] for n in ("M", "D", "L", "A+", "A-", "b", "C", "P"))
    closed = {
        "D": D * sp.sqrt(L / (M * b * Ap)),
        "A-": Am / Ap,
        "P": P / b,
        "C_i": lambda: p["C_i"] * sp.sqrt(M * b / (Ap**3 * L)),
        "C_e": lambda: p["C_e"] * sp.sqrt(M * b / (Ap**3 * L)),
        "F_c": lambda: p["F_c"] / (b * Ap),
        "v_s": lambda: p["v_s"] * sp.sqrt(M / (L * b * Ap)),
        "K": lambda: p["K"] * L / (b * Ap),
        "tau": lambda: p["tau"] * sp.sqrt(b * Ap / (M * L)),
    }
    out = {n: sp.Integer(1) for n in UNITY}
    for name in model.parameter_names:
        if name not in out:
            expr = closed[name]
            out[name] = expr() if callable(expr) else expr
    return out


def hand_scales(model):
    """(T_s, X_s per state, U_s per input) of Proposition 1, typed from the paper."""
    p = model.params
    M, L, Ap, b, C = (p[n] for n in ("M", "L", "A+", "b", "C"))
    U = sp.sqrt(Ap**3 * L / M) / C
    X = {"s": L, "p_m": sp.sqrt(M * L * b * Ap), "p_plus": b, "p_minus": b, "x_v": U}
    return sp.sqrt(M * L / (b * Ap)), [X[n] for n in model.state_names], [U] * len(model.inputs)


# ---- the registry --------------------------------------------------------------------------


def test_registry_has_the_seven_models():
    assert set(ALL) <= set(symhyd.models.names())
    for name in ALL:
        m = get(name)
        assert m.name == name.replace("-", "_") and m.description, name
        assert tuple(v.name for v in m.parameters[:8]) == ("M", "D", "L", "A+", "A-", "b", "C", "P")
        assert m.parameter_names[8:] == EXTRA[name], name
    assert len({get(n).description for n in ALL}) == len(ALL)  # each its own one-liner


# ---- the physics terms against hand-typed equations ---------------------------------------


def _sub(model, **kw):
    return {model.variable(k).symbol: v for k, v in kw.items()}


def _hand_terms(model):
    """The added right-hand-side terms of each model, typed from the physics."""
    p, x = model.params, {v.name: v.symbol for v in model.states}
    L, Ap, Am, b = p["L"], p["A+"], p["A-"], p["b"]
    s, pp, pn = x["s"], x["p_plus"], x["p_minus"]
    Vp, Vm = Ap * (L / 2 + s), Am * (L / 2 - s)
    n = len(model.states)
    t = sp.zeros(n, 1)
    if "C_i" in p:  # Q = C_i (p+ - p-) from the cap chamber into the rod chamber
        Q = p["C_i"] * (pp - pn)
        t[2] += -b * Q / Vp
        t[3] += b * Q / Vm
    if "C_e" in p:  # Q± = C_e p± out of each chamber
        t[2] += -b * p["C_e"] * pp / Vp
        t[3] += -b * p["C_e"] * pn / Vm
    if "F_c" in p:
        t[1] += -p["F_c"] * sp.tanh(x["p_m"] / (p["M"] * p["v_s"]))
    if "K" in p:
        t[1] += -p["K"] * s
    return t


@pytest.mark.parametrize("name", VARIANTS)
def test_added_terms_equal_the_physics(name):
    """rhs(variant) − rhs(cylinder) = the hand-typed leak/friction/spring terms (numerically).

    Servo valve: rows 0..3 equal the cylinder's with u -> x_v (the spool drives the
    orifices), and the spool obeys tau x_v' = u_ref − x_v.
    """
    m, base = get(name), get("cylinder")
    u = base.inputs[0].symbol
    servo = "x_v" in m.state_names
    xs = [v.symbol for v in m.states]
    args = [*xs, *(v.symbol for v in m.inputs), *m.theta]
    got_f = sp.lambdify(args, list(m.rhs), "math")
    drive = m.variable("x_v").symbol if servo else m.inputs[0].symbol
    want = base.rhs.xreplace({u: drive}) + _hand_terms(m)[:4, :]
    if servo:
        uref, tau = m.inputs[0].symbol, m.params["tau"]
        want = sp.Matrix([*want, (uref - drive) / tau])
    want_f = sp.lambdify(args, list(want), "math")
    rng = random.Random(1)
    for _ in range(20):
        th = [math.exp(rng.uniform(-1, 1)) for _ in m.theta]
        L, P = th[m.parameter_names.index("L")], th[m.parameter_names.index("P")]
        x = [rng.uniform(-0.4, 0.4) * L, rng.uniform(-2, 2), rng.uniform(0, P), rng.uniform(0, P)]
        w = [rng.choice((-1, 1)) * rng.uniform(0.1, 1)]
        x += [-0.7 * w[0]] * (len(xs) - 4)  # spool opposite to its reference
        for g_, w_ in zip(got_f(*x, *w, *th), want_f(*x, *w, *th), strict=True):
            assert math.isclose(g_, w_, rel_tol=1e-12, abs_tol=1e-12), (name, x, w)


def test_internal_leakage_adds_nothing_to_dH_dt():
    """∇Hᵀ·(leak term) = (−V+)(−b Q/V+) + (−V−)(+b Q/V−) = 0 (H linear in the pressures)."""
    m = get("cylinder-internal-leakage")
    assert sp.simplify((m.grad_H.T * _hand_terms(m))[0]) == 0


def test_external_leakage_raises_H():
    """∇Hᵀ·(leak term) = b C_e (p+ + p−) ≥ 0: no R ⪰ 0 can produce it (−∇HᵀR∇H ≤ 0)."""
    m = get("cylinder-external-leakage")
    p, x = m.params, {v.name: v.symbol for v in m.states}
    want = p["b"] * p["C_e"] * (x["p_plus"] + x["p_minus"])
    assert sp.simplify((m.grad_H.T * _hand_terms(m))[0] - want) == 0


def test_friction_dissipates_and_spring_stores():
    m = get("cylinder-coulomb-friction")
    p, pm = m.params, m.variable("p_m").symbol
    v = pm / p["M"]
    assert sp.simplify((m.grad_H.T * _hand_terms(m))[0] + p["F_c"] * v * sp.tanh(v / p["v_s"])) == 0
    k = get("cylinder-spring-load")
    s = k.variable("s").symbol
    assert sp.simplify(k.H - get("cylinder").H - k.params["K"] * s**2 / 2) == 0


# ---- structure reports ------------------------------------------------------------------------

#: R ⪰ 0? Hand: only the external leak puts negative entries −b C_e p±/V±² in R.
R_PSD = {name: ("C_e" not in EXTRA[name]) for name in ALL}


@pytest.mark.parametrize("name", ALL)
def test_structure_report(name):
    rep = get(name).check_structure()
    assert rep.J_skew and rep.R_symmetric and rep.power_balance, (name, rep.as_dict())
    assert (rep.R_psd is True) is R_PSD[name], (name, rep.as_dict())
    if not R_PSD[name]:
        assert rep.R_psd is False and "< 0" in rep.evidence, rep.evidence


# ---- groups: dimensionless, and the Theorem-1 substitution ------------------------------------


def _dimension(expr, model):
    vec = [sp.Integer(0)] * 7
    for base, exp in sp.sympify(expr).as_powers_dict().items():
        if base.is_Number:
            continue
        d = parse_unit(model.variable(base).unit)[1]
        vec = [a + exp * b for a, b in zip(vec, d, strict=True)]
    return vec


@pytest.mark.parametrize("name", ALL)
def test_hand_groups_are_dimensionless(name):
    m = get(name)
    for pname, expr in hand_groups(m).items():
        assert all(c == 0 for c in _dimension(expr, m)), (pname, expr, _dimension(expr, m))


@pytest.mark.parametrize("name", ALL)
def test_hand_groups_make_the_scaled_model_the_model(name):
    """T_s X_s⁻¹ f(X_s x*, U_s u*; θ) = f(x*, u*; θ_special) at random points (both valve signs)."""
    m = get(name)
    T, X, U = hand_scales(m)
    star = sp.symbols(f"z0:{len(m.states)}", real=True)
    ustar = sp.symbols(f"w0:{len(m.inputs)}", real=True)
    phys = {v.symbol: X[i] * star[i] for i, v in enumerate(m.states)}
    phys.update({v.symbol: U[i] * ustar[i] for i, v in enumerate(m.inputs)})
    scaled = [T / X[i] * f.xreplace(phys) for i, f in enumerate(m.rhs)]
    groups = {m.params[k]: v for k, v in hand_groups(m).items()}
    nd = {v.symbol: star[i] for i, v in enumerate(m.states)}
    nd.update({v.symbol: ustar[i] for i, v in enumerate(m.inputs)})
    target = [f.xreplace(nd).xreplace(groups) for f in m.rhs]
    args = [*star, *ustar, *m.theta]
    f_scaled = sp.lambdify(args, scaled, "math")
    f_target = sp.lambdify(args, target, "math")
    rng = random.Random(7)
    for k in range(40):
        th = [math.exp(rng.uniform(-2, 2)) for _ in m.theta]
        Pstar = th[m.parameter_names.index("P")] / th[m.parameter_names.index("b")]
        z = [
            rng.uniform(-0.45, 0.45),
            rng.uniform(-1, 1),
            rng.uniform(0, Pstar),
            rng.uniform(0, Pstar),
        ]
        z += [rng.choice((-1, 1)) * rng.uniform(0.01, 1) for _ in m.states[4:]]
        w = [(1 if k % 2 else -1) * rng.uniform(0.01, 1) for _ in m.inputs]
        a, b = f_scaled(*z, *w, *th), f_target(*z, *w, *th)
        for ai, bi in zip(a, b, strict=True):
            assert math.isclose(ai, bi, rel_tol=1e-9, abs_tol=1e-12), (name, k, a, b)


# ---- against the generic scaling (core-sym's derive_scaling / minimum_group_count) ------------


def _needs(attr):
    if not hasattr(symhyd, attr):
        pytest.skip(f"symhyd.{attr} has not landed yet")
    return getattr(symhyd, attr)


@pytest.mark.parametrize("name", ALL)
def test_derived_scaling_matches_hand(name):
    derive = _needs("derive_scaling")
    m = get(name)
    sc = derive(m, unity=list(UNITY))
    assert sc.check().preserved, (name, sc.check())
    for pname, expr in hand_groups(m).items():
        got = sp.sympify(sc.theta_special[pname])
        assert sp.simplify(got - expr) == 0, (name, pname, got, expr)


@pytest.mark.parametrize("name", ALL)
def test_minimum_group_count(name):
    count = _needs("minimum_group_count")(get(name))
    assert int(getattr(count, "min_groups", count)) == MIN_GROUPS[name], (name, count)
