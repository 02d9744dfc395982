"""``symhyd explore``: a local web app over the map, the experiment run at each click."""

from __future__ import annotations

import argparse

DESCRIPTION = """\
Open the (D*, A*, P*) map of a sweep file in the browser: existence and FIT as P* planes
and in 3-D (non-existence in its own colour, the escape face on hover). Click a point, or
type it, and the experiment runs there: the nominal and the linearized response of every
output with the faces of Omega, the escape time and face, the FITs; sliders for f* and
the input amplitude re-run it. "My cylinder" takes physical parameters with units
(L = 75 mm, b = 5300 bar), marks the cylinder on the map with Remark 2's perturbation
arrows and shows its responses in SI units. A target (force=80@0.02) outlines the nodes
that meet it, as symhyd design-region computes them.

A generic sweep file (symhyd sweep --model M --axis G=LO:HI:N ...), of a library model
or of your own FILE.py:NAME, opens on its own model: the map of existence or FIT over
its groups (one or two shown, sliders for f* and for the others, slicing the file's
grid), and a click runs the sweep's experiment there and shows every state's and
output's nominal and linearized response with the faces of Omega (JSON at /api/map and
/api/point).

Without RESULTS.nc the small 3x3x3 grid is computed on demand (progress on the page).
Listens on 127.0.0.1 (this machine only) unless --host says otherwise; reads only
RESULTS.nc.

examples:
  symhyd sweep --out results.nc && symhyd explore results.nc
  symhyd explore            # the small grid, computed on demand
  symhyd sweep --model my_model.py:duffing --axis c=0.02:2:9:log --freq 0.05 0.16 --out d.nc
  symhyd explore d.nc       # any model's sweep file: its groups, outputs and experiment
"""


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "explore",
        help="local web app: the map, the experiment live at each click, my cylinder, a target",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("results", nargs="?", default=None, metavar="RESULTS.nc", help="sweep file")
    p.add_argument(
        "--model",
        default=None,
        help="model (default: the paper's cylinder, or a generic sweep file's own model)",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8050, help="port (default 8050)")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    import sys

    def ready(url, seconds):
        print(f"symhyd explore: {url} (ready in {seconds:.1f} s; Ctrl-C stops)", flush=True)

    problem = _cannot_listen(args.host, args.port)
    if problem:
        print(f"symhyd explore: error: {problem}", file=sys.stderr)
        return 2
    serve = _server(args.results)
    try:
        serve(args.results, model=args.model, host=args.host, port=args.port, ready=ready)
    except OSError as exc:
        if getattr(exc, "errno", None) in (98, 48) or "in use" in str(exc):
            print(f"symhyd explore: error: --port {args.port} is in use", file=sys.stderr)
            return 2
        raise
    except SystemExit as exc:  # werkzeug exits when the port is taken
        print(f"symhyd explore: error: cannot listen on {args.host}:{args.port}", file=sys.stderr)
        return 2 if exc.code else 0
    return 0


def _server(results):
    """The explorer for ``results``: any model's sweep file opens in the generic explorer,
    anything else (no file, the paper's D*A*P* sweep) in the paper's."""
    from symhyd.explore.generic_view import is_generic_file

    if results is not None and is_generic_file(results):
        from symhyd.explore.generic_app import serve_generic

        return serve_generic
    from symhyd.paper.explore.app import serve

    return serve


def _cannot_listen(host: str, port: int) -> str:
    """Why ``host:port`` cannot be listened on, or ""; checked before the app is built.

    The web server would otherwise find out after the start-up and print the OS error on a
    line of its own before exiting.
    """
    import socket

    if not 0 < port < 65536:
        return f"--port must be in 1..65535, got {port}"
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (OSError, UnicodeError) as exc:
        return f"--host {host!r} is not an address of this machine ({exc})"
    family, _, _, _, address = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(address)
        except OSError as exc:
            if exc.errno in (98, 48):
                return f"--port {port} is in use"
            return f"cannot listen on --host {host} --port {port}: {exc.strerror or exc}"
    return ""
