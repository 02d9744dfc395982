"""User-declared port-Hamiltonian models the library does not ship, through the symbolic layer.

The second user model is a mass on a hardening (Duffing) spring with viscous damping,
driven by a force F:

    H = p²/(2m) + k q²/2 + k3 q⁴/4,  J = [[0, 1], [−1, 0]],  R = diag(0, c),  g = (0, 1).

Worked out by hand (independent of the code): making m, k, k3 unity needs
X_q = sqrt(k/k3) (so k q² and k3 q⁴ balance), E = k X_q² = k²/k3, X_p = sqrt(m E),
T = X_q X_p / E = sqrt(m/k) (from J12 = 1), U = X_p/T = k sqrt(k/k3) (from g2 = 1), and the
single remaining group is c* = c E T / X_p² = c/sqrt(m k) (twice the damping ratio).
With 5 scales (T, X_q, X_p, U, E) tied by the two unit entries J12 and g2, only 3 of the
4 parameters can be made 1: one group at least.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import sympy as sp

import symhyd as sh
from symhyd.errors import ParameterError
from symhyd.symbolic.groups import enumerate_unity_sets, invariant_groups, minimum_group_count
from symhyd.symbolic.linearization import linearize
from symhyd.symbolic.phmodel import PortHamiltonianModel, Variable
from symhyd.symbolic.scaling import check_structure_preservation, derive_scaling

ROOT = Path(__file__).resolve().parents[1]
# CI clones the project with shared/ beside it, as on the developers' machines;
# SYMHYD_SHARED points elsewhere (a git worktree, for instance).
SHARED = Path(os.environ.get("SYMHYD_SHARED", ROOT.parent / "shared"))
USER_MODEL = SHARED / "examples" / "user_model.py"

m, c, k, k3 = sp.symbols("m c k k3", positive=True)
q, p, F = sp.symbols("q p F", real=True)
UNITS = {m: "kg", c: "N*s/m", k: "N/m", k3: "N/m**3"}


def duffing(**change) -> PortHamiltonianModel:
    spec = dict(
        name="duffing",
        states={q: "m", p: "kg*m/s"},
        inputs={F: "N"},
        parameters=dict(UNITS),
        H=p**2 / (2 * m) + k * q**2 / 2 + k3 * q**4 / 4,
        J=sp.Matrix([[0, 1], [-1, 0]]),
        R=sp.diag(0, c),
        g=sp.Matrix([0, 1]),
        domain={"stroke": 1 - q**2 * k3 / k},
    )
    spec.update(change)
    return PortHamiltonianModel(**spec)


def _eq(a, b):
    return sp.simplify(sp.sympify(a) - sp.sympify(b)) == 0


def test_structure_of_the_user_model():
    rep = duffing().check_structure()
    assert rep.J_skew and rep.R_symmetric and rep.R_psd is True and rep.power_balance and rep.ok


def test_model_is_frozen_and_hashable():
    a, b = duffing(), duffing()
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    with pytest.raises(AttributeError):
        a.name = "other"


def test_user_model_scaling_matches_the_hand_derivation():
    sc = derive_scaling(duffing(), ["m", "k", "k3"])
    assert _eq(sc.T, sp.sqrt(m / k))
    assert _eq(sc.X[0], sp.sqrt(k / k3)) and _eq(sc.X[1], k * sp.sqrt(m / k3))
    assert _eq(sc.U[0], k * sp.sqrt(k / k3))
    assert _eq(sc.energy_scale, k**2 / k3)
    assert sc.theta_special["m"] == sc.theta_special["k"] == sc.theta_special["k3"] == 1
    assert _eq(sc.theta_special["c"], c / sp.sqrt(m * k))
    assert list(sc.groups) == ["c*"]
    assert sc.check().preserved


def test_theorem1_for_the_user_model_by_substitution():
    # Independent of the matcher: T X⁻¹ f(X x*, U u*; θ) == f(x*, u*; θ_special), in numbers.
    model = duffing()
    sc = derive_scaling(model, ["m", "k", "k3"])
    num = {m: 2.0, c: 0.7, k: 3.0, k3: 5.0}
    X = [float(sp.sympify(v).subs(num)) for v in sc.X]
    T, U = float(sc.T.subs(num)), float(sc.U[0].subs(num))
    star = {
        sym: float(sp.sympify(sc.theta_special[n]).subs(num)) for n, sym in model.params.items()
    }
    xs, us = {q: 0.3, p: -0.2}, {F: 0.4}
    f = model.rhs.subs({q: X[0] * xs[q], p: X[1] * xs[p], F: U * us[F], **num})
    scaled = [T / X[i] * float(f[i]) for i in range(2)]
    direct = [float(e) for e in model.rhs.subs({**xs, **us, **star})]
    assert scaled == pytest.approx(direct, rel=1e-12)


def test_minimum_group_count_and_enumeration_of_the_user_model():
    rank = minimum_group_count(duffing())
    assert rank.rank == 3 and rank.min_groups == 1
    # By hand: log-changes of (m, c, k, k3) over the free scales (log T, log X_q, log X_p)
    # are (−1,1,−1), (0,1,−1), (1,1,−1), (1,3,−1); {m, c, k} is the only dependent triple:
    # c²/(m k) is invariant, so m, c, k cannot all be 1.
    (inv,) = invariant_groups(duffing())
    assert sp.simplify(inv - c**2 / (m * k)) == 0 or sp.simplify(inv - m * k / c**2) == 0
    res = {r.unity: r for r in enumerate_unity_sets(duffing())}
    assert len(res) == 4  # 4 choose 3
    assert not res[("m", "c", "k")].admits and "invariant" in res[("m", "c", "k")].reason
    assert all(r.admits and len(r.groups) == 1 for u, r in res.items() if u != ("m", "c", "k"))


def test_a_non_preserving_scaling_names_its_equation_and_term():
    # Doubling U leaves the unit input gain g2 = 1 at 2: no θ' can absorb a bare number.
    model = duffing()
    T, Xq, Xp = sp.sqrt(m / k), sp.sqrt(k / k3), k * sp.sqrt(m / k3)
    chk = check_structure_preservation(model, T, (Xq, Xp), 2 * Xp / T)
    assert not chk.preserved and chk.theta_special is None
    assert chk.failing_equation == "equation 2: dp/dt"
    assert chk.failing_term == "F"


@pytest.mark.skipif(not USER_MODEL.exists(), reason="shared example not present")
def test_example1_like_scaling_fails_for_the_user_cylinder_with_spring():
    # user_model.py's cylinder + load spring with Example 1's X_p- = b A+/A-: the third
    # pressure equation loses the form (the same break as the paper's Example 1).
    ns = {}
    src = USER_MODEL.read_text().split("# 1. Structure")[0]
    exec(compile(src, str(USER_MODEL), "exec"), ns)
    model, sy = ns["model"], ns
    M, L, Ap, Am, b, C = (sy[n] for n in ("M", "L", "Ap", "Am", "b", "C"))
    T = sp.sqrt(M * L / (b * Ap))
    X = (L, sp.sqrt(M * L * b * Ap), b, b * Ap / Am)
    chk = check_structure_preservation(model, T, X, sp.sqrt(Ap**3 * L / M) / C)
    assert not chk.preserved
    assert chk.failing_equation == "equation 4: dp_n/dt"
    assert "p_m" in chk.failing_term


def test_an_indefinite_R_is_reported_and_still_scales():
    # R = diag(a, −c): a position leak a [s/kg] and negative damping. Indefinite, but the
    # structure matrices are still monomials, so the scaling exists. By hand (unity m,
    # k, k3): a* = a E T / X_q² = a sqrt(m k), c* = c/sqrt(m k).
    a = sp.Symbol("a", positive=True)
    model = duffing(parameters={**UNITS, a: "s/kg"}, R=sp.diag(a, -c))
    rep = model.check_structure()
    assert rep.R_psd is False and not rep.ok and "negative" in rep.evidence
    assert rep.J_skew and rep.power_balance  # the power balance identity still holds
    sc = derive_scaling(model, ["m", "k", "k3"])
    assert _eq(sc.theta_special["a"], a * sp.sqrt(m * k))
    assert _eq(sc.theta_special["c"], c / sp.sqrt(m * k))
    assert sc.check().preserved


def test_psd_unknown_comes_with_sampled_evidence():
    # c tanh(z)/z with z = p/(m v0) is >= 0, but sympy cannot sign it.
    v0 = sp.Symbol("v0", positive=True)
    z = p / (m * v0)
    model = duffing(parameters={**UNITS, v0: "m/s"}, R=sp.diag(0, c * sp.tanh(z) / z))
    rep = model.check_structure()
    assert rep.R_psd == "unknown" and not rep.ok
    assert "samples" in rep.evidence and "smallest eigenvalue" in rep.evidence


def test_linearization_of_the_user_model():
    # At rest: A = [[0, 1/m], [−k, −c/m]], B = (0, 1) (force input), by hand.
    lm = linearize(duffing(), [0, 0])
    assert lm.A == sp.Matrix([[0, 1 / m], [-k, -c / m]])
    assert lm.B == sp.Matrix([0, 1])


@pytest.mark.parametrize(
    "change, words",
    [
        (dict(parameters={**UNITS, k: "N"}), ["unit of k ('N')", "not dimensionally consistent"]),
        (dict(parameters={**UNITS, c: "N*s"}), ["unit of c ('N*s')", "would need"]),
        (dict(parameters={**UNITS, k: "N/furlong"}), ["parameter k", "furlong"]),
        (dict(domain={"stroke": "1 - q**2"}), ["domain face 'stroke'", "sympy expression"]),
        (dict(domain={"stroke": q**2 <= 1}), ["domain face 'stroke'", "sympy expression"]),
        (dict(J=sp.Matrix([[0, 1, 0], [-1, 0, 0]])), ["J must be square", "2x3"]),
        (dict(g=sp.Matrix([[0, 0], [1, 1]])), ["g must be 2x1", "2x2"]),
        (dict(H=p**2 / (2 * m) + sp.Symbol("K", positive=True) * q**2), ["symbol K", "H"]),
        (
            dict(
                parameters=(
                    *(Variable(z, u) for z, u in UNITS.items()),
                    Variable(k3, "N/m**3", "k3b"),
                )
            ),
            ["symbol k3 is declared twice"],
        ),
        (
            dict(
                parameters=(
                    *(Variable(z, u) for z, u in UNITS.items()),
                    Variable(sp.Symbol("z", positive=True), "1", "q"),
                )
            ),
            ["name 'q' is declared twice"],
        ),
    ],
)
def test_bad_declarations_give_one_line_naming_the_symbol(change, words):
    with pytest.raises(ParameterError) as err:
        duffing(**change)
    msg = str(err.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_parameter_not_declared_positive_is_refused():
    kk = sp.Symbol("k")  # no positive=True: the log-linear algebra needs positive symbols
    with pytest.raises(ParameterError, match="parameter k must be a positive symbol"):
        duffing(
            parameters={m: "kg", c: "N*s/m", kk: "N/m", k3: "N/m**3"},
            H=p**2 / (2 * m) + kk * q**2 / 2,
        )


def test_theta_values_by_name_or_sequence_and_errors():
    model = duffing()
    assert model.theta_values({"m": 1, "c": 2, "k": 3, "k3": 4}) == (1.0, 2.0, 3.0, 4.0)
    assert model.theta_values([1, 2, 3, 4]) == (1.0, 2.0, 3.0, 4.0)
    for bad, word in (({"m": 1, "c": 2, "k": 3}, "k3"), ([1, 2, -3, 4], "k"), ([1, 2], "4 values")):
        with pytest.raises(ParameterError, match=word):
            model.theta_values(bad)


def test_front_door_defaults_to_the_cylinder():
    assert sh.minimum_group_count().min_groups == 3
    assert sh.models.get("cylinder") is sh.models.resolve(None)
    with pytest.raises(ParameterError, match="unknown model"):
        sh.models.get("no-such-model")


def test_import_symhyd_is_light():
    code = "import sys, symhyd; print('casadi' in sys.modules, 'sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


@pytest.mark.skipif(not USER_MODEL.exists(), reason="shared example not present")
def test_user_model_example_runs_unchanged_from_the_project_root():
    r = subprocess.run(
        [sys.executable, str(USER_MODEL)],
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "HOME": str(Path.home())},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("user model ok: K* = ") and "min groups 4" in last, last
