"""The experiment over any model's groups, read from its card (symhyd.experiment.generic).

Independent truths: a linear mass-spring-damper declared in a user's file, whose scaled
response to A sin(2 pi f t) from rest is worked out in closed form here (existence, the
first crossing of the stroke, the face crossed; FIT 100 % since the linearization of a
linear model is the model); the paper's run_point for the spring-load cylinder at K* = 0.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from symhyd.cli import main
from symhyd.errors import ParameterError
from symhyd.experiment.generic_sweep import parse_axis, run_generic_sweep

#: m q'' + c q' + k q = F with a stroke |q| < L. Under the unity set {m, k, L}:
#: T = sqrt(m/k), X = (L, sqrt(m k) L), U = k L, and the one group c* = c/sqrt(m k)
#: (twice the damping ratio): q'' + c* q' + q = u, |q| < 1.
MSD = """
import sympy as sp
import symhyd as sh
from symhyd.models.card import ModelCard

m, c, k, L = sp.symbols("m c k L", positive=True)
q, p, F = sp.symbols("q p F", real=True)

def msd():
    model = sh.PortHamiltonianModel(
        name="msd",
        states={q: "m", p: "kg*m/s"},
        inputs={F: "N"},
        parameters={m: "kg", c: "N*s/m", k: "N/m", L: "m"},
        H=p**2 / (2 * m) + k * q**2 / 2,
        J=sp.Matrix([[0, 1], [-1, 0]]),
        R=sp.diag(0, c),
        g=sp.Matrix([0, 1]),
        domain={"q_upper": L - q, "q_lower": L + q},
        outputs={"q": (q, "m"), "v": (p / m, "m/s")},
    )
    return ModelCard(model, unity=("m", "k", "L"), amplitude=AMPLITUDE)
"""
AMPLITUDE = 0.1
PERIODS = 5.0


@pytest.fixture(scope="module")
def msd_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("user") / "msd.py"
    path.write_text(MSD.replace("AMPLITUDE", repr(AMPLITUDE)))
    return path


def closed_form(cstar: float, f: float, A: float = AMPLITUDE):
    """(exists, escape time, face) of x'' + c x' + x = A sin(w t), x(0) = x'(0) = 0, on
    [0, PERIODS/f] with |x| < 1 (c < 2: underdamped)."""
    w = 2 * math.pi * f
    den = (1 - w**2) ** 2 + (cstar * w) ** 2
    a, b = A * (1 - w**2) / den, -A * cstar * w / den
    wd = math.sqrt(1 - cstar**2 / 4)
    c1 = -b
    c2 = (cstar * c1 / 2 - a * w) / wd

    def x(t):
        return (
            a * math.sin(w * t)
            + b * math.cos(w * t)
            + math.exp(-cstar * t / 2) * (c1 * math.cos(wd * t) + c2 * math.sin(wd * t))
        )

    T = PERIODS / f
    t = np.linspace(0.0, T, 200_001)
    xs = np.array([x(v) for v in t])
    over = np.flatnonzero(np.abs(xs) >= 1.0)
    if not len(over):
        return True, None, None
    i = over[0]
    side = 1.0 if xs[i] > 0 else -1.0
    te = brentq(lambda v: x(v) - side, t[i - 1], t[i], xtol=1e-14)
    return False, te, "q_upper" if side > 0 else "q_lower"


#: c* on both sides of the escape (A/c* ~ 1 at resonance), the resonance and a lower f*.
C_AXIS = [0.02, 0.05, 0.3, 1.0]
FREQS = [1 / (2 * math.pi), 0.1]


def test_parse_axis_ranges_and_log():
    assert parse_axis("c=0:1:3") == ("c", [0.0, 0.5, 1.0])
    name, vals = parse_axis("c*=0.01:1:3:log")
    assert name == "c*" and np.allclose(vals, [0.01, 0.1, 1.0])
    assert parse_axis("K*=0,0.5") == ("K*", [0.0, 0.5])
    for bad in ("c", "c=1:0:3", "c=0:1:3:lin", "c=0:1:3:log", "c=a,b"):
        with pytest.raises(ParameterError, match="--axis"):
            parse_axis(bad)


@pytest.mark.parametrize("method", ["rosenbrock", "cvodes"])
def test_msd_sweep_matches_the_closed_form(msd_file, method):
    sw = run_generic_sweep(
        f"{msd_file}:msd", {"c*": C_AXIS, "freq": FREQS}, method=method, periods=PERIODS
    )
    assert [g.label for g in sw.groups] == ["c*"] and sw.fit_outputs == ("q", "v")
    assert sw.exists.shape == (len(C_AXIS), len(FREQS))
    escapes = 0
    for i, cs in enumerate(C_AXIS):
        for j, f in enumerate(FREQS):
            ok, te, face = closed_form(cs, f)
            assert bool(sw.exists[i, j]) == ok, (cs, f)
            if ok:
                assert math.isnan(sw.escape_time[i, j])
            else:
                escapes += 1
                assert sw.escape_reason[i, j] == face
                assert math.isclose(sw.escape_time[i, j], te, rel_tol=1e-6), (cs, f)
            # The linearization of a linear model is the model: FIT 100 % up to the
            # integrator's error.
            assert np.all(sw.fit[i, j] > 100 - 1e-4), (cs, f, sw.fit[i, j])
    assert escapes >= 2 and sw.exists.any()


def test_msd_cli_writes_the_card_and_group_formulas(msd_file, tmp_path, capsys):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "m.nc"
    argv = ["sweep", "--model", f"{msd_file}:msd", "--axis", "c=0.02,0.3"]
    argv += ["--freq", str(FREQS[0]), "--out", str(out), "--workers", "1", "--no-progress"]
    assert main(argv) == 0
    assert "computed 2" in capsys.readouterr().out
    with xr.open_dataset(out) as ds:
        assert ds["exists"].dims == ("cstar", "freq")
        assert list(ds["exists"].values[:, 0]) == [0, 1]
        card = json.loads(ds.attrs["card"])
        assert card["model"] == "msd" and card["unity"] == ["m", "k", "L"]
        groups = json.loads(ds.attrs["groups"])
        assert groups["cstar"]["parameter"] == "c" and groups["cstar"]["formula"] in (
            "c/(sqrt(k)*sqrt(m))",
            "c/sqrt(k*m)",
        )
        assert ds.attrs["model_spec"] == f"{msd_file.resolve()}:msd"
        assert set(ds.data_vars) >= {"fit_q", "fit_v", "escape_time", "escape_reason"}
    # The same command again: nothing computed.
    assert main(argv) == 0
    assert "computed 0, reused 2" in capsys.readouterr().out
    # symhyd figures reads the file without --model: existence and FIT against c*.
    figs = tmp_path / "figs"
    assert main(["figures", "--results", str(out), "--out", str(figs)]) == 0
    assert {p.name for p in figs.iterdir()} == {"groups.png", "groups.pdf"}


def test_figures_of_two_group_axes_slice_the_others(tmp_path):
    """Three group axes (D*, A*, K*; P* a single value): one row per pair, the third
    axis at its middle value."""
    pytest.importorskip("matplotlib")
    from symhyd.report.group_figures import write_group_figures

    out = tmp_path / "k.nc"
    grid = {"D*": [0.5, 4.0], "A*": [0.7, 0.95], "P*": [0.05], "K*": [0.0, 0.5, 1.0]}
    run_generic_sweep("cylinder-spring-load", {**grid, "freq": [0.3]}, out=out)
    paths = write_group_figures(out, tmp_path)
    assert sorted(p.name for p in paths) == ["groups_f0.3.pdf", "groups_f0.3.png"]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--axis", "zeta=0:1:3"], "group zeta: model 'msd' has the groups ['c*']"),
        (["--axis", "c=-1,1"], "group c* = -1.0 is out of range: allowed >= 0"),
        ([], "group(s) ['c*'] have no value"),
    ],
)
def test_msd_bad_axes_give_one_line(msd_file, tmp_path, capsys, extra, message):
    argv = ["sweep", "--model", f"{msd_file}:msd", "--freq", "0.1"]
    argv += ["--out", str(tmp_path / "b.nc"), *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_spring_load_card_at_k_zero_is_the_papers_run_point():
    """The generic experiment on the spring-load cylinder's card at K* = 0 reproduces the
    paper's run_point (its own C path, the symbolic (12), the derived test state)."""
    from symhyd.paper.experiment.point import run_point

    grid = {"D*": [0.5, 4.0], "A*": [0.7, 0.95], "P*": [0.05], "freq": [0.02, 0.3]}
    sw = run_generic_sweep("cylinder-spring-load", grid, {"K*": 0.0})
    assert sw.model == "cylinder-spring-load" and sw.held == {"K": 0.0}
    for idx in np.ndindex(*sw.exists.shape):
        D, A, P, f = (list(grid.values())[a][i] for a, i in enumerate(idx))
        ref = run_point(D, A, P, f)
        assert sw.exists[idx] == ref.exists and sw.escape_reason[idx] == ref.escape_reason
        if ref.escape_time is not None:
            assert math.isclose(sw.escape_time[idx], ref.escape_time, rel_tol=1e-4)
        for i, k in enumerate(("p_plus", "p_minus", "force", "s")):
            assert abs(sw.fit[idx][i] - ref.fit[k]) < 0.05, (idx, k)


def test_groups_without_nominal_values_are_named():
    with pytest.raises(ParameterError, match=r"\['K\*'\] have no value"):
        run_generic_sweep("cylinder-spring-load", {"D*": [1.0], "freq": [0.3]})
    # The card's nominal groups hold the others (Figure 2's D*, A*, P*).
    sw = run_generic_sweep("cylinder-spring-load", {"K*": [0.5], "freq": [0.3]})
    assert math.isclose(sw.held["A-"], 0.00054 / 0.0007) and math.isclose(sw.held["P"], 7e6 / 5.3e8)


def test_the_cylinder_card_is_the_papers_chunk_bit_for_bit():
    """The generic experiment on the cylinder's card (its groups D*, A*, P*, the card's test
    state, the symbolic one-sided linearization) gives the paper chunk's numbers exactly:
    the same existence, escape faces, escape times and FITs, bit for bit."""
    from symhyd.paper.experiment.chunk import run_chunk

    grid = {"D*": [0.0006, 2.0, 8.0], "A*": [0.5, 1.0], "P*": [0.014, 0.07], "freq": [0.003, 0.3]}
    sw = run_generic_sweep("cylinder", grid)
    pts = [(D, A, P, f) for D in grid["D*"] for A in grid["A*"] for P in grid["P*"]
           for f in grid["freq"]]  # fmt: skip
    ref = run_chunk(pts, amplitude=0.01, periods=5.0)
    assert (~ref.exists).sum() >= 2 and ref.exists.sum() >= 2
    assert np.array_equal(sw.exists.ravel(), ref.exists)
    assert np.array_equal(sw.escape_time.ravel(), ref.escape_time, equal_nan=True)
    assert np.array_equal(sw.fit.reshape(-1, 4), ref.fit, equal_nan=True)
    faces = [r or "" for r in sw.escape_reason.ravel()]
    assert faces == [
        ref.face_names[f] if not e else "" for f, e in zip(ref.escape_face, ref.exists, strict=True)
    ]


@pytest.mark.slow
def test_the_cylinder_card_is_the_papers_sweep_on_the_whole_paper_grid():
    """The paper's D*A*P* sweep (run_sweep, 10,648 points) and the generic sweep on the
    cylinder's card: the same existence, escape times, faces and FITs, bit for bit. Both
    run the generic chunk now; this checks the two sweep drivers (grid order, chunking,
    reuse) against each other, tests/test_paper_sweep_reference.py the numbers against the
    old paper stack."""
    from symhyd.experiment.grid import paper_grid
    from symhyd.paper.experiment.sweep import SweepSettings, run_sweep

    g = paper_grid()
    ds = run_sweep(g, SweepSettings(), workers=2, progress=False)
    axes = {"D*": g.Dstar, "A*": g.Astar, "P*": g.Pstar, "freq": g.freq}
    sw = run_generic_sweep("cylinder", axes, workers=2)
    assert ds["exists"].dims == ("Dstar", "Astar", "Pstar", "freq")
    assert np.array_equal(ds["exists"].values.astype(bool), sw.exists)
    assert np.array_equal(ds["escape_time"].values, sw.escape_time, equal_nan=True)
    faces = np.where(sw.escape_reason == None, "", sw.escape_reason).astype(str)  # noqa: E711
    assert np.array_equal(ds["escape_reason"].values.astype(str), faces)
    for i, k in enumerate(("p_plus", "p_minus", "force", "s")):
        assert np.array_equal(ds[f"fit_{k}"].values, sw.fit[..., i], equal_nan=True), k
    assert (~sw.exists).sum() > 1000  # the map has its escapes


def test_point_on_a_users_file_takes_its_groups_not_the_papers(msd_file, capsys):
    # A user's model runs on its own groups (--group); the paper's D*, A*, P* options are
    # refused in one line, not silently matched to parameters by name.
    argv = ["point", "--model", f"{msd_file}:msd", "--dstar", "1", "--astar", "1"]
    assert main([*argv, "--pstar", "0.05", "--freq", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "--dstar: a --model FILE.py:NAME takes its groups by --group" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_the_cylinder_file_has_the_paper_files_names_and_diagnostics(tmp_path):
    """The FIT variables take the card's names (the cylinder's: the paper file's
    fit_force for the output f), and every point records the integrator's steps and
    right-hand-side evaluations and its times, as the paper's sweep file does."""
    import xarray as xr

    out = tmp_path / "cyl.nc"
    grid = {"D*": [0.0006, 2.0], "A*": [0.5], "P*": [0.07], "freq": [0.003, 0.3]}
    sw = run_generic_sweep("cylinder", grid, out=out)
    with xr.open_dataset(out, engine="netcdf4") as ds:
        ds.load()
    assert ds["exists"].dims == ("Dstar", "Astar", "Pstar", "freq")
    assert {"fit_p_plus", "fit_p_minus", "fit_force", "fit_s"} <= set(ds.data_vars)
    assert "fit_f" not in ds.data_vars
    np.testing.assert_array_equal(ds["fit_force"].values, sw.fit[..., 2])
    # An escape stops the integration early: fewer steps than staying inside 5/f*.
    assert np.all(ds["steps"].values > 0) and np.all(ds["rhs_evals"].values > ds["steps"].values)
    assert np.all(ds["wall_time"].values > 0) and np.all(np.isfinite(ds["cpu_time"].values))
    again = run_generic_sweep("cylinder", grid, out=out)  # resumed from the file
    assert again.reused == 4 and np.array_equal(again.diagnostics["steps"], ds["steps"].values)


def test_a_dask_scheduler_runs_the_generic_sweep_as_local_workers_do(msd_file):
    """--scheduler for any model: a loopback Dask cluster (two threads in one worker, which
    must not share the numerics) gives the serial numbers exactly."""
    distributed = pytest.importorskip("distributed")
    grid = {"c": [0.1, 0.5, 2.0], "freq": [0.1, 0.3]}
    serial = run_generic_sweep(f"{msd_file}:msd", grid)
    from test_sweep import _loopback_cluster  # one in-process worker with two threads

    with _loopback_cluster(distributed) as cluster:
        sw = run_generic_sweep(
            f"{msd_file}:msd", grid, scheduler=cluster.scheduler_address, chunk_size=2
        )
    assert sw.executor.startswith("dask ")
    np.testing.assert_array_equal(sw.exists, serial.exists)
    np.testing.assert_array_equal(sw.escape_time, serial.escape_time)
    np.testing.assert_array_equal(sw.fit, serial.fit)
    np.testing.assert_array_equal(sw.diagnostics["steps"], serial.diagnostics["steps"])
    # A card that names no FIT variable: fit_<output>.
    assert "fit_q" in sw.to_dataset().data_vars
    with pytest.raises(ParameterError, match="worker_timeout"):
        run_generic_sweep(f"{msd_file}:msd", grid, scheduler="tcp://127.0.0.1:1", worker_timeout=0)


def test_the_command_line_sends_a_user_model_to_dask(msd_file, tmp_path, capsys):
    """`symhyd sweep --model FILE.py:NAME --scheduler ADDR` goes to Dask: an address with no
    scheduler is one line naming --scheduler, exit 2 (the variants' path still refuses it)."""
    argv = ["sweep", "--model", f"{msd_file}:msd", "--axis", "c=0.1,0.5", "--freq", "0.3"]
    argv += ["--out", str(tmp_path / "d.nc"), "--scheduler", "tcp://127.0.0.1:1"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--scheduler 'tcp://127.0.0.1:1': cannot connect" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_the_original_representation_of_a_user_model_agrees_with_the_scaled_one(msd_file):
    """Theorem 1 for a model of the user's: the experiment at a physical θ (m, k, L at
    base_theta, c solved from c*) gives the scaled experiment's numbers (the same existence
    and faces, escape times and FITs to the integrator's tolerance) and the closed form's."""
    grid = {"c": [0.02, 0.3, 1.0], "freq": FREQS}
    nd = run_generic_sweep(f"{msd_file}:msd", grid)
    orig = run_generic_sweep(
        f"{msd_file}:msd", grid, representation="original", base_theta=(2.0, 1.0, 5.0, 0.3)
    )
    assert orig.settings_key != nd.settings_key  # not one file's results
    assert 0 < orig.exists.sum() < orig.exists.size
    np.testing.assert_array_equal(orig.exists, nd.exists)
    np.testing.assert_array_equal(orig.escape_reason, nd.escape_reason)
    np.testing.assert_allclose(orig.escape_time, nd.escape_time, rtol=1e-6)
    np.testing.assert_allclose(orig.fit, nd.fit, atol=1e-5)
    for (i, c), (j, f) in itertools.product(enumerate(grid["c"]), enumerate(grid["freq"])):
        exists, te, face = closed_form(c, f)
        assert bool(orig.exists[i, j]) == exists and (orig.escape_reason[i, j] or None) == face
        if te is not None:
            assert math.isclose(orig.escape_time[i, j], te, rel_tol=1e-6)
    with pytest.raises(ParameterError, match=r"no nominal value for .*base_theta"):
        run_generic_sweep(f"{msd_file}:msd", grid, representation="original")
    with pytest.raises(ParameterError, match=r"base_theta = .* out of range"):
        run_generic_sweep(f"{msd_file}:msd", grid, representation="original", base_theta=(1, 2))


def test_the_command_line_runs_a_user_model_in_the_original_representation(
    msd_file, tmp_path, capsys
):
    """--representation original reaches a user model's sweep; without nominal values on its
    card it is one line naming them (no Table I: --representation both is refused)."""
    argv = ["sweep", "--model", f"{msd_file}:msd", "--axis", "c=0.1", "--freq", "0.3"]
    argv += ["--out", str(tmp_path / "o.nc"), "--no-progress"]
    assert main([*argv, "--representation", "original"]) == 2
    err = capsys.readouterr().err
    assert "no nominal value for ['m', 'c', 'k', 'L']" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert main([*argv, "--representation", "both"]) == 2
    assert "--representation both is not available" in capsys.readouterr().err


class _Stop(KeyboardInterrupt):
    pass


def test_a_refined_grid_reuses_the_finished_points_by_value(msd_file, tmp_path, capsys):
    """As the paper's sweep: the settings key holds no axis values, so a grid refined on
    the same range (5 -> 9 nodes) runs only its 4 new points, from the file and from a
    checkpoint alike; the results are the closed form's."""
    out = tmp_path / "r.nc"
    base = ["sweep", "--model", f"{msd_file}:msd", "--freq", "0.3", "--periods", str(PERIODS)]
    base += ["--out", str(out), "--workers", "1", "--no-progress"]
    assert main([*base, "--axis", "c=0.1:0.9:5"]) == 0
    assert "computed 5, reused 0" in capsys.readouterr().out
    assert main([*base, "--axis", "c=0.1:0.9:9"]) == 0
    assert "computed 4, reused 5" in capsys.readouterr().out
    import xarray as xr

    with xr.open_dataset(out) as ds:
        cs = ds["cstar"].values.tolist()
        exists = ds["exists"].values[:, 0].tolist()
    assert len(cs) == 9
    assert exists == [closed_form(c, 0.3)[0] for c in cs]
    # A coarser grid would drop points the file holds: refused, the file kept.
    assert main([*base, "--axis", "c=0.1:0.9:3"]) == 2
    assert "points outside this grid" in capsys.readouterr().err

    # From a checkpoint: 5 nodes interrupted after 4 points, resumed on 9 nodes.
    out2 = tmp_path / "c.nc"

    def stop(done, total):
        if done >= 4:
            raise _Stop

    kw = {"out": out2, "chunk_size": 2, "periods": PERIODS}
    with pytest.raises(_Stop):
        run_generic_sweep(
            f"{msd_file}:msd", {"c": np.linspace(0.1, 0.9, 5), "freq": [0.3]}, progress=stop, **kw
        )
    sw = run_generic_sweep(f"{msd_file}:msd", {"c": np.linspace(0.1, 0.9, 9), "freq": [0.3]}, **kw)
    assert (sw.reused, sw.computed) == (4, 5)
    assert sw.exists[:, 0].tolist() == exists


def test_a_warm_worker_runs_a_users_chunk_on_the_stored_plan(msd_file, tmp_path):
    """The sweep's parent stores the card's plan (store_plan); a worker given its key runs
    a compiled chunk of the user's file without building the card or importing sympy, and
    gets the card's numbers exactly."""
    import subprocess
    import sys

    from symhyd.experiment.chunks import CardPoints, run_chunk
    from symhyd.experiment.generic import store_plan
    from symhyd.models import get_card

    spec = f"{msd_file}:msd"
    key = store_plan(get_card(spec))
    axes = ("c", "freq")
    tasks = [(0, 0.05, 1 / (2 * math.pi)), (1, 1.0, 0.1)]
    options = {"method": "rosenbrock", "periods": PERIODS}
    ref = run_chunk(CardPoints(spec, axes), options, tasks)  # the card's own path
    assert not ref.exists[0] and ref.exists[1]  # an escape at resonance, a stay
    code = (
        "import sys\n"
        "from symhyd.experiment.chunks import CardPoints, run_chunk\n"
        f"r = run_chunk(CardPoints({spec!r}, {axes!r}, plan_key={key!r}), {options!r}, {tasks!r})\n"
        "print([m for m in ('sympy',) if m in sys.modules])\n"
        "print(repr([r.exists.tolist(), r.escape_time.tolist(), r.escape_reason.tolist(),"
        " r.fit_q.tolist(), r.fit_v.tolist(), r.steps.tolist()]))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tmp_path
    ).stdout.splitlines()
    assert out[-2] == "[]"
    want = [ref.exists.tolist(), ref.escape_time.tolist(), ref.escape_reason.tolist(),
            ref.fit_q.tolist(), ref.fit_v.tolist(), ref.steps.tolist()]  # fmt: skip
    assert out[-1] == repr(want)
