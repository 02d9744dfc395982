"""The port-Hamiltonian model: structure, equations (1), power balance, units."""

import random

import sympy as sp

from symhyd.models.hydraulic_cylinder.model import BRANCHES, nominal_model
from symhyd.models.hydraulic_cylinder.paper import PARAMETER_DIMENSIONS
from symhyd.models.hydraulic_cylinder.parameters import PARAMETER_NAMES
from symhyd.symbolic.units import dimension_vector


def test_structure_report_all_true():
    rep = nominal_model().check_structure()
    assert rep.J_skew and rep.R_psd and rep.power_balance and rep.equations_match_paper
    assert rep.ok


def test_equations_1_match_the_printed_paper_term_by_term():
    m = nominal_model()
    M, D, L, Ap, Am, b, C, P = m.theta
    s, pm, pp, pn = m.x
    u = m.u
    v = sp.Symbol("v", real=True)
    for br, (Bp, Bn) in {
        "pos": (C * sp.sqrt(P - pp), C * sp.sqrt(pn)),
        "neg": (C * sp.sqrt(pp), C * sp.sqrt(P - pn)),
    }.items():
        eq = m.equations_1(br)
        # Typed from the paper, equation (1) with (2):
        assert sp.simplify(eq["ds/dt"] - v) == 0
        assert sp.expand(eq["M s''"] - (-D * v + Ap * pp - Am * pn)) == 0
        assert sp.simplify(eq["dp+/dt"] - b / (Ap * (L / 2 + s)) * (-Ap * v + Bp * u)) == 0
        assert sp.simplify(eq["dp-/dt"] - b / (Am * (L / 2 - s)) * (Am * v - Bn * u)) == 0


def test_power_balance_numerically_at_random_points():
    # dH/dt = grad(H).f must equal -D v^2 + y u, evaluated independently of simplify.
    m = nominal_model()
    rng = random.Random(1)
    for br in BRANCHES:
        dHdt = (m.grad_H.T * m.rhs(br))[0]
        target = -m.theta[1] * m.velocity() ** 2 + m.output(br) * m.u
        for _ in range(5):
            vals = {t: rng.uniform(0.5, 2.0) for t in m.theta}
            vals[m.theta[7]] = 10.0
            vals.update({m.x[0]: rng.uniform(-0.2, 0.2), m.x[1]: rng.uniform(-1, 1)})
            vals.update({m.x[2]: rng.uniform(0, 9), m.x[3]: rng.uniform(0, 9)})
            vals[m.u] = rng.uniform(0.1, 1) * (1 if br == "pos" else -1)
            assert abs(float(dHdt.subs(vals) - target.subs(vals))) < 1e-9


def test_closed_valve_has_zero_flow_and_piecewise_is_respected():
    m = nominal_model()
    f = m.rhs()
    f0 = f.subs(m.u, 0)
    M, D, L, Ap, Am, b, C, P = m.theta
    assert sp.simplify(f0[2] + b * m.x[1] / (M * (L / 2 + m.x[0]))) == 0


def test_parameter_units_are_si():
    vec = {n: dimension_vector(PARAMETER_DIMENSIONS[n]) for n in PARAMETER_NAMES}
    assert vec["M"] == (1, 0, 0)
    assert vec["D"] == (1, 0, -1)  # N s / m = kg / s
    assert vec["C"] == (sp.Rational(-1, 2), sp.Rational(5, 2), 0)  # sqrt(m^5/kg)
    assert vec["b"] == vec["P"] == (1, -1, -2)


def test_flow_has_dimension_of_volume_rate():
    # Q = C sqrt(P) u: C [sqrt(m^5/kg)] * sqrt(Pa) * m -> m^3/s
    c = dimension_vector(PARAMETER_DIMENSIONS["C"])
    p = dimension_vector(PARAMETER_DIMENSIONS["P"])
    q = tuple(ci + pi / 2 + (0, 1, 0)[i] for i, (ci, pi) in enumerate(zip(c, p, strict=True)))
    assert q == (0, 3, -1)


def test_symbolic_layer_imports_no_casadi():
    import subprocess
    import sys

    code = (
        "import sys; import symhyd.models.hydraulic_cylinder.model, symhyd.symbolic.scaling, symhyd.symbolic.groups, symhyd.symbolic.matching, symhyd.symbolic.linearization, symhyd.symbolic.units, symhyd.symbolic.phmodel, symhyd.models.hydraulic_cylinder.paper, symhyd.models.hydraulic_cylinder.linear; "
        "print('casadi' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
