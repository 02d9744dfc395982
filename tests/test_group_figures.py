"""``symhyd figures`` on a generic sweep file of 1, 2 and 3 group axes (matplotlib objects).

The files are written here, by hand, in the generic sweep's schema (its attributes name the
groups, their formulas and the FIT outputs), with values that are known functions of the
node: existence where c* + d* > 0.1, FIT(q) = 100 c* - 10 k2*, so what each panel must show
is worked out here, not by the code under test.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
pytest.importorskip("matplotlib")

GROUPS = {
    "cstar": {"parameter": "c", "label": "c*", "formula": "c/(sqrt(k)*sqrt(m))"},
    "dstar": {"parameter": "d", "label": "d*", "formula": "d/(sqrt(k)*sqrt(m))"},
    "k2star": {"parameter": "k2", "label": "k2*", "formula": "k2/k"},
}
AXES = {"cstar": [0.02, 0.16, 0.3], "dstar": [0.0, 0.2], "k2star": [0.0, 0.15, 0.3]}
FREQS = [0.1, 0.16]


def _file(tmp_path, axes=AXES):
    coords = {**{k: np.asarray(v, float) for k, v in axes.items()}, "freq": np.asarray(FREQS)}
    dims = list(coords)
    mesh = dict(zip(dims, np.meshgrid(*coords.values(), indexing="ij"), strict=True))
    c, d = mesh.get("cstar", 0.0), mesh.get("dstar", 0.0)
    k2 = mesh.get("k2star", 0.0)
    exists = (c + d > 0.1) & np.ones_like(mesh["freq"], bool)
    ds = xr.Dataset(
        {
            "exists": (dims, exists.astype(np.int8)),
            "fit_q": (dims, 100 * c - 10 * k2 + 0 * mesh["freq"]),
            "fit_v": (dims, np.full(exists.shape, 50.0)),
        },
        coords=coords,
        attrs={
            "model": "three_groups",
            "groups": json.dumps({k: GROUPS[k] for k in axes}),
            "fit_outputs": json.dumps(["q", "v"]),
            "fit_variables": json.dumps(["fit_q", "fit_v"]),
            "card": json.dumps({"unity": ["m", "k", "L"]}),
        },
    )
    path = tmp_path / "g.nc"
    ds.to_netcdf(path, engine="netcdf4")
    return path


def _panels(fig):
    # colour bars are axes too: the panels are the ones with a mesh or a line of data
    return [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]


def test_three_axes_one_row_per_pair_others_sliced_at_the_named_value(tmp_path):
    from symhyd.report.group_figures import group_figure, open_group_sweep

    ds, _, _ = open_group_sweep(_file(tmp_path))
    fig = group_figure(ds, 0.16)
    panels = _panels(fig)
    assert len(panels) == 3 * 3  # 3 pairs of 3 axes x (existence, FIT q, FIT v)
    pairs = [("c*", "d*"), ("c*", "k2*"), ("d*", "k2*")]
    sliced = ["k2* = 0.15", "d* = 0.2", "c* = 0.16"]  # the middle node of the third axis
    for i, ax in enumerate(panels):
        x, y = pairs[i // 3]
        assert ax.get_xlabel() == f"{x} [1]" and ax.get_ylabel() == f"{y} [1]"
        assert sliced[i // 3] in ax.get_title()
    titles = [ax.get_title().split("\n")[0] for ax in panels[:3]]
    assert titles == ["numerical existence", "FIT of q [%]", "FIT of v [%]"]
    # Row 2 (c*, k2*) at d* = 0.2, FIT(q) panel: rows over k2*, columns over c*.
    mesh = panels[4].collections[0]
    c, k2 = np.meshgrid(AXES["cstar"], AXES["k2star"])
    np.testing.assert_allclose(np.asarray(mesh.get_array()).reshape(3, 3), 100 * c - 10 * k2)
    # Row 1 (c*, d*) at k2* = 0.15: c* = 0.02, d* = 0 escapes -> white (masked) FIT cell.
    fit = np.ma.masked_invalid(panels[1].collections[0].get_array()).reshape(2, 3)
    assert fit.mask[0, 0] and not fit.mask[1, 0]
    ex = np.asarray(panels[0].collections[0].get_array()).reshape(2, 3)
    np.testing.assert_array_equal(ex, [[0, 1, 1], [1, 1, 1]])
    sup = fig._suptitle.get_text()
    assert "f* = 0.16 [1]" in sup and "c* = c/(sqrt(k)*sqrt(m))" in sup and "m, k, L" in sup
    cbar_labels = [ax.get_yticklabels() for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert [t.get_text() for t in cbar_labels[0]] == ["escapes", "exists"]


def test_two_axes_one_row_and_one_axis_lines(tmp_path):
    from symhyd.report.group_figures import group_figure, group_line_figure, open_group_sweep

    two = {"cstar": AXES["cstar"], "dstar": AXES["dstar"], "k2star": [0.3]}
    ds, _, _ = open_group_sweep(_file(tmp_path, two))
    panels = _panels(group_figure(ds, 0.1))
    assert len(panels) == 3
    assert all("k2* = 0.3 (held)" in ax.get_title() for ax in panels)
    one = tmp_path / "one"
    one.mkdir()
    ds1, _, _ = open_group_sweep(_file(one, {"cstar": AXES["cstar"], "k2star": [0.3]}))
    fig = group_line_figure(ds1)
    panels = _panels(fig)
    assert len(panels) == 3
    assert {ax.get_xlabel() for ax in panels} == {"c* [1]"}
    assert [ax.get_ylabel() for ax in panels] == [
        "numerical existence [1]",
        "FIT of q [%]",
        "FIT of v [%]",
    ]
    # one line per f*, FIT(q) = 100 c* - 3 where it exists (c* > 0.1), else not drawn
    lines = panels[1].get_lines()
    assert [ln.get_label() for ln in lines] == ["f* = 0.1", "f* = 0.16"]
    y = lines[0].get_ydata()
    assert np.isnan(y[0]) and y[1:] == pytest.approx([13.0, 27.0])


def test_figures_command_writes_one_file_per_frequency(tmp_path):
    from symhyd.cli import main

    path = _file(tmp_path)
    out = tmp_path / "figs"
    assert main(["figures", "--results", str(path), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "groups_f0.1.pdf",
        "groups_f0.1.png",
        "groups_f0.16.pdf",
        "groups_f0.16.png",
    ]


def test_the_map_reader_takes_the_fit_variables_the_file_names(tmp_path):
    """A card names a FIT variable (fit_force for the output f); the explorer's and the map
    tools' reader must read that variable, not fit_<output>."""
    from symhyd.design.group_map import GroupMap

    ds = xr.open_dataset(_file(tmp_path), engine="netcdf4").load()
    ds = ds.rename({"fit_q": "fit_force"})
    ds.attrs.update(fit_outputs=json.dumps(["f", "v"]), fit_variables='["fit_force", "fit_v"]')
    g = GroupMap.from_dataset(ds, "m.nc")
    assert g.fit_outputs() == ("f", "v")
    assert g.variable("f") == g.variable("fit_force") == "fit_force"
    np.testing.assert_array_equal(g.data["fit_force"], ds["fit_force"].values)
