/* What the FMI 2.0 wrappers of vic's FMUs share (fmu_src/fmi2.c, plant/fmu_src/fmi2.c): the
 * logger callback, and the functions neither FMU supports, which log through
 * fmi2_not_supported (each wrapper defines it: logs through the instance, returns fmi2Error). */
#ifndef VIC_FMI2_COMMON_H
#define VIC_FMI2_COMMON_H

#include "fmi2Functions.h"

#include "fmu_common.h"

#define FMI2_NAME_SIZE 256

typedef struct {
    fmi2CallbackFunctions functions;
    char name[FMI2_NAME_SIZE];
} Fmi2Callbacks;

/* A copy of the importer's callbacks and the instance name (NULL if out of memory). */
Fmi2Callbacks *fmi2_callbacks_new(const fmi2CallbackFunctions *functions, const char *name);
/* A Logger (fmu_common.h) over the importer's logger; env: the Fmi2Callbacks. */
void fmi2_log(void *env, Status status, const char *category, const char *message);

fmi2Status fmi2_not_supported(fmi2Component c, const char *function);

#endif
