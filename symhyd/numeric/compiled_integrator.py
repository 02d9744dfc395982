"""A compiled Rosenbrock integrator for :func:`symhyd.numeric.simulation.simulate` (``method="rosenbrock"``).

Why
---
casadi's CVODES interface costs a few µs per internal step whatever the right-hand side
costs, and the nominal model's right-hand side is a few dozen flops. Here the whole
stepping loop runs in C: one call per simulation, no Python or casadi dispatch per step.

What is compiled
----------------
The model functions are *not* retyped: they are the casadi Functions that the CVODES
path integrates, built by :func:`symhyd.numeric.simulation._dae` from the translated sympy model
(the guarded right-hand side evaluated at the state projected onto the closed box, the
signal's casadi expression built in, the scaled state z = x / x_scale, normalized time
τ = (t − t0)/T). From them casadi's AD gives the Jacobian ∂f/∂z and ∂f/∂τ, and
:func:`symhyd.numeric.simulation.region_margins` gives the six face margins. casadi's
CodeGenerator writes all three to C; a small driver (:data:`DRIVER_TEMPLATE`) is
appended and the file is compiled with the system C compiler into a cache directory,
under a name that is the hash of the source and the compile command (so a stale binary
is never loaded), and loaded with ctypes. One library per signal kind (sine, constant).

The method
----------
A stiffly accurate, L-stable Rosenbrock method in the form of Hairer's ``rodas.f``
(stage equations (I/(hγ) − J) k_s = f(τ + α_s h, z + Σ A_sj k_j) + Σ (C_sj/h) k_j
+ h d_s ∂f/∂τ, the last stage's k is the embedded error estimate), table-driven:

``"rodas5p"`` (default, :data:`DEFAULT_TABLEAU`)
    Rodas5P (Steinebach 2023; the coefficients of OrdinaryDiffEq.jl): order 5(4),
    8 stages, dense output of order 4, built to avoid the order reduction of RODAS4 on
    stiff problems.
``"rodas4"``
    RODAS4 (Hairer & Wanner, *Solving ODEs II*, §VI.4; ``rodas.f``, METH = 1): order
    4(3), 6 stages, dense output of order 3.

Measured on the 16 points of ``bench_point.py --quick`` (rtol 1e-9, atol 1e-11):
Rodas5P takes 2-4x fewer steps than RODAS4 (RODAS4 loses order on the strongly damped,
low-frequency points: up to 4x the steps of CVODES there) and is about 2x faster.

Each step costs one Jacobian (with f and ∂f/∂τ at the step start, from casadi's AD),
one 4×4 LU factorization and NS − 1 further right-hand-side evaluations. Error weights
are ``atol + rtol max(|z_i|, |z_new,i|)`` per component of the scaled state (so ``atol``
is in units of ``x_scale``, as for CVODES); the step size controller is rodas' (safety
0.9, step ratio in [1/5, 6]) with Gustafsson's predictive (PI-type) control.

Input kinks
-----------
The valve flows B(r, u) switch branch with the sign of u, so the right-hand side is not
smooth where the input crosses zero. Steps end exactly at those times
(:func:`input_breakpoints`: the zeros of the sine) and the next step takes its Jacobian
from the side it goes to; measured at f* = 10: 11 instead of 57 rejected steps and 38%
fewer right-hand-side evaluations.

Freeze outside Ω
----------------
As for CVODES, the right-hand side is frozen (zero) outside Ω (freeze = 1). Inside Ω
nothing changes; but Rosenbrock stages that reach beyond a face see a zero derivative
instead of the singular one at s → ±L/2 (volumes → 0). Without the freeze, 8 of 400
sampled paper points that escape through ``s_upper`` ended in a step-size collapse
just before the wall; with it they escape, at the CVODES escape time within 1e-9.

Output and escape
-----------------
Grid outputs are the dense output evaluated at the grid times inside each accepted step
(no stepping to output times). After each accepted step the face margins at its end are
checked; if the state has left Ω (the test of :func:`symhyd.numeric.simulation.simulate`: s
margins > 0 and pressure margins >= 0 inside), the first sign change of the smallest
margin is bracketed on the dense output (8 samples), refined there by the Illinois method,
and then polished with *exact sub-steps*: a step of size θh from the step start
(same Jacobian), Illinois on θ, to a relative accuracy ``escape_rtol`` in t_e − t0.
Integration stops at the escape. Where the step size collapses at a wall (the volume
→ 0 makes the dynamics singular), a rejected step that ends outside Ω and is shorter
than ``escape_rtol`` (t − t0) is taken as the bracket of the escape, and a state that
the current rate of its (affine) face margins carries onto a face within that tolerance
has escaped there. When the state leaves through a pressure face and would reach a wall
(s = ±L/2) within the escape tolerance as well (the chamber volume → 0 drives its
pressure out of [0, P]), the wall is reported (``x_escape`` is then the state at the
pressure crossing): on the paper grid, CVODES and tight-tolerance (1e-12) runs of both
methods name the wall at the 6 points where this tie occurs. Like the CVODES path, only the end of each step is
tested, so an excursion that leaves and re-enters Ω inside one step is not seen.

Failures (status ``"integrator_failure"``): more than ``max_steps`` steps between two
output times (CVODES' semantics of ``max_steps``), a step size below 1e-14 of the time,
non-finite values that 20 step reductions do not cure, or a singular iteration matrix.
"""

from __future__ import annotations

import ctypes
import hashlib
import math
import os
import shutil
import subprocess
import threading
from functools import cache
from pathlib import Path

import numpy as np

from symhyd.codegen.build import CFLAGS, LDLIBS, SHARED_FLAGS, CodegenBuildError, default_compiler

__all__ = [
    "CompiledIntegratorBuildError",
    "DRIVER_TEMPLATE",
    "build_shared_library",
    "default_cache_dir",
    "generated_source",
    "integrate",
    "library_for",
]

#: Tableau used by simulate(method="rosenbrock").
DEFAULT_TABLEAU = "rodas5p"
_PREFIX = "symhyd_ros"

# Status codes of the C driver.
_INSIDE, _ESCAPED = 0, 1
_FAILURES = {
    2: "maximum number of steps between two output times (max_steps) reached",
    3: "step size too small",
    4: "non-finite right-hand side or state (repeated step reductions did not help)",
    5: "singular iteration matrix (I/(h gamma) - J)",
}


class CompiledIntegratorBuildError(CodegenBuildError):
    """The compiled integrator could not be built (no compiler, or compiling failed)."""


# ---------------------------------------------------------------------------------------
# The C driver (appended to casadi's generated model functions)
# ---------------------------------------------------------------------------------------

#: C source of the Rosenbrock driver (the tableau is filled in by :func:`tableau_source`). ``{P}`` is the prefix of the generated functions and
#: the ``@..@`` fields are their work-array sizes (filled by :func:`generated_source`).
DRIVER_TEMPLATE = r"""
/* ---- Rosenbrock driver (symhyd.numeric.compiled_integrator) ---------------------------------- */
#include <math.h>
#include <float.h>
#include <string.h>

#define NZ 4
#define NM 6
#define SZ_ARG @SZ_ARG@
#define SZ_RES @SZ_RES@
#define SZ_IW @SZ_IW@
#define SZ_W @SZ_W@

@TABLEAU@

/* Step size control (rodas.f defaults): h_new / h in [1/FAC1, 1/FAC2]. */
static const double SAFE = 0.9, FAC1 = 5.0, FAC2 = 1.0 / 6.0;

typedef struct {
  const double* p;
  long nfev;
  casadi_int iw[SZ_IW + 1];
  double w[SZ_W + 1];
} ctx_t;

static int f_eval(ctx_t* c, const double* z, double tau, double* f) {
  const casadi_real* arg[SZ_ARG + 1];
  casadi_real* res[SZ_RES + 1];
  arg[0] = z; arg[1] = &tau; arg[2] = c->p;
  res[0] = f;
  c->nfev++;
  return {P}_rhs(arg, res, c->iw, c->w, 0);
}

/* f, df/dz (column-major) and df/dtau at (z, tau) in one call. */
static int jac_eval(ctx_t* c, const double* z, double tau, double* f, double* J, double* ft) {
  const casadi_real* arg[SZ_ARG + 1];
  casadi_real* res[SZ_RES + 1];
  arg[0] = z; arg[1] = &tau; arg[2] = c->p;
  res[0] = f; res[1] = J; res[2] = ft;
  c->nfev++;
  return {P}_jac(arg, res, c->iw, c->w, 0);
}

static void margins(ctx_t* c, const double* z, double* m) {
  const casadi_real* arg[SZ_ARG + 1];
  casadi_real* res[SZ_RES + 1];
  arg[0] = z; arg[1] = c->p;
  res[0] = m;
  {P}_margins(arg, res, c->iw, c->w, 0);
}

/* Inside Omega: s margins > 0, pressure margins >= 0 (simulation._inside_np). */
static int inside(const double* m) {
  return m[0] > 0 && m[1] > 0 && m[2] >= 0 && m[3] >= 0 && m[4] >= 0 && m[5] >= 0;
}

static double min_margin(const double* m, int* arg) {
  double v = m[0]; int k = 0;
  for (int i = 1; i < NM; i++) if (m[i] < v) { v = m[i]; k = i; }
  if (arg) *arg = k;
  return v;
}

/* The face crossed at an escape state with margins m (one of them <= 0). At a wall the
   chamber pressure leaves [0, P] within the same escape tolerance (its volume -> 0):
   the wall, the cause, is reported (as the tight-tolerance references do). */
static int escape_face(const double* m) {
  int k;
  if (m[0] <= 0) return 0;
  if (m[1] <= 0) return 1;
  min_margin(m, &k);
  return k;
}

/* A wall (face 0 or 1) that the affine margins carry the inside state zi (rate fi)
   onto within `window` (tau units), else -1. */
static int wall_within(ctx_t* c, const double* zi, const double* fi, double window) {
  double m0[NM], m1[NM], zf[NZ];
  for (int i = 0; i < NZ; i++) zf[i] = zi[i] + fi[i];
  margins(c, zi, m0);
  margins(c, zf, m1);
  for (int j = 0; j < 2; j++) {
    double rate = m1[j] - m0[j];
    if (rate < 0 && m0[j] <= -rate * window) return j;
  }
  return -1;
}

/* LU with partial pivoting of E = I/(h gamma) - J (J column-major); 0 if singular. */
static int lu_factor(double fac, const double* J, double E[NZ][NZ], int piv[NZ]) {
  for (int i = 0; i < NZ; i++)
    for (int j = 0; j < NZ; j++) E[i][j] = (i == j ? fac : 0.0) - J[i + NZ * j];
  for (int k = 0; k < NZ; k++) {
    int r = k; double big = fabs(E[k][k]);
    for (int i = k + 1; i < NZ; i++) if (fabs(E[i][k]) > big) { big = fabs(E[i][k]); r = i; }
    if (!(big > 0.0) || !isfinite(big)) return 0;
    piv[k] = r;
    if (r != k) for (int j = 0; j < NZ; j++) { double t = E[k][j]; E[k][j] = E[r][j]; E[r][j] = t; }
    const double dinv = 1.0 / E[k][k];
    for (int i = k + 1; i < NZ; i++) {
      double l = E[i][k] * dinv;
      E[i][k] = l;
      for (int j = k + 1; j < NZ; j++) E[i][j] -= l * E[k][j];
    }
    E[k][k] = dinv;  /* lu_solve multiplies by the reciprocal pivot */
  }
  return 1;
}

/* Whole rows (multipliers included) were swapped: permute b first, then substitute. */
static void lu_solve(double E[NZ][NZ], const int piv[NZ], double* b) {
  for (int k = 0; k < NZ; k++) {
    int r = piv[k];
    if (r != k) { double t = b[k]; b[k] = b[r]; b[r] = t; }
  }
  for (int k = 0; k < NZ; k++)
    for (int i = k + 1; i < NZ; i++) b[i] -= E[i][k] * b[k];
  for (int k = NZ - 1; k >= 0; k--) {
    for (int j = k + 1; j < NZ; j++) b[k] -= E[k][j] * b[j];
    b[k] *= E[k][k];
  }
}

/* One Rosenbrock step of size h from (tau, z) with f0, J, ft at (tau, z), in the form of
   rodas.f: (I/(h gamma) - J) k_s = f(tau + alpha_s h, z + sum_j A_sj k_j)
   + sum_j (C_sj / h) k_j + h d_s ft. The last stage's k is the error estimate, and
   z_new = (last stage's argument) + k_last (stiffly accurate). Returns 0 on success, 5 if
   the matrix is singular, 4 on a non-finite value. */
static int ros_step(ctx_t* c, const double* z, double tau, double h, const double* f0,
                    const double* J, const double* ft, double k[NS][NZ], double* zn) {
  double E[NZ][NZ]; int piv[NZ];
  double y[NZ], dy[NZ];
  if (!lu_factor(1.0 / (h * GAMMA), J, E, piv)) return 5;
  /* The explicit inverse (4 solves once): each stage is then a matrix-vector product,
     whose 16 products are independent, instead of a serial triangular solve. */
  double Einv[NZ][NZ];
  for (int j = 0; j < NZ; j++) {
    double e[NZ] = {0};
    e[j] = 1.0;
    lu_solve(E, piv, e);
    for (int i = 0; i < NZ; i++) Einv[i][j] = e[i];
  }
  const double hi = 1.0 / h;
  for (int st = 0; st < NS; st++) {
    for (int i = 0; i < NZ; i++) {
      double acc = z[i];
      for (int j = 0; j < st; j++) acc += RA[st][j] * k[j][i];
      y[i] = acc;
    }
    if (st == 0) memcpy(dy, f0, sizeof dy);
    else if (f_eval(c, y, tau + RALPHA[st] * h, dy)) return 4;
    for (int i = 0; i < NZ; i++) {
      double acc = dy[i] + h * RD[st] * ft[i];
      for (int j = 0; j < st; j++) acc += RC[st][j] * hi * k[j][i];
      k[st][i] = acc;
    }
    double r[NZ];
    memcpy(r, k[st], sizeof r);
    for (int i = 0; i < NZ; i++) {
      double acc = 0.0;
      for (int j = 0; j < NZ; j++) acc += Einv[i][j] * r[j];
      k[st][i] = acc;
    }
  }
  for (int i = 0; i < NZ; i++) {
    zn[i] = y[i] + k[NS - 1][i];
    if (!isfinite(zn[i])) return 4;
  }
  return 0;
}

/* Dense output of the last accepted step at s = (tau_q - tau)/h in [0, 1]:
   z0 (1 - s) + s (z1 + (1 - s) (q_0 + s (q_1 + s (...)))), q_m = sum_j H_mj k_j. */
static void dense(const double* z0, const double* z1, const double q[NQ][NZ], double s,
                  double* out) {
  const double s1 = 1.0 - s;
  for (int i = 0; i < NZ; i++) {
    double inner = q[NQ - 1][i];
    for (int m = NQ - 2; m >= 0; m--) inner = q[m][i] + s * inner;
    out[i] = z0[i] * s1 + s * (z1[i] + s1 * inner);
  }
}

static double g_dense(ctx_t* c, const double* z0, const double* z1, const double q[NQ][NZ],
                      double s) {
  double zz[NZ], m[NM];
  dense(z0, z1, q, s, zz);
  margins(c, zz, m);
  return min_margin(m, 0);
}

/* Smallest margin after an exact sub-step of size s h from the step start. */
static double g_exact(ctx_t* c, const double* z, double tau, double h, const double* f0,
                      const double* J, const double* ft, double s, double* zs, int* ok) {
  double k[NS][NZ], m[NM];
  if (ros_step(c, z, tau, s * h, f0, J, ft, k, zs)) { *ok = 0; return 0.0; }
  margins(c, zs, m);
  return min_margin(m, 0);
}

static void store(const double* p, const double* z, double* x) {
  for (int i = 0; i < NZ; i++) x[i] = z[i] * p[8 + i];  /* x = z * x_scale */
}

/* Integrate from tau_out[0] to tau_out[n_out-1].
   tau_break (n_break, increasing): where the right-hand side is not smooth (the input
   changes sign); steps end exactly there instead of being rejected across them.
   x_out (n_out x 4): states x at the grid times reached inside Omega.
   result: [tau where it stopped, tau_escape, x_escape (4)]
   counts: [status, steps, rhs evals, n_in, jacobians, rejected, face, polish evals]  */
int {P}_integrate(const double* z0, const double* p, long n_out, const double* tau_out,
                  long n_break, const double* tau_break, double rtol, double atol, long max_steps, double escape_rtol, double h0,
                  double* x_out, double* result, long* counts) {
  ctx_t c; c.p = p; c.nfev = 0;
  double z[NZ], zn[NZ], f0[NZ], J[NZ * NZ], ft[NZ], k[NS][NZ], q[NQ][NZ], m[NM];
  double tau = tau_out[0], tend = tau_out[n_out - 1];
  double h = h0 > 0 ? h0 : 1e-6 * (tend - tau);
  double hacc = 0.0, erracc = 0.0, hopt = h;
  long steps = 0, since_out = 0, njac = 0, nrej = 0, n_bad = 0;
  long kout = 1, kb = 0, status = _INSIDE_, face = -1;
  int reject = 0, have_jac = 0, after_break = 0;
  memcpy(z, z0, sizeof z);
  store(p, z, x_out);
  result[0] = tau; result[1] = NAN;
  for (int i = 0; i < NZ; i++) result[2 + i] = NAN;
  counts[7] = 0;
  for (;;) {
    if (tau >= tend) { status = _INSIDE_; break; }
    if (since_out >= max_steps) { status = 2; break; }
    if (!(0.1 * fabs(h) > fabs(tau) * 1e-14) || !(h > 1e-300)) { status = 3; break; }
    int last = 0, at_break = 0;
    double h_req = h, tstop = tend;
    while (kb < n_break && tau_break[kb] <= tau) kb++;
    if (kb < n_break && tau_break[kb] < tend) tstop = tau_break[kb];
    if (tau + 1.0001 * h >= tstop) {
      h = tstop - tau;
      if (tstop == tend) last = 1; else at_break = 1;
    }
    if (!have_jac) {
      /* Right after a breakpoint the input is ~0 with either sign: take J and df/dtau
         from the side the step goes to (1e-12 in tau is far above sin's rounding). */
      if (jac_eval(&c, z, after_break ? tau + 1e-12 : tau, f0, J, ft)) { status = 4; break; }
      int finite = 1;
      for (int i = 0; i < NZ; i++) finite &= isfinite(f0[i]) && isfinite(ft[i]);
      for (int i = 0; i < NZ * NZ; i++) finite &= isfinite(J[i]);
      if (!finite) { status = 4; break; }
      njac++; have_jac = 1;
    }
    if (h <= escape_rtol * fmax(tau - tau_out[0], 1e-300)) {
      /* Steps below the escape tolerance: the state is pinned against a face (at a wall
         the clamp of s at +-L/2 (1 - 1e-12) and the vanishing volume stall the steps).
         The margins are affine in z, so m(z + d f0) = m(z) + d (m(z + f0) - m(z)): if a
         face is reached within the escape tolerance at the current rate, that is the
         escape. */
      double m0[NM], m1[NM], zf[NZ], ze[NZ];
      for (int i = 0; i < NZ; i++) zf[i] = z[i] + f0[i];
      margins(&c, z, m0);
      margins(&c, zf, m1);
      double dmin = INFINITY, dj[NM]; int fk = -1;
      for (int j = 0; j < NM; j++) {
        double rate = m1[j] - m0[j];
        dj[j] = rate < 0 ? m0[j] / -rate : INFINITY;
        if (dj[j] < dmin) { dmin = dj[j]; fk = j; }
      }
      double window = escape_rtol * fmax(tau + dmin - tau_out[0], 1e-300);
      if (fk >= 0 && dmin <= window) {
        for (int j = 1; j >= 0; j--) if (dj[j] <= window) { fk = j; dmin = dj[j]; }
        for (int i = 0; i < NZ; i++) ze[i] = z[i] + dmin * f0[i];
        while (kout < n_out && tau_out[kout] < tau + dmin) store(p, z, x_out + NZ * kout++);
        face = fk;
        result[1] = tau + dmin;
        store(p, ze, result + 2);
        tau = tau + dmin;
        status = _ESCAPED_;
        break;
      }
    }
    int rc = ros_step(&c, z, tau, h, f0, J, ft, k, zn);
    double err = INFINITY;
    if (rc == 0) {
      err = 0.0;
      for (int i = 0; i < NZ; i++) {
        double sk = atol + rtol * fmax(fabs(z[i]), fabs(zn[i]));
        double e = k[NS - 1][i] / sk;
        err += e * e;
      }
      err = sqrt(err / NZ);
    }
    if (rc == 5 || !isfinite(err)) {
      /* Singular matrix or non-finite values: a much smaller step. */
      if (++n_bad > 20) { status = rc == 5 ? 5 : 4; break; }
      h *= 0.2; reject = 1; nrej++;
      continue;
    }
    double fac = fmax(FAC2, fmin(FAC1, pow(err, ERR_EXP) / SAFE));
    double hnew = h / fac;
    if (err <= 1.0) {
      /* Accepted. Gustafsson's predictive controller. */
      n_bad = 0;
      steps++; since_out++;
      if (steps > 1) {
        double facgus = (hacc / h) * pow(err * err / erracc, ERR_EXP) / SAFE;
        facgus = fmax(FAC2, fmin(FAC1, facgus));
        fac = fmax(fac, facgus);
        hnew = h / fac;
      }
      hacc = h;
      erracc = fmax(1.0e-2, err);
      for (int mq = 0; mq < NQ; mq++)
        for (int i = 0; i < NZ; i++) {
          double acc = 0.0;
          for (int j = 0; j < NS; j++) acc += RH[mq][j] * k[j][i];
          q[mq][i] = acc;
        }
      double tau_new = last ? tend : (at_break ? tstop : tau + h);
      margins(&c, zn, m);
      if (!inside(m)) {
        /* Left Omega in (tau, tau + h]: bracket on the dense output. */
        double sa = 0.0, sb = 1.0, ga, gb;
        double mo[NM];
        margins(&c, z, mo);
        ga = min_margin(mo, 0);
        gb = min_margin(m, 0);
        for (int j = 1; j < 8; j++) {
          double s = j / 8.0, g = g_dense(&c, z, zn, q, s);
          if (g <= 0) { sb = s; gb = g; break; }
          sa = s; ga = g;
        }
        /* Illinois on the dense output. */
        int side = 0;
        for (int it = 0; it < 100 && sb - sa > 1e-14; it++) {
          double s = sb - gb * (sb - sa) / (gb - ga);
          if (!(s > sa && s < sb)) s = 0.5 * (sa + sb);
          double g = g_dense(&c, z, zn, q, s);
          if (g > 0) { sa = s; ga = g; if (side == 1) gb *= 0.5; side = 1; }
          else { sb = s; gb = g; if (side == -1) ga *= 0.5; side = -1; }
        }
        double s_dense = sb;
        /* Polish with exact sub-steps: Illinois on [0, 1], first trial at the dense root. */
        long nf0 = c.nfev;
        double zs[NZ], zb[NZ], za[NZ];
        double a = 0.0, b = 1.0, fa = min_margin(mo, 0), fb = min_margin(m, 0);
        memcpy(zb, zn, sizeof zb);
        memcpy(za, z, sizeof za);
        side = 0;
        for (int it = 0; it < 200; it++) {
          double xtol = escape_rtol * fmax(tau + b * h - tau_out[0], 1e-300) / h;
          if (b - a <= xtol) break;
          double s = (it == 0) ? s_dense : b - fb * (b - a) / (fb - fa);
          if (!(s > a && s < b)) s = 0.5 * (a + b);
          int ok = 1;
          double g = g_exact(&c, z, tau, h, f0, J, ft, s, zs, &ok);
          if (!ok) break;
          if (g > 0) { a = s; fa = g; memcpy(za, zs, sizeof za); if (side == 1) fb *= 0.5; side = 1; }
          else { b = s; fb = g; memcpy(zb, zs, sizeof zb); if (side == -1) fa *= 0.5; side = -1; }
        }
        counts[7] = c.nfev - nf0;
        double tau_e = (b >= 1.0) ? tau_new : tau + b * h;
        while (kout < n_out && tau_out[kout] < tau_e) {
          double zz[NZ];
          dense(z, zn, q, (tau_out[kout] - tau) / h, zz);
          store(p, zz, x_out + NZ * kout);
          kout++;
        }
        double me[NM], fza[NZ];
        margins(&c, zb, me);
        face = escape_face(me);
        if (face >= 2 && !f_eval(&c, za, tau + a * h, fza)) {
          int w = wall_within(&c, za, fza, escape_rtol * (tau_e - tau_out[0]) + (b - a) * h);
          if (w >= 0) face = w;
        }
        result[1] = tau_e;
        store(p, zb, result + 2);
        tau = tau_e;
        status = _ESCAPED_;
        break;
      }
      while (kout < n_out && tau_out[kout] <= tau_new) {
        double zz[NZ];
        double s = (tau_out[kout] - tau) / h;
        if (s >= 1.0) memcpy(zz, zn, sizeof zz);
        else dense(z, zn, q, s, zz);
        store(p, zz, x_out + NZ * kout);
        kout++;
        since_out = 0;
      }
      memcpy(z, zn, sizeof z);
      tau = tau_new;
      have_jac = 0;
      after_break = at_break;
      if (reject) hnew = fmin(hnew, h);
      /* A step cut short at a breakpoint says nothing against the step size before. */
      if (at_break) hnew = fmax(hnew, fmin(h_req, 6.0 * h));
      reject = 0;
      hopt = hnew;
      h = hnew;
    } else {
      /* Rejected. A step that ends outside Omega and is already shorter than the
         escape tolerance brackets the escape: at a wall (s -> +-L/2, volume -> 0) the
         dynamics are singular and the step size would otherwise collapse there. */
      margins(&c, zn, m);
      if (!inside(m) && h <= escape_rtol * fmax(tau + h - tau_out[0], 1e-300)) {
        face = escape_face(m);
        if (face >= 2) {
          int w = wall_within(&c, z, f0, escape_rtol * (tau + h - tau_out[0]) + h);
          if (w >= 0) face = w;
        }
        while (kout < n_out && tau_out[kout] < tau + h) store(p, z, x_out + NZ * kout++);
        result[1] = tau + h;
        store(p, zn, result + 2);
        tau = tau + h;
        status = _ESCAPED_;
        break;
      }
      reject = 1; nrej++;
      h = hnew;
    }
  }
  (void)hopt;
  result[0] = tau;
  counts[0] = status; counts[1] = steps; counts[2] = c.nfev; counts[3] = kout;
  counts[4] = njac; counts[5] = nrej; counts[6] = face;
  return (int)status;
}
"""


# ---------------------------------------------------------------------------------------
# Tableaus (rodas.f form: stage arguments A, stage couplings C/h, nodes alpha, time
# derivative weights d, dense-output rows H; the last stage's k is the error estimate)
# ---------------------------------------------------------------------------------------


def _stiffly_accurate(a_last: list[float], n_extra: int) -> list[list[float]]:
    # The stages after the last "real" one are evaluated at the previous argument plus
    # the previous k (rodas.f / OrdinaryDiffEq): their A rows are a_last, 1, 1, ...
    return [a_last + [1.0] * m for m in range(1, n_extra + 1)]


_RODAS4_A5 = [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950]
#: RODAS4, Hairer & Wanner, rodas.f (METH = 1): order 4(3), 6 stages, dense output of
#: order 3.
RODAS4 = {
    "name": "RODAS4",
    "gamma": 0.25,
    "A": [
        [],
        [1.544],
        [0.9466785280815826, 0.2557011698983284],
        [3.314825187068521, 2.896124015972201, 0.9986419139977817],
        _RODAS4_A5,
        *_stiffly_accurate(_RODAS4_A5, 1),
    ],
    "C": [
        [],
        [-5.6688],
        [-2.430093356833875, -0.2063599157091915],
        [-0.1073529058151375, -9.594562251023355, -20.47028614809616],
        [7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160],
        [
            8.083246795921522,
            -7.981132988064893,
            -31.52159432874371,
            16.31930543123136,
            -6.058818238834054,
        ],
    ],
    "alpha": [0.0, 0.386, 0.21, 0.63, 1.0, 1.0],
    "d": [0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0],
    "H": [
        [
            10.12623508344586,
            -7.487995877610167,
            -34.80091861555747,
            -7.992771707568823,
            1.025137723295662,
            0.0,
        ],
        [
            -0.6762803392801253,
            6.087714651680015,
            16.43084320892478,
            24.76722511418386,
            -6.594389125716872,
            0.0,
        ],
    ],
    "order": 4,
}

_RODAS5P_A6 = [
    -7.502846399306121,
    2.561846144803919,
    -11.627539656261098,
    -0.18268767659942256,
    0.030198172008377946,
]
#: Rodas5P, Steinebach (2023; the coefficients of OrdinaryDiffEq.jl): order 5(4),
#: 8 stages, dense output of order 4, built to avoid RODAS4's order reduction on stiff
#: problems.
RODAS5P = {
    "name": "Rodas5P",
    "gamma": 0.21193756319429014,
    "A": [
        [],
        [3.0],
        [2.849394379747939, 0.45842242204463923],
        [-6.954028509809101, 2.489845061869568, -10.358996098473584],
        [2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641],
        _RODAS5P_A6,
        *_stiffly_accurate(_RODAS5P_A6, 2),
    ],
    "C": [
        [],
        [-14.155112264123755],
        [-17.97296035885952, -2.859693295451294],
        [147.12150275711716, -1.41221402718213, 71.68940251302358],
        [165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306],
        [
            24.854864614690072,
            -3.0009227002832186,
            47.4931110020768,
            5.5814197821558125,
            -0.6610691825249471,
        ],
        [
            30.91273214028599,
            -3.1208243349937974,
            77.79954646070892,
            34.28646028294783,
            -19.097331116725623,
            -28.087943162872662,
        ],
        [
            37.80277123390563,
            -3.2571969029072276,
            112.26918849496327,
            66.9347231244047,
            -40.06618937091002,
            -54.66780262877968,
            -9.48861652309627,
        ],
    ],
    "alpha": [
        0.0,
        0.6358126895828704,
        0.4095798393397535,
        0.9769306725060716,
        0.4288403609558664,
        1.0,
        1.0,
        1.0,
    ],
    "d": [
        0.21193756319429014,
        -0.42387512638858027,
        -0.3384627126235924,
        1.8046452872882734,
        2.325825639765069,
        0.0,
        0.0,
        0.0,
    ],
    "H": [
        [
            25.948786856663858,
            -2.5579724845846235,
            10.433815404888879,
            -2.3679251022685204,
            0.524948541321073,
            1.1241088310450404,
            0.4272876194431874,
            -0.17202221070155493,
        ],
        [
            -9.91568850695171,
            -0.9689944594115154,
            3.0438037242978453,
            -24.495224566215796,
            20.176138334709044,
            15.98066361424651,
            -6.789040303419874,
            -6.710236069923372,
        ],
        [
            11.419903575922262,
            2.8879645146136994,
            72.92137995996029,
            80.12511834622643,
            -52.072871366152654,
            -59.78993625266729,
            -0.15582684282751913,
            4.883087185713722,
        ],
    ],
    "order": 5,
}

#: Tableaus by name.
TABLEAUS = {"rodas4": RODAS4, "rodas5p": RODAS5P}


def _c_matrix(rows: list[list[float]], n: int) -> str:
    body = ",\n  ".join(
        "{" + ", ".join(repr(float(v)) for v in (list(r) + [0.0] * (n - len(r)))) + "}"
        for r in rows
    )
    return "{\n  " + body + "\n}"


def tableau_source(tab: dict) -> str:
    """C definitions (NS, NQ, GAMMA, RA, RC, RALPHA, RD, RH, ERR_EXP) of a tableau."""
    ns, nq = len(tab["alpha"]), len(tab["H"])
    if not (len(tab["A"]) == len(tab["C"]) == len(tab["d"]) == ns):
        raise ValueError(f"inconsistent tableau {tab['name']}")
    vec = lambda v: "{" + ", ".join(repr(float(x)) for x in v) + "}"  # noqa: E731
    return "\n".join(
        [
            f"/* {tab['name']} */",
            f"#define NS {ns}",
            f"#define NQ {nq}",
            f"#define ERR_EXP (1.0 / {tab['order']}.0)",
            f"static const double GAMMA = {tab['gamma']!r};",
            f"static const double RA[NS][NS] = {_c_matrix(tab['A'], ns)};",
            f"static const double RC[NS][NS] = {_c_matrix(tab['C'], ns)};",
            f"static const double RALPHA[NS] = {vec(tab['alpha'])};",
            f"static const double RD[NS] = {vec(tab['d'])};",
            f"static const double RH[NQ][NS] = {_c_matrix(tab['H'], ns)};",
        ]
    )


# ---------------------------------------------------------------------------------------
# Generated source
# ---------------------------------------------------------------------------------------


@cache
def model_functions(signal_cls: type):
    """(rhs, jac, margins) casadi Functions of the scaled state for a signal class.

    Built from :func:`symhyd.numeric.simulation._dae` (the CVODES path's dynamics, freeze flag
    included), so the compiled method integrates exactly the same right-hand side.

    Returns
    -------
    tuple of casadi.Function
        ``rhs(z[4], tau, p) -> dz/dtau``; ``jac(z, tau, p) -> (dz/dtau, d/dz (4x4
        dense, column-major), d/dtau)``; ``margins(z, p) -> m[6]`` (the order of
        :data:`symhyd.numeric.simulation.ESCAPE_REASONS`).
    """
    import casadi as ca

    from symhyd.numeric.simulation import _dae, region_margins

    dae = _dae("casadi", signal_cls)
    z5, tau, p = dae["x"], dae["t"], dae["p"]
    z = ca.SX.sym("z", 4)
    ode = ca.substitute(dae["ode"][0:4], z5, ca.vertcat(z, 0))
    jz = ca.densify(ca.jacobian(ode, z))
    jt = ca.densify(ca.jacobian(ode, tau))
    rhs = ca.Function(f"{_PREFIX}_rhs", [z, tau, p], [ode], ["z", "tau", "p"], ["f"])
    jac = ca.Function(
        f"{_PREFIX}_jac", [z, tau, p], [ode, jz, jt], ["z", "tau", "p"], ["f", "dfdz", "dfdtau"]
    )
    th, xs, eps = p[0:8], p[8:12], p[14]
    x = z * xs
    m = ca.vertcat(*region_margins(x[0], x[2], x[3], th[2], th[7], eps))
    marg = ca.Function(f"{_PREFIX}_margins", [z, p], [m], ["z", "p"], ["m"])
    return rhs, jac, marg


@cache
def generated_source(signal_cls: type, tableau: str | None = None) -> str:
    """C source of the compiled integrator for a signal class (model code + driver)."""
    tableau = tableau or DEFAULT_TABLEAU
    import casadi as ca

    fns = model_functions(signal_cls)
    cg = ca.CodeGenerator(
        f"{_PREFIX}.c",
        {
            "casadi_int": "long long int",
            "casadi_real": "double",
            "main": False,
            "mex": False,
            "with_header": False,
            "with_export": True,
            "verbose": False,
        },
    )
    for f in fns:
        cg.add(f)
    code = cg.dump()
    sizes = {
        "SZ_ARG": max(f.sz_arg() for f in fns),
        "SZ_RES": max(f.sz_res() for f in fns),
        "SZ_IW": max(f.sz_iw() for f in fns),
        "SZ_W": max(f.sz_w() for f in fns),
    }
    drv = DRIVER_TEMPLATE.replace("{P}", _PREFIX).replace(
        "@TABLEAU@", tableau_source(TABLEAUS[tableau])
    )
    drv = drv.replace("_INSIDE_", str(_INSIDE)).replace("_ESCAPED_", str(_ESCAPED))
    for k, v in sizes.items():
        drv = drv.replace(f"@{k}@", str(int(v)))
    # The driver's exported entry point.
    drv = drv.replace(f"int {_PREFIX}_integrate(", f"CASADI_SYMBOL_EXPORT int {_PREFIX}_integrate(")
    return code + drv


# ---------------------------------------------------------------------------------------
# Build and load
# ---------------------------------------------------------------------------------------


def default_cache_dir() -> Path:
    """Where compiled integrators are cached.

    ``$SYMHYD_BUILD_DIR/compiled_integrator`` if set, else
    ``$XDG_CACHE_HOME/symhyd`` (default ``~/.cache/symhyd``).
    """
    env = os.environ.get("SYMHYD_BUILD_DIR")
    if env:
        return Path(env) / "compiled_integrator"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "symhyd"


#: Added to the generated code's flags: -O3 (measured ~10% faster stepping than -O2) and
#: no errno from sqrt (inlined); neither changes results (no fast-math, no -march).
EXTRA_CFLAGS: tuple[str, ...] = ("-O3", "-fno-math-errno")


def _command(compiler: str, source: Path, target: Path) -> list[str]:
    return [
        compiler,
        *CFLAGS,
        *EXTRA_CFLAGS,
        *SHARED_FLAGS,
        "-o",
        str(target),
        str(source),
        *LDLIBS,
    ]


def build_shared_library(
    source: str, name: str, build_dir: Path | None = None, compiler: str | None = None
) -> Path:
    """Compile C ``source`` into ``<build_dir>/lib<name>-<hash>.so`` unless it exists.

    The hash covers the source and the compile command, so a library is never stale.
    Concurrent builds (sweep workers) are safe: each compiles to a private temporary
    file and renames it atomically into place.

    Parameters
    ----------
    source : str
        C source text.
    name : str
        Base name of the library.
    build_dir : Path, optional
        Default :func:`default_cache_dir`.
    compiler : str, optional
        Default ``$CC`` or ``cc``.

    Returns
    -------
    Path

    Raises
    ------
    CompiledIntegratorBuildError
        No compiler, or compiling failed (the message holds the command and the
        compiler's output; no older library is used).
    """
    compiler = compiler or default_compiler()
    h = hashlib.sha256(source.encode())
    h.update(" ".join(_command(compiler, Path("SRC"), Path("LIB"))).encode())
    build_dir = Path(build_dir) if build_dir is not None else default_cache_dir()
    target = build_dir / f"lib{name}-{h.hexdigest()[:16]}.so"
    if target.is_file():
        return target
    if shutil.which(compiler) is None:
        raise CompiledIntegratorBuildError(
            f"C compiler {compiler!r} not found: the compiled integrator "
            "(method='rosenbrock') needs one; install a C compiler or set $CC, "
            "or use method='cvodes'"
        )
    try:
        build_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CompiledIntegratorBuildError(
            f"cannot create the build directory {build_dir}: {exc} (set $SYMHYD_BUILD_DIR)"
        ) from None
    tag = f"{os.getpid()}.{threading.get_ident()}"
    src = build_dir / f".{target.stem}.{tag}.c"
    tmp = build_dir / f".{target.name}.{tag}.tmp"
    src.write_text(source)
    cmd = _command(compiler, src, tmp)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except (OSError, subprocess.SubprocessError) as exc:
        src.unlink(missing_ok=True)
        tmp.unlink(missing_ok=True)
        raise CompiledIntegratorBuildError(
            f"could not run the C compiler: {' '.join(cmd)}: {exc}"
        ) from None
    if proc.returncode != 0 or not tmp.is_file():
        tmp.unlink(missing_ok=True)
        msg = (proc.stderr or proc.stdout or "").strip()
        if len(msg) > 4000:
            msg = msg[:4000] + "\n..."
        raise CompiledIntegratorBuildError(
            f"compiling the compiled integrator failed (exit code {proc.returncode}); "
            f"no library was built and none is used. Source kept at {src}.\n"
            f"command: {' '.join(cmd)}" + (f"\n{msg}" if msg else "")
        )
    src.unlink(missing_ok=True)
    os.replace(tmp, target)
    return target


_LOCK = threading.Lock()


@cache
def library_for(signal_cls: type, tableau: str | None = None):
    """The loaded library (ctypes) of the compiled integrator for a signal class.

    Built on first use (:func:`build_shared_library`); raises
    :class:`CompiledIntegratorBuildError` if that fails.
    """
    tableau = tableau or DEFAULT_TABLEAU
    with _LOCK:
        path = build_shared_library(
            generated_source(signal_cls, tableau), f"{_PREFIX}_{tableau}_{signal_cls.kind}"
        )
        lib = ctypes.CDLL(str(path))
    fn = getattr(lib, f"{_PREFIX}_integrate")
    fn.restype = ctypes.c_int
    fn.argtypes = [
        ctypes.c_void_p,  # z0
        ctypes.c_void_p,  # p
        ctypes.c_long,  # n_out
        ctypes.c_void_p,  # tau_out
        ctypes.c_long,  # n_break
        ctypes.c_void_p,  # tau_break
        ctypes.c_double,  # rtol
        ctypes.c_double,  # atol
        ctypes.c_long,  # max_steps
        ctypes.c_double,  # escape_rtol
        ctypes.c_double,  # h0
        ctypes.c_void_p,  # x_out
        ctypes.c_void_p,  # result
        ctypes.c_void_p,  # counts
    ]
    return lib, fn


# ---------------------------------------------------------------------------------------
# Integration
# ---------------------------------------------------------------------------------------


def input_breakpoints(signal, t0: float, T: float) -> np.ndarray:
    """Normalized times τ in (0, 1) where the input changes sign.

    The valve flows B(r, u) switch branch with the sign of u, so the right-hand side is
    not smooth there; the compiled integrator ends steps exactly at these times.
    Zeros of a sine amplitude·sin(ω t + φ) are t = (kπ − φ)/ω; other signals have none.

    Parameters
    ----------
    signal : Signal
    t0, T : float
        Start and length of the time span [s or t*].
    """
    from symhyd.numeric.signals import Sine

    if not isinstance(signal, Sine) or signal.amplitude == 0.0:
        return np.zeros(0)
    amp, w, phase = signal.parameters()
    k0 = math.ceil((w * t0 + phase) / math.pi)
    k1 = math.floor((w * (t0 + T) + phase) / math.pi)
    if k1 < k0:
        return np.zeros(0)
    t = (np.arange(k0, k1 + 1) * math.pi - phase) / w
    tau = (t - t0) / T
    return tau[(tau > 0.0) & (tau < 1.0)]


def integrate(
    signal_cls, z0, p, tau, rtol, atol, max_steps, escape_rtol, tableau=None, breakpoints=None
) -> dict:
    """Run the compiled integrator once.

    Parameters
    ----------
    signal_cls : type
        :class:`~symhyd.numeric.signals.Sine` or :class:`~symhyd.numeric.signals.Constant`.
    z0 : ndarray (4,)
        Scaled initial state x0 / x_scale (inside Ω).
    p : ndarray
        The integrator parameter vector of :func:`symhyd.numeric.simulation._dae` (θ, x_scale,
        t0, T, eps, freeze, signal parameters).
    tau : ndarray (N,)
        Normalized output times, increasing, tau[0] = 0.
    rtol, atol, max_steps, escape_rtol
        As :func:`symhyd.numeric.simulation.simulate`.
    tableau : str, optional
        Key of :data:`TABLEAUS` (default :data:`DEFAULT_TABLEAU`).
    breakpoints : ndarray, optional
        Increasing τ where the right-hand side is not smooth
        (:func:`input_breakpoints`).

    Returns
    -------
    dict
        ``status`` (0 inside, 1 escaped, >= 2 failure code), ``message`` (failures),
        ``x`` (n_in, 4) states at the first ``n_in`` grid times, ``tau_stop``,
        ``tau_escape``, ``x_escape``, ``face`` (index into ESCAPE_REASONS or -1),
        ``steps``, ``rhs_evals``, ``jacobians``, ``rejected``.
    """
    tableau = tableau or DEFAULT_TABLEAU
    _, fn = library_for(signal_cls, tableau)
    z0 = np.ascontiguousarray(z0, dtype=float)
    p = np.ascontiguousarray(p, dtype=float)
    tau = np.ascontiguousarray(tau, dtype=float)
    brk = np.ascontiguousarray(np.zeros(0) if breakpoints is None else breakpoints, dtype=float)
    n = len(tau)
    x_out = np.empty((n, 4))
    result = np.empty(6)
    counts = np.zeros(8, dtype=np.int_)
    status = fn(
        z0.ctypes.data,
        p.ctypes.data,
        n,
        tau.ctypes.data,
        len(brk),
        brk.ctypes.data,
        rtol,
        atol,
        int(max_steps),
        escape_rtol,
        0.0,
        x_out.ctypes.data,
        result.ctypes.data,
        counts.ctypes.data,
    )
    n_in = int(counts[3])
    out = {
        "status": int(status),
        "x": x_out[:n_in],
        "tau_stop": float(result[0]),
        "tau_escape": float(result[1]),
        "x_escape": result[2:6].copy(),
        "face": int(counts[6]),
        "steps": int(counts[1]),
        "rhs_evals": int(counts[2]),
        "jacobians": int(counts[4]),
        "rejected": int(counts[5]),
        "message": "",
    }
    if status in _FAILURES:
        out["message"] = (
            f"{TABLEAUS[tableau]['name']} failed: {_FAILURES[status]} at normalized time tau = {result[0]:.9g}"
        )
    return out
