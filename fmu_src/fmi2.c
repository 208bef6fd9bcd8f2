/* FMI 2.0 co-simulation wrapper around a model (model.h): the controller's or the plant's
 * (docs/fmu.md, docs/plant-fmu.md). Value references are per type: an element's is its
 * offset in the instance's value array of that type. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#include "model.h"

#define CHECK(allowed, name)                                                   \
    do {                                                                       \
        if (!c) return fmi2Error;                                              \
        if (model_check(c, (allowed), name) != ST_OK) return fmi2Error;        \
    } while (0)
#define ANY (M_INSTANTIATED | M_INIT | M_STEP | M_TERMINATED)
#define SETTABLE (M_INSTANTIATED | M_INIT | M_STEP)

#define NAME_SIZE 256
#define MESSAGE_SIZE 2048
#define PATH_SIZE 1024

typedef struct {
    fmi2CallbackFunctions functions;
    char name[NAME_SIZE];
} Callbacks;

static void log_fmi2(void *env, Status status, const char *category, const char *message) {
    Callbacks *cb = env;
    char escaped[MESSAGE_SIZE];  /* the FMI 2 logger takes a format string: escape '%' */
    size_t k = 0;
    for (const char *p = message; *p && k + 2 < sizeof escaped; p++) {
        if (*p == '%') escaped[k++] = '%';
        escaped[k++] = *p;
    }
    escaped[k] = '\0';
    cb->functions.logger(cb->functions.componentEnvironment, cb->name, (fmi2Status)status,
                         category, escaped);
}

static fmi2Status not_supported(fmi2Component c, const char *function) {
    if (c) log_message(model_log(c), ST_ERROR, "%s is not supported", function);
    return fmi2Error;
}

static fmi2Status null_array(fmi2Component c) {
    log_message(model_log(c), ST_ERROR, "a value reference or value array is NULL");
    return fmi2Error;
}

/* The variable of `type` whose elements include offset `vr` (its element: *first), or NULL
 * (logged). */
static const VarInfo *lookup(fmi2Component c, fmi2ValueReference vr, VarType type,
                             unsigned *first) {
    const VarInfo *var = model_variable2(c, vr, type, first);
    if (!var) log_message(model_log(c), ST_ERROR,
                          "value reference %u is not a variable of this type", vr);
    return var;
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

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[]) {
    CHECK(ANY, "fmi2SetDebugLogging");
    return (fmi2Status)log_set_categories(model_log(c), loggingOn, n, categories);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, MODEL_TOKEN) != 0) {
        char message[NAME_SIZE];
        snprintf(message, sizeof message, "%s is a co-simulation FMU with another GUID",
                 MODEL_NAME);
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          message);
        return NULL;
    }
    Callbacks *cb = calloc(1, sizeof *cb);
    if (!cb) return NULL;
    cb->functions = *functions;
    snprintf(cb->name, sizeof cb->name, "%s", name ? name : "");
    char path[PATH_SIZE];
    uri_to_path(resources, path, sizeof path);
    void *m = model_new(path, log_fmi2, cb, loggingOn);
    if (!m) free(cb);
    return m;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    void *cb = model_log(c)->env;
    model_free(c);
    free(cb);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK(M_INSTANTIATED, "fmi2SetupExperiment");
    model_set_start_time(c, startTime);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK(M_INSTANTIATED, "fmi2EnterInitializationMode");
    model_set_machine(c, M_INIT);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK(M_INIT, "fmi2ExitInitializationMode");
    return (fmi2Status)model_exit_initialization(c);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK(M_STEP, "fmi2Terminate");
    model_set_machine(c, M_TERMINATED);
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK(ANY, "fmi2Reset");
    model_reset(c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    CHECK(ANY, "fmi2GetReal");
    if (nvr && (!vr || !value)) return null_array(c);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first;
        const VarInfo *var = lookup(c, vr[n], T_FLOAT64, &first);
        if (!var || model_get_real(c, var, first, 1, &value[n]) != ST_OK) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    CHECK(SETTABLE, "fmi2SetReal");
    if (nvr && (!vr || !value)) return null_array(c);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first;
        const VarInfo *var = lookup(c, vr[n], T_FLOAT64, &first);
        if (!var || model_set_real(c, var, first, 1, &value[n]) != ST_OK) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    CHECK(ANY, "fmi2GetInteger");
    if (nvr && (!vr || !value)) return null_array(c);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first;
        const VarInfo *var = lookup(c, vr[n], T_INT32, &first);
        if (!var || model_get_integer(c, var, first, &value[n]) != ST_OK) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    CHECK(SETTABLE, "fmi2SetInteger");
    if (nvr && (!vr || !value)) return null_array(c);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first;
        const VarInfo *var = lookup(c, vr[n], T_INT32, &first);
        if (!var || model_set_integer(c, var, first, value[n]) != ST_OK) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    CHECK(ANY, "fmi2GetBoolean");
    if (nvr && (!vr || !value)) return null_array(c);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first;
        bool x;
        const VarInfo *var = lookup(c, vr[n], T_BOOLEAN, &first);
        if (!var || model_get_boolean(c, var, first, &x) != ST_OK) return fmi2Error;
        value[n] = x ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    CHECK(SETTABLE, "fmi2SetBoolean");
    if (nvr && (!vr || !value)) return null_array(c);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first;
        const VarInfo *var = lookup(c, vr[n], T_BOOLEAN, &first);
        if (!var || model_set_boolean(c, var, first, value[n] != fmi2False) != ST_OK)
            return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    CHECK(ANY, "fmi2GetString");
    if (nvr && (!vr || !value)) return null_array(c);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first;
        const VarInfo *var = lookup(c, vr[n], T_STRING, &first);
        if (!var || model_get_string(c, var, &value[n]) != ST_OK) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    CHECK(M_INSTANTIATED | M_INIT, "fmi2SetString");
    if (nvr && (!vr || !value)) return null_array(c);
    for (size_t n = 0; n < nvr; n++) {
        unsigned first;
        const VarInfo *var = lookup(c, vr[n], T_STRING, &first);
        if (!var || model_set_string(c, var, value[n]) != ST_OK) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK(ANY, "fmi2GetFMUstate");
    if (!state) return null_array(c);
    return (fmi2Status)model_get_state(c, state);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CHECK(ANY, "fmi2SetFMUstate");
    return (fmi2Status)model_set_state(c, state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)c;
    model_free_state(state);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state;
    CHECK(ANY, "fmi2SerializedFMUstateSize");
    if (!size) return null_array(c);
    *size = model_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte out[],
                                 size_t size) {
    CHECK(ANY, "fmi2SerializeFMUstate");
    return (fmi2Status)model_serialize(c, state, (unsigned char *)out, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte in[], size_t size,
                                   fmi2FMUstate *state) {
    CHECK(ANY, "fmi2DeSerializeFMUstate");
    return (fmi2Status)model_deserialize(c, (const unsigned char *)in, size, state);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[],
                                        size_t nUnknown, const fmi2ValueReference known[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    CHECK(M_INIT | M_STEP, "fmi2GetDirectionalDerivative");
    if ((nUnknown && (!unknown || !dvUnknown)) || (nKnown && (!known || !dvKnown)))
        return null_array(c);
    if (model_prepare_derivatives(c) != ST_OK) return fmi2Error;
    for (size_t u = 0; u < nUnknown; u++) {
        unsigned e;
        const VarInfo *var = lookup(c, unknown[u], T_FLOAT64, &e);
        if (!var) return fmi2Error;
        double sum = 0;
        for (size_t k = 0; k < nKnown; k++) {
            unsigned j;
            double d;
            const VarInfo *by = lookup(c, known[k], T_FLOAT64, &j);
            if (!by || model_derivative(c, var, e, by, j, &d) != ST_OK) return fmi2Error;
            sum += d * dvKnown[k];
        }
        dvUnknown[u] = sum;
    }
    return fmi2OK;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_supported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_supported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real time, fmi2Real step,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(M_STEP, "fmi2DoStep");
    return (fmi2Status)model_step(c, time, step);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return not_supported(c, "fmi2CancelStep (doStep never returns fmi2Pending)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    not_supported(c, "fmi2GetStatus (doStep never returns fmi2Pending)");
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK(ANY, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime || !value) return fmi2Discard;
    *value = model_time(c);
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value; (void)c;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK(ANY, "fmi2GetBooleanStatus");
    if (s != fmi2Terminated || !value) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value; (void)c;
    return fmi2Discard;
}
