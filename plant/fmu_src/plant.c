/* The plant's integration (plant.h; docs/plant-fmu.md). */
#include "plant.h"

#include <math.h>
#include <string.h>

#include "generated/plant_dynamics.h"

static const double LOWER[PLANT_JOINTS] = PLANT_LOWER;
static const double UPPER[PLANT_JOINTS] = PLANT_UPPER;
static const double EFFORT[PLANT_JOINTS] = PLANT_EFFORT;

void plant_start(Plant *p, const double q0[PLANT_JOINTS]) {
    memset(p, 0, sizeof *p);
    memcpy(p->q, q0, sizeof p->q);
    memcpy(p->gravity, &START_R[R_GRAVITY], sizeof p->gravity);
    p->stop_stiffness = START_R[R_STOP_STIFFNESS];
    p->stop_damping = START_R[R_STOP_DAMPING];
    p->internal_step = START_R[R_INTERNAL_STEP];
}

/* The joint torques that act over a sub-step of h: the command clipped, the damping, and the
 * stops beyond a limit, whose spring k and damper d act on the sub-step's new velocity dq' =
 * dq + h ddq (implicit, so stable however stiff: a light wrist would not be under an
 * explicit 1e4 N m/rad): tau_stop = -k e - (d + h k) dq - h (d + h k) ddq, the last term
 * moved to the left, onto M's diagonal (`implicit`). e: how far beyond the limit. */
static void acting_torque(Plant *p, double h, double tau[PLANT_JOINTS],
                          double implicit[PLANT_JOINTS]) {
    for (int j = 0; j < PLANT_JOINTS; j++) {
        double t = fmax(-EFFORT[j], fmin(EFFORT[j], p->tau[j]));
        p->saturated[j] = t != p->tau[j];
        t -= p->damping[j] * p->dq[j];
        double beyond = p->q[j] > UPPER[j] ? p->q[j] - UPPER[j]
                      : p->q[j] < LOWER[j] ? p->q[j] - LOWER[j] : 0.0;
        double spring = p->stop_stiffness, damper = p->stop_damping + h * spring;
        implicit[j] = beyond != 0.0 ? h * damper : 0.0;
        if (beyond != 0.0) t -= spring * beyond + damper * p->dq[j];
        tau[j] = t;
    }
}

static bool sub_step(Plant *p, double h) {
    double tau[PLANT_JOINTS], implicit[PLANT_JOINTS], ddq[PLANT_JOINTS], w[PLANT_W];
    casadi_int iw[PLANT_IW];
    acting_torque(p, h, tau, implicit);
    const double *arg[] = {p->q, p->dq, tau, p->wrench, implicit, p->gravity};
    double *res[] = {ddq};
    plant_acceleration(arg, res, iw, w, 0);
    bool finite = true;
    for (int j = 0; j < PLANT_JOINTS; j++) {
        p->dq[j] += h * ddq[j];  /* semi-implicit: the new velocity moves q */
        p->q[j] += h * p->dq[j];
        finite = finite && isfinite(p->q[j]) && isfinite(p->dq[j]);
    }
    return finite;  /* (plant_do_step puts the state back if not) */
}

bool plant_do_step(Plant *p, double h) {
    if (!(h > 0.0) || !(p->internal_step > 0.0) || !isfinite(h)) return false;
    double steps = ceil(h / p->internal_step - 1e-9);  /* a step of exactly k sub-steps: k */
    if (steps > PLANT_MAX_SUB_STEPS) return false;
    double sub = h / steps;
    Plant start = *p;
    for (double k = 0.0; k < steps; k += 1.0) {
        if (!sub_step(p, sub)) {
            *p = start;
            return false;
        }
    }
    p->time = start.time + h;
    return true;
}

void plant_tcp_pose(const Plant *p, double pos[PLANT_POS], double quat[PLANT_QUAT]) {
    double w[PLANT_W];
    casadi_int iw[PLANT_IW];
    const double *arg[] = {p->q};
    double *res[] = {pos, quat};
    plant_tcp(arg, res, iw, w, 0);
}
