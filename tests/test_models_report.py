"""The variants report section: verdicts from hand counts, the table, the figure files."""

from __future__ import annotations

import json
import math

import numpy as np

from symhyd.experiment.variants import run_variant_sweep
from symhyd.report.variants import build_variants_report, format_table, write_variants_report

GRID = {"Dstar": [2.0], "Astar": [0.6, 0.95], "Pstar": [0.05], "freq": [0.3]}
#: Hand: the spring adds K* (4 groups), friction adds F_c*, v_s* (5 groups).
WANT = {
    "cylinder-spring-load": "adds 1 group (4 in all)",
    "cylinder-coulomb-friction": "adds 2 groups (5 in all)",
}


def test_variants_report(tmp_path):
    levels = {
        "cylinder-spring-load": (0.0, 0.5, 5.0),
        "cylinder-coulomb-friction": (0.0, 0.002, 0.01),
    }
    report = build_variants_report(grid=GRID, levels=levels, models=tuple(levels))
    paper = run_variant_sweep("cylinder", *GRID.values())
    for s in report.models:
        assert s.verdict == WANT[s.name], s.verdict
        assert s.preserved is True and s.R_psd is True
        assert len(s.levels) == 3 and s.levels[0].value == 0.0
        lv0 = s.levels[0]
        # The 0 column is the paper's model: same existence and median FITs.
        assert lv0.existing == int(paper.exists.sum()) and lv0.changed_existence == 0
        for i, k in enumerate(("p_plus", "p_minus", "force", "s")):
            col = paper.fit[..., i][paper.exists]
            assert math.isclose(lv0.median_fit[k], float(np.median(col)), rel_tol=1e-9), k
    table = format_table(report)
    assert table.count("\n") == 2 + 6 and "K* = 0.5" in table and "F_c* = 0.01" in table
    written = write_variants_report(report, tmp_path)
    names = {p.rsplit("/", 1)[-1] for p in written.files}
    assert names == {
        "variants.png",
        "variants.pdf",
        "variants_map.png",
        "variants_map.pdf",
        "variants.md",
        "variants.json",
    }
    data = json.loads((tmp_path / "variants.json").read_text())
    assert [m["name"] for m in data["models"]] == list(levels)
    assert "keeps the three-group simplicity" not in (tmp_path / "variants.md").read_text()
