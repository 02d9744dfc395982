/* The whole experiment at a point, in C (symhyd/numeric/rosenbrock/experiment.c).

   Appended after driver.c. At each grid point the nominal state reaches inside Omega
   (driver.c's emit), the observer, in the scaled states z = x / x_scale (the caller
   gives Abar, zhat(0) and Cy in those coordinates; written x below),
     - steps the exact linearized response: zhat_{k+1} = Phi zhat_k, Phi = expm(Abar h),
       where zhat = (xhat, w) is the linearized state augmented with the input's linear
       generator w' = S w, u = c.w (symhyd.numeric.linear_response, stepped instead of
       doubled);
     - accumulates the Gram sums of e = xhat - x and d = x - x(0) (symhyd.numeric.fit's
       fit_linear_outputs: outputs linear in the state, y = Cy x), from which the FIT of
       each output follows at the end.
   ros_experiment runs a chunk of points in one call and returns per point the status,
   the escape data, the counts and the four FITs; the states of one point are kept on
   request (figures).
   NY (outputs) comes from the generated header. */

#include <time.h>

#define NA_MAX (NZ + 4)
#define NA (NZ + NW) /* the linear state (xhat, w); NW: the signal generator's size */
#define NG (NZ * (NZ + 1) / 2)

/* The Gram sums in 4 independent lanes (v4d, driver.c), each added in the order of its
   grid points. */
#define NB4 (NBLK / 4)

struct obs_s {
  long n;
  double Phi[NA * NA]; /* row-major; Phi[i][j] = 0 for i >= NZ > j (w does not see x) */
  /* Pw[i][j][b] = (Phi^b)_ij for b <= npow (computed as far as a block needed; zero
     beyond): the linearized states of a block of grid points are then independent
     products zhat_{k+b} = Phi^b zhat_k instead of a chain of matrix-vector products. */
  long npow;
  double Pw[NA][NA][NBLK + 4] __attribute__((aligned(32)));
  double zh[NA];
  const double* Cy;    /* NY x NZ, row-major */
  double* xhat_out;    /* NULL: not kept */
  /* Gram sums over the grid (lower triangles): e = xhat - x, d = x - x(0) (the shift
     removes the large pressure offsets); FIT sums are c^T G c for each output row c. */
  double ge[NG], gd[NG], sd[NZ], x0[NZ];
};

static void powers_upto(obs_t* o, long nb) {
  if (o->npow == 0) {
    for (int i = 0; i < NA; i++)
      for (int j = 0; j < NA; j++) {
        o->Pw[i][j][0] = i == j ? 1.0 : 0.0;
        o->Pw[i][j][1] = o->Phi[NA * i + j];
      }
    o->npow = 1;
  }
  /* Row i of Phi^b as a vector over j, each entry summed over l in order from 0.0 (the
     numbers of the scalar triple loop, several at a time). */
  for (long b = o->npow + 1; b <= nb; b++)
    for (int i = 0; i < NA; i++) {
      double a[NA] = {0.0};
      for (int l = 0; l < NA; l++) {
        const double pil = o->Pw[i][l][b - 1];
        for (int j = 0; j < NA; j++) a[j] += pil * o->Phi[NA * l + j];
      }
      for (int j = 0; j < NA; j++) o->Pw[i][j][b] = a[j];
    }
  if (nb > o->npow) o->npow = nb;
}

static inline double hsum(v4d a) { return (a[0] + a[1]) + (a[2] + a[3]); }

/* The grid points of a block (x[i][b], b < nb; the rest of the block is ignored): their
   linearized states, the Gram sums, and zhat stepped past the block. */
static void observe_block(obs_t* o, double x[NZ][NBLK + 4], long nb) {
  v4d e[NZ][NB4], d[NZ][NB4];
  powers_upto(o, nb);
  if (o->n == 0)
    for (int i = 0; i < NZ; i++) o->x0[i] = x[i][0];
  for (int i = 0; i < NZ; i++) {
    v4d xh[NB4];
    for (int b = 0; b < NB4; b++) xh[b] = (v4d){0.0, 0.0, 0.0, 0.0};
    for (int j = 0; j < NA; j++) {
      const double zj = o->zh[j];
      const v4d* pw = (const v4d*)o->Pw[i][j];
      for (int b = 0; b < NB4; b++) xh[b] += pw[b] * zj;
    }
    if (o->xhat_out)
      for (long b = 0; b < nb; b++) o->xhat_out[NZ * (o->n + b) + i] = xh[b / 4][b % 4];
    const v4d* xi = (const v4d*)x[i];
    const double x0 = o->x0[i];
    for (int b = 0; b < NB4; b++) {
      e[i][b] = xh[b] - xi[b];
      d[i][b] = xi[b] - x0;
    }
    if (nb < NBLK)
      for (long b = nb; b < NBLK; b++) e[i][b / 4][b % 4] = d[i][b / 4][b % 4] = 0.0;
  }
  for (int i = 0, g = 0; i < NZ; i++) {
    v4d as = d[i][0];
    for (int b = 1; b < NB4; b++) as += d[i][b];
    o->sd[i] += hsum(as);
    for (int j = 0; j <= i; j++, g++) {
      v4d ae = e[i][0] * e[j][0], ad = d[i][0] * d[j][0];
      for (int b = 1; b < NB4; b++) {
        ae += e[i][b] * e[j][b];
        ad += d[i][b] * d[j][b];
      }
      o->ge[g] += hsum(ae);
      o->gd[g] += hsum(ad);
    }
  }
  double t[NA];
  for (int i = 0; i < NA; i++) {
    double a = 0.0;
    for (int j = 0; j < NA; j++) a += o->Pw[i][j][nb] * o->zh[j];
    t[i] = a;
  }
  memcpy(o->zh, t, sizeof t);
  o->n += nb;
}

/* c^T G c for a symmetric G stored as its lower triangle. */
static double quad(const double* g, const double* c) {
  double s = 0.0;
  for (int i = 0, k = 0; i < NZ; i++)
    for (int j = 0; j <= i; j++, k++) s += (i == j ? 1.0 : 2.0) * c[i] * c[j] * g[k];
  return s;
}

/* C = A B (NA x NA, row-major): row i as a vector over j, each entry summed over k in
   order from 0.0 (the numbers of the scalar triple loop, several at a time). */
static void matmul(const double* A, const double* B, double* C) {
  for (int i = 0; i < NA; i++) {
    double a[NA] = {0.0};
    for (int k = 0; k < NA; k++) {
      const double aik = A[NA * i + k];
      for (int j = 0; j < NA; j++) a[j] += aik * B[NA * k + j];
    }
    memcpy(C + NA * i, a, sizeof a);
  }
}

/* E = expm(M h) (NA x NA, row-major): scaling and squaring with a Taylor series on the
   scaled matrix (norm <= 1/2; 20 terms leave a truncation below 1e-25). */
static void expm_scaled(const double* M, double h, double* E) {
  const long n = NA;
  double A[NA_MAX * NA_MAX], T[NA_MAX * NA_MAX], U[NA_MAX * NA_MAX];
  double nrm = 0.0;
  for (long j = 0; j < n; j++) {
    double s = 0.0;
    for (long i = 0; i < n; i++) s += fabs(M[n * i + j] * h);
    if (s > nrm) nrm = s;
  }
  int sq = 0;
  while (nrm > 0.5 && sq < 1000) { nrm *= 0.5; sq++; }
  double f = h * ldexp(1.0, -sq);
  for (long i = 0; i < n * n; i++) { A[i] = M[i] * f; T[i] = A[i]; E[i] = A[i]; }
  for (long i = 0; i < n; i++) E[n * i + i] += 1.0;
  for (int k = 2; k <= 20; k++) {
    matmul(T, A, U);
    for (long i = 0; i < n * n; i++) { T[i] = U[i] / k; E[i] += T[i]; }
  }
  for (int s = 0; s < sq; s++) {
    matmul(E, E, U);
    memcpy(E, U, n * n * sizeof(double));
  }
}

/* The arguments of ros_experiment (below). */
typedef struct {
  long np;
  const double *z0, *p, *brk, *Abar, *zh0, *hstep, *Cy;
  const long *n_out, *boff, *na;
  double rtol, atol, escape_rtol;
  long max_steps;
  long *status, *face, *counts, *n_fit;
  double *res, *fit, *x_keep, *xhat_keep;
} chunk_t;

/* A point in progress: its integration (run_t), its observer and its share of the wall
   time so far. */
typedef struct {
  long i;
  run_t r;
  obs_t o;
  double sec;
} lane_t;

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Start point i in lane L (number `lane` of scratch s): 0 if it cannot run (a generator
   of another size). */
static int point_begin(const chunk_t* k, long i, lane_t* L, scratch_t* s, int lane) {
  ctx_t c;
  obs_t* o = &L->o;
  ctx_bind(&c, s, lane, k->p + k->np * i);
  memset(o, 0, sizeof *o);
  L->i = i;
  if (k->na[i] != NA) { k->status[i] = -1; return 0; }
  expm_scaled(k->Abar + NA_MAX * NA_MAX * i, k->hstep[i], o->Phi);
  memcpy(o->zh, k->zh0 + NA_MAX * i, NA * sizeof(double));
  o->Cy = k->Cy + NY * NZ * i;
  o->xhat_out = i == 0 ? k->xhat_keep : 0;
  c.n_out = k->n_out[i];
  c.n_uni = k->n_out[i] - 1;
  c.x_out = i == 0 ? k->x_keep : 0;
  c.obs = o; /* the lane's own observer (run_begin copies c, the pointer stays valid) */
  run_begin(&L->r, &c, k->z0 + NZ * i, k->boff[i + 1] - k->boff[i], k->brk + k->boff[i],
            k->rtol, k->atol, k->max_steps, k->escape_rtol, 0.0, k->res + (2 + NZ) * i,
            k->counts + 8 * i);
  return 1;
}

/* Point L->i has ended: its status, escape face and FITs. */
static void point_end(const chunk_t* k, lane_t* L) {
  const long i = L->i;
  const obs_t* o = &L->o;
  ctx_t c;
  k->status[i] = run_end(&L->r, &c);
  k->face[i] = k->counts[8 * i + 6];
  k->n_fit[i] = o->n;
  for (int j = 0; j < NY; j++) {
    const double* cy = o->Cy + NZ * j;
    double s1 = 0.0;
    for (int l = 0; l < NZ; l++) s1 += cy[l] * o->sd[l];
    double ss = quad(o->gd, cy) - s1 * s1 / (double)o->n;
    double den = sqrt(fmax(ss, 0.0)), num = sqrt(fmax(quad(o->ge, cy), 0.0));
    k->fit[NY * i + j] = (o->n < 2 || den == 0.0) ? NAN : (1.0 - num / den) * 100.0;
  }
}

/* The wall time since *t_last shared equally by the active lanes. */
static void share_time(lane_t* lanes, const int* active, int nl, double* t_last) {
  const double t = now();
  int n = 0;
  for (int l = 0; l < nl; l++) n += active[l];
  for (int l = 0; l < nl; l++)
    if (active[l]) lanes[l].sec += (t - *t_last) / n;
  *t_last = t;
}

/* The time since *t_last to lane L alone (its own set-up or FITs). */
static void own_time(lane_t* L, double* t_last) {
  const double t = now();
  L->sec += t - *t_last;
  *t_last = t;
}

/* Lane l's point has ended: its results and its time. */
static void lane_end(const chunk_t* k, lane_t* L, int l, int* active, int nl, double* t_last,
                     double* seconds) {
  share_time(L, active, nl, t_last);
  active[l] = 0;
  point_end(k, &L[l]);
  own_time(&L[l], t_last);
  if (seconds) seconds[L[l].i] = L[l].sec;
}

/* A chunk of experiments. Per point i (arrays are point-major):
     z0[NZ] scaled initial state; p[np] the integrator parameters; n_out[i] uniform grid
     points on tau in [0, 1]; breaks brk[boff[i] .. boff[i+1]);
     linear part: na[i] <= NA_MAX, Abar[NA_MAX^2] (row-major, n x n in its corner),
     zh0[NA_MAX], hstep[i] (grid step in the time unit of Abar), Cy[NY * NZ].
   Out per point: status[i], face[i], res[2 + NZ] (as ros_integrate's result: tau where
     it stopped, tau of the escape, x at the escape), counts[8] (as ros_integrate),
     n_fit[i], fit[NY] (NaN where undefined: fewer than 2 samples, or a constant output).
   x_keep / xhat_keep (n_out[0] x NZ each, or NULL): the states of point 0 (figures).
   lanes: 1 (one point after the other) to NL_MAX = 4 (that many points at a time, the
     steps of those that take one computed together by ros_steps; everything else of a
     point is its own). The results are the same numbers either way.
   seconds[i] (or NULL): point i's share of the wall time on CLOCK_MONOTONIC: its own
     set-up (expm) and FITs, plus, while it integrates, the time divided by the number
     of points integrating then. They add up to the chunk's time, so that a benchmark
     can time the per-point cost that a chunked sweep pays without the chunk's Python
     around it. */
ROS_EXPORT long ros_experiment(
    long npts, long np, const double* z0, const double* p, const long* n_out,
    const long* boff, const double* brk, const long* na, const double* Abar,
    const double* zh0, const double* hstep, const double* Cy, double rtol, double atol,
    long max_steps, double escape_rtol, long* status, long* face, double* res,
    long* counts, long* n_fit, double* fit, double* x_keep,
    double* xhat_keep, long lanes, double* seconds) {
  const chunk_t k = {np,     z0,   p,     brk,       Abar,      zh0,    hstep,  Cy,
                     n_out,  boff, na,    rtol,      atol,      escape_rtol, max_steps,
                     status, face, counts, n_fit,    res,       fit,    x_keep, xhat_keep};
  const int nl = lanes >= NL_MAX ? NL_MAX : lanes >= 2 ? (int)lanes : 1;
  lane_t L[NL_MAX];
  scratch_t sc;
  int active[NL_MAX] = {0}, want[NL_MAX] = {0};
  long next = 0;
  double t_last = now();
  for (;;) {
    /* Fill the free lanes with the next points. */
    for (int l = 0; l < nl; l++) {
      while (!active[l] && next < npts) {
        share_time(L, active, nl, &t_last);
        L[l].sec = 0.0;
        active[l] = point_begin(&k, next++, &L[l], &sc, l);
        L[l].r.ahead = nl == 1; /* one point at a time: run_t.ahead */
        if (!active[l] && seconds) seconds[L[l].i] = NAN;
        if (active[l]) own_time(&L[l], &t_last);
      }
    }
    int any = 0;
    for (int l = 0; l < nl; l++) any |= active[l];
    if (!any) break;
    run_t* runs[NL_MAX];
    for (int l = 0; l < nl; l++) runs[l] = &L[l].r;
    prepare_lanes(runs, active, nl, want);
    for (int l = 0; l < nl; l++)
      if (active[l] && !want[l]) lane_end(&k, L, l, active, nl, &t_last, seconds);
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
      if (want[l] && !run_after(&L[l].r, rc[l])) lane_end(&k, L, l, active, nl, &t_last, seconds);
  }
  return npts;
}

/* ros_experiment's arguments in one block, in its order (every entry 8 bytes: no
   padding), for a caller that prepares them once (runner.argument_block: ctypes then
   converts one pointer a call instead of each argument). */
typedef struct {
  long npts, np;
  const double *z0, *p;
  const long *n_out, *boff;
  const double* brk;
  const long* na;
  const double *Abar, *zh0, *hstep, *Cy;
  double rtol, atol;
  long max_steps;
  double escape_rtol;
  long *status, *face;
  double* res;
  long* counts;
  long* n_fit;
  double *fit, *x_keep, *xhat_keep;
  long lanes;
  double* seconds;
} experiment_args;

ROS_EXPORT long ros_experiment_args(const experiment_args* a) {
  return ros_experiment(a->npts, a->np, a->z0, a->p, a->n_out, a->boff, a->brk, a->na,
                        a->Abar, a->zh0, a->hstep, a->Cy, a->rtol, a->atol, a->max_steps,
                        a->escape_rtol, a->status, a->face, a->res, a->counts, a->n_fit,
                        a->fit, a->x_keep, a->xhat_keep, a->lanes, a->seconds);
}
