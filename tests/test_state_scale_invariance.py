"""Theorem 1 taken literally by the simulator: a model whose states no rule of
:func:`symhyd.numeric.domain.scale_function` covers (no Ω face bounds them) takes the same
steps in the original and in every scaled representation.

The Duffing oscillator has no bounded state. Its error scales come from a
structure-preserving scaling of the model (they transform like the states), so each of its
three admitting unity sets gives a scaled run that is the original one divided by X, step
for step. A constant scale (1 m, 1 kg m/s) would change the error test between the
representations; on this model that gave 751 against 728 steps and 2.4e-10 apart.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import symhyd as sh

m, c, k, k3 = sp.symbols("m c k k3", positive=True)
q, p, F = sp.symbols("q p F", real=True)
DUFFING = sh.PortHamiltonianModel(
    name="duffing_unbounded",
    states={q: "m", p: "kg*m/s"},
    inputs={F: "N"},
    parameters={m: "kg", c: "N*s/m", k: "N/m", k3: "N/m**3"},
    H=p**2 / (2 * m) + k * q**2 / 2 + k3 * q**4 / 4,
    J=sp.Matrix([[0, 1], [-1, 0]]),
    R=sp.diag(0, c),
    g=sp.Matrix([0, 1]),
)
THETA = {"m": 2.0, "c": 0.5, "k": 8.0, "k3": 1.0}


@pytest.mark.parametrize("unity", [("m", "c", "k3"), ("m", "k", "k3"), ("c", "k", "k3")])
def test_both_representations_take_the_same_steps(unity):
    sc = sh.derive_scaling(DUFFING, unity=list(unity))
    sym = {s: THETA[str(s)] for s in (m, c, k, k3)}
    T = float(sp.sympify(sc.T).subs(sym))
    X = np.array([float(sp.sympify(v).subs(sym)) for v in sc.X])
    U = float(sp.sympify(sc.U[0]).subs(sym))
    star = {name: float(sp.sympify(v).subs(sym)) for name, v in sc.theta_special.items()}
    t = np.linspace(0.0, 20.0, 201)
    orig = sh.simulate(DUFFING, THETA, [0.0, 0.0], sh.sine(1.0, 0.3), t)
    scaled = sh.simulate(DUFFING, star, [0.0, 0.0], sh.sine(1.0 / U, 0.3 * T), t / T)
    assert orig.steps == scaled.steps
    err = np.max(np.abs(orig.x / X - scaled.x)) / np.max(np.abs(scaled.x))
    assert err < 1e-12, err
