/* Generated from vic/controller/contract.py by `vic-run codegen`; do not edit. */
#ifndef VIC_CONTRACT_H
#define VIC_CONTRACT_H

#include <stdbool.h>

#include "fmu_common.h"

#define N_JOINTS 7
#define N_MODES 3
#define N_TWIST (2 * 3)  /* linear over angular */
#define N_OBSTACLES 8
#define FEW_OBSTACLES 2
/* the C2 smoothstep's coefficients of s^3, s^4, s^5 (law.py) */
#define SMOOTHSTEP_3 10.0
#define SMOOTHSTEP_4 -15.0
#define SMOOTHSTEP_5 6.0
#define MOUTH_SETTLE 6.638352067993812
/* An obstacle: a column of the law's obstacle matrix. */
#define OBSTACLE_ROW 5
#define OBSTACLE_X 0
#define OBSTACLE_Y 1
#define OBSTACLE_Z 2
#define OBSTACLE_RADIUS 3
#define OBSTACLE_ACTIVE 4

#define VIC_TOKEN "{3192e59b-f07c-5d97-a375-39586907b491}"
/* FMI 3 value references of the scalar interface: a type's base + offset */
#define SCALAR_BASE_FLOAT64 1000000u
#define SCALAR_BASE_INT32 2000000u
#define SCALAR_BASE_BOOLEAN 3000000u
#define SCALAR_BASE_STRING 4000000u

#define I_MODE 0
#define B_ONLINE_STIFFNESS 0
#define B_TIME_SCALING 1
#define R_K_POS_MIN 0
#define R_K_POS_MAX 1
#define R_K_ORI_MIN 2
#define R_K_ORI_MAX 3
#define R_NULL_STIFFNESS_POS 4
#define R_NULL_STIFFNESS_ARM 5
#define R_NULL_STIFFNESS_ORI 6
#define R_NULL_DAMPING_POS 7
#define R_NULL_DAMPING_ORI 8
#define R_K_AVOID 9
#define R_AVOID_DISTANCE 10
#define R_WRIST_DAMPING 11
#define R_SELF_MOTION_DAMPING 12
#define R_SELF_MOTION_DECAY 13
#define R_ERROR_SCALE 14
#define R_TORQUE_LIMIT 15  /* torque_limit[7] */
#define R_TORQUE_RATE_LIMIT 22
#define I_NULL_SPACE 1
#define B_AVOID_ESCAPE 2
#define B_AVOID_ARM 3
#define R_K_AVOID_ARM 23
#define R_AVOID_DISTANCE_ARM 24
#define R_GLASS_RADIUS 25
#define R_GLASS_HEIGHT 26
#define R_GLASS_OFFSET 27
#define R_GLASS_AXIS_X 28
#define R_GLASS_AXIS_Y 29
#define R_GLASS_AXIS_Z 30
#define I_PASSIVITY 2
#define R_TANK_INITIAL 31
#define R_TANK_MIN 32
#define R_MOUTH_BLEND 33
#define R_TANK_MAX 34
#define R_TANK_VALVE 35
#define S_SCHEDULE 0
#define R_Q 36  /* q[7] */
#define R_DQ 43  /* dq[7] */
#define B_PAUSE 4
#define R_OBSTACLE_X 50  /* obstacle.x[8] */
#define R_OBSTACLE_Y 58  /* obstacle.y[8] */
#define R_OBSTACLE_Z 66  /* obstacle.z[8] */
#define R_OBSTACLE_RADIUS 74  /* obstacle.radius[8] */
#define B_OBSTACLE_ACTIVE 5  /* obstacle.active[8] */
#define R_MOUTH_X 82
#define R_MOUTH_Y 83
#define R_MOUTH_Z 84
#define B_MOUTH_ACTIVE 13
#define R_TAU 85  /* tau[7] */
#define R_EE_POS 92  /* ee_pos[3] */
#define R_EE_QUAT 95  /* ee_quat[4] */
#define R_REF_POS 99  /* ref_pos[3] */
#define R_REF_QUAT 102  /* ref_quat[4] */
#define R_FORCE 106  /* force[3] */
#define R_MOMENT 109  /* moment[3] */
#define R_TAU_NULL 112  /* tau_null[7] */
#define R_PHASE 119
#define R_STIFFNESS_POS 120  /* stiffness_pos[9] */
#define R_STIFFNESS_ORI 129  /* stiffness_ori[9] */
#define R_LAMBDA 138  /* lambda[8] */
#define R_ALPHA 146  /* alpha[8] */
#define R_ARM_DISTANCE 154  /* arm_distance[8] */
#define R_ARM_PART 162  /* arm_part[8] */
#define R_TANK_ENERGY 170
#define R_PORT_POWER 171
#define B_SATURATED 14

#define N_REAL 172
#define N_INTEGER 3
#define N_BOOLEAN 15

/* VarInfo (fmu_common.h); min, max: an Int32's range, which the FMU checks */
#define N_VARIABLES 68
static const VarInfo VARIABLES[N_VARIABLES] = {
    {1, T_INT32, 0, 1, C_PARAMETER, "mode", 0, 2},
    {2, T_BOOLEAN, 0, 1, C_PARAMETER, "online_stiffness", 0, 0},
    {3, T_BOOLEAN, 1, 1, C_PARAMETER, "time_scaling", 0, 0},
    {4, T_FLOAT64, 0, 1, C_PARAMETER, "k_pos_min", 0, 0},
    {5, T_FLOAT64, 1, 1, C_PARAMETER, "k_pos_max", 0, 0},
    {6, T_FLOAT64, 2, 1, C_PARAMETER, "k_ori_min", 0, 0},
    {7, T_FLOAT64, 3, 1, C_PARAMETER, "k_ori_max", 0, 0},
    {8, T_FLOAT64, 4, 1, C_PARAMETER, "null_stiffness_pos", 0, 0},
    {9, T_FLOAT64, 5, 1, C_PARAMETER, "null_stiffness_arm", 0, 0},
    {10, T_FLOAT64, 6, 1, C_PARAMETER, "null_stiffness_ori", 0, 0},
    {11, T_FLOAT64, 7, 1, C_PARAMETER, "null_damping_pos", 0, 0},
    {12, T_FLOAT64, 8, 1, C_PARAMETER, "null_damping_ori", 0, 0},
    {13, T_FLOAT64, 9, 1, C_PARAMETER, "k_avoid", 0, 0},
    {14, T_FLOAT64, 10, 1, C_PARAMETER, "avoid_distance", 0, 0},
    {15, T_FLOAT64, 11, 1, C_PARAMETER, "wrist_damping", 0, 0},
    {16, T_FLOAT64, 12, 1, C_PARAMETER, "self_motion_damping", 0, 0},
    {17, T_FLOAT64, 13, 1, C_PARAMETER, "self_motion_decay", 0, 0},
    {18, T_FLOAT64, 14, 1, C_PARAMETER, "error_scale", 0, 0},
    {19, T_FLOAT64, 15, 7, C_PARAMETER, "torque_limit", 0, 0},
    {20, T_FLOAT64, 22, 1, C_PARAMETER, "torque_rate_limit", 0, 0},
    {21, T_INT32, 1, 1, C_PARAMETER, "null_space", 0, 1},
    {22, T_BOOLEAN, 2, 1, C_PARAMETER, "avoid_escape", 0, 0},
    {23, T_BOOLEAN, 3, 1, C_PARAMETER, "avoid_arm", 0, 0},
    {24, T_FLOAT64, 23, 1, C_PARAMETER, "k_avoid_arm", 0, 0},
    {25, T_FLOAT64, 24, 1, C_PARAMETER, "avoid_distance_arm", 0, 0},
    {26, T_FLOAT64, 25, 1, C_PARAMETER, "glass_radius", 0, 0},
    {27, T_FLOAT64, 26, 1, C_PARAMETER, "glass_height", 0, 0},
    {28, T_FLOAT64, 27, 1, C_PARAMETER, "glass_offset", 0, 0},
    {29, T_FLOAT64, 28, 1, C_PARAMETER, "glass_axis_x", 0, 0},
    {30, T_FLOAT64, 29, 1, C_PARAMETER, "glass_axis_y", 0, 0},
    {31, T_FLOAT64, 30, 1, C_PARAMETER, "glass_axis_z", 0, 0},
    {32, T_INT32, 2, 1, C_PARAMETER, "passivity", 0, 1},
    {33, T_FLOAT64, 31, 1, C_PARAMETER, "tank_initial", 0, 0},
    {34, T_FLOAT64, 32, 1, C_PARAMETER, "tank_min", 0, 0},
    {35, T_FLOAT64, 33, 1, C_PARAMETER, "mouth_blend", 0, 0},
    {36, T_FLOAT64, 34, 1, C_PARAMETER, "tank_max", 0, 0},
    {37, T_FLOAT64, 35, 1, C_PARAMETER, "tank_valve", 0, 0},
    {38, T_STRING, 0, 1, C_PARAMETER, "schedule", 0, 0},
    {39, T_FLOAT64, 36, 7, C_INPUT, "q", 0, 0},
    {40, T_FLOAT64, 43, 7, C_INPUT, "dq", 0, 0},
    {41, T_BOOLEAN, 4, 1, C_INPUT, "pause", 0, 0},
    {42, T_FLOAT64, 50, 8, C_INPUT, "obstacle.x", 0, 0},
    {43, T_FLOAT64, 58, 8, C_INPUT, "obstacle.y", 0, 0},
    {44, T_FLOAT64, 66, 8, C_INPUT, "obstacle.z", 0, 0},
    {45, T_FLOAT64, 74, 8, C_INPUT, "obstacle.radius", 0, 0},
    {46, T_BOOLEAN, 5, 8, C_INPUT, "obstacle.active", 0, 0},
    {47, T_FLOAT64, 82, 1, C_INPUT, "mouth.x", 0, 0},
    {48, T_FLOAT64, 83, 1, C_INPUT, "mouth.y", 0, 0},
    {49, T_FLOAT64, 84, 1, C_INPUT, "mouth.z", 0, 0},
    {50, T_BOOLEAN, 13, 1, C_INPUT, "mouth.active", 0, 0},
    {51, T_FLOAT64, 85, 7, C_OUTPUT, "tau", 0, 0},
    {52, T_FLOAT64, 92, 3, C_OUTPUT, "ee_pos", 0, 0},
    {53, T_FLOAT64, 95, 4, C_OUTPUT, "ee_quat", 0, 0},
    {54, T_FLOAT64, 99, 3, C_OUTPUT, "ref_pos", 0, 0},
    {55, T_FLOAT64, 102, 4, C_OUTPUT, "ref_quat", 0, 0},
    {56, T_FLOAT64, 106, 3, C_OUTPUT, "force", 0, 0},
    {57, T_FLOAT64, 109, 3, C_OUTPUT, "moment", 0, 0},
    {58, T_FLOAT64, 112, 7, C_OUTPUT, "tau_null", 0, 0},
    {59, T_FLOAT64, 119, 1, C_OUTPUT, "phase", 0, 0},
    {60, T_FLOAT64, 120, 9, C_OUTPUT, "stiffness_pos", 0, 0},
    {61, T_FLOAT64, 129, 9, C_OUTPUT, "stiffness_ori", 0, 0},
    {62, T_FLOAT64, 138, 8, C_OUTPUT, "lambda", 0, 0},
    {63, T_FLOAT64, 146, 8, C_OUTPUT, "alpha", 0, 0},
    {64, T_FLOAT64, 154, 8, C_OUTPUT, "arm_distance", 0, 0},
    {65, T_FLOAT64, 162, 8, C_OUTPUT, "arm_part", 0, 0},
    {66, T_FLOAT64, 170, 1, C_OUTPUT, "tank_energy", 0, 0},
    {67, T_FLOAT64, 171, 1, C_OUTPUT, "port_power", 0, 0},
    {68, T_BOOLEAN, 14, 1, C_OUTPUT, "saturated", 0, 0},
};

static const double START_R[] = {150.0, 1000.0, 0.5, 6.0, 100.0, 600.0, 0.5, 35.0, 0.03, 5.0, 0.05, 0.02, 0.05, 10.0, 0.02, 82.1, 109.5, 65.2, 31.2, 12.4, 12.4, 2.2, 5000.0, 60.0, 0.02, 0.0, 0.11, 0.05, 0.0, 0.0, 1.0, 0.5, 0.1, 0.5, 1.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
static const int START_I[] = {1, 0, 0};
static const bool START_B[] = {false, true, true, true, false, false, false, false, false, false, false, false, false, false, false};

/* The torque law's arguments and results, in order (vic/controller/law.py), and
 * the offsets of its parameter vector in the real array. */
#define LAW_ARGS 14
#define LAW_ARG_Q 0
#define LAW_ARG_DQ 1
#define LAW_ARG_REF_POS 2
#define LAW_ARG_REF_QUAT 3
#define LAW_ARG_REF_VEL 4
#define LAW_ARG_KP 5
#define LAW_ARG_KD 6
#define LAW_ARG_PROJECTOR 7
#define LAW_ARG_OBSTACLES 8
#define LAW_ARG_PARAMS 9
#define LAW_ARG_KMIN 10
#define LAW_ARG_VALVE 11
#define LAW_ARG_ESCAPE_LAST 12
#define LAW_ARG_ARM_ACTIVATION 13
#define LAW_RESULTS 12
#define LAW_RES_TAU 0
#define LAW_RES_WRENCH 1
#define LAW_RES_TAU_NULL 2
#define LAW_RES_LAMBDA 3
#define LAW_RES_ALPHA 4
#define LAW_RES_EE_POS 5
#define LAW_RES_EE_QUAT 6
#define LAW_RES_ERROR 7
#define LAW_RES_PORT_POWER 8
#define LAW_RES_DAMPER_POWER 9
#define LAW_RES_ESCAPE 10
#define LAW_RES_JACOBIAN 11
#define N_LAW_PARAMS 11
/* a law parameter: its array ('r' or 'b') and offset */
typedef struct { char array; unsigned offset; } LawParam;
static const LawParam LAW_PARAMS[N_LAW_PARAMS] = {{'r', R_NULL_STIFFNESS_POS}, {'r', R_NULL_STIFFNESS_ARM}, {'r', R_NULL_STIFFNESS_ORI}, {'r', R_NULL_DAMPING_POS}, {'r', R_NULL_DAMPING_ORI}, {'r', R_K_AVOID}, {'r', R_AVOID_DISTANCE}, {'r', R_WRIST_DAMPING}, {'r', R_SELF_MOTION_DAMPING}, {'b', B_AVOID_ESCAPE}, {'r', R_SELF_MOTION_DECAY}};
/* Whole-arm avoidance (law.py): one obstacle's push (arm_push), arguments and
 * results; the pushes' sum kept out of the task (arm_keep), its arguments. */
#define ARM_ARGS 6
#define ARM_ARG_Q 0
#define ARM_ARG_DQ 1
#define ARM_ARG_PROJECTOR 2
#define ARM_ARG_OBSTACLE 3
#define ARM_ARG_PARAMS 4
#define ARM_ARG_ESCAPE 5
#define ARM_RESULTS 4
#define ARM_RES_TAU 0
#define ARM_RES_DISTANCE 1
#define ARM_RES_PART 2
#define ARM_RES_ACTIVATION 3
#define KEEP_ARGS 3
#define KEEP_ARG_JACOBIAN 0
#define KEEP_ARG_PROJECTOR 1
#define KEEP_ARG_TAU 2
#define KEEP_FWD_ARGS 5
#define KEEP_FWD_ARG_Q 0
#define KEEP_FWD_ARG_PROJECTOR 1
#define KEEP_FWD_ARG_TAU 2
#define KEEP_FWD_ARG_SEED 3
#define KEEP_FWD_ARG_DTAU 4
#define N_ARM_PARAMS 8
static const unsigned ARM_PARAMS[N_ARM_PARAMS] = {R_K_AVOID_ARM, R_AVOID_DISTANCE_ARM, R_GLASS_RADIUS, R_GLASS_HEIGHT, R_GLASS_OFFSET, R_GLASS_AXIS_X, R_GLASS_AXIS_Y, R_GLASS_AXIS_Z};

/* A schedule sample: the columns of a sample line, as a struct and as an X-macro
 * X(name, first column, count) over them. */
typedef struct {
    double t;
    double ref_pos[3];
    double ref_quat[4];
    double ref_vel[6];
    double kp[36];  /* 6x6, row-major */
    double kd[36];  /* 6x6, row-major */
    double cov_pos[9];  /* 3x3, row-major */
    double cov_ori[9];  /* 3x3, row-major */
    double mouth_gain[9];  /* 3x3, row-major */
    double mouth_gain_rate[9];  /* 3x3, row-major */
} Sample;
#define SCHEDULE_WIDTH 122
#define SCHEDULE_COLUMNS(X) X(t, 0, 1) X(ref_pos, 1, 3) X(ref_quat, 4, 4) X(ref_vel, 8, 6) X(kp, 14, 36) X(kd, 50, 36) X(cov_pos, 86, 9) X(cov_ori, 95, 9) X(mouth_gain, 104, 9) X(mouth_gain_rate, 113, 9)
#define SCHEDULE_HEADER_LINES 7
#define SCHEDULE_VERSION 2

/* The schedule's `online` line, as a struct and as an X-macro X(name). */
typedef struct {
    double lambda_pos_min;
    double lambda_pos_max;
    double lambda_ori_min;
    double lambda_ori_max;
    double mass;
    double inertia;
    double zeta;
    double mouth_x;
    double mouth_y;
    double mouth_z;
} Online;
#define N_ONLINE 10
#define SCHEDULE_ONLINE(X) X(lambda_pos_min) X(lambda_pos_max) X(lambda_ori_min) X(lambda_ori_max) X(mass) X(inertia) X(zeta) X(mouth_x) X(mouth_y) X(mouth_z)

#endif
