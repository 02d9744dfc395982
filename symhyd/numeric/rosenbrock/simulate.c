/* Many simulations in one call (symhyd/numeric/rosenbrock/simulate.c).

   Appended after driver.c and experiment.c. ros_simulate_many integrates npts
   independent points of one model on one shared output grid (symhyd.numeric.simulator:
   Simulator.many, and Simulator.__call__ with npts = 1): per point its own parameter
   vector p (theta, x_scale, span, eps, freeze, signal), scaled initial state and input
   breakpoints. Each point is the integration ros_integrate runs (integrate_core's state
   machine: the same numbers), with the start test of simulate() done here as well, so
   that a prepared call costs one C call and nothing per point in Python. With lanes > 1
   the steps of that many points are computed together (ros_steps, as ros_experiment). */

/* Status of a point whose initial state is not inside Omega (it escapes at tau_out[0]). */
#define ST_START_OUTSIDE 9

typedef struct {
  long i;
  run_t r;
} sim_lane_t;

/* The arguments of ros_simulate_many (below). */
typedef struct {
  long np, n_out;
  const double *z0, *p, *tau_out, *brk;
  const long* boff;
  double rtol, atol, escape_rtol;
  long max_steps;
  long errw; /* run_t.errw */
  long* status;
  double *x_out, *res;
  long* counts;
} sim_chunk_t;

/* Start point i in lane L (number `lane` of scratch s): 0 if it does not integrate (its
   start is outside Omega; its results are then written here). */
static int sim_begin(const sim_chunk_t* k, long i, sim_lane_t* L, scratch_t* s, int lane) {
  ctx_t c;
  ctx_bind(&c, s, lane, k->p + k->np * i);
  L->i = i;
  const double* z0 = k->z0 + NZ * i;
  double* x = k->x_out + k->n_out * NZ * i;
  double* res = k->res + (2 + NZ) * i;
  long* cnt = k->counts + 8 * i;
#if NM > 0
  double m0[NM];
  margins(&c, z0, m0);
  if (!inside(m0)) {
    int face;
    min_margin(m0, &face);
    store(c.p, z0, x);
    res[0] = res[1] = k->tau_out[0];
    store(c.p, z0, res + 2);
    for (int j = 0; j < 8; j++) cnt[j] = 0;
    cnt[0] = ST_START_OUTSIDE; cnt[3] = 1; cnt[6] = face;
    k->status[i] = ST_START_OUTSIDE;
    return 0;
  }
#endif
  c.tau_out = k->tau_out;
  c.n_out = k->n_out;
  c.n_uni = k->n_out - 1;
  c.x_out = x;
  c.tau0 = k->tau_out[0];
  run_begin(&L->r, &c, z0, k->boff[i + 1] - k->boff[i], k->brk + k->boff[i], k->rtol, k->atol,
            k->max_steps, k->escape_rtol, 0.0, res, cnt);
  if (k->errw) run_running_max(&L->r);
  return 1;
}

static void sim_end(const sim_chunk_t* k, sim_lane_t* L) {
  ctx_t c;
  k->status[L->i] = run_end(&L->r, &c);
}

/* npts simulations on the grid tau_out (n_out, shared). Per point i (point-major):
     z0[NZ] scaled initial state, p[np] parameters, breakpoints brk[boff[i] .. boff[i+1]).
   Out per point: status[i] (0 inside, 1 escaped, >= 2 a failure of FAILURES,
     ST_START_OUTSIDE), x_out[n_out][NZ] (states x at the grid times reached: counts[3]
     of them), res[2 + NZ] and counts[8] as ros_integrate's result and counts.
   lanes: 1 to NL_MAX (4) points at a time (the same numbers either way). errw: the error
   weights (run_t.errw: 0 the mixed test, 1 the running maximum). Returns npts. */
ROS_EXPORT long ros_simulate_many_w(long npts, long np, long n_out, const double* z0,
                                    const double* p, const double* tau_out, const long* boff,
                                    const double* brk, double rtol, double atol,
                                    long max_steps, double escape_rtol, long* status,
                                    double* x_out, double* res, long* counts, long lanes,
                                    long errw) {
  const sim_chunk_t k = {np,   n_out,       z0,        p,    tau_out, brk,   boff, rtol,
                         atol, escape_rtol, max_steps, errw, status,  x_out, res,  counts};
  const int nl = lanes >= NL_MAX ? NL_MAX : lanes >= 2 ? (int)lanes : 1;
  sim_lane_t L[NL_MAX];
  scratch_t sc;
  int active[NL_MAX] = {0}, want[NL_MAX] = {0};
  long next = 0;
  for (;;) {
    for (int l = 0; l < nl; l++)
      while (!active[l] && next < npts) active[l] = sim_begin(&k, next++, &L[l], &sc, l);
    int any = 0;
    for (int l = 0; l < nl; l++) any |= active[l];
    if (!any) break;
    run_t* runs[NL_MAX];
    for (int l = 0; l < nl; l++) runs[l] = &L[l].r;
    prepare_lanes(runs, active, nl, want);
    for (int l = 0; l < nl; l++)
      if (active[l] && !want[l]) { sim_end(&k, &L[l]); active[l] = 0; }
    /* The steps of the lanes that take one, together (ros_steps). */
    step_io s[NL_MAX];
    int rs[NL_MAX] = {0}, rc[NL_MAX] = {0}, of[NL_MAX], ns = 0;
    for (int l = 0; l < nl; l++)
      if (want[l]) { of[ns] = l; s[ns++] = run_step_io(&L[l].r); }
    if (ns) ros_steps(ns, s, rs);
    for (int j = 0; j < ns; j++) rc[of[j]] = rs[j];
    for (int l = 0; l < nl; l++)
      if (want[l]) run_error(&L[l].r, rc[l]);
    for (int l = 0; l < nl; l++)
      if (want[l] && !run_after(&L[l].r, rc[l])) { sim_end(&k, &L[l]); active[l] = 0; }
  }
  return npts;
}

/* ros_simulate_many_w's arguments in one block, in its order (every entry 8 bytes: no
   padding), for a caller that prepares them once (ros_experiment_args). */
typedef struct {
  long npts, np, n_out;
  const double *z0, *p, *tau_out;
  const long* boff;
  const double* brk;
  double rtol, atol;
  long max_steps;
  double escape_rtol;
  long* status;
  double *x_out, *res;
  long* counts;
  long lanes, errw;
} simulate_args;

ROS_EXPORT long ros_simulate_many_w_args(const simulate_args* a) {
  return ros_simulate_many_w(a->npts, a->np, a->n_out, a->z0, a->p, a->tau_out, a->boff,
                             a->brk, a->rtol, a->atol, a->max_steps, a->escape_rtol,
                             a->status, a->x_out, a->res, a->counts, a->lanes, a->errw);
}

/* ros_simulate_many_w with the mixed test (errw 0). */
ROS_EXPORT long ros_simulate_many(long npts, long np, long n_out, const double* z0,
                                  const double* p, const double* tau_out, const long* boff,
                                  const double* brk, double rtol, double atol, long max_steps,
                                  double escape_rtol, long* status, double* x_out, double* res,
                                  long* counts, long lanes) {
  return ros_simulate_many_w(npts, np, n_out, z0, p, tau_out, boff, brk, rtol, atol,
                             max_steps, escape_rtol, status, x_out, res, counts, lanes, 0);
}

/* The cost of one step of this model, for a measured floor (benchmarks/bench_sweep.py):
   n steps of fixed size h from (tau, z0) with parameters p, each what an accepted step
   of run_prepare/ros_step/run_error costs (the Jacobian with f and df/dtau, the stages,
   the error norm and its power), the state carried on (z = z_new), on `lanes` (1 to
   NL_MAX) copies side by side as ros_experiment computes them. Returns the wall time
   (CLOCK_MONOTONIC) per step and lane [s]. */
ROS_EXPORT double ros_step_loop(const double* z0, const double* p, double tau, double h, long n,
                                long lanes) {
  const int nl = lanes >= NL_MAX ? NL_MAX : lanes >= 2 ? (int)lanes : 1;
  /* On the stack, as ros_experiment's: static storage would sit at a distance from the
     stack arrays that changes with each process's address-space layout, and with it
     the 4K aliasing between them (scratch_t): the loop's time changed by 1.4x between
     processes. */
  ctx_t c[NL_MAX];
  scratch_t sc;
  double z[NL_MAX][NZ], f0[NL_MAX][NZ], J[NL_MAX][NZ * NZ], ft[NL_MAX][NZ], k[NL_MAX][NS][NZ],
      zn[NL_MAX][NZ];
  double sink = 0.0;
  for (int l = 0; l < nl; l++) {
    ctx_bind(&c[l], &sc, l, p);
    memcpy(z[l], z0, sizeof z[l]);
  }
  const double t0 = now();
  for (long it = 0; it < n; it++) {
    step_io s[NL_MAX];
    int rc[NL_MAX] = {0};
#ifdef ROS_JAC_V4
    if (nl > 1) { /* as prepare_lanes evaluates them */
      const double *zl[NL_MAX], *pl[NL_MAX];
      double taus[NL_MAX], *fl[NL_MAX], *Jl[NL_MAX], *tl[NL_MAX];
      for (int l = 0; l < nl; l++) {
        zl[l] = z[l]; pl[l] = c[l].p; taus[l] = tau;
        fl[l] = f0[l]; Jl[l] = J[l]; tl[l] = ft[l];
        c[l].nfev++;
      }
      jac_lanes(nl, zl, taus, pl, fl, Jl, tl);
    } else
#endif
      for (int l = 0; l < nl; l++) jac_eval(&c[l], z[l], tau, f0[l], J[l], ft[l]);
    for (int l = 0; l < nl; l++) {
      const step_io sl = {&c[l], z[l], f0[l], J[l], ft[l], tau, h, k[l], zn[l]};
      s[l] = sl;
    }
    ros_steps(nl, s, rc);
    for (int l = 0; l < nl; l++) {
      double err = 0.0;
      for (int i = 0; i < NZ; i++) {
        double sk = 1e-11 + 1e-9 * fmax(fabs(z[l][i]), fabs(zn[l][i]));
        double e = k[l][NS - 1][i] / sk;
        err += e * e;
      }
      sink += pow(sqrt(err / NZ), ERR_EXP) + rc[l];
      memcpy(z[l], zn[l], sizeof z[l]);
    }
    tau += h;
  }
  const double dt = now() - t0;
  return dt / (double)(n * nl) + (sink != sink ? 0.0 : 0.0 * sink);
}
