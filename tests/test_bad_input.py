"""Bad input, as a new user types it: one line naming the option, exit code 2, no traceback.

Each case is an input that crashed, hung or ran out of memory before (issue 13). The
independent truth is the contract of the command line itself: the exit code, one line on
stderr that names the option, and no file written.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from symhyd.cli import main
from symhyd.errors import ParameterError

ROOT = Path(__file__).resolve().parents[1]


def _run(argv, capsys):
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse refused an option's value (its type=)
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line_error(rc, err, command, *words):
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"symhyd {command}: error: "), err
    for w in words:
        assert w in lines[0], (w, err)
    assert "Traceback" not in err and "np.float64" not in err


@pytest.fixture
def read_only_dir(tmp_path):
    """A folder nobody may write in: chmod 555, or /sys/kernel for root (who ignores modes)."""
    if os.geteuid() == 0:
        yield Path("/sys/kernel")
        return
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o555)
    yield d
    d.chmod(0o755)


@pytest.fixture
def results_file(tmp_path):
    """A small, valid sweep file (the fake point function of test_sweep)."""
    from test_sweep import fake_point

    from symhyd.experiment.grid import make_grid
    from symhyd.paper.experiment.sweep import run_sweep

    out = tmp_path / "r.nc"
    grid = make_grid("small", freq=["10"])
    run_sweep(grid, out=out, workers=1, progress=False, point_function=fake_point)
    return out


# ---- 1. memory: refused before anything is allocated -----------------------------------
@pytest.mark.parametrize(
    "extra, option",
    [(["--freq", "1e-7"], "--freq"), (["--freq", "0.02", "--periods", "1e6"], "--periods")],
)
def test_point_refuses_a_time_grid_above_the_limit(capsys, extra, option):
    from symhyd.limits import MAX_TIME_SAMPLES

    base = ["point", "--dstar", "0.6", "--astar", "0.9", "--pstar", "0.07"]
    rc, out, err = _run(base + extra + ["--json"], capsys)
    # 5 periods at f* = 1e-7 with h* = 0.05: 1e9 samples (paper's largest: 5e5).
    _one_line_error(rc, err, "point", option, "limit", f"{MAX_TIME_SAMPLES:.3g}")
    assert out == ""


def test_sweep_refuses_memory_before_writing(tmp_path, capsys):
    out = tmp_path / "x.nc"
    rc, _, err = _run(["sweep", "--grid", "small", "--freq", "1e-7", "--out", out], capsys)
    _one_line_error(rc, err, "sweep", "--freq", "limit")
    assert not out.exists() and not list(tmp_path.iterdir())


def test_sweep_refuses_a_grid_above_the_point_limit(tmp_path, capsys):
    from symhyd.limits import MAX_SWEEP_POINTS

    # 200 x 100 x 100 x 1 = 2e6 points: just above the limit, refused from the sizes alone.
    args = ["--dstar", "1:2:201", "--astar", "0.5:1:100", "--pstar", "0.01:0.07:100"]
    rc, _, err = _run(["sweep", *args, "--freq", "10", "--out", tmp_path / "x.nc"], capsys)
    assert 201 * 100 * 100 > MAX_SWEEP_POINTS
    _one_line_error(rc, err, "sweep", "--dstar", "limit")


# ---- 2. outputs that cannot be written --------------------------------------------------
def _out_cases(tmp_path, read_only_dir, results_file):
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    return {
        "parent is a file": blocker / "sub",
        "read-only": read_only_dir / "sub",
    }


@pytest.mark.parametrize("case", ["parent is a file", "read-only"])
@pytest.mark.parametrize("command", ["sweep", "figures", "design", "codegen", "reproduce"])
def test_out_that_cannot_be_written(tmp_path, capsys, read_only_dir, results_file, case, command):
    target = _out_cases(tmp_path, read_only_dir, results_file)[case]
    argv = {
        "sweep": ["sweep", "--grid", "small", "--freq", "10", "--out", target / "x.nc"],
        "figures": ["figures", "--results", results_file, "--out", target],
        "design": ["design", "--quick", "--out", target],
        "codegen": ["codegen", "--out", target],
        "reproduce": ["reproduce", "--quick", "--out", target],
    }[command]
    rc, _, err = _run(argv, capsys)
    _one_line_error(rc, err, command, "--out")


def test_sweep_out_is_not_netcdf_or_a_folder(tmp_path, capsys):
    junk = tmp_path / "notes.nc"
    junk.write_text("my notes, not NetCDF")
    # A file of another kind is kept, with or without --resume (issue 26: --no-resume
    # used to replace it without a word); --force is the way to replace it.
    for extra in ([], ["--no-resume"]):
        argv = ["sweep", "--grid", "small", "--freq", "10", "--out", junk, *extra]
        rc, _, err = _run(argv, capsys)
        _one_line_error(rc, err, "sweep", "--out", "not a NetCDF file", "--force")
        assert junk.read_text() == "my notes, not NetCDF"  # untouched
    # A NetCDF file that cannot be read (truncated) keeps the old, more precise message.
    bad = tmp_path / "bad.nc"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    rc, _, err = _run(["sweep", "--grid", "small", "--freq", "10", "--out", bad], capsys)
    _one_line_error(rc, err, "sweep", "--out", "not a readable NetCDF", "--no-resume")
    rc, _, err = _run(["sweep", "--grid", "small", "--freq", "10", "--out", tmp_path], capsys)
    _one_line_error(rc, err, "sweep", "--out", "folder")


def test_figures_results_truncated_or_corrupt(tmp_path, capsys, results_file):
    data = results_file.read_bytes()
    truncated = tmp_path / "truncated.nc"
    truncated.write_bytes(data[: len(data) // 2])
    rc, _, err = _run(["figures", "--results", truncated, "--out", tmp_path / "f"], capsys)
    _one_line_error(rc, err, "figures", "--results", "truncated or corrupt")
    corrupt = tmp_path / "corrupt.nc"
    corrupt.write_bytes(data[:8] + b"\0" * (len(data) - 8))
    rc, _, err = _run(["figures", "--results", corrupt, "--out", tmp_path / "f"], capsys)
    _one_line_error(rc, err, "figures", "--results")


@pytest.mark.parametrize("dpi", ["0", "-5", "100000"])
def test_figures_dpi_out_of_range(tmp_path, capsys, results_file, dpi):
    rc, _, err = _run(
        ["figures", "--results", results_file, "--dpi", dpi, "--out", tmp_path / "f"], capsys
    )
    _one_line_error(rc, err, "figures", "--dpi", "allowed")
    assert not (tmp_path / "f").exists()


def test_scheduler_not_an_address(tmp_path):
    # A subprocess: the old failure printed "Exception ignored in Client.__del__" at exit.
    r = subprocess.run(
        [sys.executable, "-m", "symhyd.cli", "sweep", "--grid", "small", "--freq", "10"]
        + ["--scheduler", "notaurl", "--out", str(tmp_path / "x.nc")],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().splitlines() == [r.stderr.strip()]
    assert "--scheduler" in r.stderr and "tcp://" in r.stderr
    assert "Exception ignored" not in r.stderr and "Traceback" not in r.stderr


def test_scheduler_nobody_listening(tmp_path, capsys):
    import socket

    with socket.socket() as s:  # a free port, closed again: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    rc, _, err = _run(
        ["sweep", "--grid", "small", "--freq", "10", "--scheduler", f"tcp://127.0.0.1:{port}"]
        + ["--out", tmp_path / "x.nc"],
        capsys,
    )
    _one_line_error(rc, err, "sweep", "--scheduler", "cannot connect")


def test_messages_show_numbers_not_numpy_reprs(tmp_path, capsys):
    rc, _, err = _run(["sweep", "--astar", "0.5:1.5:3", "--out", tmp_path / "x.nc"], capsys)
    _one_line_error(rc, err, "sweep", "A* = 1.5", "0 < A* <= 1")


# ---- 11. small things -----------------------------------------------------------------
def test_python_dash_m_symhyd():
    r = subprocess.run(
        [sys.executable, "-m", "symhyd", "--help"],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert r.returncode == 0 and r.stdout.startswith("usage: symhyd ")
    assert "sweep" in r.stdout and "reproduce" in r.stdout


def test_design_script_help_names_itself():
    r = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "design_optimization.py"), "--help"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0 and r.stdout.startswith("usage: design_optimization.py ")


@pytest.mark.parametrize("position", range(4))
def test_run_point_refuses_bools(position):
    from symhyd.paper.experiment.point import run_point

    args = [1.0, 0.9, 0.035, 10.0]
    args[position] = True
    with pytest.raises(ParameterError, match="bool"):
        run_point(*args)


def test_nbconvert_in_the_test_extra():
    import tomllib

    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]["test"]
    assert any(req.split(">")[0].split("=")[0].strip() == "nbconvert" for req in extra)


def test_plotly_is_a_regular_dependency():
    import tomllib

    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert any(d.startswith("plotly") for d in deps)


# ---- 7 (part). design --quick keeps explicit options ----------------------------------
@pytest.mark.parametrize(
    "extra, grid_n, k",
    [
        ([], None, None),
        (["--grid-n", "10"], 10, None),  # the old code took 10 for "not given"
        (["--initial-states", "5"], None, 5),
        (["--grid-n", "3", "--initial-states", "7"], 3, 7),
    ],
)
def test_design_quick_does_not_override_explicit_options(extra, grid_n, k):
    from symhyd.cli import build_parser
    from symhyd.commands.design import _settings
    from symhyd.paper.design.settings import DesignSettings

    quick = DesignSettings.quick()
    st = _settings(build_parser().parse_args(["design", "--quick", *extra]))
    assert st.grid_n == (quick.grid_n if grid_n is None else grid_n)
    assert st.objective.n_initial_states == (quick.objective.n_initial_states if k is None else k)
    full = _settings(build_parser().parse_args(["design", *extra]))
    assert full.grid_n == (DesignSettings().grid_n if grid_n is None else grid_n)


# ---- B. each default written once: the command line reads the dataclasses ---------------
def test_cli_defaults_are_the_dataclass_defaults():
    from symhyd.cli import build_parser
    from symhyd.commands.design import _settings
    from symhyd.paper.design.settings import DesignSettings
    from symhyd.paper.experiment.settings import DEFAULT_BOUNDARY, SweepSettings

    st = _settings(build_parser().parse_args(["design"]))
    ref = DesignSettings()
    assert st.problem == ref.problem and st.objective == ref.objective
    assert (st.grid_n, st.n_starts, st.gains, st.M, st.C, st.small_M) == (
        ref.grid_n,
        ref.n_starts,
        ref.gains,
        ref.M,
        ref.C,
        ref.small_M,
    )
    from symhyd.models import get_card

    a = build_parser().parse_args(["sweep"])
    # sweep's A_u* defaults to the model card's: the paper's 0.01 for the cylinder.
    assert a.amplitude is None and get_card("cylinder").amplitude == SweepSettings().amplitude
    assert (a.periods, a.boundary) == (SweepSettings().periods, DEFAULT_BOUNDARY)
    p = build_parser().parse_args(
        ["point", "--dstar", "1", "--astar", "0.9", "--pstar", "0.03", "--freq", "1"]
    )
    assert (p.amplitude, p.periods, p.boundary) == (
        SweepSettings().amplitude,
        a.periods,
        a.boundary,
    )


# ---- issue 26: the option descriptions ---------------------------------------------------
def test_bad_input_table_is_generated_from_the_descriptions():
    # docs/bad-input-table.md is the script's output; edit symhyd/cli_options.py, rerun.
    import importlib.util

    spec = importlib.util.spec_from_file_location("bit", ROOT / "scripts" / "bad_input_table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    committed = (ROOT / "docs" / "bad-input-table.md").read_text()
    assert committed == mod.table(), "stale: run python scripts/bad_input_table.py"


THETA26 = "M=14,D=3200,L=0.075,A+=7e-4,A-=5.4e-4,b=5.3e8,C=1.6e-4,P=7e6"


@pytest.mark.parametrize(
    "argv, words",
    [
        (["sweep", "--dstar", "1:2:1000000000"], ["--dstar", "NUM", "2_000_000"]),
        (["sweep", "--dstar", "1:2:3000000"], ["--dstar", "NUM"]),
        (["sweep", "--dstar", "1e400:2:3"], ["--dstar", "overflows"]),
        (["design", "--quick", "--grid-n", "100000"], ["--grid-n", "<= 100"]),
        (["design", "--quick", "--initial-states", "100000000"], ["--initial-states"]),
        (["design", "--quick", "--starts", "1000000"], ["--starts", "<= 100"]),
        (["design", "--seed", "-1"], ["--seed", "0 <= SEED"]),
        (["design", "--mass", "-1"], ["--mass"]),
        (
            ["tolerance", "--theta", THETA26, "--rel", "0.1", "--samples", "1000000000000"],
            ["--samples"],
        ),
        (["tolerance", "--theta", THETA26, "--rel", "0.1", "--samples", "-5"], ["--samples"]),
        (["tolerance", "--theta", THETA26, "--rel", "0.1", "--fit-tol", "-1"], ["--fit-tol"]),
        (["tolerance", "--theta", THETA26, "--rel", "0.1", "--fit-min", "500"], ["--fit-min"]),
        (["tolerance", "--theta", THETA26, "--rel", "0.1", "--fit-min", "nan"], ["--fit-min"]),
        (["tolerance", "--theta", THETA26 + ",M=15", "--rel", "0.1"], ["--theta", "'M'", "twice"]),
        (["identify", "--data", "x.csv", "--fix", "M=14,M=15"], ["--fix", "twice"]),
        (["identify", "--data", "x.csv", "--seed", "-1"], ["--seed"]),
        (["sweep", "--group", "K*=1,K*=2"], ["--group", "twice"]),
        (["derive", "--model", "cylinder", "--unity", "M,M,L,A+,b"], ["--unity", "twice"]),
        (["design-region", "--results", "r.nc", "--confirm", "1000000"], ["--confirm"]),
        (["sweep", "--workers", "100000"], ["--workers", "<= 256"]),
        (["point", "--dstar", "1", "--astar", "0.9", "--pstar", "0.07", "--freq", "1e300"], ["f*"]),
        (["fmu", "--out", ""], ["--out", "empty"]),
        (["codegen", "--out", ""], ["--out", "empty"]),
        (["figures", "--out", ""], ["--out", "empty"]),
        (["sweep", "--out", ""], ["--out", "empty"]),
        (["sweep", "--backend", "xx"], ["--backend"]),
        (["figures", "--workers", "0"], ["--workers"]),
    ],
)
def test_issue26_inputs_refused_while_parsing(tmp_path, capsys, monkeypatch, argv, words):
    monkeypatch.chdir(tmp_path)
    rc, out, err = _run(argv, capsys)
    _one_line_error(rc, err, argv[0], *words)
    assert not list(tmp_path.iterdir())  # nothing written, not even a folder


def test_unity_count(capsys):
    rc, _, err = _run(["derive", "--model", "cylinder", "--unity", "M", "--no-enumeration"], capsys)
    _one_line_error(rc, err, "derive", "--unity", "exactly 5")


def test_rel_zero_means_a_point(capsys):
    rc, out, _ = _run(["tolerance", "--theta", THETA26, "--rel", "0"], capsys)
    assert rc == 0 and "--rel 0: no tolerance" in out and "(a point)" in out


@pytest.mark.parametrize("command", ["fmu", "sweep"])
@pytest.mark.parametrize("kind", ["netcdf-for-fmu", "notes", "folder", "trailing slash"])
def test_outputs_of_another_kind_are_kept(tmp_path, capsys, results_file, command, kind):
    if kind == "netcdf-for-fmu" and command == "sweep":
        pytest.skip("a NetCDF file is what a sweep writes")
    target = {
        "netcdf-for-fmu": results_file,
        "notes": tmp_path / "afile",
        "folder": tmp_path / "adir",
        "trailing slash": tmp_path / "newdir",
    }[kind]
    if kind == "notes":
        target.write_text("my notes")
    if kind == "folder":
        target.mkdir()
        (target / "keep.txt").write_text("keep")
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    out = str(target) + ("/" if kind == "trailing slash" else "")
    argv = {
        "fmu": ["fmu", "--out", out],
        "sweep": ["sweep", "--grid", "small", "--freq", "10", "--no-resume", "--out", out],
    }[command]
    rc, _, err = _run(argv, capsys)
    _one_line_error(rc, err, command, "--out")
    after = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert after == before  # byte-identical, and nothing new (no .part, no .partial)
    assert not (tmp_path / "newdir").exists()
