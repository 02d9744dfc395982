"""The D*A*P* grids: paper values (typed from Section IV-B), small grid, parsing, errors."""

import numpy as np
import pytest

from symhyd.errors import ParameterError
from symhyd.experiment.grid import (
    PAPER_FREQUENCIES,
    SweepGrid,
    make_grid,
    paper_grid,
    parse_axis,
    parse_frequencies,
    small_grid,
)


def test_paper_grid_matches_section_IV_B():
    g = paper_grid()
    k = np.arange(11)
    # Typed from the paper: D* = 0.0006 + 1.12k, A* = 0.5 + 0.05k, P* = 1.4e-5 + 0.007k.
    np.testing.assert_allclose(g.Dstar, 0.0006 + 1.12 * k, rtol=1e-12)
    np.testing.assert_allclose(g.Astar, 0.5 + 0.05 * k, rtol=1e-12)
    np.testing.assert_allclose(g.Pstar, 1.4e-5 + 0.007 * k, rtol=1e-12)
    assert g.freq == (0.001, 0.002, 0.003, 0.02, 0.1, 0.3, 0.5, 10.0)
    assert g.n_points == 1331 and g.size == 10648
    assert g.Dstar[-1] == 11.2006 and g.Astar[-1] == 1.0 and g.Pstar[-1] == 0.070014
    assert g.name == "paper"


def test_small_grid_spans_paper_ranges():
    g, p = small_grid(), paper_grid()
    assert g.shape == (3, 3, 3, 8)
    for axis in ("Dstar", "Astar", "Pstar"):
        vals, ref = getattr(g, axis), getattr(p, axis)
        assert vals[0] == ref[0] and vals[-1] == ref[-1]
        assert vals[1] == pytest.approx((ref[0] + ref[-1]) / 2)


def test_tasks_flat_index_roundtrip():
    g = make_grid("small", freq=["0.02", "10"])
    tasks = list(g.tasks())
    assert len(tasks) == g.size == 54
    for flat, D, A, P, f in tasks[::7]:
        i, j, k, m = g.index(flat)
        assert (g.Dstar[i], g.Astar[j], g.Pstar[k], g.freq[m]) == (D, A, P, f)


@pytest.mark.parametrize(
    "spec, expected",
    [
        ("0.5:1:6", (0.5, 0.6, 0.7, 0.8, 0.9, 1.0)),
        ("0.9", (0.9,)),
        ("1, 0.5,0.75", (0.5, 0.75, 1.0)),
        ("0.7:0.7:1", (0.7,)),
    ],
)
def test_parse_axis(spec, expected):
    assert parse_axis("Astar", spec) == pytest.approx(expected)


@pytest.mark.parametrize(
    "axis, spec, words",
    [
        ("Astar", "0.5:1.2:3", ["A*", "0 < A* <= 1"]),
        ("Astar", "0:1:3", ["A*", "0 < A* <= 1"]),
        ("Dstar", "-1:2:3", ["D*", "D* > 0"]),
        ("Pstar", "0.01:0.07:0", ["P*", "NUM >= 1"]),
        ("Pstar", "0.07:0.01:3", ["P*", "START must be <= STOP"]),
        ("Dstar", "1:2:1", ["D*", "START must equal STOP"]),
        ("Dstar", "1:2", ["D*", "START:STOP:NUM"]),
        ("Dstar", "a:2:3", ["D*", "numbers"]),
        ("Dstar", "", ["D*", "empty"]),
        ("Dstar", "1,1", ["D*", "repeats"]),
        ("Pstar", "nan", ["P*", "P* > 0"]),
    ],
)
def test_bad_axis_names_parameter_and_range(axis, spec, words):
    with pytest.raises(ParameterError) as err:
        parse_axis(axis, spec)
    for w in words:
        assert w in str(err.value)


def test_frequencies_validation_and_merge():
    assert parse_frequencies(["0.1", "0.001,10"]) == (0.001, 0.1, 10.0)
    with pytest.raises(ParameterError, match=r"f\* > 0"):
        parse_frequencies(["0"])
    with pytest.raises(ParameterError, match=r"f\*.*empty"):
        SweepGrid((1.0,), (0.9,), (0.01,), ())


def test_make_grid_overrides_and_names():
    g = make_grid("paper", Astar="0.9:1:3", freq=["0.02"])
    assert g.name == "custom" and g.Astar == (0.9, 0.95, 1.0) and g.freq == (0.02,)
    assert g.Dstar == paper_grid().Dstar
    assert make_grid("small").name == "small"
    assert make_grid("paper").freq == PAPER_FREQUENCIES
    with pytest.raises(ParameterError, match="grid 'huge'"):
        make_grid("huge")
