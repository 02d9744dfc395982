/* Rosenbrock driver of symhyd (symhyd/numeric/rosenbrock/driver.c).

   Compiled after casadi's generated model functions and a header that
   symhyd.numeric.rosenbrock.source writes from the model's sizes:
     NZ, NM          states and faces of Omega
     P_XSCALE        offset of x_scale in the parameter vector p
     NP              length of p
     FACE_STRICT[NM] 1: the face is open (the margin must be > 0 inside), 0: closed (>= 0)
     SZ_ARG, SZ_RES, SZ_IW, SZ_W   casadi work sizes
     NU              inputs
     ROS_RHS_U, ROS_INPUT, ROS_JAC, ROS_MARGINS the generated functions
     NS, NQ, GAMMA, RA, RC, RALPHA, RD, RH, ERR_EXP   the tableau
*/
#include <math.h>
#include <float.h>
#include <string.h>

/* The entry points are the library's only visible symbols (built with
   -fvisibility=hidden: the model functions and casadi's helpers such as fmax then
   bind locally and inline, without PLT calls). */
#define ROS_EXPORT __attribute__((visibility("default")))

#define ST_INSIDE 0
#define ST_ESCAPED 1

/* Step size control (rodas.f defaults): h_new / h in [1/FAC1, 1/FAC2]. */
static const double SAFE = 0.9, FAC1 = 5.0, FAC2 = 1.0 / 6.0;

/* Grid points are buffered in blocks of NBLK, whatever the steps they fall in, the
   states component-major (zb[i][b]): the scaling and the observer then run over whole
   blocks in fixed-length loops that the compiler vectorizes (one partial block at the
   end). */
#define NBLK 32

/* At most this many integrations step together (ros_steps). */
#define NL_MAX 4

/* 4 doubles (GCC/clang vector extension; compiled to AVX or to pairs of SSE2
   operations), and the comparison masks of such vectors. */
typedef double v4d __attribute__((vector_size(32), may_alias));
typedef long long v4l __attribute__((vector_size(32), may_alias));
static inline v4d bcast(double x) { return (v4d){x, x, x, x}; }

/* The experiment's observer (experiment.c): the linearized state stepped with its
   transition matrix on the same grid, and the FIT sums, updated at every grid point. */
typedef struct obs_s obs_t;
static void observe_block(obs_t* o, double x[NZ][NBLK + 4], long nb);

/* The casadi work arrays, shared by the integrations of one call (the model functions
   run one at a time; w is scratch within a call), and each lane's copy of its parameter
   vector p, in one block. The functions write w and read p on every call: when p's
   address equals w's modulo 4096 the loads wait on the stores (4K aliasing), and p from
   the caller's arrays lands there at some addresses: 4 lanes' steps took 1.45x as long
   at 10 of 128 offsets of p. Within a block shorter than 4 KB no two addresses alias. */
typedef struct {
  double w[SZ_W + 1];
  double p[NL_MAX][NP];
  casadi_int iw[SZ_IW + 1];
} scratch_t;

typedef struct {
  const double* p; /* the lane's copy in scratch_t (ctx_bind) */
  long nfev;
  casadi_int* iw;
  double* w;
  /* Output grid: tau_out[k], or k / n_uni when tau_out is NULL (uniform). */
  const double* tau_out;
  long n_out, n_uni, kout;
  double* x_out; /* NULL: the states are not kept (only observed) */
  obs_t* obs;    /* NULL: nothing observed */
  /* The time the escape tolerance is relative to (escape_rtol x time since tau0): the
     grid's start for a simulation from 0; the FMU's start when it integrates one
     communication step [0, 1] at a time (else its windows shrink to the step). */
  double tau0;
  long fill;     /* grid points kout - fill .. kout - 1 wait in zb (scaled states) */
  double zb[NZ][NBLK + 4] __attribute__((aligned(32))); /* + 4: room for a last vector */
} ctx_t;

/* c (zeroed) bound to lane `lane` of scratch s, with its own copy of p. */
static void ctx_bind(ctx_t* c, scratch_t* s, int lane, const double* p) {
  memset(c, 0, sizeof *c);
  memcpy(s->p[lane], p, sizeof s->p[lane]);
  c->p = s->p[lane];
  c->w = s->w;
  c->iw = s->iw;
}

static double tau_at(const ctx_t* c, long k) {
  return c->tau_out ? c->tau_out[k] : (double)k / (double)c->n_uni;
}

/* Room for the inputs u (NU may be 0). */
#define NU_ROOM (NU > 0 ? NU : 1)

/* The inputs u at tau (the signal). */
static inline __attribute__((always_inline)) void u_eval(ctx_t* c, double tau, double* u) {
  const casadi_real* arg[SZ_ARG + 1];
  casadi_real* res[SZ_RES + 1];
  arg[0] = &tau; arg[1] = c->p;
  res[0] = u;
  ROS_INPUT(arg, res, c->iw, c->w, 0);
}

/* f at (z, u). */
static inline __attribute__((always_inline)) int fu_eval(ctx_t* c, const double* z, const double* u, double* f) {
  const casadi_real* arg[SZ_ARG + 1];
  casadi_real* res[SZ_RES + 1];
  arg[0] = z; arg[1] = u; arg[2] = c->p;
  res[0] = f;
  c->nfev++;
  return ROS_RHS_U(arg, res, c->iw, c->w, 0);
}

/* f at (z, tau). */
static int f_eval(ctx_t* c, const double* z, double tau, double* f) {
  double u[NU_ROOM];
  u_eval(c, tau, u);
  return fu_eval(c, z, u, f);
}

/* f, df/dz (column-major) and df/dtau at (z, tau) in one call. */
static int jac_raw(ctx_t* c, const double* z, double tau, double* f, double* J, double* ft) {
  const casadi_real* arg[SZ_ARG + 1];
  casadi_real* res[SZ_RES + 1];
  arg[0] = z; arg[1] = &tau; arg[2] = c->p;
  res[0] = f; res[1] = J; res[2] = ft;
  return ROS_JAC(arg, res, c->iw, c->w, 0);
}

static int jac_eval(ctx_t* c, const double* z, double tau, double* f, double* J, double* ft) {
  c->nfev++;
  return jac_raw(c, z, tau, f, J, ft);
}

/* Lane l of a vector of n lanes' values (lanes past n repeat lane 0). */
#define LANE(n, l) ((l) < (n) ? (l) : 0)

#ifdef ROS_JAC_V4
/* f, df/dz and df/dtau of n (2 to 4) points (z[l], tau[l], p[l]) in one call of the
   model's jac on four lanes (symhyd.numeric.rosenbrock.lanes: each lane's numbers those
   of jac_raw; lanes past n repeat point 0). */
static void jac_lanes(int n, const double* const* z, const double* tau,
                      const double* const* p, double* const* f, double* const* J,
                      double* const* ft) {
  v4d zv[NZ], tv[1], pv[NP], fv[NZ], Jv[NZ * NZ], ftv[NZ];
  const int l1 = LANE(n, 1), l2 = LANE(n, 2), l3 = LANE(n, 3);
  for (int i = 0; i < NZ; i++) zv[i] = (v4d){z[0][i], z[l1][i], z[l2][i], z[l3][i]};
  tv[0] = (v4d){tau[0], tau[l1], tau[l2], tau[l3]};
  for (int j = 0; j < NP; j++) pv[j] = (v4d){p[0][j], p[l1][j], p[l2][j], p[l3][j]};
  ROS_JAC_V4(zv, tv, pv, fv, Jv, ftv);
  for (int l = 0; l < n; l++) {
    for (int i = 0; i < NZ; i++) { f[l][i] = fv[i][l]; ft[l][i] = ftv[i][l]; }
    for (int i = 0; i < NZ * NZ; i++) J[l][i] = Jv[i][l];
  }
}
#endif

static void margins(ctx_t* c, const double* z, double* m) {
  const casadi_real* arg[SZ_ARG + 1];
  casadi_real* res[SZ_RES + 1];
  arg[0] = z; arg[1] = c->p;
  res[0] = m;
  ROS_MARGINS(arg, res, c->iw, c->w, 0);
}

/* Inside Omega: open faces' margins > 0, closed faces' margins >= 0. */
static int inside(const double* m) {
  for (int j = 0; j < NM; j++)
    if (FACE_STRICT[j] ? !(m[j] > 0) : !(m[j] >= 0)) return 0;
  return 1;
}

static double min_margin(const double* m, int* arg) {
  double v = m[0]; int k = 0;
  for (int i = 1; i < NM; i++) if (m[i] < v) { v = m[i]; k = i; }
  if (arg) *arg = k;
  return v;
}

/* The face crossed at an escape state with margins m (one of them <= 0). The open faces
   are the walls (s = +-L/2 for the cylinder): at a wall a chamber pressure leaves its
   closed range within the same escape tolerance (its volume -> 0), and the wall, the
   cause, is reported (as the tight-tolerance references do). */
static int escape_face(const double* m) {
  int k;
  for (int j = 0; j < NM; j++) if (FACE_STRICT[j] && m[j] <= 0) return j;
  min_margin(m, &k);
  return k;
}

/* A wall (open face) that the affine margins carry the inside state zi (rate fi) onto
   within `window` (tau units), else -1. */
static int wall_within(ctx_t* c, const double* zi, const double* fi, double window) {
  double m0[NM], m1[NM], zf[NZ];
  for (int i = 0; i < NZ; i++) zf[i] = zi[i] + fi[i];
  margins(c, zi, m0);
  margins(c, zf, m1);
  for (int j = 0; j < NM; j++) {
    if (!FACE_STRICT[j]) continue;
    double rate = m1[j] - m0[j];
    if (rate < 0 && m0[j] <= -rate * window) return j;
  }
  return -1;
}

/* The transposed inverses of E_l = I fac_l - J_l (J column-major) of nl independent
   lanes: (E^T)^-1 by Gauss-Jordan elimination with partial pivoting on [E^T | I], whole
   rows at a time (vector operations; E^T's rows are J's columns). Bit l of the result
   is set if lane l's matrix is singular. The elimination is a chain of pivots (a search,
   a division, the row updates); with two lanes the chains interleave, each lane's
   arithmetic that of a lane alone. Always inlined with a constant nl. */
static inline __attribute__((always_inline)) int gj_inverse_t(const int nl, const double* fac,
                                                             const double* const* J,
                                                             double Et[][NZ][NZ]) {
  double A[NL_MAX][NZ][2 * NZ];
  int bad = 0;
  for (int l = 0; l < nl; l++)
    for (int i = 0; i < NZ; i++)
      for (int j = 0; j < NZ; j++) {
        A[l][i][j] = (i == j ? fac[l] : 0.0) - J[l][NZ * i + j];
        A[l][i][NZ + j] = i == j ? 1.0 : 0.0;
      }
  for (int k = 0; k < NZ; k++)
    for (int l = 0; l < nl; l++) {
      if (bad & (1 << l)) continue;
      int r = k; double big = fabs(A[l][k][k]);
      for (int i = k + 1; i < NZ; i++)
        if (fabs(A[l][i][k]) > big) { big = fabs(A[l][i][k]); r = i; }
      if (!(big > 0.0) || !isfinite(big)) { bad |= 1 << l; continue; }
      if (r != k)
        for (int j = 0; j < 2 * NZ; j++) { double t = A[l][k][j]; A[l][k][j] = A[l][r][j]; A[l][r][j] = t; }
      const double dinv = 1.0 / A[l][k][k];
      for (int j = 0; j < 2 * NZ; j++) A[l][k][j] *= dinv;
      for (int i = 0; i < NZ; i++) {
        if (i == k) continue;
        const double m = A[l][i][k];
        for (int j = 0; j < 2 * NZ; j++) A[l][i][j] -= m * A[l][k][j];
      }
    }
  for (int l = 0; l < nl; l++)
    for (int i = 0; i < NZ; i++)
      for (int j = 0; j < NZ; j++) Et[l][i][j] = A[l][i][NZ + j];
  return bad;
}

/* The operands of one Rosenbrock step (a lane: steps of independent integrations are
   computed together, stage by stage, see ros_stepn). */
typedef struct {
  ctx_t* c;
  const double *z, *f0, *J, *ft;
  double tau, h;
  double (*k)[NZ];
  double* zn;
  /* Computed ahead for this step (run_t.inv), or NULL: the transposed inverse, and with
     it k[0] (in k) and the input at stage 1's time (u1). */
  double (*einv)[NZ][NZ];
  const double* u1;
} step_io;

/* Stage 0's k: EinvT (f0 + h d_0 ft), as ros_stages forms it. */
static inline __attribute__((always_inline)) void stage0_k(const double* f0, const double* ft,
                                                          double h, double EinvT[NZ][NZ],
                                                          double* k0) {
  double acc[NZ];
  for (int i = 0; i < NZ; i++) acc[i] = f0[i] + h * RD[0] * ft[i];
  for (int i = 0; i < NZ; i++) k0[i] = 0.0;
  for (int j = 0; j < NZ; j++)
    for (int i = 0; i < NZ; i++) k0[i] += EinvT[j][i] * acc[j];
}

/* The stages of nl independent steps, each lane's arithmetic exactly as a step alone
   (rodas.f): (I/(h gamma) - J) k_s = f(tau + alpha_s h, z + sum_j A_sj k_j)
   + sum_j (C_sj / h) k_j + h d_s ft. The last stage's k is the error estimate, and
   z_new = (last stage's argument) + k_last (stiffly accurate). EinvT[l]: lane l's
   transposed inverse (gj_inverse_t). Returns the lanes with a non-finite value or a
   failed evaluation (bit l set). Always inlined with a constant nl, so that each lane
   count is compiled on its own. */
/* The input at stage st's time (a node repeated in the tableau reuses its value). */
static inline __attribute__((always_inline)) void stage_input(const step_io* s, int st,
                                                             double us[NS][NU_ROOM]) {
  int same = 0;
  for (int j = 1; j < st; j++)
    if (RALPHA[j] == RALPHA[st]) same = j;
  if (same) memcpy(us[st], us[same], sizeof us[st]);
  else u_eval(s->c, s->tau + RALPHA[st] * s->h, us[st]);
}

/* The stages of nl lanes call the model's function on four lanes (rhs_lanes) where the
   library has one; a step alone calls the scalar one (1-2% faster there, the same
   numbers). */
#ifdef ROS_RHS_V4
#define LANES_V4(nl) ((nl) > 1)
#else
#define LANES_V4(nl) 0
#endif

#ifdef ROS_RHS_V4
/* The stage's right-hand sides of the nl lanes in one call of the model's function on
   four lanes (symhyd.numeric.rosenbrock.lanes: each lane's numbers those of rhs_u);
   pv: the lanes' parameter vectors, entry by entry. */
static inline __attribute__((always_inline)) void rhs_lanes(const int nl, const step_io* s,
                                                           const v4d* pv, double y[][NZ],
                                                           double us[][NS][NU_ROOM], int st,
                                                           double dy[][NZ]) {
  v4d zv[NZ], uv[NU_ROOM], fv[NZ];
  for (int i = 0; i < NZ; i++)
    zv[i] = (v4d){y[0][i], y[LANE(nl, 1)][i], y[LANE(nl, 2)][i], y[LANE(nl, 3)][i]};
  for (int j = 0; j < NU_ROOM; j++)
    uv[j] = (v4d){us[0][st][j], us[LANE(nl, 1)][st][j], us[LANE(nl, 2)][st][j],
                  us[LANE(nl, 3)][st][j]};
  ROS_RHS_V4(zv, uv, pv, fv);
  for (int l = 0; l < nl; l++) {
    s[l].c->nfev++;
    for (int i = 0; i < NZ; i++) dy[l][i] = fv[i][l];
  }
}
#endif

static inline __attribute__((always_inline)) int ros_stages(const int nl, const step_io* s,
                                                           double EinvT[][NZ][NZ]) {
  double y[NL_MAX][NZ], dy[NL_MAX][NZ], hi[NL_MAX];
#ifdef ROS_RHS_V4
  v4d pv[NP];
  if (LANES_V4(nl))
    for (int j = 0; j < NP; j++)
      pv[j] = (v4d){s[0].c->p[j], s[LANE(nl, 1)].c->p[j], s[LANE(nl, 2)].c->p[j],
                    s[LANE(nl, 3)].c->p[j]};
#endif
  /* The inputs at every stage's time first: they do not depend on the stages, so the
     signal (a sin) is evaluated off their chain; a node repeated in the tableau (the
     stiffly accurate stages at alpha = 1) reuses its value. */
  double us[NL_MAX][NS][NU_ROOM];
  int bad = 0;
  for (int l = 0; l < nl; l++) {
    hi[l] = 1.0 / s[l].h;
    if (nl > 1) {
#pragma GCC unroll 16
      for (int st = 1; st < NS; st++) stage_input(&s[l], st, us[l]);
    }
  }
  /* The stages unrolled (the tableau's coefficients become constants) and every sum
     over states innermost (one vector operation for a few states), each component
     summed in the order written in rodas.f. A/B: 4% on the 40 bench points, the same
     numbers. */
#pragma GCC unroll 16
  for (int st = 0; st < NS; st++) {
    for (int l = 0; l < nl; l++) {
      double(*k)[NZ] = s[l].k;
      for (int i = 0; i < NZ; i++) {
        double a = s[l].z[i];
        for (int j = 0; j < st; j++) a += RA[st][j] * k[j][i];
        y[l][i] = a;
      }
      if (st > 0 && !LANES_V4(nl) && fu_eval(s[l].c, y[l], us[l][st], dy[l])) bad |= 1 << l;
      /* A step alone: the next stage's input after this stage's evaluation, so that
         its sin runs beside this stage's chain instead of ahead of all stages. */
      if (nl == 1 && st == 0 && s[l].u1) memcpy(us[l][1], s[l].u1, sizeof us[l][1]);
      else if (nl == 1 && st + 1 < NS) stage_input(&s[l], st + 1, us[l]);
    }
    if (st == 0) { /* stage 0 in one place (stage0_k), formed ahead for a step alone */
      for (int l = 0; l < nl; l++)
        if (!(nl == 1 && s[l].einv)) stage0_k(s[l].f0, s[l].ft, s[l].h, EinvT[l], s[l].k[0]);
      continue;
    }
#ifdef ROS_RHS_V4
    if (LANES_V4(nl) && st > 0) rhs_lanes(nl, s, pv, y, us, st, dy);
#endif
    for (int l = 0; l < nl; l++) {
      double(*k)[NZ] = s[l].k;
      const double h = s[l].h, *ft = s[l].ft;
      double acc[NZ];
      for (int i = 0; i < NZ; i++) acc[i] = dy[l][i] + h * RD[st] * ft[i];
      for (int j = 0; j < st; j++)
        for (int i = 0; i < NZ; i++) acc[i] += RC[st][j] * hi[l] * k[j][i];
      for (int i = 0; i < NZ; i++) k[st][i] = 0.0;
      for (int j = 0; j < NZ; j++)
        for (int i = 0; i < NZ; i++) k[st][i] += EinvT[l][j][i] * acc[j];
    }
  }
  for (int l = 0; l < nl; l++)
    for (int i = 0; i < NZ; i++) {
      s[l].zn[i] = y[l][i] + s[l].k[NS - 1][i];
      if (!isfinite(s[l].zn[i])) bad |= 1 << l;
    }
  return bad;
}

/* One Rosenbrock step of size h from (tau, z) with f0, J, ft at (tau, z) (ros_stages).
   Returns 0 on success, 5 if the matrix is singular, 4 on a non-finite value.
   The explicit inverse: each stage is then a matrix-vector product of 16 independent
   products instead of a serial triangular solve. A/B against LU (40 bench points,
   process time): 2.5% faster, same existence, FITs within 3e-6 points. By Gauss-Jordan
   (vector row operations) instead of LU + NZ solves: 3% (43.0 -> 41.8 ms), escape times
   within 4e-9, FITs within 1.1e-6 points. */
static int ros_step_io(const step_io* s) {
  if (s->einv) return ros_stages(1, s, s->einv) ? 4 : 0; /* k[0] and u1 are there too */
  double EinvT[1][NZ][NZ]; /* transposed: column j of the inverse is EinvT[0][j] */
  const double fac[1] = {1.0 / (s->h * GAMMA)};
  const double* J[1] = {s->J};
  if (gj_inverse_t(1, fac, J, EinvT)) return 5;
  return ros_stages(1, s, EinvT) ? 4 : 0;
}

static int ros_step(ctx_t* c, const double* z, double tau, double h, const double* f0,
                    const double* J, const double* ft, double k[NS][NZ], double* zn) {
  const step_io s = {c, z, f0, J, ft, tau, h, k, zn, 0, 0};
  return ros_step_io(&s);
}

/* nl independent steps at once (rc[l] as ros_step's). The stages of one step form a
   chain (each needs the one before), so a lone step leaves most of the core idle while
   it waits on divisions, square roots and sin; chains interleaved fill it: ~250 instead
   of ~350 ns per step for two in a micro-benchmark, the same numbers. Always inlined
   with a constant nl (ros_step2 .. ros_step4). */
static inline __attribute__((always_inline)) void ros_stepn(const int nl, const step_io* s,
                                                           int* rc) {
  double EinvT[NL_MAX][NZ][NZ];
  double fac[NL_MAX];
  const double* J[NL_MAX];
  for (int l = 0; l < nl; l++) {
    fac[l] = 1.0 / (s[l].h * GAMMA);
    J[l] = s[l].J;
  }
  const int sing = gj_inverse_t(nl, fac, J, EinvT);
  if (sing) { /* rare: each lane alone */
    for (int l = 0; l < nl; l++) rc[l] = sing & (1 << l) ? 5 : ros_step_io(&s[l]);
    return;
  }
  const int bad = ros_stages(nl, s, EinvT);
  for (int l = 0; l < nl; l++) rc[l] = bad & (1 << l) ? 4 : 0;
}

static void ros_step2(const step_io* s, int* rc) { ros_stepn(2, s, rc); }
static void ros_step3(const step_io* s, int* rc) { ros_stepn(3, s, rc); }
static void ros_step4(const step_io* s, int* rc) { ros_stepn(4, s, rc); }

/* The steps of the nl lanes s[0 .. nl) (1 <= nl <= NL_MAX), together. */
static void ros_steps(int nl, const step_io* s, int* rc) {
  switch (nl) {
    case 1: rc[0] = ros_step_io(&s[0]); break;
    case 2: ros_step2(s, rc); break;
    case 3: ros_step3(s, rc); break;
    default: ros_step4(s, rc); break;
  }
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
  for (int i = 0; i < NZ; i++) x[i] = z[i] * p[P_XSCALE + i];  /* x = z * x_scale */
}

/* The buffered grid points: x = z * x_scale, kept (x_out) and observed (obs). */
static void flush(ctx_t* c) {
  const long nb = c->fill, k0 = c->kout - nb;
  /* The observer works in the scaled states z, its linearized model in the same
     coordinates (balanced in either representation: in SI units the matrix norm that
     expm's scaling and squaring reads is set by entries ~1e8 times the others). */
  if (c->obs && nb) observe_block(c->obs, c->zb, nb);
  if (c->x_out) {
    for (int i = 0; i < NZ; i++) {
      const double xs = c->p[P_XSCALE + i];
      for (long b = 0; b < NBLK; b++) c->zb[i][b] *= xs;
    }
    for (long b = 0; b < nb; b++)
      for (int i = 0; i < NZ; i++) c->x_out[NZ * (k0 + b) + i] = c->zb[i][b];
  }
  c->fill = 0;
}

/* The next grid point's state z (scaled). */
static void emit(ctx_t* c, const double* z) {
  for (int i = 0; i < NZ; i++) c->zb[i][c->fill] = z[i];
  c->kout++;
  if (++c->fill == NBLK) flush(c);
}

/* The first grid index k >= kout with tau_at(k) > t (>= t if strict), at most n_out. On
   the uniform grid from k = floor(t n) (then corrected by the same comparisons), so
   that the count costs O(1), not a division per grid point. */
static long grid_end(const ctx_t* c, double t, int strict) {
  long k = c->kout;
  if (!c->tau_out) {
    double g = floor(t * (double)c->n_uni);
    if (g > (double)k) k = g < (double)c->n_out ? (long)g : c->n_out;
    while (k > c->kout && (strict ? tau_at(c, k - 1) >= t : tau_at(c, k - 1) > t)) k--;
  }
  while (k < c->n_out && (strict ? tau_at(c, k) < t : tau_at(c, k) <= t)) k++;
  return k;
}

/* The grid points before kend in the accepted step [tau, tau + h] (z0 -> z1, dense
   coefficients q): the dense output at each (z1 itself at s >= 1), 4 grid points at a
   time (the same operations as dense(), so the same numbers). */
static void emit_dense(ctx_t* c, long kend, const double* z0, const double* z1,
                       const double q[NQ][NZ], double tau, double h) {
  while (c->kout < kend) {
    const long room = NBLK - c->fill, nb = kend - c->kout < room ? kend - c->kout : room;
    for (long b0 = 0; b0 < nb; b0 += 4) {
      const long k = c->kout + b0;
      v4d t;
      if (!c->tau_out) {
        const double n = (double)c->n_uni, kd = (double)k;
        t = (v4d){kd, kd + 1.0, kd + 2.0, kd + 3.0} / n;  /* exactly tau_at(k + l) */
      } else {
        for (int l = 0; l < 4; l++) t[l] = c->tau_out[k + l < kend ? k + l : kend - 1];
      }
      const v4d sb = (t - tau) / h, s1 = 1.0 - sb;
      const v4l at_end = sb >= 1.0;
      for (int i = 0; i < NZ; i++) {
        /* dense(): z0 (1 - s) + s (z1 + (1 - s) (q_0 + s (q_1 + s (...)))) */
        v4d inner = bcast(q[NQ - 1][i]);
        for (int m = NQ - 2; m >= 0; m--) inner = q[m][i] + sb * inner;
        const v4d v = z0[i] * s1 + sb * (z1[i] + s1 * inner);
        const v4d end = bcast(z1[i]);
        const v4l r = ((v4l)end & at_end) | ((v4l)v & ~at_end);
        __builtin_memcpy(&c->zb[i][c->fill + b0], &r, sizeof r);
      }
    }
    c->kout += nb;
    c->fill += nb;
    if (c->fill == NBLK) flush(c);
  }
}

/* An integration as a state machine, so that the steps of two integrations can be
   computed together (ros_steps) while everything else stays per integration:
     run_begin; while (run_prepare(r)) { rc = step(r); run_error(r, rc); if (!run_after(r, rc)) break; }
     status = run_end(r, cp);
   integrates from tau_at(c, 0) to tau_out[n_out-1].
   tau_break (n_break, increasing): where the right-hand side is not smooth (the input
   changes sign); steps end exactly there instead of being rejected across them.
   x_out (n_out x NZ): states x at the grid times reached inside Omega.
   result: [tau where it stopped, tau_escape, x_escape (NZ)]
   counts: [status, steps, rhs evals, n_in, jacobians, rejected, face, polish evals]  */
typedef struct {
  ctx_t c;
  long n_out, n_break, max_steps;
  const double* tau_break;
  double rtol, atol, escape_rtol;
  double* result;
  long* counts;
  double z[NZ], zn[NZ], f0[NZ], J[NZ * NZ], ft[NZ], k[NS][NZ], q[NQ][NZ], m[NM];
  double tau, tend, h, h_req, tstop;
  /* perracc = erracc^ERR_EXP, kept from the previous accepted step: one pow per step;
     perr_floor = (1e-2)^ERR_EXP, the value at erracc's floor, computed once. */
  double hacc, erracc, perracc, perr_floor;
  double err, perr; /* of the step just taken (run_error) */
  long steps, since_out, njac, nrej, n_bad, kb, status, face;
  int reject, have_jac, after_break, last, at_break;
  /* ahead (an integration stepping alone): run_after evaluates the next step's f0, J,
     ft before the grid points' output, which then runs beside that evaluation (A/B on
     the 40 bench points, a lone point's C clock: 0.973-0.977x, the same numbers; with
     several lanes it was 1.2x slower, their evaluations already interleave in
     run_prepare). jac_ready: evaluated (jac_rc its return code), counted when
     run_prepare takes them, so the counts are those of an evaluation there. */
  int ahead, jac_ready, jac_rc;
  /* ahead: also the next step's transposed inverse of I/(h gamma) - J, its stage 0
     (into k[0]) and its stage 1's input u1, for J and h = h_inv (inv_ok), so that these
     chains too run beside the grid points' output (A/B, f* = 10 points one lane each:
     0.965x the C time with the inverse, 0.952x of that with stage 0 and u1; the same
     numbers). A step of another size (cut at a breakpoint or the end, or after a
     rejection) computes its own. */
  int inv_ok;
  double h_inv, inv[1][NZ][NZ], u1[NU_ROOM];
  /* Error weights (run_error): 0 the mixed test atol + rtol max(|z|, |z_new|) (the
     experiment); 1 (run_running_max) min(atol, rtol zmax_i) + rtol max(|z|, |z_new|),
     zmax_i the running maximum of |z_i| and atol (Gear's DIFSUB/EPISODE YMAX): a
     component is never controlled more loosely than relative to the size it reached. */
  int errw;
  double zmax[NZ];
} run_t;

static void run_begin(run_t* r, const ctx_t* cp, const double* z0, long n_break,
                      const double* tau_break, double rtol, double atol, long max_steps,
                      double escape_rtol, double h0, double* result, long* counts) {
  r->c = *cp;
  ctx_t* c = &r->c;
  r->n_out = c->n_out; r->n_break = n_break; r->tau_break = tau_break;
  r->rtol = rtol; r->atol = atol; r->max_steps = max_steps; r->escape_rtol = escape_rtol;
  r->result = result; r->counts = counts;
  r->tau = tau_at(c, 0); r->tend = tau_at(c, r->n_out - 1);
  r->h = h0 > 0 ? h0 : 1e-6 * (r->tend - r->tau);
  r->hacc = r->erracc = r->perracc = 0.0;
  r->perr_floor = pow(1.0e-2, ERR_EXP);
  r->steps = r->since_out = r->njac = r->nrej = r->n_bad = r->kb = 0;
  r->status = ST_INSIDE; r->face = -1;
  r->reject = r->have_jac = r->after_break = r->jac_ready = r->ahead = r->inv_ok = 0;
  r->errw = 0;
  memcpy(r->z, z0, sizeof r->z);
  c->kout = 0;
  c->fill = 0;
  emit(c, r->z);
  result[0] = r->tau; result[1] = NAN;
  for (int i = 0; i < NZ; i++) result[2 + i] = NAN;
  counts[7] = 0;
}

/* Switch run r (after run_begin) to the running-maximum error weights (run_t.errw). The
   floor of zmax is atol: below it a component is negligible on its scale, and resolving
   it relatively would chase rounding (the cylinder's force balance at rest: 1.8x the
   steps with a floor of DBL_EPSILON, 1.07x with atol). */
static void run_running_max(run_t* r) {
  r->errw = 1;
  for (int i = 0; i < NZ; i++) r->zmax[i] = fmax(fabs(r->z[i]), r->atol);
}

/* Up to the next step: 1 if a step of size r->h from (r->tau, r->z) is to be taken (f0,
   J, ft ready), 0 when the integration has ended (r->status). */
static int run_prepare_head(run_t* r) {
  if (r->tau >= r->tend) { r->status = ST_INSIDE; return 0; }
  if (r->since_out >= r->max_steps) { r->status = 2; return 0; }
  if (!(0.1 * fabs(r->h) > fabs(r->tau) * 1e-14) || !(r->h > 1e-300)) { r->status = 3; return 0; }
  r->last = 0; r->at_break = 0;
  r->h_req = r->h; r->tstop = r->tend;
  while (r->kb < r->n_break && r->tau_break[r->kb] <= r->tau) r->kb++;
  if (r->kb < r->n_break && r->tau_break[r->kb] < r->tend) r->tstop = r->tau_break[r->kb];
  if (r->tau + 1.0001 * r->h >= r->tstop) {
    r->h = r->tstop - r->tau;
    if (r->tstop == r->tend) r->last = 1; else r->at_break = 1;
  }
  return 1;
}

/* Right after a breakpoint the input is ~0 with either sign: J and df/dtau are taken
   from the side the step goes to (1e-12 in tau is far above sin's rounding). */
static double jac_tau(const run_t* r) { return r->after_break ? r->tau + 1e-12 : r->tau; }

/* The rest of run_prepare, after run_prepare_head: the Jacobian (unless evaluated
   already: jac_ready) and the escape within the tolerance. */
static int run_prepare_tail(run_t* r) {
  ctx_t* c = &r->c;
  const double* p = c->p;
  double *z = r->z, *f0 = r->f0, *J = r->J, *ft = r->ft;
  if (!r->have_jac) {
    int jrc;
    if (r->jac_ready) { jrc = r->jac_rc; c->nfev++; r->jac_ready = 0; }
    else { jrc = jac_eval(c, z, jac_tau(r), f0, J, ft); r->inv_ok = 0; }
    if (jrc) { r->status = 4; return 0; }
    int finite = 1;
    for (int i = 0; i < NZ; i++) finite &= isfinite(f0[i]) && isfinite(ft[i]);
    for (int i = 0; i < NZ * NZ; i++) finite &= isfinite(J[i]);
    if (!finite) { r->status = 4; return 0; }
    r->njac++; r->have_jac = 1;
  }
  if (r->h <= r->escape_rtol * fmax(r->tau - c->tau0, 1e-300)) {
    /* Steps below the escape tolerance: the state is pinned against a face (at a wall
       the clamp of s at +-L/2 (1 - 1e-12) and the vanishing volume stall the steps).
       The margins are affine in z, so m(z + d f0) = m(z) + d (m(z + f0) - m(z)): if a
       face is reached within the escape tolerance at the current rate, that is the
       escape. */
    double m0[NM], m1[NM], zf[NZ], ze[NZ];
    for (int i = 0; i < NZ; i++) zf[i] = z[i] + f0[i];
    margins(c, z, m0);
    margins(c, zf, m1);
    double dmin = INFINITY, dj[NM]; int fk = -1;
    for (int j = 0; j < NM; j++) {
      double rate = m1[j] - m0[j];
      dj[j] = rate < 0 ? m0[j] / -rate : INFINITY;
      if (dj[j] < dmin) { dmin = dj[j]; fk = j; }
    }
    double window = r->escape_rtol * fmax(r->tau + dmin - c->tau0, 1e-300);
    if (fk >= 0 && dmin <= window) {
      /* A wall reached within the window wins (the first open face, as escape_face). */
      for (int j = NM - 1; j >= 0; j--)
        if (FACE_STRICT[j] && dj[j] <= window) { fk = j; dmin = dj[j]; }
      for (int i = 0; i < NZ; i++) ze[i] = z[i] + dmin * f0[i];
      while (c->kout < r->n_out && tau_at(c, c->kout) < r->tau + dmin) emit(c, z);
      r->face = fk;
      r->result[1] = r->tau + dmin;
      store(p, ze, r->result + 2);
      r->tau = r->tau + dmin;
      r->status = ST_ESCAPED;
      return 0;
    }
  }
  return 1;
}

static int run_prepare(run_t* r) { return run_prepare_head(r) && run_prepare_tail(r); }

/* run_prepare of the nl integrations rs[l] that are active (want[l]: 1 if a step is to
   be taken), the Jacobians of those that need one evaluated together (jac_lanes). */
static void prepare_lanes(run_t* const* rs, const int* active, int nl, int* want) {
  for (int l = 0; l < nl; l++) want[l] = active[l] && run_prepare_head(rs[l]);
#ifdef ROS_JAC_V4
  run_t* need[NL_MAX];
  const double *z[NL_MAX], *p[NL_MAX];
  double tau[NL_MAX], *f0[NL_MAX], *J[NL_MAX], *ft[NL_MAX];
  int nn = 0;
  for (int l = 0; l < nl; l++) {
    run_t* r = rs[l];
    if (!want[l] || r->have_jac || r->jac_ready) continue;
    need[nn] = r;
    z[nn] = r->z; p[nn] = r->c.p; tau[nn] = jac_tau(r);
    f0[nn] = r->f0; J[nn] = r->J; ft[nn] = r->ft;
    r->jac_rc = 0; r->jac_ready = 1; /* counted when run_prepare_tail takes them */
    nn++;
  }
  if (nn == 1) /* alone: the scalar function (the same numbers) */
    need[0]->jac_rc = jac_raw(&need[0]->c, z[0], tau[0], f0[0], J[0], ft[0]);
  else if (nn > 1)
    jac_lanes(nn, z, tau, p, f0, J, ft);
#endif
  for (int l = 0; l < nl; l++)
    if (want[l]) want[l] = run_prepare_tail(rs[l]);
}

/* The step's error norm (rc: ros_step's return code; k, zn filled) and the controller's
   power of it, into r->err and r->perr. Apart from run_after so that the scheduler of
   two lanes computes both lanes' chains (a division per state, sqrt, pow) side by side
   before either lane's branchy rest: A/B 1.032-1.037x on the 40 bench points, the same
   numbers. */
static inline __attribute__((always_inline)) void run_error(run_t* r, int rc) {
  const double *z = r->z, *zn = r->zn;
  double err = INFINITY;
  if (rc == 0) {
    err = 0.0;
    for (int i = 0; i < NZ; i++) {
      const double zi = fmax(fabs(z[i]), fabs(zn[i]));
      double sk = r->errw ? fmin(r->atol, r->rtol * fmax(r->zmax[i], zi)) + r->rtol * zi
                          : r->atol + r->rtol * zi;
      double e = r->k[NS - 1][i] / sk;
      err += e * e;
    }
    err = sqrt(err / NZ);
  }
  r->err = err;
  r->perr = rc == 5 || !isfinite(err) ? NAN : pow(err, ERR_EXP);
}

/* Stepping alone, after the next step's inverse (run_t.inv): its stage 0 and its
   stage 1's input, as ros_stages forms them. Not inlined: run_after stays as small for
   the lanes that never step alone. */
static __attribute__((noinline)) void run_ahead_stage0(run_t* r, double h, double tau) {
  stage0_k(r->f0, r->ft, h, r->inv[0], r->k[0]);
  u_eval(&r->c, tau + RALPHA[1] * h, r->u1);
}

/* After the step and run_error: control, output, escape. 1 to go on, 0 when the
   integration has ended. */
static int run_after(run_t* r, int rc) {
  ctx_t* c = &r->c;
  const double* p = c->p;
  double *z = r->z, *zn = r->zn, *f0 = r->f0, *J = r->J, *ft = r->ft, *m = r->m;
  double(*k)[NZ] = r->k, (*q)[NZ] = r->q;
  const double err = r->err;
  if (rc == 5 || !isfinite(err)) {
    /* Singular matrix or non-finite values: a much smaller step. */
    if (++r->n_bad > 20) { r->status = rc == 5 ? 5 : 4; return 0; }
    r->h *= 0.2; r->reject = 1; r->nrej++;
    return 1;
  }
  const double perr = r->perr;
  double fac = fmax(FAC2, fmin(FAC1, perr / SAFE));
  double hnew = r->h / fac;
  if (err <= 1.0) {
    /* Accepted. Gustafsson's predictive controller. */
    r->n_bad = 0;
    r->steps++; r->since_out++;
    if (r->steps > 1) {
      /* (err^2 / erracc)^e = perr^2 / erracc^e */
      double facgus = (r->hacc / r->h) * (perr * perr / r->perracc) / SAFE;
      facgus = fmax(FAC2, fmin(FAC1, facgus));
      fac = fmax(fac, facgus);
      hnew = r->h / fac;
    }
    r->hacc = r->h;
    r->erracc = fmax(1.0e-2, err);
    r->perracc = r->erracc > err ? r->perr_floor : perr; /* erracc > err: erracc = 1e-2 */
    for (int mq = 0; mq < NQ; mq++)
      for (int i = 0; i < NZ; i++) {
        double a = 0.0;
        for (int j = 0; j < NS; j++) a += RH[mq][j] * k[j][i];
        q[mq][i] = a;
      }
    double tau_new = r->last ? r->tend : (r->at_break ? r->tstop : r->tau + r->h);
    margins(c, zn, m);
    if (!inside(m)) {
      /* Left Omega in (tau, tau + h]: bracket on the dense output. */
      double sa = 0.0, sb = 1.0, ga, gb;
      double mo[NM];
      margins(c, z, mo);
      ga = min_margin(mo, 0);
      gb = min_margin(m, 0);
      for (int j = 1; j < 8; j++) {
        double s = j / 8.0, g = g_dense(c, z, zn, q, s);
        if (g <= 0) { sb = s; gb = g; break; }
        sa = s; ga = g;
      }
      /* Illinois on the dense output. */
      int side = 0;
      for (int it = 0; it < 100 && sb - sa > 1e-14; it++) {
        double s = sb - gb * (sb - sa) / (gb - ga);
        if (!(s > sa && s < sb)) s = 0.5 * (sa + sb);
        double g = g_dense(c, z, zn, q, s);
        if (g > 0) { sa = s; ga = g; if (side == 1) gb *= 0.5; side = 1; }
        else { sb = s; gb = g; if (side == -1) ga *= 0.5; side = -1; }
      }
      double s_dense = sb;
      /* Polish with exact sub-steps: Illinois on [0, 1], first trial at the dense root. */
      long nf0 = c->nfev;
      double zs[NZ], zb[NZ], za[NZ];
      double a = 0.0, b = 1.0, fa = min_margin(mo, 0), fb = min_margin(m, 0);
      memcpy(zb, zn, sizeof zb);
      memcpy(za, z, sizeof za);
      side = 0;
      for (int it = 0; it < 200; it++) {
        double xtol = r->escape_rtol * fmax(r->tau + b * r->h - c->tau0, 1e-300) / r->h;
        if (b - a <= xtol) break;
        double s = (it == 0) ? s_dense : b - fb * (b - a) / (fb - fa);
        if (!(s > a && s < b)) s = 0.5 * (a + b);
        int ok = 1;
        double g = g_exact(c, z, r->tau, r->h, f0, J, ft, s, zs, &ok);
        if (!ok) break;
        if (g > 0) { a = s; fa = g; memcpy(za, zs, sizeof za); if (side == 1) fb *= 0.5; side = 1; }
        else { b = s; fb = g; memcpy(zb, zs, sizeof zb); if (side == -1) fa *= 0.5; side = -1; }
      }
      r->counts[7] = c->nfev - nf0;
      double tau_e = (b >= 1.0) ? tau_new : r->tau + b * r->h;
      emit_dense(c, grid_end(c, tau_e, 1), z, zn, q, r->tau, r->h);
      double me[NM], fza[NZ];
      margins(c, zb, me);
      r->face = escape_face(me);
      if (!FACE_STRICT[r->face] && !f_eval(c, za, r->tau + a * r->h, fza)) {
        int w = wall_within(c, za, fza, r->escape_rtol * (tau_e - c->tau0) + (b - a) * r->h);
        if (w >= 0) r->face = w;
      }
      r->result[1] = tau_e;
      store(p, zb, r->result + 2);
      r->tau = tau_e;
      r->status = ST_ESCAPED;
      return 0;
    }
    if (r->reject) hnew = fmin(hnew, r->h);
    /* A step cut short at a breakpoint says nothing against the step size before. */
    if (r->at_break) hnew = fmax(hnew, fmin(r->h_req, 6.0 * r->h));
    /* Stepping alone: the next step's f0, J, ft at (zn, tau_new), as run_prepare asks
       for them, and for a step of size hnew its inverse, stage 0 and first input
       (run_t.ahead, run_t.inv). */
    if (r->ahead) {
      r->jac_rc = jac_raw(c, zn, r->at_break ? tau_new + 1e-12 : tau_new, f0, J, ft);
      r->jac_ready = 1;
      const double fac[1] = {1.0 / (hnew * GAMMA)};
      const double* Jn[1] = {J};
      r->inv_ok = !r->jac_rc && !gj_inverse_t(1, fac, Jn, r->inv);
      r->h_inv = hnew;
      if (r->inv_ok) run_ahead_stage0(r, hnew, tau_new);
    }
    const long kend = grid_end(c, tau_new, 0);
    if (kend > c->kout) r->since_out = 0;
    emit_dense(c, kend, z, zn, q, r->tau, r->h);
    memcpy(z, zn, sizeof r->z);
    if (r->errw)
      for (int i = 0; i < NZ; i++) r->zmax[i] = fmax(r->zmax[i], fabs(zn[i]));
    r->tau = tau_new;
    r->have_jac = 0;
    r->after_break = r->at_break;
    r->reject = 0;
    r->h = hnew;
  } else {
    /* Rejected. A step that ends outside Omega and is already shorter than the
       escape tolerance brackets the escape: at a wall (s -> +-L/2, volume -> 0) the
       dynamics are singular and the step size would otherwise collapse there. */
    margins(c, zn, m);
    if (!inside(m) && r->h <= r->escape_rtol * fmax(r->tau + r->h - c->tau0, 1e-300)) {
      r->face = escape_face(m);
      if (!FACE_STRICT[r->face]) {
        int w = wall_within(c, z, f0, r->escape_rtol * (r->tau + r->h - c->tau0) + r->h);
        if (w >= 0) r->face = w;
      }
      while (c->kout < r->n_out && tau_at(c, c->kout) < r->tau + r->h) emit(c, z);
      r->result[1] = r->tau + r->h;
      store(p, zn, r->result + 2);
      r->tau = r->tau + r->h;
      r->status = ST_ESCAPED;
      return 0;
    }
    r->reject = 1; r->nrej++;
    r->h = hnew;
  }
  return 1;
}

static step_io run_step_io(run_t* r) {
  const int ahead = r->inv_ok && r->h_inv == r->h;
  /* A step of another size computes its own k[0]: what was computed ahead is stale. */
  if (!ahead) r->inv_ok = 0;
  const step_io s = {&r->c, r->z, r->f0, r->J, r->ft, r->tau, r->h, r->k, r->zn,
                     ahead ? r->inv : 0, ahead ? r->u1 : 0};
  return s;
}

/* The status; kout and nfev are copied back to cp. */
static int run_end(run_t* r, ctx_t* cp) {
  ctx_t* c = &r->c;
  long* counts = r->counts;
  flush(c);
  r->result[0] = r->tau;
  counts[0] = r->status; counts[1] = r->steps; counts[2] = c->nfev; counts[3] = c->kout;
  counts[4] = r->njac; counts[5] = r->nrej; counts[6] = r->face;
  cp->kout = c->kout; cp->nfev = c->nfev;
  return (int)r->status;
}

/* One integration alone. */
static int integrate_core(ctx_t* cp, const double* z0, long n_break, const double* tau_break,
                          double rtol, double atol, long max_steps, double escape_rtol,
                          double h0, double* result, long* counts, int errw) {
  run_t r;
  run_begin(&r, cp, z0, n_break, tau_break, rtol, atol, max_steps, escape_rtol, h0, result,
            counts);
  if (errw) run_running_max(&r);
  r.ahead = 1;
  while (run_prepare(&r)) {
    const step_io s = run_step_io(&r);
    const int rc = ros_step_io(&s);
    run_error(&r, rc);
    if (!run_after(&r, rc)) break;
  }
  return run_end(&r, cp);
}

/* One simulation: integrate_core on the grid tau_out (n_out), states kept in x_out; the
   escape tolerance relative to the time since tau_origin (ros_integrate: the grid's
   start). */
ROS_EXPORT int ros_integrate_since(const double* z0, const double* p, long n_out,
                                   const double* tau_out, long n_break,
                                   const double* tau_break, double rtol, double atol,
                                   long max_steps, double escape_rtol, double h0,
                                   double tau_origin, double* x_out, double* result,
                                   long* counts) {
  ctx_t c;
  scratch_t sc;
  ctx_bind(&c, &sc, 0, p);
  c.tau_out = tau_out; c.n_out = n_out; c.n_uni = n_out - 1; c.x_out = x_out;
  c.tau0 = tau_origin;
  return integrate_core(&c, z0, n_break, tau_break, rtol, atol, max_steps, escape_rtol, h0,
                        result, counts, 0);
}

/* ros_integrate with the error weights chosen: errw 0 the mixed test, 1 the running
   maximum (run_t.errw). */
ROS_EXPORT int ros_integrate_w(const double* z0, const double* p, long n_out,
                               const double* tau_out, long n_break, const double* tau_break,
                               double rtol, double atol, long max_steps, double escape_rtol,
                               double h0, double* x_out, double* result, long* counts,
                               long errw) {
  ctx_t c;
  scratch_t sc;
  ctx_bind(&c, &sc, 0, p);
  c.tau_out = tau_out; c.n_out = n_out; c.n_uni = n_out - 1; c.x_out = x_out;
  c.tau0 = tau_out ? tau_out[0] : 0.0;
  return integrate_core(&c, z0, n_break, tau_break, rtol, atol, max_steps, escape_rtol, h0,
                        result, counts, errw != 0);
}

ROS_EXPORT int ros_integrate(const double* z0, const double* p, long n_out,
                             const double* tau_out, long n_break, const double* tau_break,
                             double rtol, double atol, long max_steps, double escape_rtol,
                             double h0, double* x_out, double* result, long* counts) {
  return ros_integrate_since(z0, p, n_out, tau_out, n_break, tau_break, rtol, atol,
                             max_steps, escape_rtol, h0, tau_out ? tau_out[0] : 0.0, x_out, result,
                             counts);
}
