/* The plant: a serial arm under joint torques and a wrench at its TCP (docs/plant-fmu.md),
 * its forward dynamics generated from the URDF (generated/plant_dynamics.c). Independent of
 * FMI. Each Plant owns all its state: values only, so a copy is a saved state. */
#ifndef VIC_PLANT_H
#define VIC_PLANT_H

#include <stdbool.h>

#include "generated/plant_contract.h"

typedef struct {
    double q[PLANT_JOINTS];        /* rad: the state */
    double dq[PLANT_JOINTS];       /* rad/s */
    double tau[PLANT_JOINTS];      /* N m, commanded (input; clipped at the peak torques) */
    double wrench[PLANT_WRENCH];   /* N, N m: force then moment at the TCP, base frame (input) */
    double damping[PLANT_JOINTS];  /* N m s/rad, viscous joint damping */
    double gravity[3];             /* m/s^2, base frame */
    double stop_stiffness;         /* N m/rad, the joint-limit stops' spring beyond a limit */
    double stop_damping;           /* N m s/rad, their damper beyond a limit */
    double internal_step;          /* s, the longest sub-step of a communication step */
    double time;                   /* s */
    bool saturated[PLANT_JOINTS];  /* the commanded torque was clipped in the last sub-step */
} Plant;

/* At rest at q0, no input, no damping, the contract's gravity, stops and sub-step. */
void plant_start(Plant *p, const double q0[PLANT_JOINTS]);

/* Advance by h (s) in equal semi-implicit Euler sub-steps no longer than internal_step, the
 * inputs held; false (the state as it was) if h or internal_step is not positive or the
 * state would not be finite. */
bool plant_do_step(Plant *p, double h);

/* The TCP's position (m) and orientation (w, x, y, z), base frame. */
void plant_tcp_pose(const Plant *p, double pos[PLANT_POS], double quat[PLANT_QUAT]);

#endif
