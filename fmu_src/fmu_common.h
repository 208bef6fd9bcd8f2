/* What the controller's and the plant's FMU models share (docs/fmu.md): the statuses, the
 * FMI state machine's states, the log with its categories, and how a variable is described
 * (each model's generated contract holds a table of them). */
#ifndef VIC_FMU_COMMON_H
#define VIC_FMU_COMMON_H

#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>

typedef enum { ST_OK, ST_WARNING, ST_DISCARD, ST_ERROR, ST_FATAL } Status;  /* = fmi2/3 order */

typedef enum { LOG_EVENTS = 1, LOG_WARNING = 2, LOG_ERROR = 4,
               LOG_ALL = LOG_EVENTS | LOG_WARNING | LOG_ERROR } LogCategory;

typedef enum { M_INSTANTIATED = 1, M_INIT = 1 << 1, M_STEP = 1 << 2, M_TERMINATED = 1 << 3 } Machine;

/* Called for every message that passes the category filter. */
typedef void (*Logger)(void *env, Status status, const char *category, const char *message);

typedef enum { T_FLOAT64, T_INT32, T_BOOLEAN, T_STRING } VarType;
typedef enum { C_PARAMETER, C_INPUT, C_OUTPUT } Causality;
/* A variable: its FMI 3 value reference, its offset and element count in its type's value
 * array, and the range the model checks when it is set (min > max: none). */
typedef struct {
    unsigned vr3;
    VarType type;
    unsigned offset, count;
    Causality causality;
    const char *name;
    double min, max;
} VarInfo;

typedef struct {
    Logger logger;  /* NULL: nothing is logged */
    void *env;      /* the wrapper's, given back to the logger */
    unsigned mask;  /* LogCategory bits switched on (errors are logged whatever it says) */
} Log;

Log log_new(Logger logger, void *env, bool logging_on);
void log_message(const Log *log, Status status, const char *format, ...);
void log_vmessage(const Log *log, Status status, const char *format, va_list args);
/* fmiXSetDebugLogging: all categories (n = 0) or the named ones on or off. */
Status log_set_categories(Log *log, bool on, size_t n, const char *const categories[]);

#endif
