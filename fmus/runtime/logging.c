/* logging.c - messages to the importer's logger callback.
 *
 * Errors are always logged, information only when logging is on.  The message is formatted here
 * and handed to the logger as the argument of "%s": the logger treats its message as a format
 * string, and a variable name or a number must never be read as one. */
#include <stdio.h>
#include "runtime.h"

static void log_va(ModelInstance *m, fmi2Status status, const char *category, const char *format,
                   va_list args) {
    char buffer[1024];
    vsnprintf(buffer, sizeof(buffer), format, args);
    m->callbacks->logger(m->callbacks->componentEnvironment, m->instance_name, status, category,
                         "%s", buffer);
}

void log_message(ModelInstance *m, fmi2Status status, const char *category, const char *format,
                 ...) {
    va_list args;
    va_start(args, format);
    log_va(m, status, category, format, args);
    va_end(args);
}

void model_log_error(ModelInstance *m, const char *format, ...) {
    RuntimeData *rt = RUNTIME(m);
    va_list args;
    va_start(args, format);
    if (rt->quiet) {
        /* the integrator retries with a smaller step; keep the last message for its report */
        vsnprintf(rt->message, sizeof(rt->message), format, args);
        log_info(m, "%s (retrying with a smaller step)", rt->message);
    } else {
        log_va(m, fmi2Error, "logError", format, args);
    }
    va_end(args);
}

void flush_quiet_message(ModelInstance *m, fmi2Status status) {
    RuntimeData *rt = RUNTIME(m);
    if (rt->message[0] != '\0') {
        log_message(m, status, "logError", "%s", rt->message);
        rt->message[0] = '\0';
    }
}
