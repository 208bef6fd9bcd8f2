/* The plant FMU's instance: the Plant (plant.h) behind the FMU's variables and state machine,
 * independent of the FMI version: plant/fmu_src/fmi3.c and fmi2.c are thin wrappers around
 * it (docs/plant-fmu.md). Each instance owns all its state; no globals. */
#ifndef VIC_PLANT_FMU_H
#define VIC_PLANT_FMU_H

#include "fmu_common.h"
#include "plant.h"

/* What makes up an instance's state: values only, so a copy is a saved FMU state. */
typedef struct {
    Plant plant;
    double r[PLANT_N_REAL];  /* the parameters and inputs as set (vic.plant.contract) */
    double start_time;       /* s */
    Machine machine;
} PlantValues;

typedef struct {
    PlantValues v;
    Log log;
} PlantFmu;

PlantFmu *plant_fmu_new(Logger logger, void *env, bool logging_on);
void plant_fmu_free(PlantFmu *p);
void plant_fmu_reset(PlantFmu *p);
void plant_fmu_log(const PlantFmu *p, Status status, const char *format, ...);

/* ST_ERROR (logged) unless the instance is in one of the Machine states in `allowed`. */
Status plant_fmu_check(PlantFmu *p, unsigned allowed, const char *function);

/* The variable an FMI 3 value reference names (all its elements: *first = 0, *count its
 * count; or one element, SCALAR_BASE + offset), or an FMI 2 one (an offset: one element);
 * NULL, logged, if none. */
const VarInfo *plant_fmu_variable3(PlantFmu *p, unsigned vr, unsigned *first, unsigned *count);
const VarInfo *plant_fmu_variable2(PlantFmu *p, unsigned vr, unsigned *first);

/* Elements first..first+n-1 of a variable. Outputs are the plant's state (before
 * initialization ends: at rest at q0); set refuses outputs, parameters once initialized,
 * values that are not finite or below a parameter's minimum, and changes nothing then. */
Status plant_fmu_get(PlantFmu *p, const VarInfo *var, unsigned first, unsigned n, double *x);
Status plant_fmu_set(PlantFmu *p, const VarInfo *var, unsigned first, unsigned n,
                     const double *x);

void plant_fmu_start_time(PlantFmu *p, double time);
Status plant_fmu_exit_initialization(PlantFmu *p);
Status plant_fmu_step(PlantFmu *p, double time, double h);
double plant_fmu_time(const PlantFmu *p);

/* FMU states: a PlantValues copy (allocated if *state is NULL), serialized as
 * PLANT_STATE_MAGIC followed by its bytes. */
#define PLANT_STATE_MAGIC "vicplant"
Status plant_fmu_get_state(PlantFmu *p, void **state);
Status plant_fmu_set_state(PlantFmu *p, const void *state);
void plant_fmu_free_state(void **state);
size_t plant_fmu_state_size(void);
Status plant_fmu_serialize(PlantFmu *p, const void *state, unsigned char *out, size_t size);
Status plant_fmu_deserialize(PlantFmu *p, const unsigned char *in, size_t size, void **state);

#endif
