"""The variables of a symhyd FMU: names, value references, units, start values.

One :class:`FmuLayout` feeds both the ``modelDescription.xml`` writer
(:mod:`symhyd.codegen.fmu.description`) and the generated C header of the wrapper
(:mod:`symhyd.codegen.fmu.build`), so the two cannot disagree on a value reference.

Real value references, in order: states, their derivatives, the inputs (none for an
autonomous model), per input its built-in test sine (amplitude, frequency, phase), the
boundary tolerance, the model parameters, the outputs, the face margins, the escape time.
Integer 0 is ``escape_face``; Boolean 0 is ``escaped`` (FMI 3: after the Reals).

Every parameter appears under its own name with its unit. Its start value is the value
given, else the card's nominal value; a parameter with neither stops the export with an
error naming it (FMI requires a start value of a fixed parameter, and no other model's
value is ever taken).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

from symhyd.errors import ParameterError
from symhyd.numeric.model_access import ModelAccess

__all__ = ["FmuVariable", "FmuLayout", "fmu_layout", "REPRESENTATIONS", "DEFAULT_BOUNDARY_TOL"]

REPRESENTATIONS: tuple[str, ...] = ("original", "nondimensional")
#: Relative tolerance of the pressure faces (closed boundary), as symhyd.simulate.
DEFAULT_BOUNDARY_TOL = 1e-9


@dataclass(frozen=True)
class FmuVariable:
    """One ScalarVariable of the model description.

    ``type`` is ``"Real"``, ``"Integer"`` or ``"Boolean"``; ``derivative`` is the
    value reference of the state it is the derivative of (Real only).
    """

    name: str
    vr: int
    type: str
    causality: str
    variability: str
    description: str
    unit: str | None = None
    start: float | None = None
    initial: str | None = None
    derivative: int | None = None
    nominal: float | None = None


@dataclass(frozen=True)
class FmuLayout:
    """The FMU's variables and what the C wrapper needs to know about them.

    Attributes
    ----------
    model : ModelAccess
    representation : str
        ``"original"`` (SI) or ``"nondimensional"`` (the groups: D*, A*, P* for the
        cylinder).
    variables : tuple of FmuVariable
        In the model description's order (value references of each type ascending).
    vr : dict
        Offsets of the Real blocks (``x``, ``dx``, ``u``, ``sig`` (3 per input: amplitude,
        frequency, phase), ``tol``, ``par``, ``y``, ``m``, ``te``) and ``n_real``.
    theta_source : tuple
        Per θ entry: the index of the FMU parameter it is, or a constant (float).
    parameter_names : tuple of str
    """

    model: ModelAccess
    representation: str
    variables: tuple[FmuVariable, ...]
    vr: dict
    theta_source: tuple
    parameter_names: tuple[str, ...]

    @property
    def model_identifier(self) -> str:
        return f"symhyd_{self.model.name}" + ("_nd" if self.representation != "original" else "")

    def guid(self) -> str:
        """A GUID derived from the variables (same layout, same GUID)."""
        h = hashlib.sha256(repr((self.model_identifier, self.variables)).encode()).hexdigest()
        return "{" + f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}" + "}"

    def real_start(self) -> list[float]:
        """Start value of every Real value reference (NaN where there is none)."""
        out = [math.nan] * self.vr["n_real"]
        for v in self.variables:
            if v.type == "Real" and v.start is not None:
                out[v.vr] = float(v.start)
        out[self.vr["te"]] = -1.0
        return out[: self.vr["n_real"]]

    def by_name(self, name: str) -> FmuVariable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)


def fmu_layout(
    model: ModelAccess, representation: str = "original", theta=None, fmi: int = 2
) -> FmuLayout:
    """Lay out the FMU variables of ``model``.

    Parameters
    ----------
    model : ModelAccess
    representation : {"original", "nondimensional"}
        ``"nondimensional"`` exposes the structure-preserving groups of the card's unity set
        as parameters (the cylinder: Proposition 1's D*, A*, P*); the model is then the
        same model at θ_special (the cylinder's (3)(4)), states and time in scaled units.
    theta : optional
        Parameter start values (default: the card's nominal values, Figure 2 for the
        cylinder).

    Raises
    ------
    ParameterError
        A parameter with no value given and no nominal value (the message names it), an
        unknown representation, or two FMU variables with the same name.
    fmi : {2, 3}
        FMI 2 numbers value references per type (Integer 0, Boolean 0); FMI 3 needs them
        unique over all types and declares the independent variable ``time``.
    """
    if representation not in REPRESENTATIONS:
        raise ParameterError(
            f"representation = {representation!r} is not known: allowed {list(REPRESENTATIONS)}"
        )
    th = model.theta(theta)
    nd = representation == "nondimensional"
    if nd:
        groups = model.groups(th)
        par_names = tuple(groups)
        par_start = [groups[g] for g in par_names]
        par_units = ["1"] * len(par_names)
        unity = ", ".join(model.card.unity_set())
        par_desc = [
            f"structure-preserving group {g} (the scaling with {unity} = 1)" for g in par_names
        ]
        theta_map = model.group_theta_map()
        theta_source = tuple(
            par_names.index(e) if isinstance(e, str) else float(e) for e in theta_map
        )
        th_model = tuple(groups[e] if isinstance(e, str) else float(e) for e in theta_map)
    else:
        par_names = model.parameter_names
        par_start = list(th)
        par_units = [p.unit for p in model.parameters]
        par_desc = [p.description for p in model.parameters]
        theta_source = tuple(range(len(th)))
        th_model = th
    x0 = model.test_initial_state(th_model)
    xs = model.state_scale(th_model)
    nx, ny, nf, npar = len(model.states), len(model.outputs), len(model.faces), len(par_names)
    nu = len(model.inputs)
    vr = {"x": 0, "dx": nx, "u": 2 * nx}
    vr["sig"] = vr["u"] + nu
    vr["tol"] = vr["sig"] + 3 * nu
    vr["par"] = vr["tol"] + 1
    vr["y"] = vr["par"] + npar
    vr["m"] = vr["y"] + ny
    vr["te"] = vr["m"] + nf
    vr["n_real"] = vr["te"] + 1
    # FMI 2: one value-reference space per type; FMI 3: one space for all (and a time).
    vr["face"], vr["escaped"] = (0, 0) if fmi == 2 else (vr["n_real"], vr["n_real"] + 1)
    vr["time"] = vr["n_real"] + 2

    def unit(u: str) -> str:
        return "1" if nd else u

    time_unit = "1" if nd else "s"
    V: list[FmuVariable] = []
    if fmi == 3:
        V.append(
            FmuVariable(
                "time", vr["time"], "Real", "independent", "continuous", "time", unit=time_unit
            )
        )
    for i, s in enumerate(model.states):
        V.append(
            FmuVariable(
                f"state.{model.fmu_name(s)}",
                vr["x"] + i,
                "Real",
                "local",
                "continuous",
                s.description,
                unit=unit(s.unit),
                start=float(x0[i]),
                initial="exact",
                nominal=float(xs[i]),
            )
        )
    for i, s in enumerate(model.states):
        V.append(
            FmuVariable(
                f"der(state.{model.fmu_name(s)})",
                vr["dx"] + i,
                "Real",
                "local",
                "continuous",
                f"time derivative of {s.name}",
                unit=unit(f"({s.unit})/s") if s.unit != "1" else f"1/{time_unit}",
                initial="calculated",
                derivative=vr["x"] + i,
            )
        )
    for j, inp in enumerate(model.inputs):
        V.append(
            FmuVariable(
                model.fmu_name(inp),
                vr["u"] + j,
                "Real",
                "input",
                "continuous",
                f"{inp.description} (added to its built-in test sine)",
                unit=unit(inp.unit),
                start=0.0,
            )
        )
    sig = []
    for j, inp in enumerate(model.inputs):
        base, at = model.fmu_name(inp), vr["sig"] + 3 * j
        sig += [
            (f"{base}_amplitude", at, unit(inp.unit), 0.0, f"amplitude of {base}'s test sine"),
            (f"{base}_frequency", at + 1, "1" if nd else "Hz", 1.0, f"frequency of {base}'s sine"),
            (f"{base}_phase", at + 2, "rad", 0.0, f"phase of {base}'s test sine"),
        ]
    sig.append(
        (
            "boundary_tol",
            vr["tol"],
            "1",
            DEFAULT_BOUNDARY_TOL,
            "relative tolerance of the closed faces of Omega (closed boundary)",
        )
    )
    for name, ref, un, start, desc in sig:
        V.append(
            FmuVariable(
                name, ref, "Real", "parameter", "fixed", desc, unit=un, start=start, initial="exact"
            )
        )
    for i, (n, st, un, desc) in enumerate(
        zip(par_names, par_start, par_units, par_desc, strict=True)
    ):
        V.append(
            FmuVariable(
                _plain(n),
                vr["par"] + i,
                "Real",
                "parameter",
                "fixed",
                desc,
                unit=un,
                start=float(st),
                initial="exact",
            )
        )
    for i, y in enumerate(model.outputs):
        V.append(
            FmuVariable(
                model.fmu_name(y),
                vr["y"] + i,
                "Real",
                "output",
                "continuous",
                y.description,
                unit=unit(y.unit),
                initial="calculated",
            )
        )
    for i, face in enumerate(model.faces):
        V.append(
            FmuVariable(
                f"margin.{face}",
                vr["m"] + i,
                "Real",
                "local",
                "continuous",
                f"normalized distance to the face {face} of Omega (event indicator {i})",
                unit="1",
                initial="calculated",
            )
        )
    V.append(
        FmuVariable(
            "escape_time",
            vr["te"],
            "Real",
            "output",
            "discrete",
            "time the state left Omega (-1 while inside)",
            unit=time_unit,
            initial="calculated",
        )
    )
    faces = ", ".join(f"{k + 1} = {f}" for k, f in enumerate(model.faces))
    V.append(
        FmuVariable(
            "escape_face",
            vr["face"],
            "Integer",
            "output",
            "discrete",
            f"face of Omega the state left through: 0 = still inside, {faces}",
            initial="calculated",
        )
    )
    V.append(
        FmuVariable(
            "escaped",
            vr["escaped"],
            "Boolean",
            "output",
            "discrete",
            "the state left Omega (the FMU then terminates)",
            initial="calculated",
        )
    )
    names = [v.name for v in V]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise ParameterError(
            f"model {model.name!r}: FMU variable name(s) {clash} used twice (a parameter, "
            "input or output named like a test-sine parameter?): rename one in the model"
        )
    return FmuLayout(
        model=model,
        representation=representation,
        variables=tuple(V),
        vr=vr,
        theta_source=theta_source,
        parameter_names=tuple(_plain(n) for n in par_names),
    )


def _plain(name: str) -> str:
    return name.replace("*", "_star").replace("+", "_plus").replace("-", "_minus")
