/* What the FMI 2.0 wrappers share (fmi2_common.h). */
#include "fmi2_common.h"

#include <stdio.h>
#include <stdlib.h>

#define MESSAGE_SIZE 2048

Fmi2Callbacks *fmi2_callbacks_new(const fmi2CallbackFunctions *functions, const char *name) {
    Fmi2Callbacks *cb = calloc(1, sizeof *cb);
    if (!cb) return NULL;
    cb->functions = *functions;
    snprintf(cb->name, sizeof cb->name, "%s", name ? name : "");
    return cb;
}

void fmi2_log(void *env, Status status, const char *category, const char *message) {
    Fmi2Callbacks *cb = env;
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

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return fmi2_not_supported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return fmi2_not_supported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return fmi2_not_supported(c, "fmi2CancelStep (doStep never returns fmi2Pending)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    fmi2_not_supported(c, "fmi2GetStatus (doStep never returns fmi2Pending)");
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value; (void)c;
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value; (void)c;
    return fmi2Discard;
}
