/* The FMI-version-independent core of a symhyd FMU (symhyd's own code).
 *
 * The instance holds every Real variable by value reference (r[]), evaluates the
 * generated model functions (model.c) and steps the compiled Rosenbrock integrator
 * (integrator.c). fmi2_wrapper.c and fmi3_wrapper.c put the FMI API on top.
 */
#ifndef SYMHYD_FMU_CORE_H
#define SYMHYD_FMU_CORE_H

#include "symhyd_fmu_config.h"

typedef long long int casadi_int;

/* Status codes: the same numbers in FMI 2.0 and 3.0 (OK, Warning, Discard, Error). */
enum { CORE_OK = 0, CORE_WARNING = 1, CORE_DISCARD = 2, CORE_ERROR = 3 };
enum { CORE_ME = 0, CORE_CS = 1 };

struct inst_s;
typedef void (*core_log_fn)(struct inst_s* c, int status, const char* category,
                            const char* message);

typedef struct inst_s {
  core_log_fn log;               /* set by the API layer */
  void* api;                     /* the API layer's callbacks and environment */
  char name[256];
  int type, logging, initialized;
  double time, tol;
  double r[NR];                  /* every Real variable, by value reference */
  int escaped, face;             /* face: 0 none, 1 + index into the faces */
  int dirty;                     /* derivatives, outputs and margins are stale */
  long steps, rhs_evals;
  casadi_int iw[SZ_IW + 1];
  double w[SZ_W + 1];
} inst_t;

void core_init(inst_t* c, int type, const char* name, int logging);
void core_log(inst_t* c, int status, const char* category, const char* fmt, ...);
void core_update(inst_t* c);
int core_check_parameters(inst_t* c);
void core_exit_initialization(inst_t* c);
void core_event_update(inst_t* c);
void core_update_outputs(inst_t* c);
int core_do_step(inst_t* c, double t, double h, double* t_reached);
void core_nominals(inst_t* c, double* out);
int core_set_real(inst_t* c, unsigned int vr, double value);

#endif
