/* The FMI-version-independent core of a symhyd FMU; see fmu_core.h. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmu_core.h"

/* Generated model functions (casadi calling convention). */
int symhyd_fmu_ode(const double** arg, double** res, casadi_int* iw, double* w, int mem);
int symhyd_fmu_out(const double** arg, double** res, casadi_int* iw, double* w, int mem);
int symhyd_fmu_margins(const double** arg, double** res, casadi_int* iw, double* w, int mem);
int symhyd_fmu_xscale(const double** arg, double** res, casadi_int* iw, double* w, int mem);
/* symhyd's compiled Rosenbrock integrator (integrator.c; its entry point's name is
   ROS_INTEGRATE_SINCE, from the configuration header): the escape tolerance relative to
   the time since tau_origin. */
int ROS_INTEGRATE_SINCE(const double* z0, const double* p, long n_out, const double* tau_out,
                        long n_break, const double* tau_break, double rtol, double atol,
                        long max_steps, double escape_rtol, double h0, double tau_origin,
                        double* x_out, double* result, long* counts);

void core_init(inst_t* c, int type, const char* name, int logging) {
  memset(c->r, 0, sizeof c->r);
  memcpy(c->r, R_START, sizeof c->r);
  snprintf(c->name, sizeof c->name, "%s", name ? name : "symhyd");
  c->type = type;
  c->logging = logging;
  c->initialized = 0;
  c->time = 0.0;
  c->tol = DEFAULT_RTOL;
  c->escaped = 0;
  c->face = 0;
  c->dirty = 1;
  c->steps = 0;
  c->rhs_evals = 0;
}

void core_log(inst_t* c, int status, const char* category, const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  if (!c || !c->log) return;
  if (status == CORE_OK && !c->logging) return;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  c->log(c, status, category, buf);
}

/* θ (the model's parameter vector) from the FMU parameters. */
static void theta_of(const inst_t* c, double* th) {
  for (int i = 0; i < NTH; i++)
    th[i] = THETA_SRC[i] >= 0 ? c->r[VR_PAR + THETA_SRC[i]] : THETA_CONST[i];
}

/* The inputs at t: each input plus its built-in test sine (amplitude, frequency, phase). */
static void input_at(const inst_t* c, double t, double* u) {
  for (int j = 0; j < NU; j++) {
    const double* s = c->r + VR_SIG + 3 * j;
    u[j] = c->r[VR_U + j] + s[0] * sin(2.0 * M_PI * s[1] * t + s[2]);
  }
}

static void call(int (*f)(const double**, double**, casadi_int*, double*, int), inst_t* c,
                 const double* a0, const double* a1, const double* a2, double* out) {
  const double* arg[SZ_ARG + 1];
  double* res[SZ_RES + 1];
  arg[0] = a0;
  arg[1] = a1;
  arg[2] = a2;
  res[0] = out;
  f(arg, res, c->iw, c->w, 0);
}

void core_update(inst_t* c) {
  double th[NTH], u[NU1], eps;
  if (!c->dirty) return;
  theta_of(c, th);
  input_at(c, c->time, u);
  eps = c->r[VR_TOL];
  call(symhyd_fmu_ode, c, c->r + VR_X, u, th, c->r + VR_DX);
  call(symhyd_fmu_out, c, c->r + VR_X, u, th, c->r + VR_Y);
  call(symhyd_fmu_margins, c, c->r + VR_X, th, &eps, c->r + VR_M);
  c->rhs_evals++;
  c->dirty = 0;
}

void core_nominals(inst_t* c, double* out) {
  double th[NTH];
  theta_of(c, th);
  call(symhyd_fmu_xscale, c, th, 0, 0, out);
}

int core_set_real(inst_t* c, unsigned int vr, double value) {
  if (!R_SETTABLE(vr)) {
    core_log(c, CORE_ERROR, "logStatusError", "Real value reference %u cannot be set", vr);
    return CORE_ERROR;
  }
  if (c->initialized && !(vr >= VR_U && vr < VR_U + NU)) {
    core_log(c, CORE_ERROR, "logStatusError",
             "value reference %u can only be set before initialization ends", vr);
    return CORE_ERROR;
  }
  c->r[vr] = value;
  c->dirty = 1;
  return CORE_OK;
}

int core_check_parameters(inst_t* c) {
  for (int i = 0; i < NPAR; i++) {
    double v = c->r[VR_PAR + i];
    if (!(v > 0) || !isfinite(v)) {
      core_log(c, CORE_ERROR, "logStatusError",
               "parameter %s = %g is out of range: it must be finite and > 0", PAR_NAMES[i], v);
      return CORE_ERROR;
    }
  }
  return CORE_OK;
}

/* Inside Ω: s margins > 0, pressure margins >= 0 (as symhyd.simulate). The first face
   left (0-based), or -1. */
static int face_left(const double* m) {
  for (int k = 0; k < NF; k++)
    if (FACE_STRICT[k] ? !(m[k] > 0) : !(m[k] >= 0)) return k;
  return -1;
}

static void mark_escape(inst_t* c, int k, double t) {
  c->escaped = 1;
  c->face = k + 1;
  c->r[VR_TE] = t;
  core_log(c, CORE_OK, "logEvents", "left Omega through %s at t = %.17g", FACE_NAMES[k], t);
}

void core_exit_initialization(inst_t* c) {
  int k;
  c->dirty = 1;
  core_update(c);
  k = face_left(c->r + VR_M);
  if (k >= 0) mark_escape(c, k, c->time); /* a start outside Ω escapes at t0 */
  c->initialized = 1;
}

/* Model Exchange: has the state reached a face? The importer's root finder stops within
   its time tolerance on either side of the face, so a face whose margin is within
   EVENT_ZTOL of 0 and falling counts as reached. The first such face, or -1. */
static int face_reached(inst_t* c) {
  int k;
  core_update(c);
  k = face_left(c->r + VR_M);
  if (k < 0 && NF > 0) {
    /* The margins are affine in x, so m(x + dx) - m(x) is their rate dm/dt. */
    double th[NTH], m1[NF1], x1[NX], eps = c->r[VR_TOL];
    theta_of(c, th);
    for (int i = 0; i < NX; i++) x1[i] = c->r[VR_X + i] + c->r[VR_DX + i];
    call(symhyd_fmu_margins, c, x1, th, &eps, m1);
    for (int j = 0; j < NF && k < 0; j++)
      if (fabs(c->r[VR_M + j]) <= EVENT_ZTOL && m1[j] < c->r[VR_M + j]) k = j;
  }
  return k;
}

/* At a Model Exchange event: mark the escape (the API layer then requests termination). */
void core_event_update(inst_t* c) {
  int k;
  core_update(c);
  if (c->escaped) return;
  k = face_reached(c);
  if (k >= 0) mark_escape(c, k, c->time);
}

/* Before the outputs are read (getters). Model Exchange: an importer records the outputs
   at the located root before its event update (FMPy does, and then terminates), so the
   escape is marked here already when the state has reached a face: the last output row
   shows escaped, escape_face and escape_time, as Co-Simulation's does. */
void core_update_outputs(inst_t* c) {
  core_update(c);
  if (c->type != CORE_ME || !c->initialized || c->escaped) return;
  {
    int k = face_reached(c);
    if (k >= 0) mark_escape(c, k, c->time);
  }
}

/* Zeros of u_j + a_j sin(w_j t + phi_j) in (t0, t0 + h) for every input j, as normalized
   times, sorted: a model may switch branch with the sign of an input (the cylinder's valve
   flows with the spool displacement's), so steps end there. */
static long breakpoints(const inst_t* c, double t0, double h, double* out, long cap) {
  long n = 0;
  for (int j = 0; j < NU; j++) {
    const double* s = c->r + VR_SIG + 3 * j;
    double a = s[0], u0 = c->r[VR_U + j], w = 2.0 * M_PI * s[1], ph = s[2];
    double base[2], lo, hi;
    long k0, k1;
    if (a == 0.0 || w <= 0.0 || fabs(u0) > fabs(a)) continue;
    base[0] = asin(-u0 / a);
    base[1] = M_PI - base[0];
    lo = w * t0 + ph;
    hi = w * (t0 + h) + ph;
    k0 = (long)floor((lo - M_PI) / (2.0 * M_PI)) - 1;
    k1 = (long)ceil((hi + M_PI) / (2.0 * M_PI)) + 1;
    for (long k = k0; k <= k1; k++)
      for (int b = 0; b < 2; b++) {
        double tau = (((base[b] + 2.0 * M_PI * k) - ph) / w - t0) / h;
        if (tau > 0.0 && tau < 1.0 && n < cap) out[n++] = tau;
      }
  }
  for (long i = 1; i < n; i++) /* insertion sort: few entries */
    for (long j = i; j > 0 && out[j - 1] > out[j]; j--) {
      double t = out[j];
      out[j] = out[j - 1];
      out[j - 1] = t;
    }
  return n;
}

/* One communication step [t, t + h] with the input held. Returns CORE_OK, CORE_DISCARD
   (the state left Ω at *t_reached; the FMU is terminated) or CORE_ERROR. */
int core_do_step(inst_t* c, double t, double h, double* t_reached) {
  double th[NTH], xs[NX], p[NP_INT], z0[NX], tau_out[2] = {0.0, 1.0};
  double x_out[2 * NX], result[2 + NX], brk[MAX_BREAKS];
  long counts[8] = {0}, nb;
  int status;
  *t_reached = t;
  if (c->escaped) {
    core_log(c, CORE_ERROR, "logStatusError",
             "the state left Omega at t = %.17g; the FMU cannot step further", c->r[VR_TE]);
    return CORE_ERROR;
  }
  if (h == 0.0) return CORE_OK;
  if (!(h > 0.0)) return CORE_ERROR;
  theta_of(c, th);
  call(symhyd_fmu_xscale, c, th, 0, 0, xs);
  for (int i = 0; i < NTH; i++) p[P_THETA + i] = th[i];
  for (int i = 0; i < NX; i++) {
    p[P_XSCALE + i] = xs[i];
    z0[i] = c->r[VR_X + i] / xs[i];
  }
  p[P_T0] = t;
  p[P_T] = h;
  p[P_EPS] = c->r[VR_TOL];
  p[P_FREEZE] = 1.0; /* stages beyond a face see zero, as in symhyd.simulate */
  for (int j = 0; j < NU; j++) { /* FmuInput's parameters (u_in, amplitude, omega, phase) */
    const double* s = c->r + VR_SIG + 3 * j;
    p[P_SIG + 4 * j + 0] = c->r[VR_U + j];
    p[P_SIG + 4 * j + 1] = s[0];
    p[P_SIG + 4 * j + 2] = 2.0 * M_PI * s[1];
    p[P_SIG + 4 * j + 3] = s[2];
  }
  nb = breakpoints(c, t, h, brk, MAX_BREAKS);
  /* The escape tolerance relative to the time since t = 0 (tau = -t/h), as in a
     simulation of the whole horizon: relative to this step only, the window in which a
     wall counts as the cause shrinks with the step, and the face reported at a wall
     (where a chamber pressure leaves its range at once) turns on rounding. */
  status = ROS_INTEGRATE_SINCE(z0, p, 2, tau_out, nb, brk, c->tol, DEFAULT_ATOL, MAX_STEPS,
                               ESCAPE_RTOL, 0.0, -t / h, x_out, result, counts);
  c->steps += counts[1];
  c->rhs_evals += counts[2];
  if (status == 0) {
    memcpy(c->r + VR_X, x_out + NX, NX * sizeof(double));
    c->time = t + h;
    c->dirty = 1;
    *t_reached = c->time;
    return CORE_OK;
  }
  if (status == 1) {
    double te = t + result[1] * h;
    memcpy(c->r + VR_X, result + 2, NX * sizeof(double));
    c->time = te;
    c->dirty = 1;
    mark_escape(c, (int)counts[6], te);
    *t_reached = te;
    return CORE_DISCARD;
  }
  core_log(c, CORE_ERROR, "logStatusError",
           "the integrator failed (status %d) in the step from t = %.17g", status, t);
  return CORE_ERROR;
}
