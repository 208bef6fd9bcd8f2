/* The runner's loop in C: the state shared by loop.c (the FMI side of a step) and
 * pybullet_steps.c (the PyBullet plant's side, through Python's C API). */
#ifndef VIC_LOOP_H
#define VIC_LOOP_H

#include <stddef.h>
#include <stdint.h>

/* vic/cosim/clearance.c's clearance_measure: the whole arm's clearance from spheres. */
typedef void (*Measure)(const void *arm, size_t n, const double *q, size_t k,
                        const double *centres, const double *radii, double ceiling,
                        double *best, int64_t *which);

/* Any FMI function, cast to its own type where it is called. */
typedef void (*Function)(void);

/* One FMU instance: its FMI version, functions and the value arrays it is driven with. */
typedef struct {
    int fmi; /* 3 or 2 */
    void *instance;
    Function set_real, get_real, set_bool, get_bool, do_step;
    const unsigned *real_in_vr, *real_out_vr, *bool_in_vr, *bool_out_vr;
    size_t n_real_in_vr, n_real_out_vr, n_bool_in_vr, n_bool_out_vr; /* references */
    double *real_in, *real_out; /* values */
    void *bool_in, *bool_out;   /* FMI 3: bool, FMI 2: int */
    size_t n_real_in, n_real_out, n_bool_in, n_bool_out;
} Unit;

/* Where a step's numbers go in the row (vic/cosim/row.py). */
typedef struct {
    size_t width, state, applied, outputs, saturated, paused, contact, n_contact;
} Row;

typedef struct {
    Unit controller, plant; /* plant.instance NULL: the plant is stepped by the caller */
    Row row;
    size_t n_joints;
    size_t state_at;  /* where q then dq start in the controller's real inputs */
    size_t tau_at;    /* where tau starts in the controller's real outputs */
    const double *peak_torque; /* (N) N m: the plant's clip (the plant FMU's redone for the row) */
    int jacobi;       /* 1: the plant steps on the torque of the last exchange */
    int from_zero;    /* Jacobi: the first exchange gives 0 for every input (FMPy's masters) */
    const double *zeros; /* (2N) what the controller is given at step 0 from zero */
    double step;      /* s */
    double *held;     /* (N) Jacobi: the torque of the last exchange */
    double *applied;  /* (N) the torque the plant applied (clipped) in the last step */
    long long pending; /* loop_pybullet: the step whose doStep is still to make, or -1 */
    int failed;       /* 1 controller, 2 plant: which unit refused (worse than a warning) */
    /* loop_pybullet: the joint state (2N) the caller read, the block's scripted inputs
     * (loop_inputs), whether the last torque was clipped */
    double *state; /* written by pybullet_steps.c */
    const double *script;
    const unsigned char *flags, *changed, *paused;
    int clipped;
    /* loop_near: the solid obstacles, measured from the joint state to tell the caller
     * whether the arm can be touching one (measure NULL: not measured, always) */
    Measure measure;
    const void *arm;        /* measure's arm */
    size_t n_solid;
    const double *solid_centres; /* the block's (n, n_solid, 3) m (loop_inputs) */
    const double *solid_radii;   /* (n_solid) m */
    double near;            /* m: a clearance below it may be a touch */
    double *solid_clearance; /* (n_solid) m: work space */
    int64_t *solid_part;    /* (n_solid) work space */
    /* loop_pybullet_steps (pybullet_steps.c): the block's events (loop_inputs), the joint
     * damping (N) N m s/rad or NULL, the steps of its last call whose torque was clipped,
     * the contact reads so far, and why its last call ended */
    const unsigned char *events;
    const double *damping;
    long long clipped_steps, contact_reads;
    int ended;
} Loop;

/* pybullet_steps.c's events of a step (loop_inputs' `events`, a bit mask): Python acts
 * before the step (the head or a solid obstacle moves) or after it (the ghosts are drawn). */
enum { EVENT_BEFORE = 1, EVENT_AFTER = 2 };

/* Why loop_pybullet_steps ended (Loop.ended): the block or an event, a refusal of the
 * controller (`failed`), a torque that is not finite (the plant refuses it), a signal. */
enum { ENDED_EVENT = 0, ENDED_FAILED = 1, ENDED_NOT_FINITE = 2, ENDED_STOP = 3 };

int loop_pybullet(Loop *L, long long k, size_t b, double *row);
int loop_exchange(Loop *L, long long k, int paused, double *row);
int loop_near(const Loop *L, size_t b);

#endif
