/* The stiffness schedule: read from the file vic/learning/schedule.py writes, interpolated
 * in time. See docs/learning.md for the format and docs/fmu.md for its use. Its columns
 * (Sample) and its online block (Online) are in generated/contract.h. */
#ifndef VIC_SCHEDULE_H
#define VIC_SCHEDULE_H

#include <stddef.h>

#include "generated/contract.h"

typedef struct {
    size_t n;              /* samples */
    int r;                 /* latent dimension */
    double projector[N_TWIST * N_TWIST];  /* Omega Omega^+, row-major */
    Online online;         /* what Eqs. (12)-(13) need to recompute K_P and K_D */
    Sample *samples;
} Schedule;

/* Read a schedule; on failure return NULL and write the reason into `error`. */
Schedule *schedule_load(const char *path, char *error, size_t error_size);
void schedule_free(Schedule *schedule);

/* Interpolate linearly in time t (s), clamped to the schedule's span. Linear interpolation
 * keeps K_P symmetric positive definite (a convex combination); the quaternion is
 * interpolated on the nearer cover and normalised. `*hint` is the caller's: the interval
 * of its last call (0 at first), tried first and then its successor (the phase moves on by
 * less than a sample a step), before a binary search. */
void schedule_sample(const Schedule *schedule, double t, size_t *hint, Sample *out);

#endif
