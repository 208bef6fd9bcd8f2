/* The plant FMU's instance (plant_fmu.h), as the FMI wrappers' model (model.h). */
#include "plant_fmu.h"

#include "model.h"

/* The TCP's pose is read from one array: the quaternion follows the position. */
typedef char position_then_quaternion[R_TCP_QUATERNION == R_TCP_POSITION + PLANT_POS ? 1 : -1];

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void set_starts(PlantValues *v) {
    memset(v, 0, sizeof *v);
    memcpy(v->r, START_R, sizeof v->r);
    v->machine = M_INSTANTIATED;
    plant_start(&v->plant, &v->r[R_Q0]);
}

const char MODEL_TOKEN[] = PLANT_TOKEN;
const char MODEL_NAME[] = "vic_plant";

void *model_new(const char *resources, Logger logger, void *env, bool logging_on) {
    (void)resources;  /* it has none */
    PlantFmu *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->log = log_new(logger, env, logging_on);
    set_starts(&p->v);
    return p;
}

void model_free(void *m) { free(m); }
void model_reset(void *m) { set_starts(&((PlantFmu *)m)->v); }
Log *model_log(void *m) { return &((PlantFmu *)m)->log; }
Machine model_machine(const void *m) { return ((const PlantFmu *)m)->v.machine; }
void model_set_machine(void *m, Machine machine) { ((PlantFmu *)m)->v.machine = machine; }

static void plant_log(const PlantFmu *p, Status status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    log_vmessage(&p->log, status, format, args);
    va_end(args);
}

Status model_check(void *m, unsigned allowed, const char *function) {
    PlantFmu *p = m;
    if (p->v.machine & allowed) return ST_OK;
    plant_log(p, ST_ERROR, "%s is not allowed in this state", function);
    return ST_ERROR;
}

const VarInfo *model_variable2(void *m, unsigned vr, VarType type, unsigned *first) {
    (void)m;
    for (unsigned k = 0; k < PLANT_N_VARIABLES && type == T_FLOAT64; k++) {
        const VarInfo *var = &VARIABLES[k];
        if (vr >= var->offset && vr < var->offset + var->count) {
            *first = vr - var->offset;
            return var;
        }
    }
    return NULL;  /* (it has Float64 variables only) */
}

const VarInfo *model_variable3(void *m, unsigned vr, VarType type, unsigned *first,
                               unsigned *count) {
    if (type != T_FLOAT64) return NULL;
    if (vr >= 1 && vr <= PLANT_N_VARIABLES) {
        *first = 0;
        *count = VARIABLES[vr - 1].count;
        return &VARIABLES[vr - 1];
    }
    *count = 1;  /* the scalar interface: one element */
    return vr >= PLANT_SCALAR_BASE ? model_variable2(m, vr - PLANT_SCALAR_BASE, type, first)
                                   : NULL;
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

Status model_get_real(void *m, const VarInfo *var, unsigned first, unsigned n, double *x) {
    PlantFmu *p = m;
    if (var->causality != C_OUTPUT) {
        memcpy(x, &p->v.r[var->offset + first], n * sizeof *x);
        return ST_OK;
    }
    if (p->v.machine & (M_INSTANTIATED | M_INIT)) sync(&p->v);  /* at rest at q0 */
    const Plant *plant = &p->v.plant;
    if (var->offset == R_Q || var->offset == R_DQ) {  /* the state: read, not computed */
        memcpy(x, (var->offset == R_Q ? plant->q : plant->dq) + first, n * sizeof *x);
        return ST_OK;
    }
    double pose[PLANT_POS + PLANT_QUAT];  /* the TCP's, only when it is asked for */
    plant_tcp_pose(plant, pose, pose + PLANT_POS);
    memcpy(x, &pose[var->offset - R_TCP_POSITION + first], n * sizeof *x);
    return ST_OK;
}

Status model_set_real(void *m, const VarInfo *var, unsigned first, unsigned n, const double *x) {
    PlantFmu *p = m;
    if (var->causality == C_OUTPUT) {
        plant_log(p, ST_ERROR, "%s is an output and cannot be set", var->name);
        return ST_ERROR;
    }
    if (var->causality == C_PARAMETER && !(p->v.machine & (M_INSTANTIATED | M_INIT))) {
        plant_log(p, ST_ERROR, "parameter %s can only be set before initialization ends",
                      var->name);
        return ST_ERROR;
    }
    for (unsigned k = 0; k < n; k++) {
        if (!isfinite(x[k]) || x[k] < var->min) {
            plant_log(p, ST_ERROR, "%s[%u] = %g: expected a finite value >= %g", var->name,
                          first + k + 1, x[k], var->min);
            return ST_ERROR;
        }
    }
    memcpy(&p->v.r[var->offset + first], x, n * sizeof *x);
    return ST_OK;
}

void model_set_start_time(void *m, double time) { ((PlantFmu *)m)->v.start_time = time; }

Status model_exit_initialization(void *m) {
    PlantFmu *p = m;
    sync(&p->v);  /* at rest at q0 at the start time */
    p->v.machine = M_STEP;
    return ST_OK;
}

double model_time(const void *m) {
    const PlantFmu *p = m;
    return p->v.machine & (M_INSTANTIATED | M_INIT) ? p->v.start_time : p->v.plant.time;
}

Status model_step(void *m, double time, double h) {
    PlantFmu *p = m;
    double now = p->v.plant.time;
    if (fabs(time - now) > 1e-9 * fmax(1.0, fabs(time))) {
        plant_log(p, ST_ERROR, "doStep at t = %.17g s, but the FMU is at t = %.17g s", time,
                      now);
        return ST_ERROR;
    }
    sync(&p->v);
    if (!plant_do_step(&p->v.plant, h)) {
        plant_log(p, ST_ERROR, "doStep of %g s refused: the step must be > 0 s and at most "
                      "%g sub-steps of internal_step = %g s, and the state finite (it is kept)",
                      h, PLANT_MAX_SUB_STEPS, p->v.plant.internal_step);
        return ST_ERROR;
    }
    return ST_OK;
}

/* What it has no variables of, and no directional derivatives. */
static Status none(const PlantFmu *p, const char *what) {
    plant_log(p, ST_ERROR, "%s: the plant FMU has none", what);
    return ST_ERROR;
}

Status model_get_integer(void *m, const VarInfo *var, unsigned element, int *x) {
    (void)var; (void)element; (void)x;
    return none(m, "Int32 variables");
}
Status model_set_integer(void *m, const VarInfo *var, unsigned element, int x) {
    (void)var; (void)element; (void)x;
    return none(m, "Int32 variables");
}
Status model_get_boolean(void *m, const VarInfo *var, unsigned element, bool *x) {
    (void)var; (void)element; (void)x;
    return none(m, "Boolean variables");
}
Status model_set_boolean(void *m, const VarInfo *var, unsigned element, bool x) {
    (void)var; (void)element; (void)x;
    return none(m, "Boolean variables");
}
Status model_get_string(void *m, const VarInfo *var, const char **x) {
    (void)var; (void)x;
    return none(m, "String variables");
}
Status model_set_string(void *m, const VarInfo *var, const char *x) {
    (void)var; (void)x;
    return none(m, "String variables");
}
Status model_prepare_derivatives(void *m) { return none(m, "directional derivatives"); }
Status model_derivative(void *m, const VarInfo *unknown, unsigned e, const VarInfo *known,
                        unsigned j, double *d) {
    (void)unknown; (void)e; (void)known; (void)j; (void)d;
    return none(m, "directional derivatives");
}

Status model_get_state(void *m, void **state) {
    PlantFmu *p = m;
    PlantValues *copy = *state ? *state : malloc(sizeof *copy);
    if (!copy) {
        plant_log(p, ST_ERROR, "out of memory for an FMU state");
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
    plant_log(p, ST_ERROR, "not a state of this FMU");
    return ST_ERROR;
}

Status model_set_state(void *m, const void *state) {
    PlantFmu *p = m;
    if (!state) {
        plant_log(p, ST_ERROR, "no FMU state given");
        return ST_ERROR;
    }
    if (check_values(p, state) != ST_OK) return ST_ERROR;
    memcpy(&p->v, state, sizeof p->v);
    return ST_OK;
}

void model_free_state(void **state) {
    if (!state) return;
    free(*state);
    *state = NULL;
}

size_t model_state_size(void) { return sizeof PLANT_STATE_MAGIC - 1 + sizeof(PlantValues); }

Status model_serialize(void *m, const void *state, unsigned char *out, size_t size) {
    if (!state || !out || size != model_state_size()) {
        plant_log(m, ST_ERROR, "serialize: no state, or a buffer of %zu bytes, not %zu", size,
                  model_state_size());
        return ST_ERROR;
    }
    memcpy(out, PLANT_STATE_MAGIC, sizeof PLANT_STATE_MAGIC - 1);
    memcpy(out + sizeof PLANT_STATE_MAGIC - 1, state, sizeof(PlantValues));
    return ST_OK;
}

Status model_deserialize(void *m, const unsigned char *in, size_t size, void **state) {
    PlantFmu *p = m;
    if (!in || !state || size != model_state_size() ||
        memcmp(in, PLANT_STATE_MAGIC, sizeof PLANT_STATE_MAGIC - 1)) {
        plant_log(p, ST_ERROR, "not a serialized state of this FMU (%zu bytes)", size);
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
