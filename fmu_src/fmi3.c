/* FMI 3.0 co-simulation wrapper around a model (model.h): the controller's or the plant's
 * (docs/fmu.md, docs/plant-fmu.md). */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmi3_unsupported.h"

#include "model.h"

#define CHECK(allowed, name)                                                     \
    do {                                                                         \
        if (!instance) return fmi3Error;                                         \
        if (model_check(instance, (allowed), name) != ST_OK) return fmi3Error;   \
    } while (0)
#define ANY (M_INSTANTIATED | M_INIT | M_STEP | M_TERMINATED)
#define SETTABLE (M_INSTANTIATED | M_INIT | M_STEP)

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Callbacks;

static void log_fmi3(void *env, Status status, const char *category, const char *message) {
    Callbacks *cb = env;
    cb->log(cb->env, (fmi3Status)status, category, message);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3_not_supported(fmi3Instance instance, const char *function) {
    if (instance) log_message(model_log(instance), ST_ERROR, "%s is not supported", function);
    return fmi3Error;
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t n,
                               const fmi3String categories[]) {
    CHECK(ANY, "fmi3SetDebugLogging");
    return (fmi3Status)log_set_categories(model_log(instance), loggingOn, n, categories);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)name; (void)visible; (void)earlyReturnAllowed; (void)required; (void)nRequired;
    (void)intermediateUpdate;
    if (!token || strcmp(token, MODEL_TOKEN) != 0) {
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
    void *m = model_new(resourcePath, log ? log_fmi3 : NULL, cb, loggingOn);
    if (!m) free(cb);
    return m;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (!instance) return;
    void *cb = model_log(instance)->env;
    model_free(instance);
    free(cb);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK(M_INSTANTIATED, "fmi3EnterInitializationMode");
    model_set_start_time(instance, startTime);
    model_set_machine(instance, M_INIT);
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK(M_INIT, "fmi3ExitInitializationMode");
    return (fmi3Status)model_exit_initialization(instance);
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    CHECK(M_STEP, "fmi3Terminate");
    model_set_machine(instance, M_TERMINATED);
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    CHECK(ANY, "fmi3Reset");
    model_reset(instance);
    return fmi3OK;
}

/* Resolve a value reference of the given type (its elements first .. first + count - 1), or
 * log why not. */
static const VarInfo *lookup(void *m, fmi3ValueReference vr, VarType type, unsigned *first,
                             unsigned *count) {
    const VarInfo *var = model_variable3(m, vr, type, first, count);
    if (!var) log_message(model_log(m), ST_ERROR,
                          "value reference %u is not a variable of this type", vr);
    return var;
}

static fmi3Status null_array(void *m) {
    log_message(model_log(m), ST_ERROR, "a value reference or value array is NULL");
    return fmi3Error;
}

static fmi3Status too_few(void *m) {
    log_message(model_log(m), ST_ERROR, "nValues does not match the variables' sizes");
    return fmi3Error;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues) {
    CHECK(ANY, "fmi3GetFloat64");
    if ((nvr && !vr) || (nValues && !values)) return null_array(instance);
    size_t k = 0;
    for (size_t n = 0; n < nvr; n++) {
        if (vr[n] == 0) {  /* time */
            if (k + 1 > nValues) return too_few(instance);
            values[k++] = model_time(instance);
            continue;
        }
        unsigned first, count;
        const VarInfo *var = lookup(instance, vr[n], T_FLOAT64, &first, &count);
        if (!var) return fmi3Error;
        if (k + count > nValues) return too_few(instance);
        if (model_get_real(instance, var, first, count, &values[k]) != ST_OK) return fmi3Error;
        k += count;
    }
    return k == nValues ? fmi3OK : too_few(instance);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    CHECK(SETTABLE, "fmi3SetFloat64");
    if ((nvr && !vr) || (nValues && !values)) return null_array(instance);
    size_t k = 0;
    for (size_t n = 0; n < nvr; n++) {
        unsigned first, count;
        const VarInfo *var = lookup(instance, vr[n], T_FLOAT64, &first, &count);
        if (!var) return fmi3Error;
        if (k + count > nValues) return too_few(instance);
        if (model_set_real(instance, var, first, count, &values[k]) != ST_OK) return fmi3Error;
        k += count;
    }
    return k == nValues ? fmi3OK : too_few(instance);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nValues) {
    CHECK(ANY, "fmi3GetInt32");
    if ((nvr && !vr) || (nValues && !values)) return null_array(instance);
    size_t k = 0;
    for (size_t n = 0; n < nvr; n++) {
        unsigned first, count;
        const VarInfo *var = lookup(instance, vr[n], T_INT32, &first, &count);
        if (!var) return fmi3Error;
        if (k + count > nValues) return too_few(instance);
        for (unsigned e = first; e < first + count; e++) {
            int x;
            if (model_get_integer(instance, var, e, &x) != ST_OK) return fmi3Error;
            values[k++] = x;
        }
    }
    return k == nValues ? fmi3OK : too_few(instance);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues) {
    CHECK(SETTABLE, "fmi3SetInt32");
    if ((nvr && !vr) || (nValues && !values)) return null_array(instance);
    size_t k = 0;
    for (size_t n = 0; n < nvr; n++) {
        unsigned first, count;
        const VarInfo *var = lookup(instance, vr[n], T_INT32, &first, &count);
        if (!var) return fmi3Error;
        if (k + count > nValues) return too_few(instance);
        for (unsigned e = first; e < first + count; e++)
            if (model_set_integer(instance, var, e, values[k++]) != ST_OK) return fmi3Error;
    }
    return k == nValues ? fmi3OK : too_few(instance);
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues) {
    CHECK(ANY, "fmi3GetBoolean");
    if ((nvr && !vr) || (nValues && !values)) return null_array(instance);
    size_t k = 0;
    for (size_t n = 0; n < nvr; n++) {
        unsigned first, count;
        const VarInfo *var = lookup(instance, vr[n], T_BOOLEAN, &first, &count);
        if (!var) return fmi3Error;
        if (k + count > nValues) return too_few(instance);
        for (unsigned e = first; e < first + count; e++) {
            bool x;
            if (model_get_boolean(instance, var, e, &x) != ST_OK) return fmi3Error;
            values[k++] = x;
        }
    }
    return k == nValues ? fmi3OK : too_few(instance);
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues) {
    CHECK(SETTABLE, "fmi3SetBoolean");
    if ((nvr && !vr) || (nValues && !values)) return null_array(instance);
    size_t k = 0;
    for (size_t n = 0; n < nvr; n++) {
        unsigned first, count;
        const VarInfo *var = lookup(instance, vr[n], T_BOOLEAN, &first, &count);
        if (!var) return fmi3Error;
        if (k + count > nValues) return too_few(instance);
        for (unsigned e = first; e < first + count; e++)
            if (model_set_boolean(instance, var, e, values[k++]) != ST_OK) return fmi3Error;
    }
    return k == nValues ? fmi3OK : too_few(instance);
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3String values[], size_t nValues) {
    CHECK(ANY, "fmi3GetString");
    if ((nvr && !vr) || (nValues && !values)) return null_array(instance);
    if (nvr != nValues) return too_few(instance);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first, count;
        const VarInfo *var = lookup(instance, vr[n], T_STRING, &first, &count);
        if (!var || model_get_string(instance, var, &values[n]) != ST_OK) return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t nValues) {
    CHECK(M_INSTANTIATED | M_INIT, "fmi3SetString");
    if ((nvr && !vr) || (nValues && !values)) return null_array(instance);
    if (nvr != nValues) return too_few(instance);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first, count;
        const VarInfo *var = lookup(instance, vr[n], T_STRING, &first, &count);
        if (!var || model_set_string(instance, var, values[n]) != ST_OK) return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state) {
    CHECK(ANY, "fmi3GetFMUState");
    if (!state) return null_array(instance);
    return (fmi3Status)model_get_state(instance, state);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state) {
    CHECK(ANY, "fmi3SetFMUState");
    return (fmi3Status)model_set_state(instance, state);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state) {
    (void)instance;
    model_free_state(state);
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size) {
    (void)state;
    CHECK(ANY, "fmi3SerializedFMUStateSize");
    if (!size) return null_array(instance);
    *size = model_state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte out[],
                                 size_t size) {
    CHECK(ANY, "fmi3SerializeFMUState");
    return (fmi3Status)model_serialize(instance, state, (unsigned char *)out, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte in[], size_t size,
                                   fmi3FMUState *state) {
    CHECK(ANY, "fmi3DeserializeFMUState");
    return (fmi3Status)model_deserialize(instance, (const unsigned char *)in, size, state);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    CHECK(M_INIT | M_STEP, "fmi3GetDirectionalDerivative");
    if ((nUnknowns && !unknowns) || (nKnowns && !knowns) || (nSeed && !seed) ||
        (nSensitivity && !sensitivity))
        return null_array(instance);
    if (model_prepare_derivatives(instance) != ST_OK) return fmi3Error;
    size_t out = 0;
    for (size_t u = 0; u < nUnknowns; u++) {
        unsigned first, count;
        const VarInfo *var = lookup(instance, unknowns[u], T_FLOAT64, &first, &count);
        if (!var) return fmi3Error;
        for (unsigned e = first; e < first + count; e++, out++) {
            if (out >= nSensitivity) return too_few(instance);
            double sum = 0;
            size_t s = 0;
            for (size_t k = 0; k < nKnowns; k++) {
                unsigned known_first, known_count;
                const VarInfo *known = lookup(instance, knowns[k], T_FLOAT64, &known_first,
                                              &known_count);
                if (!known) return fmi3Error;
                for (unsigned j = known_first; j < known_first + known_count; j++, s++) {
                    double d;
                    if (s >= nSeed) return too_few(instance);
                    if (model_derivative(instance, var, e, known, j, &d) != ST_OK)
                        return fmi3Error;
                    sum += d * seed[s];
                }
            }
            if (s != nSeed) return too_few(instance);
            sensitivity[out] = sum;
        }
    }
    return out == nSensitivity ? fmi3OK : too_few(instance);
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 time, fmi3Float64 step,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(M_STEP, "fmi3DoStep");
    Status status = model_step(instance, time, step);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = model_time(instance);
    return (fmi3Status)status;
}
