"""Start-up wall times of ``symhyd point`` and ``symhyd derive --json``, cold and warm.

Each run is a fresh ``python -m symhyd.cli ...`` process, timed from outside (the wall a
user waits), median of ``--runs``:

- *cold*: every run in a new empty home (``HOME`` and ``XDG_CACHE_HOME`` pointed at it,
  ``SYMHYD_CACHE_DIR`` / ``SYMHYD_BUILD_DIR`` unset, so the symbolic cache
  (:func:`symhyd.cache.cache_dir`) and the compiled libraries
  (:func:`symhyd.toolchain.build_dir`) start empty) and an empty bytecode cache
  (``PYTHONPYCACHEPREFIX``): the first run after an install, sympy work and C builds
  included;
- *warm*: the same home after one untimed run (caches and bytecode filled): every later
  run;
- *warm, no .pyc*: warm caches, but ``PYTHONDONTWRITEBYTECODE=1`` and no bytecode cache,
  so every module is compiled from source at each start (a read-only install, or an
  environment that sets that variable).

The symhyd that runs is the one this script sits in (``PYTHONPATH``). The machine may be
shared: the load (``os.getloadavg``) is printed with the numbers.

Usage::

    python scripts/startup_times.py               # 5 runs each, cold and warm
    python scripts/startup_times.py --runs 3 --no-cold
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

COMMANDS = {
    "point": ["point", "--dstar", "1", "--astar", "0.9", "--pstar", "0.07", "--freq", "0.1"],
    "derive --json": ["derive", "--json"],
}


def _env(home: Path, pyc: Path | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("SYMHYD_CACHE_DIR", "SYMHYD_BUILD_DIR")}
    env.update(HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"), PYTHONPATH=str(ROOT))
    env.pop("SYMHYD_CACHE", None)
    if pyc is None:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        env.pop("PYTHONPYCACHEPREFIX", None)
    else:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(pyc)
    return env


def wall(args: list[str], env: dict[str, str]) -> float:
    """Wall time [s] of one ``python -m symhyd.cli <args>`` (it must succeed)."""
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "symhyd.cli", *args],
        env=env,
        check=True,
        stdout=subprocess.DEVNULL,
        cwd=ROOT,
    )
    return time.perf_counter() - t0


def measure(args: list[str], runs: int, cold: bool) -> dict[str, float]:
    """Median walls [s]: ``cold`` (if asked), ``warm``, ``warm_nopyc``."""
    out = {}
    with tempfile.TemporaryDirectory(prefix="symhyd-startup-") as tmp:
        tmp = Path(tmp)
        if cold:
            colds = []
            for i in range(runs):
                home = tmp / f"cold{i}"
                home.mkdir()
                colds.append(wall(args, _env(home, home / "pyc")))
            out["cold"] = statistics.median(colds)
        home = tmp / "warm"
        home.mkdir()
        env = _env(home, home / "pyc")
        wall(args, env)  # fill the caches and the bytecode
        out["warm"] = statistics.median(wall(args, env) for _ in range(runs))
        env = _env(home, None)
        out["warm_nopyc"] = statistics.median(wall(args, env) for _ in range(runs))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="runs per setting (median kept)")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold runs (slow)")
    args = ap.parse_args(argv)
    load = os.getloadavg()
    print(f"startup_times: median of {args.runs} runs; load average {load[0]:.2f} at start")
    print(f"{'command':<28} {'cold [s]':>9} {'warm [s]':>9} {'warm, no .pyc [s]':>18}")
    for name, cmd in COMMANDS.items():
        r = measure(cmd, args.runs, not args.no_cold)
        cold = f"{r['cold']:9.2f}" if "cold" in r else f"{'-':>9}"
        print(f"{'symhyd ' + name:<28} {cold} {r['warm']:9.3f} {r['warm_nopyc']:18.3f}")
    print(f"load average {os.getloadavg()[0]:.2f} at end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
