"""User-file models for the hand-over tests (FMU, python-control): written to a file and read
back through ``symhyd.models.get_card("FILE.py:NAME")``, as a user's model arrives.

- ``msd``: a linear mass-spring-damper, m q'' + c q' + k q = F (one input, no faces).
- ``msd2``: a hardening spring with two inputs, a force F on the mass and a velocity w
  imposed on the spring's end: q' = p/m + w, p' = -(k q + k3 q^3) - c p/m + F.
- ``osc``: the damped oscillator with no input (an autonomous model).
- ``bounded``: an undamped mass on a spring between walls at q = +-L/2, with no nominal
  value for its parameter L (a name the paper's cylinder also has).
"""

from __future__ import annotations

from pathlib import Path

SOURCE = """
import sympy as sp

import symhyd as sh
from symhyd.models.card import ModelCard

m, c, k, k3, L = sp.symbols("m c k k3 L", positive=True)
q, p, F, w = sp.symbols("q p F w", real=True)
J = sp.Matrix([[0, 1], [-1, 0]])
UNITS = {m: "kg", c: "N*s/m", k: "N/m"}


def _model(name, inputs, g, H=None, parameters=UNITS, R=sp.diag(0, c), **kw):
    return sh.PortHamiltonianModel(
        name=name, states={q: "m", p: "kg*m/s"}, inputs=inputs, parameters=parameters,
        H=p**2 / (2 * m) + k * q**2 / 2 if H is None else H, J=J, R=R, g=g, **kw,
    )


msd = ModelCard(
    _model("msd", {F: "N"}, sp.Matrix([0, 1]), outputs={"q": (q, "m"), "v": (p / m, "m/s")}),
    nominal={"m": 2.0, "c": 0.8, "k": 50.0},
    nominal_source="test",
)

msd2 = ModelCard(
    _model(
        "msd2",
        {F: "N", w: "m/s"},
        sp.Matrix([[0, 1], [1, 0]]),
        H=p**2 / (2 * m) + k * q**2 / 2 + k3 * q**4 / 4,
        parameters={**UNITS, k3: "N/m**3"},
        outputs={"q": (q, "m"), "v": (p / m, "m/s")},
    ),
    nominal={"m": 2.0, "c": 0.8, "k": 50.0, "k3": 400.0},
    unity=("m", "k", "k3"),
)

osc = ModelCard(
    _model("osc", {}, sp.zeros(2, 0), outputs={"q": (q, "m")}),
    nominal={"m": 2.0, "c": 0.8, "k": 50.0},
)


def bounded():
    model = _model(
        "bounded",
        {F: "N"},
        sp.Matrix([0, 1]),
        parameters={m: "kg", k: "N/m", L: "m"},
        R=sp.zeros(2, 2),
        domain={"q_upper": L / 2 - q, "q_lower": L / 2 + q},
        outputs={"q": (q, "m")},
    )
    return ModelCard(model, nominal={"m": 2.0, "k": 50.0})  # L: no nominal value
"""

#: The nominal values the file gives (SI).
NOMINAL = {"m": 2.0, "c": 0.8, "k": 50.0, "k3": 400.0}


def write(folder) -> Path:
    """Write the models' file into ``folder`` and return its path."""
    path = Path(folder) / "msd.py"
    path.write_text(SOURCE)
    return path
