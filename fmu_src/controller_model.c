/* The controller as the FMI wrappers' model (model.h): each function over controller.c's. */
#include "model.h"

#include "controller.h"

const char MODEL_TOKEN[] = VIC_TOKEN;
const char MODEL_NAME[] = "vic_controller";

void *model_new(const char *resources, Logger logger, void *env, bool logging_on) {
    return controller_new(resources, logger, env, logging_on);
}

void model_free(void *m) { controller_free(m); }
void model_reset(void *m) { controller_reset(m); }
Log *model_log(void *m) { return &((Controller *)m)->log; }
Machine model_machine(const void *m) { return ((const Controller *)m)->v.machine; }
void model_set_machine(void *m, Machine machine) { ((Controller *)m)->v.machine = machine; }

Status model_check(void *m, unsigned allowed, const char *function) {
    return controller_check(m, allowed, function);
}

void model_set_start_time(void *m, double time) { ((Controller *)m)->v.time = time; }
double model_time(const void *m) { return ((const Controller *)m)->v.time; }
Status model_exit_initialization(void *m) { return controller_exit_initialization(m); }
Status model_step(void *m, double time, double step) { return controller_step(m, time, step); }

const VarInfo *model_variable3(void *m, unsigned vr, VarType type, unsigned *first,
                               unsigned *count) {
    (void)m;
    const VarInfo *var = controller_variable_fmi3(vr, first, count);
    return var && var->type == type ? var : NULL;
}

const VarInfo *model_variable2(void *m, unsigned vr, VarType type, unsigned *first) {
    (void)m;
    for (size_t k = 0; k < N_VARIABLES; k++) {
        const VarInfo *var = &VARIABLES[k];
        if (var->type == type && vr >= var->offset && vr < var->offset + var->count) {
            *first = vr - var->offset;
            return var;
        }
    }
    return NULL;
}

Status model_get_real(void *m, const VarInfo *var, unsigned first, unsigned n, double *x) {
    return controller_get_real(m, var, first, x, n);
}

Status model_set_real(void *m, const VarInfo *var, unsigned first, unsigned n, const double *x) {
    Status status = controller_check_set(m, var);
    return status != ST_OK ? status : controller_set_real(m, var, first, x, n);
}

Status model_get_integer(void *m, const VarInfo *var, unsigned element, int *x) {
    *x = ((Controller *)m)->v.i[var->offset + element];
    return ST_OK;
}

Status model_set_integer(void *m, const VarInfo *var, unsigned element, int x) {
    Status status = controller_check_set(m, var);
    return status != ST_OK ? status : controller_set_integer(m, var, element, x);
}

Status model_get_boolean(void *m, const VarInfo *var, unsigned element, bool *x) {
    Controller *c = m;
    if (var->causality == C_OUTPUT && c->v.machine != M_INSTANTIATED &&
        controller_outputs(c) != ST_OK)
        return ST_ERROR;
    *x = c->v.b[var->offset + element];
    return ST_OK;
}

Status model_set_boolean(void *m, const VarInfo *var, unsigned element, bool x) {
    Controller *c = m;
    Status status = controller_check_set(c, var);
    if (status != ST_OK) return status;
    c->v.b[var->offset + element] = x;
    c->outputs_valid = false;
    return ST_OK;
}

Status model_get_string(void *m, const VarInfo *var, const char **x) {
    (void)var;  /* the one String: the schedule's path */
    *x = ((Controller *)m)->v.schedule;
    return ST_OK;
}

Status model_set_string(void *m, const VarInfo *var, const char *x) {
    Status status = controller_check_set(m, var);
    return status != ST_OK ? status : controller_set_schedule(m, x);
}

Status model_prepare_derivatives(void *m) { return controller_torque_jacobian(m); }

Status model_derivative(void *m, const VarInfo *unknown, unsigned e, const VarInfo *known,
                        unsigned j, double *d) {
    if (unknown->offset != R_TAU) {
        controller_log(m, ST_ERROR, "directional derivatives are provided of tau only");
        return ST_ERROR;
    }
    return controller_torque_derivative(m, e, known->offset + j, d);
}

Status model_get_state(void *m, void **state) { return controller_get_state(m, state); }
Status model_set_state(void *m, const void *state) { return controller_set_state(m, state); }
void model_free_state(void **state) { controller_free_state(state); }
size_t model_state_size(void) { return controller_state_size(); }

Status model_serialize(void *m, const void *state, unsigned char *out, size_t size) {
    return controller_serialize_state(m, state, out, size);
}

Status model_deserialize(void *m, const unsigned char *in, size_t size, void **state) {
    return controller_deserialize_state(m, in, size, state);
}
