/* The stiffness schedule: read from the file vic/learning/schedule.py writes, interpolated
 * in time. See docs/learning.md for the format and docs/fmu.md for its use. */
#ifndef VIC_SCHEDULE_H
#define VIC_SCHEDULE_H

#include <stddef.h>

#define SCHEDULE_WIDTH 104 /* numbers per sample: t ref_pos ref_quat ref_vel kp kd cov_pos cov_ori */

typedef struct {
    double t;
    double ref_pos[3], ref_quat[4], ref_vel[6];
    double kp[36], kd[36];   /* row-major 6x6 */
    double cov_pos[9], cov_ori[9];
} Sample;

typedef struct {
    size_t n;              /* samples */
    int r;                 /* latent dimension */
    double projector[36];  /* Omega Omega^+, row-major 6x6 */
    double online[7];      /* lambda_pos range, lambda_ori range, mass, inertia, zeta */
    Sample *samples;
} Schedule;

/* Read a schedule; on failure return NULL and write the reason into `error`. */
Schedule *schedule_load(const char *path, char *error, size_t error_size);
void schedule_free(Schedule *schedule);

/* Interpolate linearly in time t (s), clamped to the schedule's span. Linear interpolation
 * keeps K_P symmetric positive definite (a convex combination); the quaternion is
 * interpolated on the nearer cover and normalised. */
void schedule_sample(const Schedule *schedule, double t, Sample *out);

#endif
