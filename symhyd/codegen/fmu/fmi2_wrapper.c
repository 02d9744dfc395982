/* FMI 2.0 wrapper of a symhyd model (Model Exchange and Co-Simulation).
 *
 * symhyd's own code: the FMI 2.0 types and function signatures below are written from
 * the standard's documented C API (FMI 2.0.x, section 2.1); no FMI sources are included.
 *
 * The model is in two generated translation units:
 *   model.c       casadi code of the model's functions (symhyd_fmu_ode, _out, _margins,
 *                 _xscale), translated from the sympy model;
 *   integrator.c  symhyd's compiled Rosenbrock integrator (symhyd_ros_integrate), the
 *                 same source `symhyd.simulate(method="rosenbrock")` compiles.
 * symhyd_fmu_config.h (generated) holds the sizes, value references and start values.
 *
 * Region Ω: the faces' margins are the event indicators (Model Exchange). Leaving Ω
 * sets the outputs escaped = true, escape_face = 1 + face index, escape_time, and the
 * FMU terminates: newDiscreteStates requests termination (ME); doStep stops at the
 * escape and returns fmi2Discard with fmi2Terminated = true and fmi2LastSuccessfulTime
 * = escape time (CS). Outside Ω the model is not defined (a chamber volume -> 0).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "symhyd_fmu_config.h"

#if defined(_WIN32)
#define FMI2_EXPORT __declspec(dllexport)
#else
#define FMI2_EXPORT __attribute__((visibility("default")))
#endif

/* ---- FMI 2.0 types (standard, section 2.1.2 - 2.1.4) ------------------------------ */
typedef void* fmi2Component;
typedef void* fmi2ComponentEnvironment;
typedef void* fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char* fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum {
  fmi2DoStepStatus,
  fmi2PendingStatus,
  fmi2LastSuccessfulTime,
  fmi2Terminated
} fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status,
                                   fmi2String, fmi2String, ...);
typedef void* (*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void*);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
  const fmi2CallbackLogger logger;
  const fmi2CallbackAllocateMemory allocateMemory;
  const fmi2CallbackFreeMemory freeMemory;
  const fmi2StepFinished stepFinished;
  const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
  fmi2Boolean newDiscreteStatesNeeded;
  fmi2Boolean terminateSimulation;
  fmi2Boolean nominalsOfContinuousStatesChanged;
  fmi2Boolean valuesOfContinuousStatesChanged;
  fmi2Boolean nextEventTimeDefined;
  fmi2Real nextEventTime;
} fmi2EventInfo;

/* ---- generated model functions (casadi calling convention) ------------------------ */
typedef long long int casadi_int;
int symhyd_fmu_ode(const double** arg, double** res, casadi_int* iw, double* w, int mem);
int symhyd_fmu_out(const double** arg, double** res, casadi_int* iw, double* w, int mem);
int symhyd_fmu_margins(const double** arg, double** res, casadi_int* iw, double* w, int mem);
int symhyd_fmu_xscale(const double** arg, double** res, casadi_int* iw, double* w, int mem);
int symhyd_ros_integrate(const double* z0, const double* p, long n_out, const double* tau_out,
                         long n_break, const double* tau_break, double rtol, double atol,
                         long max_steps, double escape_rtol, double h0, double* x_out,
                         double* result, long* counts);

/* ---- the instance ------------------------------------------------------------------ */
enum { MODE_INSTANTIATED, MODE_INIT, MODE_EVENT, MODE_CONT, MODE_STEP, MODE_TERMINATED };

typedef struct {
  fmi2CallbackLogger logger;
  fmi2ComponentEnvironment env;
  char name[256];
  int type, logging, mode;
  double time, tol;
  double r[NR];                  /* every Real variable, by value reference */
  int escaped, face;             /* face: 0 none, 1 + index into the faces */
  int dirty;                     /* derived Reals (derivatives, outputs, margins) stale */
  long steps, rhs_evals;
  casadi_int iw[SZ_IW + 1];
  double w[SZ_W + 1];
} inst_t;

static void logmsg(inst_t* c, fmi2Status st, const char* cat, const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  if (!c || !c->logger) return;
  if (st == fmi2OK && !c->logging) return;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  c->logger(c->env, c->name, st, cat, "%s", buf);
}

/* θ (the model's parameter vector) from the FMU parameters. */
static void theta_of(const inst_t* c, double* th) {
  for (int i = 0; i < NTH; i++)
    th[i] = THETA_SRC[i] >= 0 ? c->r[VR_PAR + THETA_SRC[i]] : THETA_CONST[i];
}

/* Spool displacement: the input plus the built-in test sine. */
static double input_at(const inst_t* c, double t) {
  return c->r[VR_U] + c->r[VR_AMP] * sin(2.0 * M_PI * c->r[VR_FREQ] * t + c->r[VR_PHASE]);
}

static double eps_of(const inst_t* c) { return c->r[VR_TOL]; }

static void call1(int (*f)(const double**, double**, casadi_int*, double*, int), inst_t* c,
                  const double* a0, const double* a1, const double* a2, double* out) {
  const double* arg[SZ_ARG + 1];
  double* res[SZ_RES + 1];
  arg[0] = a0; arg[1] = a1; arg[2] = a2;
  res[0] = out;
  f(arg, res, c->iw, c->w, 0);
}

static void update(inst_t* c) {
  double th[NTH], u;
  if (!c->dirty) return;
  theta_of(c, th);
  u = input_at(c, c->time);
  call1(symhyd_fmu_ode, c, c->r + VR_X, &u, th, c->r + VR_DX);
  call1(symhyd_fmu_out, c, c->r + VR_X, th, 0, c->r + VR_Y);
  {
    double eps = eps_of(c);
    call1(symhyd_fmu_margins, c, c->r + VR_X, th, &eps, c->r + VR_M);
  }
  c->rhs_evals++;
  c->dirty = 0;
}

/* Inside Ω: s margins > 0, pressure margins >= 0 (as symhyd.simulate). Returns the first
   face left (0-based) or -1. */
static int face_left(const double* m) {
  for (int k = 0; k < NF; k++) {
    if (FACE_STRICT[k] ? !(m[k] > 0) : !(m[k] >= 0)) return k;
  }
  return -1;
}

static void mark_escape(inst_t* c, int k, double t) {
  c->escaped = 1;
  c->face = k + 1;
  c->r[VR_TE] = t;
  logmsg(c, fmi2OK, "logEvents", "left Omega through %s at t = %.17g", FACE_NAMES[k], t);
}

/* ---- common functions -------------------------------------------------------------- */
FMI2_EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }
FMI2_EXPORT const char* fmi2GetVersion(void) { return "2.0"; }

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                           const fmi2String categories[]) {
  (void)n; (void)categories;
  if (!c) return fmi2Error;
  ((inst_t*)c)->logging = on;
  return fmi2OK;
}

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                          fmi2String fmuGUID, fmi2String resourceLocation,
                                          const fmi2CallbackFunctions* functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
  inst_t* c;
  (void)resourceLocation; (void)visible;
  if (!functions || !functions->logger) return NULL;
  if (!fmuGUID || strcmp(fmuGUID, FMU_GUID) != 0) {
    functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                      "wrong GUID %s, expected %s", fmuGUID ? fmuGUID : "(null)", FMU_GUID);
    return NULL;
  }
  if ((fmuType == fmi2ModelExchange && !HAS_ME) || (fmuType == fmi2CoSimulation && !HAS_CS)) {
    functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                      "this FMU does not provide the requested interface type");
    return NULL;
  }
  c = (inst_t*)calloc(1, sizeof(inst_t));
  if (!c) return NULL;
  c->logger = functions->logger;
  c->env = functions->componentEnvironment;
  snprintf(c->name, sizeof c->name, "%s", instanceName ? instanceName : "symhyd");
  c->type = fmuType;
  c->logging = loggingOn;
  c->mode = MODE_INSTANTIATED;
  memcpy(c->r, R_START, sizeof c->r);
  c->tol = DEFAULT_RTOL;
  c->dirty = 1;
  return c;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                                           fmi2Real tolerance, fmi2Real startTime,
                                           fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
  inst_t* c = (inst_t*)comp;
  (void)stopTimeDefined; (void)stopTime;
  if (!c) return fmi2Error;
  if (toleranceDefined && tolerance > 0) c->tol = tolerance;
  c->time = startTime;
  c->dirty = 1;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  c->mode = MODE_INIT;
  return fmi2OK;
}

static fmi2Status check_parameters(inst_t* c) {
  for (int i = 0; i < NPAR; i++) {
    double v = c->r[VR_PAR + i];
    if (!(v > 0) || !isfinite(v)) {
      logmsg(c, fmi2Error, "logStatusError", "parameter %s = %g is out of range: it must be > 0",
             PAR_NAMES[i], v);
      return fmi2Error;
    }
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
  inst_t* c = (inst_t*)comp;
  int k;
  if (!c) return fmi2Error;
  if (check_parameters(c) != fmi2OK) return fmi2Error;
  c->dirty = 1;
  update(c);
  k = face_left(c->r + VR_M);
  if (k >= 0) mark_escape(c, k, c->time); /* a start outside Ω escapes at t0 */
  c->mode = c->type == fmi2ModelExchange ? MODE_EVENT : MODE_STEP;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component comp) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  c->mode = MODE_TERMINATED;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component comp) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  memcpy(c->r, R_START, sizeof c->r);
  c->time = 0; c->escaped = 0; c->face = 0; c->dirty = 1; c->tol = DEFAULT_RTOL;
  c->mode = MODE_INSTANTIATED;
  return fmi2OK;
}

/* ---- getters and setters ----------------------------------------------------------- */
FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                   fmi2Real value[]) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  update(c);
  for (size_t i = 0; i < n; i++) {
    if (vr[i] >= NR) {
      logmsg(c, fmi2Error, "logStatusError", "unknown Real value reference %u", vr[i]);
      return fmi2Error;
    }
    value[i] = c->r[vr[i]];
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                      fmi2Integer value[]) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  for (size_t i = 0; i < n; i++) {
    if (vr[i] != VRI_FACE) return fmi2Error;
    value[i] = c->face;
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                      fmi2Boolean value[]) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  for (size_t i = 0; i < n; i++) {
    if (vr[i] != VRB_ESCAPED) return fmi2Error;
    value[i] = c->escaped;
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                     fmi2String value[]) {
  (void)comp; (void)vr; (void)value;
  return n == 0 ? fmi2OK : fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                   const fmi2Real value[]) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  for (size_t i = 0; i < n; i++) {
    if (!R_SETTABLE(vr[i])) {
      logmsg(c, fmi2Error, "logStatusError", "Real value reference %u cannot be set", vr[i]);
      return fmi2Error;
    }
    if (c->mode != MODE_INSTANTIATED && c->mode != MODE_INIT && vr[i] != VR_U) {
      logmsg(c, fmi2Error, "logStatusError",
             "Real value reference %u can only be set before initialization ends", vr[i]);
      return fmi2Error;
    }
    c->r[vr[i]] = value[i];
  }
  c->dirty = 1;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Integer value[]) {
  (void)comp; (void)vr; (void)value;
  return n == 0 ? fmi2OK : fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Boolean value[]) {
  (void)comp; (void)vr; (void)value;
  return n == 0 ? fmi2OK : fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                     const fmi2String value[]) {
  (void)comp; (void)vr; (void)value;
  return n == 0 ? fmi2OK : fmi2Error;
}

/* ---- FMU state and directional derivatives (not provided: capability flags false) -- */
FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* s) {
  (void)c; (void)s;
  return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
  (void)c; (void)s;
  return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* s) {
  (void)c; (void)s;
  return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t* n) {
  (void)c; (void)s; (void)n;
  return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[],
                                             size_t n) {
  (void)c; (void)s; (void)b; (void)n;
  return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                               fmi2FMUstate* s) {
  (void)c; (void)s; (void)b; (void)n;
  return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                                    const fmi2ValueReference vu[], size_t nu,
                                                    const fmi2ValueReference vk[], size_t nk,
                                                    const fmi2Real dvk[], fmi2Real dvu[]) {
  (void)c; (void)vu; (void)nu; (void)vk; (void)nk; (void)dvk; (void)dvu;
  return fmi2Error;
}

/* ---- Model Exchange ---------------------------------------------------------------- */
FMI2_EXPORT fmi2Status fmi2EnterEventMode(fmi2Component comp) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  c->mode = MODE_EVENT;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo* info) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  update(c);
  if (!c->escaped) {
    int k = face_left(c->r + VR_M);
    /* The solver stops at a root within its time tolerance, on either side of the face:
       a face whose margin is within EVENT_ZTOL of 0 and falling has been reached. */
    if (k < 0) {
      /* The margins are affine in x, so m(x + dx) - m(x) is their rate dm/dt. */
      double th[NTH], m1[NF], x1[NX], eps = eps_of(c);
      theta_of(c, th);
      for (int i = 0; i < NX; i++) x1[i] = c->r[VR_X + i] + c->r[VR_DX + i];
      call1(symhyd_fmu_margins, c, x1, th, &eps, m1);
      for (int j = 0; j < NF && k < 0; j++)
        if (fabs(c->r[VR_M + j]) <= EVENT_ZTOL && m1[j] < c->r[VR_M + j]) k = j;
    }
    if (k >= 0) mark_escape(c, k, c->time);
  }
  info->newDiscreteStatesNeeded = fmi2False;
  info->terminateSimulation = c->escaped ? fmi2True : fmi2False;
  info->nominalsOfContinuousStatesChanged = fmi2False;
  info->valuesOfContinuousStatesChanged = fmi2False;
  info->nextEventTimeDefined = fmi2False;
  info->nextEventTime = 0.0;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  c->mode = MODE_CONT;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp,
                                                   fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                                   fmi2Boolean* enterEventMode,
                                                   fmi2Boolean* terminateSimulation) {
  (void)comp; (void)noSetFMUStatePriorToCurrentPoint;
  *enterEventMode = fmi2False;
  *terminateSimulation = fmi2False;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  c->time = time;
  c->dirty = 1;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
  inst_t* c = (inst_t*)comp;
  if (!c || nx != NX) return fmi2Error;
  memcpy(c->r + VR_X, x, NX * sizeof(double));
  c->dirty = 1;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t nx) {
  inst_t* c = (inst_t*)comp;
  if (!c || nx != NX) return fmi2Error;
  update(c);
  memcpy(dx, c->r + VR_DX, NX * sizeof(double));
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real z[], size_t nz) {
  inst_t* c = (inst_t*)comp;
  if (!c || nz != NF) return fmi2Error;
  update(c);
  memcpy(z, c->r + VR_M, NF * sizeof(double));
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
  inst_t* c = (inst_t*)comp;
  if (!c || nx != NX) return fmi2Error;
  memcpy(x, c->r + VR_X, NX * sizeof(double));
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x[],
                                                         size_t nx) {
  inst_t* c = (inst_t*)comp;
  double th[NTH];
  if (!c || nx != NX) return fmi2Error;
  theta_of(c, th);
  call1(symhyd_fmu_xscale, c, th, 0, 0, x);
  return fmi2OK;
}

/* ---- Co-Simulation ----------------------------------------------------------------- */
FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                   size_t n, const fmi2Integer order[],
                                                   const fmi2Real value[]) {
  (void)c; (void)vr; (void)order; (void)value;
  return n == 0 ? fmi2OK : fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                    size_t n, const fmi2Integer order[],
                                                    fmi2Real value[]) {
  (void)c; (void)vr; (void)order; (void)value;
  return n == 0 ? fmi2OK : fmi2Error;
}

/* Zeros of u + a sin(w t + phi) in (t0, t0 + h), as normalized times (the valve flows
   switch branch with the sign of the spool displacement). */
static long breakpoints(const inst_t* c, double t0, double h, double* out, long cap) {
  double a = c->r[VR_AMP], u0 = c->r[VR_U], w = 2.0 * M_PI * c->r[VR_FREQ], ph = c->r[VR_PHASE];
  long n = 0;
  if (a == 0.0 || w <= 0.0 || fabs(u0) > fabs(a)) return 0;
  {
    double base[2];
    base[0] = asin(-u0 / a);
    base[1] = M_PI - base[0];
    double lo = w * t0 + ph, hi = w * (t0 + h) + ph;
    long k0 = (long)floor((lo - M_PI) / (2.0 * M_PI)) - 1;
    long k1 = (long)ceil((hi + M_PI) / (2.0 * M_PI)) + 1;
    for (long k = k0; k <= k1; k++)
      for (int j = 0; j < 2; j++) {
        double arg = base[j] + 2.0 * M_PI * k;
        double tau = ((arg - ph) / w - t0) / h;
        if (tau > 0.0 && tau < 1.0 && n < cap) out[n++] = tau;
      }
  }
  /* sort (few entries) */
  for (long i = 1; i < n; i++)
    for (long j = i; j > 0 && out[j - 1] > out[j]; j--) {
      double t = out[j]; out[j] = out[j - 1]; out[j - 1] = t;
    }
  return n;
}

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h,
                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
  inst_t* c = (inst_t*)comp;
  double th[NTH], xs[NX], p[NP_INT], z0[NX], tau_out[2] = {0.0, 1.0};
  double x_out[2 * NX], result[2 + NX], brk[MAX_BREAKS];
  long counts[8] = {0}, nb;
  int status;
  (void)noSetFMUStatePriorToCurrentPoint;
  if (!c) return fmi2Error;
  if (c->escaped) {
    logmsg(c, fmi2Error, "logStatusError",
           "the state left Omega at t = %.17g; the FMU cannot step further", c->r[VR_TE]);
    return fmi2Error;
  }
  if (!(h > 0)) return h == 0 ? fmi2OK : fmi2Error;
  theta_of(c, th);
  call1(symhyd_fmu_xscale, c, th, 0, 0, xs);
  for (int i = 0; i < NTH; i++) p[P_THETA + i] = th[i];
  for (int i = 0; i < NX; i++) {
    p[P_XSCALE + i] = xs[i];
    z0[i] = c->r[VR_X + i] / xs[i];
  }
  p[P_T0] = t;
  p[P_T] = h;
  p[P_EPS] = eps_of(c);
  p[P_FREEZE] = 1.0; /* stages beyond a face see zero, as in symhyd.simulate */
  p[P_SIG + 0] = c->r[VR_U];
  p[P_SIG + 1] = c->r[VR_AMP];
  p[P_SIG + 2] = 2.0 * M_PI * c->r[VR_FREQ];
  p[P_SIG + 3] = c->r[VR_PHASE];
  nb = breakpoints(c, t, h, brk, MAX_BREAKS);
  status = symhyd_ros_integrate(z0, p, 2, tau_out, nb, brk, c->tol, DEFAULT_ATOL, MAX_STEPS,
                                ESCAPE_RTOL, 0.0, x_out, result, counts);
  c->steps += counts[1];
  c->rhs_evals += counts[2];
  if (status == 0) {
    memcpy(c->r + VR_X, x_out + NX, NX * sizeof(double));
    c->time = t + h;
    c->dirty = 1;
    return fmi2OK;
  }
  if (status == 1) {
    double te = t + result[1] * h;
    memcpy(c->r + VR_X, result + 2, NX * sizeof(double));
    c->time = te;
    c->dirty = 1;
    mark_escape(c, (int)counts[6], te);
    return fmi2Discard;
  }
  logmsg(c, fmi2Error, "logStatusError",
         "the integrator failed (status %d) in the step from t = %.17g", status, t);
  return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
  (void)c;
  return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* v) {
  (void)c; (void)s; (void)v;
  return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s,
                                         fmi2Real* v) {
  inst_t* c = (inst_t*)comp;
  if (!c || s != fmi2LastSuccessfulTime) return fmi2Discard;
  *v = c->time;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Integer* v) {
  (void)c; (void)s; (void)v;
  return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s,
                                            fmi2Boolean* v) {
  inst_t* c = (inst_t*)comp;
  if (!c || s != fmi2Terminated) return fmi2Discard;
  *v = c->escaped ? fmi2True : fmi2False;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                           fmi2String* v) {
  (void)c; (void)s; (void)v;
  return fmi2Discard;
}
