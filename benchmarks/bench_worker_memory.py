"""Benchmark: where a sweep worker's memory goes as it runs chunk after chunk.

``bench_scale`` saw each Dask worker grow from 90 to 98 MB over the 41^3 x 8 run (4,308
chunks) with distributed's default settings. This benchmark separates the experiment from
the executor:

1. **In one process**: the paper's chunk runner (:func:`symhyd.experiment.chunks.run_chunk`
   on the cylinder's card, the compiled path the workers run) on ``--chunks`` chunks of
   ``--points`` seeded paper-box points; the resident memory after warm-up and every
   tenth of the run.
2. **On a Dask LocalCluster** of one worker process: the same chunks submitted as tasks,
   once with distributed's default settings and once with ``bench_scale``'s
   ``BATCH_DASK_CONFIG`` (the statistical profiler off, the in-memory logs at 10
   entries); the worker's RSS the same way.

The last lines are ``rss_growth_batch_over_dask_default=<x>`` (the Dask worker's growth
with the batch settings over that with the defaults) and
``rss_growth_in_process_over_dask_default=<x>``: the in-process growth over the Dask
worker's, both in MB from the first tenth to the end (0 would mean the experiment itself
holds nothing; the Dask worker's growth is then the executor's).

Run: ``python benchmarks/bench_worker_memory.py [--chunks 600] [--points 64]``.
"""

from __future__ import annotations

import argparse
import os
import platform

import numpy as np
from bench_scale import BATCH_DASK_CONFIG


def _rss_mb(pid: int | None = None) -> float:
    with open(f"/proc/{pid or 'self'}/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def _tasks(rng, n: int) -> list[tuple]:
    D = rng.uniform(0.0006, 11.2, n)
    A = rng.uniform(0.5, 1.0, n)
    P = rng.uniform(1.4e-5, 0.07, n)
    f = rng.choice([0.02, 0.1, 0.3, 0.5, 10.0], n)
    return [(i, D[i], A[i], P[i], f[i]) for i in range(n)]


def _run_chunk(tasks):
    from symhyd.experiment.chunks import run_chunk
    from symhyd.paper.experiment.point import run_point
    from symhyd.paper.experiment.settings import SweepSettings
    from symhyd.paper.experiment.sweep import _chunk_source

    return len(run_chunk(_chunk_source(run_point), SweepSettings().point_kwargs(), tasks).flat)


def _worker_rss() -> float:
    return _rss_mb()


def in_process(chunks: int, points: int, seed: int) -> list[float]:
    rng = np.random.default_rng(seed)
    _run_chunk(_tasks(rng, 8))  # warm-up: the library and the card's pieces
    out = [_rss_mb()]
    for k in range(1, chunks + 1):
        _run_chunk(_tasks(rng, points))
        if k % max(1, chunks // 10) == 0:
            out.append(_rss_mb())
    return out


def on_dask(chunks: int, points: int, seed: int, config: dict) -> list[float]:
    import dask
    from distributed import Client, LocalCluster

    rng = np.random.default_rng(seed)
    with (
        dask.config.set(config),
        LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=40,
        ) as cluster,
        Client(cluster, set_as_default=False) as client,
    ):
        client.submit(_run_chunk, _tasks(rng, 8), pure=False).result()
        out = [next(iter(client.run(_worker_rss).values()))]
        for k in range(1, chunks + 1):
            client.submit(_run_chunk, _tasks(rng, points), pure=False).result()
            if k % max(1, chunks // 10) == 0:
                out.append(next(iter(client.run(_worker_rss).values())))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--chunks", type=int, default=600, help="chunks per run (default 600)")
    ap.add_argument("--points", type=int, default=64, help="points per chunk (default 64)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    cpu = next(
        (ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if "model name" in ln),
        platform.processor(),
    )
    print(f"# {cpu}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    print(f"# {a.chunks} chunks of {a.points} points (seed {a.seed}); RSS [MB] every tenth")
    rows = {
        "in process": in_process(a.chunks, a.points, a.seed),
        "Dask worker, default logs": on_dask(a.chunks, a.points, a.seed, {}),
        "Dask worker, BATCH_DASK_CONFIG": on_dask(a.chunks, a.points, a.seed, BATCH_DASK_CONFIG),
    }
    growth = {}
    for name, rss in rows.items():
        growth[name] = rss[-1] - rss[1]
        print(
            f"{name:34s} "
            + " ".join(f"{v:6.1f}" for v in rss)
            + f"  growth after the first tenth {growth[name]:+.1f} MB"
        )
    ratio = (
        growth["in process"] / growth["Dask worker, default logs"]
        if growth["Dask worker, default logs"]
        else float("nan")
    )
    default = growth["Dask worker, default logs"]
    batch = growth["Dask worker, BATCH_DASK_CONFIG"] / default if default else float("nan")
    print(f"rss_growth_batch_over_dask_default={batch:.3f}")
    print(f"rss_growth_in_process_over_dask_default={ratio:.3f}")


if __name__ == "__main__":
    main()
