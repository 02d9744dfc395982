"""The explorer over any model's sweep file: the map's data and the experiment at a point.

A generic sweep file (``symhyd sweep --model M --axis G=LO:HI:N ...``) names its model,
card, groups, FIT outputs and experiment options. :class:`GenericView` reads it with the
map tools' own reader (:class:`~symhyd.design.group_map.GroupMap`,
:func:`~symhyd.design.map_file.card_of_map`), so the explorer and ``design-region`` see the
same map; a point runs :func:`~symhyd.experiment.card_point.run_generic_point` with the file's
options, so a click reproduces the sweep's node. No Dash here: the app and the tests call
these methods.

Everything is nondimensional (the file's representation): times in t*, outputs scaled
by the scaling of the card's unity set; the physical unit of each output is reported with
it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache

import numpy as np

from symhyd.errors import ParameterError

__all__ = ["GenericView", "is_generic_file", "output_faces", "state_faces"]

#: Most points a response curve is sent with (a long run is thinned for the page).
MAX_RESPONSE_POINTS = 2000


def is_generic_file(path) -> bool:
    """Whether ``path`` is a generic sweep file (it records group formulas and FIT outputs).

    An unreadable file is "not generic": the paper's reader then says why it cannot read it.
    """
    import xarray as xr

    from symhyd.design.group_map import is_generic

    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return is_generic(ds.attrs)
    except Exception:  # noqa: BLE001 - the paper's reader reports the problem
        return False


@dataclass
class GenericView:
    """The map of one generic sweep file and the experiment over its groups.

    Attributes
    ----------
    gmap : GroupMap
        The file's map (axes in the file's group order; held groups have one value).
    card : ModelCard
        The file's model (or ``--model``, checked against the file).
    options : dict
        The sweep's experiment options (amplitude, periods, rtol, atol, boundary, method).

    Examples
    --------
    >>> from symhyd.explore.generic_view import GenericView
    >>> GenericView.open("duffing.nc").labels()  # doctest: +SKIP
    ['c*']
    """

    gmap: object
    card: object
    options: dict = field(default_factory=dict)

    @classmethod
    def open(cls, path, model=None) -> GenericView:
        """Read a generic sweep file; ``model`` (``--model``) must be the file's if given.

        Raises
        ------
        ParameterError
            Not a generic file, or a model that does not load or is not the file's.
        """
        from symhyd.design.group_map import GroupMap
        from symhyd.design.map_file import card_of_map

        gmap = GroupMap.open(path)
        if not gmap.is_generic:
            raise ParameterError(f"results file {str(path)!r} is not a generic sweep file")
        return cls(gmap, card_of_map(gmap, model), gmap.settings())

    # ---- the groups ---------------------------------------------------------------
    def labels(self) -> list[str]:
        """The printed group of each axis (``"c*"``), in the file's order."""
        return [self.gmap.label(n) for n in self.gmap.names]

    def swept(self) -> list[str]:
        """Coordinates of the axes with more than one value."""
        return [n for n, a in zip(self.gmap.names, self.gmap.axes, strict=True) if len(a) > 1]

    def _coord(self, text: str, what: str) -> str:
        for n in self.gmap.names:
            g = self.gmap.groups[n]
            if text in (n, g["label"], g["parameter"]):
                return n
        raise ParameterError(f"{what} = {text!r}: allowed {', '.join(self.labels())}")

    def default_point(self) -> dict[str, float]:
        """The node nearest the middle of every axis, by group label."""
        return {
            self.gmap.label(n): float(a[len(a) // 2])
            for n, a in zip(self.gmap.names, self.gmap.axes, strict=True)
        }

    def default_freq(self) -> float:
        return float(self.gmap.freqs[0])

    # ---- the map --------------------------------------------------------------------
    def map_data(self, quantity="exists", freq=None, x=None, y=None, at=None) -> dict:
        """One panel of the map: ``quantity`` over the axes ``x`` (and ``y``), the others sliced.

        Parameters
        ----------
        quantity : str
            ``exists`` or a FIT output of the file (``q`` or ``fit_q``).
        freq : float, optional
            One of the file's f* (default its first).
        x, y : str, optional
            Groups on the panel's axes (coordinate, label or parameter); default the first
            two swept ones. ``y = ""`` or ``"none"``: one axis, the others sliced.
        at : dict, optional
            Group -> value of the sliced groups (the nearest node is taken; default the
            middle node).

        Returns
        -------
        dict
            JSON-ready: model, groups (label, formula, parameter, values), quantities, freqs,
            and the panel (``x``, ``y`` labels, ``slice`` label -> node value, ``z``: a list
            over x, or rows over y of lists over x; NaN -> None).

        Raises
        ------
        ParameterError
            An unknown quantity, group or frequency.
        """
        g = self.gmap
        var = g.variable(quantity)
        fi = g.freq_index(self.default_freq() if freq is None else _number("f*", freq))
        swept = self.swept()
        xc = self._coord(x, "x") if x else (swept[0] if swept else g.names[0])
        if y in ("", "none"):
            yc = None  # asked for one axis
        elif y is not None:
            yc = self._coord(y, "y")
        else:
            rest = [n for n in swept if n != xc]
            yc = rest[0] if rest else None
        if yc == xc:
            raise ParameterError(f"y = {y!r}: must be another group than x = {x!r}")
        at = {self._coord(k, "at"): v for k, v in (at or {}).items()}
        index, sliced = [], {}
        for n, a in zip(g.names, g.axes, strict=True):
            if n in (xc, yc):
                index.append(slice(None))
                continue
            if n in at:
                try:
                    v = float(at[n])
                except (TypeError, ValueError):
                    raise ParameterError(f"at {g.label(n)} = {at[n]!r}: give a number") from None
                j = int(np.argmin(np.abs(a - v)))
            else:
                j = len(a) // 2
            index.append(j)
            sliced[g.label(n)] = float(a[j])
        arr = g.data[var][(*index, fi)]
        if yc is not None and g.names.index(xc) < g.names.index(yc):
            arr = arr.T  # the file's order is (x, y): make it rows over y, columns over x
        z = _json_list(arr)
        return {
            "model": self.card.name,
            "groups": [
                {
                    "coord": n,
                    "label": g.label(n),
                    "parameter": g.groups[n]["parameter"],
                    "formula": g.groups[n]["formula"],
                    "values": [float(v) for v in a],
                }
                for n, a in zip(g.names, g.axes, strict=True)
            ],
            "quantities": list(g.quantities),
            "freqs": [float(f) for f in g.freqs],
            "quantity": next(k for k, v in g.quantities.items() if v == var),
            "freq": float(g.freqs[fi]),
            "x": g.label(xc),
            "y": None if yc is None else g.label(yc),
            "x_values": [float(v) for v in g.axes[g.names.index(xc)]],
            "y_values": None if yc is None else [float(v) for v in g.axes[g.names.index(yc)]],
            "slice": sliced,
            "z": z,
        }

    # ---- a point ------------------------------------------------------------------
    def point(self, values: dict | None = None, freq=None, amplitude=None) -> dict:
        """The experiment at one point, as the sweep ran it, with the outputs' responses.

        Parameters
        ----------
        values : dict, optional
            Group (label, coordinate or parameter) -> value; groups not given take the map's
            default point.
        freq : float, optional
            f* > 0 (default the file's first).
        amplitude : float, optional
            A_u* (default the file's, else the card's).

        Returns
        -------
        dict
            ``result``: :meth:`GenericPoint.as_dict` of
            :func:`~symhyd.experiment.card_point.run_generic_point`; ``responses``: ``t`` [t*] and
            per output its scaled values and physical unit; ``time_unit``.

        Raises
        ------
        ParameterError
            A value that is not a number, an unknown group, f* <= 0.
        """

        vals = self._values(values)
        f = self.default_freq() if freq is None else _number("f*", freq)
        opts = dict(self.options)
        if amplitude is not None:
            opts["amplitude"] = _number("A_u*", amplitude)
        from symhyd.experiment.card_point import _simulate_point, point_of_run

        run = _simulate_point(self.card, vals, f, **opts)
        return {
            "result": point_of_run(self.card, run, f, opts).as_dict(),
            "responses": self._responses(run),
            "time_unit": "t* (time over the scaling's T_s)",
        }

    def _values(self, values) -> dict[str, float]:
        out = self.default_point()
        if values is None:
            return out
        if not isinstance(values, dict):
            raise ParameterError("point: the group values must be a mapping group -> value")
        for k, v in values.items():
            out[self.gmap.label(self._coord(str(k), "group"))] = _number(str(k), v)
        return out

    def _responses(self, run) -> dict:
        # The trajectories of the point's one run (experiment.card_point._simulate_point),
        # in scaled units; the linearized model over the whole test.
        from symhyd.experiment.card_point import _affine_linear_response
        from symhyd.experiment.generic import linearization
        from symhyd.numeric.functions import outputs, outputs_depend_on_input

        c, th, sim, t, u = run.card, run.theta_star, run.sim, run.t_star, run.u_star
        x0 = c.x0(th)
        m = c.model
        n = len(sim.t)
        # The linearized model never leaves Ω by itself: it runs over the whole test, so
        # the page shows where it goes after the nominal model escaped.
        A, B, cc = linearization(c, th)
        x_lin = _affine_linear_response(A, B, cc, x0, u, t) if len(t) >= 2 else x0[None]

        def inputs_at(tt):
            if not outputs_depend_on_input(m):
                return None
            uu = np.zeros((len(tt), len(m.inputs)))
            uu[:, c.driven_input_index] = [u(tk) for tk in tt]
            return uu

        x = np.asarray(sim.x, dtype=float).reshape(n, len(m.states))
        y = outputs(m, x, th, inputs_at(sim.t)) if n else np.zeros((0, len(m.output_names)))
        y_lin = outputs(m, x_lin, th, inputs_at(t))
        step = max(1, math.ceil(len(t) / MAX_RESPONSE_POINTS))
        units = {name: str(unit) for name, _, unit in m.outputs}
        faces = state_faces(m, th)
        faces_y = output_faces(m, th, faces)
        return {
            "t": _json_list(np.asarray(sim.t)[::step]),
            "t_lin": _json_list(t[::step]),
            "outputs": {
                name: {
                    "values": _json_list(y[::step, j]),
                    "linear": _json_list(y_lin[::step, j]),
                    "unit": units.get(name, ""),
                    "scaled": True,
                    "faces": [{"value": b, "face": face} for b, face in faces_y[j]],
                }
                for j, name in enumerate(m.output_names)
            },
            "states": {
                v.name: {
                    "values": _json_list(x[::step, j]),
                    "linear": _json_list(x_lin[::step, j]),
                    "unit": str(v.unit),
                    "faces": [{"value": b, "face": name} for b, name in faces[j]],
                }
                for j, v in enumerate(m.states)
            },
        }


def state_faces(model, theta) -> list[list[tuple[float, str]]]:
    """The faces of Ω on each state: per state, (bound, face name) of every face affine in it.

    A face ``e(x, θ) ≥ 0`` affine in one state x_j (``a + c x_j``,
    :func:`symhyd.numeric.domain.face_analysis`) bounds x_j at −a/c; the other faces (of
    several states, or not affine) are not drawn as a line.

    Parameters
    ----------
    model : PortHamiltonianModel
    theta : sequence of float
        θ in parameter order (θ of the scaled run: the unity set's parameters at 1).

    Returns
    -------
    list of list of (float, str)
        One list per state, in state order (units: the state's, as ``theta``'s).

    Examples
    --------
    >>> from symhyd.models import get_card
    >>> from symhyd.explore.generic_view import state_faces
    >>> m = get_card("cylinder").model
    >>> [name for _, name in state_faces(m, [1.0] * len(m.theta))[0]]
    ['s_upper', 's_lower']
    """
    out: list[list[tuple[float, str]]] = [[] for _ in model.states]
    th = tuple(float(v) for v in theta)
    for name, state, fn in _face_bounds(model):
        value = float(fn(th))
        if math.isfinite(value):
            out[state].append((value, name))
    return out


def output_faces(model, theta, faces=None) -> list[list[tuple[float, str]]]:
    """The faces of Ω on each output that is one state times a constant (y_i = C_ij x_j).

    Parameters
    ----------
    model : PortHamiltonianModel
    theta : sequence of float
        θ in parameter order.
    faces : list, optional
        :func:`state_faces` at ``theta`` (computed if not given).

    Returns
    -------
    list of list of (float, str)
        One list per output (C_ij times each face bound of x_j); empty for an output of
        several states, or when the outputs are not linear in x.

    Examples
    --------
    >>> from symhyd.models import get_card
    >>> from symhyd.explore.generic_view import output_faces
    >>> m = get_card("cylinder").model
    >>> [len(f) for f in output_faces(m, [1.0] * len(m.theta))]
    [2, 2, 0, 2]
    """
    from symhyd.numeric.functions import output_matrix

    faces = state_faces(model, theta) if faces is None else faces
    try:
        C = output_matrix(model, [float(v) for v in theta])
    except ValueError:  # outputs not linear in x: no line is the face of one state
        return [[] for _ in model.output_names]
    out = []
    for row in np.atleast_2d(C):
        nz = np.flatnonzero(row)
        j = int(nz[0]) if len(nz) == 1 else None
        out.append([] if j is None else [(float(row[j] * b), face) for b, face in faces[j]])
    return out


@cache
def _face_bounds(model):
    import sympy as sp

    from symhyd.numeric.domain import face_analysis

    return tuple(
        (f.name, f.state, sp.lambdify([model.theta], f.bound, "math"))
        for f in face_analysis(model)
        if f.state is not None
    )


def _number(name: str, v) -> float:
    if isinstance(v, bool):
        raise ParameterError(f"{name} = {v!r}: give a finite number")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {v!r}: give a finite number") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name} = {v!r}: give a finite number")
    return x


def _json_list(a) -> list:
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        return None if not math.isfinite(a) else float(a)
    return (
        [_json_list(v) for v in a]
        if a.ndim > 1
        else [float(v) if math.isfinite(v) else None for v in a]
    )
