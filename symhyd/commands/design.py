"""``symhyd design``: Remark 3's scaling design (Steps 1-3, Figure 6)."""

from __future__ import annotations

import argparse

DESCRIPTION = """\
Remark 3 as a design workflow. Given (D, A+, b), find (M, L, A-, C, P) and the gain F
of u = -F s so that the piston does not undershoot under a step force.

Step 1  maps the constraints (L/2 >= 2.5 m, A- <= 0.0016 m^2, P <= 21e6 Pa by default)
        into bounds on (D*, A*, P*), runs a direct search on an (n+1)^3 grid of the
        free-response norm overshoot, and refines it with IPOPT (casadi nlpsol,
        CVODES sensitivities) from several starts.
Step 2  computes F*_max(D*, A*, P*), converts F <-> F*, and simulates the nominal and the
        linearized loop against the step force for each gain (undershoot, Omega check).
Step 3  scales to a small mass keeping (D*, A*, P*), F* and f*_d, and checks that both
        scales coincide in nondimensional coordinates (Theorem 1 in closed loop).

examples:
  symhyd design --quick
  symhyd design --json --out design-out
  symhyd design --A-minus-max 0.0008          # infeasible: names the binding constraint
  symhyd design --step2-design optimum --mass 50 --gains 0.01 0.02
"""


def add_parser(subparsers) -> argparse.ArgumentParser:
    # The defaults live in the settings dataclasses (a light module: no sympy, no casadi).
    from symhyd.cli_options import OPTIONS
    from symhyd.paper.design.settings import AGGREGATES, EXISTENCE_MODES, READINGS, REFERENCES
    from symhyd.paper.design.settings import DesignProblem as DP
    from symhyd.paper.design.settings import DesignSettings as DS
    from symhyd.paper.design.settings import ObjectiveSettings as OS

    od = OPTIONS["design"]
    p = subparsers.add_parser(
        "design",
        help="Remark 3 scaling design: D*A*P* search, zero-undershoot gain, similarity, Figure 6",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    g = p.add_argument_group("problem (defaults: the paper's)")
    g.add_argument("--D", type=od["--D"], default=DP.D, help=f"given damping D [N s/m] ({DP.D:g})")
    g.add_argument(
        "--A-plus",
        type=od["--A-plus"],
        default=DP.A_plus,
        help=f"given cap area A+ [m^2] ({DP.A_plus:g})",
    )
    g.add_argument(
        "--b", type=od["--b"], default=DP.b, help=f"given bulk modulus b [Pa] ({DP.b:g})"
    )
    for name, unit, field in (
        ("M", "kg", "M"),
        ("L", "m", "L"),
        ("A-minus", "m^2", "A_minus"),
        ("C", "sqrt(m^5/kg)", "C"),
        ("P", "Pa", "P"),
    ):
        lo, hi = getattr(DP, f"{field}_min"), getattr(DP, f"{field}_max")
        g.add_argument(
            f"--{name}-min",
            type=od[f"--{name}-min"],
            default=lo,
            help=f"lower bound [{unit}] (default {lo})",
        )
        g.add_argument(
            f"--{name}-max",
            type=od[f"--{name}-max"],
            default=hi,
            help=f"upper bound [{unit}] (default {hi})",
        )
    g.add_argument(
        "--disturbance",
        type=od["--disturbance"],
        default=DP.disturbance,
        help=f"step force on the piston [N] (default {DP.disturbance:g})",
    )
    g.add_argument(
        "--no-holding",
        action="store_true",
        help="drop the constraint that the cylinder holds the disturbance at rest in Omega",
    )
    g.add_argument(
        "--dstar-range",
        nargs=2,
        type=od["--dstar-range"],
        metavar=("LO", "HI"),
        default=DP.search_Dstar,
        help="search range of D* (the constraints leave D* unbounded; default "
        f"{DP.search_Dstar[0]:g} {DP.search_Dstar[1]:g})",
    )
    o = p.add_argument_group("Step 1 objective")
    o.add_argument(
        "--grid-n",
        type=od["--grid-n"],
        default=None,
        help=f"grid intervals per axis (default {DS.grid_n}, the paper's; --quick: "
        f"{DS.quick().grid_n})",
    )
    o.add_argument(
        "--starts",
        type=od["--starts"],
        default=DS.n_starts,
        help=f"random NLP starts besides the grid optimum (default {DS.n_starts})",
    )
    o.add_argument(
        "--initial-states",
        type=od["--initial-states"],
        default=None,
        help=f"random free-response starts K (default {OS.n_initial_states}; --quick: "
        f"{DS.quick().objective.n_initial_states})",
    )
    o.add_argument(
        "--seed",
        type=od["--seed"],
        default=OS.seed,
        help=f"seed of the random initial states ({OS.seed})",
    )
    o.add_argument(
        "--reference",
        choices=REFERENCES,
        default=OS.reference,
        help="measure the overshoot from the free response's rest point or from 0",
    )
    o.add_argument(
        "--aggregate", choices=AGGREGATES, default=OS.aggregate, help="combine the starts"
    )
    o.add_argument(
        "--existence",
        choices=EXISTENCE_MODES,
        default=DS.existence,
        help="numerical existence as a Step 1 constraint: 'design' = the design's own test "
        "response (Section IV-A at theta*, test input at --existence-freqs) stays in Omega; "
        "'all-samples' = every sampled free response (infeasible everywhere, READING-NOTES "
        f"section 6); 'off' (default {DS.existence})",
    )
    o.add_argument(
        "--existence-freqs",
        type=od["--existence-freqs"],
        nargs="+",
        default=list(DS.existence_freqs),
        metavar="F",
        help="test frequencies f* of --existence design (default "
        f"{' '.join(f'{f:g}' for f in DS.existence_freqs)}: the paper's without 0.001, whose "
        "test input reaches the end stop everywhere in the box)",
    )
    o.add_argument(
        "--reading",
        choices=READINGS,
        default=DS.reading,
        help="Step 1 reading: 'objective' = the constrained optimum of the objective; "
        "'paper' = READING-NOTES section 6's rule, about (4.1, 0.75, 0.028) "
        f"(default {DS.reading})",
    )
    s = p.add_argument_group("Steps 2 and 3")
    s.add_argument(
        "--step2-design",
        choices=("paper", "optimum"),
        default=DS.step2_design,
        help="physical design of Steps 2-3: the paper's choice (M=100, L=14.4, A-=0.0016, "
        "C=1.8e-4, P=14e6) or our optimum with --mass and --flow-gain",
    )
    s.add_argument(
        "--mass", type=od["--mass"], default=DS.M, help=f"free mass M for 'optimum' [kg] ({DS.M:g})"
    )
    s.add_argument(
        "--flow-gain",
        type=od["--flow-gain"],
        default=DS.C,
        help=f"free flow gain C [sqrt(m^5/kg)] ({DS.C:g})",
    )
    s.add_argument(
        "--gains",
        type=od["--gains"],
        nargs="+",
        default=list(DS.gains),
        help=f"gains F [m/m] {DS.gains}",
    )
    s.add_argument(
        "--small-mass",
        type=od["--small-mass"],
        default=DS.small_M,
        help=f"small-scale mass [kg] ({DS.small_M:g})",
    )
    r = p.add_argument_group("output")
    r.add_argument("--quick", action="store_true", help="small grid and few starts (seconds)")
    r.add_argument("--json", action="store_true", help="print the result as one JSON object")
    r.add_argument(
        "--out",
        type=od["--out"],
        metavar="DIR",
        help="write design.json, design.md, figure6.png/pdf",
    )
    p.set_defaults(func=run)
    return p


def _settings(args):
    from symhyd.paper.design.settings import DesignProblem, DesignSettings, ObjectiveSettings

    problem = DesignProblem(
        D=args.D,
        A_plus=args.A_plus,
        b=args.b,
        M_min=args.M_min,
        M_max=args.M_max,
        L_min=args.L_min,
        L_max=args.L_max,
        A_minus_min=args.A_minus_min,
        A_minus_max=args.A_minus_max,
        C_min=args.C_min,
        C_max=args.C_max,
        P_min=args.P_min,
        P_max=args.P_max,
        disturbance=args.disturbance,
        require_disturbance_holding=not args.no_holding,
        search_Dstar=tuple(args.dstar_range),
    )
    common = {
        "problem": problem,
        "n_starts": args.starts,
        "step2_design": args.step2_design,
        "M": args.mass,
        "C": args.flow_gain,
        "gains": tuple(args.gains),
        "small_M": args.small_mass,
        "existence": args.existence,
        "existence_freqs": tuple(args.existence_freqs),
        "reading": args.reading,
    }
    from dataclasses import replace

    # --quick sets small defaults; an explicit --grid-n or --initial-states always wins.
    base = DesignSettings.quick() if args.quick else None
    obj = base.objective if base is not None else ObjectiveSettings()
    grid_n = base.grid_n if base is not None else DesignSettings.grid_n
    if args.grid_n is not None:
        grid_n = args.grid_n
    if args.initial_states is not None:
        obj = replace(obj, n_initial_states=args.initial_states)
    obj = replace(obj, seed=args.seed, reference=args.reference, aggregate=args.aggregate)
    if base is not None:
        return replace(base, objective=obj, grid_n=grid_n, **common)
    return DesignSettings(objective=obj, grid_n=grid_n, **common)


def run(args) -> int:
    """Run the command; a failed run leaves no new, empty --out folder behind."""
    from symhyd.paths import output_folder

    with output_folder(args.out or None, "--out"):
        return _run(args)


def _run(args) -> int:
    import json
    import sys

    from symhyd.paper.design.outputs import write_design_outputs
    from symhyd.paper.design.workflow import run_design

    settings = _settings(args)
    if args.out:
        from symhyd.paths import writable_dir

        writable_dir(args.out, "--out")
    log = (lambda m: print(m, file=sys.stderr)) if args.json else print
    result = run_design(settings, log=log)
    files = None
    if args.out:
        files = write_design_outputs(result, args.out)
    if args.json:
        d = result.as_dict()
        if files:
            d["files"] = {
                k: [str(p) for p in v] if isinstance(v, list) else str(v) for k, v in files.items()
            }
        print(json.dumps(d, indent=2))
        return 0
    print(_summary(result))
    if files:
        print(
            f"\nwrote {files['json']}, {files['markdown']}, "
            + ", ".join(str(p) for p in files["figures"])
        )
    return 0


def _g(v) -> str:
    if isinstance(v, (list, tuple)):
        return "(" + ", ".join(_g(x) for x in v) + ")"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _summary(result) -> str:
    from symhyd.paper.design.settings import PAPER_THETA_STAR

    d = result.as_dict()
    ph = d["physical"]
    ex = d["explanation"]
    lines = ["", "Step 1: search in D*A*P* space"]
    for g in ("D*", "A*", "P*"):
        b = d["bounds"][g]
        lines.append(
            f"  {g}: mapped [{b['mapped'][0]:.4g}, {b['mapped'][1] if isinstance(b['mapped'][1], str) else format(b['mapped'][1], '.4g')}]"
            f"  (lower: {b['lower_source']}; upper: {b['upper_source']}); searched "
            f"[{b['search'][0]:.4g}, {b['search'][1]:.4g}]"
        )
    if d["bounds"].get("fstar_d") is not None:
        lines.append(f"  holding the disturbance: A* P* >= f*_d = {d['bounds']['fstar_d']:.4g}")
    gr = d["grid"]
    lines.append(
        f"  grid ({gr['evaluations']} points): theta* = {tuple(round(v, 5) for v in gr['theta_star'])}, "
        f"J = {gr['J_best']:.6f}"
    )
    nlp = d["nlp"]
    lines.append(
        f"  IPOPT ({len(nlp['runs'])} starts, same optimum: {nlp['same_optimum']}, spread "
        f"{nlp['spread']:.1e}): theta* = {_g(list(nlp['theta_star']))}, J = {nlp['J']:.6f}; "
        f"active: {nlp['active']}" + (f" ({nlp['fallback']})" if nlp.get("fallback") else "")
    )
    rd = d["reading"]
    if rd["name"] == "paper":
        lines.append(
            f"  paper reading (READING-NOTES section 6): theta* = {_g(list(rd['theta_star']))} "
            f"(P* limit {rd['Pstar_limit']:.4g} rounded up on the paper's grid); the "
            f"objective's optimum above is {_g(rd['objective_theta_star'])}"
        )
    from symhyd.paper.design.outputs import existence_text

    lines.append(
        "  " + existence_text(d).replace("**", "").replace("θ*", "theta*").replace("Ω", "Omega")
    )
    lines.append(
        f"  implies L = {ph['L']}, A- = {ph['A_minus']:.4g} m^2, P = {ph['P']:.4g} Pa, "
        f"M and C free (M >= {ph['M_range'][0]:.4g} kg for L/2 >= 2.5 m)"
    )
    lines.append(
        f"  paper: theta* = {PAPER_THETA_STAR} -> (M, 0.144 M, 0.0016, C, 14e6); exact mapping "
        f"L = {ex['exact_mapping_of_paper_point']['L_over_M']:.4g} M, "
        f"P = {ex['exact_mapping_of_paper_point']['P']:.4g} Pa; J(paper) = {ex['J_paper_point']:.6f}"
    )
    lines.append(
        f"  origin-referenced reading: overshoot plateau from D* ~ "
        f"{ex['origin_reading']['plateau_onset_Dstar']:.3g} (critical damping "
        f"{ex['critical_damping_at_paper_Astar']:.3g}), best (A*, P*) there "
        f"{_g(ex['origin_reading']['best_Astar_Pstar_at_onset'])}; holding limit P* >= "
        f"{_g(ex['holding_Pstar_min_at_paper_Astar'])} at A* = 0.75 (next paper grid value "
        f"{_g(ex['first_paper_grid_Pstar_above_holding'])})"
    )
    s2 = d["step2_design"]
    lines.append("")
    lines.append(
        f"Step 2 at the {s2['kind']} design (D*, A*, P*) = "
        f"({s2['theta_star'][0]:.4g}, {s2['theta_star'][1]:.4g}, {s2['theta_star'][2]:.4g}): "
        f"F*_max = {d['Fstar_max']:.4g} (F_max = {s2['F_max']:.4g}); at (4.1, 0.75, 0.028): "
        f"{d['Fstar_max_by_point']['paper_theta_star']:.4g} (printed ~1.82)"
    )
    for c in d["cases"]:
        o = c["opposite_direction"]
        lines.append(
            f"  F = {c['F']:.4g} (F* = {c['Fstar']:.4g}): undershoot over the whole horizon "
            f"(the paper's) nominal {c['undershoot_nominal_mm']:.3g} mm, linear "
            f"{c['undershoot_linear_mm']:.3g} mm; until the escape from Omega nominal "
            f"{c['undershoot_nominal_until_escape_mm']:.3g} mm ({c['undershoot_nominal_span']}), "
            f"linear {c['undershoot_linear_until_escape_mm']:.3g} mm "
            f"({c['undershoot_linear_span']}); "
            f"+F_d: nominal in Omega {c['region_nominal']['stays_in_omega']} "
            f"(max p-/P = {c['region_nominal']['p_minus_max_over_P']:.4f}), linear in Omega "
            f"{c['region_linear']['stays_in_omega']}; -F_d: nominal in Omega "
            f"{o['region_nominal']['stays_in_omega']}, linear {o['region_linear']['stays_in_omega']}"
        )
    ss = d["small_scale"]
    lines.append("")
    lines.append(
        f"Step 3: (M, L, A-, C, P) = ({ss['M']:.4g}, {ss['L']:.4g}, {ss['A_minus']:.4g}, "
        f"{ss['C']:.4g}, {ss['P']:.4g}), F = {', '.join(f'{g:.4g}' for g in ss['gains'])}; "
        f"nondimensional responses coincide to {d['similarity_max_error']:.2e} (relative)"
    )
    lines.append(f"\ntime: {d['seconds']['total']:.1f} s")
    return "\n".join(lines)
