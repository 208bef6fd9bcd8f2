/* The plant FMU's instance: the Plant (plant.h) behind the FMU's variables, state machine
 * and FMU states. plant_fmu.c implements the model interface (fmu_src/model.h) over it, which
 * the FMI 3 and 2 wrappers the controller's FMU has too call (docs/plant-fmu.md). Each
 * instance owns all its state; no globals. */
#ifndef VIC_PLANT_FMU_H
#define VIC_PLANT_FMU_H

#include "fmu_common.h"
#include "plant.h"

/* What makes up an instance's state: values only, so a copy is a saved FMU state
 * (serialized as PLANT_STATE_MAGIC and its bytes). */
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

#define PLANT_STATE_MAGIC "vicplant"

#endif
