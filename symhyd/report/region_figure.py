"""Figure of a design region: one panel per P* plane, (D*, A*) axes, region shaded."""

from __future__ import annotations

import math

import numpy as np

from symhyd.report.figures import _agg, save_figure

__all__ = ["region_figure"]

_AXIS_LABELS = {
    "Dstar": "D* = D sqrt(L/(M b A+)) [-]",
    "Astar": "A* = A-/A+ [-]",
    "Pstar": "P* = P/b [-]",
}


def region_figure(result, out_dir, stem: str = "design_region", resolution: int = 90) -> list:
    """Draw the region of a :class:`symhyd.design.region.RegionResult`; PNG and PDF.

    Each panel is one P* plane of the map. Shaded: where every interpolated margin is
    >= 0 (the region between the nodes); dots: grid nodes meeting the target in the file,
    crosses: nodes failing it; diamonds: points simulated directly (green: agrees with the
    map, red: disagrees); star: the user's cylinder, in the panel of the nearest P*. With
    fixed parameters, a secondary axis gives the physical value each group fixes.
    """
    plt = _agg()
    mm = result.model
    g0, g1, g2 = mm.group_axes
    D, A, P = (np.asarray(result.axes[g], dtype=float) for g in (g0, g1, g2))
    n = len(P)
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.2 * rows + 0.8), squeeze=False)
    dd = np.linspace(D[0], D[-1], resolution) if len(D) > 1 else D
    aa = np.linspace(A[0], A[-1], resolution) if len(A) > 1 else A
    DD, AA = np.meshgrid(dd, aa, indexing="ij")
    user_k = None
    if result.user and result.user.get("groups"):
        user_k = int(np.argmin(np.abs(P - result.user["groups"][g2])))
    fams = result.families
    for k, pv in enumerate(P):
        ax = axes[k // cols][k % cols]
        pts = np.column_stack([DD.ravel(), AA.ravel(), np.full(DD.size, pv)])
        inside = result.contains(pts).reshape(DD.shape)
        if len(D) > 1 and len(A) > 1:
            ax.contourf(
                DD, AA, inside.astype(float), levels=[0.5, 1.5], colors=["tab:green"], alpha=0.3
            )
            ax.contour(
                DD, AA, inside.astype(float), levels=[0.5], colors=["tab:green"], linewidths=1.0
            )
        Dn, An = np.meshgrid(D, A, indexing="ij")
        m = result.node_mask[:, :, k]
        ax.plot(Dn[m], An[m], "o", ms=3, color="tab:green", label="node meets target")
        ax.plot(Dn[~m], An[~m], "x", ms=3, color="0.55", label="node fails")
        for c in result.confirmations:
            if abs(c["point"][g2] - pv) <= 1e-12 * max(abs(pv), 1.0):
                ok = c["agrees"]
                ax.plot(
                    c["point"][g0], c["point"][g1], "D", ms=5, mfc="none",
                    color="tab:blue" if ok else "tab:red",
                    label="simulated: agrees with map" if ok else "simulated: disagrees",
                )  # fmt: skip
        for c in result.crossings:
            q = c.point_direct
            if q and abs(q[g2] - pv) <= 1e-12 * max(abs(pv), 1.0):
                ax.plot(q[g0], q[g1], "+", ms=8, mew=1.5, color="k",
                        label="boundary located by direct simulation")  # fmt: skip
        near = (result.user or {}).get("nearest_in_region")
        if near and abs(near["groups"][g2] - pv) <= 1e-12 * max(abs(pv), 1.0):
            ax.plot(near["groups"][g0], near["groups"][g1], "*", ms=11, mfc="none", mec="tab:orange",
                    mew=1.5, label="nearest point of the region")  # fmt: skip
        if user_k == k:
            ug = result.user["groups"]
            ax.plot(
                ug[g0], ug[g1], "*", ms=13, color="tab:orange", mec="k",
                label=f"your cylinder (P* = {ug[g2]:.4g}, nearest plane)",
            )  # fmt: skip
        title = f"{g2.replace('star', '*')} = {pv:.4g}"
        if fams and fams["free_monomials"].get(g2):
            lab = fams["free_monomials"][g2]
            val = mm.physical_family({g0: D[0], g1: A[0], g2: pv}, fams["fixed"])[lab]
            title += f"  ({lab} = {val:.3g} {fams['units'][lab]})"
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(_AXIS_LABELS.get(g0, g0), fontsize=8)
        ax.set_ylabel(_AXIS_LABELS.get(g1, g1), fontsize=8)
        ax.tick_params(labelsize=7)
        if fams:
            _secondary(ax, mm, fams, g0, g1, g2, pv, D, A)
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    handles, labels = [], []
    for k in range(n):
        h, lab = axes[k // cols][k % cols].get_legend_handles_labels()
        for hh, ll in zip(h, lab, strict=True):
            if ll not in labels:
                handles.append(hh)
                labels.append(ll)
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
    target = "; ".join(result.target)
    fig.suptitle(f"design region: {target}\n(map {result.source})", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 0.95))
    return save_figure(fig, out_dir, stem)


def _secondary(ax, mm, fams, g0, g1, g2, pv, D, A) -> None:
    # A group g that fixes one free monomial m = c g^e (the rest held) is monotone in it.
    fixed = fams["fixed"]
    for axis, g, point in (("x", g0, {g1: A[0], g2: pv}), ("y", g1, {g0: D[-1], g2: pv})):
        lab = fams["free_monomials"].get(g)
        if not lab:
            continue
        c = mm.physical_family({**point, g: 1.0}, fixed)[lab]
        e = math.log(mm.physical_family({**point, g: math.e}, fixed)[lab] / c)
        funcs = (
            lambda v, c=c, e=e: c * np.abs(v) ** e,
            lambda m, c=c, e=e: (np.abs(m) / c) ** (1 / e),
        )
        if axis == "x":
            sec = ax.secondary_xaxis("top", functions=funcs)
            sec.set_xlabel(f"{lab} [{fams['units'][lab]}]", fontsize=7)
        else:
            sec = ax.secondary_yaxis("right", functions=funcs)
            sec.set_ylabel(f"{lab} [{fams['units'][lab]}]", fontsize=7)
        sec.tick_params(labelsize=6)
