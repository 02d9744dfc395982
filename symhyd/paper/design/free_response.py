"""Step 1 of Remark 3: the "norm overshoot" of the free response, as a casadi function of θ*.

The objective
-------------
The free response x̄(t) = φ[θ, x(0), u ≡ 0] is simulated in the nondimensional
coordinates of Proposition 1. By Theorem 1 this is the physical model evaluated at
θ_special(θ*) = (1, D*, 1, 1, A*, 1, 1, P*).

* **Initial states.** K seeded random states in Ω* (Ω in the scaled coordinates):
  s*(0) = w (2ξ₁ − 1), with half-width w = 0.45 so that the start stays 0.05 away
  from the end stops; p±*(0) = P* ξ₃,₄; v*(0) = c P* (2ξ₂ − 1). Here ξ ~ U[0, 1]⁴ comes
  from ``numpy.random.default_rng(seed)``. Ω puts no bound on v, so any velocity
  distribution is an extra modelling choice. The default c = 0 starts at rest, as when
  the valve closes at a random state. Starts with v*(0) ~ P* make the objective flat in
  D* (the maximum sits at t = 0 for D* >~ 3), which leaves the NLP ill-posed. The ξ are
  fixed, so the objective is a smooth, deterministic function of θ* (common random
  numbers), which the NLP needs.
* **Reference point.** With u ≡ 0 both chambers are closed. The model conserves
  I± = p± − Φ±(s), with Φ+ = −b ln(L/2 + s) and Φ- = −b ln(L/2 − s). These are derived
  from the model's right-hand side, not typed. The free response therefore settles at
  a rest point x̄∞: v = 0, with the force A+ p+ − A- p- = 0 on the invariant curve, and
  it does not settle at 0. By default (``reference="equilibrium"``) the overshoot is
  measured in e(t) = x̄(t) − x̄∞, where x̄∞ is found by a casadi rootfinder, so that the
  gradients follow from the implicit function theorem. Measured from the origin
  (``reference="origin"``, the paper's literal x̄), the max often sits at t → ∞ and
  counts the static offset x̄∞ as "overshoot". That offset is set by x(0) alone, not
  by the dynamics.
* **Normalization (scale-free).** r(t) = e(t)ᵀQe(t) / e(0)ᵀQe(0), with
  Q = diag(1, 1, 0.1, 0.1) in nondimensional coordinates. The overshoot of one start is
  max_t r(t), which is >= 1, with 1 meaning no transient growth. The objective is the
  mean over the K starts (``aggregate="mean"``) or the worst start (``"max"``).
* **Time.** Sampled on a uniform grid t* in [0, horizon]. The exact max over the grid
  serves the direct search; the NLP uses the smooth log-sum-exp
  m + (1/β) log Σ exp(β (r_j − m)), which over-estimates the max by at most
  log(N)/β. The NLP's optimum is re-evaluated with the exact max.

Why the optimum sits on the box boundary (linear analysis)
----------------------------------------------------------
The pressures follow s on the invariant curves: Δp+* = −Δs*/(1/2 + s*) and
Δp-* = +Δs*/(1/2 − s*). Near s* = 0 this gives eᵀQe = w_s Δs² + v², with
w_s = 1 + 0.1·(2² + 2²) = 1.8, while the stiffness is ω² = 2(1 + A*). Along the motion,
d(eᵀQe)/dt* = 2 v Δs (w_s − ω²) − 2 D* v². When ω² > w_s the Q-norm grows while v and
Δs have opposite signs, that is, while the piston moves back toward rest. From rest this
always happens first. The growth shrinks as D* increases and as A* decreases
(ω² → w_s). Near the end stops w_s outgrows ω², and those starts show no growth
(overshoot exactly 1). With u ≡ 0 the nondimensional model contains no P*. P* enters
only through Ω* (the starts scale with P*) and the nonlinearity, so J is flat in P*
to about 1e-4. With reference "equilibrium" the optimum therefore lies on the D* search
limit (the constraints leave D* unbounded) and on the lowest admissible A*, and a
tie-break must fix P* (see :mod:`symhyd.paper.design.workflow`). The default existence
constraint (:class:`~symhyd.paper.design.settings.DesignSettings` ``existence="design"``) then
moves A* up: at A* = 1/2 the design's own test response reaches s* = +1/2 at f* = 0.002.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np
import sympy as sp

from symhyd.errors import ParameterError
from symhyd.models.hydraulic_cylinder.linear import group_symbols
from symhyd.models.hydraulic_cylinder.model import nominal_model
from symhyd.models.hydraulic_cylinder.paper import proposition1
from symhyd.numeric.translate import sympy_function, to_casadi
from symhyd.paper.design.settings import AGGREGATES, REFERENCES, ObjectiveSettings  # noqa: F401

__all__ = [
    "ObjectiveSettings",
    "FreeResponseObjective",
    "closed_chamber_invariants",
    "initial_states",
    "REFERENCES",
    "AGGREGATES",
]

#: Sharpness of the smooth max/min of p±*/P* in the existence constraint (conservative by
#: at most log(2 K N)/OMEGA_BETA: 0.5 % of P* for K = 16, N = 801).
OMEGA_BETA = 2000.0


# --------------------------------------------------------------------------------------
# Symbolic pieces, derived from the model
# --------------------------------------------------------------------------------------
@cache
def closed_chamber_invariants() -> dict:
    """Invariants of the free response (u = 0), derived from the model's rhs.

    With u = 0 each pressure equation is dp±/dt = g±(s) ds/dt, so I± = p± − Φ±(s) with
    Φ± = ∫ g± ds is conserved. The conservation dI±/dt = ∇I±·f = 0 is checked
    symbolically.

    Returns
    -------
    dict
        ``"I"``: (I+, I-) in (x, θ); ``"Phi"``: (Φ+, Φ-) in (s, θ) [Pa];
        ``"force"``: A+ p+ − A- p- read off the momentum equation at v = 0 [N].
    """
    m = nominal_model()
    s, pm, pp, pn = m.x
    f = m.rhs("pos").subs(m.u, 0)
    Phi, Inv = [], []
    for i in (2, 3):
        g = sp.simplify(f[i] / f[0])
        if g.has(pm, pp, pn):
            raise AssertionError(f"pressure equation {i} is not of the form g(s) ds/dt")
        phi = _real_antiderivative(sp.integrate(g, s), g, s)
        inv = m.x[i] - phi
        if sp.simplify((sp.Matrix([inv]).jacobian(m.x) * f)[0]) != 0:
            raise AssertionError(f"I_{i} is not conserved")
        Phi.append(phi)
        Inv.append(inv)
    force = sp.expand(f[1].subs(pm, 0))
    return {"I": tuple(Inv), "Phi": tuple(Phi), "force": force}


def _real_antiderivative(phi, g, s):
    # sympy may return log(2s - L) for ∫ 1/(L/2 - s); inside the stroke that argument
    # is negative. log(-arg) has the same derivative and is real on Ω.
    def negative_at_center(e):
        return isinstance(e, sp.log) and e.args[0].subs(s, 0).is_negative is True

    phi = phi.replace(negative_at_center, lambda e: sp.log(-e.args[0]))
    if sp.simplify(sp.diff(phi, s) - g) != 0 or phi.subs(s, 0).is_real is not True:
        raise AssertionError(f"antiderivative {phi} of {g} is not real on the stroke")
    return phi


@cache
def _theta_special_symbolic() -> tuple:
    """θ_special(θ*) as sympy entries: 1 or the group symbol D*, A*, P*."""
    sc = proposition1()
    gsym = dict(zip(("D*", "A*", "P*"), group_symbols(), strict=True))
    out = []
    for entry in sc.theta_special.values():
        if entry == 1:
            out.append(sp.Integer(1))
            continue
        match = [g for g, e in sc.groups.items() if sp.simplify(e - entry) == 0]
        if len(match) != 1:
            raise AssertionError(f"θ_special entry {entry} is not a group")
        out.append(gsym[match[0]])
    return tuple(out)


@cache
def _free_rhs() -> ca.Function:
    """f(x*, θ*) = model rhs at u = 0 and θ_special(θ*), from sympy."""
    m = nominal_model()
    sub = dict(zip(m.theta, _theta_special_symbolic(), strict=True))
    f = m.rhs("pos").subs(m.u, 0).subs(sub)
    return sympy_function(
        "free_rhs", [("x", list(m.x)), ("theta_star", list(group_symbols()))], [("dx", f)]
    )


@cache
def _invariant_functions() -> tuple[ca.Function, ca.Function]:
    """(I(x*, θ*), rest-point residual and state) in nondimensional coordinates."""
    m = nominal_model()
    inv = closed_chamber_invariants()
    sub = dict(zip(m.theta, _theta_special_symbolic(), strict=True))
    gs = list(group_symbols())
    I_f = sympy_function(
        "invariants",
        [("x", list(m.x)), ("theta_star", gs)],
        [("I", sp.Matrix([e.subs(sub) for e in inv["I"]]))],
    )
    # Rest point on the invariant curve: p± = I± + Φ±(s), v = 0, force = 0.
    s = m.x[0]
    Ip, Im = sp.symbols("I_p I_m", real=True)
    p_on = (Ip + inv["Phi"][0].subs(sub), Im + inv["Phi"][1].subs(sub))
    force = inv["force"].subs(sub).subs({m.x[2]: p_on[0], m.x[3]: p_on[1]})
    # s = (L/2) tanh(z) keeps Newton's iterates inside the stroke (L = 1 here).
    z = sp.Symbol("z", real=True)
    half = sp.Rational(1, 2) * sub[m.params["L"]]
    s_of_z = half * sp.tanh(z)
    syms = {z: None, Ip: None, Im: None}
    zs = ca.SX.sym("z")
    Isx = ca.SX.sym("I", 2)
    th = ca.SX.sym("theta_star", 3)
    smap = {z: zs, Ip: Isx[0], Im: Isx[1], **{g: th[k] for k, g in enumerate(gs)}}
    del syms
    res = to_casadi(force.subs(s, s_of_z), smap, guard_sqrt=False)
    s_sx = to_casadi(s_of_z, smap)
    state = ca.vertcat(
        s_sx, 0, to_casadi(p_on[0].subs(s, s_of_z), smap), to_casadi(p_on[1].subs(s, s_of_z), smap)
    )
    rest = ca.Function(
        "rest", [zs, Isx, th], [res, state], ["z", "I", "theta_star"], ["residual", "x_rest"]
    )
    return I_f, rest


def initial_states(theta_star, settings: ObjectiveSettings) -> np.ndarray:
    """The K seeded initial states x*(0) (shape K×4) at θ* (see module docstring)."""
    xi = _unit_samples(settings.n_initial_states, settings.seed)
    return np.asarray(_initial_state_expr(ca.DM(theta_star), xi, settings), dtype=float)


def _unit_samples(K: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(0.0, 1.0, size=(int(K), 4))


def _initial_state_expr(theta_star, xi: np.ndarray, st: ObjectiveSettings):
    P = theta_star[2]
    rows = []
    for x1, x2, x3, x4 in xi:
        rows.append(
            ca.horzcat(
                st.s_half_width * (2 * x1 - 1), st.velocity_scale * P * (2 * x2 - 1), P * x3, P * x4
            )
        )
    return ca.vertcat(*rows)


# --------------------------------------------------------------------------------------
# The objective
# --------------------------------------------------------------------------------------
class FreeResponseObjective:
    """The Step 1 objective J(θ*) with casadi Functions built once.

    Parameters
    ----------
    settings : ObjectiveSettings

    Attributes
    ----------
    exact : casadi.Function
        θ* -> (J, per-start overshoots (K), p± range over all starts (min, max)), with
        the exact max over the time grid.
    smooth : casadi.Function
        θ* -> J with the log-sum-exp max, differentiable (through CVODES sensitivities
        and the rootfinder).
    """

    def __init__(self, settings: ObjectiveSettings | None = None):
        self.settings = st = settings or ObjectiveSettings()
        self._last: tuple = (None, None)  # (θ*, exact outputs) of the last evaluation
        K = int(st.n_initial_states)
        self.xi = _unit_samples(K, st.seed)
        f = _free_rhs()
        X = ca.SX.sym("X", 4 * K)
        th = ca.SX.sym("theta_star", 3)
        ode = ca.vertcat(*[f(X[4 * k : 4 * k + 4], th) for k in range(K)])
        self.t_grid = np.linspace(0.0, float(st.horizon), int(st.n_time))
        opts = {"abstol": st.atol, "reltol": st.rtol, "max_num_steps": 200000}
        self._integrator = ca.integrator(
            "free_response",
            "cvodes",
            {"x": X, "p": th, "ode": ode},
            0.0,
            list(self.t_grid[1:]),
            opts,
        )
        thm = ca.MX.sym("theta_star", 3)
        x0 = _initial_state_expr(thm, self.xi, st)  # K×4
        x0_flat = ca.reshape(x0.T, 4 * K, 1)
        traj = self._integrator(x0=x0_flat, p=thm)["xf"]  # 4K × (N-1)
        traj = ca.horzcat(x0_flat, traj)
        Qd = ca.DM(list(st.Q))
        I_f, rest = _invariant_functions()
        if st.reference == "equilibrium":
            root = ca.rootfinder(
                "rest_point",
                "newton",
                rest,
                {"abstol": 1e-14, "max_iter": 100, "error_on_fail": False},
            )
        over_exact, over_smooth, pmin, pmax = [], [], [], []
        for k in range(K):
            xk = traj[4 * k : 4 * k + 4, :]
            if st.reference == "equilibrium":
                x0k = x0_flat[4 * k : 4 * k + 4]
                z0 = ca.atanh(2 * x0k[0])  # L* = 1: s = tanh(z)/2
                zr = root(z0, I_f(x0k, thm), thm)[0]
                xref = rest(zr, I_f(x0k, thm), thm)[1]
                e = xk - ca.repmat(xref, 1, xk.shape[1])
            else:
                e = xk
            q = ca.sum1(ca.repmat(Qd, 1, e.shape[1]) * e**2)
            r = q / q[0]
            m = ca.mmax(r)
            over_exact.append(m)
            over_smooth.append(m + ca.log(ca.sum2(ca.exp(st.beta * (r - m)))) / st.beta)
            pmin.append(ca.mmin(xk[2:4, :]))
            pmax.append(ca.mmax(xk[2:4, :]))
        ex = ca.vertcat(*over_exact)
        sm = ca.vertcat(*over_smooth)
        if st.aggregate == "mean":
            J_ex, J_sm = ca.sum1(ex) / K, ca.sum1(sm) / K
        else:
            J_ex = ca.mmax(ex)
            mm = ca.mmax(sm)
            J_sm = mm + ca.log(ca.sum1(ca.exp(st.beta * (sm - mm)))) / st.beta
        prange = ca.vertcat(ca.mmin(ca.vertcat(*pmin)), ca.mmax(ca.vertcat(*pmax)))
        # Numerical existence as a smooth constraint for the NLP: the pressures of every
        # start, divided by P*, stay in [0, 1]. Log-sum-exp over all samples over-estimates
        # the max (and under-estimates the min) by at most log(2 K N)/OMEGA_BETA, so the
        # smooth constraint is conservative; the optimum is re-checked with the exact one.
        pn = ca.vec(ca.vertcat(*[traj[4 * k + 2 : 4 * k + 4, :] for k in range(K)])) / thm[2]
        hi, lo = ca.mmax(pn), ca.mmin(pn)
        b = OMEGA_BETA
        smax = hi + ca.log(ca.sum1(ca.exp(b * (pn - hi)))) / b
        smin = lo - ca.log(ca.sum1(ca.exp(-b * (pn - lo)))) / b
        self.omega_margins = ca.Function(
            "omega_margins", [thm], [ca.vertcat(smin, 1 - smax)], ["theta_star"], ["g"]
        )
        self.exact = ca.Function(
            "J_exact", [thm], [J_ex, ex, prange], ["theta_star"], ["J", "overshoot", "p_range"]
        )
        self.smooth = ca.Function("J_smooth", [thm], [J_sm], ["theta_star"], ["J"])
        self._traj = ca.Function("trajectories", [thm], [traj], ["theta_star"], ["x"])

    def _exact_at(self, th: list[float]):
        # The last θ*'s exact outputs: J and the existence of the same free responses are
        # asked one after the other at each grid point (one CVODES run, not two).
        key = tuple(th)
        if self._last[0] != key:
            self._last = (key, self.exact(th))
        return self._last[1]

    def __call__(self, theta_star) -> float:
        """J(θ*) with the exact max over the time grid."""
        return float(self._exact_at(_as_theta_star(theta_star))[0])

    def stays_in_omega(self, theta_star) -> tuple[bool, float, float]:
        """Numerical existence of every free response: (ok, min p±*/P*, max p±*/P*).

        Exact over the time grid; Ω bounds the pressures to [0, P*] (s cannot reach the
        end stops first: a closed chamber's pressure grows without bound there).
        """
        th = _as_theta_star(theta_star)
        pr = np.asarray(self._exact_at(th)[2], dtype=float).ravel() / th[2]
        return bool(pr[0] >= 0 and pr[1] <= 1), float(pr[0]), float(pr[1])

    def details(self, theta_star) -> dict:
        """J, the overshoot of every start and the pressure range (Ω check) at θ*."""
        th = _as_theta_star(theta_star)
        J, ex, pr = self._exact_at(th)
        ex = np.asarray(ex, dtype=float).ravel()
        pr = np.asarray(pr, dtype=float).ravel()
        return {
            "J": float(J),
            "overshoot_per_start": ex.tolist(),
            "worst_start": int(np.argmax(ex)),
            "p_star_min": float(pr[0]),
            "p_star_max": float(pr[1]),
            "pressures_stay_in_omega": bool(pr[0] >= 0 and pr[1] <= th[2]),
        }

    def trajectories(self, theta_star) -> np.ndarray:
        """x*(t) of every start: array (K, 4, n_time) on :attr:`t_grid`."""
        K = int(self.settings.n_initial_states)
        x = np.asarray(self._traj(_as_theta_star(theta_star)), dtype=float)
        return x.reshape(K, 4, -1)


def _as_theta_star(theta_star) -> list[float]:
    vals = [float(v) for v in theta_star]
    if len(vals) != 3 or any(not np.isfinite(v) or v <= 0 for v in vals) or vals[1] > 1:
        raise ParameterError(
            f"theta_star = {theta_star!r} is out of range: need D* > 0, 0 < A* <= 1, P* > 0"
        )
    return vals
