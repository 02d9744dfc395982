"""The nominal hydraulic cylinder, written once, in port-Hamiltonian form (sympy).

This module is the single source of truth for the model's equations: :func:`cylinder`
declares it once as a :class:`~symhyd.symbolic.phmodel.PortHamiltonianModel` (registered
as ``"cylinder"`` in :mod:`symhyd.models`). Everything else (equations (1)(2), the
scalings, the linearization, casadi functions, generated code) is derived from it.
:func:`nominal_model` is a thin accessor kept for the paper-specific layers above models
(design, report): it returns a :class:`NominalModel` view of the same declaration with
the named pieces of the paper (volumes, force, flows, equations (1)).

Port-Hamiltonian input-state form (5) of the paper::

    dx/dt = F(x) ∇H(x) + g(x, u) u,   F = J - R,   y = g(x, u)ᵀ ∇H(x)

with x = (s, p_m, p+, p-), p_m = M v, and energy
H = p_m²/(2M) − V+(s)(b + p+) − V−(s)(b + p−), V+ = A+(L/2 + s), V− = A−(L/2 − s).

The flows follow the Bernoulli orifice (2): Q+ = B(p+, +u) u, Q− = B(p−, −u) u, with
B(r, u) = C sqrt(P − r) for u > 0, 0 for u = 0 and C sqrt(r) for u < 0.

No casadi here: the symbolic layer is importable without the numeric one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import sympy as sp

from symhyd.models.hydraulic_cylinder.parameters import (
    PARAMETER_DESCRIPTIONS,
    PARAMETER_NAMES,
    PARAMETER_UNITS,
)
from symhyd.symbolic.phmodel import PortHamiltonianModel, Variable, cancel_if_safe

__all__ = [
    "NAME",
    "cylinder",
    "NominalModel",
    "PaperStructureReport",
    "nominal_model",
    "orifice_B",
    "parameter_symbols",
    "state_symbols",
    "BRANCHES",
]

#: Valve branches of the piecewise B(r, u): sign of the spool displacement u.
BRANCHES = ("pos", "neg")


@cache
def parameter_symbols() -> tuple[sp.Symbol, ...]:
    """Positive sympy symbols for θ = (M, D, L, A+, A-, b, C, P)."""
    latex = {"A+": "A_{+}", "A-": "A_{-}"}
    return tuple(sp.Symbol(latex.get(n, n), positive=True) for n in PARAMETER_NAMES)


@cache
def state_symbols() -> tuple[sp.Symbol, ...]:
    """Sympy symbols for x = (s, p_m, p+, p-). Pressures are nonnegative inside Ω."""
    s = sp.Symbol("s", real=True)
    pm = sp.Symbol("p_m", real=True)
    pp = sp.Symbol("p_{+}", nonnegative=True)
    pn = sp.Symbol("p_{-}", nonnegative=True)
    return (s, pm, pp, pn)


def orifice_B(r, u, C, P, branch: str | None = None):
    """Bernoulli orifice coefficient B(r, u) of equation (2).

    Parameters
    ----------
    r : sympy expression
        Chamber pressure [Pa].
    u : sympy expression
        Signed spool displacement [m]; only its sign matters.
    C, P : sympy expressions
        Flow gain [sqrt(m^5/kg)] and source pressure [Pa].
    branch : {None, "pos", "neg"}
        ``None`` returns the full Piecewise; ``"pos"``/``"neg"`` return the branch
        for u > 0 / u < 0 (used by the structural analysis, where the scalings keep
        the sign of u because U > 0).

    Returns
    -------
    sympy expression
        B [sqrt(m^5/kg) * sqrt(Pa)], so that B*u is a flow [m^3/s].
    """
    pos = C * sp.sqrt(P - r)
    neg = C * sp.sqrt(r - 0)
    if branch == "pos":
        return pos
    if branch == "neg":
        return neg
    if branch is not None:
        raise ValueError(f"branch must be None, 'pos' or 'neg', got {branch!r}")
    return sp.Piecewise((pos, u > 0), (0, sp.Eq(u, 0)), (neg, True))


def _flip(branch: str | None) -> str | None:
    return {"pos": "neg", "neg": "pos", None: None}[branch]


@dataclass(frozen=True)
class PaperStructureReport:
    """The generic structural checks plus equations (1) of the paper, term by term.

    Attributes
    ----------
    J_skew : bool
        J + Jᵀ == 0 identically.
    R_psd : bool
        R is symmetric positive semidefinite for positive parameters.
    power_balance : bool
        dH/dt == −D v² + yᵀ u identically (both valve branches).
    equations_match_paper : bool
        Equations (1) derived from (5) equal the paper's printed (1) term by term.
    details : dict
        Residuals and eigenvalues behind each verdict (sympy expressions).
    """

    J_skew: bool
    R_psd: bool
    power_balance: bool
    equations_match_paper: bool
    details: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.J_skew and self.R_psd and self.power_balance and self.equations_match_paper

    def as_dict(self) -> dict:
        return {
            "J_skew_symmetric": self.J_skew,
            "R_positive_semidefinite": self.R_psd,
            "power_balance": self.power_balance,
            "equations_1_match_paper": self.equations_match_paper,
        }


@dataclass(frozen=True)
class NominalModel:
    """The nominal model in port-Hamiltonian form, with everything derived from it.

    Build it with :func:`nominal_model`. All attributes are sympy objects.

    Attributes
    ----------
    theta : tuple of Symbol
        (M, D, L, A+, A-, b, C, P).
    x : Matrix
        State (s, p_m, p+, p-) [m, kg m/s, Pa, Pa].
    u : Symbol
        Spool displacement [m].
    H : Expr
        Energy [J].
    J, R : Matrix
        Interconnection (skew) and dissipation (PSD) matrices; F = J − R.
    """

    theta: tuple
    x: sp.Matrix
    u: sp.Symbol
    H: sp.Expr
    J: sp.Matrix
    R: sp.Matrix

    # ---- named pieces -------------------------------------------------------------
    @property
    def model(self) -> PortHamiltonianModel:
        """The declaration this view reads (:func:`cylinder`)."""
        return cylinder()

    @property
    def params(self) -> dict[str, sp.Symbol]:
        """``{"M": M, ..., "A+": A+, ...}``."""
        return dict(zip(PARAMETER_NAMES, self.theta, strict=True))

    @property
    def F(self) -> sp.Matrix:
        """F = J − R."""
        return self.J - self.R

    @property
    def grad_H(self) -> sp.Matrix:
        """∇ₓH as a column."""
        return sp.Matrix([sp.diff(self.H, xi) for xi in self.x])

    def volumes(self) -> tuple[sp.Expr, sp.Expr]:
        """Chamber volumes V+(s), V−(s) [m^3]."""
        M, D, L, Ap, Am, b, C, P = self.theta
        s = self.x[0]
        return Ap * (L / 2 + s), Am * (L / 2 - s)

    def velocity(self) -> sp.Expr:
        """v = p_m / M [m/s]."""
        return self.x[1] / self.theta[0]

    def force(self) -> sp.Expr:
        """Driving force f = A+ p+ − A− p− [N]."""
        Ap, Am = self.theta[3], self.theta[4]
        return Ap * self.x[2] - Am * self.x[3]

    def flows(self, branch: str | None = None) -> tuple[sp.Expr, sp.Expr]:
        """Valve flows (Q+, Q−) of (2) [m^3/s]."""
        M, D, L, Ap, Am, b, C, P = self.theta
        u = self.u
        Qp = orifice_B(self.x[2], u, C, P, branch) * u
        Qm = orifice_B(self.x[3], -u, C, P, _flip(branch)) * u
        return Qp, Qm

    def g(self, branch: str | None = None) -> sp.Matrix:
        """Input vector g(x, u) [per m of spool], so that g u = (0, 0, b Q+/V+, −b Q−/V−)."""
        M, D, L, Ap, Am, b, C, P = self.theta
        Vp, Vm = self.volumes()
        u = self.u
        Bp = orifice_B(self.x[2], u, C, P, branch)
        Bm = orifice_B(self.x[3], -u, C, P, _flip(branch))
        return sp.Matrix([0, 0, b * Bp / Vp, -b * Bm / Vm])

    def rhs(self, branch: str | None = None) -> sp.Matrix:
        """dx/dt = F ∇H + g u: the model's right-hand side (4×1)."""
        return (self.F * self.grad_H + self.g(branch) * self.u).applyfunc(_cancel_if_safe)

    def output(self, branch: str | None = None) -> sp.Expr:
        """Power-conjugate output y = gᵀ∇H [m^3/s · Pa per m of spool, i.e. W/m]."""
        return sp.simplify((self.g(branch).T * self.grad_H)[0])

    def measured_outputs(self) -> sp.Matrix:
        """Outputs of the experiment y0 = (p+, p−, f, s) [Pa, Pa, N, m]."""
        return sp.Matrix([self.x[2], self.x[3], self.force(), self.x[0]])

    # ---- equations (1) ------------------------------------------------------------
    def equations_1(self, branch: str | None = None) -> dict[str, sp.Expr]:
        """Equations (1)(2) derived from (5), in the paper's variables.

        Returns
        -------
        dict
            ``"M s''"`` : M d²s/dt² as a function of (v, p+, p−);
            ``"dp+/dt"``, ``"dp-/dt"`` : the pressure equations, with p_m = M v.
        """
        M = self.theta[0]
        v = sp.Symbol("v", real=True)
        f = self.rhs(branch).subs(self.x[1], M * v)
        return {
            "ds/dt": sp.simplify(f[0]),
            # p_m = M v, so M d²s/dt² = dp_m/dt.
            "M s''": sp.expand(f[1]),
            "dp+/dt": sp.simplify(f[2]),
            "dp-/dt": sp.simplify(f[3]),
        }

    @staticmethod
    def paper_equations_1(theta, x, u, branch: str | None = None) -> dict[str, sp.Expr]:
        """Equations (1)(2) *as printed in the paper*, typed in for the test only."""
        M, D, L, Ap, Am, b, C, P = theta
        s, pm, pp, pn = x
        v = sp.Symbol("v", real=True)
        Qp = orifice_B(pp, u, C, P, branch) * u
        Qm = orifice_B(pn, -u, C, P, _flip(branch)) * u
        return {
            "ds/dt": v,
            "M s''": -D * v + Ap * pp - Am * pn,
            "dp+/dt": b / (Ap * (L / 2 + s)) * (-Ap * v + Qp),
            "dp-/dt": b / (Am * (L / 2 - s)) * (+Am * v - Qm),
        }

    # ---- structural checks ---------------------------------------------------------
    def check_structure(self) -> PaperStructureReport:
        """Check J skew, R PSD, the power balance and equations (1), symbolically.

        The power balance is dH/dt = ∇Hᵀ(J − R)∇H + ∇Hᵀ g u = −D v² + yᵀ u; it is checked
        for both valve branches. Returns a :class:`StructureReport`.
        """
        details: dict = {}
        J_res = sp.simplify(self.J + self.J.T)
        J_skew = J_res == sp.zeros(*self.J.shape)
        details["J + J^T"] = J_res

        R_sym = sp.simplify(self.R - self.R.T) == sp.zeros(*self.R.shape)
        eig = self.R.eigenvals()
        R_psd = R_sym and all(sp.simplify(e).is_nonnegative is True for e in eig)
        details["eig(R)"] = eig

        D = self.theta[1]
        v = self.velocity()
        pb_ok = True
        for br in BRANCHES:
            dHdt = (self.grad_H.T * self.rhs(br))[0]
            res = sp.simplify(dHdt - (-D * v**2 + self.output(br) * self.u))
            details[f"power balance residual ({br})"] = res
            pb_ok = pb_ok and res == 0

        eq_ok = True
        for br in BRANCHES:
            derived = self.equations_1(br)
            printed = self.paper_equations_1(self.theta, self.x, self.u, br)
            for key in printed:
                r = sp.simplify(derived[key] - printed[key])
                details[f"eq(1) {key} residual ({br})"] = r
                eq_ok = eq_ok and r == 0
        return PaperStructureReport(bool(J_skew), bool(R_psd), bool(pb_ok), bool(eq_ok), details)


def _cancel_if_safe(e):
    return cancel_if_safe(e)


#: Registry name of the paper's cylinder.
NAME = "cylinder"

#: Plain names of the states (the symbols keep the paper's LaTeX, p_{+}, p_{-}).
STATE_NAMES = ("s", "p_m", "p_plus", "p_minus")
STATE_UNITS = ("m", "kg*m/s", "Pa", "Pa")
STATE_DESCRIPTIONS = (
    "piston displacement",
    "piston momentum M v",
    "cap-side pressure",
    "rod-side pressure",
)


@cache
def cylinder() -> PortHamiltonianModel:
    """The nominal model (5), declared from its energy and structure matrices.

    H, J, R exactly as in the proof of Proposition 1: J has the entries ±1 and
    J23 = b A+/V+(s), J24 = −b A−/V−(s); R = diag(0, D, 0, 0); g from the Bernoulli
    orifice (2), Piecewise in the sign of u. Ω = (−L/2, L/2) × R × [0, P]², as six
    named faces. Outputs y0 = (p+, p−, f, s).
    """
    theta = parameter_symbols()
    M, D, L, Ap, Am, b, C, P = theta
    s, pm, pp, pn = state_symbols()
    u = sp.Symbol("u", real=True)
    Vp = Ap * (L / 2 + s)
    Vm = Am * (L / 2 - s)
    H = pm**2 / (2 * M) - Vp * (b + pp) - Vm * (b + pn)
    J23 = b * Ap / Vp
    J24 = -b * Am / Vm
    J = sp.Matrix(
        [
            [0, 1, 0, 0],
            [-1, 0, J23, J24],
            [0, -J23, 0, 0],
            [0, -J24, 0, 0],
        ]
    )
    R = sp.diag(0, D, 0, 0)
    g = sp.Matrix([0, 0, b * orifice_B(pp, u, C, P) / Vp, -b * orifice_B(pn, -u, C, P) / Vm])
    return PortHamiltonianModel(
        name=NAME,
        states=tuple(
            Variable(sym, unit, name, desc)
            for sym, unit, name, desc in zip(
                (s, pm, pp, pn), STATE_UNITS, STATE_NAMES, STATE_DESCRIPTIONS, strict=True
            )
        ),
        inputs=(Variable(u, "m", "u", "spool displacement"),),
        parameters=tuple(
            Variable(sym, PARAMETER_UNITS[n], n, PARAMETER_DESCRIPTIONS[n])
            for sym, n in zip(theta, PARAMETER_NAMES, strict=True)
        ),
        H=H,
        J=J,
        R=R,
        g=g,
        domain={
            "s_upper": L / 2 - s,
            "s_lower": L / 2 + s,
            "p_plus_low": pp,
            "p_plus_high": P - pp,
            "p_minus_low": pn,
            "p_minus_high": P - pn,
        },
        outputs={
            "p_plus": (pp, "Pa"),
            "p_minus": (pn, "Pa"),
            "f": (Ap * pp - Am * pn, "N"),
            "s": (s, "m"),
        },
        description="the nominal hydraulic cylinder of the paper (port-Hamiltonian form (5))",
    )


@cache
def nominal_model() -> NominalModel:
    """The paper's view of :func:`cylinder`: the same declaration with named pieces.

    Returns
    -------
    NominalModel
        theta, x, u, H, J, R of :func:`cylinder` (``.model`` is the model itself).
    """
    m = cylinder()
    return NominalModel(
        theta=m.theta, x=sp.Matrix(m.x), u=m.u[0], H=m.H, J=sp.Matrix(m.J), R=sp.Matrix(m.R)
    )


def parameter_units() -> dict[str, str]:
    """SI units of θ (re-exported for convenience)."""
    return dict(PARAMETER_UNITS)
