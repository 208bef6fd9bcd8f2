/* FMI 2.0 co-simulation wrapper around controller.c (docs/fmu.md). Value references are
 * per type: a Float64 element's is its offset in the instance's real array. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_common.h"

#include "controller.h"

#define C ((Controller *)c)
#define CHECK(allowed, name)                                                   \
    do {                                                                       \
        if (!c) return fmi2Error;                                              \
        if (controller_check(C, (allowed), name) != ST_OK) return fmi2Error;   \
    } while (0)
#define ANY (M_INSTANTIATED | M_INIT | M_STEP | M_TERMINATED)
#define SETTABLE (M_INSTANTIATED | M_INIT | M_STEP)

fmi2Status fmi2_not_supported(fmi2Component c, const char *function) {
    if (c) controller_log(C, ST_ERROR, "%s is not supported", function);
    return fmi2Error;
}

static fmi2Status null_array(Controller *c) {
    controller_log(c, ST_ERROR, "a value reference or value array is NULL");
    return fmi2Error;
}

/* The variable of `type` whose elements include offset `vr`, or NULL (logged). */
static const VarInfo *lookup(Controller *c, fmi2ValueReference vr, VarType type) {
    for (size_t k = 0; k < N_VARIABLES; k++) {
        const VarInfo *var = &VARIABLES[k];
        if (var->type == type && vr >= var->offset && vr < var->offset + var->count) return var;
    }
    controller_log(c, ST_ERROR, "value reference %u is not a variable of this type", vr);
    return NULL;
}

/* p past `prefix` if it starts with it, else p. */
static const char *skip(const char *p, const char *prefix) {
    size_t n = strlen(prefix);
    return strncmp(p, prefix, n) == 0 ? p + n : p;
}

/* A file: URI (FMI 2 resource location) as a path with a trailing '/'. */
static void uri_to_path(const char *uri, char *out, size_t size) {
    out[0] = '\0';
    if (!uri) return;
    const char *p = skip(uri, "file://");
    if (p == uri) p = skip(uri, "file:");
    if (strncmp(p, "localhost/", strlen("localhost/")) == 0) p += strlen("localhost");
    size_t k = 0;
    for (; *p && k + 2 < size; p++) {
        unsigned hex;
        if (*p == '%' && sscanf(p + 1, "%2x", &hex) == 1) {
            out[k++] = (char)hex;
            p += 2;
        } else {
            out[k++] = *p;
        }
    }
    if (k > 0 && out[k - 1] != '/') out[k++] = '/';
    out[k] = '\0';
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[]) {
    CHECK(ANY, "fmi2SetDebugLogging");
    return (fmi2Status)controller_set_logging(C, loggingOn, n, categories);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, VIC_TOKEN) != 0) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "vic_controller is a co-simulation FMU with another GUID");
        return NULL;
    }
    Fmi2Callbacks *cb = fmi2_callbacks_new(functions, name);
    if (!cb) return NULL;
    char path[SCHEDULE_PATH_SIZE];
    uri_to_path(resources, path, sizeof path);
    Controller *ctl = controller_new(path, fmi2_log, cb, loggingOn);
    if (!ctl) free(cb);
    return ctl;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    void *cb = C->log.env;
    controller_free(C);
    free(cb);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK(M_INSTANTIATED, "fmi2SetupExperiment");
    C->v.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK(M_INSTANTIATED, "fmi2EnterInitializationMode");
    C->v.machine = M_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK(M_INIT, "fmi2ExitInitializationMode");
    return (fmi2Status)controller_exit_initialization(C);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK(M_STEP, "fmi2Terminate");
    C->v.machine = M_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK(ANY, "fmi2Reset");
    controller_reset(C);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    CHECK(ANY, "fmi2GetReal");
    if (nvr && (!vr || !value)) return null_array(C);
    for (size_t n = 0; n < nvr; n++) {
        const VarInfo *var = lookup(C, vr[n], T_FLOAT64);
        if (!var || controller_get_real(C, var, vr[n] - var->offset, &value[n], 1) != ST_OK)
            return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    CHECK(SETTABLE, "fmi2SetReal");
    if (nvr && (!vr || !value)) return null_array(C);
    for (size_t n = 0; n < nvr; n++) {
        const VarInfo *var = lookup(C, vr[n], T_FLOAT64);
        if (!var || controller_check_set(C, var) != ST_OK ||
            controller_set_real(C, var, vr[n] - var->offset, &value[n], 1) != ST_OK)
            return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    CHECK(ANY, "fmi2GetInteger");
    if (nvr && (!vr || !value)) return null_array(C);
    for (size_t n = 0; n < nvr; n++) {
        if (!lookup(C, vr[n], T_INT32)) return fmi2Error;
        value[n] = C->v.i[vr[n]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    CHECK(SETTABLE, "fmi2SetInteger");
    if (nvr && (!vr || !value)) return null_array(C);
    for (size_t n = 0; n < nvr; n++) {
        const VarInfo *var = lookup(C, vr[n], T_INT32);
        if (!var || controller_check_set(C, var) != ST_OK ||
            controller_set_integer(C, var, vr[n] - var->offset, value[n]) != ST_OK)
            return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    CHECK(ANY, "fmi2GetBoolean");
    if (nvr && (!vr || !value)) return null_array(C);
    for (size_t n = 0; n < nvr; n++) {
        const VarInfo *var = lookup(C, vr[n], T_BOOLEAN);
        if (!var) return fmi2Error;
        if (var->causality == C_OUTPUT && C->v.machine != M_INSTANTIATED &&
            controller_outputs(C) != ST_OK)
            return fmi2Error;
        value[n] = C->v.b[vr[n]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    CHECK(SETTABLE, "fmi2SetBoolean");
    if (nvr && (!vr || !value)) return null_array(C);
    for (size_t n = 0; n < nvr; n++) {
        const VarInfo *var = lookup(C, vr[n], T_BOOLEAN);
        if (!var || controller_check_set(C, var) != ST_OK) return fmi2Error;
        C->v.b[vr[n]] = value[n] != fmi2False;
        C->outputs_valid = false;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    CHECK(ANY, "fmi2GetString");
    if (nvr && (!vr || !value)) return null_array(C);
    for (size_t n = 0; n < nvr; n++) {
        if (!lookup(C, vr[n], T_STRING)) return fmi2Error;
        value[n] = C->v.schedule;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    CHECK(M_INSTANTIATED | M_INIT, "fmi2SetString");
    if (nvr && (!vr || !value)) return null_array(C);
    for (size_t n = 0; n < nvr; n++) {
        const VarInfo *var = lookup(C, vr[n], T_STRING);
        if (!var || controller_check_set(C, var) != ST_OK ||
            controller_set_schedule(C, value[n]) != ST_OK)
            return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK(ANY, "fmi2GetFMUstate");
    if (!state) return null_array(C);
    return (fmi2Status)controller_get_state(C, state);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CHECK(ANY, "fmi2SetFMUstate");
    return (fmi2Status)controller_set_state(C, state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)c;
    controller_free_state(state);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state;
    CHECK(ANY, "fmi2SerializedFMUstateSize");
    if (!size) return null_array(C);
    *size = controller_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte out[], size_t size) {
    CHECK(ANY, "fmi2SerializeFMUstate");
    return (fmi2Status)controller_serialize_state(C, state, (unsigned char *)out, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate *state) {
    CHECK(ANY, "fmi2DeSerializeFMUstate");
    return (fmi2Status)controller_deserialize_state(C, (const unsigned char *)in, size,
                                                       state);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[],
                                        size_t nUnknown, const fmi2ValueReference known[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    CHECK(M_INIT | M_STEP, "fmi2GetDirectionalDerivative");
    if ((nUnknown && (!unknown || !dvUnknown)) || (nKnown && (!known || !dvKnown)))
        return null_array(C);
    if (controller_torque_jacobian(C) != ST_OK) return fmi2Error;
    for (size_t u = 0; u < nUnknown; u++) {
        if (unknown[u] < R_TAU || unknown[u] >= R_TAU + N_JOINTS) {
            controller_log(C, ST_ERROR, "directional derivatives are provided of tau only");
            return fmi2Error;
        }
        double sum = 0;
        for (size_t k = 0; k < nKnown; k++) {
            double d;
            if (controller_torque_derivative(C, unknown[u] - R_TAU, known[k], &d) != ST_OK)
                return fmi2Error;
            sum += d * dvKnown[k];
        }
        dvUnknown[u] = sum;
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real time, fmi2Real step,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(M_STEP, "fmi2DoStep");
    return (fmi2Status)controller_step(C, time, step);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK(ANY, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = C->v.time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK(ANY, "fmi2GetBooleanStatus");
    if (s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}
