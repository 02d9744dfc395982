/* FMI 3.0 wrapper of a symhyd model (Model Exchange and Co-Simulation).
 *
 * symhyd's own code: the FMI 3.0 types and function signatures below are written from
 * the standard's documented C API (FMI 3.0, section 2.2); no FMI sources are included.
 * The model and the escape from Omega live in fmu_core.c; this file maps the FMI 3.0
 * API onto it. Scheduled Execution, clocks, configuration mode, FMU states and
 * directional derivatives are not provided (the capability flags say so): those
 * functions exist, as the standard requires, and return fmi3Error.
 *
 * Leaving Omega sets escaped = true, escape_face = 1 + face index and escape_time, and
 * the FMU requests termination: fmi3UpdateDiscreteStates (ME), or fmi3DoStep (CS), which
 * stops at the escape with terminateSimulation = true and lastSuccessfulTime = the
 * escape time (earlyReturn = true where the importer allowed early return).
 */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_core.h"

#if defined(_WIN32)
#define FMI3_EXPORT __declspec(dllexport)
#else
#define FMI3_EXPORT __attribute__((visibility("default")))
#endif

/* ---- FMI 3.0 types (standard, section 2.2.2 - 2.2.4) ------------------------------ */
typedef void* fmi3Instance;
typedef void* fmi3InstanceEnvironment;
typedef void* fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef float fmi3Float32;
typedef double fmi3Float64;
typedef int8_t fmi3Int8;
typedef uint8_t fmi3UInt8;
typedef int16_t fmi3Int16;
typedef uint16_t fmi3UInt16;
typedef int32_t fmi3Int32;
typedef uint32_t fmi3UInt32;
typedef int64_t fmi3Int64;
typedef uint64_t fmi3UInt64;
typedef bool fmi3Boolean;
typedef char fmi3Char;
typedef const fmi3Char* fmi3String;
typedef uint8_t fmi3Byte;
typedef const fmi3Byte* fmi3Binary;
typedef bool fmi3Clock;

typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef enum {
  fmi3IntervalNotYetKnown,
  fmi3IntervalUnchanged,
  fmi3IntervalChanged
} fmi3IntervalQualifier;
typedef enum {
  fmi3Independent,
  fmi3Constant,
  fmi3Fixed,
  fmi3Tunable,
  fmi3Discrete,
  fmi3Dependent
} fmi3DependencyKind;

typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String,
                                       fmi3String);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, fmi3Float64, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean*, fmi3Float64*);
typedef void (*fmi3ClockUpdateCallback)(fmi3InstanceEnvironment);
typedef void (*fmi3LockPreemptionCallback)(void);
typedef void (*fmi3UnlockPreemptionCallback)(void);

typedef struct {
  fmi3LogMessageCallback logMessage;
  fmi3InstanceEnvironment env;
  bool early_return_allowed;
} api_t;

static void log_fmi3(inst_t* c, int status, const char* category, const char* message) {
  api_t* a = (api_t*)c->api;
  if (a->logMessage) a->logMessage(a->env, (fmi3Status)status, category, message);
}

static inst_t* instantiate(fmi3String name, fmi3String token, int type, bool loggingOn,
                           fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage) {
  inst_t* c;
  api_t* a;
  if (!token || strcmp(token, FMU_GUID) != 0) {
    if (logMessage) logMessage(env, fmi3Error, "logStatusError", "wrong instantiation token");
    return NULL;
  }
  if ((type == CORE_ME && !HAS_ME) || (type == CORE_CS && !HAS_CS)) {
    if (logMessage)
      logMessage(env, fmi3Error, "logStatusError", "this FMU does not provide that interface");
    return NULL;
  }
  c = (inst_t*)calloc(1, sizeof(inst_t));
  a = (api_t*)calloc(1, sizeof(api_t));
  if (!c || !a) {
    free(c);
    free(a);
    return NULL;
  }
  a->logMessage = logMessage;
  a->env = env;
  c->api = a;
  c->log = log_fmi3;
  core_init(c, type, name, loggingOn);
  return c;
}

/* ---- inquire version, logging, instantiation --------------------------------------- */
FMI3_EXPORT const char* fmi3GetVersion(void) { return "3.0"; }

FMI3_EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance inst, fmi3Boolean loggingOn,
                                           size_t nCategories, const fmi3String categories[]) {
  (void)nCategories; (void)categories;
  if (!inst) return fmi3Error;
  ((inst_t*)inst)->logging = loggingOn;
  return fmi3OK;
}

FMI3_EXPORT fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                                      fmi3String instantiationToken,
                                                      fmi3String resourcePath, fmi3Boolean visible,
                                                      fmi3Boolean loggingOn,
                                                      fmi3InstanceEnvironment instanceEnvironment,
                                                      fmi3LogMessageCallback logMessage) {
  (void)resourcePath; (void)visible;
  return instantiate(instanceName, instantiationToken, CORE_ME, loggingOn, instanceEnvironment,
                     logMessage);
}

FMI3_EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
  inst_t* c;
  (void)resourcePath; (void)visible; (void)eventModeUsed; (void)requiredIntermediateVariables;
  (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
  c = instantiate(instanceName, instantiationToken, CORE_CS, loggingOn, instanceEnvironment,
                  logMessage);
  if (c) ((api_t*)c->api)->early_return_allowed = earlyReturnAllowed;
  return c;
}

FMI3_EXPORT fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
  (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
  (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
  if (logMessage)
    logMessage(instanceEnvironment, fmi3Error, "logStatusError",
               "Scheduled Execution is not provided by this FMU");
  return NULL;
}

FMI3_EXPORT void fmi3FreeInstance(fmi3Instance inst) {
  inst_t* c = (inst_t*)inst;
  if (!c) return;
  free(c->api);
  free(c);
}

/* ---- initialization, termination, reset -------------------------------------------- */
FMI3_EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance inst, fmi3Boolean toleranceDefined,
                                                   fmi3Float64 tolerance, fmi3Float64 startTime,
                                                   fmi3Boolean stopTimeDefined,
                                                   fmi3Float64 stopTime) {
  inst_t* c = (inst_t*)inst;
  (void)stopTimeDefined; (void)stopTime;
  if (!c) return fmi3Error;
  if (toleranceDefined && tolerance > 0) c->tol = tolerance;
  c->time = startTime;
  c->dirty = 1;
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance inst) {
  inst_t* c = (inst_t*)inst;
  if (!c) return fmi3Error;
  if (core_check_parameters(c) != CORE_OK) return fmi3Error;
  core_exit_initialization(c);
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3EnterEventMode(fmi3Instance inst) { return inst ? fmi3OK : fmi3Error; }
FMI3_EXPORT fmi3Status fmi3Terminate(fmi3Instance inst) { return inst ? fmi3OK : fmi3Error; }

FMI3_EXPORT fmi3Status fmi3Reset(fmi3Instance inst) {
  inst_t* c = (inst_t*)inst;
  if (!c) return fmi3Error;
  core_init(c, c->type, c->name, c->logging);
  return fmi3OK;
}

/* ---- getters and setters ----------------------------------------------------------- */
FMI3_EXPORT fmi3Status fmi3GetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                      fmi3Float64 values[], size_t nValues) {
  inst_t* c = (inst_t*)inst;
  if (!c || nValues < nvr) return fmi3Error;
  core_update_outputs(c);
  for (size_t i = 0; i < nvr; i++) {
    if (vr[i] == VR_TIME) {
      values[i] = c->time;
    } else if (vr[i] < NR) {
      values[i] = c->r[vr[i]];
    } else {
      core_log(c, CORE_ERROR, "logStatusError", "unknown Float64 value reference %u", vr[i]);
      return fmi3Error;
    }
  }
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3SetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                      const fmi3Float64 values[], size_t nValues) {
  inst_t* c = (inst_t*)inst;
  if (!c || nValues < nvr) return fmi3Error;
  for (size_t i = 0; i < nvr; i++)
    if (core_set_real(c, vr[i], values[i]) != CORE_OK) return fmi3Error;
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3GetInt32(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                    fmi3Int32 values[], size_t nValues) {
  inst_t* c = (inst_t*)inst;
  if (!c || nValues < nvr) return fmi3Error;
  core_update_outputs(c);
  for (size_t i = 0; i < nvr; i++) {
    if (vr[i] != VRI_FACE) return fmi3Error;
    values[i] = c->face;
  }
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3GetBoolean(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                      fmi3Boolean values[], size_t nValues) {
  inst_t* c = (inst_t*)inst;
  if (!c || nValues < nvr) return fmi3Error;
  core_update_outputs(c);
  for (size_t i = 0; i < nvr; i++) {
    if (vr[i] != VRB_ESCAPED) return fmi3Error;
    values[i] = c->escaped != 0;
  }
  return fmi3OK;
}

/* Types this FMU has no variables of (and the setters of its outputs): only empty calls
   succeed. */
#define NO_VARIABLES_GET(T, NAME)                                                          \
  FMI3_EXPORT fmi3Status fmi3Get##NAME(fmi3Instance inst, const fmi3ValueReference vr[],  \
                                       size_t nvr, T values[], size_t nValues) {           \
    (void)inst; (void)vr; (void)values; (void)nValues;                                     \
    return nvr == 0 ? fmi3OK : fmi3Error;                                                  \
  }
#define NO_VARIABLES_SET(T, NAME)                                                          \
  FMI3_EXPORT fmi3Status fmi3Set##NAME(fmi3Instance inst, const fmi3ValueReference vr[],  \
                                       size_t nvr, const T values[], size_t nValues) {     \
    (void)inst; (void)vr; (void)values; (void)nValues;                                     \
    return nvr == 0 ? fmi3OK : fmi3Error;                                                  \
  }
#define NO_VARIABLES(T, NAME) NO_VARIABLES_GET(T, NAME) NO_VARIABLES_SET(T, NAME)

NO_VARIABLES(fmi3Float32, Float32)
NO_VARIABLES(fmi3Int8, Int8)
NO_VARIABLES(fmi3UInt8, UInt8)
NO_VARIABLES(fmi3Int16, Int16)
NO_VARIABLES(fmi3UInt16, UInt16)
NO_VARIABLES(fmi3UInt32, UInt32)
NO_VARIABLES(fmi3Int64, Int64)
NO_VARIABLES(fmi3UInt64, UInt64)
NO_VARIABLES(fmi3String, String)
NO_VARIABLES_SET(fmi3Int32, Int32)
NO_VARIABLES_SET(fmi3Boolean, Boolean)

FMI3_EXPORT fmi3Status fmi3GetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                     size_t valueSizes[], fmi3Binary values[], size_t nValues) {
  (void)inst; (void)vr; (void)valueSizes; (void)values; (void)nValues;
  return nvr == 0 ? fmi3OK : fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3SetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                     const size_t valueSizes[], const fmi3Binary values[],
                                     size_t nValues) {
  (void)inst; (void)vr; (void)valueSizes; (void)values; (void)nValues;
  return nvr == 0 ? fmi3OK : fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3GetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                    fmi3Clock values[]) {
  (void)inst; (void)vr; (void)values;
  return nvr == 0 ? fmi3OK : fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3SetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Clock values[]) {
  (void)inst; (void)vr; (void)values;
  return nvr == 0 ? fmi3OK : fmi3Error;
}

/* ---- not provided (capability flags false): return fmi3Error ------------------------ */
FMI3_EXPORT fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance inst,
                                                           fmi3ValueReference vr, size_t* n) {
  (void)inst; (void)vr; (void)n;
  return fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3GetVariableDependencies(fmi3Instance inst, fmi3ValueReference dependent,
                                                   size_t elementIndicesOfDependent[],
                                                   fmi3ValueReference independents[],
                                                   size_t elementIndicesOfIndependents[],
                                                   fmi3DependencyKind dependencyKinds[],
                                                   size_t nDependencies) {
  (void)inst; (void)dependent; (void)elementIndicesOfDependent; (void)independents;
  (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
  return fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3GetFMUState(fmi3Instance inst, fmi3FMUState* s) {
  (void)inst; (void)s;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3SetFMUState(fmi3Instance inst, fmi3FMUState s) {
  (void)inst; (void)s;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance inst, fmi3FMUState* s) {
  (void)inst; (void)s;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance inst, fmi3FMUState s, size_t* n) {
  (void)inst; (void)s; (void)n;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance inst, fmi3FMUState s, fmi3Byte b[],
                                             size_t n) {
  (void)inst; (void)s; (void)b; (void)n;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance inst, const fmi3Byte b[], size_t n,
                                               fmi3FMUState* s) {
  (void)inst; (void)b; (void)n; (void)s;
  return fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3GetDirectionalDerivative(
    fmi3Instance inst, const fmi3ValueReference unknowns[], size_t nUnknowns,
    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
    fmi3Float64 sensitivity[], size_t nSensitivity) {
  (void)inst; (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed;
  (void)nSeed; (void)sensitivity; (void)nSensitivity;
  return fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3GetAdjointDerivative(
    fmi3Instance inst, const fmi3ValueReference unknowns[], size_t nUnknowns,
    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
    fmi3Float64 sensitivity[], size_t nSensitivity) {
  (void)inst; (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed;
  (void)nSeed; (void)sensitivity; (void)nSensitivity;
  return fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3EnterConfigurationMode(fmi3Instance inst) {
  (void)inst;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3ExitConfigurationMode(fmi3Instance inst) {
  (void)inst;
  return fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3GetIntervalDecimal(fmi3Instance inst, const fmi3ValueReference vr[],
                                              size_t nvr, fmi3Float64 intervals[],
                                              fmi3IntervalQualifier qualifiers[]) {
  (void)inst; (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3GetIntervalFraction(fmi3Instance inst, const fmi3ValueReference vr[],
                                               size_t nvr, fmi3UInt64 counters[],
                                               fmi3UInt64 resolutions[],
                                               fmi3IntervalQualifier qualifiers[]) {
  (void)inst; (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3GetShiftDecimal(fmi3Instance inst, const fmi3ValueReference vr[],
                                           size_t nvr, fmi3Float64 shifts[]) {
  (void)inst; (void)vr; (void)nvr; (void)shifts;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3GetShiftFraction(fmi3Instance inst, const fmi3ValueReference vr[],
                                            size_t nvr, fmi3UInt64 counters[],
                                            fmi3UInt64 resolutions[]) {
  (void)inst; (void)vr; (void)nvr; (void)counters; (void)resolutions;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3SetIntervalDecimal(fmi3Instance inst, const fmi3ValueReference vr[],
                                              size_t nvr, const fmi3Float64 intervals[]) {
  (void)inst; (void)vr; (void)nvr; (void)intervals;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3SetIntervalFraction(fmi3Instance inst, const fmi3ValueReference vr[],
                                               size_t nvr, const fmi3UInt64 counters[],
                                               const fmi3UInt64 resolutions[]) {
  (void)inst; (void)vr; (void)nvr; (void)counters; (void)resolutions;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3SetShiftDecimal(fmi3Instance inst, const fmi3ValueReference vr[],
                                           size_t nvr, const fmi3Float64 shifts[]) {
  (void)inst; (void)vr; (void)nvr; (void)shifts;
  return fmi3Error;
}
FMI3_EXPORT fmi3Status fmi3SetShiftFraction(fmi3Instance inst, const fmi3ValueReference vr[],
                                            size_t nvr, const fmi3UInt64 counters[],
                                            const fmi3UInt64 resolutions[]) {
  (void)inst; (void)vr; (void)nvr; (void)counters; (void)resolutions;
  return fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance inst) {
  return inst ? fmi3OK : fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3UpdateDiscreteStates(fmi3Instance inst,
                                                fmi3Boolean* discreteStatesNeedUpdate,
                                                fmi3Boolean* terminateSimulation,
                                                fmi3Boolean* nominalsOfContinuousStatesChanged,
                                                fmi3Boolean* valuesOfContinuousStatesChanged,
                                                fmi3Boolean* nextEventTimeDefined,
                                                fmi3Float64* nextEventTime) {
  inst_t* c = (inst_t*)inst;
  if (!c) return fmi3Error;
  core_event_update(c);
  *discreteStatesNeedUpdate = false;
  *terminateSimulation = c->escaped != 0;
  *nominalsOfContinuousStatesChanged = false;
  *valuesOfContinuousStatesChanged = false;
  *nextEventTimeDefined = false;
  *nextEventTime = 0.0;
  return fmi3OK;
}

/* ---- Model Exchange ---------------------------------------------------------------- */
FMI3_EXPORT fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance inst) {
  return inst ? fmi3OK : fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3CompletedIntegratorStep(fmi3Instance inst,
                                                   fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                                   fmi3Boolean* enterEventMode,
                                                   fmi3Boolean* terminateSimulation) {
  (void)inst; (void)noSetFMUStatePriorToCurrentPoint;
  *enterEventMode = false;
  *terminateSimulation = false;
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3SetTime(fmi3Instance inst, fmi3Float64 time) {
  inst_t* c = (inst_t*)inst;
  if (!c) return fmi3Error;
  c->time = time;
  c->dirty = 1;
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3SetContinuousStates(fmi3Instance inst, const fmi3Float64 x[],
                                               size_t nx) {
  inst_t* c = (inst_t*)inst;
  if (!c || nx != NX) return fmi3Error;
  memcpy(c->r + VR_X, x, NX * sizeof(double));
  c->dirty = 1;
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance inst, fmi3Float64 dx[],
                                                         size_t nx) {
  inst_t* c = (inst_t*)inst;
  if (!c || nx != NX) return fmi3Error;
  core_update(c);
  memcpy(dx, c->r + VR_DX, NX * sizeof(double));
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3GetEventIndicators(fmi3Instance inst, fmi3Float64 z[], size_t nz) {
  inst_t* c = (inst_t*)inst;
  if (!c || nz != NF) return fmi3Error;
  core_update(c);
  memcpy(z, c->r + VR_M, NF * sizeof(double));
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3GetContinuousStates(fmi3Instance inst, fmi3Float64 x[], size_t nx) {
  inst_t* c = (inst_t*)inst;
  if (!c || nx != NX) return fmi3Error;
  memcpy(x, c->r + VR_X, NX * sizeof(double));
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance inst, fmi3Float64 x[],
                                                         size_t nx) {
  inst_t* c = (inst_t*)inst;
  if (!c || nx != NX) return fmi3Error;
  core_nominals(c, x);
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance inst, size_t* n) {
  if (!inst) return fmi3Error;
  *n = NF;
  return fmi3OK;
}

FMI3_EXPORT fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance inst, size_t* n) {
  if (!inst) return fmi3Error;
  *n = NX;
  return fmi3OK;
}

/* ---- Co-Simulation ----------------------------------------------------------------- */
FMI3_EXPORT fmi3Status fmi3EnterStepMode(fmi3Instance inst) { return inst ? fmi3OK : fmi3Error; }

FMI3_EXPORT fmi3Status fmi3GetOutputDerivatives(fmi3Instance inst, const fmi3ValueReference vr[],
                                                size_t nvr, const fmi3Int32 orders[],
                                                fmi3Float64 values[], size_t nValues) {
  (void)inst; (void)vr; (void)orders; (void)values; (void)nValues;
  return nvr == 0 ? fmi3OK : fmi3Error;
}

FMI3_EXPORT fmi3Status fmi3DoStep(fmi3Instance inst, fmi3Float64 currentCommunicationPoint,
                                  fmi3Float64 communicationStepSize,
                                  fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                  fmi3Boolean* eventHandlingNeeded,
                                  fmi3Boolean* terminateSimulation, fmi3Boolean* earlyReturn,
                                  fmi3Float64* lastSuccessfulTime) {
  inst_t* c = (inst_t*)inst;
  double reached;
  int st;
  (void)noSetFMUStatePriorToCurrentPoint;
  if (!c) return fmi3Error;
  st = core_do_step(c, currentCommunicationPoint, communicationStepSize, &reached);
  *eventHandlingNeeded = false;
  *terminateSimulation = st == CORE_DISCARD;
  *earlyReturn = st == CORE_DISCARD && ((api_t*)c->api)->early_return_allowed;
  *lastSuccessfulTime = reached;
  /* Stopping at the escape is a success: the step ended there, and termination is asked. */
  return st == CORE_DISCARD ? fmi3OK : (fmi3Status)st;
}

FMI3_EXPORT fmi3Status fmi3ActivateModelPartition(fmi3Instance inst,
                                                  fmi3ValueReference clockReference,
                                                  fmi3Float64 activationTime) {
  (void)inst; (void)clockReference; (void)activationTime;
  return fmi3Error;
}
