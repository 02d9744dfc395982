"""A warm sweep worker takes the chunk path's derived pieces from the disk cache.

Each check runs fresh processes on one cache directory: a cold one (computes and stores),
then a warm one in which every symbolic derivation of the chunk path raises (the scaling,
the Ω faces, the state scales, the margins, the linearization, lambdify). The warm one must
still run a compiled point, with the same numbers bit for bit as the cold one and as one
with ``SYMHYD_CACHE=off``; the pieces read back are held to closed forms of the cylinder
(its groups, Ω box center and state scales), and a user model from a file is cached the
same way, keyed by its declaration and its card's unity set.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Run in the child: the derivations a warm worker must not reach raise.
POISON = """
import sympy
import symhyd.symbolic.scaling as scaling
import symhyd.numeric.domain as domain
import symhyd.numeric.functions as functions
import symhyd.experiment.generic as generic

def _boom(*a, **k):
    raise AssertionError("derived on a warm cache")

scaling.derive_scaling = _boom
for name in ("_face_analysis", "_scale_function", "_margin_function", "_face_coefficients"):
    setattr(domain, name, _boom)
functions._linearized = _boom
generic._switching = _boom
sympy.lambdify = _boom
"""

CYLINDER = """
import json
import numpy as np
from symhyd.models import get_card
from symhyd.experiment.generic import experiment_groups, _operating_function
from symhyd.experiment.generic_points import compiled_points
from symhyd.numeric.domain import scale_function

card = get_card("cylinder")
groups = experiment_groups(card)
values = {g.parameter: v for g, v in zip(groups, (1.0, 0.9, 0.035))}
r = compiled_points(card, [(values, 10.0), ({**values, "D": 0.2}, 0.5)],
                    {"method": "rosenbrock", "amplitude": 0.01, "periods": 5.0})
th = [2.0, 0.3, 0.5, 1.5, 0.9, 7.0, 3.0, 11.0]  # M D L A+ A- b C P
print(json.dumps({
    "groups": [[g.parameter, g.label, g.coord, g.formula] for g in groups],
    "fit": r.fit.tolist(), "escape_time": [float(x) for x in r.escape_time],
    "steps": r.steps.tolist(), "status": r.status.tolist(),
    "operating": [float(x) for x in _operating_function(card.model)(th)],
    "scale": np.array(scale_function(card.model)(th), dtype=float).ravel().tolist(),
}))
"""

#: m q'' + c q' + k q = F with a stroke |q| < L (a user's file, as tests/test_generic_sweep.py).
MSD = """
import sympy as sp
import symhyd as sh
from symhyd.models.card import ModelCard

m, c, k, L = sp.symbols("m c k L", positive=True)
q, p, F = sp.symbols("q p F", real=True)

def msd():
    model = sh.PortHamiltonianModel(
        name="msd", states={q: "m", p: "kg*m/s"}, inputs={F: "N"},
        parameters={m: "kg", c: "N*s/m", k: "N/m", L: "m"},
        H=p**2 / (2 * m) + k * q**2 / 2, J=sp.Matrix([[0, 1], [-1, 0]]), R=sp.diag(0, c),
        g=sp.Matrix([0, 1]), domain={"q_upper": L - q, "q_lower": L + q},
        outputs={"q": (q, "m"), "v": (p / m, "m/s")},
    )
    return ModelCard(model, unity=("m", "k", "L"), amplitude=0.1)
"""

USER = """
import json, sys
from symhyd.models import get_card
from symhyd.models.card import ModelCard
from symhyd.experiment.generic import experiment_groups
from symhyd.experiment.generic_points import compiled_points

card = get_card(sys.argv[1] + ":msd")
other = ModelCard(card.model, unity=("c", "k", "L"), amplitude=0.1)
r = compiled_points(card, [({"c": 0.3}, 0.2), ({"c": 1.5}, 0.05)],
                    {"method": "rosenbrock", "periods": 5.0})
print(json.dumps({
    "groups": [[[g.parameter, g.label, g.formula] for g in experiment_groups(c)]
               for c in (card, other)],
    "fit": r.fit.tolist(), "escape_time": [float(x) for x in r.escape_time],
    "steps": r.steps.tolist(), "status": r.status.tolist(),
}))
"""


def _run(code: str, cache_dir: Path, *args, cache: str = "on", poison: bool = False):
    env = dict(os.environ, SYMHYD_CACHE_DIR=str(cache_dir), SYMHYD_CACHE=cache)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    src = (POISON if poison else "") + code
    out = subprocess.run(
        [sys.executable, "-c", src, *args], env=env, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def cylinder_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("cache")
    cold = _run(CYLINDER, d)
    warm = _run(CYLINDER, d, poison=True)
    off = _run(CYLINDER, tmp_path_factory.mktemp("unused"), cache="off")
    return cold, warm, off


def test_a_warm_worker_derives_nothing_and_gets_the_same_numbers(cylinder_runs):
    cold, warm, off = cylinder_runs
    # JSON floats round-trip exactly (repr): equal means bit-identical.
    assert warm == cold == off


def test_the_cached_pieces_are_the_cylinders_closed_forms(cylinder_runs):
    _, warm, _ = cylinder_runs
    # The paper's groups D* = D sqrt(L/(M b A+)), A* = A-/A+, P* = P/b.
    assert [g[:3] for g in warm["groups"]] == [
        ["D", "D*", "Dstar"],
        ["A-", "A*", "Astar"],
        ["P", "P*", "Pstar"],
    ]
    assert warm["groups"][1][3] == "A_{-}/A_{+}" and warm["groups"][2][3] == "P/b"
    M, L, Ap, P = 2.0, 0.5, 1.5, 11.0
    # Ω's box center (0, 0, P/2, P/2); scales: the stroke L, the momentum sqrt(M L A+ P)
    # (force A+ P over the stroke), the pressure range P.
    assert warm["operating"] == [0.0, 0.0, P / 2, P / 2]
    assert warm["scale"] == pytest.approx([L, (M * L * Ap * P) ** 0.5, P, P], rel=1e-15)


def test_a_user_model_from_a_file_is_cached_by_its_declaration_and_unity_set(tmp_path):
    path = tmp_path / "msd.py"
    path.write_text(MSD)
    d = tmp_path / "cache"
    cold = _run(USER, d, str(path))
    warm = _run(USER, d, str(path), poison=True)
    off = _run(USER, tmp_path / "unused", str(path), cache="off")
    assert warm == cold == off
    # Unity {m, k, L}: T = sqrt(m/k) and the one group c* = c/sqrt(m k); unity {c, k, L}:
    # T = c/k and the one group m* = m k/c² (another key: not the first card's group).
    (g1,), (g2,) = warm["groups"]
    assert g1[0] == "c" and g2[0] == "m"
    assert g1[2].replace(" ", "") in ("c/(sqrt(k)*sqrt(m))", "c/sqrt(k*m)")
    assert g2[2].replace(" ", "") in ("k*m/c**2", "m*k/c**2")
