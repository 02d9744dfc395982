"""The paper's D*A*P* sweep against numbers stored from the code before the merge.

``tests/data/paper_sweep_reference.json`` was written once by
``scripts/paper_sweep_reference.py`` with the paper's own stack on main (849b12a, before
the paper and generic experiment stacks became one); see that script's docstring. The
sweep of today must give the same existence and escape faces at every node, in both
representations, and the same counts, escape times and FITs within rounding.

Until the model code's shared reciprocals were written out
(``symhyd.numeric.rosenbrock.lanes.share_reciprocals``, in place of gcc's
-freciprocal-math choices) the nondimensional numbers were the stored ones bit for bit;
since, they differ in the last bits (escape times 5e-10 relative at most, FITs 2.3e-7
points, one node one step), which these tolerances bound with room. The bit-level
guards of today's arithmetic are the lanes' (``tests/test_chunk.py``,
``tests/test_lanes.py``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).parent / "data" / "paper_sweep_reference.json"


@pytest.fixture(scope="module")
def reference():
    return json.loads(REFERENCE.read_text())


def _floats(values):
    return np.array([math.nan if v == "nan" else float.fromhex(v) for v in values])


def _sweep(reference, representation):
    from symhyd.experiment.grid import SweepGrid
    from symhyd.paper.experiment.sweep import SweepSettings, run_sweep

    g = reference["grid"]
    grid = SweepGrid(*(tuple(g[a]) for a in reference["order"]))
    ds = run_sweep(grid, SweepSettings(representation=representation), workers=1, progress=False)
    ref = reference[representation]
    assert 0 < sum(ref["exists"]) < len(ref["exists"])  # the grid has both outcomes
    assert len(set(ref["escape_reason"]) - {""}) >= 2  # escapes through two faces
    assert ds["exists"].dims == tuple(reference["order"])
    assert ds["exists"].values.ravel().astype(int).tolist() == ref["exists"]
    assert ds["escape_reason"].values.ravel().astype(str).tolist() == ref["escape_reason"]
    return ds, ref


def _agree(ds, ref):
    for v in ("steps", "rhs_evals"):
        np.testing.assert_allclose(ds[v].values.ravel(), ref[v], rtol=1e-3, err_msg=v)
    np.testing.assert_allclose(
        ds["escape_time"].values.ravel(), _floats(ref["escape_time"]), rtol=1e-8
    )
    for v in ("fit_p_plus", "fit_p_minus", "fit_force", "fit_s"):
        np.testing.assert_allclose(
            ds[v].values.ravel(), _floats(ref[v]), rtol=0, atol=1e-6, err_msg=v
        )


@pytest.mark.parametrize("representation", ["nondimensional", "original"])
def test_the_paper_sweep_agrees_with_the_stored_reference(reference, representation):
    _agree(*_sweep(reference, representation))
