/* The vic controller: variable impedance control of the WAM (docs/fmu.md).
 * Independent of FMI: fmi3.c and fmi2.c are thin wrappers around this (through
 * controller_model.c, the model interface of model.h). Each instance owns all
 * its state; there is no global mutable state. */
#ifndef VIC_CONTROLLER_H
#define VIC_CONTROLLER_H

#include <stdbool.h>
#include <stddef.h>

#include "fmu_common.h"
#include "schedule.h"  /* and generated/contract.h */

#define SCHEDULE_PATH_SIZE 1024

/* Everything that makes up the controller's state: values only, no pointers, so that a
 * copy is a serialized FMU state. */
typedef struct {
    double r[N_REAL];
    int i[N_INTEGER];
    bool b[N_BOOLEAN];
    char schedule[SCHEDULE_PATH_SIZE];
    double time;          /* s, communication time */
    double phase;         /* s, t_k of Eq. (14) */
    double phase_rate;    /* dt_k/dt of the last step (1 before the first, 0 when waiting) */
    double tau_prev[N_JOINTS];   /* the torque of the last step, for the rate limit */
    double last_step;     /* s, the last communication step (0 before the first) */
    double tank;          /* J, the energy tank (passivity 1; tank_initial until the first step) */
    double escape[3 * N_OBSTACLES];  /* the obstacles' escape directions (mode 2), see law.py */
    double arm_activation;  /* the whole-arm avoidance's largest activation (0 to 1), see law.py */
    double mouth[3];        /* m, the mouth's offset from the schedule's in use (filtered) */
    double mouth_rate[3];   /* m/s, its rate */
    Machine machine;
} Values;

typedef struct {
    Values v;
    Schedule *schedule;
    size_t schedule_hint;    /* the schedule's interval at the last sample (a cache: no state) */
    char resources[SCHEDULE_PATH_SIZE];
    Log log;
    bool outputs_valid;
    double kmin[2];          /* K_min of the schedule's K_P, position and orientation */
    double error[N_TWIST];   /* pose error of the last output evaluation */
    double valve;            /* the share of K_P - K_min in use at the last evaluation */
    double damper_power;     /* W, dissipated by the task damper at the last evaluation */
    double escape[3 * N_OBSTACLES];  /* the escape directions of the last evaluation */
    double dtau[N_JOINTS * 2 * N_JOINTS];  /* d tau / d (q, dq), see controller_torque_jacobian */
    bool clamped[N_JOINTS];
    double jacobian[N_TWIST * N_JOINTS];  /* J at the last evaluation (column-major; modes 1-2) */
    double arm_push[N_JOINTS];  /* N m, the arm's pushes summed at the last evaluation */
    bool arm_active;            /* whether any push was computed then (avoid_arm, an obstacle) */
    double arm_activation;      /* the pushes' largest activation then (0 without a push) */
} Controller;

/* resources: the FMU's resources folder (with a trailing separator), or NULL. */
Controller *controller_new(const char *resources, Logger logger, void *env, bool logging_on);
void controller_free(Controller *c);
void controller_reset(Controller *c);

void controller_log(const Controller *c, Status status, const char *format, ...);

/* Strict state machine: ST_ERROR (and a logged message) unless the instance is in one of the
 * states in `allowed` (a mask of Machine values). */
Status controller_check(Controller *c, unsigned allowed, const char *function);

/* Load the schedule (parameter `schedule`, else resources/schedule.vics) unless loaded. */
Status controller_load_schedule(Controller *c);
Status controller_exit_initialization(Controller *c);
Status controller_outputs(Controller *c);              /* evaluates outputs if inputs changed */
Status controller_step(Controller *c, double time, double step);
/* Fills dtau = d tau / d (q, dq) (N_JOINTS x 2 N_JOINTS, column-major) at the current inputs; zero rows for
 * joints whose torque a limit clamped. */
Status controller_torque_jacobian(Controller *c);

/* The variable an FMI 3 value reference names: all its elements (first 0, count its count),
 * or one (the scalar interface: SCALAR_BASE_<TYPE> + offset); NULL if none. */
const VarInfo *controller_variable_fmi3(unsigned vr, unsigned *first, unsigned *count);
/* Check a value before it is set: finite, and the variable settable in this state. */
Status controller_check_set(Controller *c, const VarInfo *var);
Status controller_set_real(Controller *c, const VarInfo *var, size_t first, const double *x,
                           size_t n);
/* Set element `element` of an Int32 variable, within its range (min, max). */
Status controller_set_integer(Controller *c, const VarInfo *var, size_t element, int value);
Status controller_set_schedule(Controller *c, const char *path);
/* Copy the values of `var` from element `first` on into x (n elements); outputs are
 * evaluated first. */
Status controller_get_real(Controller *c, const VarInfo *var, size_t first, double *x, size_t n);

/* FMU state: a Values copy (allocated if *state is NULL), serialized as "vicstate" followed
 * by its bytes. */
#define STATE_MAGIC "vicstate"
Status controller_get_state(Controller *c, void **state);
Status controller_set_state(Controller *c, const void *state);
void controller_free_state(void **state);
size_t controller_state_size(void);
Status controller_serialize_state(Controller *c, const void *state, unsigned char *out,
                                  size_t size);
Status controller_deserialize_state(Controller *c, const unsigned char *in, size_t size,
                                    void **state);

/* d tau[i] / d known, for the offsets of tau and of q or dq in the real array. */
Status controller_torque_derivative(Controller *c, size_t tau_index, size_t known_offset,
                                    double *out);

#endif
