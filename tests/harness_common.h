/* What the C test programs against the FingerPlant binary share (tests/fmi_harness.c,
   tests/state_attack.c): the table F of the FMI 2.0 functions they call, the check counters
   and CHECK, a logger that keeps the last message, and the loading of the shared library.

   Define FUNCS(X) -- X(name) for every fmi2<name> the program calls -- before including.
   Header-only (static), so that each program still builds from its one .c file. */

#ifndef FATCOSIM_HARNESS_COMMON_H
#define FATCOSIM_HARNESS_COMMON_H

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

#define DECLARE(name) fmi2##name##TYPE *name;
static struct { FUNCS(DECLARE) } F;
#undef DECLARE

static int checks, failures, n_messages;
static char last_msg[1024];

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list args;
    (void)env, (void)name, (void)status, (void)category;
    va_start(args, message);
    vsnprintf(last_msg, sizeof(last_msg), message, args);
    va_end(args);
    n_messages++;
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

#define CHECK(cond, what)                                                                          \
    do {                                                                                           \
        checks++;                                                                                  \
        if (!(cond)) {                                                                             \
            failures++;                                                                            \
            fprintf(stderr, "FAIL line %d: %s (last message: %s)\n", __LINE__, what, last_msg);    \
        }                                                                                          \
    } while (0)

/* dlopen the plant's shared library and fill F from it; NULL after saying why on stderr
   (dlopen's message, or the first missing symbol). */
static void *load_plant(const char *path) {
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return NULL;
    }
#define LOAD(name)                                                                                 \
    *(void **)(&F.name) = dlsym(lib, "fmi2" #name);                                                \
    if (!F.name) {                                                                                 \
        fprintf(stderr, "missing symbol fmi2" #name "\n");                                         \
        dlclose(lib);                                                                              \
        return NULL;                                                                               \
    }
    FUNCS(LOAD)
#undef LOAD
    return lib;
}

#endif
