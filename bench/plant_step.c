/* Time the plant FMU's doStep of 1 ms in C (model_step of plant_fmu.c: the generated forward dynamics,
 * the stops, semi-implicit Euler), at several sub-step counts, side by side in one run.
 * Usage: plant_step [STEPS] */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "model.h"
#include "plant_fmu.h"

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* us per 1 ms doStep with internal_step = 1 ms / sub_steps, under a PD torque that holds the
 * start pose (fresh inputs every step, as from a controller). */
static double run(int sub_steps, long steps) {
    PlantFmu *p = model_new(NULL, NULL, NULL, false);
    p->v.r[R_INTERNAL_STEP] = 1e-3 / sub_steps;
    p->v.machine = M_INIT;
    model_exit_initialization(p);
    double t0 = now(), sink = 0;
    for (long n = 0; n < steps; n++) {
        for (int j = 0; j < PLANT_JOINTS; j++)
            p->v.r[R_TAU + j] = 50.0 * (START_R[R_Q0 + j] - p->v.plant.q[j]) -
                                5.0 * p->v.plant.dq[j] + 1e-3 * sin(1e-3 * n + j);
        if (model_step(p, p->v.plant.time, 1e-3) != ST_OK) {
            fprintf(stderr, "doStep failed at step %ld\n", n);
            exit(1);
        }
        sink += p->v.plant.q[0];
    }
    double us = (now() - t0) / steps * 1e6;
    if (!isfinite(sink)) fprintf(stderr, "not finite\n");
    model_free(p);
    return us;
}

int main(int argc, char **argv) {
    long steps = argc > 1 ? atol(argv[1]) : 100000;
    const int subs[] = {1, 2, 4};
    const int rounds = 5;
    double all[3][5];
    for (int r = 0; r < rounds; r++)
        for (int k = 0; k < 3; k++)  /* alternated: the machine's noise spreads evenly */
            all[k][r] = run(subs[k], steps);
    /* per sub-step count, us per doStep of each round (bench/plant_step.py makes the table) */
    for (int k = 0; k < 3; k++) {
        printf("%d", subs[k]);
        for (int r = 0; r < rounds; r++) printf("\t%.4f", all[k][r]);
        printf("\n");
    }
    return 0;
}
