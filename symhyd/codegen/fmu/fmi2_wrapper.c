/* FMI 2.0 wrapper of a symhyd model (Model Exchange and Co-Simulation).
 *
 * symhyd's own code: the FMI 2.0 types and function signatures below are written from
 * the standard's documented C API (FMI 2.0.x, section 2.1); no FMI sources are included.
 * The model and the escape from Omega live in fmu_core.c; this file maps the FMI 2.0
 * API onto it.
 *
 * Leaving Omega sets the outputs escaped = true, escape_face = 1 + face index and
 * escape_time, and the FMU terminates: fmi2NewDiscreteStates requests termination (ME);
 * fmi2DoStep stops at the escape and returns fmi2Discard with fmi2Terminated = true and
 * fmi2LastSuccessfulTime = the escape time (CS).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_core.h"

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

typedef struct {
  fmi2CallbackLogger logger;
  fmi2ComponentEnvironment env;
} api_t;

static void log_fmi2(inst_t* c, int status, const char* category, const char* message) {
  api_t* a = (api_t*)c->api;
  a->logger(a->env, c->name, (fmi2Status)status, category, "%s", message);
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
  api_t* a;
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
  a = (api_t*)calloc(1, sizeof(api_t));
  if (!c || !a) {
    free(c);
    free(a);
    return NULL;
  }
  a->logger = functions->logger;
  a->env = functions->componentEnvironment;
  c->api = a;
  c->log = log_fmi2;
  core_init(c, fmuType == fmi2ModelExchange ? CORE_ME : CORE_CS, instanceName, loggingOn);
  return c;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component comp) {
  inst_t* c = (inst_t*)comp;
  if (!c) return;
  free(c->api);
  free(c);
}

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
  return comp ? fmi2OK : fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  if (core_check_parameters(c) != CORE_OK) return fmi2Error;
  core_exit_initialization(c);
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component comp) { return comp ? fmi2OK : fmi2Error; }

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component comp) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  core_init(c, c->type, c->name, c->logging);
  return fmi2OK;
}

/* ---- getters and setters ----------------------------------------------------------- */
FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                   fmi2Real value[]) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  core_update_outputs(c);
  for (size_t i = 0; i < n; i++) {
    if (vr[i] >= NR) {
      core_log(c, CORE_ERROR, "logStatusError", "unknown Real value reference %u", vr[i]);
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
  core_update_outputs(c);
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
  core_update_outputs(c);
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
  for (size_t i = 0; i < n; i++)
    if (core_set_real(c, vr[i], value[i]) != CORE_OK) return fmi2Error;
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
FMI2_EXPORT fmi2Status fmi2EnterEventMode(fmi2Component comp) { return comp ? fmi2OK : fmi2Error; }

FMI2_EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo* info) {
  inst_t* c = (inst_t*)comp;
  if (!c) return fmi2Error;
  core_event_update(c);
  info->newDiscreteStatesNeeded = fmi2False;
  info->terminateSimulation = c->escaped ? fmi2True : fmi2False;
  info->nominalsOfContinuousStatesChanged = fmi2False;
  info->valuesOfContinuousStatesChanged = fmi2False;
  info->nextEventTimeDefined = fmi2False;
  info->nextEventTime = 0.0;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
  return comp ? fmi2OK : fmi2Error;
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
  core_update(c);
  memcpy(dx, c->r + VR_DX, NX * sizeof(double));
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real z[], size_t nz) {
  inst_t* c = (inst_t*)comp;
  if (!c || nz != NF) return fmi2Error;
  core_update(c);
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
  if (!c || nx != NX) return fmi2Error;
  core_nominals(c, x);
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

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h,
                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
  inst_t* c = (inst_t*)comp;
  double reached;
  (void)noSetFMUStatePriorToCurrentPoint;
  if (!c) return fmi2Error;
  /* CORE_DISCARD: stopped at the escape; fmi2Terminated and fmi2LastSuccessfulTime say so. */
  return (fmi2Status)core_do_step(c, t, h, &reached);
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
