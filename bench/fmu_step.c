/* Time one controller step (what fmi3DoStep does: schedule interpolation, the torque law,
 * limits, the phase update) for several configurations, side by side in one run.
 * Usage: fmu_step SCHEDULE [STEPS] */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "controller.h"

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static double run(const char *schedule, int mode, bool online, int obstacles, int passivity,
                  int null_space, bool mouth, long steps) {
    Controller *c = controller_new(NULL, NULL, NULL, false);
    controller_set_schedule(c, schedule);
    c->v.i[I_MODE] = mode;
    c->v.i[I_PASSIVITY] = passivity;
    c->v.i[I_NULL_SPACE] = null_space % 2;
    c->v.b[B_AVOID_ARM] = null_space == 2;  /* 2: the kinematic projector and avoid_arm */
    c->v.b[B_ONLINE_STIFFNESS] = online;
    const double home[7] = {0, -1.9, 0, 3.1, 0, 0, 0};
    for (int k = 0; k < obstacles; k++) {
        c->v.r[R_OBSTACLE_X + k] = 0.5;
        c->v.r[R_OBSTACLE_Y + k] = 0.05 * k;
        c->v.r[R_OBSTACLE_Z + k] = 0.1;
        c->v.b[B_OBSTACLE_ACTIVE + k] = true;
    }
    c->v.machine = M_INIT;
    if (controller_exit_initialization(c) != ST_OK) {
        fprintf(stderr, "cannot load %s\n", schedule);
        exit(1);
    }
    /* fresh inputs every step, as from a plant: made before the clock starts (their sines
       would cost a third of a mode-0 step), TABLE sets cycled */
    enum { TABLE = 1024 };
    static double q[TABLE][7], dq[TABLE][7], mouth_y[TABLE];
    for (int n = 0; n < TABLE; n++) {
        for (int j = 0; j < 7; j++) {
            q[n][j] = home[j] + 1e-3 * sin(1e-3 * n + j);
            dq[n][j] = 1e-2 * cos(1e-3 * n + j);
        }
        mouth_y[n] = 0.04 * sin(1e-3 * n);
    }
    if (mouth) c->v.b[B_MOUTH_ACTIVE] = true;  /* the reference follows the moving mouth */
    double t0 = now(), sink = 0;
    for (long n = 0; n < steps; n++) {
        const int k = (int)(n % TABLE);
        for (int j = 0; j < 7; j++) {
            c->v.r[R_Q + j] = q[k][j];
            c->v.r[R_DQ + j] = dq[k][j];
        }
        if (mouth) c->v.r[R_MOUTH_Y] = mouth_y[k];
        c->outputs_valid = false;
        controller_step(c, c->v.time, 1e-3);
        sink += c->v.r[R_TAU];
    }
    double per_step = (now() - t0) / steps;
    if (getenv("VIC_BENCH_TANK")) fprintf(stderr, "tank %g valve %g\n", c->v.tank, c->valve);
    if (!isfinite(sink)) fprintf(stderr, "non-finite torque\n");
    controller_free(c);
    return per_step;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s SCHEDULE [STEPS]\n", argv[0]);
        return 2;
    }
    long steps = argc > 2 ? atol(argv[2]) : 100000;
    struct { const char *name; int mode; bool online; int obstacles, passivity, null_space;
             bool mouth; }
    cases[] = {
        {"mode 0, gravity compensation", 0, false, 0, 0, 0, false},
        {"mode 1, schedule K_P", 1, false, 0, 0, 0, false},
        {"mode 1, online K_P (Eqs. 12-13 in C)", 1, true, 0, 0, 0, false},
        {"mode 2, 2 obstacles, schedule K_P", 2, false, 2, 0, 0, false},
        {"mode 2, 2 obstacles, online K_P", 2, true, 2, 0, 0, false},
        {"mode 2, 2 obstacles, tank", 2, false, 2, 1, 0, false},
        {"mode 2, 2 obstacles, dynamic projector", 2, false, 2, 0, 1, false},
        {"mode 2, 2 obstacles, tank, dynamic projector", 2, false, 2, 1, 1, false},
        {"mode 2, 1 obstacle, whole-arm avoidance", 2, false, 1, 0, 2, false},
        {"mode 2, 2 obstacles, whole-arm avoidance", 2, false, 2, 0, 2, false},
        {"mode 2, 8 obstacles, whole-arm avoidance", 2, false, 8, 0, 2, false},
        {"mode 2, 2 obstacles, the mouth moving every step", 2, false, 2, 0, 0, true},
    };
    enum { CASES = sizeof cases / sizeof cases[0], ROUNDS = 7 };
    double times[CASES][ROUNDS];
    run(argv[1], 2, false, 2, 0, 0, false, steps / 4);  /* warm up caches and the CPU clock */
    for (int round = 0; round < ROUNDS; round++)  /* interleaved, so noise hits all alike */
        for (int k = 0; k < CASES; k++)
            times[k][round] = run(argv[1], cases[k].mode, cases[k].online, cases[k].obstacles,
                                  cases[k].passivity, cases[k].null_space, cases[k].mouth,
                                  steps);
    /* per case its name, then us per step of each round, in round order (bench/fmu_step.py
       makes the table) */
    for (int k = 0; k < CASES; k++) {
        printf("%s", cases[k].name);
        for (int round = 0; round < ROUNDS; round++) printf("\t%.4f", 1e6 * times[k][round]);
        printf("\n");
    }
    return 0;
}
