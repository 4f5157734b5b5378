/* The FMI framework of fatcosim's FMUs; see fmu_core.h. */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmu_core.h"

/* ---------------------------------------------------------------- instance */

FmuCore *fmu_core_new(size_t size, const char *name, int logging_on, const FmuVersion *version,
                      const FmuStateModel *saved, FmuAllocate allocate, FmuRelease release) {
    FmuCore *core = (FmuCore *)allocate(1, size);
    size_t len = strlen(name) + 1;
    if (core) {
        memset(core, 0, size);
        core->name = (char *)allocate(len, 1);
    }
    if (!core || !core->name) {
        if (core) release(core);
        return NULL;
    }
    memcpy(core->name, name, len);
    core->live = FMU_LIVE;
    core->allocate = allocate;
    core->release = release;
    core->version = *version;
    core->saved = saved;
    core->log_errors = 1; /* errors are reported unless switched off by SetDebugLogging */
    core->log_events = core->log_all = logging_on;
    core->state = Instantiated;
    return core;
}

int fmu_core_live(const FmuCore *core) { return core && core->live == FMU_LIVE; }

void fmu_core_free(FmuCore *core) {
    FmuRelease release;
    if (!fmu_core_live(core)) return;
    release = core->release;
    core->live = 0;
    release(core->name);
    core->name = NULL;
    release(core);
}

/* ---------------------------------------------------------------- logging, state machine */

static int *category_flag(FmuCore *core, const char *category) {
    if (strcmp(category, "logEvents") == 0) return &core->log_events;
    if (strcmp(category, "logStatusError") == 0) return &core->log_errors;
    if (strcmp(category, "logAll") == 0) return &core->log_all;
    return NULL;
}

void fmu_log(FmuCore *core, int error, const char *category, const char *fmt, ...) {
    char msg[ERRLEN + 128];
    int *flag = category_flag(core, category);
    va_list args;
    char *p;
    if (!core->logger || !flag || !*flag) return;
    va_start(args, fmt);
    vsnprintf(msg, sizeof(msg), fmt, args);
    va_end(args);
    for (p = msg; *p; p++)
        if (*p == '%') *p = '?';
    core->logger(core->logger_env, core->name, error, category, msg);
}

static const char *state_name(const FmuCore *core, FmuState s) {
    switch (s) {
    case Instantiated: return "Instantiated";
    case InitializationMode: return "InitializationMode";
    case StepMode: return core->version.step_state_name;
    case Terminated: return "Terminated";
    case EventMode: return "EventMode";
    case ContinuousTimeMode: return "ContinuousTimeMode";
    default: return "?";
    }
}

int fmu_allowed(FmuCore *core, int mask, const char *function) {
    if (!fmu_core_live(core)) return 0;
    if (!(core->state & mask)) {
        fmu_log(core, 1, "logStatusError", "%s: Illegal call sequence (the instance is in state %s).",
                function, state_name(core, core->state));
        return 0;
    }
    fmu_log(core, 0, "logAll", "%s", function);
    return 1;
}

int fmu_set_debug_logging(FmuCore *core, const char *fname, int logging_on, size_t n,
                          const char *const categories[]) {
    size_t i;
    if (n == 0) {
        core->log_events = core->log_errors = core->log_all = logging_on;
        return 0;
    }
    if (fmu_check_ptr(core, fname, categories, "categories")) return 1;
    for (i = 0; i < n; i++) {
        if (!categories[i]) {
            fmu_log(core, 1, "logStatusError", "%s: Invalid argument categories[%lu] = NULL.",
                    fname, (unsigned long)i);
            return 1;
        }
        if (!category_flag(core, categories[i])) {
            fmu_log(core, 1, "logStatusError",
                    "%s: Unknown log category (argument categories[%lu]); this FMU has"
                    " logEvents, logStatusError and logAll.", fname, (unsigned long)i);
            return 1;
        }
    }
    for (i = 0; i < n; i++) *category_flag(core, categories[i]) = logging_on;
    return 0;
}

/* ---------------------------------------------------------------- argument checks */

int fmu_check_ptr(FmuCore *core, const char *fname, const void *p, const char *arg) {
    if (p) return 0;
    fmu_log(core, 1, "logStatusError", "%s: Invalid argument %s = NULL.", fname, arg);
    return 1;
}

int fmu_check_finite(FmuCore *core, const char *fname, double value, const char *arg) {
    if (isfinite(value)) return 0;
    fmu_log(core, 1, "logStatusError", "%s: %s must be finite but was %g.", fname, arg, value);
    return 1;
}

int fmu_check_step_size(FmuCore *core, const char *fname, double h) {
    if (h > 0.0 && isfinite(h)) return 0;
    fmu_log(core, 1, "logStatusError", "%s: Communication step size must be > 0 but was %g.",
            fname, h);
    return 1;
}

/* ---------------------------------------------------------------- FMU states */

/* An FMU state, also its serialized form (same platform and build only): this header, then
   the model's payload (FmuStateModel). size is the whole, in bytes. */
typedef struct {
    unsigned magic, layout;
    unsigned long long size;
    int state;
    int pad_;
} SavedHeader;

static size_t payload_size(const SavedHeader *s) { return (size_t)(s->size - sizeof(SavedHeader)); }
static const void *payload_of(const SavedHeader *s) { return (const char *)s + sizeof(SavedHeader); }

/* The header: ours, this layout, a whole number of doubles after it, one FMI state. The
   payload is checked by the model (check_saved). */
static int valid_header(const FmuCore *core, const SavedHeader *s) {
    return s->magic == core->version.state_magic && s->layout == core->saved->layout &&
           s->size >= sizeof(SavedHeader) + core->saved->min_size && (s->size - sizeof(SavedHeader)) % sizeof(double) == 0 &&
           (s->state & ALL_STATES) && !(s->state & (s->state - 1));
}

static int not_ours(FmuCore *core, const char *fname) {
    fmu_log(core, 1, "logStatusError", "%s: %s was not made by this FMU.", fname,
            core->version.state_arg);
    return 1;
}

static int check_saved(FmuCore *core, const char *fname, const SavedHeader *s) {
    char err[ERRLEN];
    err[0] = '\0';
    if (core->saved->check(core, payload_of(s), payload_size(s), s->state, err)) {
        fmu_log(core, 1, "logStatusError", "%s: The %s is not a valid state of this FMU: %s", fname,
                core->version.state_arg, err);
        return 1;
    }
    return 0;
}

/* *state if it is ours, NULL if it is NULL or (where reused states are not checked) not ours;
   *bad set (and logged) if it is not ours and must be. */
static SavedHeader *reused_state(FmuCore *core, const char *fname, void *state, int *bad) {
    SavedHeader *old = (SavedHeader *)state;
    *bad = 0;
    if (old && !valid_header(core, old)) {
        if (core->version.check_reused_state) {
            fmu_log(core, 1, "logStatusError",
                    "%s: *%s was not made by this FMU (pass NULL for a new one).", fname,
                    core->version.state_arg);
            *bad = 1;
        }
        return NULL; /* not ours: leave it alone */
    }
    return old;
}

int fmu_get_state(FmuCore *core, const char *fname, void **state) {
    size_t bytes = sizeof(SavedHeader) + core->saved->size(core);
    int bad;
    SavedHeader *s, *old;
    if (fmu_check_ptr(core, fname, state, core->version.state_arg)) return 1;
    old = reused_state(core, fname, *state, &bad);
    if (bad) return 1;
    if (old && old->size == bytes) {
        s = old;
    } else {
        s = (SavedHeader *)core->allocate(1, bytes);
        if (!s) {
            fmu_log(core, 1, "logStatusError", "%s: Out of memory.", fname);
            return 1;
        }
        if (old) core->release(old);
        *state = s;
    }
    s->magic = core->version.state_magic;
    s->layout = core->saved->layout;
    s->size = bytes;
    s->state = core->state;
    s->pad_ = 0;
    core->saved->save(core, (char *)s + sizeof(SavedHeader));
    return 0;
}

int fmu_set_state(FmuCore *core, const char *fname, const void *state) {
    const SavedHeader *s = (const SavedHeader *)state;
    char err[ERRLEN];
    if (fmu_check_ptr(core, fname, state, core->version.state_arg)) return 1;
    if (!valid_header(core, s)) return not_ours(core, fname);
    if (check_saved(core, fname, s)) return 1;
    err[0] = '\0';
    if (core->saved->restore(core, payload_of(s), payload_size(s), s->state, err)) {
        fmu_log(core, 1, "logStatusError", "%s: %s", fname, err);
        return 1;
    }
    core->state = (FmuState)s->state;
    return 0;
}

int fmu_free_state(FmuCore *core, const char *fname, void **state) {
    if (fmu_check_ptr(core, fname, state, core->version.state_arg)) return 1;
    if (*state && !valid_header(core, (const SavedHeader *)*state)) return not_ours(core, fname);
    if (*state) {
        ((SavedHeader *)*state)->magic = 0;
        core->release(*state);
    }
    *state = NULL;
    return 0;
}

int fmu_serialized_state_size(FmuCore *core, const char *fname, const void *state, size_t *size) {
    const SavedHeader *s = (const SavedHeader *)state;
    if (fmu_check_ptr(core, fname, state, core->version.state_arg) ||
        fmu_check_ptr(core, fname, size, "size"))
        return 1;
    if (!valid_header(core, s)) return not_ours(core, fname);
    *size = (size_t)s->size;
    return 0;
}

int fmu_serialize_state(FmuCore *core, const char *fname, const void *state, void *bytes,
                        size_t size) {
    const SavedHeader *s = (const SavedHeader *)state;
    if (fmu_check_ptr(core, fname, state, core->version.state_arg) ||
        fmu_check_ptr(core, fname, bytes, "serializedState"))
        return 1;
    if (!valid_header(core, s)) return not_ours(core, fname);
    if (size < s->size) {
        fmu_log(core, 1, "logStatusError",
                "%s: size = %lu is too small, this serialized state needs %lu bytes.", fname,
                (unsigned long)size, (unsigned long)s->size);
        return 1;
    }
    memcpy(bytes, state, (size_t)s->size);
    return 0;
}

int fmu_deserialize_state(FmuCore *core, const char *fname, const void *bytes, size_t size,
                          void **state) {
    SavedHeader head, *s, *old;
    int bad;
    if (fmu_check_ptr(core, fname, bytes, "serializedState") ||
        fmu_check_ptr(core, fname, state, core->version.state_arg))
        return 1;
    if (size < sizeof(SavedHeader) + core->saved->min_size) {
        fmu_log(core, 1, "logStatusError",
                "%s: size = %lu, but a serialized state of this FMU has at least %lu bytes.",
                fname, (unsigned long)size,
                (unsigned long)(sizeof(SavedHeader) + core->saved->min_size));
        return 1;
    }
    memcpy(&head, bytes, sizeof(SavedHeader));
    if (!valid_header(core, &head)) {
        fmu_log(core, 1, "logStatusError", "%s: The bytes are not a state serialized by this FMU.",
                fname);
        return 1;
    }
    if (head.size != size) {
        fmu_log(core, 1, "logStatusError",
                "%s: size = %lu, but this serialized state says it has %lu bytes.", fname,
                (unsigned long)size, (unsigned long)head.size);
        return 1;
    }
    old = reused_state(core, fname, *state, &bad);
    if (bad) return 1;
    s = (SavedHeader *)core->allocate(1, size); /* aligned for the doubles */
    if (!s) {
        fmu_log(core, 1, "logStatusError", "%s: Out of memory.", fname);
        return 1;
    }
    memcpy(s, bytes, size);
    if (check_saved(core, fname, s)) {
        core->release(s);
        return 1;
    }
    if (old) core->release(old);
    *state = s;
    return 0;
}
