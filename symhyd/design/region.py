"""Inverse design charts: the region of the groups that meets a target, read from a sweep map.

The map is the paper's (D*, A*, P*) file or a generic sweep file of any model, over all
of its card's groups (:mod:`symhyd.design.group_map`; the model from
:func:`symhyd.design.map_file.map_model_for`). A *target* (:mod:`symhyd.design.target`)
is a list of requirements over ranges of f*:

* ``exists`` at every f* of the map in [f_lo, f_hi];
* the FIT of an output (``force``, ``p_plus``, ``p_minus``, ``s`` for the paper's map, the
  card's FIT outputs for a generic one) >= a threshold [%] at every f* in [f_lo, f_hi].

:func:`design_region` evaluates it

1. at the grid nodes, straight from the file (no interpolation): the node mask;
2. between the nodes, from the interpolated map (:class:`symhyd.design.group_map.GroupMap`).
   Every requirement gives a margin (interpolated FIT - threshold, interpolated existence
   indicator - 1/2) that is linear along a grid edge, so where an edge joins a node in the
   region to a node outside, the boundary crossing is the first zero of the smallest margin,
   found exactly (:func:`boundary_crossings`);
3. the map only resolves the boundary to within a grid cell, so a few crossings are
   confirmed by direct simulation, a quarter of the edge inside and outside
   (:func:`confirm_crossings`); the output lists every simulated point;
4. mapped to physical parameter families for the parameters the user fixes (Remark 3 fixes
   D, A+ and b; with M free, D* fixes L/M, A* fixes A- and P* fixes P): for every (A*, P*)
   line of the grid, the intervals of D* in the region and the physical intervals they imply.
   For a map of other than three axes (or with ``along``), the same per grid line along
   one swept axis (``lines`` instead of ``planes``).

The figure is :func:`symhyd.report.region_figure.region_figure`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

import numpy as np

from symhyd.design.group_map import GroupMap, json_ready
from symhyd.design.map_model import MapModel
from symhyd.design.region_families import physical_families, physical_families_along
from symhyd.design.target import Target
from symhyd.errors import ParameterError

__all__ = [
    "DEFAULT_CONFIRM",
    "DEFAULT_BISECTIONS",
    "Crossing",
    "RegionResult",
    "design_region",
    "boundary_crossings",
    "confirm_crossings",
    "meets_target_directly",
    "meets_target_many",
]

#: Boundary crossings confirmed by direct simulation, and bisection steps on each.
DEFAULT_CONFIRM = 4
DEFAULT_BISECTIONS = 5


@dataclass
class Crossing:
    """A region boundary between two adjacent nodes, interpolated on the grid edge."""

    axis: str
    inside_node: dict
    outside_node: dict
    point: dict
    binding: str
    confirmations: list = field(default_factory=list)
    point_direct: dict | None = None
    direct_bracket: float | None = None


@dataclass
class RegionResult:
    """What :func:`design_region` computed (``as_dict`` is the JSON form)."""

    source: str
    target: list
    axes: dict
    node_mask: np.ndarray
    crossings: list
    confirmations: list
    families: dict | None
    user: dict | None
    refine_command: str | None = None
    model: MapModel = field(repr=False, default=None)
    gmap: GroupMap = field(repr=False, default=None)
    terms: list = field(repr=False, default_factory=list)

    @property
    def count(self) -> int:
        return int(self.node_mask.sum())

    def contains(self, points) -> np.ndarray:
        """Interpolated membership of points (N x 3)."""
        return region_margin(self.gmap, self.terms, points) >= 0

    def as_dict(self) -> dict:
        names = list(self.axes)
        nodes = [
            dict(
                zip(
                    names,
                    (float(self.axes[n][i]) for n, i in zip(names, idx, strict=True)),
                    strict=True,
                )
            )
            for idx in zip(*np.nonzero(self.node_mask), strict=True)
        ]
        return json_ready(
            {
                "results": self.source,
                "target": self.target,
                "axes": {k: list(map(float, v)) for k, v in self.axes.items()},
                "nodes_in_region": len(nodes),
                "nodes_total": int(self.node_mask.size),
                "region_nodes": nodes,
                "node_mask": self.node_mask.astype(int).tolist(),
                "crossings": [asdict(c) for c in self.crossings],
                "confirmations": self.confirmations,
                "confirmed": all(c["agrees"] for c in self.confirmations),
                "families": self.families,
                "user": self.user,
                "refine_command": self.refine_command,
            }
        )


# ---- evaluation -------------------------------------------------------------------
def node_mask(gmap: GroupMap, terms) -> np.ndarray:
    """Nodes meeting every (requirement, f*) from the file's values (NaN FIT fails)."""
    mask = np.ones(tuple(len(a) for a in gmap.axes), dtype=bool)
    for r, f in terms:
        m = gmap.node_margin(r.quantity, f, r.threshold)
        mask &= np.nan_to_num(m, nan=-1.0) >= 0
    return mask


def _margins(gmap: GroupMap, terms, points) -> np.ndarray:
    """Interpolated margins, one column per term; NaN (undefined) counts as failing."""
    cols = [gmap.margin(r.quantity, f, points, r.threshold) for r, f in terms]
    return np.nan_to_num(np.column_stack(cols), nan=-1.0)


def region_margin(gmap: GroupMap, terms, points) -> np.ndarray:
    """min over the terms of the interpolated margin: >= 0 inside the region."""
    return _margins(gmap, terms, points).min(axis=1)


def boundary_crossings(gmap: GroupMap, terms, mask, mm: MapModel) -> list[Crossing]:
    """Every grid edge from a node in the region to one outside, with its crossing point."""
    out = []
    axes = gmap.axes
    shape = mask.shape
    nd = len(axes)
    for ax in range(nd):
        if shape[ax] < 2:
            continue
        a = np.moveaxis(mask, ax, 0)
        for i in range(shape[ax] - 1):
            diff = np.argwhere(a[i] != a[i + 1])
            for rest in diff:
                idx0 = [int(v) for v in rest]
                n1 = idx0[:]
                n1.insert(ax, i)
                n2 = idx0[:]
                n2.insert(ax, i + 1)
                inside, outside = (n1, n2) if mask[tuple(n1)] else (n2, n1)
                p_in = np.array([axes[k][inside[k]] for k in range(nd)])
                p_out = np.array([axes[k][outside[k]] for k in range(nd)])
                m_in = _margins(gmap, terms, [p_in])[0]
                m_out = _margins(gmap, terms, [p_out])[0]
                # Each margin is linear along the edge: its zero is at t = m_in/(m_in - m_out).
                ts = [
                    (mi / (mi - mo), k)
                    for k, (mi, mo) in enumerate(zip(m_in, m_out, strict=True))
                    if mo < 0 <= mi
                ]
                t, k = min(ts) if ts else (0.5, 0)
                r, f = terms[k]
                out.append(
                    Crossing(
                        axis=mm.group_axes[ax],
                        inside_node=_gd(mm, p_in),
                        outside_node=_gd(mm, p_out),
                        point=_gd(mm, p_in + t * (p_out - p_in)),
                        binding=f"{r.label().split(' at every')[0]} at f* = {f:g}",
                    )
                )
    return out


def _gd(mm: MapModel, p) -> dict:
    return {g: float(v) for g, v in zip(mm.group_axes, p, strict=True)}


def meets_target_directly(
    mm: MapModel, point: Mapping, terms, settings: Mapping
) -> tuple[bool, list]:
    """Simulate the point at every f* of the terms; (met, failed requirement labels)."""
    return meets_target_many(mm, [point], terms, settings)[0]


def meets_target_many(mm: MapModel, points, terms, settings: Mapping) -> list[tuple[bool, list]]:
    """:func:`meets_target_directly` at each of ``points``: every point at every f* of the
    terms in one :meth:`MapModel.run_points` call (one C call for a card's experiment; each
    point's result is the one it gives alone).

    Parameters
    ----------
    mm : MapModel
    points : sequence of mapping
        Group points keyed by axis name.
    terms : sequence of (Requirement, float)
        The target's requirements, each at one f*.
    settings : mapping
        Options of the experiment (:meth:`GroupMap.settings`).

    Returns
    -------
    list of (bool, list of str)
        Per point: met, and the labels of the requirements it fails.

    Examples
    --------
    >>> from symhyd.design.map_model import map_model
    >>> from symhyd.design.region import meets_target_many
    >>> from symhyd.design.target import parse_requirement
    >>> req = parse_requirement("exists", "0.001")
    >>> meets_target_many(map_model(), [{"Dstar": 0.0006, "Astar": 0.5, "Pstar": 0.07}],
    ...                   [(req, 0.001)], {})
    [(False, ['exists at f* = 0.001'])]
    """
    points = list(points)
    fs = list(dict.fromkeys(f for _, f in terms))
    runs = mm.run_points([p for p in points for _ in fs], fs * len(points), **settings)
    out = []
    for i in range(len(points)):
        res_of = dict(zip(fs, runs[i * len(fs) : (i + 1) * len(fs)], strict=True))
        failed = []
        for r, f in terms:
            res = res_of[f]
            if r.quantity == "exists":
                ok = bool(res.exists)
            else:
                v = res.fit.get(r.quantity)
                ok = v is not None and math.isfinite(float(v)) and float(v) >= r.threshold
            if not ok:
                failed.append(f"{r.quantity} at f* = {f:g}")
        out.append((not failed, failed))
    return out


def confirm_crossings(
    mm: MapModel,
    gmap: GroupMap,
    terms,
    crossings,
    n: int,
    near=None,
    fraction: float = 0.25,
    bisections: int = DEFAULT_BISECTIONS,
) -> list[dict]:
    """Direct simulation on both sides of up to ``n`` crossings.

    The crossings nearest to ``near`` (the user's cylinder, in groups) come first, the rest
    are spread evenly over the list. On each, the points a ``fraction`` of the edge inside
    and outside the interpolated crossing are simulated at every f* of the target. Then
    ``bisections`` direct simulations between the two nodes locate the boundary on that
    edge (``point_direct``, to within ``direct_bracket`` of the edge length).
    """
    if n <= 0 or not crossings:
        return []
    order = list(range(len(crossings)))
    if near is not None:
        # A one-valued axis has no cell: measure it in its own units (1e-300 overflowed).
        scale = np.array(gmap.cell_size())
        scale[scale == 0] = 1.0
        order.sort(
            key=lambda i: float(np.linalg.norm((_arr(mm, crossings[i].point) - near) / scale))
        )
        pick = order[: max(1, n // 2)]
        rest = [i for i in order if i not in pick]
    else:
        pick, rest = [], order
    k = n - len(pick)
    if k > 0 and rest:
        pick += [
            rest[int(j)]
            for j in np.unique(np.linspace(0, len(rest) - 1, min(k, len(rest))).round())
        ]
    settings = gmap.settings()
    # Both sides of every crossing in one call, then each bisection step of all crossings in
    # one call: the same points as crossing by crossing, in 1 + ``bisections`` calls.
    sides = []
    for i in pick:
        c = crossings[i]
        a, b, x = (_arr(mm, c.inside_node), _arr(mm, c.outside_node), _arr(mm, c.point))
        step = fraction * (b - a)
        for side, p in (("inside", x - step), ("outside", x + step)):
            p = np.clip(p, np.minimum(a, b), np.maximum(a, b))
            sides.append((i, side, _gd(mm, p)))
    verdicts = meets_target_many(mm, [pt for _, _, pt in sides], terms, settings)
    out = []
    for (i, side, pt), (met, failed) in zip(sides, verdicts, strict=True):
        rec = {
            "crossing": i,
            "side": side,
            "point": pt,
            "predicted_in_region": side == "inside",
            "direct_in_region": met,
            "failed": failed,
            "agrees": met == (side == "inside"),
        }
        crossings[i].confirmations.append(rec)
        out.append(rec)
    _bisect(mm, terms, settings, [crossings[i] for i in pick], bisections)
    return out


def _bisect(mm, terms, settings, cs, steps: int) -> None:
    # The nodes' verdicts come from the file; between them, halve each crossing's bracket
    # directly (all crossings' midpoints of a step in one call).
    ends = [(_arr(mm, c.inside_node), _arr(mm, c.outside_node)) for c in cs]
    lo, hi = np.zeros(len(cs)), np.ones(len(cs))
    for _ in range(int(steps)):
        mid = 0.5 * (lo + hi)
        pts = [_gd(mm, a + m * (b - a)) for (a, b), m in zip(ends, mid, strict=True)]
        met = np.array([v[0] for v in meets_target_many(mm, pts, terms, settings)], dtype=bool)
        lo, hi = np.where(met, mid, lo), np.where(met, hi, mid)
    for c, (a, b), l, h in zip(cs, ends, lo, hi, strict=True):
        c.point_direct = _gd(mm, a + 0.5 * (l + h) * (b - a))
        c.direct_bracket = float(h - l)


def _arr(mm: MapModel, d: Mapping) -> np.ndarray:
    return np.array([d[g] for g in mm.group_axes], dtype=float)


def _nearest(mm, gmap, terms, mask, crossings, near, theta, fixed) -> dict | None:
    """The region point nearest to the user's groups (in grid cells), and what it means.

    Candidates are the nodes in the region and the inside ends of the crossings' located
    boundaries; the nearest is simulated directly. Physically: with fixed parameters, the
    free monomials it fixes; without, the user's cylinder with each group's own parameter
    re-solved (:meth:`MapModel.physical_from_groups`).
    """
    cand = [np.array(p) for p in itertools.product(*gmap.axes)]
    cand = [p for p, m in zip(cand, mask.ravel(), strict=True) if m]
    # The inside end of each located bracket (its last point simulated in the region), not
    # its middle, which may lie outside.
    cand += [
        _arr(mm, c.point_direct)
        - 0.5 * c.direct_bracket * (_arr(mm, c.outside_node) - _arr(mm, c.inside_node))
        for c in crossings
        if c.point_direct
    ]
    if not cand:
        return None
    scale = np.array([c if c > 0 else 1.0 for c in gmap.cell_size()])
    best = min(cand, key=lambda p: float(np.linalg.norm((p - near) / scale)))
    g = _gd(mm, best)
    met, failed = meets_target_directly(mm, g, terms, gmap.settings())
    out = {"groups": g, "direct_in_region": met, "failed_direct": failed}
    if fixed:
        out["physical_family"] = mm.physical_family(g, fixed)
    else:
        own = mm.own_parameters()
        th = mm.physical_from_groups(g, theta)
        out["change"] = {own[k]: th[own[k]] for k in mm.group_axes}
    return out


# ---- the command's work -------------------------------------------------------------
def design_region(
    results,
    target: Target,
    *,
    fixed: Mapping[str, float] | None = None,
    theta: Mapping[str, float] | None = None,
    confirm: int = DEFAULT_CONFIRM,
    bisections: int = DEFAULT_BISECTIONS,
    model=None,
    along: str | None = None,
) -> RegionResult:
    """The region of the map meeting ``target`` (see the module docstring).

    Parameters
    ----------
    results : path or GroupMap
        A sweep file: the paper's D*A*P* file, or a generic sweep of any model.
    target : Target
    fixed : mapping, optional
        Parameters the user fixes [SI] (e.g. D, A+, b); the region is mapped to families
        of the others.
    theta : mapping, optional
        The user's current design [SI]: its groups are marked and checked.
    confirm : int
        Crossings to confirm by direct simulation (both sides each).
    bisections : int
        Direct simulations per confirmed crossing that locate the boundary on its edge.
    model : MapModel, ModelCard, str or None
        The map's model. A generic file names its own (``model`` must then agree); the
        paper's file defaults to the paper's cylinder.
    along : str, optional
        The axis along which the physical families give intervals (a group by
        coordinate, label or parameter name); default the first swept axis. With it, or
        for a map of other than three axes, the families come as ``lines``.

    Returns
    -------
    RegionResult

    Raises
    ------
    ParameterError
        A model that is not the map's, an ``along`` the map lacks, bad counts, a target
        the map cannot answer (one line each).

    Examples
    --------
    >>> import numpy as np
    >>> from symhyd.design.group_map import GroupMap
    >>> from symhyd.design.target import Target, parse_requirement
    >>> from symhyd.design.region import design_region
    >>> ax = (np.r_[1.0, 2.0], np.r_[0.5, 1.0], np.r_[0.01, 0.02])
    >>> ex = np.ones((2, 2, 2, 1)); ex[1] = 0.0
    >>> g = GroupMap(ax, np.r_[0.1], {"exists": ex})
    >>> res = design_region(g, Target((parse_requirement("exists", "0.1"),)), confirm=0)
    >>> res.count, len(res.crossings)
    (4, 4)
    """
    from symhyd.design.map_file import map_model_for

    gmap = results if isinstance(results, GroupMap) else GroupMap.open(results, "--results")
    mm = map_model_for(gmap, model)
    if along is not None:
        along = _axis_named(mm, gmap, along)
    if int(confirm) < 0:
        raise ParameterError(f"--confirm = {confirm!r} is out of range: need >= 0")
    if int(bisections) < 0:
        raise ParameterError(f"--bisections = {bisections!r} is out of range: need >= 0")
    terms = target.terms(gmap)
    mask = node_mask(gmap, terms)
    crossings = boundary_crossings(gmap, terms, mask, mm)
    user = None
    near = None
    if theta is not None:
        g = mm.group_values(theta)
        near = _arr(mm, g)
        inside = bool(gmap.inside([near])[0])
        user = {
            "theta": mm.theta_mapping(theta),
            "groups": g,
            "inside_map": inside,
            "in_region_map": bool(region_margin(gmap, terms, [near])[0] >= 0) if inside else None,
        }
    if fixed:
        mm.check_names(fixed, "fixed parameter")
        fixed = {n: float(v) for n, v in fixed.items()}
    confirmations = confirm_crossings(
        mm, gmap, terms, crossings, int(confirm), near, bisections=bisections
    )
    if user is not None:
        met, failed = meets_target_directly(mm, user["groups"], terms, gmap.settings())
        user["in_region_direct"] = met
        user["failed_direct"] = failed
        if not met:
            user["nearest_in_region"] = _nearest(
                mm, gmap, terms, mask, crossings, near, theta, fixed
            )
    fams = None
    if fixed and (along is not None or len(gmap.axes) != 3):
        fams = physical_families_along(mm, gmap, mask, crossings, fixed, along)
    elif fixed:
        fams = physical_families(mm, gmap, mask, crossings, fixed)
    refine = None
    bad = [crossings[c["crossing"]] for c in confirmations if not c["agrees"]]
    if bad:
        # A denser map over the cells whose boundary the map misplaces.
        pts = np.array([_arr(mm, n) for c in bad for n in (c.inside_node, c.outside_node)])
        refine = gmap.refine(pts.min(axis=0), pts.max(axis=0), sorted({f for _, f in terms}))
    return RegionResult(
        source=gmap.source,
        target=target.labels(),
        axes=dict(zip(mm.group_axes, gmap.axes, strict=True)),
        node_mask=mask,
        crossings=crossings,
        confirmations=confirmations,
        families=fams,
        user=user,
        refine_command=refine,
        model=mm,
        gmap=gmap,
        terms=terms,
    )


def _axis_named(mm: MapModel, gmap: GroupMap, text: str) -> str:
    """The axis ``text`` names: a coordinate (``cstar``), label (``c*``) or parameter."""
    key = str(text).strip()
    for g in mm.group_axes:
        par = (gmap.groups.get(g) or {}).get("parameter")
        if key in (g, mm.group_symbols.get(g), par):
            return g
    raise ParameterError(
        f"--along {key!r}: the map has no such axis; its groups are "
        + ", ".join(mm.group_symbols.get(g, g) for g in mm.group_axes)
    )
