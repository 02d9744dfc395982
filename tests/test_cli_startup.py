"""A warm ``symhyd point`` and a warm sweep chunk import none of the heavy layers they do
not use."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CODE = """
import sys
from symhyd.cli import main
main(["point", "--dstar", "1", "--astar", "0.9", "--pstar", "0.07", "--freq", "0.1", "--json"])
heavy = ("sympy", "scipy", "matplotlib", "xarray", "netCDF4", "h5netcdf")
print(sorted(m for m in heavy if m in sys.modules))
"""


def test_warm_point_imports_no_sympy_scipy_matplotlib():
    # The first run fills the symbolic cache if it is empty (sympy then is expected).
    run = [sys.executable, "-c", CODE]
    subprocess.run(run, capture_output=True, text=True, check=True, cwd=ROOT)
    out = subprocess.run(run, capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip().splitlines()[-1] == "[]"


# What a sweep's forkserver runs once before its workers fork (and each worker then runs),
# and the paper's own chunk runner:
# sympy's import alone is ~0.4 s of the pool's start, on the critical path of every sweep.
CHUNK_CODE = """
import sys
from symhyd.paper.experiment.chunk import run_chunk
from symhyd.paper.experiment.compiled_points import compiled_chunk
run_chunk([(1.0, 0.9, 0.035, 10.0)], amplitude=0.01, periods=5.0)
compiled_chunk([(1.0, 0.9, 0.035, 10.0), (0.5, 0.7, 0.07, 0.1)])  # a sweep's chunk, on the card's plan
print(sorted(m for m in ("sympy", "scipy", "matplotlib", "xarray") if m in sys.modules))
"""


def test_warm_sweep_chunk_imports_no_sympy():
    run = [sys.executable, "-c", CHUNK_CODE]
    subprocess.run(run, capture_output=True, text=True, check=True, cwd=ROOT)
    out = subprocess.run(run, capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_version_takes_nothing_after_it():
    ok = subprocess.run(
        [sys.executable, "-m", "symhyd", "--version"], capture_output=True, text=True, cwd=ROOT
    )
    assert ok.returncode == 0 and ok.stdout.startswith("symhyd ")
    bad = subprocess.run(
        [sys.executable, "-m", "symhyd", "--version", "x"], capture_output=True, text=True, cwd=ROOT
    )
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "symhyd: error: --version takes nothing after it, got 'x' (see symhyd --help)"
    ]
