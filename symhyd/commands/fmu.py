"""``symhyd fmu``: export a model as an FMU (FMI 2.0/3.0, Model Exchange and/or Co-Simulation)."""

from __future__ import annotations

import argparse
import json

from symhyd.commands.model_option import add_model_option
from symhyd.models import DEFAULT

DESCRIPTION = """\
Write an FMU of the model (FMI 2.0 or 3.0, Model Exchange and/or Co-Simulation):
modelDescription.xml (every parameter under its own name with its SI unit and the card's
nominal value as start value, states and derivatives, one Real input per model input, the
faces of Omega as event indicators, the declared outputs and escaped, escape_face,
escape_time), the C sources and a binary compiled for this platform with the system C
compiler ($CC or cc). A parameter without a nominal value must be given with --theta (the
export stops and names it). Co-Simulation carries symhyd's compiled Rosenbrock integrator
and stops at the escape from Omega (doStep returns fmi2Discard, fmi2Terminated = true).
Each input is the FMU input plus a built-in test sine (<input>_amplitude,
<input>_frequency, <input>_phase; amplitude 0 by default), so the paper's experiments run
without an input signal from the importer. A model without inputs exports too.
"""


def add_parser(sub) -> None:
    from symhyd.cli_options import OPTIONS
    from symhyd.codegen.fmu.description import KINDS
    from symhyd.codegen.fmu.layout import REPRESENTATIONS

    o = OPTIONS["fmu"]

    p = sub.add_parser(
        "fmu",
        help="export the model as an FMU (FMI 2.0/3.0 ME and/or CS) with units and escape events",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_model_option(
        p, default=DEFAULT, what="parameters without a nominal value must be given by --theta"
    )
    p.add_argument("--fmi", type=int, default=2, choices=(2, 3), help="FMI version (default 2)")
    p.add_argument("--kind", default="both", choices=KINDS, help="interfaces (default both)")
    p.add_argument(
        "--representation",
        default="original",
        choices=REPRESENTATIONS,
        help="SI parameters, or the structure-preserving groups of the model's unity set "
        "(the cylinder: D*, A*, P*) (default original)",
    )
    p.add_argument(
        "--theta",
        type=o["--theta"],
        default=None,
        metavar="THETA",
        help="parameter start values with units, e.g. 'L=75 mm,b=5300 bar' (the others keep "
        "the card's nominal values: Figure 2 for the cylinder), or one SI number per parameter "
        "in order; required for a parameter without a nominal value",
    )
    p.add_argument("--out", type=o["--out"], required=True, metavar="FILE.fmu", help="FMU to write")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace an existing --out that is not an FMU (a NetCDF file, notes, ...)",
    )
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run the command; a failed run leaves no new folder of --out behind."""
    from pathlib import Path

    from symhyd.paths import output_folder

    with output_folder(Path(str(args.out).rstrip("/") or ".").parent, "--out"):
        return _run(args)


def _run(args) -> int:
    from symhyd.codegen.fmu import build_fmu
    from symhyd.paths import output_file

    out = output_file(args.out, "--out", "fmu", force=args.force, example="model.fmu")
    # The model parses and checks the text (its parameter names and units).
    theta = args.theta or None
    part = out.with_name(out.name + ".part")  # build_fmu's temporary file
    from symhyd.validation import about

    try:
        with about("--theta"):
            b = build_fmu(
                out,
                args.model,
                fmi=args.fmi,
                kind=args.kind,
                representation=args.representation,
                theta=theta,
            )
    finally:
        # Nothing half-written stays behind (a failed build, SIGTERM).
        if part.exists():
            part.unlink()
    summary = {
        "path": str(b.path),
        "fmi_version": f"{b.fmi_version}.0",
        "kind": b.kind,
        "model_identifier": b.model_identifier,
        "guid": b.guid,
        "platform": b.platform,
        "representation": args.representation,
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"wrote {b.path} (FMI {b.fmi_version}.0, {b.kind}, binaries/{b.platform})")
    return 0
