"""What the explorer computes on a click: one point's responses, "my cylinder", the target.

Every number here comes from the toolkit's own commands' code paths:

* :func:`point_view` runs :func:`symhyd.paper.experiment.point.run_point` (what
  ``symhyd point --json`` prints: existence, t*_e, the face, the FITs) and
  :func:`symhyd.paper.experiment.point.time_responses` (the nominal and the linearized
  responses of every output);
* :func:`cylinder_view` places a physical θ with :func:`symhyd.identification.locate.locate`
  (what ``symhyd locate`` prints) and converts its responses to physical units with the
  scales of Proposition 1 (y = C(θ) X_s x*);
* :func:`perturbation_arrows` is Remark 2: θ_j -> θ_j (1 + δ) moves every group by
  (1 + δ)^e_gj, with e the exponents of the groups in θ
  (:func:`symhyd.symbolic.groups.perturbation_map`'s sensitivity);
* :func:`target_region` is ``symhyd design-region``'s node mask
  (:func:`symhyd.design.region.design_region`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache

import numpy as np

from symhyd.errors import ParameterError

__all__ = [
    "PointView",
    "CylinderView",
    "point_view",
    "cylinder_view",
    "perturbation_arrows",
    "target_region",
    "output_faces",
    "MAX_PLOT_POINTS",
    "PERTURBATION",
]

#: Samples per plotted curve (the responses are thinned to this for the browser).
MAX_PLOT_POINTS = 400

#: Relative change of one parameter drawn as a Remark 2 arrow.
PERTURBATION = 0.2


@dataclass
class PointView:
    """One point's experiment as the page shows it.

    Attributes
    ----------
    result : PointResult
        :func:`symhyd.paper.experiment.point.run_point`'s result (``symhyd point --json``).
    t, y, t_lin, y_lin : arrays
        Nominal and linearized responses (thinned to :data:`MAX_PLOT_POINTS`), t* and
        (N, n_outputs).
    outputs : list of (name, unit)
        The model's outputs, in column order.
    faces : list of list of (value, face name)
        Per output, the faces of Ω that bound it (nondimensional).
    server_ms : float
        Wall time of the two runs [ms].
    """

    result: object
    t: np.ndarray
    y: np.ndarray
    t_lin: np.ndarray
    y_lin: np.ndarray
    outputs: list
    faces: list
    server_ms: float = 0.0


@dataclass
class CylinderView:
    """A physical cylinder on the map (see :func:`cylinder_view`).

    Attributes
    ----------
    theta : dict
        Parameter -> SI value.
    groups : dict
        ``{"D*": .., "A*": .., "P*": ..}``.
    groups_line : str
        The line ``symhyd locate`` prints for them.
    scales : dict
        T_s, X_s[...], U_s [SI].
    point : PointView
        The experiment at the cylinder's groups.
    t_s : array
        Time [s]; ``y_phys``, ``y_lin_phys`` the outputs in SI units.
    faces_phys : list
        Per output, (value [SI], face name) of the faces of Ω.
    arrows : list of dict
        :func:`perturbation_arrows`.
    verdict : str
        ``symhyd locate``'s verdict at this f*.
    """

    theta: dict
    groups: dict
    groups_line: str
    scales: dict
    point: PointView
    t_s: np.ndarray
    y_phys: np.ndarray
    t_lin_s: np.ndarray
    y_lin_phys: np.ndarray
    faces_phys: list
    arrows: list = field(default_factory=list)
    verdict: str = ""


def _model():
    from symhyd.models import get

    return get("cylinder")


@cache
def _face_bounds(model):
    """Per affine face of Ω: (name, state index, bound as a function of θ)."""
    import sympy as sp

    from symhyd.numeric.domain import face_analysis

    out = []
    for f in face_analysis(model):
        if f.state is not None:
            out.append((f.name, f.state, sp.lambdify([model.theta], f.bound, "math")))
    return tuple(out)


def output_faces(model, theta, C) -> list:
    """Faces of Ω on each output: for an output that is one state times c (a row of C with one
    nonzero entry), every affine face bounding that state, at c times its bound.

    Parameters
    ----------
    model : PortHamiltonianModel
    theta : sequence of float
        Parameter values (θ_special for the nondimensional plots, θ [SI] for physical ones).
    C : array (n_outputs, n_states)
        Output matrix at ``theta`` (y = C x).

    Returns
    -------
    list of list of (float, str)
    """
    C = np.asarray(C, dtype=float)
    faces = _face_bounds(model)
    out = []
    for row in C:
        nz = np.flatnonzero(np.abs(row) > 0)
        if len(nz) != 1:
            out.append([])
            continue
        j = int(nz[0])
        out.append([(float(row[j] * fn(tuple(theta))), name) for name, st, fn in faces if st == j])
    return out


def _thin(t, y, n=MAX_PLOT_POINTS):
    if len(t) <= n:
        return np.asarray(t), np.asarray(y)
    idx = np.unique(np.r_[np.linspace(0, len(t) - 1, n).astype(int), len(t) - 1])
    return np.asarray(t)[idx], np.asarray(y)[idx]


def point_view(Dstar, Astar, Pstar, freq, amplitude) -> PointView:
    """Run the experiment at (D*, A*, P*), f*, A_u* and collect what the page draws.

    Parameters
    ----------
    Dstar, Astar, Pstar, freq, amplitude : float
        Validated by :func:`symhyd.paper.explore.forms.point_inputs`.

    Returns
    -------
    PointView

    Examples
    --------
    >>> v = point_view(0.0006, 0.75, 0.035014, 0.001, 0.01)
    >>> v.result.escape_reason
    's_upper'
    """
    import time

    from symhyd.numeric.functions import output_matrix
    from symhyd.paper.experiment.point import run_point, test_setup, time_responses

    t0 = time.perf_counter()
    res = run_point(Dstar, Astar, Pstar, freq, amplitude=amplitude)
    tr = time_responses(Dstar, Astar, Pstar, freq, amplitude=amplitude)
    model = _model()
    th_sp = test_setup(Dstar, Astar, Pstar, freq, amplitude=amplitude)["theta_special"]
    C = output_matrix(model, th_sp)
    t, y = _thin(tr["t"], tr["y"])
    tl, yl = _thin(tr["t_lin"], tr["y_lin"])
    return PointView(
        result=res,
        t=t,
        y=y,
        t_lin=tl,
        y_lin=yl,
        outputs=[(name, unit) for name, _, unit in model.outputs],
        faces=output_faces(model, th_sp, C),
        server_ms=1e3 * (time.perf_counter() - t0),
    )


def _output_scales(model, theta, X_s, C_star) -> np.ndarray:
    """k_i with y_i = k_i y*_i: C(θ) diag(X_s) = diag(k) C* (Theorem 1 for linear outputs)."""
    from symhyd.numeric.functions import output_matrix

    Cp = output_matrix(model, theta) * np.asarray(X_s)[None, :]
    C_star = np.asarray(C_star, dtype=float)
    return np.array([float(a @ b) / float(b @ b) for a, b in zip(Cp, C_star, strict=True)])


def cylinder_view(theta_text: dict, freq, amplitude) -> CylinderView:
    """A physical cylinder (parameters with units) placed on the map, its responses in SI.

    Parameters
    ----------
    theta_text : dict
        Parameter name -> text such as ``"75 mm"`` or ``"5300 bar"`` (a bare number is SI).
    freq, amplitude : float
        f* and A_u* of the experiment.

    Returns
    -------
    CylinderView

    Raises
    ------
    ParameterError
        A missing, unparsable or out-of-range parameter (named).

    Examples
    --------
    >>> from symhyd.paper.explore.forms import figure2_text
    >>> cylinder_view(figure2_text(), 0.02, 0.01).groups_line
    'D* = 0.3845, A* = 0.7714, P* = 0.01321'
    """
    from symhyd.identification.locate import locate
    from symhyd.numeric.functions import output_matrix
    from symhyd.paper.experiment.point import test_setup
    from symhyd.quantities import theta_with_units

    model = _model()
    names = tuple(model.parameter_names)
    missing = [n for n in names if not str(theta_text.get(n, "") or "").strip()]
    if missing:
        raise ParameterError(
            f"my cylinder: give {', '.join(missing)} (a number [SI] or with a unit)"
        )
    theta = theta_with_units({n: str(theta_text[n]) for n in names})
    loc = locate(theta, frequencies=[float(freq)], amplitude=amplitude)
    g = loc.groups
    pv = point_view(g["D*"], g["A*"], g["P*"], freq, amplitude)
    T_s = loc.scales["T_s"]
    X_s = np.array([loc.scales[f"X_s[{s.name}]"] for s in model.states])
    th_sp = test_setup(g["D*"], g["A*"], g["P*"], freq, amplitude=amplitude)["theta_special"]
    k = _output_scales(model, theta, X_s, output_matrix(model, th_sp))
    return CylinderView(
        theta=dict(zip(names, theta, strict=True)),
        groups=dict(g),
        groups_line=loc.text().splitlines()[0],
        scales=dict(loc.scales),
        point=pv,
        t_s=pv.t * T_s,
        y_phys=pv.y * k[None, :],
        t_lin_s=pv.t_lin * T_s,
        y_lin_phys=pv.y_lin * k[None, :],
        faces_phys=output_faces(model, theta, output_matrix(model, theta)),
        arrows=perturbation_arrows(g),
        verdict=loc.verdict,
    )


def perturbation_arrows(groups: dict, delta: float = PERTURBATION) -> list[dict]:
    """Remark 2: where θ_j -> θ_j (1 + δ) moves the point, for every parameter j.

    Parameters
    ----------
    groups : dict
        ``{"D*": .., "A*": .., "P*": ..}`` of the cylinder.
    delta : float
        Relative change of one parameter (default :data:`PERTURBATION`).

    Returns
    -------
    list of dict
        Per parameter that moves some group: ``parameter``, ``exponents`` (group -> e),
        ``to`` (group -> value after the change).

    Examples
    --------
    >>> a = perturbation_arrows({"D*": 4.0, "A*": 0.75, "P*": 0.028}, 0.21)
    >>> next(x for x in a if x["parameter"] == "M")["to"]["D*"]  # D* ~ M^(-1/2)
    3.6363636363636362
    """
    sens = _sensitivity()
    out = []
    for name, exps in sens.items():
        if not any(exps.values()):
            continue
        to = {gname: float(v) * (1 + delta) ** exps.get(gname, 0.0) for gname, v in groups.items()}
        out.append({"parameter": name, "exponents": dict(exps), "to": to})
    return out


@cache
def _sensitivity() -> dict:
    """Parameter -> {group: e}, e = ∂ log(group) / ∂ log θ (Remark 2's first-order map)."""
    from symhyd.design.map_model import map_model

    mm = map_model()
    sym = mm.group_symbols
    return {p: {sym[g]: float(e.get(p, 0)) for g, e in mm.groups.items()} for p in mm.parameters}


def target_region(gmap, text: str):
    """``symhyd design-region``'s node mask for a target typed on the page.

    Parameters
    ----------
    gmap : GroupMap
    text : str
        Requirements separated by ``;``: ``force=80@0.02`` (as ``--fit``) or
        ``exists@0:0.02`` (as ``--exists``).

    Returns
    -------
    (mask, labels) : (bool array (nD, nA, nP), list of str)
    """
    from symhyd.design.region import design_region
    from symhyd.design.target import Target, parse_requirement

    reqs = []
    for part in (p.strip() for p in str(text).split(";")):
        if not part:
            continue
        if part.startswith("exists"):
            rng = part[len("exists") :].lstrip("@= ").strip()
            reqs.append(parse_requirement("exists", rng))
        else:
            reqs.append(parse_requirement("fit", part))
    if len(reqs) > 8:
        raise ParameterError("target: at most 8 requirements")
    region = design_region(gmap, Target(tuple(reqs)), confirm=0, bisections=0)
    return np.asarray(region.node_mask, dtype=bool), region.target


def finite_or_none(v):
    """A float for JSON, None for NaN/None."""
    if v is None:
        return None
    v = float(v)
    return None if math.isnan(v) else v
