"""The multiple-shooting least-squares problem (casadi), built once per problem shape.

Decision variables
------------------
* q: log θ_j − log θ0_j for the free parameters (θ positive by construction; O(1));
* z_k: the state at the shooting nodes, in units of the model's state scale x_s(θ0)
  (:meth:`ModelAdapter.state_scale`), one node every ``K`` samples. The first node is the
  initial state: measured and unmeasured components alike are estimated.

Between samples the input is the cubic spline through the samples (a linear
interpolation biases weakly identified parameters such as L by percents at 20 samples
per period of the fastest input component); each sample interval is integrated by
``substeps`` classical Runge-Kutta steps. The residuals are (y(x(t_i)) − y_i)/σ_i per
output, the objective ½‖r‖², the continuity z_{k+1} = Φ(z_k) the equality constraints.
IPOPT gets the Gauss-Newton Hessian JᵀJ of the residuals (constraint curvature dropped),
through nlpsol's ``hess_lag`` option.

Everything that depends on the data (samples, input, weights, θ0, x_s) is an NLP
*parameter*, so the solver is built once per (intervals, K, substeps, outputs, free set)
and reused across starts and records.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

__all__ = ["ShootingProblem", "shooting_problem", "sample_step"]


@lru_cache(maxsize=8)
def sample_step(adapter, substeps: int) -> ca.Function:
    """``(z, theta, xs, u0, u1, du0, du1, h) -> z_next``: one sample interval.

    z is the state over xs. The input is the cubic Hermite piece through (u0, u1) with
    slopes (du0, du1) [m/s] (the cubic spline through the samples when the slopes are
    the spline's); ``substeps`` classical RK4 steps span the interval of length h [s].
    """
    f = adapter.rhs()
    nx, npar = adapter.n_states, adapter.n_params
    z = ca.SX.sym("z", nx)
    th = ca.SX.sym("theta", npar)
    xs = ca.SX.sym("xs", nx)
    u0, u1, du0, du1, h = (ca.SX.sym(n) for n in ("u0", "u1", "du0", "du1", "h"))

    def F(zz, tau):
        t2, t3 = tau * tau, tau * tau * tau
        u = (
            (2 * t3 - 3 * t2 + 1) * u0
            + (t3 - 2 * t2 + tau) * h * du0
            + (-2 * t3 + 3 * t2) * u1
            + (t3 - t2) * h * du1
        )
        return f(zz * xs, u, th) / xs

    dt = 1.0 / substeps
    zz = z
    for i in range(substeps):
        tau = i * dt
        k1 = F(zz, tau)
        k2 = F(zz + 0.5 * h * dt * k1, tau + 0.5 * dt)
        k3 = F(zz + 0.5 * h * dt * k2, tau + 0.5 * dt)
        k4 = F(zz + h * dt * k3, tau + dt)
        zz = zz + h * dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("sample_step", [z, th, xs, u0, u1, du0, du1, h], [zz])


@lru_cache(maxsize=8)
def interval_function(adapter, K: int, substeps: int, outputs: tuple) -> ca.Function:
    """``(z, theta, xs, u[K+1], du[K+1], h[K]) -> (z_end, Y[ny x K])``: K samples from a node.

    Y holds the outputs at the node and the K−1 samples after it.
    """
    step = sample_step(adapter, substeps)
    yf = adapter.output_function(outputs)
    nx, npar = adapter.n_states, adapter.n_params
    z = ca.SX.sym("z", nx)
    th = ca.SX.sym("theta", npar)
    xs = ca.SX.sym("xs", nx)
    u = ca.SX.sym("u", K + 1)
    du = ca.SX.sym("du", K + 1)
    h = ca.SX.sym("h", K)
    ys = []
    zz = z
    for j in range(K):
        ys.append(yf(zz * xs, th))
        zz = step(zz, th, xs, u[j], u[j + 1], du[j], du[j + 1], h[j])
    return ca.Function("interval", [z, th, xs, u, du, h], [zz, ca.horzcat(*ys)])


@dataclass
class ShootingProblem:
    """A built multiple-shooting NLP (see the module docstring)."""

    solver: ca.Function
    n_int: int
    K: int
    n_free: int
    nx: int
    ny: int
    n_w: int
    n_p: int
    substeps: int
    outputs: tuple

    def pack_p(self, logth0, xs, u, du, h, Ymeas, W) -> np.ndarray:
        """NLP parameter vector: log θ0, x_s, input samples and slopes, steps,
        measurements, weights."""
        return np.concatenate(
            [
                logth0,
                xs,
                u.ravel(),
                du.ravel(),
                h.ravel(),
                Ymeas.ravel(order="F"),
                W.ravel(order="F"),
            ]
        )

    def split_w(self, w):
        q = np.asarray(w[: self.n_free]).ravel()
        Z = np.asarray(w[self.n_free :]).reshape(self.n_int + 1, self.nx).T
        return q, Z


@lru_cache(maxsize=4)
def shooting_problem(
    adapter, n_int: int, K: int, substeps: int, outputs: tuple, free: tuple, ipopt: tuple = ()
) -> ShootingProblem:
    """Build (or fetch) the NLP for ``n_int`` intervals of ``K`` samples.

    Parameters
    ----------
    adapter : ModelAdapter
    n_int, K, substeps : int
    outputs : tuple of str
        Measured outputs, in the order of the measurement rows.
    free : tuple of bool
        Which parameters are estimated (the others stay at θ0).
    ipopt : tuple of (key, value)
        Extra IPOPT options.
    """
    nx, npar, ny = adapter.n_states, adapter.n_params, len(outputs)
    n_free = int(sum(free))
    N = n_int * K  # samples before the last node
    q = ca.MX.sym("q", n_free)
    Z = ca.MX.sym("Z", nx, n_int + 1)
    logth0 = ca.MX.sym("logth0", npar)
    xs = ca.MX.sym("xs", nx)
    u = ca.MX.sym("u", N + 1)
    du = ca.MX.sym("du", N + 1)
    h = ca.MX.sym("h", N)
    Ym = ca.MX.sym("Ym", ny, N + 1)
    W = ca.MX.sym("W", ny, N + 1)
    sel = np.zeros((npar, max(n_free, 1)))
    j = 0
    for i, fr in enumerate(free):
        if fr:
            sel[i, j] = 1.0
            j += 1
    logth = logth0 + (ca.mtimes(ca.DM(sel[:, :n_free]), q) if n_free else 0)
    th = ca.exp(logth)
    F = interval_function(adapter, K, substeps, outputs).map(n_int, "serial")
    Uk = ca.horzcat(*[u[k * K : (k + 1) * K + 1] for k in range(n_int)])
    dUk = ca.horzcat(*[du[k * K : (k + 1) * K + 1] for k in range(n_int)])
    Hk = ca.reshape(h, K, n_int)
    Zend, Yk = F(Z[:, :n_int], ca.repmat(th, 1, n_int), ca.repmat(xs, 1, n_int), Uk, dUk, Hk)
    # Yk is ny x (K n_int), interval by interval: samples 0..N-1; the last node adds N.
    yf = adapter.output_function(outputs)
    Ylast = yf(Z[:, n_int] * xs, th)
    Ypred = ca.horzcat(Yk, Ylast)
    r = ca.vec(W * (Ypred - Ym))
    g = ca.vec(Z[:, 1:] - Zend)
    w = ca.vertcat(q, ca.vec(Z))
    p = ca.vertcat(logth0, xs, u, du, h, ca.vec(Ym), ca.vec(W))
    f = 0.5 * ca.sumsqr(r)
    J = ca.jacobian(r, w)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", g.numel())
    hess = ca.Function(
        "nlp_hess_l",
        [w, p, lam_f, lam_g],
        [ca.triu(lam_f * ca.mtimes(J.T, J))],
        ["x", "p", "lam_f", "lam_g"],
        ["triu_hess_gamma_x_x"],
    )
    opts = {
        "hess_lag": hess,
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.tol": 1e-10,
        "ipopt.acceptable_tol": 1e-7,
        "ipopt.max_iter": 200,
        "ipopt.mu_strategy": "adaptive",
    }
    opts.update({f"ipopt.{k}": v for k, v in ipopt})
    solver = ca.nlpsol("shooting", "ipopt", {"x": w, "p": p, "f": f, "g": g}, opts)
    return ShootingProblem(
        solver=solver,
        n_int=n_int,
        K=K,
        n_free=n_free,
        nx=nx,
        ny=ny,
        n_w=int(w.numel()),
        n_p=int(p.numel()),
        substeps=substeps,
        outputs=outputs,
    )
