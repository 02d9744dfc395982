"""Units at the boundary: --theta with units equals the SI call; wrong dimensions exit 2.

Truths: the unit definitions (1 bar = 1e5 Pa, 1 mm = 1e-3 m, 1 cm^2 = 1e-4 m^2, 1 psi =
6894.757 Pa), and the paper's Figure 2 values in SI.
"""

import json
import subprocess
import sys

import pytest

from symhyd.cli import main
from symhyd.errors import ParameterError
from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA
from symhyd.quantities import fmi_unit, theta_with_units, to_si

WITH_UNITS = "M=14 kg,D=3200 N*s/m,L=75 mm,A+=7 cm^2,A-=5.4 cm^2,b=5300 bar,C=1.6e-4,P=70 bar"
SI = "14,3200,0.075,7e-4,5.4e-4,5.3e8,1.6e-4,7e6"


def test_units_convert_to_si_exactly():
    assert theta_with_units(WITH_UNITS) == FIGURE2_THETA
    assert theta_with_units(SI) == FIGURE2_THETA  # the old form: bare SI numbers
    assert to_si("P", "1000 psi", "Pa") == pytest.approx(6.894757e6, rel=1e-7)
    assert to_si("C", "1.6e-4 m^2.5/kg^0.5", "sqrt(m^5/kg)") == 1.6e-4
    pint = pytest.importorskip("pint")
    assert to_si("L", pint.UnitRegistry().Quantity(75, "mm"), "m") == 0.075
    shuffled = ",".join(reversed(WITH_UNITS.split(",")))
    assert theta_with_units(shuffled) == FIGURE2_THETA


@pytest.mark.parametrize(
    "text,word",
    [
        (WITH_UNITS.replace("L=75 mm", "L=70 bar"), "parameter L"),
        (WITH_UNITS.replace("M=14 kg", "M=14 m"), "parameter M"),
        (WITH_UNITS.replace(",P=70 bar", ""), "missing parameter"),
        (WITH_UNITS + ",Q=1", "unknown parameter"),
        ("M=14 kg,3200", "mixes"),
    ],
)
def test_bad_quantities_name_the_parameter(text, word):
    with pytest.raises(ParameterError, match=word):
        theta_with_units(text)


def test_derive_with_units_equals_the_si_call(capsys):
    outs = []
    for theta in (WITH_UNITS, SI):
        assert main(["derive", "--theta", theta, "--json", "--no-enumeration"]) == 0
        outs.append(json.loads(capsys.readouterr().out))
    assert outs[0] == outs[1]


def test_derive_wrong_unit_exits_2_with_one_line():
    r = subprocess.run(
        [sys.executable, "-m", "symhyd.cli", "derive", "--no-enumeration", "--theta",
         WITH_UNITS.replace("L=75 mm", "L=70 bar")],
        capture_output=True,
        text=True,
    )  # fmt: skip
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "parameter L" in lines[0] and "expected a value in m" in lines[0]


def test_fmi_unit_declarations():
    pa = fmi_unit("Pa")
    assert (pa.name, pa.exponents) == ("Pa", {"kg": 1, "m": -1, "s": -2})
    assert fmi_unit("(kg*m/s)/s").name == "kg.m/s2"
    assert fmi_unit("sqrt(m^5/kg)").exponents is None  # FMI 2 allows integer exponents only
