/* The FMI 3.0 functions neither of vic's co-simulation FMUs supports, shared by their
 * wrappers (fmu_src/fmi3.c, plant/fmu_src/fmi3.c), each of which defines fmi3_not_supported:
 * it logs that `function` is not supported through the instance's log, returns fmi3Error. */
#ifndef VIC_FMI3_UNSUPPORTED_H
#define VIC_FMI3_UNSUPPORTED_H

#include "fmi3Functions.h"

fmi3Status fmi3_not_supported(fmi3Instance instance, const char *function);

/* Get and set of a type the FMU has no variables of. */
#define NO_VARIABLES(get, set, type)                                                        \
    fmi3Status get(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,        \
                   type values[], size_t nValues) {                                         \
        (void)vr; (void)values;                                                             \
        if (nvr == 0 && nValues == 0) return fmi3OK;                                        \
        return fmi3_not_supported(instance, #get " (no variables of this type)");           \
    }                                                                                       \
    fmi3Status set(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,        \
                   const type values[], size_t nValues) {                                   \
        (void)vr; (void)values;                                                             \
        if (nvr == 0 && nValues == 0) return fmi3OK;                                        \
        return fmi3_not_supported(instance, #set " (no variables of this type)");           \
    }

#endif
