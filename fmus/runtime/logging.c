/* logging.c - messages to the importer's logger callback.
 *
 * Errors are always logged, information only when logging is on.  The message is formatted here
 * and handed to the logger as the argument of "%s": the logger treats its message as a format
 * string, and a variable name or a number must never be read as one. */
#include <stdio.h>
#include <string.h>
#include "runtime.h"

static void log_va(ModelInstance *m, fmi2Status status, const char *category, const char *format,
                   va_list args) {
    char buffer[2048]; /* fmpy's logger proxy formats into 2048 characters too */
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
    if (rt->trying) {   /* a mixed block's trial: it goes on to the next one */
        if (rt->trial_message[0] == '\0')
            vsnprintf(rt->trial_message, sizeof(rt->trial_message), format, args);
    } else if (rt->quiet) {
        /* The integrator may retry with a smaller step: keep the message for its report if the
         * step is discarded, the first one of the try (the cause; what follows are its effects). */
        char buffer[sizeof(rt->message)];
        vsnprintf(buffer, sizeof(buffer), format, args);
        if (rt->message[0] == '\0') memcpy(rt->message, buffer, sizeof(buffer));
        log_info(m, "%s (the step is retried with a smaller one, or discarded)", buffer);
    } else {
        log_va(m, fmi2Error, LOG_ERROR, format, args);
    }
    va_end(args);
}
