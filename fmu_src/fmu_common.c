/* The log both FMU models share (fmu_common.h). */
#include "fmu_common.h"

#include <stdio.h>
#include <string.h>

#define N_CATEGORIES 3
#define MESSAGE_SIZE 1024

static const char *const CATEGORIES[N_CATEGORIES] = {"logEvents", "logStatusWarning",
                                                     "logStatusError"};

Log log_new(Logger logger, void *env, bool logging_on) {
    Log log = {logger, env, logging_on ? LOG_ALL : 0};
    return log;
}

void log_vmessage(const Log *log, Status status, const char *format, va_list args) {
    unsigned category = status >= ST_ERROR ? LOG_ERROR : status == ST_WARNING ? LOG_WARNING
                                                                               : LOG_EVENTS;
    if (!log->logger || !(log->mask & category || category == LOG_ERROR)) return;
    char message[MESSAGE_SIZE];
    vsnprintf(message, sizeof message, format, args);
    const char *name = category == LOG_ERROR ? CATEGORIES[2]
                       : category == LOG_WARNING ? CATEGORIES[1] : CATEGORIES[0];
    log->logger(log->env, status, name, message);
}

void log_message(const Log *log, Status status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    log_vmessage(log, status, format, args);
    va_end(args);
}

Status log_set_categories(Log *log, bool on, size_t n, const char *const categories[]) {
    if (n > 0 && !categories) {
        log_message(log, ST_ERROR, "%zu log categories, but no array of them", n);
        return ST_ERROR;
    }
    if (n == 0) {
        log->mask = on ? LOG_ALL : 0;
        return ST_OK;
    }
    for (size_t k = 0; k < n; k++) {
        unsigned bit = 0;
        for (unsigned j = 0; j < N_CATEGORIES; j++)
            if (categories[k] && strcmp(categories[k], CATEGORIES[j]) == 0) bit = 1u << j;
        if (!bit) {
            log_message(log, ST_ERROR, "unknown log category '%s' (logEvents, logStatusWarning, "
                        "logStatusError)", categories[k] ? categories[k] : "(null)");
            return ST_ERROR;
        }
        log->mask = on ? (log->mask | bit) : (log->mask & ~bit);
    }
    return ST_OK;
}
