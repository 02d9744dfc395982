"""Benchmark: does the compiled step's speed depend on where the caller's arrays lie?

The model functions that casadi generates write their work array ``w`` and read the
parameter vector ``p`` on every call. When ``p``'s address equals ``w``'s modulo 4096,
the CPU treats each load of ``p`` as possibly depending on the stores to ``w`` before it
(4K aliasing) and the step waits. ``p`` used to be read where the caller put it (a numpy
array), so whether a point ran slowly depended on its address: 4 lanes took 1.45x as long
at 10 of 128 offsets. The driver now copies each lane's ``p`` next to the shared ``w``
(``scratch_t`` in ``driver.c``), where no two addresses alias.

This benchmark places the caller's ``p`` at ``--offsets`` offsets within a 4 KiB page and
times the model's C step (``ros_step_loop``, the floor of ``bench_sweep.py``: Jacobian,
stages, error norm, ``--lanes`` lanes side by side) at each, in interleaved rounds (the
minimum per offset over ``--rounds``, so that a slow spell of the host hits every offset
alike). The last line is ``slowest_over_fastest_offset=<x>``: 1 means the layout does
not matter.

Run: ``python benchmarks/bench_layout.py [--offsets 64] [--rounds 5] [--lanes 4]``.
"""

from __future__ import annotations

import argparse
import ctypes
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_rober import cpu_model  # noqa: E402
from sweep_floor import _step_loop_inputs  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--offsets", type=int, default=64, help="offsets of p in a 4 KiB page")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (minimum kept)")
    ap.add_argument("--lanes", type=int, default=4, choices=(1, 2, 3, 4))
    ap.add_argument("--steps", type=int, default=500, help="steps per timed loop")
    args = ap.parse_args(argv)

    lib, z0, p, h = _step_loop_inputs()
    page = np.zeros(2 * 4096 // 8 + len(p))
    base = (-page.ctypes.data) % 4096 // 8  # the first element on a page boundary
    stride = max(1, 4096 // 8 // args.offsets)
    offsets = [k * stride for k in range(args.offsets)]
    vp = ctypes.c_void_p
    best = np.full(len(offsets), np.inf)
    for _ in range(args.rounds):
        for j, off in enumerate(offsets):
            buf = page[base + off : base + off + len(p)]
            buf[:] = p
            t = min(
                lib.ros_step_loop(vp(z0.ctypes.data), vp(buf.ctypes.data), 0.0, h, args.steps,
                                  args.lanes)
                for _ in range(3)
            )  # fmt: skip
            best[j] = min(best[j], t)
    ns = best * 1e9
    print(f"# CPU: {cpu_model()}")
    print(
        f"C step at {len(offsets)} offsets of p in a page ({args.lanes} lanes): "
        f"fastest {ns.min():.0f} ns, median {np.median(ns):.0f} ns, slowest {ns.max():.0f} ns "
        f"(at byte offset {8 * offsets[int(np.argmax(ns))]})"
    )
    print(f"slowest_over_fastest_offset={ns.max() / ns.min():.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
