"""Run the bad inputs of issue 13 against the command line and tabulate what a user sees.

Every row is one command as a new user would type it: its exit code and the first line of
its output (stderr when it failed, else stdout). Expected: exit 2 and one line naming the
option for bad input; 143 and a resume hint for SIGTERM; 0 where the input is fine.

Usage::

    python scripts/bad_input_table.py                         # writes the default file
    python scripts/bad_input_table.py --out table.md --skip-slow

The slow rows (``reproduce --quick`` with a truncated ``results.nc``, about 2 min) are
skipped with ``--skip-slow``.
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "docs" / "bad-input-table.md"
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
SYMHYD = [sys.executable, "-m", "symhyd.cli"]
POINT = ["point", "--dstar", "0.6", "--astar", "0.9", "--pstar", "0.07"]
SMALL = ["sweep", "--grid", "small", "--freq", "10", "--no-progress"]
VARIANT = ["sweep", "--model", "cylinder-spring-load", "--grid", "small", "--freq", "0.3"]
VARIANT += ["--no-progress"]


def first_line(rc: int, out: str, err: str) -> str:
    text = err if (rc != 0 and err.strip()) else (out if out.strip() else err)
    lines = [ln for ln in text.splitlines() if ln.strip()]
    return lines[0].strip() if lines else ""


def run(argv, cwd, timeout=600, env=ENV):
    r = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    return r.returncode, first_line(r.returncode, r.stdout, r.stderr)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def setup(work: Path) -> dict:
    """Files the cases need: a valid sweep file, junk, a truncated copy, a blocker file."""
    (work / "afile").write_text("a file, not a folder")
    (work / "notes.nc").write_text("my notes, not NetCDF")
    (work / "folder.nc").mkdir()
    rc, line = run([*SYMHYD, *SMALL, "--out", "r.nc"], work)
    assert rc == 0, line
    data = (work / "r.nc").read_bytes()
    (work / "truncated.nc").write_bytes(data[: len(data) // 2])
    (work / "corrupt.nc").write_bytes(data[:8] + b"\0" * (len(data) - 8))
    rc, line = run([*SYMHYD, "sweep", "--grid", "small", "--freq", "0.02", "--out", "g.nc"], work)
    assert rc == 0, line
    if os.geteuid() == 0:
        ro = Path("/sys/kernel")  # root ignores file modes; sysfs refuses new files
    else:
        ro = work / "ro"
        ro.mkdir()
        ro.chmod(0o555)
    return {"ro": ro}


def cases(work: Path, ro: Path) -> list[tuple[str, list[str]]]:
    port = free_port()
    rows = [
        ("1 memory", [*POINT, "--freq", "1e-7", "--json"]),
        ("1 memory", [*POINT, "--freq", "0.02", "--periods", "1e6", "--json"]),
        ("1 memory", ["sweep", "--grid", "small", "--freq", "1e-7", "--out", "m.nc"]),
        (
            "1 memory",
            ["sweep", "--dstar", "1:2:201", "--astar", "0.5:1:100", "--pstar", "0.01:0.07:100"]
            + ["--freq", "10", "--out", "m.nc"],
        ),
    ]
    for where, label in ((work / "afile" / "sub", "parent is a file"), (ro / "sub", "read-only")):
        rows += [
            (f"2 --out {label}", [*SMALL, "--out", str(where / "x.nc")]),
            (f"2 --out {label}", ["figures", "--results", "r.nc", "--out", str(where)]),
            (f"2 --out {label}", ["design", "--quick", "--out", str(where)]),
            (f"2 --out {label}", ["codegen", "--out", str(where)]),
            (f"2 --out {label}", ["reproduce", "--quick", "--out", str(where)]),
        ]
    rows += [
        ("2 --out not NetCDF", [*SMALL, "--out", "notes.nc"]),
        ("2 --out a folder", [*SMALL, "--out", "folder.nc"]),
        ("2 --results truncated", ["figures", "--results", "truncated.nc", "--out", "f"]),
        ("2 --results corrupt", ["figures", "--results", "corrupt.nc", "--out", "f"]),
        ("2 --results missing", ["figures", "--results", "missing.nc", "--out", "f"]),
        ("2 --dpi", ["figures", "--results", "r.nc", "--dpi", "0"]),
        ("2 --dpi", ["figures", "--results", "r.nc", "--dpi", "-5"]),
        ("2 --scheduler", [*SMALL, "--scheduler", "notaurl", "--out", "s.nc"]),
        ("2 --scheduler", [*SMALL, "--scheduler", f"tcp://127.0.0.1:{port}", "--out", "s.nc"]),
        ("2 numpy reprs", ["sweep", "--astar", "0.5:1.5:3", "--out", "s.nc"]),
        ("2 ranges", ["sweep", "--dstar", "-1", "--out", "s.nc"]),
        ("2 ranges", ["sweep", "--freq", "0", "--out", "s.nc"]),
        ("2 ranges", [*SMALL, "--workers", "0", "--out", "s.nc"]),
        ("2 ranges", [*SMALL, "--chunk-size", "0", "--out", "s.nc"]),
        ("2 ranges", [*SMALL, "--amplitude", "-1", "--out", "s.nc"]),
        ("2 ranges", [*SMALL, "--worker-timeout", "-1", "--out", "s.nc"]),
        ("2 ranges", [*SMALL, "--boundary", "nope", "--out", "s.nc"]),
        ("2 ranges", ["point", "--dstar", "1", "--astar", "1.5", "--pstar", "0.07", "--freq", "1"]),
        (
            "2 ranges",
            ["point", "--dstar", "nan", "--astar", "0.9", "--pstar", "0.07", "--freq", "1"],
        ),
        ("2 ranges", [*POINT, "--freq", "0"]),
        ("2 ranges", ["design", "--quick", "--grid-n", "0"]),
        ("2 ranges", ["design", "--quick", "--gains", "-1"]),
        ("2 ranges", ["design", "--A-minus-max", "0.0008"]),
        ("5 dropped points", [*SMALL[:3], "--astar", "0.9:1:3", "--freq", "0.02", "--out", "g.nc"]),
        # Library variants: their sweep checks the same inputs, plus what it cannot do.
        ("2 variants", [*VARIANT, "--axis", "K*=-1,0", "--out", "v.nc"]),
        ("2 variants", [*VARIANT, "--group", "Q*=1", "--out", "v.nc"]),
        ("2 variants", [*VARIANT, "--workers", "0", "--out", "v.nc"]),
        ("2 variants", [*VARIANT, "--representation", "both", "--out", "v.nc"]),
        ("2 variants", [*VARIANT, "--scheduler", f"tcp://127.0.0.1:{port}", "--out", "v.nc"]),
        ("2 variants", [*VARIANT, "--out", str(ro / "v.nc")]),
        ("0 a variant sweep", [*VARIANT, "--axis", "K*=0,0.5", "--out", "v.nc"]),
        # The old constraint (every sampled free response in Omega) is infeasible: refused.
        (
            "7 existence",
            ["design", "--quick", "--existence", "all-samples", "--step2-design", "optimum"],
        ),
        ("0 a good input", ["--version"]),
    ]
    return rows


LOCK_HOLDER = textwrap.dedent(
    """
    import sys, time
    from symhyd.experiment.store import OutputLock
    with OutputLock(sys.argv[1]):
        print("locked", flush=True)
        time.sleep(float(sys.argv[2]))
    """
)

EMPTY_CLUSTER = textwrap.dedent(
    """
    import sys, time
    from distributed import LocalCluster
    with LocalCluster(n_workers=0, protocol="tcp", host="127.0.0.1", scheduler_port=0,
                      dashboard_address=None) as c:
        print(c.scheduler_address, flush=True)
        time.sleep(float(sys.argv[1]))
    """
)


def special_rows(work: Path, skip_slow: bool) -> list[tuple[str, str, int, str]]:
    rows = []
    # 5: a second sweep while another holds the output's lock.
    holder = subprocess.Popen(
        [sys.executable, "-c", LOCK_HOLDER, str(work / "l.nc"), "60"],
        cwd=work,
        env=ENV,
        stdout=subprocess.PIPE,
        text=True,
    )
    holder.stdout.readline()
    argv = [*SMALL, "--out", "l.nc"]
    rc, line = run([*SYMHYD, *argv], work)
    holder.kill()
    holder.wait()
    rows.append(("5 concurrent sweep", "symhyd " + " ".join(argv), rc, line))
    # 6: a scheduler with no worker, a short timeout.
    cluster = subprocess.Popen(
        [sys.executable, "-c", EMPTY_CLUSTER, "120"],
        cwd=work,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    address = cluster.stdout.readline().strip()
    argv = [*SMALL, "--scheduler", address, "--worker-timeout", "3", "--out", "d.nc"]
    r = subprocess.run([*SYMHYD, *argv], cwd=work, capture_output=True, text=True, env=ENV)
    rc, line = r.returncode, " / ".join(ln for ln in r.stderr.splitlines() if ln.strip())
    cluster.kill()
    cluster.wait()
    shown = " ".join(argv).replace(address, "tcp://127.0.0.1:PORT")
    rows.append(("6 Dask, no worker", "symhyd " + shown, rc, line.replace(address, "tcp://…")))
    # 3: SIGTERM once a chunk is checkpointed.
    argv = ["sweep", "--dstar", "0.5:11:10", "--astar", "0.6:1:10", "--pstar", "0.01:0.07:10"]
    argv += ["--freq", "0.001", "--workers", "2", "--chunk-size", "2", "--no-progress"]
    argv += ["--out", "t.nc"]
    proc = subprocess.Popen(
        [*SYMHYD, *argv],
        cwd=work,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    ck = work / "t.nc.partial"
    deadline = time.time() + 120
    while time.time() < deadline and not list(ck.glob("chunk-*.json")):
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    time.sleep(1.0)
    ps = subprocess.run(["ps", "-eo", "sid="], capture_output=True, text=True).stdout.split()
    left = sum(1 for s in ps if s == str(proc.pid))
    lines = [ln for ln in err.splitlines() if ln.strip()]
    rows.append(
        (
            "3 SIGTERM",
            "symhyd " + " ".join(argv) + "  (SIGTERM after the first checkpoint)",
            proc.returncode,
            " / ".join(lines[:2]) + f" [processes left in its session: {left}]",
        )
    )
    # 11: the script names itself; python -m symhyd.
    rc, line = run(
        [sys.executable, str(ROOT / "scripts" / "design_optimization.py"), "--help"], work
    )
    rows.append(("7 script --help", "python scripts/design_optimization.py --help", rc, line))
    rc, line = run([sys.executable, "-m", "symhyd", "--help"], work)
    rows.append(("11 python -m symhyd", "python -m symhyd --help", rc, line))
    if not skip_slow:
        # 2: a truncated results.nc in a reproduce folder is moved aside and recomputed.
        rep = work / "rep"
        rc, line = run([*SYMHYD, "reproduce", "--quick", "--out", str(rep), "--no-progress"], work)
        data = (rep / "results.nc").read_bytes()
        (rep / "results.nc").write_bytes(data[: len(data) // 2])
        r = subprocess.run(
            [*SYMHYD, "reproduce", "--quick", "--out", str(rep), "--no-progress"],
            cwd=work,
            capture_output=True,
            text=True,
            env=ENV,
            timeout=1200,
        )
        moved = [ln.strip() for ln in r.stdout.splitlines() if "unreadable" in ln]
        rows.append(
            (
                "2 truncated results.nc",
                "symhyd reproduce --quick --out rep  (rep/results.nc truncated)",
                r.returncode,
                (moved[0] if moved else first_line(r.returncode, r.stdout, r.stderr))[:200],
            )
        )
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="bad_input_table.py", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"Markdown file ({DEFAULT_OUT})")
    ap.add_argument("--skip-slow", action="store_true", help="skip the reproduce rows (~2 min)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="symhyd-bad-input-") as tmp:
        work = Path(tmp)
        ro = setup(work)["ro"]
        rows = []
        for item, cmd in cases(work, ro):
            rc, line = run([*SYMHYD, *cmd], work)
            shown = " ".join(cmd).replace(str(work) + "/", "")
            rows.append((item, "symhyd " + shown, rc, line.replace(str(work) + "/", "")))
            print(f"{rc:4d}  {shown[:70]:70s}  {line[:90]}", flush=True)
        for row in special_rows(work, args.skip_slow):
            rows.append(tuple(str(x).replace(str(work) + "/", "") for x in row))
            print(f"{row[2]:4}  {row[1][:70]:70s}  {row[3][:90]}", flush=True)
    head = (
        "# Bad-input table (issue 13), re-run with `python scripts/bad_input_table.py`\n\n"
        f"Commit {_commit()}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}. "
        "Exit code and the first line of output (stderr if the command failed).\n\n"
        "| # | item | command | exit | first line of output |\n|---:|---|---|---:|---|\n"
    )
    body = "\n".join(
        f"| {i} | {item} | `{cmd}` | {rc} | {line.replace('|', '/')} |"
        for i, (item, cmd, rc, line) in enumerate(rows, 1)
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(head + body + "\n")
    print(f"wrote {args.out} ({len(rows)} rows)")
    return 0


def _commit() -> str:
    r = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    )
    return r.stdout.strip() or "?"


if __name__ == "__main__":
    sys.exit(main())
