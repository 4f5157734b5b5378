#ifndef FATCOSIM_FMU_CORE_H
#define FATCOSIM_FMU_CORE_H

/* The FMI framework both FMUs of fatcosim are built on (the plant FingerPlant and the
   controller FatController, each in FMI 2.0 and 3.0): the instance and its allocation, the
   state machine (a mask of allowed states per function), logging and log categories, the
   checks of arguments that depend on no model (NULL pointers, the step size, finite values)
   and FMU states (get, set, free, serialize, deserialize) written once. A model supplies its
   part of a saved state through FmuStateModel; a glue (fmi2_glue.c, fmi3_glue.c of each FMU)
   marshals the FMI arguments, maps status codes and exports the symbols. No fmi2/fmi3 type
   and no global here.

   An instance of a glue is a struct whose first member is an FmuCore (FMU_CORE casts). */

#include <stddef.h>

#if defined(__GNUC__) && !defined(_WIN32)
#define FMU_INTERNAL __attribute__((visibility("hidden")))
#else
#define FMU_INTERNAL
#endif

/* The states an instance can be in. doStep is synchronous and an error leaves the instance as
   it was, so no step-in-progress, step-failed, configuration or error state is ever entered.
   StepMode is FMI 2.0's stepComplete; EventMode and ContinuousTimeMode belong to a Model
   Exchange instance (the plant's FMI 2.0 build only). */
typedef enum {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepMode = 1 << 2,
    Terminated = 1 << 3,
    EventMode = 1 << 4,
    ContinuousTimeMode = 1 << 5
} FmuState;

#define ALL_STATES                                                                                 \
    (Instantiated | InitializationMode | StepMode | Terminated | EventMode | ContinuousTimeMode)

/* Marks a live instance; cleared when it is freed, so a second free or a call after free is
   refused as long as the memory has not been reused. */
#define FMU_LIVE 0x4c495645u /* "LIVE" */

#define ERRLEN 512

/* Passes one message to the importer's logger; env is what the glue gave with it. */
typedef void (*FmuLogger)(const void *env, const char *instance_name, int error,
                          const char *category, const char *message);
typedef void *(*FmuAllocate)(size_t nobj, size_t size);
typedef void (*FmuRelease)(void *obj);

typedef struct FmuCore FmuCore;

/* How an FMI version words and tags things. */
typedef struct {
    const char *step_state_name; /* how messages call StepMode */
    const char *state_arg;       /* the FMU-state argument's name: FMUstate, FMUState */
    unsigned state_magic;        /* tags this FMU's and version's FMU states */
    int check_reused_state;      /* a non-NULL *state passed in must be an FMU state of ours */
} FmuVersion;

/* A model's part of an FMU state: `payload` bytes after the framework's header, as the model
   lays them out (same platform and build only). Each returns 0 for success; a nonzero return
   writes a message to err (ERRLEN bytes). `state` is the FmuState the saved instance was in. */
typedef struct {
    unsigned layout;  /* the payload's layout version */
    size_t min_size;  /* no payload is smaller (a serialized state of fewer bytes is refused) */
    /* The payload's size for the instance as it is now (a multiple of 8). */
    size_t (*size)(const FmuCore *core);
    void (*save)(const FmuCore *core, void *payload);
    /* Every field checked as far as the model reads it (the bytes may come from anywhere). */
    int (*check)(const FmuCore *core, const void *payload, size_t size, int state, char *err);
    /* Into the instance (after check); may allocate through core->allocate. */
    int (*restore)(FmuCore *core, const void *payload, size_t size, int state, char *err);
} FmuStateModel;

struct FmuCore {
    char *name;
    FmuLogger logger; /* NULL: the importer gave no logger */
    const void *logger_env;
    /* FMU_LIVE while the instance exists; not in the first 16 bytes, which an allocator may
       reuse for its free list once the block is released */
    unsigned live;
    FmuAllocate allocate;
    FmuRelease release;
    FmuVersion version;
    const FmuStateModel *saved;
    int log_events, log_errors, log_all;
    FmuState state;
};

#define FMU_CORE(p) ((FmuCore *)(void *)(p))

/* An instance of size bytes (a glue's struct that begins with an FmuCore), zeroed, in state
   Instantiated; NULL if out of memory. The glue sets logger and logger_env. */
FMU_INTERNAL FmuCore *fmu_core_new(size_t size, const char *name, int logging_on,
                                   const FmuVersion *version, const FmuStateModel *saved,
                                   FmuAllocate allocate, FmuRelease release);
/* Frees the instance's memory (what the model holds it has released before); a NULL or freed
   instance is left alone. */
FMU_INTERNAL void fmu_core_free(FmuCore *core);
/* The instance is live (not NULL, not freed). */
FMU_INTERNAL int fmu_core_live(const FmuCore *core);

/* The message goes to the logger as its format string (FMI 2.0), so a '%' in it is replaced
   by '?'. */
FMU_INTERNAL void fmu_log(FmuCore *core, int error, const char *category, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

#define LOG_ERROR(...) fmu_log(FMU_CORE(inst), 1, "logStatusError", __VA_ARGS__)
#define LOG_EVENT(...) fmu_log(FMU_CORE(inst), 0, "logEvents", __VA_ARGS__)

/* False (and logged) for an illegal call sequence; false without a message for a NULL
   instance or one that was freed (where that can still be seen). */
FMU_INTERNAL int fmu_allowed(FmuCore *core, int mask, const char *function);

/* 0, or 1 and logged. */
FMU_INTERNAL int fmu_set_debug_logging(FmuCore *core, const char *fname, int logging_on, size_t n,
                                       const char *const categories[]);

/* Argument checks: 0 if good, else 1 and logged with fname and the argument's name. */
FMU_INTERNAL int fmu_check_ptr(FmuCore *core, const char *fname, const void *p, const char *arg);
FMU_INTERNAL int fmu_check_finite(FmuCore *core, const char *fname, double value, const char *arg);
/* A communication step size: > 0 and finite. */
FMU_INTERNAL int fmu_check_step_size(FmuCore *core, const char *fname, double h);

/* FMU states; *state NULL makes a new one, else it is overwritten. 0, or 1 and logged. Every
   pointer argument is checked (a NULL one is refused, named as the glue names it), in the
   order of the function's arguments, before anything else. */
FMU_INTERNAL int fmu_get_state(FmuCore *core, const char *fname, void **state);
FMU_INTERNAL int fmu_set_state(FmuCore *core, const char *fname, const void *state);
/* Frees *state (if ours or NULL) and sets it NULL. */
FMU_INTERNAL int fmu_free_state(FmuCore *core, const char *fname, void **state);
FMU_INTERNAL int fmu_serialized_state_size(FmuCore *core, const char *fname, const void *state,
                                           size_t *size);
FMU_INTERNAL int fmu_serialize_state(FmuCore *core, const char *fname, const void *state,
                                     void *bytes, size_t size);
FMU_INTERNAL int fmu_deserialize_state(FmuCore *core, const char *fname, const void *bytes,
                                       size_t size, void **state);

#endif
