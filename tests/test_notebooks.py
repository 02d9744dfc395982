"""The derivation notebooks in notebooks/ execute cleanly and are stored clean.

Each notebook is run top to bottom with nbclient in a fresh python3 kernel (MPLBACKEND=Agg,
small grids inside the notebooks). A notebook whose numeric API has not landed is skipped
with the name of the missing module, never faked.
"""

from __future__ import annotations

import ast
import importlib.util
import os
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))

#: Modules each notebook needs beyond the symbolic layer; missing ones skip the notebook.
REQUIRES: dict[str, tuple[str, ...]] = {
    "03_simulation_and_theorem1.ipynb": ("symhyd.numeric.simulation", "symhyd.numeric.signals"),
    "04_linearization_and_fit.ipynb": (
        "symhyd.paper.experiment.point",
        "symhyd.numeric.linear_response",
    ),
    "05_scaling_design.ipynb": ("symhyd.paper.design.workflow",),
    "07_identification.ipynb": ("symhyd.identification.fit",),
}

CELL_TIMEOUT_S = 300


def _code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def test_notebooks_exist_in_reading_order():
    names = [p.name for p in NOTEBOOKS]
    assert names, f"no notebooks in {NOTEBOOK_DIR}"
    prefixes = [n.split("_", 1)[0] for n in names]
    assert prefixes == [f"{i:02d}" for i in range(1, len(names) + 1)], names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    for i, cell in enumerate(_code_cells(nb)):
        assert cell.get("outputs") == [], f"{path.name}: code cell {i} has stored outputs"
        assert cell.get("execution_count") is None, (
            f"{path.name}: code cell {i} has an execution count"
        )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_defines_no_library_code(path):
    """Cells call symhyd's public API; functions and classes belong in the package."""
    nb = nbformat.read(path, as_version=4)
    cells = _code_cells(nb)
    assert cells, f"{path.name} has no code cells"
    assert any("symhyd" in c.source for c in cells), f"{path.name} does not import symhyd"
    for i, cell in enumerate(cells):
        tree = ast.parse(cell.source)
        defs = [
            n.name
            for n in ast.walk(tree)
            if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef)
        ]
        assert not defs, f"{path.name}: code cell {i} defines {defs}; move them into symhyd"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_executes(path, monkeypatch, tmp_path):
    for module in REQUIRES.get(path.name, ()):
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"{path.name} needs {module}, which is not in the package yet")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    # Keep the kernels from oversubscribing the shared cores.
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.setenv(var, os.environ.get(var, "1"))
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        timeout=CELL_TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    )
    # Raises CellExecutionError (with the failing cell and traceback) on any error.
    client.execute()
    errors = [
        out
        for cell in _code_cells(nb)
        for out in cell.get("outputs", [])
        if out.get("output_type") == "error"
    ]
    assert not errors, f"{path.name}: {errors[0].get('ename')}: {errors[0].get('evalue')}"
