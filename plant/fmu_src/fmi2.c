/* FMI 2.0 co-simulation wrapper around plant_fmu.c (docs/plant-fmu.md). A Real element's
 * value reference is its offset in the instance's real array. */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_common.h"

#include "plant_fmu.h"

#define P ((PlantFmu *)c)
#define CHECK(allowed, name)                                                   \
    do {                                                                       \
        if (!c) return fmi2Error;                                              \
        if (plant_fmu_check(P, (allowed), name) != ST_OK) return fmi2Error;    \
    } while (0)
#define ANY (M_INSTANTIATED | M_INIT | M_STEP | M_TERMINATED)

fmi2Status fmi2_not_supported(fmi2Component c, const char *function) {
    if (c) plant_fmu_log(P, ST_ERROR, "%s is not supported", function);
    return fmi2Error;
}

static fmi2Status null_array(PlantFmu *p) {
    plant_fmu_log(p, ST_ERROR, "a value reference or value array is NULL");
    return fmi2Error;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[]) {
    CHECK(ANY, "fmi2SetDebugLogging");
    return (fmi2Status)log_set_categories(&P->log, loggingOn, n, categories);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)visible; (void)resources;
    if (!functions || !functions->logger) return NULL;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, PLANT_TOKEN) != 0) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "vic_plant is a co-simulation FMU with another GUID");
        return NULL;
    }
    Fmi2Callbacks *cb = fmi2_callbacks_new(functions, name);
    if (!cb) return NULL;
    PlantFmu *p = plant_fmu_new(fmi2_log, cb, loggingOn);
    if (!p) free(cb);
    return p;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    void *cb = P->log.env;
    plant_fmu_free(P);
    free(cb);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK(M_INSTANTIATED, "fmi2SetupExperiment");
    plant_fmu_start_time(P, startTime);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK(M_INSTANTIATED, "fmi2EnterInitializationMode");
    P->v.machine = M_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK(M_INIT, "fmi2ExitInitializationMode");
    return (fmi2Status)plant_fmu_exit_initialization(P);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK(M_STEP, "fmi2Terminate");
    P->v.machine = M_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK(ANY, "fmi2Reset");
    plant_fmu_reset(P);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    CHECK(ANY, "fmi2GetReal");
    if (nvr && (!vr || !value)) return null_array(P);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first;
        const VarInfo *var = plant_fmu_variable2(P, vr[n], &first);
        if (!var || plant_fmu_get(P, var, first, 1, &value[n]) != ST_OK) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    CHECK(M_INSTANTIATED | M_INIT | M_STEP, "fmi2SetReal");
    if (nvr && (!vr || !value)) return null_array(P);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first;
        const VarInfo *var = plant_fmu_variable2(P, vr[n], &first);
        if (!var || plant_fmu_set(P, var, first, 1, &value[n]) != ST_OK) return fmi2Error;
    }
    return fmi2OK;
}

/* Types this FMU has no variables of: nothing to get or set. */
#define NO_VARIABLES(get, set, type)                                                          \
    fmi2Status get(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, type value[]) { \
        (void)vr; (void)value;                                                                 \
        return nvr == 0 ? fmi2OK : fmi2_not_supported(c, #get " (no variables of this type)"); \
    }                                                                                          \
    fmi2Status set(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,                 \
                   const type value[]) {                                                       \
        (void)vr; (void)value;                                                                 \
        return nvr == 0 ? fmi2OK : fmi2_not_supported(c, #set " (no variables of this type)"); \
    }
NO_VARIABLES(fmi2GetInteger, fmi2SetInteger, fmi2Integer)
NO_VARIABLES(fmi2GetBoolean, fmi2SetBoolean, fmi2Boolean)
NO_VARIABLES(fmi2GetString, fmi2SetString, fmi2String)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK(ANY, "fmi2GetFMUstate");
    if (!state) return null_array(P);
    return (fmi2Status)plant_fmu_get_state(P, state);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CHECK(ANY, "fmi2SetFMUstate");
    return (fmi2Status)plant_fmu_set_state(P, state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)c;
    plant_fmu_free_state(state);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state;
    CHECK(ANY, "fmi2SerializedFMUstateSize");
    if (!size) return null_array(P);
    *size = plant_fmu_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte out[],
                                 size_t size) {
    CHECK(ANY, "fmi2SerializeFMUstate");
    return (fmi2Status)plant_fmu_serialize(P, state, (unsigned char *)out, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte in[], size_t size,
                                   fmi2FMUstate *state) {
    CHECK(ANY, "fmi2DeSerializeFMUstate");
    return (fmi2Status)plant_fmu_deserialize(P, (const unsigned char *)in, size, state);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[],
                                        size_t nUnknown, const fmi2ValueReference known[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)unknown; (void)nUnknown; (void)known; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return fmi2_not_supported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real time, fmi2Real step,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(M_STEP, "fmi2DoStep");
    return (fmi2Status)plant_fmu_step(P, time, step);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK(ANY, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime || !value) return fmi2Discard;
    *value = plant_fmu_time(P);
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK(ANY, "fmi2GetBooleanStatus");
    if (s != fmi2Terminated || !value) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}
