"""``symhyd sweep``: the experiment over a D*A*P* grid and test frequencies (Section IV)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from symhyd.commands.model_option import add_model_option
from symhyd.models import DEFAULT

DESCRIPTION = """\
Run the paper's experiment (test initial state X_s^-1 x(0), input A_u* sin(2 pi f* t*),
test period 5/f*) at every point of a D*A*P* grid and every test frequency f*, and
write the numerical existence, escape times and FIT of the linearized model to NetCDF.

The default grid is the paper's: D* = 0.0006 + 1.12k, A* = 0.5 + 0.05k,
P* = 1.4e-5 + 0.007k (k = 0..10) at f* in {0.001, 0.002, 0.003, 0.02, 0.1, 0.3, 0.5, 10}
(10,648 simulations). Axes take START:STOP:NUM (NUM values, ends included), a comma list
or one value.

Finished chunks are checkpointed next to --out (in <out>.partial/); the sweep is safe
to kill, and rerunning the same command computes only what is missing.

With --model FILE.py:NAME (a model of your own) the axes are the groups of the model's
scaling (--axis G=LO:HI:N[:log], G the parameter, e.g. c, or its group, c*), the other
groups held (--group G=V, default: the card's nominal values), and --freq is required.

examples:
  symhyd sweep --grid small --out s.nc
  symhyd sweep --model msd.py:msd --axis zeta=0.02:1:25:log --freq 0.1 0.16 --out m.nc
  symhyd sweep --astar 0.9:1:3 --freq 0.02 0.3 --out a.nc
  symhyd sweep --representation both --out results.nc      # + Table I
  symhyd sweep --scheduler tcp://host:8786 --dstar 0.0006:11.2006:41 --astar 0.5:1:41 \\
               --pstar 1.4e-5:0.070014:41 --out dense.nc
"""


def add_parser(subparsers) -> argparse.ArgumentParser:
    # Light modules: the defaults live there.
    from symhyd.cli_options import OPTIONS
    from symhyd.experiment.executors import DASK_WORKER_TIMEOUT
    from symhyd.paper.experiment.settings import SweepSettings as S

    p = subparsers.add_parser(
        "sweep",
        help="run the experiment over a D*A*P* grid (Figure 3 data, Table I)",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    o = OPTIONS["sweep"]
    g = p.add_argument_group("grid")
    g.add_argument(
        "--grid",
        choices=("paper", "small"),
        default="paper",
        help="base grid: the paper's 11x11x11, or 3x3x3 over the same ranges (default: paper)",
    )
    g.add_argument(
        "--dstar",
        type=o["--dstar"],
        metavar="SPEC",
        help="D* axis (D* > 0), e.g. 0.0006:11.2006:11",
    )
    g.add_argument(
        "--astar", type=o["--astar"], metavar="SPEC", help="A* axis (0 < A* <= 1), e.g. 0.5:1:11"
    )
    g.add_argument(
        "--pstar",
        type=o["--pstar"],
        metavar="SPEC",
        help="P* axis (P* > 0), e.g. 1.4e-5:0.070014:11",
    )
    g.add_argument(
        "--freq",
        type=o["--freq"],
        nargs="+",
        metavar="F",
        help="test frequencies f* > 0 (numbers, comma lists or ranges); default the paper's 8",
    )
    e = p.add_argument_group("experiment")
    e.add_argument(
        "--representation",
        choices=("nondimensional", "original", "both"),
        default="nondimensional",
        help="simulate (3)(4) at theta_special, (1)(2) at a physical theta with Figure 2's "
        "(M, A+, L, b, C), or both and write Table I (default: nondimensional)",
    )
    e.add_argument(
        "--amplitude",
        type=o["--amplitude"],
        default=None,
        help=f"input amplitude A_u* (default: the model card's; the paper's {S.amplitude:g})",
    )
    e.add_argument(
        "--periods",
        type=o["--periods"],
        default=S.periods,
        help=f"test period in input periods, T_u* = N/f* (default {S.periods:g})",
    )
    e.add_argument(
        "--rtol", type=o["--rtol"], help="integrator relative tolerance (default: the experiment's)"
    )
    e.add_argument(
        "--atol", type=o["--atol"], help="integrator absolute tolerance (default: the experiment's)"
    )
    e.add_argument(
        "--boundary",
        choices=("closed", "open", "paper"),
        default=S.boundary,
        help=f"boundary convention of Omega (READING-NOTES section 3; default {S.boundary})",
    )
    e.add_argument(
        "--backend",
        choices=("casadi", "generated"),
        help="simulator backend passed to the experiment, e.g. casadi or generated "
        "(default: the experiment's)",
    )
    e.add_argument(
        "--method",
        choices=("rosenbrock", "cvodes"),
        help="integration method: the compiled Rosenbrock method (default) or casadi's CVODES",
    )
    v = p.add_argument_group("other models (symhyd models, or FILE.py:NAME)")
    add_model_option(v)
    v.add_argument(
        "--axis",
        action="append",
        metavar="NAME=SPEC",
        help="sweep a group of --model, e.g. K*=0:5:11 (START:STOP:NUM), c=0.01:1:9:log or "
        "K*=0,0.5,5; repeatable",
    )
    v.add_argument(
        "--group",
        type=o["--group"],
        metavar="NAME=VALUE,...",
        help="hold groups at these values (others at their defaults)",
    )
    r = p.add_argument_group("execution")
    r.add_argument(
        "--out",
        type=o["--out"],
        default="results.nc",
        help="NetCDF output (default results.nc); a trailing / (a folder) is refused",
    )
    r.add_argument(
        "--force",
        action="store_true",
        help="with --no-resume: replace an existing --out that is not a NetCDF file",
    )
    r.add_argument(
        "--workers", type=o["--workers"], help="local worker processes (default: all cores)"
    )
    r.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="Dask distributed scheduler to send the work to, e.g. tcp://host:8786",
    )
    r.add_argument(
        "--worker-timeout",
        type=o["--worker-timeout"],
        default=DASK_WORKER_TIMEOUT,
        metavar="SECONDS",
        help="with --scheduler: give up when no Dask worker is connected for this long; "
        f"finished chunks stay checkpointed (default {DASK_WORKER_TIMEOUT:g})",
    )
    r.add_argument(
        "--chunk-size", type=o["--chunk-size"], help="simulations per task (default: automatic)"
    )
    r.add_argument(
        "--resume",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="reuse finished points of --out and its checkpoint (default: --resume)",
    )
    r.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=run)
    return p


def original_path(out: Path) -> Path:
    """Where ``--representation both`` writes the original-representation results."""
    return out.with_name(f"{out.stem}-original{out.suffix or '.nc'}")


def table_one_stem(out: Path) -> Path:
    """Stem (without suffix) of the Table I files written next to ``out``."""
    return out.with_name(f"{out.stem}-table1")


def _check_local_nondimensional(args, what: str, generic: bool = False) -> None:
    """The variants' sweep runs on local workers in the nondimensional groups only; a user
    model's (``generic``) also on Dask and in the original representation, not Table I."""
    from symhyd.errors import ParameterError

    if args.scheduler and not generic:
        raise ParameterError(
            f"--scheduler is not available with {what}: its sweep runs on local workers (--workers)"
        )
    allowed = ("nondimensional", "original") if generic else ("nondimensional",)
    if args.representation not in allowed:
        raise ParameterError(
            f"--representation {args.representation} is not available with {what}: it runs "
            f"one representation (allowed: {', '.join(allowed)})"
        )


def _run_card_sweep(args, runner, *positional, **keywords):
    """``runner(*positional, **keywords)`` with the command line's common options, a progress
    bar, and the resume hint on an interruption (the variants' and a user model's sweeps)."""
    from symhyd.experiment.driver import _progress
    from symhyd.experiment.store import checkpoint_dir

    bar = None

    def progress(done, total):
        nonlocal bar
        if bar is None:
            bar = _progress(total, 0, not args.no_progress, f"sweep {args.model or 'cylinder'}")
        bar.update(done - bar.n)

    try:
        return runner(
            *positional,
            **keywords,
            out=args.out,
            workers=args.workers if args.workers is not None else (os.cpu_count() or 1),
            resume=args.resume,
            chunk_size=args.chunk_size,
            progress=progress,
            amplitude=args.amplitude,
            periods=args.periods,
            rtol=args.rtol,
            atol=args.atol,
            boundary="open" if args.boundary == "paper" else (args.boundary or "closed"),
            **({} if args.method is None else {"method": args.method}),
        )
    except KeyboardInterrupt:
        print(
            f"finished points are kept in {checkpoint_dir(args.out)}; "
            "rerun the same command to resume",
            file=sys.stderr,
        )
        raise
    finally:
        if bar is not None:
            bar.close()


def _run_variant(args, grid) -> int:
    # A library variant (issue 10): run_variant_point at every point through
    # symhyd.paper.experiment.variant_sweep (local workers, checkpoints, resume; no Dask and no
    # Table I on this path: the variants run in the nondimensional groups only).
    from symhyd.paper.experiment.variant_sweep import run_variant_sweep
    from symhyd.paper.experiment.variants import parse_group_axis, parse_groups

    _check_local_nondimensional(args, "--model/--axis/--group")
    axes = dict(parse_group_axis(a) for a in args.axis or ())
    coords = grid.coords()
    sw = _run_card_sweep(
        args,
        run_variant_sweep,
        args.model or "cylinder",
        *(coords[a] for a in ("Dstar", "Astar", "Pstar", "freq")),
        group_axes=axes,
        groups=parse_groups(args.group),
    )
    print(
        f"{sw.model}: computed {sw.computed}, reused {sw.reused}, {sw.elapsed_s:.1f} s wall "
        f"({sw.executor}); existence at {int(sw.exists.sum())}/{sw.exists.size} points "
        f"(held {sw.held}); {'wrote' if sw.computed else 'already in'} {args.out}"
    )
    return 0


def _run_generic(args) -> int:
    # A model of the user's (FILE.py:NAME): the experiment over its card's groups
    # (symhyd.experiment.generic_sweep; local workers or Dask, checkpoints, resume).
    from symhyd.commands.model_option import group_values
    from symhyd.errors import ParameterError
    from symhyd.experiment.generic_sweep import parse_axis, run_generic_sweep
    from symhyd.experiment.grid import parse_axis as parse_range
    from symhyd.experiment.grid import parse_frequencies

    _check_local_nondimensional(args, "--model FILE.py:NAME", generic=True)
    if not args.freq:
        raise ParameterError("--freq: give the test frequencies f* > 0 of --model's experiment")
    axes = {}
    for name, spec in (("D*", args.dstar), ("A*", args.astar), ("P*", args.pstar)):
        if spec is not None:  # the paper's axis options, for a model with these groups
            axes[name] = list(parse_range(name.replace("*", "star"), spec))
    axes.update(parse_axis(a) for a in args.axis or ())
    axes["freq"] = list(parse_frequencies(args.freq))
    held = group_values(args.group)
    extra = {}
    if args.scheduler:
        extra = {"scheduler": args.scheduler, "worker_timeout": args.worker_timeout}
    if args.representation == "original":
        # at the card's nominal θ's unity parameters (its error names them if it has none)
        extra["representation"] = "original"
    sw = _run_card_sweep(args, run_generic_sweep, args.model, axes, held, **extra)
    held_txt = ", ".join(f"{sw.label(k)}={v:g}" for k, v in sw.held.items()) or "none"
    print(
        f"{sw.model}: axes {', '.join(sw.label(a) for a in sw.axes)}; computed {sw.computed}, "
        f"reused {sw.reused}, {sw.elapsed_s:.1f} s wall ({sw.executor}); existence at "
        f"{int(sw.exists.sum())}/{sw.exists.size} points (held {held_txt}); "
        f"{'wrote' if sw.computed else 'already in'} {args.out}"
    )
    return 0


def check_grid_size(args) -> None:
    """Refuse a grid above :data:`symhyd.limits.MAX_SWEEP_POINTS` from the specs alone."""
    from symhyd.cli_options import spec_count
    from symhyd.limits import BYTES_PER_SWEEP_POINT, MAX_SWEEP_POINTS, check_samples

    base = 3 if args.grid == "small" else 11
    n = 1
    for spec in (args.dstar, args.astar, args.pstar):
        n *= base if spec is None else spec_count(spec)
    n *= 8 if not args.freq else sum(spec_count(s) for s in args.freq)
    check_samples(
        n,
        limit=MAX_SWEEP_POINTS,
        bytes_each=BYTES_PER_SWEEP_POINT,
        what="the sweep grid (D* x A* x P* x f*)",
        options="--dstar / --astar / --pstar / --freq",
        unit="points",
    )


def run(args) -> int:
    """Run the command; a failed run leaves no new folder of --out behind."""
    from pathlib import Path

    from symhyd.paths import output_folder

    with output_folder(Path(str(args.out).rstrip("/") or ".").parent, "--out"):
        return _run(args)


def _run(args) -> int:
    from symhyd.experiment.grid import make_grid
    from symhyd.models.card import is_file_spec
    from symhyd.paths import output_file

    # The output is checked before any work, on every path.
    args.out = output_file(args.out, "--out", "netcdf", force=args.force, example="results.nc")
    if args.model is not None and is_file_spec(args.model):
        return _run_generic(args)
    from symhyd.paper.experiment.sweep import (
        SweepSettings,
        check_sweep_inputs,
        checkpoint_dir,
        compare_representations,
        format_table_one,
        recheck_mismatches,
        run_sweep,
        table_one,
        write_table_one,
    )

    # The grid's size is checked before any axis is built.
    check_grid_size(args)
    from symhyd.validation import about

    with about("--dstar/--astar/--pstar/--freq"):
        grid = make_grid(
            args.grid, Dstar=args.dstar, Astar=args.astar, Pstar=args.pstar, freq=args.freq
        )
    if args.model not in (None, DEFAULT) or args.axis or args.group:
        return _run_variant(args, grid)
    reps = (
        ("nondimensional", "original") if args.representation == "both" else (args.representation,)
    )
    runs = {}  # representation -> (settings, output file), all checked before any work
    for rep in reps:
        settings = SweepSettings(
            representation=rep,
            amplitude=SweepSettings.amplitude if args.amplitude is None else args.amplitude,
            periods=args.periods,
            rtol=args.rtol,
            atol=args.atol,
            boundary=args.boundary,
            backend=args.backend,
            method=args.method,
        )
        out = original_path(args.out) if (rep == "original" and len(reps) == 2) else args.out
        runs[rep] = (settings, out)
        check_sweep_inputs(
            grid,
            settings,
            out=out,
            workers=args.workers,
            scheduler=args.scheduler,
            chunk_size=args.chunk_size,
            worker_timeout=args.worker_timeout,
        )
    print(grid.describe())
    results = {}
    for rep, (settings, out) in runs.items():
        try:
            ds = run_sweep(
                grid,
                settings,
                out=out,
                workers=args.workers,
                scheduler=args.scheduler,
                resume=args.resume,
                chunk_size=args.chunk_size,
                progress=not args.no_progress,
                worker_timeout=args.worker_timeout,
            )
        except KeyboardInterrupt:
            print(
                f"finished points are kept in {checkpoint_dir(out)}; "
                "rerun the same command to resume",
                file=sys.stderr,
            )
            raise
        results[rep] = ds
        n_exist = int(ds["exists"].sum())
        print(
            f"{rep}: computed {ds.attrs['computed']}, reused {ds.attrs['reused']}, "
            f"{ds.attrs['elapsed_s']:.1f} s wall ({ds.attrs['executor']}); "
            f"existence at {n_exist}/{grid.size}; wrote {out}"
        )
        for f in ds["freq"].values:
            frac = float(ds["exists"].sel(freq=f).mean())
            print(f"  f* = {f:<6g} existence {100 * frac:5.1f} %")
    if len(reps) == 2:
        cmp = compare_representations(results["nondimensional"], results["original"])
        extra = {"comparison": cmp}
        if not cmp["ok"]:
            # Differences beyond 1e-3 are rerun at 100x tighter tolerances: integration
            # error shrinks, a real difference of the models would not.
            extra["recheck"] = recheck_mismatches(
                results["nondimensional"], results["original"], settings, fit_tol=cmp["fit_tol"]
            )
        rows = table_one(results["nondimensional"], results["original"])
        js, md = write_table_one(rows, table_one_stem(args.out), extra=extra)
        print(f"\nTable I (sum of per-point {rows[0]['time']}):")
        print(format_table_one(rows))
        print(
            f"\noriginal vs nondimensional: {'equal' if cmp['ok'] else 'different'} (existence "
            f"mismatches {cmp['exists_mismatches']}, max |dFIT| "
            + ", ".join(f"{k} {v:.2e}" for k, v in cmp["max_fit_diff"].items())
            + ")"
        )
        re = extra.get("recheck")
        if re is not None:
            print(
                f"recheck of {re['points']} of {re['total_mismatched']} differing points at "
                f"rtol={re['rtol']:g}, atol={re['atol']:g}: {'equal' if re['ok'] else 'DIFFERENT'} "
                f"(existence mismatches {re['exists_mismatches']}, max |dFIT| "
                + ", ".join(f"{k} {v:.2e}" for k, v in re["max_fit_diff"].items())
                + ")"
            )
        print(f"wrote {js} and {md}")
        if not (cmp["ok"] or extra["recheck"]["ok"]):
            return 1
    return 0
