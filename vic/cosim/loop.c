/* The runner's step in C (vic/cosim/loop.py, vic/cosim/runner.py): the FMI calls of a step,
 * the exchange between the two units and the step's row, without Python between them.
 *
 * The FMUs stay standard FMUs: this helper calls the FMI functions of the libraries FMPy
 * loaded, through the pointers the runner hands it, on the value arrays the runner's unit
 * objects own (vic.cosim.fmu.FmuController, vic.cosim.fmu_plant.FmuPlant). It makes the
 * same calls with the same values in the same order as the Python loop it replaces, so a
 * run gives the same rows bit for bit.
 *
 * The entry points (loop.h):
 *   loop_block       a block of steps, both units FMUs (the plant FMU): one call per block;
 *   loop_pybullet    the controller's part of one step with the PyBullet plant (stepped by
 *                    pybullet_steps.c): the state into the row, the previous step's doStep,
 *                    the inputs, the outputs, the row's controller fields and the clipped
 *                    torque (Jacobi: the inputs, then loop_exchange after the plant's step),
 *                    the inputs of a block set once by loop_inputs;
 *   loop_near        after the PyBullet plant's step: whether the arm may touch a solid
 *                    obstacle (the whole arm's clearance, so its contacts need reading);
 *   loop_finish      the last step's doStep.
 */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"
#include "loop.h"

enum { OK = 0, FAILED = 1 };

static int set_real(const Unit *u) {
    if (u->fmi == 3)
        return ((fmi3SetFloat64TYPE *)u->set_real)(u->instance, u->real_in_vr, u->n_real_in_vr,
                                                   u->real_in, u->n_real_in);
    return ((fmi2SetRealTYPE *)u->set_real)(u->instance, u->real_in_vr, u->n_real_in_vr,
                                            u->real_in);
}

static int get_real(const Unit *u) {
    if (u->fmi == 3)
        return ((fmi3GetFloat64TYPE *)u->get_real)(u->instance, u->real_out_vr, u->n_real_out_vr,
                                                   u->real_out, u->n_real_out);
    return ((fmi2GetRealTYPE *)u->get_real)(u->instance, u->real_out_vr, u->n_real_out_vr,
                                            u->real_out);
}

static int set_bool(const Unit *u) {
    if (u->fmi == 3)
        return ((fmi3SetBooleanTYPE *)u->set_bool)(u->instance, u->bool_in_vr, u->n_bool_in_vr,
                                                   (const fmi3Boolean *)u->bool_in, u->n_bool_in);
    return ((fmi2SetBooleanTYPE *)u->set_bool)(u->instance, u->bool_in_vr, u->n_bool_in_vr,
                                               (const fmi2Boolean *)u->bool_in);
}

static int get_bool(const Unit *u) {
    if (u->fmi == 3)
        return ((fmi3GetBooleanTYPE *)u->get_bool)(u->instance, u->bool_out_vr, u->n_bool_out_vr,
                                                   (fmi3Boolean *)u->bool_out, u->n_bool_out);
    return ((fmi2GetBooleanTYPE *)u->get_bool)(u->instance, u->bool_out_vr, u->n_bool_out_vr,
                                               (fmi2Boolean *)u->bool_out);
}

static int do_step(const Unit *u, double t, double h) {
    if (u->fmi == 3) {
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        return ((fmi3DoStepTYPE *)u->do_step)(u->instance, t, h, true, &event, &terminate,
                                              &early, &last);
    }
    return ((fmi2DoStepTYPE *)u->do_step)(u->instance, t, h, 1);
}

static bool truth(const Unit *u, const void *values, size_t i) {
    return u->fmi == 3 ? ((const fmi3Boolean *)values)[i] : ((const fmi2Boolean *)values)[i];
}

/* The step's Boolean inputs (one byte each) into the unit's array. */
static void copy_bools(const Unit *u, const unsigned char *flags) {
    for (size_t j = 0; j < u->n_bool_in; j++) {
        if (u->fmi == 3)
            ((fmi3Boolean *)u->bool_in)[j] = flags[j] != 0;
        else
            ((fmi2Boolean *)u->bool_in)[j] = flags[j] != 0;
    }
}

/* Worse than a warning (OK and Warning are 0 and 1 in both versions). */
static bool refused(int status) { return status > 1; }

/* The controller's inputs of the step: the script's (`script`, every real input) with the
 * plant's joint state `state` (2N) in its place; set, with the Booleans if they changed. */
static int send(Loop *L, const double *script, const double *state,
                const unsigned char *flags, bool changed) {
    Unit *c = &L->controller;
    memcpy(c->real_in, script, c->n_real_in * sizeof(double));
    memcpy(c->real_in + L->state_at, state, 2 * L->n_joints * sizeof(double));
    if (refused(set_real(c))) return FAILED;
    if (changed) {
        copy_bools(c, flags);
        if (refused(set_bool(c))) return FAILED;
    }
    return OK;
}

static int receive(Loop *L) {
    const Unit *c = &L->controller;
    return refused(get_real(c)) || refused(get_bool(c)) ? FAILED : OK;
}

/* Jacobi, before step 0: the torque the plant steps on first, the controller's at the start
 * state (or 0, from zero). */
static int initial_exchange(Loop *L) {
    if (L->from_zero) {
        memset(L->held, 0, L->n_joints * sizeof(double));
        return OK;
    }
    if (receive(L)) return FAILED;
    memcpy(L->held, L->controller.real_out + L->tau_at, L->n_joints * sizeof(double));
    return OK;
}

/* `tau` (N) clipped at the peak torques into `applied`: 1 if that changed it, else 0. */
static int clip(Loop *L, const double *tau) {
    for (size_t j = 0; j < L->n_joints; j++) {
        double v = tau[j], limit = L->peak_torque[j];
        L->applied[j] = v > limit ? limit : (v < -limit ? -limit : v);
    }
    return memcmp(L->applied, tau, L->n_joints * sizeof(double)) != 0;
}

/* One step of the plant FMU on torque `tau` (N) and `wrench` (6, or NULL: none) at time t;
 * `applied` gets the torque after the peak-torque clip. 1 if it clipped, -1 if refused. */
static int step_plant(Loop *L, const double *tau, const double *wrench, double t) {
    Unit *p = &L->plant;
    size_t n = L->n_joints;
    memcpy(p->real_in, tau, n * sizeof(double));
    if (wrench != NULL) memcpy(p->real_in + n, wrench, 6 * sizeof(double));
    if (refused(set_real(p)) || refused(do_step(p, t, L->step)) || refused(get_real(p)))
        return -1;
    return clip(L, tau);
}

/* The controller's fields of a row: its outputs, its saturation, the pause flag, no contact. */
static void write_controller(const Loop *L, double *row, bool paused) {
    const Unit *c = &L->controller;
    memcpy(row + L->row.outputs, c->real_out, c->n_real_out * sizeof(double));
    row[L->row.saturated] = truth(c, c->bool_out, 0) ? 1.0 : 0.0;
    row[L->row.paused] = paused ? 1.0 : 0.0;
    for (size_t j = 0; j < L->row.n_contact; j++) row[L->row.contact + j] = 0.0;
}

/* Steps first .. first + n - 1 with the plant FMU, a row each into `rows` (n, width).
 * `script` (n, controller real inputs), `flags` (n, controller Boolean inputs), `changed`
 * and `paused` (n): the scripted inputs; `wrench` (n, 6) or NULL: the pushes at the TCP.
 * Returns the steps done: n, or fewer if a unit refused (`failed` says which). */
size_t loop_block(Loop *L, long long first, size_t n, const double *script,
                  const unsigned char *flags, const unsigned char *changed,
                  const unsigned char *paused, const double *wrench, double *rows) {
    Unit *c = &L->controller;
    const Unit *p = &L->plant;
    size_t nj = L->n_joints, n_in = c->n_real_in, n_b = c->n_bool_in;
    for (size_t i = 0; i < n; i++) {
        long long k = first + (long long)i;
        double t = (double)k * L->step, *row = rows + i * L->row.width;
        const double *w = wrench == NULL ? NULL : wrench + 6 * i;
        memcpy(row + L->row.state, p->real_out, 2 * nj * sizeof(double)); /* the plant's */
        const double *given = L->from_zero && k == 0 ? L->zeros : p->real_out;
        if (send(L, script + i * n_in, given, flags + i * n_b, changed[i])) goto controller;
        int clipped;
        if (L->jacobi) { /* every unit steps on the values of the last exchange */
            if (k == 0 && initial_exchange(L)) goto controller;
            clipped = step_plant(L, L->held, w, t);
            if (clipped < 0) goto plant;
            if (refused(do_step(c, t, L->step)) || receive(L)) goto controller;
            memcpy(L->held, c->real_out + L->tau_at, nj * sizeof(double));
        } else { /* the torque of the present state, then both step */
            if (receive(L)) goto controller;
            clipped = step_plant(L, c->real_out + L->tau_at, w, t);
            if (clipped < 0) goto plant;
            if (refused(do_step(c, t, L->step))) goto controller;
        }
        memcpy(row + L->row.applied, L->applied, nj * sizeof(double));
        write_controller(L, row, paused[i]);
        if (clipped) row[L->row.saturated] = 1.0;
        continue;
    controller:
        L->failed = 1;
        return i;
    plant:
        L->failed = 2;
        return i;
    }
    return n;
}

/* The block of scripted inputs loop_pybullet takes its steps' inputs from (as loop_block's),
 * the solid obstacles' centres (n, n_solid, 3) m at its steps (NULL without any) and its
 * steps' events for loop_pybullet_steps (n, EVENT_ bits). */
void loop_inputs(Loop *L, const double *script, const unsigned char *flags,
                 const unsigned char *changed, const unsigned char *paused,
                 const double *solid_centres, const unsigned char *events) {
    L->script = script;
    L->flags = flags;
    L->changed = changed;
    L->paused = paused;
    L->solid_centres = solid_centres;
    L->events = events;
}

/* Whether the arm, at the joint state the caller read into `state` after the plant's step of
 * row b of the block, may be touching a solid obstacle: its clearance from one (every
 * collision shape, clearance.c) is below `near`, or it is not measured. 1 or 0. */
int loop_near(const Loop *L, size_t b) {
    if (L->n_solid == 0) return 0;
    if (L->measure == NULL) return 1;
    for (size_t j = 0; j < L->n_joints; j++)
        if (!isfinite(L->state[j])) return 1; /* not known to be clear */
    L->measure(L->arm, 1, L->state, L->n_solid, L->solid_centres + 3 * L->n_solid * b,
               L->solid_radii, L->near, L->solid_clearance, L->solid_part);
    for (size_t o = 0; o < L->n_solid; o++)
        if (!(L->solid_clearance[o] >= L->near)) return 1;
    return 0;
}

/* The controller's part of step k (row b of the block of loop_inputs), the PyBullet plant
 * stepped by the caller after this call on `applied`: the joint state the caller read into
 * `state` goes into `row`; Gauss-Seidel: the doStep of the step before (still pending), this
 * step's inputs, its outputs into `row`, and the plant's torque is the controller's tau.
 * Jacobi: the inputs only (at step 0 the initial exchange), the plant's torque is `held`,
 * and loop_exchange follows the plant's step. From zero, step 0's controller is given
 * q = dq = 0. The torque is clipped at the peak torques into `applied` and the row, as the
 * plant clips it (vic.plant.arm.ArmPlant.step). Returns 1 if the clip changed it, 0 if not,
 * -1 if the controller refused, -2 if the torque is not finite (the plant refuses it). */
int loop_pybullet(Loop *L, long long k, size_t b, double *row) {
    Unit *c = &L->controller;
    size_t nj = L->n_joints;
    memcpy(row + L->row.state, L->state, 2 * nj * sizeof(double));
    if (L->pending >= 0) {
        double t = (double)L->pending * L->step;
        L->pending = -1;
        if (refused(do_step(c, t, L->step))) goto failed;
    }
    const double *given = L->from_zero && k == 0 ? L->zeros : L->state;
    if (send(L, L->script + b * c->n_real_in, given, L->flags + b * c->n_bool_in,
             L->changed[b]))
        goto failed;
    const double *tau = L->held;
    if (L->jacobi) {
        if (k == 0 && initial_exchange(L)) goto failed;
    } else {
        if (receive(L)) goto failed;
        write_controller(L, row, L->paused[b]);
        L->pending = k;
        tau = c->real_out + L->tau_at;
    }
    for (size_t j = 0; j < nj; j++)
        if (!isfinite(tau[j])) return -2;
    L->clipped = clip(L, tau);
    memcpy(row + L->row.applied, L->applied, nj * sizeof(double));
    if (L->clipped) row[L->row.saturated] = 1.0;
    return L->clipped;
failed:
    L->failed = 1;
    return -1;
}

/* Jacobi, after the plant's step k: the controller's step, its outputs into `row` and its
 * torque into `held` for the next step. 0, or 1 if the controller refused. */
int loop_exchange(Loop *L, long long k, int paused, double *row) {
    Unit *c = &L->controller;
    if (refused(do_step(c, (double)k * L->step, L->step)) || receive(L)) {
        L->failed = 1;
        return FAILED;
    }
    memcpy(L->held, c->real_out + L->tau_at, L->n_joints * sizeof(double));
    write_controller(L, row, paused);
    if (L->clipped) row[L->row.saturated] = 1.0;
    return OK;
}

/* The doStep still pending after loop_pybullet's last step. 0, or 1 if refused. */
int loop_finish(Loop *L) {
    if (L->pending < 0) return OK;
    double t = (double)L->pending * L->step;
    L->pending = -1;
    if (refused(do_step(&L->controller, t, L->step))) {
        L->failed = 1;
        return FAILED;
    }
    return OK;
}
