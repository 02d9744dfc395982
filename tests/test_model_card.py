"""The model card: what travels with a model, for library models and a user's file alike.

Truths used: Section IV-A's test state x(0) = (0, 0, P/2, (A+/A-) P/2) worked out by hand
at Figure 2's values; Theorem 1's X_s^-1 x(0) = (0, 0, P*/2, P*/(2 A*)) (READING-NOTES §1);
the Duffing oscillator's equilibrium at F = 0 (q = p = 0); its derived unity set has 3 of
the 4 parameters, leaves the damping c as the group (the introduction's d* = d/sqrt(m k)) and preserves the structure (checked term by term by the symbolic layer).
"""

from __future__ import annotations

import math
import textwrap

import pytest

from symhyd import models
from symhyd.errors import ParameterError
from symhyd.models import card_of
from symhyd.models.card import ModelCard, load_model

DUFFING = textwrap.dedent(
    """
    import sympy as sp
    import symhyd as sh
    from symhyd.models.card import ModelCard

    m, c, k, k3 = sp.symbols("m c k k3", positive=True)
    q, p, F = sp.symbols("q p F", real=True)
    duffing = sh.PortHamiltonianModel(
        name="duffing",
        states={q: "m", p: "kg*m/s"}, inputs={F: "N"},
        parameters={m: "kg", c: "N*s/m", k: "N/m", k3: "N/m**3"},
        H=p**2 / (2 * m) + k * q**2 / 2 + k3 * q**4 / 4,
        J=sp.Matrix([[0, 1], [-1, 0]]), R=sp.diag(0, c), g=sp.Matrix([0, 1]),
        outputs={"q": (q, "m")},
        domain={"stroke": 1 - q**2 * k3 / k},
    )

    def duffing_card():
        return ModelCard(duffing, nominal={"m": 2.0, "c": 0.5, "k": 8.0, "k3": 1.0},
                         nominal_source="made up for the test")
    """
)


@pytest.fixture
def user_file(tmp_path):
    path = tmp_path / "my_model.py"
    path.write_text(DUFFING)
    return path


def test_cylinder_card_test_state_is_section_IVA():
    card = models.get_card("cylinder")
    th = dict(M=14.0, D=3200.0, L=0.075, Ap=7.0e-4, Am=5.4e-4, b=5.3e8, C=1.6e-4, P=7e6)
    x0 = card.x0(card.theta())
    assert x0.tolist() == pytest.approx([0.0, 0.0, th["P"] / 2, th["Ap"] / th["Am"] * th["P"] / 2])
    assert card.nominal_source.startswith("Figure 2")
    assert card.fit_output_names == ("p_plus", "p_minus", "f", "s")


def test_cylinder_card_at_theta_special_is_theorem1_state():
    card = models.get_card("cylinder")
    Dstar, Astar, Pstar = 4.1, 0.75, 0.028
    special = {"M": 1, "D": Dstar, "L": 1, "A+": 1, "A-": Astar, "b": 1, "C": 1, "P": Pstar}
    x0 = card.x0(card.theta(special))
    assert x0.tolist() == pytest.approx([0, 0, Pstar / 2, Pstar / (2 * Astar)])
    assert set(card.unity_set()) == {"M", "L", "A+", "b", "C"}


def test_variant_cards_share_the_cylinder_card_and_ask_for_added_parameters():
    card = models.get_card("cylinder-servo-valve")
    assert card.model.input_names[card.driven_input_index] == "u_ref"
    assert len(card.x0(card.theta({"tau": 1e-3}))) == len(card.model.states)
    with pytest.raises(ParameterError, match=r"\['tau'\]"):
        card.theta()


def test_user_file_model_gets_a_default_card(user_file):
    card = load_model(f"{user_file}:duffing")
    assert card.name == "duffing"
    assert [float(v) for v in card.initial_state_exprs()] == [0.0, 0.0]
    unity = card.unity_set()
    assert len(unity) == 3  # 4 parameters, 1 group (rank 3 of the dimension matrix)
    # The damping stays the group, as d* = d/sqrt(m k) in the paper's introduction.
    assert "c" not in unity
    from symhyd.symbolic.scaling import derive_scaling

    assert derive_scaling(card.model, unity).check().preserved
    with pytest.raises(
        ParameterError, match=r"no nominal value for parameter\(s\) \['m', 'c', 'k', 'k3'\]"
    ):
        card.theta()
    assert load_model(str(user_file)) == card  # the file's only model
    # The same model value reaches the same card everywhere.
    assert card_of(card.model) == card


def test_user_file_function_returning_a_card(user_file):
    card = load_model(f"{user_file}:duffing_card")
    assert card.theta() == (2.0, 0.5, 8.0, 1.0)
    assert models.get_card(f"{user_file}:duffing_card") == card
    assert models.resolve(f"{user_file}:duffing").name == "duffing"


@pytest.mark.parametrize(
    "spec, message",
    [
        ("{d}/missing.py:x", "no such file"),
        ("{f}:nothing", "has no name 'nothing'"),
        ("{f}:sp", "not a PortHamiltonianModel"),
        ("{d}/two.py", "name the model as"),
        ("{d}/broken.py:x", "syntax error at line 1"),
        ("{d}/raises.py:x", "running it failed: ZeroDivisionError"),
    ],
)
def test_bad_files_are_one_line_errors(tmp_path, user_file, spec, message):
    (tmp_path / "broken.py").write_text("def (:\n")
    (tmp_path / "raises.py").write_text("x = 1 / 0\n")
    (tmp_path / "two.py").write_text(DUFFING + "\nsecond = duffing\n")
    with pytest.raises(ParameterError, match=message) as info:
        load_model(spec.format(d=tmp_path, f=user_file))
    assert "\n" not in str(info.value)


def test_card_refuses_values_that_do_not_fit_the_model(user_file):
    model = load_model(f"{user_file}:duffing").model
    with pytest.raises(ParameterError, match="unknown parameter"):
        ModelCard(model, nominal={"L": 0.075})
    with pytest.raises(ParameterError, match="must be finite and > 0"):
        ModelCard(model, nominal={"m": -1})
    with pytest.raises(ParameterError, match="initial_state has 1 entries"):
        ModelCard(model, initial_state=[0])
    with pytest.raises(ParameterError, match="not declared outputs"):
        ModelCard(model, fit_outputs=["s"])
    with pytest.raises(ParameterError, match="amplitude must be > 0"):
        ModelCard(model, amplitude=math.nan)


def test_a_bare_model_keeps_the_card_it_came_with(tmp_path):
    # Two files declare equal equations with different nominal values: each model object
    # gets its own file's card, never the other's (cards are remembered by object, not value).
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text(DUFFING)
    b.write_text(DUFFING.replace('"m": 2.0', '"m": 3.0'))
    card_a = load_model(f"{a}:duffing_card")
    card_b = load_model(f"{b}:duffing_card")
    assert card_a.model == card_b.model and card_a.model is not card_b.model
    assert card_of(card_a.model).theta()[0] == 2.0
    assert card_of(card_b.model).theta()[0] == 3.0
    # A third, equal model built anew matches two different cards: it gets neither.
    c = tmp_path / "c.py"
    c.write_text(DUFFING)
    bare = load_model(f"{c}:duffing").model
    assert bare == card_a.model
    assert not card_of(bare).nominal_values
