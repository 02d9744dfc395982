"""A CLI fuzzer: Hypothesis draws argument lists for every command from the options' own
descriptions (``symhyd.cli_options``, read back from the parsers) and checks the contract
of the command line on each run (issue 26).

Per run: exit 0 or 2 (1 only for ``codegen --check``, whose documented answer "stale" it
is); no traceback (nor "Exception ignored"/"Exception in thread"); on exit 2 one line on
stderr naming an option (an unknown command or option: naming it, and the allowed
commands); done within :data:`TIMEOUT_S` or stopped within 5 s of SIGTERM, with exit 143
and no traceback; no process of the run alive 2 s after it; within an address-space
limit; files that were there before byte-identical (unless the run succeeded writing to them as its
``--out``, and a file of another kind only with ``--force``); nothing new left behind by
a refused run, and no ``*.part``/temporary file by any failed one (also none in the
checkpoint folder ``<out>.partial/`` of a sweep stopped by SIGTERM mid-write).

The independent truth is that contract, not the code's own output. Runs go through
``tests/cli_fuzz_runner.py``, which imports the heavy modules once and forks a child per
run (milliseconds for the inputs refused in validation, which most drawn inputs are).

Profiles: the default suite runs :data:`DEFAULT_EXAMPLES` examples (about a minute);
``pytest -m slow tests/test_cli_fuzz.py`` runs :data:`SLOW_EXAMPLES` or
:data:`SLOW_MINUTES`, whichever ends first. ``SYMHYD_FUZZ_SEED``, ``SYMHYD_FUZZ_EXAMPLES``
and ``SYMHYD_FUZZ_MINUTES`` override the seed, the count and the time budget. Failing
examples, shrunk, are kept in ``tests/.hypothesis-db`` (committed): Hypothesis's own
entries, replayed first next time, and the argv lists of ``regressions.json``, replayed
by :func:`test_cli_fuzz_regressions` in every run.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st
from hypothesis.database import DirectoryBasedExampleDatabase

from symhyd.cli import build_parser
from symhyd.cli_options import Opt

ROOT = Path(__file__).resolve().parents[1]
DB = DirectoryBasedExampleDatabase(str(ROOT / "tests" / ".hypothesis-db"))
#: The shrunk failing command lines, as argv lists (Hypothesis's own entries replay only
#: while the strategies keep their shape, and are dropped once they pass): each one is
#: run by :func:`test_cli_fuzz_regressions` in every default run, for good.
REGRESSIONS = ROOT / "tests" / ".hypothesis-db" / "regressions.json"
DEFAULT_EXAMPLES = 60
SLOW_EXAMPLES = 1500
#: The slow profile's time budget [min]: no new batch of examples starts after it.
SLOW_MINUTES = 10.0
#: Examples per Hypothesis run in a profile (the time budget is checked between them).
BATCH = 60
#: A run that takes longer gets SIGTERM (and then has 5 s to stop).
TIMEOUT_S = 4.0
#: Theta of Figure 2, for commands that need one to get past their first check.
THETA = "M=14,D=3200,L=0.075,A+=7e-4,A-=5.4e-4,b=5.3e8,C=1.6e-4,P=7e6"

#: Files in every run's folder: the junk the issue lists, and a few valid ones.
#: name -> kind (``netcdf``/``fmu``: an output of that kind may replace it).
ASSET_KINDS = {
    "results.nc": "netcdf",
    "truncated.nc": "netcdf",
    "notes.nc": "other",
    "empty.txt": "empty",
    "header.csv": "other",
    "binary.bin": "other",
    "latin1.csv": "other",
    "good.csv": "other",
    "target.toml": "other",
    "model.fmu": "fmu",
}
IN_FILES = [*ASSET_KINDS, "missing.nc", "adir", "adir/"]
OUT_PATHS = [
    "new.nc",
    "out/new.fmu",
    "newdir/",
    "newdir",
    "results.nc",
    "notes.nc",
    "empty.txt",
    "model.fmu",
    "adir",
    "adir/",
    "notes.nc/sub",
    "/sys/kernel/symhyd-fuzz" if os.geteuid() == 0 else "ro/sub",
    "",
    " ",
]
NAMES = ["M", "D", "L", "A+", "A-", "b", "C", "P", "K*", "s", "p_plus", "force", "Q", "m"]
NUMBERS = ["1", "14", "0.5", "1e-3", "0", "-1", "nan", "inf", "1e400", "x", ""]
JUNK = ["", " ", "x", "nan", "inf", "-inf", "1e400", "-1e400", "0", "-1", "1e308", "0x10"]
#: Options without a typed description: a few values each (valid and not).
UNTYPED = {
    "--model": ["cylinder", "cylinder-spring-load", "nope", ""],
    "--scheduler": ["notaurl", "tcp://127.0.0.1:1"],
    "--axis": ["K*=0,0.5", "K*=0:1:2", "Q*=1", "K*", "K*=-1"],
    "--exists": ["0:0.02", "0.02", "x", "1:0"],
    "--fit": ["force=80@0.02", "force=80@0.02:0.5", "bad", "force=500@0.02"],
    "--freq": ["0.02", "0.02,0.5", "x", "-1", "1e400"],
    "--theta": [THETA, "14,3200,0.075,7e-4,5.4e-4,5.3e8,1.6e-4,7e6", "M=1"],
}
#: Small work for the runs whose drawn options are all valid.
BASE = {
    "sweep": ["--grid", "small", "--freq", "10", "--no-progress", "--out", "s.nc"],
    "reproduce": ["--quick", "--no-progress", "--out", "rep"],
    "design": ["--quick"],
    "figures": ["--results", "results.nc", "--no-time-responses", "--no-interactive"],
    "tolerance": ["--theta", THETA, "--rel", "0.05", "--no-confirm"],
    "locate": ["--theta", THETA, "--quiet"],
    "identify": ["--data", "good.csv", "--quiet"],
    "design-region": ["--results", "results.nc", "--exists", "0:0.02"],
    "fmu": ["--out", "x.fmu"],
    "codegen": ["--out", "gen"],
    "derive": ["--no-enumeration"],
}
#: Commands whose base is always given: ``codegen`` without ``--out`` writes the
#: repository's generated/ folder.
ALWAYS_BASE = {"codegen"}
#: Exit 1 as a documented answer, not a crash: the option that gives it.
EXIT_ONE = {"codegen": "--check"}


# ---- the files ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def assets(tmp_path_factory):
    from test_sweep import fake_point

    from symhyd.experiment.grid import make_grid
    from symhyd.paper.experiment.sweep import run_sweep

    d = tmp_path_factory.mktemp("fuzz-assets")
    run_sweep(
        make_grid("small", freq=["10"]),
        out=d / "results.nc",
        workers=1,
        progress=False,
        point_function=fake_point,
    )
    data = (d / "results.nc").read_bytes()
    (d / "truncated.nc").write_bytes(data[: len(data) // 2])
    (d / "notes.nc").write_text("my notes, not NetCDF\n")
    (d / "empty.txt").write_bytes(b"")
    (d / "header.csv").write_text("t,u,s,p_plus,p_minus\n")
    (d / "binary.bin").write_bytes(bytes(range(256)) * 4)
    (d / "latin1.csv").write_bytes("t,u,s\n0,0,0.1\n# caf\xe9\n".encode("latin-1"))
    rows = "\n".join(f"{0.01 * i:g},0,{1e-3 * i:g}" for i in range(50))
    (d / "good.csv").write_text("t,u,s\n" + rows + "\n")
    (d / "target.toml").write_text('[[require]]\nquantity = "exists"\nfreq = [0, 0.02]\n')
    with zipfile.ZipFile(d / "model.fmu", "w") as z:
        z.writestr("modelDescription.xml", "<fmiModelDescription/>")
    (d / "adir").mkdir()
    (d / "adir" / "keep.txt").write_text("keep me")
    return d


def _snapshot(work: Path) -> dict[str, str]:
    snap = {}
    for p in sorted(work.rglob("*")):
        rel = str(p.relative_to(work))
        if rel.startswith(".fuzz-"):
            continue
        snap[rel] = "dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return snap


# ---- the runner -------------------------------------------------------------------------
class Runner:
    def __init__(self):
        env = {
            **os.environ,
            "PYTHONPATH": str(ROOT),
            "MPLBACKEND": "Agg",
            "OMP_NUM_THREADS": "1",
            "OPENBLAS_NUM_THREADS": "1",
        }
        self.proc = subprocess.Popen(
            [sys.executable, str(ROOT / "tests" / "cli_fuzz_runner.py")],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
        ready = json.loads(self.proc.stdout.readline())
        self.memory_limit = ready["memory_limit"]

    def run(self, argv, cwd, timeout=TIMEOUT_S) -> dict:
        self.proc.stdin.write(json.dumps({"argv": argv, "cwd": str(cwd), "timeout": timeout}))
        self.proc.stdin.write("\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


@pytest.fixture(scope="module")
def runner():
    r = Runner()
    yield r
    r.close()


# ---- strategies from the option descriptions -----------------------------------------------
@functools.cache
def _commands():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def _number_text(draw, o: Opt, integer: bool):
    lo = o.lo if o.lo is not None else -1e6
    hi = o.hi if o.hi is not None else 1e6
    if integer:
        lo, hi = int(lo), int(min(hi, lo + 3))  # small: the least work when valid
        edge = [o.lo, o.hi, None if o.lo is None else o.lo - 1]
        edge += [None if o.hi is None else o.hi + 1, 10**50]
        choice = draw(st.sampled_from(["valid", "valid", "edge", "junk"]))
        if choice == "valid":
            return str(draw(st.integers(lo, hi)))
        if choice == "edge":
            v = draw(st.sampled_from([e for e in edge if e is not None]))
            return str(int(v))
        return draw(st.sampled_from([*JUNK, "1.5", "1e3", "-0", "1_0"]))
    choice = draw(st.sampled_from(["valid", "valid", "edge", "junk"]))
    if choice == "valid":
        v = draw(
            st.floats(
                min_value=max(lo, -1e6),
                max_value=min(hi, 1e6),
                exclude_min=o.lo_open,
                exclude_max=o.hi_open,
                allow_nan=False,
            )
        )
        return repr(v)
    if choice == "edge":
        edge = [e for e in (o.lo, o.hi) if e is not None] or [0.0]
        v = draw(st.sampled_from(edge))
        return repr(draw(st.sampled_from([v, v * (1 + 1e-9) + 1e-300, v * (1 - 1e-9) - 1e-300])))
    return draw(st.sampled_from(JUNK))


def _pairs(draw):
    names = draw(st.lists(st.sampled_from(NAMES), min_size=0, max_size=4))
    if names and draw(st.booleans()):
        names.append(names[0])  # a duplicate key
    items = [f"{n}={draw(st.sampled_from(NUMBERS))}" for n in names]
    if draw(st.integers(0, 5)) == 0:
        items.append(draw(st.sampled_from(["noequals", "=5", ",", ""])))
    return ",".join(items)


def _names(draw):
    names = draw(st.lists(st.sampled_from(NAMES), min_size=0, max_size=6))
    if names and draw(st.booleans()):
        names.append(names[-1])
    return ",".join(names)


def _spec(draw, o: Opt):
    a, b = _number_text(draw, o, False), _number_text(draw, o, False)
    num = draw(st.sampled_from(["1", "2", "3", "0", "-1", "x", "3000000", "1" * 30]))
    return draw(st.sampled_from([a, f"{a},{b}", f"{a}:{b}:{num}", f"{a}:{b}", "0.5:1:3"]))


def _value(draw, action) -> str:
    o = action.type
    if action.choices is not None:
        return draw(st.sampled_from([*map(str, action.choices), "nope"]))
    if isinstance(o, Opt):
        if o.kind in ("int", "size", "seed"):
            return _number_text(draw, o, True)
        if o.kind in ("float", "bound"):
            return _number_text(draw, o, False)
        if o.kind == "pairs":
            return (
                draw(st.sampled_from([THETA, THETA + ",M=15"]))
                if draw(st.booleans())
                else (_pairs(draw))
            )
        if o.kind == "names":
            return _names(draw)
        if o.kind == "spec":
            return _spec(draw, o)
        if o.kind == "out":
            return draw(st.sampled_from(OUT_PATHS))
        if o.kind == "in":
            return draw(st.sampled_from(IN_FILES))
    flag = action.option_strings[0] if action.option_strings else action.dest
    return draw(st.sampled_from(UNTYPED.get(flag, ["x", "", "1"])))


#: Words that are no command, and options no parser has (one line naming them, exit 2).
UNKNOWN_COMMANDS = ["nope", "swee", "Sweep", "design_region", "", "-", "--bogus", "-x", "--"]
UNKNOWN_OPTIONS = ["--bogus", "--outt", "-z", "--out=", "stray", "--", "--version"]


@st.composite
def command_lines(draw, commands):
    if draw(st.integers(0, 19)) == 0:
        # An unknown command (or option before any command), maybe followed by a real one.
        argv = [draw(st.sampled_from(UNKNOWN_COMMANDS))]
        if draw(st.booleans()):
            argv.append(draw(st.sampled_from(sorted(commands))))
        return argv
    name = draw(st.sampled_from(sorted(commands)))
    parser = commands[name]
    base = BASE.get(name, []) if name in ALWAYS_BASE or draw(st.integers(0, 3)) else []
    argv = [name, *base]
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if not action.option_strings:  # a positional (models NAME)
            if draw(st.booleans()):
                argv.append(draw(st.sampled_from(["cylinder", "nope", ""])))
            continue
        if not (action.required or draw(st.integers(0, 4)) == 0):
            continue
        flag = draw(st.sampled_from(action.option_strings))
        if action.nargs == 0:
            argv.append(flag)
            continue
        n = 2 if action.nargs == 2 else (draw(st.integers(1, 3)) if action.nargs == "+" else 1)
        if draw(st.integers(0, 9)) == 0:
            n = draw(st.sampled_from([0, n + 1]))  # a wrong number of values
        argv += [flag, *(_value(draw, action) for _ in range(n))]
    if draw(st.integers(0, 9)) == 0:
        # An option the command does not have (or a stray word), anywhere after the command.
        at = draw(st.integers(1, len(argv)))
        argv.insert(at, draw(st.sampled_from(UNKNOWN_OPTIONS)))
    return argv


# ---- the checks -------------------------------------------------------------------------
def _out_targets(argv) -> list[str]:
    """The run's --out targets: given, or the command's default (a sweep short enough to
    finish writes its default results.nc)."""
    outs = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--out"]
    outs += [a.split("=", 1)[1] for a in argv if a.startswith("--out=")]
    parser = _commands().get(argv[0]) if argv else None
    if parser is not None and not any(a == "--out" or a.startswith("--out=") for a in argv):
        default = next((a.default for a in parser._actions if "--out" in a.option_strings), None)
        if isinstance(default, str):
            outs.append(default)
    return outs


def check_run(res: dict, argv: list[str], before: dict, after: dict, err: str) -> None:
    cmd = argv[0] if argv else ""
    rc = res["rc"]
    try:
        note(f"argv={argv!r} result={res} stderr={err[:2000]!r}")
    except Exception:  # outside a Hypothesis test (a replay by hand)
        pass
    assert "Traceback" not in err, err
    assert "Exception ignored" not in err and "Exception in thread" not in err, err
    assert not res["killed"], f"ignored SIGTERM for 5 s: {argv}"
    assert not res.get("left"), f"processes outlived {argv}: {res['left']}"
    ok = {0, 2} | ({1} if EXIT_ONE.get(cmd) in argv else set())
    if res["terminated"]:
        assert res["stop_s"] < 5.0, res
        # 143: the handler's exit; -15: SIGTERM before it was installed; or the run ended
        # on its own just as the signal came.
        assert rc in ok | {143, -15, 130}, res
    else:
        assert rc in ok, (rc, err)
    if rc == 2 and not res["terminated"]:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1, err
        known = cmd in _commands()
        assert lines[0].startswith(f"symhyd {cmd}: error: " if known else "symhyd: error: "), err
        if not known:  # it names the word and the allowed commands
            assert f"{cmd!r}" in lines[0] or "no command given" in lines[0], err
            assert "allowed commands: derive, point, sweep" in lines[0], err
        for word in set(argv) & set(UNKNOWN_OPTIONS):
            if word.startswith("-") and word not in ("--", "--out=", "--version"):
                assert word in lines[0] or "argument" in lines[0], err
        # "infeasible design problem" names the binding constraints (the problem's options
        # together); a model's own errors name the model; a positional argument is named by
        # its metavar (explore's RESULTS.nc).
        named = (
            r"--[a-zA-Z]|arguments are required|unknown command|unknown option|"
            r"no command given|unexpected arguments|unknown model|model '|"
            r"infeasible design problem|RESULTS\.nc"
        )
        assert re.search(named, lines[0]), err
    # Files that were there stay byte-identical, unless the run succeeded writing them as
    # its --out (another kind of file only with --force).
    outs = [t.rstrip("/") for t in _out_targets(argv)]
    for rel, digest in before.items():
        if after.get(rel) == digest:
            continue
        top = rel.split("/")[0]
        mine = rc == 0 and any(rel == o or rel.startswith(o + "/") for o in outs if o)
        kind_ok = ASSET_KINDS.get(top) in ("netcdf", "fmu", "empty", None) or "--force" in argv
        assert mine and kind_ok, f"{rel} changed or removed by {argv} (rc {rc})"
    new = sorted(set(after) - set(before))
    if rc != 0:
        # The checkpoint folder <out>.partial/ is kept for a resume by design, but no
        # temporary file, in it or elsewhere, even when SIGTERM came mid-write.
        leftovers = [p for p in new if p.endswith(".part") or re.search(r"\.tmp", p)]
        assert not leftovers, f"left behind after rc {rc}: {leftovers}"
    if rc == 2 and not res["terminated"]:
        assert not new, f"a refused run left {new}"


def run_and_check(runner, assets, argv: list[str], timeout: float) -> dict:
    """Run ``argv`` in a fresh folder holding the assets; check the contract; the result."""
    with tempfile.TemporaryDirectory(prefix="symhyd-fuzz-") as tmp:
        work = Path(tmp)
        for p in assets.iterdir():
            (shutil.copytree if p.is_dir() else shutil.copy2)(p, work / p.name)
        if os.geteuid() != 0:
            (work / "ro").mkdir(mode=0o555)
        try:
            before = _snapshot(work)
            res = runner.run(argv, work, timeout)
            err = (work / ".fuzz-stderr").read_text(errors="replace")
            after = _snapshot(work)
            check_run(res, argv, before, after, err)
        finally:
            if not os.access(work, os.W_OK):
                work.chmod(0o755)
    return res


def _first(exc: BaseException) -> str:
    """What failed, in a line: the check's message, or the last line of a traceback."""
    lines = [ln for ln in str(exc).splitlines() if ln.strip()]
    if lines and lines[0].startswith("Traceback"):
        lines = [ln for ln in lines if not ln.startswith((" ", "assert", "+"))][-1:]
    return lines[0][:300] if lines else type(exc).__name__


def load_regressions() -> list[dict]:
    """The shrunk failing examples the fuzzer found (argv lists, replayed every run)."""
    return json.loads(REGRESSIONS.read_text()) if REGRESSIONS.exists() else []


def save_regressions(found: list[dict]) -> int:
    """Add the new ones of ``found`` to :data:`REGRESSIONS`; return how many were new."""
    known = load_regressions()
    argvs = [r["argv"] for r in known]
    new = [r for r in found if r["argv"] not in argvs]
    if new:
        REGRESSIONS.write_text(json.dumps(known + new, indent=1) + "\n")
    return len(new)


def _fuzz(runner, assets, examples: int, timeout: float, capsys, minutes: float | None = None):
    seed = int(os.environ.get("SYMHYD_FUZZ_SEED", random.randrange(2**32)))
    examples = int(os.environ.get("SYMHYD_FUZZ_EXAMPLES", examples))
    minutes = float(os.environ.get("SYMHYD_FUZZ_MINUTES", minutes or "inf"))
    commands = _commands()
    stats: Counter = Counter()
    found: list[dict] = []
    t0 = time.monotonic()

    def body(argv):
        res = None
        try:
            res = run_and_check(runner, assets, argv, timeout)
        except AssertionError as exc:
            from hypothesis.control import current_build_context

            if current_build_context().is_final:  # the shrunk example, replayed last
                found.append({"argv": argv, "found": f"seed {seed}", "error": _first(exc)})
            raise
        finally:
            stats["runs"] += 1
            if res is not None:
                stats[f"rc {res['rc']}"] += 1
                stats["terminated"] += res["terminated"]

    def batch(n: int):
        # One Hypothesis run of n examples; the time budget is checked between batches
        # (Hypothesis has no stop-now, and rejecting examples instead stalls it).
        return settings(
            max_examples=n,
            deadline=None,
            database=DB,
            suppress_health_check=list(HealthCheck),
            print_blob=True,
        )(given(argv=command_lines(commands))(body))

    # The run's randomness from ``seed`` without @seed, which would switch the example
    # database off (and with it the replay of saved failures).
    import hypothesis.core as hcore

    previous = hcore.threadlocal._hypothesis_global_random
    hcore.threadlocal._hypothesis_global_random = random.Random(seed)
    try:
        done = 0
        while done < examples and time.monotonic() - t0 < 60 * minutes:
            n = min(BATCH, examples - done)
            batch(n)()
            done += n
    finally:
        hcore.threadlocal._hypothesis_global_random = previous
        saved = save_regressions(found)
        summary = ", ".join(f"{k} {v}" for k, v in sorted(stats.items()))
        with capsys.disabled():  # shown in every run, not only on failure
            print(
                f"\ncli fuzz: {stats['runs']} runs of {examples} examples"
                + (f" (time budget {minutes:g} min)" if minutes < float("inf") else "")
                + f", seed {seed} "
                f"(SYMHYD_FUZZ_SEED={seed} replays it), {time.monotonic() - t0:.0f} s; {summary}"
                + (f"; {saved} new failing example(s) saved in {REGRESSIONS}" if saved else ""),
                flush=True,
            )


@pytest.mark.parametrize(
    "case", load_regressions(), ids=lambda c: " ".join(c["argv"])[:60] or "(empty)"
)
def test_cli_fuzz_regressions(runner, assets, case):
    """Every failing example the fuzzer ever found, shrunk, still answered by the contract."""
    run_and_check(runner, assets, case["argv"], case.get("timeout", TIMEOUT_S))


def test_cli_fuzz(runner, assets, capsys):
    _fuzz(runner, assets, DEFAULT_EXAMPLES, TIMEOUT_S, capsys)


@pytest.mark.slow
def test_cli_fuzz_long(runner, assets, capsys):
    _fuzz(runner, assets, SLOW_EXAMPLES, 2 * TIMEOUT_S, capsys, minutes=SLOW_MINUTES)


def test_runner_enforces_the_contract(runner, assets, tmp_path):
    """The harness itself: a valid, long run is stopped by SIGTERM within 5 s, and the
    memory limit is below what an unchecked size would allocate."""
    shutil.copy2(assets / "results.nc", tmp_path / "results.nc")
    # The paper's full design: minutes of work, so it outlives a 1 s time limit.
    res = runner.run(["design", "--starts", "100"], tmp_path, timeout=1.0)
    assert res["terminated"] and not res["killed"] and res["stop_s"] < 5.0, res
    assert res["rc"] in (143, -15), res
    assert runner.memory_limit < 64 * 2**30
