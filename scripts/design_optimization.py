"""design_optimization.py: pose a cylinder design problem and solve it with Remark 3's Steps 1-3.

Copy this file and edit the PROBLEMS below: that is the whole interface. Each problem says

* which physical parameters are given (Remark 3: D, A+, b) and the bounds on the unknowns
  (M, L, A-, C, P);
* the disturbance the loop u = -F s must reject (a step force on the piston);
* the Step 1 objective: how the free response's "norm overshoot" is measured;
* which gains F to try in Step 2 and which mass to scale to in Step 3.

The three steps (Remark 3, on the paper's cylinder model):

Step 1  map the bounds into bounds on (D*, A*, P*) (the groups are monomials, so this is
        exact), search the (n+1)^3 grid of the objective, refine with IPOPT, and map the
        optimum back: it fixes L/M, A- and P; M and C stay free.
Step 2  at a physical design, F*_max (all closed-loop roots of the linearized model real)
        and the step-disturbance responses of the nominal and the linearized loop.
Step 3  scale to another mass keeping (D*, A*, P*), F* and f*_d; Theorem 1 says both scales
        coincide in nondimensional coordinates, which is checked.

The reading of Step 1 (READING-NOTES section 6)
-----------------------------------------------
Remark 3 fixes Q = diag(1, 1, 0.1, 0.1), u = 0 and "random x(0) in Omega_LP", and leaves
open what the overshoot is measured from, how the random starts are drawn and combined,
and what happens to starts that leave Omega. ``Objective`` below makes each choice
explicit:

* ``reference="equilibrium"`` (the default here): the free response with the valve closed
  settles at a rest point, not at 0; the overshoot is measured from that rest point, so a
  static offset set by x(0) alone does not count. The optimum then sits on the D* search
  limit (overshoot falls monotonically with damping) at the smallest A*, and P* on the
  disturbance-holding limit A* P* >= F_d/(b A+) (the objective is flat in P*);
* ``reference="origin"`` is the paper's literal x_bar (measured from 0). Its overshoot has
  a plateau in D* from about 4.1 at A* = 0.75: the paper's D* = 4.1 is the plateau's onset.
  Together with the largest A* under A- <= 0.0016 m^2 and the holding limit rounded up to
  the paper's P* grid this reproduces (4.1, 0.75, 0.028) (reported as "paper reading").
* the starts are K seeded random states at rest in Omega* (``n_initial_states``), combined
  by their mean or worst case (``aggregate``);
* numerical existence is a Step 1 constraint on the design's own response (symhyd's
  default ``existence="design"``: the paper's Section IV-A test of theta*, the test state
  under the test input at f* = 0.002 ... 10, stays in Omega). Requiring every random start
  to stay in Omega is infeasible (some leave Omega everywhere); their escape fraction is
  reported. The holding condition A- P >= F_d is a separate constraint.

The problems declared here: ``paper`` (Remark 3 as printed), ``lab`` (a small laboratory
cylinder with given (D, A+, b)) and, when the model library has it, ``lab-leakage``: the lab
design checked with the library model ``cylinder-internal-leakage`` (a worn piston seal).

Usage::

    python scripts/design_optimization.py                    # all problems, full search
    python scripts/design_optimization.py --problem lab --quick
    python scripts/design_optimization.py --out design-out   # figure6.png/pdf + JSON per problem

Runs from a checkout without installing (it puts the checkout on sys.path).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


# ------------------------------------------------------------------------------------------
# The design problems. Edit these.
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Objective:
    """Step 1 objective: the free response's norm overshoot (see the module docstring)."""

    reference: str = "equilibrium"  # or "origin" (the paper's literal reading)
    aggregate: str = "mean"  # combine the random starts: "mean" or "max"
    n_initial_states: int = 16  # K random starts at rest in Omega*
    Q: tuple = (1.0, 1.0, 0.1, 0.1)  # weights on (s*, v*, p+*, p-*), Remark 3's
    seed: int = 0


@dataclass(frozen=True)
class Leakage:
    """Check the design with a library model that adds internal leakage (Remark 1).

    The Step 2 design, with a cross-piston leakage coefficient C_i, is run through the
    paper's experiment (existence over 5/f*, FIT of the linearized model) with the library
    model ``cylinder-internal-leakage`` (its groups: D*, A*, P* and C_i* =
    C_i sqrt(M b/(A+^3 L))), beside the same groups without leakage.
    """

    model: str = "cylinder-internal-leakage"
    C_i: float = 2e-11  # [m^3/(s Pa)]: a worn piston seal
    freqs: tuple = (0.02, 0.1, 0.5)


@dataclass(frozen=True)
class Problem:
    """One design problem: given parameters, bounds on unknowns, disturbance, objective.

    Units: D [N s/m], A+ and A- [m^2], b and P [Pa], M [kg], L [m], C [sqrt(m^5/kg)],
    forces [N], gains F [m/m]. ``None`` means "no bound".
    """

    name: str
    title: str
    given: dict  # {"D": ..., "A+": ..., "b": ...}
    bounds: dict  # unknown -> (lo, hi): M, L, A-, C, P
    disturbance: float  # step force on the piston [N]
    objective: Objective = field(default_factory=Objective)
    # The cylinder you have now (M, L, A-, C, P): compared with the optimum in Step 1 and,
    # with step2="reference", the design tested in Steps 2-3. "optimum" tests ours instead.
    reference: dict = field(default_factory=dict)
    step2: str = "optimum"
    mass: float | None = None  # free mass M for "optimum"; None: the smallest allowed
    flow_gain: float = 1.8e-4  # free valve flow gain C
    gains: tuple | None = None  # gains F to try; None: 0.5 and 1.5 x F_max of the design
    small_mass: float = 25.0  # Step 3: mass of the similar cylinder [kg]
    leakage: Leakage | None = None  # then also check the design with internal leakage


PAPER = Problem(
    name="paper",
    title="Remark 3: the paper's 1-DOF arm, large scale",
    given={"D": 11000.0, "A+": 0.0021, "b": 5.3e8},
    bounds={"L": (5.0, None), "A-": (None, 0.0016), "P": (None, 21e6)},  # L/2 >= 2.5 m
    disturbance=20000.0,
    # Remark 3's own choice for Steps 2-3 (it rounds the exact mapping of (4.1, 0.75, 0.028)).
    reference={"M": 100.0, "L": 14.4, "A-": 0.0016, "C": 1.8e-4, "P": 14e6},
    step2="reference",
    gains=(0.0128, 0.0345),  # the paper's: F* = 0.908 < F*_max and F* = 2.45 > F*_max
    small_mass=25.0,
)

LAB = Problem(
    name="lab",
    title="a small laboratory cylinder: 32 mm bore, 0.1-0.5 m stroke, 10 MPa supply",
    # D: rod seal friction plus a throttle damper; b: oil with long hoses (as the paper's
    # b includes the pipeline's flexibility).
    given={"D": 6000.0, "A+": 8.0e-4, "b": 3.0e8},
    bounds={"M": (2.0, 50.0), "L": (0.1, 0.5), "A-": (None, 5.0e-4), "P": (None, 10e6)},
    disturbance=1000.0,  # a 1 kN push on the rod
    reference={"M": 10.0, "L": 0.3, "A-": 4.9e-4, "C": 4.0e-5, "P": 7e6},  # 32/20 mm, 7 MPa
    flow_gain=4.0e-5,  # a small servo valve
    small_mass=1.0,  # a half-size demonstrator: half the mass, same groups
)

# The lab cylinder again, checked with a worn seal (internal leakage) after Steps 1-3.
LAB_LEAKAGE = replace(
    LAB,
    name="lab-leakage",
    title="the laboratory cylinder with a worn piston seal (internal leakage C_i = 2e-11)",
    leakage=Leakage(),
)


def _library_has(name: str) -> bool:
    try:
        from symhyd.models import names
    except ImportError:
        return False
    return name in names()


PROBLEMS = {
    p.name: p
    for p in (PAPER, LAB, LAB_LEAKAGE)
    if p.leakage is None or _library_has(p.leakage.model)
}


# ------------------------------------------------------------------------------------------
# Solving: Steps 1-3 on symhyd's public design API
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Search:
    """Size of the Step 1 search and of the simulations (the script's options)."""

    grid_n: int = 10  # intervals per axis (paper: 10)
    starts: int = 3  # random IPOPT starts besides the grid optimum
    n_time: int = 4001  # samples per closed-loop response
    objective_n_time: int = 801
    horizon: float = 40.0  # free-response horizon t*

    @classmethod
    def quick(cls) -> Search:
        return cls(grid_n=4, starts=1, n_time=1501, objective_n_time=401, horizon=30.0)


def settings_for(problem: Problem, search: Search):
    """The problem as symhyd's DesignSettings."""
    from symhyd.paper.design.free_response import ObjectiveSettings
    from symhyd.paper.design.problem import DesignProblem
    from symhyd.paper.design.workflow import DesignSettings

    b = problem.bounds
    kw = {}
    for name, field_name in (("M", "M"), ("L", "L"), ("A-", "A_minus"), ("C", "C"), ("P", "P")):
        lo, hi = b.get(name, (None, None))
        kw[f"{field_name}_min"], kw[f"{field_name}_max"] = lo, hi
    dp = DesignProblem(
        D=problem.given["D"],
        A_plus=problem.given["A+"],
        b=problem.given["b"],
        disturbance=problem.disturbance,
        **kw,
    )
    if problem.step2 not in ("reference", "optimum"):
        raise ValueError(f"step2 = {problem.step2!r}: use 'reference' or 'optimum'")
    ref = problem.reference
    o = problem.objective
    obj = ObjectiveSettings(
        Q=tuple(o.Q),
        n_initial_states=o.n_initial_states,
        seed=o.seed,
        reference=o.reference,
        aggregate=o.aggregate,
        horizon=search.horizon,
        n_time=search.objective_n_time,
    )
    return DesignSettings(
        problem=dp,
        objective=obj,
        grid_n=search.grid_n,
        n_starts=search.starts,
        # symhyd calls the reference design "paper" (Remark 3's choice is its default).
        step2_design="paper" if problem.step2 == "reference" else "optimum",
        paper_physical={
            "M": ref["M"],
            "L": ref["L"],
            "A_minus": ref["A-"],
            "C": ref["C"],
            "P": ref["P"],
        },
        C=problem.flow_gain,
        gains=problem.gains or (1.0,),  # replaced after Step 1 when None
        small_M=problem.small_mass,
        n_time=search.n_time,
    )


def solve(problem: Problem, search: Search, model=None, log=print):
    """Run Steps 1-3; returns symhyd's DesignResult.

    ``model`` is the map-tool model (default: the paper's cylinder); the design workflow
    itself is the cylinder's.
    """
    from symhyd.design.map_model import map_model
    from symhyd.paper.design.closed_loop import gain_bound, gain_F
    from symhyd.paper.design.problem import mass_range, physical_design
    from symhyd.paper.design.workflow import DesignResult, step1, step2, step3

    map_model(model)  # one clear error for a model this workflow does not cover
    st = settings_for(problem, search)
    t0 = time.perf_counter()
    s1 = step1(st, log)
    t1 = time.perf_counter()
    th_star = s1["theta_star"]
    ex = s1.get("existence") or {}  # newer symhyd: is the optimum's free response in Omega?
    if problem.step2 == "optimum" and ex.get("constraint") and not ex.get("optimum_stays_in_omega"):
        raise SystemExit(
            f"{problem.name}: the Step 1 optimum fails numerical existence "
            f"({ex.get('criterion')}); Step 2 at the optimum is refused (widen the bounds or "
            "use step2='reference')"
        )
    if problem.step2 == "reference":
        ph = st.paper_physical
        theta = (ph["M"], st.problem.D, ph["L"], st.problem.A_plus, ph["A_minus"], st.problem.b)
        theta = (*theta, ph["C"], ph["P"])
    else:
        m_lo, m_hi = mass_range(th_star, st.problem)
        M = problem.mass if problem.mass is not None else max(m_lo, 1e-6)
        theta = physical_design(th_star, M, problem.flow_gain, st.problem).theta()
        st = replace(st, M=M)
    if problem.gains is None:
        # Below and above the zero-undershoot bound of the linearized loop (F* = 0.5 and 1.5
        # if there is none: an underdamped design undershoots at every gain).
        fmax = gain_bound(*th_star) or 1.0
        st = replace(st, gains=(gain_F(0.5 * fmax, theta), gain_F(1.5 * fmax, theta)))
    s2 = step2(st, theta, log)
    t2 = time.perf_counter()
    s3 = step3(st, s2, log)
    t3 = time.perf_counter()
    seconds = {"step1": t1 - t0, "step2": t2 - t1, "step3": t3 - t2, "total": t3 - t0}
    return DesignResult(st, s1, s2, s3, seconds)


def leakage_check(problem: Problem, result) -> list[dict]:
    """The Step 2 design with and without internal leakage, through the paper's experiment."""
    from symhyd.design.map_model import map_model

    lk = problem.leakage
    cyl, leaky = map_model(), map_model(lk.model)
    theta = dict(zip(cyl.parameters, result.as_dict()["step2_design"]["theta"], strict=True))
    groups = leaky.group_values({**theta, "C_i": lk.C_i})
    rows = []
    for f in lk.freqs:
        row = {"freq": f, "groups": groups}
        for key, g in (("leak", groups), ("no_leak", {**groups, "C_istar": 0.0})):
            r = leaky.run_point(g, f)
            row[key] = {"exists": bool(r.exists), "escape_reason": r.escape_reason, "fit": r.fit}
        rows.append(row)
    return rows


def leakage_table(rows) -> str:
    g = rows[0]["groups"]
    lines = [
        f"Leakage check (library model, C_i* = {g['C_istar']:.4g} at the Step 2 design): "
        "the paper's experiment, FIT of the linearized model [%]",
        f"  {'f*':>6s} {'exists':>13s} {'FIT force':>17s} {'FIT p+':>17s} {'FIT s':>17s}",
        f"  {'':6s} {'no leak':>7s} {'leak':>5s} {'no leak':>9s} {'leak':>7s} {'no leak':>9s} "
        f"{'leak':>7s} {'no leak':>9s} {'leak':>7s}",
    ]
    for r in rows:
        a, b = r["no_leak"], r["leak"]
        fits = " ".join(f"{a['fit'][k]:9.1f} {b['fit'][k]:7.1f}" for k in ("force", "p_plus", "s"))
        lines.append(f"  {r['freq']:6g} {str(a['exists']):>7s} {str(b['exists']):>5s} {fits}")
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------
# Output
# ------------------------------------------------------------------------------------------
def _g(v, d: int = 4) -> str:
    if isinstance(v, str):
        return v
    return "-" if v is None else f"{v:.{d}g}"


def table(problem: Problem, result) -> str:
    """A readable summary of one problem's Steps 1-3."""
    from symhyd.design.map_model import map_model

    d = result.as_dict()
    mm = map_model()
    lines = [f"== {problem.name}: {problem.title}"]
    given = ", ".join(f"{k} = {v:g} {mm.units[k]}" for k, v in problem.given.items())
    lines.append(f"given: {given}")
    lines.append("constraints: " + "; ".join(result.settings.problem.constraint_labels()))
    o = problem.objective
    lines.append(
        f"Step 1 objective: overshoot from the {o.reference}, {o.aggregate} over "
        f"{o.n_initial_states} starts, Q = {tuple(o.Q)}; disturbance {problem.disturbance:g} N"
    )
    lines.append("")
    lines.append(f"  {'group':5s} {'mapped range':>22s} {'searched':>22s} {'optimum':>9s}  bound")
    for g, th in zip(("D*", "A*", "P*"), d["theta_star"], strict=True):
        b = d["bounds"][g]
        mapped = f"[{_g(b['mapped'][0])}, {_g(b['mapped'][1])}]"
        srch = f"[{_g(b['search'][0])}, {_g(b['search'][1])}]"
        lines.append(f"  {g:5s} {mapped:>22s} {srch:>22s} {th:9.4g}  {d['nlp']['active'][g]}")
    ex = d["existence"]
    sm = ex["samples"]
    lines.append(
        f"  numerical existence ({ex['mode']}): design's own test response in Omega: "
        f"{ex['design_response']['exists']}; sampled free responses leaving Omega: "
        f"{sm['n_escaped']}/{sm['n_samples']} (reported); is a design: {d['is_design']}"
    )
    ph = d["physical"]
    lines.append(
        f"  implies L/M = {ph['L_over_M']:.4g} m/kg, A- = {ph['A_minus']:.4g} m^2, "
        f"P = {ph['P']:.4g} Pa; M in [{_g(ph['M_range'][0])}, {_g(ph['M_range'][1])}] kg, C free"
    )
    if problem.name == "paper":
        ex = d["explanation"]
        onset = ex["origin_reading"]["plateau_onset_Dstar"]
        lines.append(
            f"  paper reading (origin, plateau onset, largest A*, holding limit on the paper's "
            f"grid): ({onset:.3g}, {_g(ex['Astar_max_from_A_minus_constraint'], 3)} -> 0.75, "
            f"{_g(ex['holding_Pstar_min_at_paper_Astar'], 3)} -> "
            f"{_g(ex['first_paper_grid_Pstar_above_holding'], 3)}); printed (4.1, 0.75, 0.028)"
        )
    s2 = d["step2_design"]
    th = s2["theta"]
    lines.append("")
    lines.append(
        f"Step 2 ({s2['kind']} design): M = {th[0]:.4g} kg, L = {th[2]:.4g} m, A- = {th[4]:.4g} "
        f"m^2, C = {th[6]:.4g}, P = {th[7]:.4g} Pa; groups "
        f"({', '.join(f'{v:.4g}' for v in s2['theta_star'])}); F*_max = {d['Fstar_max']:.4g} "
        f"(F_max = {s2['F_max']:.4g})"
    )
    lines.append(
        f"  {'F':>8s} {'F*':>7s} {'F*<max':>6s} {'undershoot [mm]':>20s} "
        f"{'in Omega at +F_d (max p-/P)':>30s} {'at -F_d':>12s}"
    )
    lines.append(
        f"  {'':8s} {'':7s} {'':6s} {'nominal':>10s} {'linear':>9s} {'nominal':>17s} "
        f"{'linear':>12s} {'nom':>6s} {'lin':>5s}"
    )
    for c in d["cases"]:
        o = c["opposite_direction"]
        rn, rl = c["region_nominal"], c["region_linear"]
        lines.append(
            f"  {c['F']:8.4g} {c['Fstar']:7.4g} {str(c['Fstar_below_bound']):>6s} "
            f"{c['undershoot_nominal_mm']:10.3g} {c['undershoot_linear_mm']:9.3g} "
            f"{str(rn['stays_in_omega']):>8s} ({rn['p_minus_max_over_P']:6.4f}) "
            f"{str(rl['stays_in_omega']):>3s} ({rl['p_minus_max_over_P']:6.4f}) "
            f"{str(o['region_nominal']['stays_in_omega']):>6s} "
            f"{str(o['region_linear']['stays_in_omega']):>5s}"
        )
    lines.append(
        "  (+F_d pushes s up and compresses the rod side: p- above P leaves Omega; a design on "
        "the holding limit A* P* = f*_d reaches P at rest)"
    )
    ss = d["small_scale"]
    lines.append("")
    lines.append(
        f"Step 3: M = {ss['M']:.4g} kg -> L = {ss['L']:.4g} m, A- = {ss['A_minus']:.4g} m^2, "
        f"P = {ss['P']:.4g} Pa, F = {', '.join(f'{g:.4g}' for g in ss['gains'])}, "
        f"F_d = {ss['F_d']:.4g} N; both scales coincide to {d['similarity_max_error']:.1e}"
    )
    for v in ss["constraint_violations"]:
        lines.append(f"  note (the constraints are the large scale's): {v}")
    lines.append(f"time: {d['seconds']['total']:.1f} s")
    return "\n".join(lines)


def write_outputs(problem: Problem, result, out_dir) -> list[Path]:
    """design.json, design.md and Figure 6 (PNG, PDF) in out_dir/<problem>/."""
    try:  # symhyd's design outputs module (after the design split)
        from symhyd.paper.design.outputs import write_design_outputs
    except ImportError:
        from symhyd.paper.design.workflow import write_design_outputs

    files = write_design_outputs(result, Path(out_dir) / problem.name)
    return [files["json"], files["markdown"], *files["figures"]]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="design_optimization.py",
        description="design_optimization.py: Remark 3's scaling design (Steps 1-3, Figure 6) "
        "on the design problems declared in this script (edit PROBLEMS to pose your own).",
        epilog="problems: " + "; ".join(f"{p.name}: {p.title}" for p in PROBLEMS.values()),
    )
    ap.add_argument(
        "--problem", choices=(*PROBLEMS, "all"), default="all", help="which problem to solve"
    )
    ap.add_argument("--quick", action="store_true", help="small search (n = 4, seconds)")
    ap.add_argument("--grid-n", type=int, help="Step 1 grid intervals per axis (paper: 10)")
    ap.add_argument("--starts", type=int, help="random IPOPT starts besides the grid optimum")
    ap.add_argument("--initial-states", type=int, help="random free-response starts K")
    ap.add_argument("--n-time", type=int, help="samples per closed-loop response")
    ap.add_argument("--out", metavar="DIR", help="write <DIR>/<problem>/design.json, figure6.png")
    ap.add_argument("--json", action="store_true", help="print one JSON object (all problems)")
    args = ap.parse_args(argv)

    search = Search.quick() if args.quick else Search()
    over = {"grid_n": args.grid_n, "starts": args.starts, "n_time": args.n_time}
    search = replace(search, **{k: v for k, v in over.items() if v is not None})
    names = list(PROBLEMS) if args.problem == "all" else [args.problem]
    log = (lambda m: print(m, file=sys.stderr)) if args.json else print
    out = {}
    for name in names:
        problem = PROBLEMS[name]
        if args.initial_states:
            problem = replace(
                problem, objective=replace(problem.objective, n_initial_states=args.initial_states)
            )
        result = solve(problem, search, log=log)
        out[name] = result.as_dict()
        leak = leakage_check(problem, result) if problem.leakage else None
        if leak:
            out[name]["leakage_check"] = leak
        if args.out:
            files = write_outputs(problem, result, args.out)
            if leak:
                (Path(args.out) / name / "leakage.json").write_text(json.dumps(leak, indent=2))
                files.append(Path(args.out) / name / "leakage.json")
            out[name]["files"] = [str(f) for f in files]
        if not args.json:
            print("\n" + table(problem, result))
            if leak:
                print("\n" + leakage_table(leak))
            if args.out:
                print("wrote " + ", ".join(out[name]["files"]))
    if args.json:
        print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
