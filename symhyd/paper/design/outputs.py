"""The design's outputs: Figure 6, the Markdown report, the files, the report section."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from symhyd.paper.design.closed_loop import (
    MODELS,
)
from symhyd.paper.design.settings import DesignSettings
from symhyd.paper.design.workflow import DesignResult, run_design


# --------------------------------------------------------------------------------------
# Figure 6, the report section, files
# --------------------------------------------------------------------------------------
def _escape_index(r) -> int:
    # First sample outside Ω (len(t) if the response stays in Ω).
    if r.region.stays_in_omega:
        return len(r.t)
    return int(np.searchsorted(r.t, r.region.exit_time))


#: How the part of a response after its escape from Ω is drawn (and said in the legend).
_OUTSIDE = {"lw_factor": 0.7, "alpha": 0.35}
OUTSIDE_LABEL = "light, thin: after the escape (x), the response lies outside Ω"


def _plot_response(ax, t, y, r, style, color, lw, label=None) -> None:
    """Plot a response; past its escape from Ω lighter and thinner, the escape marked (x)."""
    k = _escape_index(r)
    ax.plot(t[:k], y[:k], style, color=color, lw=lw, label=label)
    if k < len(t):
        # Same line style (the gain stays readable), lighter and thinner: outside Ω.
        ax.plot(
            t[k - 1 :],
            y[k - 1 :],
            style,
            color=color,
            lw=lw * _OUTSIDE["lw_factor"],
            alpha=_OUTSIDE["alpha"],
        )
        ax.plot([t[k]], [y[k]], "x", color=color, ms=8, mew=2)
        ax.axvline(t[k], color=color, lw=0.6, ls=":", alpha=0.7)


def _outside_legend_entry(ax) -> None:
    """One legend entry for the post-escape parts (a proxy line, drawn nowhere)."""
    ax.plot(
        [],
        [],
        "-",
        color="0.3",
        lw=1.4 * _OUTSIDE["lw_factor"],
        alpha=_OUTSIDE["alpha"],
        label=OUTSIDE_LABEL,
    )


def _row_responses(s2, s3, col, gains) -> list:
    """The top row's responses of column ``col`` (0: large scale, 1: small scale)."""
    if col == 0:
        return [s2["responses"][(g, m, 1)] for g in gains for m in MODELS]
    return [s3["responses"][(g, m)] for g in gains for m in MODELS]


def _response_label(prefix: str, r) -> str:
    if r.region.stays_in_omega:
        return f"{prefix}: undershoot {1e3 * r.undershoot:.3g} mm"
    return (
        f"{prefix}: undershoot {1e3 * r.undershoot:.3g} mm (whole horizon), "
        f"{1e3 * r.undershoot_until_escape:.3g} mm until it leaves Ω at t = "
        f"{r.region.exit_time:.3g} s (x)"
    )


def figure6(result: DesignResult, out_dir, stem: str = "figure6") -> list[Path]:
    """Figure 6: disturbance responses at large (left) and small (right) scale.

    Top row: s(t) [mm] for both models (black: nominal, red: linearized) and both gains
    (solid: lower gain, dashed: higher gain), in physical units. Bottom row: s*(t*) of
    both scales overlaid (lines: large, dots: small), which shows Theorem 1 in closed
    loop. A response that leaves Ω is drawn lighter and thinner past the escape (the legend
    says that this part lies outside Ω), which a cross and a vertical line mark; its label
    gives the undershoot over the whole horizon (the paper's measure) and up to the escape.
    Saved as PNG and PDF.
    """
    from symhyd.plotting import pyplot, save_figure

    plt = pyplot()
    s2, s3 = result.step2, result.step3
    gains = [c["F"] for c in s2["cases"]]
    small_gains = s3["small_scale"]["gains"]
    fig, axes = plt.subplots(
        2, 2, figsize=(12, 9.5), layout="constrained", gridspec_kw={"height_ratios": [1.25, 1]}
    )
    colors = {"nominal": "black", "linear": "tab:red"}
    styles = ["-", "--", ":", "-."]
    labels = {"nominal": "nominal", "linear": "linearized (12)"}
    for col, (title, gset) in enumerate((("large scale", gains), ("small scale", small_gains))):
        ax = axes[0, col]
        for gi, (F_large, F) in enumerate(zip(gains, gset, strict=True)):
            for model in MODELS:
                if col == 0:
                    r = s2["responses"][(F_large, model, 1)]
                else:
                    r = s3["responses"][(F_large, model)]
                _plot_response(
                    ax,
                    r.t,
                    1e3 * r.x[:, 0],
                    r,
                    styles[gi % 4],
                    colors[model],
                    1.4,
                    _response_label(f"{labels[model]}, F = {F:.3g}", r),
                )
        ax.axhline(0.0, color="0.6", lw=0.7)
        th = s2["theta"] if col == 0 else None
        if col == 0:
            sub = f"M = {th[0]:g} kg, L = {th[2]:.4g} m"
        else:
            ss = s3["small_scale"]
            sub = f"M = {ss['M']:g} kg, L = {ss['L']:.4g} m"
        ax.set_title(f"{title}: {sub}, step force {s2['cases'][0]['F_d']:g} N", fontsize=10)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("s [mm]")
        if any(not r.region.stays_in_omega for r in _row_responses(s2, s3, col, gains)):
            _outside_legend_entry(ax)
        # Below the axes: the labels are long (escape times), the curves need the room.
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=1)
        ax.grid(alpha=0.3)
        # Zoom on the undershoot region in an inset.
        ins = ax.inset_axes([0.45, 0.15, 0.5, 0.35])
        for gi, (F_large, _F) in enumerate(zip(gains, gset, strict=True)):
            for model in MODELS:
                r = (
                    s2["responses"][(F_large, model, 1)]
                    if col == 0
                    else s3["responses"][(F_large, model)]
                )
                _plot_response(ins, r.t, 1e3 * r.x[:, 0], r, styles[gi % 4], colors[model], 1.1)
        r0 = (
            s2["responses"][(gains[0], "nominal", 1)]
            if col == 0
            else s3["responses"][(gains[0], "nominal")]
        )
        peak = max(
            (s2["responses"][(g, m, 1)] if col == 0 else s3["responses"][(g, m)]).peak
            for g in gains
            for m in MODELS
        )
        ins.set_ylim(-0.012 * 1e3 * peak, 0.03 * 1e3 * peak)
        ins.set_xlim(r0.t[0], 0.3 * r0.t[-1])
        ins.axhline(0.0, color="0.6", lw=0.7)
        ins.set_title("zoom near s = 0", fontsize=7)
        ins.tick_params(labelsize=6)
    for col, model in enumerate(MODELS):
        ax = axes[1, col]
        for gi, F_large in enumerate(gains):
            a = s2["responses"][(F_large, model, 1)]
            b = s3["responses"][(F_large, model)]
            err = next(
                e["relative_error"]
                for e in s3["similarity"]
                if e["F_large"] == F_large and e["model"] == model
            )
            _plot_response(
                ax,
                a.t_star,
                a.x_star[:, 0],
                a,
                styles[gi % 4],
                colors[model],
                1.4,
                f"large, F* = {a.Fstar:.3g}"
                + ("" if a.region.stays_in_omega else " (leaves Ω at x)"),
            )
            step = max(1, len(b.t_star) // 60)
            ax.plot(
                b.t_star[::step],
                b.x_star[::step, 0],
                "o",
                ms=3,
                mfc="none",
                color="tab:blue",
                label=f"small, max rel. difference {err:.1e}",
            )
        ax.set_title(f"nondimensional, {labels[model]}: both scales coincide", fontsize=10)
        ax.set_xlabel("t* = t / T_s")
        ax.set_ylabel("s* = s / L")
        if any(not s2["responses"][(g, model, 1)].region.stays_in_omega for g in gains):
            _outside_legend_entry(ax)
        ax.legend(fontsize=7.5)
        ax.grid(alpha=0.3)
    fig.suptitle(
        "Figure 6: disturbance responses of u = -F s (left: large scale, right: small scale)",
        fontsize=11,
    )
    return save_figure(fig, out_dir, stem)


def _fmt(v, digits=4) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, str):
        return v
    return f"{v:.{digits}g}"


def existence_text(d: dict, markdown: bool = True) -> str:
    """Numerical existence and box edges of the Step 1 optimum, one paragraph (JSON dict in).

    Used by the report, ``design.md`` and the command line, so that the three agree.
    """
    ex = d["existence"]
    dr, sm = ex["design_response"], ex["samples"]
    parts = []
    if d.get("reading", {}).get("name") == "paper":
        parts.append(
            "θ* follows the paper reading (READING-NOTES §6: origin reference, D* plateau "
            "onset, largest grid A*, holding limit of P* rounded up on the paper's grid)."
        )
    failed = [
        f"f* = {r['freq']:g} ({r['escape_reason']})" for r in dr["per_frequency"] if not r["exists"]
    ]
    own = (
        "the design's own test response (Section IV-A: X_s⁻¹x(0) under the test input, "
        f"f* in {{{', '.join(f'{f:g}' for f in ex['frequencies'])}}}) "
        + ("stays in Ω" if dr["exists"] else f"leaves Ω at {', '.join(failed)}")
    )
    samples = (
        f"{sm['n_escaped']} of {sm['n_samples']} sampled free responses "
        f"({100 * sm['fraction']:.0f} %) leave Ω (max p±*/P* = {sm['p_max_over_P']:.4g}; "
        "reported, not a constraint)"
    )
    if ex["mode"] == "all-samples":
        samples = samples.replace("reported, not a constraint", "the constraint")
    if ex["optimum_stays_in_omega"]:
        label = "a Step 1 constraint" if ex["constraint"] else "not a constraint (--existence off)"
        parts.append(f"Numerical existence ({label}, mode {ex['mode']}): {own}; {samples}.")
    else:
        why = (
            f" No grid point of the searched box satisfies it ({ex['criterion']}), so "
            "numerical existence is infeasible there; θ* is only the objective's minimum."
            if not ex["feasible_in_box"]
            else ""
        )
        parts.append(
            f"**NOT A DESIGN: θ* fails numerical existence (mode {ex['mode']})**: {own}; "
            f"{samples}.{why}"
        )
    if d["box_edge"]:
        parts.append(
            "**On the search-box edge** (the optimum moves with the box, e.g. --dstar-range): "
            + "; ".join(d["box_edge"])
            + "."
        )
    text = " ".join(parts)
    if not markdown:  # the terminal: plain ASCII words
        text = text.replace("**", "").replace("θ*", "theta*").replace("Ω", "Omega")
    return text


def design_report_markdown(result: DesignResult, figure_paths=()) -> str:
    """The design step as markdown (for ``symhyd reproduce`` and ``symhyd design --out``)."""
    d = result.as_dict()
    s1 = result.step1
    b = d["bounds"]
    ex = d["explanation"]
    nlp = d["nlp"]
    ph = d["physical"]
    lines = []
    lines.append(
        "Remark 3 as a design workflow (symhyd.paper.design.workflow). Given (D, A+, b) = "
        f"({_fmt(result.settings.problem.D)} N s/m, {_fmt(result.settings.problem.A_plus)} m^2, "
        f"{_fmt(result.settings.problem.b)} Pa); constraints: "
        + ", ".join(result.settings.problem.constraint_labels())
        + "."
    )
    lines.append("**Mapped bounds** (symbolic, from Proposition 1's groups):\n")
    rows = [
        "| group | mapped range | lower from | upper from | searched |",
        "|---|---|---|---|---|",
    ]
    for g in ("D*", "A*", "P*"):
        r = b[g]
        rows.append(
            f"| {g} | [{_fmt(r['mapped'][0])}, {_fmt(r['mapped'][1])}] | {r['lower_source']} | "
            f"{r['upper_source']} | [{_fmt(r['search'][0])}, {_fmt(r['search'][1])}] |"
        )
    lines.append("\n".join(rows))
    if b.get("fstar_d") is not None:
        lines.append(f"Disturbance holding (our addition): A* P* >= f*_d = {_fmt(b['fstar_d'])}.")
    lines.append(
        f"**Step 1.** Grid search ({d['grid']['evaluations']} evaluations, n = "
        f"{d['grid']['n']}) gives {tuple(round(v, 4) for v in d['grid']['theta_star'])}; "
        f"IPOPT from {len(nlp['runs'])} starts"
        + (
            f" reaches {tuple(round(v, 4) for v in nlp['unconstrained_theta_star'])}, whose "
            f"test response leaves Ω; {nlp['fallback']} gives"
            if nlp.get("unconstrained_theta_star")
            else " gives"
        )
        + f" ({', '.join(_fmt(v) for v in nlp['theta_star'])}), J = {_fmt(nlp['J'], 6)}, "
        f"same optimum from all starts: {nlp['same_optimum']} "
        f"(spread {nlp['spread']:.1e} of the box). Active: {nlp['active']}. "
        f"Gradient at the IPOPT optimum: "
        f"{', '.join(f'{k} = {v:.2e}' for k, v in nlp['gradient'].items())}. θ* = "
        f"({', '.join(_fmt(v) for v in d['theta_star'])}), J = {_fmt(d['J'], 6)}"
        + (" (paper reading)." if d["reading"]["name"] == "paper" else ".")
    )
    lines.append(existence_text(d))
    lines.append(
        f"Physical design: L = {ph['L']}, A- = {_fmt(ph['A_minus'])} m^2, P = "
        f"{_fmt(ph['P'])} Pa, M and C free (M in [{_fmt(ph['M_range'][0])}, "
        f"{_fmt(ph['M_range'][1])}] kg so that L/2 >= 2.5 m)."
    )
    lines.append(
        "| | D* | A* | P* | L/M | A- [m^2] | P [Pa] | J |\n|---|---|---|---|---|---|---|---|\n"
        f"| ours | {_fmt(d['theta_star'][0])} | {_fmt(d['theta_star'][1])} | "
        f"{_fmt(d['theta_star'][2])} | {_fmt(ph['L_over_M'])} | {_fmt(ph['A_minus'])} | "
        f"{_fmt(ph['P'])} | {_fmt(d['J'], 6)} |\n"
        f"| paper (printed) | 4.1 | 0.75 | 0.028 | 0.144 | 0.0016 | 1.4e+07 | "
        f"{_fmt(ex['J_paper_point'], 6)} |\n"
        f"| paper point, exact mapping | 4.1 | 0.75 | 0.028 | "
        f"{_fmt(ex['exact_mapping_of_paper_point']['L_over_M'])} | "
        f"{_fmt(ex['exact_mapping_of_paper_point']['A_minus'])} | "
        f"{_fmt(ex['exact_mapping_of_paper_point']['P'])} | |"
    )
    active = ", ".join(f"{k}: {v}" for k, v in nlp["active"].items())
    lines.append(
        f"Where the optimum sits: {active} (spread of J over the P* axis at the grid "
        f"optimum: {d['grid']['J_spread_over_Pstar']:.1e})."
    )
    if result.settings.objective.reference == "equilibrium":
        lines.append(
            "Why ours differs from the paper's: under our objective (free response measured "
            "from its rest point, normalized by its initial Q-norm, starts at rest) the "
            "overshoot falls monotonically with D* (more damping, less transient growth of "
            "the Q-norm). No constraint bounds D*, so the optimum sits on the D* search "
            "limit. The overshoot rises with A*, so without existence A* sits on its lower "
            "bound. It is flat in P*, because the free response contains no P*, and the "
            "tie-break toward low supply pressure puts P* on the disturbance-holding limit. "
            "There (A* = 1/2) the design's own test response reaches the end stop at "
            "f* = 0.002, so the existence constraint moves A* up (the IPOPT line above gives "
            "its unconstrained optimum). The paper's point is not a minimizer of this "
            "objective."
        )
    op = ex["origin_reading"]
    lines.append(
        "The paper's numbers fit the literal reading, x̄ = φ[θ, x(0), 0] measured from the "
        "origin. (1) Along D* at (A*, P*) = (0.75, 0.028) that overshoot stops improving "
        f"at D* ≈ {_fmt(op['plateau_onset_Dstar'], 3)} (the paper has 4.1; the linear "
        f"critical damping is D*_c = {_fmt(ex['critical_damping_at_paper_Astar'], 3)}), because "
        "beyond it the maximum sits at t → ∞. (2) At that D* the best (A*, P*) on an "
        f"11 × 11 grid is ({', '.join(_fmt(v) for v in op['best_Astar_Pstar_at_onset'] or [])}): the largest A* (A- <= 0.0016 "
        f"gives A* <= {_fmt(ex['Astar_max_from_A_minus_constraint'], 3)}; the paper has 0.75) "
        "and the smallest P* that holds the disturbance. (3) The holding limit at "
        f"A* = 0.75 is P* >= {_fmt(ex['holding_Pstar_min_at_paper_Astar'], 3)}, whose next "
        f"value on the paper's P* grid is {_fmt(ex['first_paper_grid_Pstar_above_holding'], 3)} "
        "(the paper has 0.028). The paper's physical numbers are rounded at the 5 % level: "
        f"D* = 4.1 implies L/M = {_fmt(ex['exact_mapping_of_paper_point']['L_over_M'], 3)} "
        f"(paper 0.144), and P* = 0.028 implies "
        f"P = {_fmt(ex['exact_mapping_of_paper_point']['P'], 3)} Pa (paper 14e6)."
    )
    s2d = d["step2_design"]
    lines.append(
        f"**Step 2** at the {s2d['kind']} design θ = (M, D, L, A+, A-, b, C, P) = "
        f"({', '.join(_fmt(v) for v in s2d['theta'])}), whose groups are "
        f"({', '.join(_fmt(v) for v in s2d['theta_star'])}): F*_max = {_fmt(d['Fstar_max'])} "
        f"(at the paper's (4.1, 0.75, 0.028): {_fmt(d['Fstar_max_by_point']['paper_theta_star'])}; "
        f"printed 'about 1.82'), i.e. F_max = {_fmt(s2d['F_max'])}. "
        "Undershoot U = the largest excursion of s past its start opposite to the push, "
        "over the whole horizon as the paper measures it, and beside it up to the escape "
        "from Ω (marked *: the response leaves Ω; past that it lies outside the model's "
        "domain)."
    )
    rows = [
        "| F | F* | F* < F*_max | U nominal [mm] | U nominal until escape [mm] | U linear [mm] | "
        "U linear until escape [mm] | nominal in Omega (+F_d) | "
        "linear in Omega (+F_d) | max p-/P nominal | nominal in Omega (-F_d) | linear in Omega (-F_d) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in d["cases"]:
        o = c["opposite_direction"]
        rn = c["region_nominal"]
        rows.append(
            f"| {_fmt(c['F'])} | {_fmt(c['Fstar'])} | {c['Fstar_below_bound']} | "
            f"{c['undershoot_nominal_mm']:.4g} | "
            f"{c['undershoot_nominal_until_escape_mm']:.4g}"
            f"{'' if rn['stays_in_omega'] else ' *'} | "
            f"{c['undershoot_linear_mm']:.4g} | "
            f"{c['undershoot_linear_until_escape_mm']:.4g}"
            f"{'' if c['region_linear']['stays_in_omega'] else ' *'} | "
            f"{rn['stays_in_omega']} ({rn['exit_face'] or '-'}) | "
            f"{c['region_linear']['stays_in_omega']} ({c['region_linear']['exit_face'] or '-'}) | "
            f"{rn['p_minus_max_over_P']:.4f} | {o['region_nominal']['stays_in_omega']} | "
            f"{o['region_linear']['stays_in_omega']} |"
        )
    lines.append("\n".join(rows))
    ss = d["small_scale"]
    lines.append(
        f"**Step 3** (M = {_fmt(ss['M'])} kg, same D*, A*, P*, F*, f*_d): L = {_fmt(ss['L'])} m, "
        f"A- = {_fmt(ss['A_minus'])} m^2, C = {_fmt(ss['C'])}, P = {_fmt(ss['P'])} Pa, "
        f"F = {', '.join(_fmt(g) for g in ss['gains'])} (derived), F_d = {_fmt(ss['F_d'])} N. "
        f"Largest relative difference of the nondimensional responses (both models, both "
        f"gains): {d['similarity_max_error']:.2e}."
        + (
            " Note: "
            + "; ".join(ss["constraint_violations"])
            + " (the constraints are the large scale's)."
            if ss["constraint_violations"]
            else ""
        )
    )
    for p in figure_paths:
        if str(p).endswith(".png"):
            lines.append(f"![Figure 6]({Path(p).name})")
    del s1
    return "\n\n".join(lines)


def write_design_outputs(result: DesignResult, out_dir) -> dict:
    """Write ``design.json``, ``design.md`` and Figure 6 (PNG, PDF) into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = figure6(result, out)
    (out / "design.json").write_text(json.dumps(result.as_dict(), indent=2))
    (out / "design.md").write_text(
        "# Remark 3: scaling design\n\n" + design_report_markdown(result, figs) + "\n"
    )
    return {"json": out / "design.json", "markdown": out / "design.md", "figures": figs}


def add_report_section(builder, ctx) -> None:
    """Report hook for ``symhyd reproduce`` (found by :func:`symhyd.report.builder.report_hooks`).

    Runs the design workflow (``DesignSettings.quick()`` when ``ctx.quick``), writes
    Figure 6 into ``<out>/figures`` and ``design.json`` into ``<out>``, adds a section,
    and stores the JSON summary in ``ctx.results["design"]``.
    """
    log = getattr(ctx, "log", None)
    settings = DesignSettings.quick() if getattr(ctx, "quick", False) else DesignSettings()
    result = run_design(settings, log=log)
    out = Path(ctx.out_dir)
    figs = figure6(result, out / "figures")
    (out / "design.json").write_text(json.dumps(result.as_dict(), indent=2))
    builder.section("Remark 3: scaling design (Figure 6)", design_report_markdown(result))
    png = [p for p in figs if str(p).endswith(".png")]
    if png:
        builder.add_figure(
            png[0],
            "Figure 6: step-disturbance responses at large and small scale, both models, "
            "both gains; bottom row: the two scales in nondimensional coordinates.",
        )
    ctx.results["design"] = result.as_dict()
