"""The figures of a sweep as jobs, drawn in this process or in worker processes.

:func:`figure_jobs` splits the figures of :func:`symhyd.report.figures.write_figures`
into a few jobs (Figure 3's overview, its per-frequency 3-D views, the flat planes,
Figures 4 and 5, the HTML view); :func:`run_job` draws one. :class:`BackgroundFigures`
runs them on a small process pool while ``symhyd reproduce`` goes on with the findings,
Table I and the design section (the figure step was ~60 s of CPU in one process). The
files and their names are the same either way.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from symhyd.errors import ParameterError

__all__ = [
    "BackgroundFigures",
    "FigureJob",
    "expected_paths",
    "figure_jobs",
    "run_job",
    "write_figures",
]

#: File formats per job kind: Figure 3's per-plane maps are PNG only (44 panels make a
#: slow PDF, and Figure 3 itself has both).
_FORMATS = {
    "figure3": ("png", "pdf"),
    "figure3_f": ("png", "pdf"),
    "planes": ("png",),
    "figure4": ("png", "pdf"),
    "figure5": ("png", "pdf"),
    "interactive": ("html",),
}


@dataclass(frozen=True)
class FigureJob:
    """One unit of drawing.

    Attributes
    ----------
    kind : str
        One of ``figure3`` (overview), ``figure3_f`` (one 3-D view per f*), ``planes``
        (every P* plane flat, per f*), ``figure4``, ``figure5``, ``interactive``.
    freqs : tuple of float
        The test frequencies f* of a per-frequency kind (empty otherwise).
    """

    kind: str
    freqs: tuple[float, ...] = ()

    def names(self) -> list[str]:
        """The keys of :func:`~symhyd.report.figures.write_figures`' result this job writes."""
        if self.kind == "figure3_f":
            return [f"figure3_f{f:g}" for f in self.freqs]
        if self.kind == "planes":
            return [f"figure3_planes_f{f:g}" for f in self.freqs]
        if self.kind == "interactive":
            return ["figure3_interactive"]
        return [self.kind]


def figure_jobs(
    freqs: Sequence[float], *, time_responses: bool = True, interactive: bool = True
) -> list[FigureJob]:
    """The jobs for a sweep at ``freqs``, the longest first (a pool then balances them)."""
    freqs = tuple(float(f) for f in freqs)
    half = (len(freqs) + 1) // 2
    jobs = [FigureJob("figure3")]
    if time_responses:
        jobs += [FigureJob("figure4"), FigureJob("figure5")]
    jobs += [FigureJob("figure3_f", freqs[:half]), FigureJob("planes", freqs)]
    if freqs[half:]:
        jobs.append(FigureJob("figure3_f", freqs[half:]))
    if interactive:
        jobs.append(FigureJob("interactive"))
    return jobs


def expected_paths(job: FigureJob, out_dir: str | os.PathLike) -> dict[str, list[Path]]:
    """Name -> the files ``job`` writes into ``out_dir`` (known before it runs)."""
    out_dir = Path(out_dir)
    ext = "html" if job.kind == "interactive" else None
    return {
        n: [out_dir / f"{n}.{e}" for e in ([ext] if ext else _FORMATS[job.kind])]
        for n in job.names()
    }


def run_job(
    job: FigureJob, ds, out_dir: str | os.PathLike, *, responses=None, dpi: int = 110, log=print
) -> dict[str, list[Path]]:
    """Draw ``job`` into ``out_dir``; returns name -> written paths.

    ``responses`` (:func:`~symhyd.report.figures.case_responses`) feed Figures 4 and 5.
    The HTML view is skipped with a message in ``log`` if plotly is missing.
    """
    from symhyd.plotting import save_figure
    from symhyd.report import figures as F

    out_dir = Path(out_dir)
    fmt = _FORMATS[job.kind]
    if job.kind == "figure3":
        return {"figure3": save_figure(F.figure3(ds), out_dir, "figure3", dpi=min(dpi, 90))}
    if job.kind == "figure3_f":
        return F.save_frequency_views(ds, out_dir, job.freqs, dpi=dpi, formats=fmt)
    if job.kind == "planes":
        from symhyd.report.planes import save_planes

        written = save_planes(ds, out_dir, job.freqs, dpi=dpi)
        return {f"figure3_planes_f{f:g}": p for f, p in written.items()}
    if job.kind in ("figure4", "figure5"):
        fig = F.figure_time_responses(responses, linearized=job.kind == "figure5")
        return {job.kind: save_figure(fig, out_dir, job.kind, dpi=dpi, formats=fmt)}
    from symhyd.report.interactive import PlotlyMissing, interactive_figure3

    try:
        return {
            "figure3_interactive": [interactive_figure3(ds, out_dir / "figure3_interactive.html")]
        }
    except PlotlyMissing as exc:
        log(f"skipped the interactive view: {exc}")
        return {}


def _worker_init() -> None:
    import signal

    # Ctrl-C goes to the parent, which ends the workers (they would finish their job first).
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_in_worker(job, ds, out_dir, responses, dpi) -> tuple[dict, list[str]]:
    messages: list[str] = []
    return run_job(job, ds, out_dir, responses=responses, dpi=dpi, log=messages.append), messages


class BackgroundFigures:
    """Draw :func:`figure_jobs` on a process pool; :meth:`result` waits for the files.

    Use it as a context manager: leaving the block early (an error, Ctrl-C) ends the
    workers at once, so no process outlives the command.

    Parameters
    ----------
    ds : xarray.Dataset
        The sweep (sent to the workers once per job; a few MB).
    out_dir : path
        Where the files go.
    responses : dict, optional
        :func:`~symhyd.report.figures.case_responses` for Figures 4 and 5 (none without).
    dpi : int
        Resolution of the PNG files.
    workers : int, optional
        Worker processes (default: the cores, at most the number of jobs).
    interactive : bool
        Also write the HTML view.
    log : callable
        Messages of the workers (a missing plotly), when :meth:`result` is called.
    """

    def __init__(
        self,
        ds,
        out_dir: str | os.PathLike,
        *,
        responses: dict | None = None,
        dpi: int = 110,
        workers: int | None = None,
        interactive: bool = True,
        log: Callable = print,
    ):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        self.out_dir = Path(out_dir)
        self.log = log
        freqs = [float(f) for f in ds["freq"].values]
        self.jobs = figure_jobs(
            freqs, time_responses=responses is not None, interactive=interactive
        )
        n = max(1, min(workers or os.cpu_count() or 1, len(self.jobs)))
        try:
            # Forked from a clean server (numpy already imported), not from this process.
            ctx = mp.get_context("forkserver")
        except ValueError:  # pragma: no cover - platforms without forkserver
            ctx = mp.get_context("spawn")
        self._pool = ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_worker_init)
        ds = ds.load()
        self._futures = [
            self._pool.submit(
                _run_in_worker,
                job,
                ds,
                self.out_dir,
                responses if job.kind in ("figure4", "figure5") else None,
                dpi,
            )
            for job in self.jobs
        ]

    def expected(self) -> dict[str, list[Path]]:
        """Name -> the files the jobs will write (for links written before they finish)."""
        out: dict[str, list[Path]] = {}
        for job in self.jobs:
            out.update(expected_paths(job, self.out_dir))
        return out

    def done(self) -> bool:
        """True when every job has finished."""
        return all(f.done() for f in self._futures)

    def result(self) -> dict[str, list[Path]]:
        """Wait for every job; name -> written paths, in :func:`figure_jobs` order."""
        written: dict[str, list[Path]] = {}
        for fut in self._futures:
            paths, messages = fut.result()
            written.update(paths)
            for m in messages:
                self.log(m)
        self._pool.shutdown(wait=True)
        return written

    def close(self) -> None:
        """End the workers now (pending jobs are dropped)."""
        for fut in self._futures:
            fut.cancel()
        for proc in list((getattr(self._pool, "_processes", None) or {}).values()):
            with contextlib.suppress(Exception):
                proc.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> BackgroundFigures:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.close()
        else:
            self._pool.shutdown(wait=True)


def write_figures(
    ds,
    out_dir: str | os.PathLike,
    *,
    responses: dict | None = None,
    time_responses: bool = True,
    interactive: bool = True,
    dpi: int = 110,
    log=print,
    workers: int = 1,
) -> dict[str, list[Path]]:
    """Write Figures 3 (overview and one file per frequency), 4, 5 and the HTML view.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep dataset.
    out_dir : path
        Directory for ``figure3.{png,pdf}``, ``figure3_f<f*>.{png,pdf}``,
        ``figure3_planes_f<f*>.png`` (every P* plane flat), ``figure4.{png,pdf}``,
        ``figure5.{png,pdf}`` and ``figure3_interactive.html``.
    responses : dict, optional
        Precomputed :func:`case_responses`; computed at the dataset's frequencies if
        ``None`` and ``time_responses`` is true.
    time_responses : bool
        Draw Figures 4 and 5 (they simulate CASE-a..d).
    interactive : bool
        Write the HTML view (skipped with a message if plotly is missing).
    log : callable
        Where progress messages go.
    workers : int
        Processes that draw the figures (:class:`BackgroundFigures`; 1: this process).
        The files are the same either way.

    Returns
    -------
    dict
        Figure name -> written paths.
    """
    from symhyd.report.time_responses import case_responses

    if int(workers) < 1:
        raise ParameterError(f"workers = {workers!r} is out of range: allowed workers >= 1")

    if time_responses and responses is None:
        kw = {}
        for name, attr in (("amplitude", "amplitude_Au_star"), ("periods", "test_periods")):
            if attr in ds.attrs:
                kw[name] = float(ds.attrs[attr])
        responses = case_responses([float(f) for f in ds["freq"].values], **kw)
    if int(workers) > 1:
        with BackgroundFigures(
            ds,
            out_dir,
            responses=responses if time_responses else None,
            dpi=dpi,
            workers=int(workers),
            interactive=interactive,
            log=log,
        ) as bg:
            return bg.result()
    jobs = figure_jobs(ds["freq"].values, time_responses=time_responses, interactive=interactive)
    written: dict[str, list[Path]] = {}
    for job in jobs:
        written.update(run_job(job, ds, out_dir, responses=responses, dpi=dpi, log=log))
    return written
