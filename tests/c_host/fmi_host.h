/* What the two C hosts of the tests share (host.c, exit_probe.c): the FMI logger, symbol lookup, status check.
 * Exit codes: 4 a missing symbol, 6 an FMI call that did not return fmi2OK. */
#ifndef OFFROAD_TIRE_FMI_HOST_H
#define OFFROAD_TIRE_FMI_HOST_H

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2FunctionTypes.h"

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    va_list args;
    printf("[log] %s status=%d category=%s: ", instance ? instance : "?", (int)status, category ? category : "");
    va_start(args, message);
    vprintf(message ? message : "", args);
    va_end(args);
    printf("\n");
    fflush(stdout);
}

static void *need(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "missing symbol %s: %s\n", name, dlerror());
        exit(4);
    }
    return p;
}

#define CHECK(call, what)                                                              \
    do {                                                                               \
        fmi2Status s_ = (call);                                                        \
        if (s_ != fmi2OK) {                                                            \
            fprintf(stderr, "%s returned status %d\n", what, (int)s_);                 \
            exit(6);                                                                   \
        }                                                                              \
    } while (0)

#endif
