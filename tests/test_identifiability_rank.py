"""The generic rank test of structural identifiability, on textbook models.

Oracles, independent of symhyd's code:

* symident (Lie symmetries over finite fields, PyPI), run on the same equations typed
  as strings here: the number of non-identifiable directions (dim - rank) and whether
  each is a scaling;
* a rank computed in this file with sympy alone: Lie derivatives of the outputs
  (inputs with symbolic derivatives), their exact Jacobian at a random rational point;
* closed forms worked out by hand in the docstrings.

Models (from the identifiability literature):

1. Two-compartment linear model (Bellman & Åström 1970; Cobelli & DiStefano 1980):
   x1' = -(k01 + k21) x1 + k12 x2 + u, x2' = k21 x1 - (k02 + k12) x2, y = x1.
   The transfer function is (s + k02 + k12)/((s + k01 + k21)(s + k02 + k12) - k12 k21),
   so exactly k01 + k21, k02 + k12 and k12 k21 are identifiable: 1 direction, not a
   scaling (it moves k01 against k21). With x(0) known and generic it is identifiable
   (x2(0) ≠ 0 is then a known quantity the symmetry would move); from x(0) = 0 it is not.
2. y = b x, x' = -a x + c u: (b, c, x) -> (λb, c/λ, x/λ) is a scaling when x(0) is
   unknown; with x(0) known it is identifiable (identifiable only with a known initial
   state).
3. Lotka–Volterra with the prey measured (x1' = a x1 - b x1 x2, x2' = -c x2 + d x1 x2,
   y = x1): b x2 is what enters, so (b, x2) -> (λb, x2/λ): 1 scaling direction.
4. SIR with a reporting fraction (S' = -β S I, I' = β S I - γ I, y = κ I):
   (S, I, β, κ) -> (λS, λI, β/λ, κ/λ): 1 scaling direction; γ and β/κ identifiable.
5. Michaelis–Menten elimination with volume (x' = -Vm x/(Km + x) + u/V, y = x):
   identifiable.
6. Torricelli tank (h' = (u - a sqrt(g h))/A, y = h): a sqrt(g) and A enter, so
   (a, g) -> (λa, g/λ²) is 1 scaling direction (a square root: the algebraic path).
"""

from __future__ import annotations

import random

import pytest
import sympy as sp

from symhyd.errors import ParameterError
from symhyd.symbolic.identifiability import structural_identifiability
from symhyd.symbolic.identifiability_rank import rank_test
from symhyd.symbolic.phmodel import PortHamiltonianModel


def _model(name, states, params, drift, outputs, inputs=None, g=None):
    """A non-Hamiltonian model (H = 0, J = R = 0) with the right-hand side as drift."""
    n = len(states)
    inputs = inputs or {}
    return PortHamiltonianModel(
        name=name,
        states=states,
        inputs=inputs,
        parameters=params,
        H=sp.Integer(0),
        J=sp.zeros(n, n),
        R=sp.zeros(n, n),
        g=g if g is not None else sp.zeros(n, len(inputs)),
        drift=sp.Matrix(drift),
        outputs=outputs,
    )


P = dict(positive=True)
R_ = dict(real=True)


def two_compartment():
    k01, k21, k12, k02 = sp.symbols("k01 k21 k12 k02", **P)
    x1, x2, u = sp.symbols("x1 x2 u", **R_)
    return _model(
        "two_compartment",
        {x1: "kg", x2: "kg"},
        {k01: "1/s", k21: "1/s", k12: "1/s", k02: "1/s"},
        [-(k01 + k21) * x1 + k12 * x2, k21 * x1 - (k02 + k12) * x2],
        {"y": (x1, "kg")},
        {u: "kg/s"},
        sp.Matrix([1, 0]),
    )


def gain_decay():
    a, b, c = sp.symbols("a b c", **P)
    x, u = sp.symbols("x u", **R_)
    return _model(
        "gain_decay",
        {x: "m"},
        {a: "1/s", b: "V/m", c: "1/s"},
        [-a * x],
        {"y": (b * x, "V")},
        {u: "m"},
        sp.Matrix([c]),
    )


def lotka_volterra():
    a, b, c, d = sp.symbols("a b c d", **P)
    x1, x2, u = sp.symbols("x1 x2 u", **R_)
    # A harvesting input on the prey keeps the model away from the no-input case.
    return _model(
        "lotka_volterra",
        {x1: "1", x2: "1"},
        {a: "1/s", b: "1/s", c: "1/s", d: "1/s"},
        [a * x1 - b * x1 * x2, -c * x2 + d * x1 * x2],
        {"y": (x1, "1")},
        {u: "1/s"},
        sp.Matrix([1, 0]),
    )


def sir():
    beta, gamma, kappa = sp.symbols("beta gamma kappa", **P)
    S, I = sp.symbols("S I", **R_)
    # No input (an autonomous model): the rank test needs none.
    return _model(
        "sir",
        {S: "1", I: "1"},
        {beta: "1/s", gamma: "1/s", kappa: "1"},
        [-beta * S * I, beta * S * I - gamma * I],
        {"y": (kappa * I, "1")},
    )


def michaelis_menten():
    Vm, Km, V = sp.symbols("V_m K_m V", **P)
    x, u = sp.symbols("x u", **R_)
    return _model(
        "michaelis_menten",
        {x: "kg/m**3"},
        {Vm: "kg/(m**3*s)", Km: "kg/m**3", V: "m**3"},
        [-Vm * x / (Km + x)],
        {"y": (x, "kg/m**3")},
        {u: "kg/s"},
        sp.Matrix([1 / V]),
    )


def tank():
    a, g, A = sp.symbols("a g A", **P)
    h, u = sp.symbols("h u", **R_)
    return _model(
        "tank",
        {h: "m"},
        {a: "m**2", g: "m/s**2", A: "m**2"},
        [-a * sp.sqrt(g * h) / A],
        {"y": (h, "m")},
        {u: "m**3/s"},
        sp.Matrix([1 / A]),
    )


# The same equations as symident strings: (odes, observables, known inputs).
SYMIDENT = {
    "two_compartment": (
        {"x1": "-(k01+k21)*x1 + k12*x2 + u", "x2": "k21*x1 - (k02+k12)*x2"},
        {"y": "x1"},
    ),
    "gain_decay": ({"x": "-a*x + c*u"}, {"y": "b*x"}),
    "lotka_volterra": ({"x1": "a*x1 - b*x1*x2 + u", "x2": "-c*x2 + d*x1*x2"}, {"y": "x1"}),
    "sir": ({"S": "-beta*S*I", "I": "beta*S*I - gamma*I"}, {"y": "kappa*I"}),
    "michaelis_menten": ({"x": "-V_m*x/(K_m + x) + u/V"}, {"y": "x"}),
    "tank": ({"h": "(u - a*sqrt(g*h))/A"}, {"y": "h"}),
}
MODELS = [two_compartment, gain_decay, lotka_volterra, sir, michaelis_menten, tank]
#: By hand (module docstring): (directions with x(0) unknown, of which scalings,
#: directions with x(0) known and generic).
BY_HAND = {
    "two_compartment": (1, 0, 0),
    "gain_decay": (1, 1, 0),
    "lotka_volterra": (1, 1, 0),
    "sir": (1, 1, 0),
    "michaelis_menten": (0, 0, 0),
    "tank": (1, 1, 1),
}


@pytest.mark.parametrize("factory", MODELS, ids=lambda f: f.__name__)
def test_directions_by_hand(factory):
    m = factory()
    k, ks, k_known = BY_HAND[m.name]
    r = structural_identifiability(("y",), model=m)
    assert r.rank.directions == k
    if r.rank.scaling_checked:  # the scaling analysis needs inputs today (issue 22 item 3)
        assert r.rank.scaling_directions == ks == len(r.families)
    assert r.verdict == ("identifiable" if k == 0 else f"not identifiable: {k} direction")
    assert r.identifiable_theta == (k == 0)
    rk = structural_identifiability(("y",), model=m, known_states=m.state_names)
    assert rk.rank.directions == k_known


def test_two_compartment_verdict_and_combinations():
    r = structural_identifiability(("y",), model=two_compartment())
    assert r.verdict == "not identifiable: 1 direction"
    assert r.families == ()  # no scaling explains it
    assert r.rank.nonscaling_directions == 1
    assert set(r.unidentifiable) == {"k01", "k21", "k12", "k02"}
    k01, k21, k12, k02 = sp.symbols("k01 k21 k12 k02")
    found = [sp.sympify(c) for c in r.rank.combinations]
    found += [sp.Mul(*[sp.Symbol(n) ** e for n, e in mono.items()]) for mono in r.rank.monomials]
    # The transfer function's coefficients, by hand: same span (up to products).
    assert {sp.expand(q) for q in found} == {k01 + k21, k02 + k12, k12 * k21}
    assert r.is_identifiable({"k12": 1, "k21": 1})
    assert not r.is_identifiable({"k12": 1})
    assert "not a scaling" in r.describe()
    # Fixing one parameter removes the direction (found by the rank test).
    assert ("k01",) in r.must_fix


def test_two_compartment_initial_state():
    m = two_compartment()
    known = rank_test(m, ["y"], known_states=["x1", "x2"])
    assert known.identifiable and known.proved and known.error_bound == 0
    r0 = rank_test(m, ["y"], known_states={"x1": 0, "x2": 0})
    assert r0.verdict == "not identifiable: 1 direction"


def test_identifiable_only_with_known_initial_state():
    m = gain_decay()
    r = structural_identifiability(("y",), model=m)
    assert [dict(f) for f in r.families] == [{"b": 1, "c": -1}]
    assert set(r.unidentifiable) == {"b", "c"}
    assert r.is_identifiable({"b": 1, "c": 1}) and r.is_identifiable({"a": 1})
    known = structural_identifiability(("y",), model=m, known_states=["x"])
    assert known.identifiable_theta and known.families == ()


# --------------------------------------------------------------------------------------
# Oracle 1: an independent rank written here with sympy (exact over Q)
# --------------------------------------------------------------------------------------
def _sympy_directions(m, known_x0=False, seed=3):
    """dim θ − (rank J − rank J_x0), J the Jacobian of y, y', y'', ... (sympy Lie
    derivatives, input derivatives as symbols) at a random rational point, with rows
    added until the rank over (x(0), θ) stops growing (then it never grows again)."""
    rng = random.Random(seed)
    x, th, us = list(m.x), list(m.theta), list(m.u)
    f = m.drift + (m.g * m.u if us else sp.zeros(len(x), 1))
    order = len(x) + len(th)
    ujet = {u: [u] + [sp.Symbol(f"{u}_{j}") for j in range(1, order + 2)] for u in us}
    pt = {s: sp.Rational(rng.randint(2, 97), rng.randint(2, 97)) for s in x + th}
    for jet in ujet.values():
        pt.update({s: sp.Rational(rng.randint(-50, 50), rng.randint(1, 9)) for s in jet})

    def D(e):
        out = sum(sp.diff(e, xi) * fi for xi, fi in zip(x, f, strict=True))
        for jet in ujet.values():
            out += sum(sp.diff(e, jet[j]) * jet[j + 1] for j in range(order + 1))
        return sp.cancel(out)

    d, rows, last = m.output_exprs[0], [], -1
    for _ in range(order + 1):
        rows.append([sp.diff(d, c).subs(pt) for c in x + th])
        r = sp.Matrix(rows).rank()
        if r == last:
            break
        last, d = r, D(d)
    J = sp.Matrix(rows)
    if known_x0:
        return len(th) - J[:, len(x) :].rank()
    return len(th) - (J.rank() - J[:, : len(x)].rank())


@pytest.mark.parametrize(
    "factory",
    [
        two_compartment,
        gain_decay,
        sir,
        # Symbolic Lie derivatives grow: several seconds each on a loaded machine.
        pytest.param(lotka_volterra, marks=pytest.mark.slow),
        pytest.param(michaelis_menten, marks=pytest.mark.slow),
    ],
    ids=lambda f: f.__name__,
)
def test_agrees_with_a_sympy_rank(factory):
    m = factory()
    for known in (False, True):
        kn = m.state_names if known else None
        assert rank_test(m, ["y"], known_states=kn).directions == _sympy_directions(m, known)


# --------------------------------------------------------------------------------------
# Oracle 2: symident (1-20 s per model: slow)
# --------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("factory", MODELS, ids=lambda f: f.__name__)
def test_agrees_with_symident(factory):
    si = pytest.importorskip("symident")
    m = factory()
    odes, obs = SYMIDENT[m.name]
    inputs = ["u"] if m.inputs else []
    res = si.detect(si.Model(odes, obs, known_inputs=inputs)).to_dict()
    mine = structural_identifiability(("y",), model=m)
    assert mine.rank.directions == res["dim"] - res["rank"]
    assert mine.identifiable_theta == res["identifiable"]
    scal = [s for s in res["symmetries"] if s["type"] == "scaling"]
    # symident leaves the tank's direction unreconstructed ("general").
    if m.name != "tank" and mine.rank.scaling_checked:
        assert mine.rank.scaling_directions == len(scal)


@pytest.mark.slow
def test_two_compartment_known_state_agrees_with_symident():
    si = pytest.importorskip("symident")
    odes, obs = SYMIDENT["two_compartment"]
    known = si.Model(
        odes, obs, known_inputs=["u"], trafo={"x1": "a1", "x2": "a2"}, fixed=["a1", "a2"]
    )
    zero = si.Model(odes, obs, known_inputs=["u"], trafo={"x1": "0", "x2": "0"})
    m = two_compartment()
    assert si.detect(known).to_dict()["identifiable"]
    assert rank_test(m, ["y"], known_states=["x1", "x2"]).identifiable
    d = si.detect(zero).to_dict()
    assert d["dim"] - d["rank"] == 1
    assert rank_test(m, ["y"], known_states={"x1": 0, "x2": 0}).directions == 1


# --------------------------------------------------------------------------------------
# The cylinder: the rank test agrees with the scaling families of test_identifiability
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("measured", "fixed", "k"),
    [
        (("s", "p_plus", "p_minus"), (), 1),
        (("s", "p_plus", "p_minus"), ("A+",), 0),
        (("s",), (), 2),
        (("p_plus", "p_minus"), (), 2),
        (("f",), (), 2),
    ],
)
def test_cylinder_rank_equals_scaling_families(measured, fixed, k):
    r = structural_identifiability(measured, fixed)
    assert len(r.families) == k
    assert r.rank.directions == k and r.rank.scaling_directions == k
    assert {b.branch for b in r.rank.branches} == {"u > 0", "u < 0"}
    assert r.rank.notes == ()


def test_known_state_needs_orders_beyond_the_unknown_count():
    """x1' = x2, x2' = -a x1 + u, y = x1 with x(0) known: y and y' do not involve a,
    y'' = -a y + u does. One unknown, but order 2 is needed (the order bound is
    dim x + dim θ, not the number of unknowns)."""
    a = sp.Symbol("a", positive=True)
    x1, x2, u = sp.symbols("x1 x2 u", real=True)
    m = _model(
        "oscillator",
        {x1: "m", x2: "m/s"},
        {a: "1/s**2"},
        [x2, -a * x1],
        {"y": (x1, "m")},
        {u: "m/s**2"},
        sp.Matrix([0, 1]),
    )
    assert rank_test(m, ["y"], known_states=["x1", "x2"]).identifiable
    assert rank_test(m, ["y"]).identifiable


def test_identifiable_with_an_unobservable_state_is_sampled_not_proved():
    """x1' = -a x1 + u, x2' = -a x2, y = x1: a is identifiable, x2(0) never is, so J has
    no full column rank and the verdict carries the probability bound."""
    a = sp.Symbol("a", positive=True)
    x1, x2, u = sp.symbols("x1 x2 u", real=True)
    m = _model(
        "hidden",
        {x1: "m", x2: "m"},
        {a: "1/s"},
        [-a * x1, -a * x2],
        {"y": (x1, "m")},
        {u: "m/s"},
        sp.Matrix([1, 0]),
    )
    r = rank_test(m, ["y"])
    assert r.identifiable and not r.proved and 0 < r.error_bound < 1e-12
    assert rank_test(m, ["y"], known_states=["x1", "x2"]).proved


def test_error_bound_is_small_and_stated():
    r = rank_test(two_compartment(), ["y"])
    assert not r.proved and 0 < r.error_bound < 1e-12
    assert r.as_dict()["prime"] == 2**61 - 1


def test_unsupported_function_is_one_line_and_the_verdict_says_not_checked():
    a = sp.Symbol("a", positive=True)
    x, u = sp.symbols("x u", real=True)
    m = _model(
        "sine", {x: "1"}, {a: "1/s"}, [-a * sp.sin(x)], {"y": (x, "1")}, {u: "1/s"}, sp.Matrix([1])
    )
    with pytest.raises(ParameterError, match="rank test: sin"):
        rank_test(m, ["y"])
    r = structural_identifiability(("y",), model=m)
    assert r.rank is None and not r.identifiable_theta
    assert r.verdict.startswith("no scaling symmetry; other symmetries not checked")


def test_exp_and_tanh_terms():
    """x' = -a tanh(b x) + u, y = x: a and b enter y' = -a tanh(b y) + u separately
    (identifiable). y = c exp(x) with x' = b u: log y = log c + x(0) + b ∫u, so only
    c e^{x(0)} and b are determined, (c, x(0)) -> (c λ, x(0) − log λ) is 1 direction; with
    x' = -a x + u instead, (log y)' = -a (log y − log c) + u determines c."""
    a, b, c = sp.symbols("a b c", positive=True)
    x, u = sp.symbols("x u", real=True)
    m1 = _model(
        "tanh_decay",
        {x: "1"},
        {a: "1/s", b: "1"},
        [-a * sp.tanh(b * x)],
        {"y": (x, "1")},
        {u: "1/s"},
        sp.Matrix([1]),
    )
    assert rank_test(m1, ["y"]).identifiable
    m2 = _model(
        "exp_out",
        {x: "1"},
        {b: "1/m", c: "1"},
        [sp.Integer(0)],
        {"y": (c * sp.exp(x), "1")},
        {u: "m/s"},
        sp.Matrix([b]),
    )
    r = rank_test(m2, ["y"])
    assert r.directions == 1 and r.unidentifiable == ("c",)
    assert rank_test(m2, ["y"], known_states=["x"]).identifiable
    m3 = _model(
        "exp_decay",
        {x: "1"},
        {a: "1/s", c: "1"},
        [-a * x],
        {"y": (c * sp.exp(x), "1")},
        {u: "1/s"},
        sp.Matrix([1]),
    )
    assert rank_test(m3, ["y"]).identifiable


def test_coulomb_friction_cylinder_tanh_agrees_with_its_scaling_family():
    from symhyd.models import get

    r = structural_identifiability(
        ("s", "p_plus", "p_minus"), model=get("cylinder-coulomb-friction")
    )
    assert [dict(f) for f in r.families] == [{"M": 1, "D": 1, "A+": 1, "A-": 1, "C": 1, "F_c": 1}]
    assert r.rank.directions == r.rank.scaling_directions == 1


def test_bad_names():
    m = two_compartment()
    with pytest.raises(ParameterError, match="known_states"):
        rank_test(m, ["y"], known_states=["z"])
    with pytest.raises(ParameterError, match="outputs"):
        rank_test(m, ["q"])
