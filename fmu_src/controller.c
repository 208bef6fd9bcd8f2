#include "controller.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "generated/vic_law.h"
#include "generated/vic_law_dynamic.h"

/* The CasADi-generated laws share one signature; pick them by null-space projector and mode
 * (mode 0 has no null-space term). */
typedef int (*LawFn)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
#define N_NULL_SPACES 2
static const LawFn LAWS[N_NULL_SPACES][N_MODES] = {
    {vic_law0, vic_law1, vic_law2}, {vic_law0, vic_law1_dynamic, vic_law2_dynamic}};
/* mode 2 while no obstacle beyond the first FEW_OBSTACLES slots is active (few_obstacles) */
static const LawFn FEW_LAWS[N_NULL_SPACES] = {vic_law2_few, vic_law2_dynamic_few};
static const LawFn DIRECTIONS[N_NULL_SPACES][N_MODES] = {  /* d tau / d (q, dq) seed */
    {vic_law0_fwd, vic_law1_fwd, vic_law2_fwd},
    {vic_law0_fwd, vic_law1_dynamic_fwd, vic_law2_dynamic_fwd}};
#define MAX2(a, b) ((a) > (b) ? (a) : (b))
#define MAX5(a, b, c, d, e) MAX2(MAX2(MAX2(a, b), MAX2(c, d)), e)
#define LAW_IW MAX5(vic_law0_SZ_IW, vic_law1_SZ_IW, vic_law2_SZ_IW, vic_law1_dynamic_SZ_IW, \
                    MAX5(vic_law2_dynamic_SZ_IW, vic_law2_few_SZ_IW, \
                         vic_law2_dynamic_few_SZ_IW, 1, 1))
#define LAW_W MAX5(vic_law0_SZ_W, vic_law1_SZ_W, vic_law2_SZ_W, vic_law1_dynamic_SZ_W, \
                   MAX5(vic_law2_dynamic_SZ_W, vic_law2_few_SZ_W, vic_law2_dynamic_few_SZ_W, \
                        1, 1))
#define FWD_IW MAX5(vic_law0_fwd_SZ_IW, vic_law1_fwd_SZ_IW, vic_law2_fwd_SZ_IW, \
                    vic_law1_dynamic_fwd_SZ_IW, MAX2(vic_law2_dynamic_fwd_SZ_IW, 1))
#define FWD_W MAX5(vic_law0_fwd_SZ_W, vic_law1_fwd_SZ_W, vic_law2_fwd_SZ_W, \
                   vic_law1_dynamic_fwd_SZ_W, MAX2(vic_law2_dynamic_fwd_SZ_W, 1))
/* Whole-arm avoidance: one obstacle's push and its directions, and the pushes' sum kept out
 * of the task by mode (none in mode 0), and its directions. */
static const LawFn KEEPS[N_MODES] = {NULL, vic_arm_keep1, vic_arm_keep2};
static const LawFn KEEP_DIRECTIONS[N_MODES] = {NULL, vic_arm_keep1_fwd, vic_arm_keep2_fwd};
#define ARM_IW MAX5(vic_arm_push_SZ_IW, vic_arm_push_unsteered_SZ_IW, vic_arm_keep1_SZ_IW, \
                    vic_arm_keep2_SZ_IW, 1)
#define ARM_W MAX5(vic_arm_push_SZ_W, vic_arm_push_unsteered_SZ_W, vic_arm_keep1_SZ_W, \
                   vic_arm_keep2_SZ_W, 1)
#define ARM_FWD_IW MAX5(vic_arm_push_fwd_SZ_IW, vic_arm_keep1_fwd_SZ_IW, \
                        vic_arm_keep2_fwd_SZ_IW, 1, 1)
#define ARM_FWD_W MAX5(vic_arm_push_fwd_SZ_W, vic_arm_keep1_fwd_SZ_W, vic_arm_keep2_fwd_SZ_W, 1, 1)
#define MESSAGE_SIZE 1024
#define PATH_SIZE 2048
#define JACOBI_SWEEPS 20

/* The law's wrench fills force and moment, which sit one after the other. */
typedef char force_then_moment[R_MOMENT == R_FORCE + 3 ? 1 : -1];

/* The generated laws take and give what the contract says (a compile-time check). */
typedef char law_args_match_the_contract[
    vic_law0_SZ_ARG == LAW_ARGS && vic_law2_SZ_ARG == LAW_ARGS && vic_law0_SZ_RES == LAW_RESULTS &&
    vic_law2_SZ_RES == LAW_RESULTS && vic_law2_dynamic_SZ_ARG == LAW_ARGS &&
    vic_law2_dynamic_SZ_RES == LAW_RESULTS && vic_arm_push_SZ_ARG == ARM_ARGS &&
    vic_arm_push_SZ_RES == ARM_RESULTS && vic_arm_keep2_SZ_ARG == KEEP_ARGS ? 1 : -1];


void controller_log(const Controller *c, Status status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    log_vmessage(&c->log, status, format, args);
    va_end(args);
}

static void set_starts(Values *v) {
    memset(v, 0, sizeof *v);
    memcpy(v->r, START_R, sizeof v->r);
    memcpy(v->i, START_I, sizeof v->i);
    memcpy(v->b, START_B, sizeof v->b);
    v->phase_rate = 1.0;
    v->tank = START_R[R_TANK_INITIAL];
    v->machine = M_INSTANTIATED;
}

Controller *controller_new(const char *resources, Logger logger, void *env, bool logging_on) {
    Controller *c = calloc(1, sizeof(Controller));
    if (!c) return NULL;
    if (resources) snprintf(c->resources, sizeof c->resources, "%s", resources);
    c->log = log_new(logger, env, logging_on);
    set_starts(&c->v);
    return c;
}

void controller_free(Controller *c) {
    if (!c) return;
    schedule_free(c->schedule);
    free(c);
}

void controller_reset(Controller *c) {
    schedule_free(c->schedule);
    c->schedule = NULL;
    c->outputs_valid = false;
    set_starts(&c->v);
}

Status controller_check(Controller *c, unsigned allowed, const char *function) {
    if (c->v.machine & allowed) return ST_OK;
    controller_log(c, ST_ERROR, "%s is not allowed in this state", function);
    return ST_ERROR;
}

const VarInfo *controller_variable_fmi3(unsigned vr, unsigned *first, unsigned *count) {
    if (vr >= 1 && vr <= N_VARIABLES) {
        *first = 0;
        *count = VARIABLES[vr - 1].count;
        return &VARIABLES[vr - 1];
    }
    static const unsigned BASES[] = {SCALAR_BASE_FLOAT64, SCALAR_BASE_INT32, SCALAR_BASE_BOOLEAN,
                                     SCALAR_BASE_STRING};  /* by VarType */
    for (size_t k = 0; k < N_VARIABLES; k++) {  /* the scalar interface: one element */
        const VarInfo *var = &VARIABLES[k];
        unsigned base = BASES[var->type];
        if (vr >= base + var->offset && vr < base + var->offset + var->count) {
            *first = vr - base - var->offset;
            *count = 1;
            return var;
        }
    }
    return NULL;
}

Status controller_check_set(Controller *c, const VarInfo *var) {
    if (var->causality == C_OUTPUT) {
        controller_log(c, ST_ERROR, "%s is an output and cannot be set", var->name);
        return ST_ERROR;
    }
    if (var->causality == C_PARAMETER && !(c->v.machine & (M_INSTANTIATED | M_INIT))) {
        controller_log(c, ST_ERROR, "parameter %s can only be set before initialization ends",
                       var->name);
        return ST_ERROR;
    }
    return ST_OK;
}

Status controller_set_real(Controller *c, const VarInfo *var, size_t first, const double *x,
                           size_t n) {
    for (size_t k = 0; k < n; k++)
        if (!isfinite(x[k])) {
            controller_log(c, ST_ERROR, "%s[%zu] = %g refused: values must be finite", var->name,
                           first + k + 1, x[k]);
            return ST_ERROR;
        }
    memcpy(&c->v.r[var->offset + first], x, n * sizeof *x);
    c->outputs_valid = false;
    return ST_OK;
}

Status controller_set_integer(Controller *c, const VarInfo *var, size_t element, int value) {
    if (value < var->min || value > var->max) {
        controller_log(c, ST_ERROR, "%s = %d refused: expected %g to %g", var->name, value,
                       var->min, var->max);
        return ST_ERROR;
    }
    c->v.i[var->offset + element] = value;
    c->outputs_valid = false;
    return ST_OK;
}

/* The mode and null-space projector, checked where they index the laws (a state set or
 * deserialized is checked too). */
static Status check_mode(const Controller *c) {
    int mode = c->v.i[I_MODE], null_space = c->v.i[I_NULL_SPACE];
    if (mode >= 0 && mode < N_MODES && null_space >= 0 && null_space < N_NULL_SPACES)
        return ST_OK;
    controller_log(c, ST_ERROR, "mode = %d, null_space = %d: expected 0 to %d and 0 to %d", mode,
                   null_space, N_MODES - 1, N_NULL_SPACES - 1);
    return ST_ERROR;
}

static void eigen3(const double *a_in, double *d, double *v);

/* The smallest eigenvalue of a row-major 3x3 block at (row, row) of a 6x6 matrix. */
static double block_min_eigenvalue(const double *m, int row) {
    double a[3 * 3], d[3], v[3 * 3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) a[3 * i + j] = m[N_TWIST * (row + i) + row + j];
    eigen3(a, d, v);
    return fmin(d[0], fmin(d[1], d[2]));
}

/* K_min for the energy tank: the smallest eigenvalue the schedule's K_P blocks take over
 * its samples (so K_P - K_min is positive semi-definite there, and between them). */
static void schedule_kmin(Controller *c) {
    c->kmin[0] = c->kmin[1] = INFINITY;
    for (size_t k = 0; k < c->schedule->n; k++) {
        c->kmin[0] = fmin(c->kmin[0], block_min_eigenvalue(c->schedule->samples[k].kp, 0));
        c->kmin[1] = fmin(c->kmin[1], block_min_eigenvalue(c->schedule->samples[k].kp, 3));
    }
    c->kmin[0] = fmax(c->kmin[0], 0.0);
    c->kmin[1] = fmax(c->kmin[1], 0.0);
}

Status controller_load_schedule(Controller *c) {
    if (c->schedule) return ST_OK;
    int mode = c->v.i[I_MODE];
    if (check_mode(c) != ST_OK) return ST_ERROR;
    const double *r = c->v.r;
    if (!(r[R_K_POS_MIN] > 0 && r[R_K_POS_MAX] >= r[R_K_POS_MIN] && r[R_K_ORI_MIN] > 0 &&
          r[R_K_ORI_MAX] >= r[R_K_ORI_MIN] && r[R_AVOID_DISTANCE] > 0 && r[R_ERROR_SCALE] > 0 &&
          r[R_TORQUE_RATE_LIMIT] > 0)) {
        controller_log(c, ST_ERROR, "stiffness ranges, avoid_distance, error_scale and "
                       "torque_rate_limit must be positive (and ranges ordered)");
        return ST_ERROR;
    }
    if (!(r[R_TANK_MIN] > 0 && r[R_TANK_VALVE] > 0 &&
          r[R_TANK_MIN] + 2 * r[R_TANK_VALVE] <= r[R_TANK_MAX] &&
          r[R_TANK_INITIAL] >= r[R_TANK_MIN])) {
        controller_log(c, ST_ERROR, "energy tank: expected 0 < tank_min, 0 < tank_valve, "
                       "tank_min + 2 tank_valve <= tank_max and tank_initial >= tank_min");
        return ST_ERROR;
    }
    char path[PATH_SIZE], error[PATH_SIZE + MESSAGE_SIZE];
    if (c->v.schedule[0]) snprintf(path, sizeof path, "%s", c->v.schedule);
    else snprintf(path, sizeof path, "%sschedule.vics", c->resources);
    c->schedule = schedule_load(path, error, sizeof error);
    if (!c->schedule) {
        controller_log(c, ST_ERROR, "%s", error);
        return ST_ERROR;
    }
    schedule_kmin(c);
    c->outputs_valid = false;  /* the phase is the state's: a restored state keeps its own */
    controller_log(c, ST_OK, "schedule %s: %zu samples, r = %d, mode %d", path, c->schedule->n,
                   c->schedule->r, mode);
    return ST_OK;
}

/* The mouth input's offset from the mouth the schedule was conditioned on (0 without
 * mouth.active: the schedule's own reference). */
static void mouth_target(const Controller *c, double target[3]) {
    const Online *o = &c->schedule->online;
    const double mouth[3] = {o->mouth_x, o->mouth_y, o->mouth_z};
    for (int k = 0; k < 3; k++)
        target[k] = c->v.b[B_MOUTH_ACTIVE] ? c->v.r[R_MOUTH_X + k] - mouth[k] : 0.0;
}

Status controller_exit_initialization(Controller *c) {
    Status status = controller_load_schedule(c);
    if (status != ST_OK) return status;
    mouth_target(c, c->v.mouth);  /* the start value holds from the start: no blend */
    memset(c->v.mouth_rate, 0, sizeof c->v.mouth_rate);
    c->v.phase = c->schedule->samples[0].t;  /* the reference starts at its first sample */
    c->v.tank = c->v.r[R_TANK_INITIAL];  /* as set during initialization */
    c->outputs_valid = false;
    c->v.machine = M_STEP;
    return ST_OK;
}

Status controller_set_schedule(Controller *c, const char *path) {
    if (!path || strlen(path) >= sizeof c->v.schedule) {
        controller_log(c, ST_ERROR, "schedule: a path of at most %zu characters is needed",
                       sizeof c->v.schedule - 1);
        return ST_ERROR;
    }
    snprintf(c->v.schedule, sizeof c->v.schedule, "%s", path);
    schedule_free(c->schedule);  /* read again, from the new path */
    c->schedule = NULL;
    c->outputs_valid = false;
    return ST_OK;
}

Status controller_get_real(Controller *c, const VarInfo *var, size_t first, double *x, size_t n) {
    if (var->causality == C_OUTPUT) {
        if (c->v.machine == M_INSTANTIATED) {
            controller_log(c, ST_ERROR, "%s: outputs are available from initialization on",
                           var->name);
            return ST_ERROR;
        }
        Status status = controller_load_schedule(c);
        if (status == ST_OK) status = controller_outputs(c);
        if (status != ST_OK) return status;
    }
    memcpy(x, &c->v.r[var->offset + first], n * sizeof *x);
    return ST_OK;
}

Status controller_get_state(Controller *c, void **state) {
    Values *copy = *state ? *state : malloc(sizeof(Values));
    if (!copy) {
        controller_log(c, ST_ERROR, "out of memory for an FMU state");
        return ST_ERROR;
    }
    *copy = c->v;
    *state = copy;
    return ST_OK;
}

/* A state's values, from whatever bytes: each Boolean 0 or 1, a known machine state, the
 * mode in range, a terminated schedule path, finite times. */
static Status check_values(const Controller *c, const unsigned char *bytes) {
    const unsigned char *flags = bytes + offsetof(Values, b);
    for (size_t k = 0; k < N_BOOLEAN; k++)
        if (flags[k] > 1) {
            controller_log(c, ST_ERROR, "not a state of this FMU: Boolean %zu is %u", k, flags[k]);
            return ST_ERROR;
        }
    Values v;
    memcpy(&v, bytes, sizeof v);
    bool machine = v.machine == M_INSTANTIATED || v.machine == M_INIT || v.machine == M_STEP ||
                   v.machine == M_TERMINATED;
    bool finite = isfinite(v.time) && isfinite(v.phase) && isfinite(v.phase_rate) &&
                  isfinite(v.last_step) && isfinite(v.tank);
    for (int k = 0; k < 3 * N_OBSTACLES; k++) finite = finite && isfinite(v.escape[k]);
    finite = finite && v.arm_activation >= 0.0 && v.arm_activation <= 1.0;  /* false if NaN */
    for (int k = 0; k < 3; k++)
        finite = finite && isfinite(v.mouth[k]) && isfinite(v.mouth_rate[k]);
    if (!machine || v.i[I_MODE] < 0 || v.i[I_MODE] >= N_MODES || v.i[I_NULL_SPACE] < 0 ||
        v.i[I_NULL_SPACE] >= N_NULL_SPACES || v.i[I_PASSIVITY] < 0 || v.i[I_PASSIVITY] > 1 ||
        !memchr(v.schedule, '\0', sizeof v.schedule) || !finite) {
        controller_log(c, ST_ERROR, "not a state of this FMU: machine, mode, null_space, "
                       "passivity, schedule path, times, tank, escape, arm activation or "
                       "mouth out of range");
        return ST_ERROR;
    }
    return ST_OK;
}

Status controller_set_state(Controller *c, const void *state) {
    if (!state) {
        controller_log(c, ST_ERROR, "no FMU state given");
        return ST_ERROR;
    }
    if (check_values(c, state) != ST_OK) return ST_ERROR;
    const Values *v = state;
    bool same_schedule = strcmp(v->schedule, c->v.schedule) == 0;
    c->v = *v;
    if (!same_schedule) {  /* read again at the next evaluation */
        schedule_free(c->schedule);
        c->schedule = NULL;
    }
    c->outputs_valid = false;
    return ST_OK;
}

void controller_free_state(void **state) {
    if (!state) return;
    free(*state);
    *state = NULL;
}

size_t controller_state_size(void) { return sizeof STATE_MAGIC - 1 + sizeof(Values); }

Status controller_serialize_state(Controller *c, const void *state, unsigned char *out,
                                  size_t size) {
    if (!state || !out || size != controller_state_size()) {
        controller_log(c, ST_ERROR, "serialize: no state, or a buffer of %zu bytes, not %zu",
                       size, controller_state_size());
        return ST_ERROR;
    }
    memcpy(out, STATE_MAGIC, sizeof STATE_MAGIC - 1);
    memcpy(out + sizeof STATE_MAGIC - 1, state, sizeof(Values));
    return ST_OK;
}

Status controller_deserialize_state(Controller *c, const unsigned char *in, size_t size,
                                    void **state) {
    if (!in || !state || size != controller_state_size() ||
        memcmp(in, STATE_MAGIC, sizeof STATE_MAGIC - 1)) {
        controller_log(c, ST_ERROR, "not a serialized state of this FMU (%zu bytes)", size);
        return ST_ERROR;
    }
    if (check_values(c, in + sizeof STATE_MAGIC - 1) != ST_OK) return ST_ERROR;
    Values v;
    memcpy(&v, in + sizeof STATE_MAGIC - 1, sizeof v);
    Values *copy = *state ? *state : malloc(sizeof(Values));
    if (!copy) return ST_ERROR;
    *copy = v;
    *state = copy;
    return ST_OK;
}

Status controller_torque_derivative(Controller *c, size_t tau_index, size_t known_offset,
                                    double *out) {
    size_t column;
    if (known_offset >= R_Q && known_offset < R_Q + N_JOINTS) column = known_offset - R_Q;
    else if (known_offset >= R_DQ && known_offset < R_DQ + N_JOINTS)
        column = N_JOINTS + known_offset - R_DQ;
    else {
        controller_log(c, ST_ERROR, "directional derivatives are provided of tau with respect "
                       "to q and dq only");
        return ST_ERROR;
    }
    *out = c->dtau[N_JOINTS * column + tau_index];
    return ST_OK;
}

/* Eigendecomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations:
 * a = V diag(d) V^T, V column-major in v[3 * col + row]. */
static void eigen3(const double *a_in, double *d, double *v) {
    double a[3 * 3];
    memcpy(a, a_in, sizeof a);
    for (int k = 0; k < 3 * 3; k++) v[k] = (k % 4 == 0);  /* the identity */
    for (int sweep = 0; sweep < JACOBI_SWEEPS; sweep++) {
        double off = a[1] * a[1] + a[2] * a[2] + a[3 + 2] * a[3 + 2];
        double diag = a[0] * a[0] + a[3 + 1] * a[3 + 1] + a[2 * 3 + 2] * a[2 * 3 + 2];
        if (off < 1e-30 * diag + 1e-300) break;
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++) {
                double apq = a[3 * p + q];
                if (apq == 0) continue;
                double theta = (a[3 * q + q] - a[3 * p + p]) / (2 * apq);
                double t = (theta >= 0 ? 1 : -1) / (fabs(theta) + sqrt(theta * theta + 1));
                double cs = 1 / sqrt(t * t + 1), sn = t * cs;
                for (int k = 0; k < 3; k++) {  /* a = J^T a J */
                    double akp = a[3 * k + p], akq = a[3 * k + q];
                    a[3 * k + p] = cs * akp - sn * akq;
                    a[3 * k + q] = sn * akp + cs * akq;
                }
                for (int k = 0; k < 3; k++) {
                    double apk = a[3 * p + k], aqk = a[3 * q + k];
                    a[3 * p + k] = cs * apk - sn * aqk;
                    a[3 * q + k] = sn * apk + cs * aqk;
                }
                for (int k = 0; k < 3; k++) {
                    double vkp = v[3 * p + k], vkq = v[3 * q + k];
                    v[3 * p + k] = cs * vkp - sn * vkq;
                    v[3 * q + k] = sn * vkp + cs * vkq;
                }
            }
    }
    for (int k = 0; k < 3; k++) d[k] = a[4 * k];
}

/* K_P and K_D blocks from a covariance block: Eqs. (12)-(13) and critical damping. */
static void online_block(const double *cov, double lam_min, double lam_max, double k_min,
                         double k_max, double mass, double zeta, double *kp, double *kd) {
    double var[3], v[3 * 3], d[3], dd[3];
    eigen3(cov, var, v);
    double lo = log(lam_min), hi = log(lam_max);
    for (int k = 0; k < 3; k++) {
        double lam = 1.0 / fmax(var[k], 1e-300);
        double s = hi > lo ? (log(lam) - lo) / (hi - lo) : 1.0;
        d[k] = k_min + (k_max - k_min) * s;
        dd[k] = 2 * zeta * sqrt(mass * fmax(d[k], 0));
    }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double sp = 0, sd = 0;
            for (int k = 0; k < 3; k++) {
                sp += v[3 * k + i] * d[k] * v[3 * k + j];
                sd += v[3 * k + i] * dd[k] * v[3 * k + j];
            }
            kp[3 * i + j] = sp;
            kd[3 * i + j] = sd;
        }
}

/* The gains in use at the current phase, row-major N_TWIST x N_TWIST (block diagonal). */
static void gains(const Controller *c, const Sample *s, double *kp, double *kd) {
    if (!c->v.b[B_ONLINE_STIFFNESS]) {
        memcpy(kp, s->kp, sizeof s->kp);
        memcpy(kd, s->kd, sizeof s->kd);
        return;
    }
    const double *r = c->v.r;
    const Online *on = &c->schedule->online;
    double kpp[3 * 3], kdp[3 * 3], kpo[3 * 3], kdo[3 * 3];
    online_block(s->cov_pos, on->lambda_pos_min, on->lambda_pos_max, r[R_K_POS_MIN],
                 r[R_K_POS_MAX], on->mass, on->zeta, kpp, kdp);
    online_block(s->cov_ori, on->lambda_ori_min, on->lambda_ori_max, r[R_K_ORI_MIN],
                 r[R_K_ORI_MAX], on->inertia, on->zeta, kpo, kdo);
    memset(kp, 0, sizeof s->kp);
    memset(kd, 0, sizeof s->kd);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            kp[N_TWIST * i + j] = kpp[3 * i + j];
            kd[N_TWIST * i + j] = kdp[3 * i + j];
            kp[N_TWIST * (i + 3) + j + 3] = kpo[3 * i + j];
            kd[N_TWIST * (i + 3) + j + 3] = kdo[3 * i + j];
        }
}

/* The law's inputs at the current phase, in the contract's order. */
typedef struct {
    Sample s;
    double kp[N_TWIST * N_TWIST], kd[N_TWIST * N_TWIST];
    double obstacles[OBSTACLE_ROW * N_OBSTACLES], params[N_LAW_PARAMS], kmin[2];
    const double *arg[LAW_ARGS];
} LawInput;

static void move_to_mouth(const Controller *c, Sample *s);

static void law_input(Controller *c, LawInput *in) {
    const double *r = c->v.r;
    schedule_sample(c->schedule, c->v.phase, &c->schedule_hint, &in->s);
    gains(c, &in->s, in->kp, in->kd);
    for (int k = 0; k < N_TWIST; k++)
        in->s.ref_vel[k] *= c->v.phase_rate;  /* d x_d/dt = rate dx_d/dt_k */
    move_to_mouth(c, &in->s);
    for (int k = 0; k < N_OBSTACLES; k++) {
        double *column = &in->obstacles[OBSTACLE_ROW * k];
        column[OBSTACLE_X] = r[R_OBSTACLE_X + k];
        column[OBSTACLE_Y] = r[R_OBSTACLE_Y + k];
        column[OBSTACLE_Z] = r[R_OBSTACLE_Z + k];
        column[OBSTACLE_RADIUS] = r[R_OBSTACLE_RADIUS + k];
        column[OBSTACLE_ACTIVE] = c->v.b[B_OBSTACLE_ACTIVE + k] ? 1.0 : 0.0;
    }
    for (int k = 0; k < N_LAW_PARAMS; k++)
        in->params[k] = LAW_PARAMS[k].array == 'b' ? (double)c->v.b[LAW_PARAMS[k].offset]
                                                   : r[LAW_PARAMS[k].offset];
    if (c->v.b[B_ONLINE_STIFFNESS]) {  /* K_P's range in this mode */
        in->kmin[0] = r[R_K_POS_MIN];
        in->kmin[1] = r[R_K_ORI_MIN];
    } else {
        in->kmin[0] = c->kmin[0];
        in->kmin[1] = c->kmin[1];
    }
    /* kp, kd are symmetric, so row-major equals CasADi's column-major; so is the projector
     * (Omega has orthonormal columns: Omega Omega^+ = Omega Omega^T). */
    in->arg[LAW_ARG_Q] = &r[R_Q];
    in->arg[LAW_ARG_DQ] = &r[R_DQ];
    in->arg[LAW_ARG_REF_POS] = in->s.ref_pos;
    in->arg[LAW_ARG_REF_QUAT] = in->s.ref_quat;
    in->arg[LAW_ARG_REF_VEL] = in->s.ref_vel;
    in->arg[LAW_ARG_KP] = in->kp;
    in->arg[LAW_ARG_KD] = in->kd;
    in->arg[LAW_ARG_PROJECTOR] = c->schedule->projector;
    in->arg[LAW_ARG_OBSTACLES] = in->obstacles;
    in->arg[LAW_ARG_PARAMS] = in->params;
    in->arg[LAW_ARG_KMIN] = in->kmin;
    in->arg[LAW_ARG_VALVE] = &c->valve;
    in->arg[LAW_ARG_ESCAPE_LAST] = c->v.escape;
    in->arg[LAW_ARG_ARM_ACTIVATION] = &c->v.arm_activation;
}

/* C2 from 0 at x <= 0 to 1 at x >= 1 (law.py's smoothstep). */
static double smoothstep(double x) {
    x = fmin(fmax(x, 0.0), 1.0);
    return x * x * x * (SMOOTHSTEP_3 + x * (SMOOTHSTEP_4 + x * SMOOTHSTEP_5));
}

/* The mouth's offset d (3,) m in use and its rate (3,) m/s: the filter's state, or before the
 * first step the input's own. */
static void mouth_offset(const Controller *c, double d[3], double rate[3]) {
    if (c->v.machine & (M_INSTANTIATED | M_INIT)) {
        mouth_target(c, d);
        memset(rate, 0, 3 * sizeof *rate);
        return;
    }
    memcpy(d, c->v.mouth, 3 * sizeof *d);
    memcpy(rate, c->v.mouth_rate, 3 * sizeof *rate);
}

/* The offset follows the mouth input through a critically damped second-order filter,
 * solved exactly over the step for the input held (docs/fmu.md): continuous with its rate,
 * within 1 % of a step change after mouth_blend s (omega mouth_blend = MOUTH_SETTLE); at
 * once with mouth_blend 0. */
static void follow_mouth(Controller *c, double step) {
    double target[3];
    mouth_target(c, target);
    double span = c->v.r[R_MOUTH_BLEND];
    for (int k = 0; k < 3; k++) {
        if (!(span > 0.0)) {
            c->v.mouth[k] = target[k];
            c->v.mouth_rate[k] = 0.0;
            continue;
        }
        double w = MOUTH_SETTLE / span, e = c->v.mouth[k] - target[k], de = c->v.mouth_rate[k];
        if (e == 0.0 && de == 0.0) continue;  /* at rest where it should be */
        double decay = exp(-w * step), b = de + w * e;
        c->v.mouth[k] = target[k] + (e + b * step) * decay;
        c->v.mouth_rate[k] = (de - w * b * step) * decay;
    }
}

/* The reference re-conditioned on the mouth (vic.learning.conditioning): the conditioned
 * mean is affine in the mouth, so ref_pos + G d and ref_vel + dG/dt d + G dd/dt. */
static void move_to_mouth(const Controller *c, Sample *s) {
    double d[3], rate[3];
    mouth_offset(c, d, rate);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            s->ref_pos[i] += s->mouth_gain[3 * i + j] * d[j];
            s->ref_vel[i] += s->mouth_gain_rate[3 * i + j] * c->v.phase_rate * d[j] +
                             s->mouth_gain[3 * i + j] * rate[j];
        }
}

/* The tank's valves (docs/fmu.md): spending closes over tank_valve above tank_min, storing
 * over tank_valve below tank_max. */
static double spend_valve(const Controller *c, double tank) {
    return smoothstep((tank - c->v.r[R_TANK_MIN]) / c->v.r[R_TANK_VALVE]);
}

static double store_valve(const Controller *c, double tank) {
    double band = c->v.r[R_TANK_VALVE];
    return 1 - smoothstep((tank - c->v.r[R_TANK_MAX] + band) / band);
}

/* The arm arguments for obstacle k (a column of the law's obstacle matrix); `params` is
 * filled with the contract's ARM_PARAMS. */
static void arm_input(const Controller *c, const LawInput *in, int k, double params[N_ARM_PARAMS],
                      const double *arg[ARM_ARGS]) {
    for (int p = 0; p < N_ARM_PARAMS; p++) params[p] = c->v.r[ARM_PARAMS[p]];
    arg[ARM_ARG_Q] = in->arg[LAW_ARG_Q];
    arg[ARM_ARG_DQ] = in->arg[LAW_ARG_DQ];
    arg[ARM_ARG_PROJECTOR] = c->schedule->projector;
    arg[ARM_ARG_OBSTACLE] = &in->obstacles[OBSTACLE_ROW * k];
    arg[ARM_ARG_PARAMS] = params;
    arg[ARM_ARG_ESCAPE] = &c->escape[3 * k];  /* this step's, from the law (0 if none) */
}

/* The arguments of the pushes' sum kept out of the task (law.py arm_keep). */
static void keep_input(const Controller *c, const double *arg[KEEP_ARGS]) {
    arg[KEEP_ARG_JACOBIAN] = c->jacobian;
    arg[KEEP_ARG_PROJECTOR] = c->schedule->projector;
    arg[KEEP_ARG_TAU] = c->arm_push;
}

/* Whole-arm avoidance (law.py arm_push, arm_keep), with avoid_arm: one push per active
 * obstacle, each closest capsule's clearance an output; their sum (kept in arm_push for the
 * torque Jacobian) is kept out of the task once and added to tau. */
static void arm_avoidance(Controller *c, const LawInput *in, double tau[N_JOINTS]) {
    double *r = c->v.r;
    int mode = c->v.i[I_MODE];
    casadi_int iw[ARM_IW];
    double w[ARM_W];
    c->arm_active = false;
    c->arm_activation = 0.0;
    memset(c->arm_push, 0, sizeof c->arm_push);
    for (int k = 0; k < N_OBSTACLES; k++) {
        r[R_ARM_DISTANCE + k] = 1e3;
        r[R_ARM_PART + k] = -1.0;
        if (mode == 0 || !c->v.b[B_AVOID_ARM] || !c->v.b[B_OBSTACLE_ACTIVE + k]) continue;
        const double *arg[ARM_ARGS];
        double push[N_JOINTS], params[N_ARM_PARAMS], activation;
        double *res[ARM_RESULTS];
        res[ARM_RES_TAU] = push;
        res[ARM_RES_ACTIVATION] = &activation;
        res[ARM_RES_DISTANCE] = &r[R_ARM_DISTANCE + k];
        res[ARM_RES_PART] = &r[R_ARM_PART + k];
        arm_input(c, in, k, params, arg);
        const double *u = &c->escape[3 * k];  /* the TCP's escape: steer only while it is on */
        if (u[0] * u[0] + u[1] * u[1] + u[2] * u[2] > 0.5)
            vic_arm_push(arg, res, iw, w, 0);
        else
            vic_arm_push_unsteered(arg, res, iw, w, 0);
        for (int j = 0; j < N_JOINTS; j++) c->arm_push[j] += push[j];
        c->arm_activation = fmax(c->arm_activation, activation);
        c->arm_active = true;
    }
    if (!c->arm_active) return;
    const double *arg[KEEP_ARGS];
    double kept[N_JOINTS];
    double *res[1] = {kept};
    keep_input(c, arg);
    KEEPS[mode](arg, res, iw, w, 0);
    for (int j = 0; j < N_JOINTS; j++) tau[j] += kept[j];
}

/* fmin(fmax(x, lo), hi) without the library calls: the same bits (a NaN x gives lo), as
 * vic.controller.codegen.INLINE_MINMAX, which tests/test_codegen.py checks. */
static double clamp(double x, double lo, double hi) {
    double y = x > lo || lo != lo ? x : lo;
    return y < hi || hi != hi ? y : hi;
}

/* No obstacle beyond the first FEW_OBSTACLES slots is active: the law of those slots alone
 * gives the same numbers (an inactive slot adds nothing), with a quarter fewer operations. */
static bool few_obstacles(const Controller *c) {
    for (int k = FEW_OBSTACLES; k < N_OBSTACLES; k++)
        if (c->v.b[B_OBSTACLE_ACTIVE + k]) return false;
    return true;
}

Status controller_outputs(Controller *c) {
    if (c->outputs_valid) return ST_OK;
    Status status = controller_load_schedule(c);
    if (status == ST_OK) status = check_mode(c);
    if (status != ST_OK) return status;
    double *r = c->v.r;
    LawInput in;
    law_input(c, &in);
    double tau[N_JOINTS];
    double *res[LAW_RESULTS];
    res[LAW_RES_TAU] = tau;
    res[LAW_RES_WRENCH] = &r[R_FORCE];  /* force then moment */
    res[LAW_RES_TAU_NULL] = &r[R_TAU_NULL];
    res[LAW_RES_LAMBDA] = &r[R_LAMBDA];
    res[LAW_RES_ALPHA] = &r[R_ALPHA];
    res[LAW_RES_EE_POS] = &r[R_EE_POS];
    res[LAW_RES_EE_QUAT] = &r[R_EE_QUAT];
    res[LAW_RES_ERROR] = c->error;
    res[LAW_RES_PORT_POWER] = &r[R_PORT_POWER];
    res[LAW_RES_DAMPER_POWER] = &c->damper_power;
    res[LAW_RES_ESCAPE] = c->escape;
    res[LAW_RES_JACOBIAN] = c->jacobian;
    casadi_int iw[LAW_IW];
    double w[LAW_W];
    LawFn law = c->v.i[I_MODE] == 2 && few_obstacles(c) ? FEW_LAWS[c->v.i[I_NULL_SPACE]]
                                                        : LAWS[c->v.i[I_NULL_SPACE]][c->v.i[I_MODE]];
    bool tank = c->v.i[I_PASSIVITY] == 1;
    if (c->v.machine & (M_INSTANTIATED | M_INIT)) c->v.tank = r[R_TANK_INITIAL];  /* not yet run */
    c->valve = tank ? spend_valve(c, c->v.tank) : 1.0;
    law(in.arg, res, iw, w, 0);
    if (tank && r[R_PORT_POWER] > 0 && c->v.last_step > 0) {
        /* Over the next step (as long as the last), spend no more than is above tank_min:
         * the valve scales the variable part's power. */
        double budget = c->v.tank - r[R_TANK_MIN] +
                        store_valve(c, c->v.tank) * c->damper_power * c->v.last_step;
        if (r[R_PORT_POWER] * c->v.last_step > budget) {
            c->valve *= fmax(budget, 0.0) / (r[R_PORT_POWER] * c->v.last_step);
            law(in.arg, res, iw, w, 0);
        }
    }
    r[R_TANK_ENERGY] = c->v.tank;
    arm_avoidance(c, &in, tau);

    bool saturated = false;
    for (int j = 0; j < N_JOINTS; j++) {
        double t = tau[j], limit = r[R_TORQUE_LIMIT + j];
        if (c->v.last_step > 0) {
            double band = r[R_TORQUE_RATE_LIMIT] * c->v.last_step;
            t = clamp(t, c->v.tau_prev[j] - band, c->v.tau_prev[j] + band);
        }
        t = clamp(t, -limit, limit);
        c->clamped[j] = t != tau[j];
        saturated |= c->clamped[j];
        r[R_TAU + j] = t;
    }
    if (saturated) controller_log(c, ST_OK, "t = %g s: torque limited", c->v.time);
    c->v.b[B_SATURATED] = saturated;
    memcpy(&r[R_REF_POS], in.s.ref_pos, sizeof in.s.ref_pos);
    memcpy(&r[R_REF_QUAT], in.s.ref_quat, sizeof in.s.ref_quat);
    r[R_PHASE] = c->v.phase;
    /* the stiffness in use: K_P - (1 - valve) (K_P - K_min), as the law has it */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double pos = in.kp[N_TWIST * i + j], ori = in.kp[N_TWIST * (i + 3) + j + 3];
            r[R_STIFFNESS_POS + 3 * i + j] = pos - (1 - c->valve) * (pos - (i == j) * in.kmin[0]);
            r[R_STIFFNESS_ORI + 3 * i + j] = ori - (1 - c->valve) * (ori - (i == j) * in.kmin[1]);
        }
    c->outputs_valid = true;
    return ST_OK;
}

/* The whole-arm avoidance's share of the torque Jacobian: per column k (the unit seed k of
 * (q, dq)), the pushes' directions summed, then the kept sum's direction (arm_keep's, with
 * the seed's q part and that sum). */
static void arm_directions(Controller *c, const LawInput *in) {
    casadi_int iw[ARM_FWD_IW];
    double w[ARM_FWD_W], seed[2 * N_JOINTS] = {0};
    double params[N_ARM_PARAMS];
    for (int k = 0; k < 2 * N_JOINTS; k++) {
        double dpush[N_JOINTS] = {0}, column[N_JOINTS];
        double *res[1] = {column};
        seed[k] = 1.0;
        for (int o = 0; o < N_OBSTACLES; o++) {
            if (!c->v.b[B_OBSTACLE_ACTIVE + o]) continue;
            const double *arg[ARM_ARGS + 1];
            arm_input(c, in, o, params, arg);
            arg[ARM_ARGS] = seed;
            vic_arm_push_fwd(arg, res, iw, w, 0);
            for (int j = 0; j < N_JOINTS; j++) dpush[j] += column[j];
        }
        const double *arg[KEEP_FWD_ARGS];
        arg[KEEP_FWD_ARG_Q] = in->arg[LAW_ARG_Q];
        arg[KEEP_FWD_ARG_PROJECTOR] = c->schedule->projector;
        arg[KEEP_FWD_ARG_TAU] = c->arm_push;
        arg[KEEP_FWD_ARG_SEED] = seed;  /* its q part */
        arg[KEEP_FWD_ARG_DTAU] = dpush;
        KEEP_DIRECTIONS[c->v.i[I_MODE]](arg, res, iw, w, 0);
        seed[k] = 0.0;
        for (int j = 0; j < N_JOINTS; j++) c->dtau[N_JOINTS * k + j] += column[j];
    }
}

Status controller_torque_jacobian(Controller *c) {
    Status status = controller_outputs(c);
    if (status == ST_OK) status = check_mode(c);
    if (status != ST_OK) return status;
    LawInput in;
    law_input(c, &in);
    casadi_int iw[FWD_IW];
    double w[FWD_W], seed[2 * N_JOINTS] = {0};
    const double *arg[LAW_ARGS + 1];
    memcpy(arg, in.arg, sizeof in.arg);
    arg[LAW_ARGS] = seed;
    for (int k = 0; k < 2 * N_JOINTS; k++) {  /* column k: the unit seed k */
        double *res[1] = {&c->dtau[N_JOINTS * k]};
        seed[k] = 1.0;
        DIRECTIONS[c->v.i[I_NULL_SPACE]][c->v.i[I_MODE]](arg, res, iw, w, 0);
        seed[k] = 0.0;
    }
    if (c->arm_active) arm_directions(c, &in);
    for (int j = 0; j < N_JOINTS; j++)  /* a clamped torque does not move with the inputs */
        if (c->clamped[j])
            for (int k = 0; k < 2 * N_JOINTS; k++) c->dtau[N_JOINTS * k + j] = 0.0;
    return ST_OK;
}

Status controller_step(Controller *c, double time, double step) {
    if (!(step > 0) || !isfinite(step)) {
        controller_log(c, ST_ERROR, "communication step %g: must be > 0", step);
        return ST_ERROR;
    }
    if (fabs(time - c->v.time) > 1e-9 * fmax(1.0, fabs(time))) {
        controller_log(c, ST_ERROR, "doStep at t = %.17g s, but the FMU is at t = %.17g s", time,
                       c->v.time);
        return ST_ERROR;
    }
    Status status = controller_outputs(c);
    if (status != ST_OK) return status;
    /* Eq. (14): t_{k+1} = t_k + dt / (1 + e^2) * pauseflag, e the position error relative to
     * error_scale. The rate also scales the reference velocity of the next evaluation: a
     * reference that waits does not move. */
    double rate = 0.0, end = c->schedule->samples[c->schedule->n - 1].t;
    if (!c->v.b[B_PAUSE] && c->v.phase < end) {
        rate = 1.0;
        if (c->v.b[B_TIME_SCALING]) {
            double e2 = 0;
            for (int k = 0; k < 3; k++) e2 += c->error[k] * c->error[k];
            rate = 1.0 / (1.0 + e2 / (c->v.r[R_ERROR_SCALE] * c->v.r[R_ERROR_SCALE]));
        }
        c->v.phase = fmin(c->v.phase + step * rate, end);
    }
    c->v.phase_rate = rate;
    if (c->v.i[I_PASSIVITY] == 1) {
        /* dT/dt = sigma (de^T D de + returned power) - spent power: the tank stores what the
         * damper dissipates and what the robot gives back to the variable part, up to
         * tank_max (beyond it, both are left to the damper), and pays what the part puts in */
        double power = c->v.r[R_PORT_POWER];
        c->v.tank += step * (store_valve(c, c->v.tank) * (c->damper_power + fmax(-power, 0.0)) -
                             fmax(power, 0.0));
    }
    memcpy(c->v.escape, c->escape, sizeof c->v.escape);
    c->v.arm_activation = c->arm_activation;
    follow_mouth(c, step);
    memcpy(c->v.tau_prev, &c->v.r[R_TAU], sizeof c->v.tau_prev);
    c->v.last_step = step;
    c->v.time = time + step;
    c->outputs_valid = false;
    return ST_OK;
}
