/* The plant FMU's instance (plant_fmu.h). */
#include "plant_fmu.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void set_starts(PlantValues *v) {
    memset(v, 0, sizeof *v);
    memcpy(v->r, START_R, sizeof v->r);
    v->machine = M_INSTANTIATED;
    plant_start(&v->plant, &v->r[R_Q0]);
}

PlantFmu *plant_fmu_new(Logger logger, void *env, bool logging_on) {
    PlantFmu *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->log = log_new(logger, env, logging_on);
    set_starts(&p->v);
    return p;
}

void plant_fmu_free(PlantFmu *p) { free(p); }

void plant_fmu_reset(PlantFmu *p) { set_starts(&p->v); }

void plant_fmu_log(const PlantFmu *p, Status status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    log_vmessage(&p->log, status, format, args);
    va_end(args);
}

Status plant_fmu_check(PlantFmu *p, unsigned allowed, const char *function) {
    if (p->v.machine & allowed) return ST_OK;
    plant_fmu_log(p, ST_ERROR, "%s is not allowed in this state", function);
    return ST_ERROR;
}

const VarInfo *plant_fmu_variable2(PlantFmu *p, unsigned vr, unsigned *first) {
    for (unsigned k = 0; k < PLANT_N_VARIABLES; k++) {
        const VarInfo *var = &VARIABLES[k];
        if (vr >= var->offset && vr < var->offset + var->count) {
            *first = vr - var->offset;
            return var;
        }
    }
    plant_fmu_log(p, ST_ERROR, "value reference %u is not a variable of this FMU", vr);
    return NULL;
}

const VarInfo *plant_fmu_variable3(PlantFmu *p, unsigned vr, unsigned *first, unsigned *count) {
    if (vr >= 1 && vr <= PLANT_N_VARIABLES) {
        *first = 0;
        *count = VARIABLES[vr - 1].count;
        return &VARIABLES[vr - 1];
    }
    if (vr >= PLANT_SCALAR_BASE && vr - PLANT_SCALAR_BASE < PLANT_N_REAL) {
        *count = 1;
        return plant_fmu_variable2(p, vr - PLANT_SCALAR_BASE, first);
    }
    plant_fmu_log(p, ST_ERROR, "value reference %u is not a variable of this FMU", vr);
    return NULL;
}

/* The parameters and inputs as set, into the plant; before initialization ends, the plant
 * at rest at q0 too. */
static void sync(PlantValues *v) {
    Plant *plant = &v->plant;
    if (v->machine & (M_INSTANTIATED | M_INIT)) {
        memcpy(plant->q, &v->r[R_Q0], sizeof plant->q);
        memset(plant->dq, 0, sizeof plant->dq);
        plant->time = v->start_time;
    }
    memcpy(plant->damping, &v->r[R_DAMPING], sizeof plant->damping);
    memcpy(plant->gravity, &v->r[R_GRAVITY], sizeof plant->gravity);
    plant->internal_step = v->r[R_INTERNAL_STEP];
    plant->stop_stiffness = v->r[R_STOP_STIFFNESS];
    plant->stop_damping = v->r[R_STOP_DAMPING];
    memcpy(plant->tau, &v->r[R_TAU], sizeof plant->tau);
    memcpy(plant->wrench, &v->r[R_FORCE], 3 * sizeof(double));
    memcpy(plant->wrench + 3, &v->r[R_MOMENT], 3 * sizeof(double));
}

Status plant_fmu_get(PlantFmu *p, const VarInfo *var, unsigned first, unsigned n, double *x) {
    if (var->causality != C_OUTPUT) {
        memcpy(x, &p->v.r[var->offset + first], n * sizeof *x);
        return ST_OK;
    }
    sync(&p->v);
    const Plant *plant = &p->v.plant;
    double out[PLANT_N_REAL];
    memcpy(&out[R_Q], plant->q, sizeof plant->q);
    memcpy(&out[R_DQ], plant->dq, sizeof plant->dq);
    plant_tcp_pose(plant, &out[R_TCP_POSITION], &out[R_TCP_QUATERNION]);
    memcpy(x, &out[var->offset + first], n * sizeof *x);
    return ST_OK;
}

Status plant_fmu_set(PlantFmu *p, const VarInfo *var, unsigned first, unsigned n,
                     const double *x) {
    if (var->causality == C_OUTPUT) {
        plant_fmu_log(p, ST_ERROR, "%s is an output and cannot be set", var->name);
        return ST_ERROR;
    }
    if (var->causality == C_PARAMETER && !(p->v.machine & (M_INSTANTIATED | M_INIT))) {
        plant_fmu_log(p, ST_ERROR, "parameter %s can only be set before initialization ends",
                      var->name);
        return ST_ERROR;
    }
    for (unsigned k = 0; k < n; k++) {
        if (!isfinite(x[k]) || x[k] < var->min) {
            plant_fmu_log(p, ST_ERROR, "%s[%u] = %g: expected a finite value >= %g", var->name,
                          first + k + 1, x[k], var->min);
            return ST_ERROR;
        }
    }
    memcpy(&p->v.r[var->offset + first], x, n * sizeof *x);
    return ST_OK;
}

void plant_fmu_start_time(PlantFmu *p, double time) { p->v.start_time = time; }

Status plant_fmu_exit_initialization(PlantFmu *p) {
    sync(&p->v);  /* at rest at q0 at the start time */
    p->v.machine = M_STEP;
    return ST_OK;
}

double plant_fmu_time(const PlantFmu *p) {
    return p->v.machine & (M_INSTANTIATED | M_INIT) ? p->v.start_time : p->v.plant.time;
}

Status plant_fmu_step(PlantFmu *p, double time, double h) {
    double now = p->v.plant.time;
    if (fabs(time - now) > 1e-9 * fmax(1.0, fabs(time))) {
        plant_fmu_log(p, ST_ERROR, "doStep at t = %.17g s, but the FMU is at t = %.17g s", time,
                      now);
        return ST_ERROR;
    }
    sync(&p->v);
    if (!plant_do_step(&p->v.plant, h)) {
        plant_fmu_log(p, ST_ERROR, "doStep of %g s refused: the step must be > 0 s and at most "
                      "%g sub-steps of internal_step = %g s, and the state finite (it is kept)",
                      h, PLANT_MAX_SUB_STEPS, p->v.plant.internal_step);
        return ST_ERROR;
    }
    return ST_OK;
}

Status plant_fmu_get_state(PlantFmu *p, void **state) {
    PlantValues *copy = *state ? *state : malloc(sizeof *copy);
    if (!copy) {
        plant_fmu_log(p, ST_ERROR, "out of memory for an FMU state");
        return ST_ERROR;
    }
    *copy = p->v;
    *state = copy;
    return ST_OK;
}

static bool all_finite(const double *x, size_t n) {
    for (size_t k = 0; k < n; k++)
        if (!isfinite(x[k])) return false;
    return true;
}

/* Whether bytes are a state of this FMU: a known machine state, Booleans 0 or 1, every
 * number finite, the sub-step positive. */
static Status check_values(const PlantFmu *p, const unsigned char *bytes) {
    PlantValues v;
    memcpy(&v, bytes, sizeof v);
    const unsigned char *flags = bytes + offsetof(PlantValues, plant) + offsetof(Plant, saturated);
    bool flags_ok = true;
    for (size_t k = 0; k < sizeof v.plant.saturated; k++) flags_ok = flags_ok && flags[k] <= 1;
    const Plant *q = &v.plant;
    bool ok = flags_ok && (v.machine == M_INSTANTIATED || v.machine == M_INIT ||
                           v.machine == M_STEP || v.machine == M_TERMINATED) &&
              all_finite(v.r, PLANT_N_REAL) && isfinite(v.start_time) &&
              all_finite(q->q, PLANT_JOINTS) && all_finite(q->dq, PLANT_JOINTS) &&
              all_finite(q->tau, PLANT_JOINTS) && all_finite(q->wrench, PLANT_WRENCH) &&
              all_finite(q->damping, PLANT_JOINTS) && all_finite(q->gravity, 3) &&
              isfinite(q->stop_stiffness) && isfinite(q->stop_damping) &&
              isfinite(q->time) && q->internal_step > 0 && isfinite(q->internal_step);
    if (ok) return ST_OK;
    plant_fmu_log(p, ST_ERROR, "not a state of this FMU");
    return ST_ERROR;
}

Status plant_fmu_set_state(PlantFmu *p, const void *state) {
    if (!state) {
        plant_fmu_log(p, ST_ERROR, "no FMU state given");
        return ST_ERROR;
    }
    if (check_values(p, state) != ST_OK) return ST_ERROR;
    memcpy(&p->v, state, sizeof p->v);
    return ST_OK;
}

void plant_fmu_free_state(void **state) {
    if (!state) return;
    free(*state);
    *state = NULL;
}

size_t plant_fmu_state_size(void) { return sizeof PLANT_STATE_MAGIC - 1 + sizeof(PlantValues); }

Status plant_fmu_serialize(PlantFmu *p, const void *state, unsigned char *out, size_t size) {
    if (!state || !out || size != plant_fmu_state_size()) {
        plant_fmu_log(p, ST_ERROR, "serialize: no state, or a buffer of %zu bytes, not %zu",
                      size, plant_fmu_state_size());
        return ST_ERROR;
    }
    memcpy(out, PLANT_STATE_MAGIC, sizeof PLANT_STATE_MAGIC - 1);
    memcpy(out + sizeof PLANT_STATE_MAGIC - 1, state, sizeof(PlantValues));
    return ST_OK;
}

Status plant_fmu_deserialize(PlantFmu *p, const unsigned char *in, size_t size, void **state) {
    if (!in || !state || size != plant_fmu_state_size() ||
        memcmp(in, PLANT_STATE_MAGIC, sizeof PLANT_STATE_MAGIC - 1)) {
        plant_fmu_log(p, ST_ERROR, "not a serialized state of this FMU (%zu bytes)", size);
        return ST_ERROR;
    }
    const unsigned char *bytes = in + sizeof PLANT_STATE_MAGIC - 1;
    if (check_values(p, bytes) != ST_OK) return ST_ERROR;
    PlantValues *copy = *state ? *state : malloc(sizeof *copy);
    if (!copy) return ST_ERROR;
    memcpy(copy, bytes, sizeof *copy);
    *state = copy;
    return ST_OK;
}
