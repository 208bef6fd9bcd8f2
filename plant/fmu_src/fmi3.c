/* FMI 3.0 co-simulation wrapper around plant_fmu.c (docs/plant-fmu.md). */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmi3_unsupported.h"

#include "plant_fmu.h"

#define P ((PlantFmu *)instance)
#define CHECK(allowed, name)                                                     \
    do {                                                                         \
        if (!instance) return fmi3Error;                                         \
        if (plant_fmu_check(P, (allowed), name) != ST_OK) return fmi3Error;      \
    } while (0)
#define ANY (M_INSTANTIATED | M_INIT | M_STEP | M_TERMINATED)

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Callbacks;

static void log_fmi3(void *env, Status status, const char *category, const char *message) {
    Callbacks *cb = env;
    cb->log(cb->env, (fmi3Status)status, category, message);
}

fmi3Status fmi3_not_supported(fmi3Instance instance, const char *function) {
    if (instance) plant_fmu_log(P, ST_ERROR, "%s is not supported", function);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t n,
                               const fmi3String categories[]) {
    CHECK(ANY, "fmi3SetDebugLogging");
    return (fmi3Status)log_set_categories(&P->log, loggingOn, n, categories);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)name; (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)required;
    (void)nRequired; (void)intermediateUpdate;
    if (!token || strcmp(token, PLANT_TOKEN) != 0) {
        if (log) log(env, fmi3Error, "logStatusError", "instantiation token does not match");
        return NULL;
    }
    if (eventModeUsed) {
        if (log) log(env, fmi3Error, "logStatusError", "event mode is not supported");
        return NULL;
    }
    Callbacks *cb = malloc(sizeof *cb);
    if (!cb) return NULL;
    cb->env = env;
    cb->log = log;
    PlantFmu *p = plant_fmu_new(log ? log_fmi3 : NULL, cb, loggingOn);
    if (!p) free(cb);
    return p;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (!instance) return;
    void *cb = P->log.env;
    plant_fmu_free(P);
    free(cb);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK(M_INSTANTIATED, "fmi3EnterInitializationMode");
    plant_fmu_start_time(P, startTime);
    P->v.machine = M_INIT;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK(M_INIT, "fmi3ExitInitializationMode");
    return (fmi3Status)plant_fmu_exit_initialization(P);
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    CHECK(M_STEP, "fmi3Terminate");
    P->v.machine = M_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    CHECK(ANY, "fmi3Reset");
    plant_fmu_reset(P);
    return fmi3OK;
}

static fmi3Status null_array(PlantFmu *p) {
    plant_fmu_log(p, ST_ERROR, "a value reference or value array is NULL");
    return fmi3Error;
}

static fmi3Status too_few(PlantFmu *p) {
    plant_fmu_log(p, ST_ERROR, "nValues does not match the variables' sizes");
    return fmi3Error;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues) {
    CHECK(ANY, "fmi3GetFloat64");
    if ((nvr && !vr) || (nValues && !values)) return null_array(P);
    size_t k = 0;
    for (size_t n = 0; n < nvr; n++) {
        if (vr[n] == 0) {  /* time */
            if (k + 1 > nValues) return too_few(P);
            values[k++] = plant_fmu_time(P);
            continue;
        }
        unsigned first, count;
        const VarInfo *var = plant_fmu_variable3(P, vr[n], &first, &count);
        if (!var) return fmi3Error;
        if (k + count > nValues) return too_few(P);
        if (plant_fmu_get(P, var, first, count, &values[k]) != ST_OK) return fmi3Error;
        k += count;
    }
    return k == nValues ? fmi3OK : too_few(P);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    CHECK(M_INSTANTIATED | M_INIT | M_STEP, "fmi3SetFloat64");
    if ((nvr && !vr) || (nValues && !values)) return null_array(P);
    size_t k = 0;
    for (size_t n = 0; n < nvr; n++) {
        unsigned first, count;
        const VarInfo *var = plant_fmu_variable3(P, vr[n], &first, &count);
        if (!var) return fmi3Error;
        if (k + count > nValues) return too_few(P);
        if (plant_fmu_set(P, var, first, count, &values[k]) != ST_OK) return fmi3Error;
        k += count;
    }
    return k == nValues ? fmi3OK : too_few(P);
}

NO_VARIABLES(fmi3GetInt32, fmi3SetInt32, fmi3Int32)
NO_VARIABLES(fmi3GetBoolean, fmi3SetBoolean, fmi3Boolean)
NO_VARIABLES(fmi3GetString, fmi3SetString, fmi3String)

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state) {
    CHECK(ANY, "fmi3GetFMUState");
    if (!state) return null_array(P);
    return (fmi3Status)plant_fmu_get_state(P, state);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state) {
    CHECK(ANY, "fmi3SetFMUState");
    return (fmi3Status)plant_fmu_set_state(P, state);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state) {
    (void)instance;
    plant_fmu_free_state(state);
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size) {
    (void)state;
    CHECK(ANY, "fmi3SerializedFMUStateSize");
    if (!size) return null_array(P);
    *size = plant_fmu_state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte out[],
                                 size_t size) {
    CHECK(ANY, "fmi3SerializeFMUState");
    return (fmi3Status)plant_fmu_serialize(P, state, (unsigned char *)out, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte in[], size_t size,
                                   fmi3FMUState *state) {
    CHECK(ANY, "fmi3DeserializeFMUState");
    return (fmi3Status)plant_fmu_deserialize(P, (const unsigned char *)in, size, state);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return fmi3_not_supported(instance, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 time, fmi3Float64 step,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(M_STEP, "fmi3DoStep");
    Status status = plant_fmu_step(P, time, step);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = plant_fmu_time(P);
    return (fmi3Status)status;
}
