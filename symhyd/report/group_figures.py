"""Figures of a sweep over any model's groups (``symhyd sweep --model FILE.py:NAME``).

A file of :func:`symhyd.experiment.generic_sweep.run_generic_sweep` records its axes (the
card's groups and ``freq``), the card's FIT outputs and the group formulas. Per test
frequency, :func:`group_figure` draws one row per pair of swept group axes and one column
per quantity: numerical existence (two colours, "exists" / "escapes"), then the FIT [%] of
each output (points without existence white, FIT clipped at -100 % on one shared scale, as
Figure 3). The groups not on a row's axes are sliced at their middle node (index n // 2 of
n nodes; a group of one value is held at it); each panel's title names the values
("sliced", "held"). A file with one swept group gets :func:`group_line_figure` instead:
existence and FIT against it, one line per f*.

Every axis names its quantity and unit: the groups and f* are nondimensional ([1]), FIT
is in %; the figure's title gives each group's formula in the model's parameters and the
unity set it is relative to.
"""

from __future__ import annotations

import json
from itertools import combinations
from pathlib import Path

import numpy as np

__all__ = [
    "group_figure",
    "group_line_figure",
    "is_group_sweep",
    "open_group_sweep",
    "write_group_figures",
]

#: FIT color scale [%] (as Figure 3's).
FIT_RANGE = (-100.0, 100.0)
#: Colours of "escapes" and "exists" in the existence panels.
EXISTENCE_COLORS = ("#d62728", "#9ecae1")


def is_group_sweep(path) -> bool:
    """Whether ``path`` is a readable NetCDF file written by the generic sweep."""
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return "groups" in ds.attrs and "fit_outputs" in ds.attrs and "freq" in ds.coords
    except Exception:  # noqa: BLE001 - not ours: the caller's own reader reports it
        return False


def open_group_sweep(path):
    """The dataset of a generic sweep file, loaded, with ``exists`` as bool.

    Returns
    -------
    (xarray.Dataset, dict, tuple of str)
        The dataset, the groups (coordinate -> parameter, label, formula) and the FIT outputs.
    """
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        ds = ds.load()
    ds["exists"] = ds["exists"].astype(bool)
    return ds, json.loads(ds.attrs["groups"]), tuple(json.loads(ds.attrs["fit_outputs"]))


def _quantities(ds, outputs):
    out = [("exists", "numerical existence", (0.0, 1.0))]
    # The file names each FIT's variable (the card's); older files: fit_<output>.
    names = json.loads(ds.attrs.get("fit_variables", "[]")) or [f"fit_{k}" for k in outputs]
    out += [(v, f"FIT of {k} [%]", FIT_RANGE) for k, v in zip(outputs, names, strict=True)]
    return out


def _axis_label(coord: str, groups: dict) -> str:
    return f"{groups.get(coord, {}).get('label', coord)} [1]"


def _legend_of_groups(ds, groups: dict) -> str:
    """``c* = c/(sqrt(k)*sqrt(m)), ...; unity set m, k, L``: what the axes mean."""
    text = ", ".join(f"{g['label']} = {g['formula']}" for g in groups.values())
    try:
        unity = json.loads(ds.attrs.get("card", "{}")).get("unity") or []
    except ValueError:
        unity = []
    if unity:
        text += f" (scaled by the unity set {', '.join(unity)})"
    return text


def _axes_of(ds):
    """(swept, held) group coordinates: axes of more than one value, and of one."""
    dims = [d for d in ds["exists"].dims if d != "freq"]
    return [d for d in dims if ds.sizes[d] > 1], [d for d in dims if ds.sizes[d] == 1]


def _fmt(v: float) -> str:
    return f"{float(v):.4g}"


def group_figure(ds, freq: float):
    """One f* of a generic sweep: a row per pair of swept groups, a column per quantity.

    Parameters
    ----------
    ds : xarray.Dataset
        A generic sweep file's dataset (:func:`open_group_sweep`), with at least two swept
        group axes.
    freq : float
        f* [1] (the nearest of the file's).

    Returns
    -------
    matplotlib.figure.Figure
        Panels in row-major order (pair, quantity); each panel's ``pcolormesh`` holds the
        file's values on the pair's nodes (rows over the y group), the other groups at the
        values named in the panel's title.

    Raises
    ------
    ValueError
        Fewer than two swept group axes.

    Examples
    --------
    >>> from symhyd.report.group_figures import group_figure, open_group_sweep
    >>> ds, _, _ = open_group_sweep("three.nc")  # doctest: +SKIP
    >>> len(group_figure(ds, 0.1).axes)  # doctest: +SKIP
    18
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap

    from symhyd.plotting import pyplot

    plt = pyplot()
    groups = json.loads(ds.attrs["groups"])
    outputs = tuple(json.loads(ds.attrs["fit_outputs"]))
    swept, held = _axes_of(ds)
    if len(swept) < 2:
        raise ValueError(f"group_figure needs two swept group axes, the file has {swept}")
    sel = ds.sel(freq=freq, method="nearest").isel({d: 0 for d in held})
    f = float(sel["freq"])
    label = {c: groups.get(c, {}).get("label", c) for c in ds["exists"].dims}
    quantities = _quantities(ds, outputs)
    pairs = list(combinations(swept, 2))
    fig, panels = plt.subplots(
        len(pairs),
        len(quantities),
        figsize=(3.5 * len(quantities), 3.1 * len(pairs) + 0.6),
        squeeze=False,
        layout="constrained",
    )
    ex_cmap = ListedColormap(list(EXISTENCE_COLORS))
    ex_norm = BoundaryNorm([-0.5, 0.5, 1.5], 2)
    fit_cmap = plt.get_cmap("viridis").with_extremes(bad="white")
    held_text = [f"{label[c]} = {_fmt(sel[c])} (held)" for c in held]
    for row, (a, b) in zip(panels, pairs, strict=True):
        rest = {c: sel[c].values[len(sel[c]) // 2] for c in swept if c not in (a, b)}
        plane = sel.sel(rest) if rest else sel
        where = [f"{label[c]} = {_fmt(v)} (sliced)" for c, v in rest.items()]
        where = ", ".join(where + held_text)
        for ax, (var, title, rng) in zip(row, quantities, strict=True):
            z = plane[var].transpose(b, a).values.astype(float)
            if var == "exists":
                im = ax.pcolormesh(
                    plane[a].values, plane[b].values, z, shading="nearest", cmap=ex_cmap,
                    norm=ex_norm,
                )  # fmt: skip
                cb = fig.colorbar(im, ax=ax, ticks=[0, 1])
                cb.ax.set_yticklabels(["escapes", "exists"])
            else:
                z = np.where(plane["exists"].transpose(b, a).values, np.clip(z, *rng), np.nan)
                im = ax.pcolormesh(
                    plane[a].values, plane[b].values, np.ma.masked_invalid(z), shading="nearest",
                    cmap=fit_cmap, vmin=rng[0], vmax=rng[1],
                )  # fmt: skip
                cb = fig.colorbar(im, ax=ax, extend="min")
                cb.set_label("FIT [%] (white: no existence)", fontsize=7)
            # The nodes themselves: the cells around them are only their neighbourhoods.
            xx, yy = np.meshgrid(plane[a].values, plane[b].values)
            ax.plot(xx.ravel(), yy.ravel(), ".", color="k", ms=2)
            ax.set_xlabel(_axis_label(a, groups))
            ax.set_ylabel(_axis_label(b, groups))
            ax.set_title(title + (f"\n{where}" if where else ""), fontsize=8)
            if np.all(plane[a].values > 0) and plane[a].values.max() / plane[a].values.min() > 20:
                ax.set_xscale("log")
            if np.all(plane[b].values > 0) and plane[b].values.max() / plane[b].values.min() > 20:
                ax.set_yscale("log")
    fig.suptitle(
        f"{ds.attrs.get('model', 'model')} at f* = {f:g} [1]: existence and FIT over each pair"
        f" of groups\n{_legend_of_groups(ds, groups)}",
        fontsize=9,
    )
    return fig


def group_line_figure(ds):
    """A generic sweep of one swept group: existence and FIT against it, one line per f*.

    Parameters
    ----------
    ds : xarray.Dataset
        A generic sweep file's dataset with at most one swept group axis.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per quantity (existence, then each FIT [%]).
    """
    from symhyd.plotting import pyplot

    plt = pyplot()
    groups = json.loads(ds.attrs["groups"])
    outputs = tuple(json.loads(ds.attrs["fit_outputs"]))
    swept, held = _axes_of(ds)
    if len(swept) > 1:
        raise ValueError(f"group_line_figure needs one swept group axis, the file has {swept}")
    a = swept[0] if swept else held[0]
    sel = ds.isel({d: 0 for d in held if d != a})
    label = {c: groups.get(c, {}).get("label", c) for c in ds["exists"].dims}
    quantities = _quantities(ds, outputs)
    x = sel[a].values
    fig, panels = plt.subplots(
        1, len(quantities), figsize=(3.6 * len(quantities), 3.6), squeeze=False,
        layout="constrained",
    )  # fmt: skip
    held_text = ", ".join(f"{label[c]} = {_fmt(sel[c])}" for c in held if c != a)
    for ax, (var, title, rng) in zip(panels[0], quantities, strict=True):
        for f in sel["freq"].values:
            s = sel.sel(freq=f)
            y = s[var].values.astype(float).reshape(-1)
            if var != "exists":
                y = np.where(s["exists"].values.reshape(-1), np.clip(y, *rng), np.nan)
            ax.plot(x, y, marker="o", ms=3, label=f"f* = {f:g}")
        ax.set_xlabel(_axis_label(a, groups))
        if var == "exists":
            ax.set_ylabel("numerical existence [1]")
            ax.set_yticks([0, 1], ["escapes", "exists"])
            ax.set_ylim(-0.1, 1.1)
        else:
            ax.set_ylabel(title)
        ax.set_title(title + (f"\n{held_text} (held)" if held_text else ""), fontsize=8)
        if var != "exists":
            ax.ticklabel_format(axis="y", useOffset=False)
        if np.all(x > 0) and x.max() / x.min() > 20:
            ax.set_xscale("log")
    panels[0][0].legend(fontsize=7)
    fig.suptitle(
        f"{ds.attrs.get('model', 'model')}: existence and FIT against {label[a]}"
        f"\n{_legend_of_groups(ds, groups)}",
        fontsize=9,
    )
    return fig


def write_group_figures(path, out: Path, dpi: int = 110) -> list[Path]:
    """Draw the figures of a generic sweep file into ``out`` (PNG and PDF).

    Parameters
    ----------
    path : path
        The sweep file.
    out : Path
        Existing output directory.
    dpi : int
        PNG resolution.

    Returns
    -------
    list of Path
        The files written: ``groups_f<f*>.{png,pdf}`` per f* (two or more swept groups),
        else ``groups.{png,pdf}``.
    """
    from symhyd.plotting import pyplot

    plt = pyplot()
    ds, _, _ = open_group_sweep(path)
    written: list[Path] = []

    def save(fig, stem):
        for ext in ("png", "pdf"):
            p = Path(out) / f"{stem}.{ext}"
            fig.savefig(p, dpi=dpi, bbox_inches="tight")
            written.append(p)
        plt.close(fig)

    swept, _ = _axes_of(ds)
    if len(swept) < 2:
        save(group_line_figure(ds), "groups")
        return written
    for f in ds["freq"].values:
        save(group_figure(ds, float(f)), f"groups_f{f:g}")
    return written
