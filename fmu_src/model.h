/* What an FMU's model gives the FMI wrappers (fmi3.c, fmi2.c), which are the same for vic's
 * two FMUs: the controller (controller.c) and the plant (plant/fmu_src/plant_fmu.c) each
 * define these functions over their own instance, passed as an opaque pointer. Statuses
 * and states are fmu_common.h's; each function that fails has logged why. */
#ifndef VIC_MODEL_H
#define VIC_MODEL_H

#include <stdbool.h>
#include <stddef.h>

#include "fmu_common.h"

extern const char MODEL_TOKEN[];  /* the instantiation token (FMI 3) and GUID (FMI 2) */
extern const char MODEL_NAME[];   /* for messages: "vic_controller", "vic_plant" */

/* resources: the FMU's resources folder (with a trailing separator), or NULL. */
void *model_new(const char *resources, Logger logger, void *env, bool logging_on);
void model_free(void *m);
void model_reset(void *m);
Log *model_log(void *m);

Machine model_machine(const void *m);
void model_set_machine(void *m, Machine machine);
/* ST_ERROR unless the instance is in one of the states in `allowed`. */
Status model_check(void *m, unsigned allowed, const char *function);
void model_set_start_time(void *m, double time);
double model_time(const void *m);  /* s, the last communication point */
Status model_exit_initialization(void *m);
Status model_step(void *m, double time, double step);

/* The variable of `type` that an FMI 3 value reference names: all its elements (*first = 0,
 * *count its count) or one (a scalar interface's reference); NULL if none. */
const VarInfo *model_variable3(void *m, unsigned vr, VarType type, unsigned *first,
                               unsigned *count);
/* The variable of `type` whose element an FMI 2 value reference is; NULL if none. */
const VarInfo *model_variable2(void *m, unsigned vr, VarType type, unsigned *first);

/* Elements first .. first + n - 1 of a variable; set checks the value and that the variable
 * may be set in this state, and changes nothing if not. */
Status model_get_real(void *m, const VarInfo *var, unsigned first, unsigned n, double *x);
Status model_set_real(void *m, const VarInfo *var, unsigned first, unsigned n, const double *x);
Status model_get_integer(void *m, const VarInfo *var, unsigned element, int *x);
Status model_set_integer(void *m, const VarInfo *var, unsigned element, int x);
Status model_get_boolean(void *m, const VarInfo *var, unsigned element, bool *x);
Status model_set_boolean(void *m, const VarInfo *var, unsigned element, bool x);
Status model_get_string(void *m, const VarInfo *var, const char **x);
Status model_set_string(void *m, const VarInfo *var, const char *x);

/* Directional derivatives: d unknown[e] / d known[j] at the current inputs, after
 * model_prepare_derivatives; ST_ERROR where not provided (logged). */
Status model_prepare_derivatives(void *m);
Status model_derivative(void *m, const VarInfo *unknown, unsigned e, const VarInfo *known,
                        unsigned j, double *d);

/* FMU states: a copy of the instance's values (allocated if *state is NULL), serialized
 * as a magic string followed by its bytes. */
Status model_get_state(void *m, void **state);
Status model_set_state(void *m, const void *state);
void model_free_state(void **state);
size_t model_state_size(void);
Status model_serialize(void *m, const void *state, unsigned char *out, size_t size);
Status model_deserialize(void *m, const unsigned char *in, size_t size, void **state);

#endif
