"""The map tools' direct simulations run the one experiment of the model's card.

For the cylinder, the card's experiment (:class:`symhyd.design.map_model.MapModel`'s point
function, :func:`symhyd.experiment.generic_points.compiled_points`) must give the paper's
:func:`symhyd.paper.experiment.point.run_point` bit for bit, in both representations.
Independent truths: CASE-a of Figure 4(a), (D*, A*, P*, f*) = (0.0006, 0.5, 0.07, 0.001),
leaves Ω through s* = +1/2 at t*_e ≈ 288.3 (the paper's figure, READING-NOTES); a lag with
tau* = 0 is the plain cylinder (the servo valve's tau -> 0 limit is u = x_v).
"""

from __future__ import annotations

import math

import pytest

from symhyd.design.map_model import from_card, map_model
from symhyd.models import get_card
from symhyd.paper.experiment.point import run_point

#: (D*, A*, P*, f*): CASE-a (escapes), Remark 3's cylinder at the lowest f* (escapes late),
#: and points that exist.
POINTS = [
    (0.0006, 0.5, 0.07, 0.001),
    (3.96, 0.762, 0.0264, 0.001),
    (2.0, 0.8, 0.05, 0.3),
    (1.0, 0.5, 0.1, 0.05),
    (0.5, 0.9, 0.02, 0.01),
    (6.0, 0.9, 0.07, 10.0),
]

FIGURE2 = (14.0, 3200.0, 0.075, 7e-4, 5.4e-4, 5.3e8, 1.6e-4, 7e6)


def _same(card_result, paper_result):
    assert card_result.exists == paper_result.exists
    assert card_result.escape_reason == paper_result.escape_reason
    assert card_result.escape_time == paper_result.escape_time  # bit for bit (None alike)
    assert card_result.steps == paper_result.steps
    assert card_result.rhs_evals == paper_result.rhs_evals
    assert list(card_result.fit) == ["p_plus", "p_minus", "force", "s"]
    for k, v in paper_result.fit.items():
        w = card_result.fit[k]
        assert (math.isnan(v) and math.isnan(w)) or v == w, k


def test_case_a_leaves_omega_through_the_stroke_end():
    mm = map_model()
    r = mm.run_point({"Dstar": 0.0006, "Astar": 0.5, "Pstar": 0.07}, 0.001)
    assert not r.exists and r.escape_reason == "s_upper"
    assert r.escape_time == pytest.approx(288.3, abs=0.05)


@pytest.mark.parametrize("point", POINTS)
def test_the_card_experiment_is_the_papers_bit_for_bit(point):
    mm = map_model()
    *g, f = point
    gp = dict(zip(mm.group_axes, g, strict=True))
    _same(mm.run_point(gp, f), run_point(*point))
    # The physical cylinder of the tolerance checks: Figure 2's M, L, A+, b, C kept.
    _same(
        mm.run_point(gp, f, representation="original", base_theta=FIGURE2),
        run_point(*point, representation="original", base_theta=FIGURE2),
    )


def test_many_points_in_one_call_are_each_points_own_result():
    mm = map_model()
    gps = [dict(zip(mm.group_axes, p[:3], strict=True)) for p in POINTS]
    runs = mm.run_points(gps, [p[3] for p in POINTS])
    for p, r in zip(POINTS, runs, strict=True):
        _same(r, run_point(*p))


def test_the_design_existence_and_locate_run_the_card_experiment():
    from symhyd.identification.locate import locate
    from symhyd.paper.design.existence import design_existence

    fs = [0.001, 0.02, 0.3]
    d = design_existence((3.96, 0.762, 0.0264), fs)
    for row, f in zip(d.per_frequency, fs, strict=True):
        r = run_point(3.96, 0.762, 0.0264, f)
        assert (row["exists"], row["escape_time"], row["escape_reason"]) == (
            r.exists,
            r.escape_time,
            r.escape_reason,
        )
    loc = locate(FIGURE2, frequencies=[0.02, 0.3])
    g = loc.groups
    for row in loc.frequencies:
        r = run_point(g["D*"], g["A*"], g["P*"], row.fstar)
        assert row.exists == r.exists and row.fit == r.fit


def test_the_cylinder_cards_map_is_the_generic_one_with_the_papers_fit_names():
    mm, generic = map_model(), from_card(get_card("cylinder"))
    assert mm.group_axes == generic.group_axes and mm.groups == generic.groups
    gp = {"Dstar": 2.0, "Astar": 0.8, "Pstar": 0.05}
    a, b = mm.run_point(gp, 0.3), generic.run_point(gp, 0.3)
    # The same numbers; the paper's file names the card's output f "force".
    assert list(a.fit.values()) == list(b.fit.values())
    assert list(b.fit) == list(get_card("cylinder").fit_output_names)


def test_a_variant_at_tau_zero_is_the_cylinder():
    mm = map_model("cylinder-servo-valve")
    cyl = map_model()
    gp = {"Dstar": 2.0, "Astar": 0.8, "Pstar": 0.05}
    r = mm.run_point({**gp, "taustar": 0.0}, 0.3)
    c = cyl.run_point(gp, 0.3)
    assert r.exists == c.exists
    for k in c.fit:
        assert r.fit[k] == pytest.approx(c.fit[k], abs=1e-6)
