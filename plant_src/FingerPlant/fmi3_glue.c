/* FMI 3.0 co-simulation layer: instance lifecycle, state machine, logging,
   argument checks, FMU state. The physics lives in model.c, shared with
   fmi2_glue.c. Model Exchange, Scheduled Execution, event mode, clocks and
   configuration mode are not provided: their functions exist (an importer
   may look them all up) and return fmi3Error. */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <stdlib.h>

#include "fmi3Functions.h"
#include "model.h"

/* The states this FMU can be in. doStep is synchronous and an error leaves
   the instance as it was, so event, configuration and error states are never
   entered. */
typedef enum {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepMode = 1 << 2,
    Terminated = 1 << 3
} FmiState;

#define ALL_STATES (Instantiated | InitializationMode | StepMode | Terminated)

#define MASK_fmi3SetDebugLogging ALL_STATES
#define MASK_fmi3FreeInstance ALL_STATES
#define MASK_fmi3EnterInitializationMode Instantiated
#define MASK_fmi3ExitInitializationMode InitializationMode
#define MASK_fmi3Terminate StepMode
#define MASK_fmi3Reset ALL_STATES
#define MASK_GET (InitializationMode | StepMode | Terminated)
#define MASK_SET (Instantiated | InitializationMode | StepMode)
#define MASK_STATE ALL_STATES
#define MASK_fmi3DoStep StepMode
#define MASK_NONE 0 /* only in states this FMU never enters */

/* the independent variable "time" of modelDescription3.xml */
#define VR_TIME 0u

typedef struct {
    char *name;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
    int log_events, log_errors, log_all;
    FmiState state;
    ModelData m;
} Instance;

#define SAVED_STATE_MAGIC 0x46504c33u /* "FPL3" */
#define SAVED_STATE_VERSION 1u

/* An FMU state, also its serialized form (same platform and build only). */
typedef struct {
    unsigned magic, version, size;
    FmiState state;
    ModelData m;
} SavedState;

#define ERRLEN 512

/* ---------------------------------------------------------------- logging */

static int *category_flag(Instance *inst, const char *category) {
    if (strcmp(category, "logEvents") == 0) return &inst->log_events;
    if (strcmp(category, "logStatusError") == 0) return &inst->log_errors;
    if (strcmp(category, "logAll") == 0) return &inst->log_all;
    return NULL;
}

/* FMI 3 passes the message as a plain string; '%' is kept out all the same,
   as in fmi2_glue.c, so a logger that formats it cannot be misled. */
static void log_message(Instance *inst, fmi3Status status, const char *category,
                        const char *fmt, ...) {
    char msg[ERRLEN + 128];
    int *flag = category_flag(inst, category);
    va_list args;
    char *p;
    if (!inst->logger || !flag || !*flag) return;
    va_start(args, fmt);
    vsnprintf(msg, sizeof(msg), fmt, args);
    va_end(args);
    for (p = msg; *p; p++)
        if (*p == '%') *p = '?';
    inst->logger(inst->env, status, category, msg);
}

#define LOG_ERROR(...) log_message(inst, fmi3Error, "logStatusError", __VA_ARGS__)
#define LOG_EVENT(...) log_message(inst, fmi3OK, "logEvents", __VA_ARGS__)

static const char *state_name(FmiState s) {
    switch (s) {
    case Instantiated: return "Instantiated";
    case InitializationMode: return "InitializationMode";
    case StepMode: return "StepMode";
    case Terminated: return "Terminated";
    default: return "?";
    }
}

/* ---------------------------------------------------------------- checks */

static int allowed(Instance *inst, int mask, const char *function) {
    if (!inst) return 0;
    if (!(inst->state & mask)) {
        log_message(inst, fmi3Error, "logStatusError",
                    "%s: Illegal call sequence (the instance is in state %s).", function,
                    state_name(inst->state));
        return 0;
    }
    log_message(inst, fmi3OK, "logAll", "%s", function);
    return 1;
}

#define ENTER_MASK(F, MASK)                                                                        \
    Instance *inst = (Instance *)instance;                                                         \
    static const char *const fname = #F;                                                           \
    if (!allowed(inst, MASK, fname)) return fmi3Error

#define ENTER(F) ENTER_MASK(F, MASK_##F)

#define CHECK_PTR(P)                                                                               \
    if (!(P)) {                                                                                    \
        LOG_ERROR("%s: Invalid argument " #P " = NULL.", fname);                                   \
        return fmi3Error;                                                                          \
    }

/* Scalars only: nValues must equal nValueReferences. */
#define CHECK_ARRAYS(VALUES)                                                                       \
    if (nValues != nValueReferences) {                                                             \
        LOG_ERROR("%s: nValues = %lu does not match nValueReferences = %lu (this FMU has no"       \
                  " array variables).", fname, (unsigned long)nValues,                             \
                  (unsigned long)nValueReferences);                                                \
        return fmi3Error;                                                                          \
    }                                                                                              \
    if (nValueReferences > 0) {                                                                    \
        CHECK_PTR(valueReferences)                                                                 \
        CHECK_PTR(VALUES)                                                                          \
    }

#define NOT_PROVIDED(WHY)                                                                          \
    LOG_ERROR("%s: Not provided (" WHY ").", fname);                                               \
    return fmi3Error

/* The FMI 3 type of a value reference, NULL if there is no such variable. */
static const char *fmi3_type(unsigned vr) {
    if (vr == VR_TIME) return "Float64";
    if (!model_check_vr(vr, TYPE_REAL, NULL, 0)) return "Float64";
    if (!model_check_vr(vr, TYPE_INTEGER, NULL, 0)) return "Int32";
    if (!model_check_vr(vr, TYPE_BOOLEAN, NULL, 0)) return "Boolean";
    return NULL;
}

static fmi3Status check_vrs(Instance *inst, const char *fname, const fmi3ValueReference vr[],
                            size_t nvr, const char *type) {
    char buf[32];
    size_t i;
    for (i = 0; i < nvr; i++) {
        const char *have = fmi3_type(vr[i]);
        if (!have) {
            LOG_ERROR("%s: Unknown value reference %u.", fname, (unsigned)vr[i]);
            return fmi3Error;
        }
        if (strcmp(have, type) != 0) {
            LOG_ERROR("%s: Value reference %u (%s) is a %s variable, not a %s variable.", fname,
                      (unsigned)vr[i],
                      vr[i] == VR_TIME ? "time" : model_var_name(vr[i], buf, sizeof(buf)), have,
                      type);
            return fmi3Error;
        }
    }
    return fmi3OK;
}

/* Every value is checked before any is written, so a refused call changes nothing. */
static fmi3Status check_set(Instance *inst, const char *fname, fmi3ValueReference vr,
                            VarType type, double value) {
    char err[ERRLEN];
    int writable = (inst->state & (Instantiated | InitializationMode)) != 0;
    if (vr == VR_TIME) {
        LOG_ERROR("%s: Variable time is the independent variable and cannot be set.", fname);
        return fmi3Error;
    }
    if (model_check_set(vr, type, value, writable, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return fmi3Error;
    }
    return fmi3OK;
}

/* In initialization mode the outputs follow the parameters set so far. */
static void refresh_initial_outputs(Instance *inst) {
    if (inst->state == InitializationMode && !model_check_parameters(&inst->m, NULL, 0))
        model_start(&inst->m, NULL, 0);
}

/* ---------------------------------------------------------------- common functions */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    size_t i;
    ENTER(fmi3SetDebugLogging);
    if (nCategories == 0) {
        inst->log_events = inst->log_errors = inst->log_all = loggingOn != fmi3False;
        return fmi3OK;
    }
    CHECK_PTR(categories)
    for (i = 0; i < nCategories; i++) {
        if (!categories[i]) {
            LOG_ERROR("%s: Invalid argument categories[%lu] = NULL.", fname, (unsigned long)i);
            return fmi3Error;
        }
        if (!category_flag(inst, categories[i])) {
            LOG_ERROR("%s: Unknown log category (argument categories[%lu]); this FMU has"
                      " logEvents, logStatusError and logAll.", fname, (unsigned long)i);
            return fmi3Error;
        }
    }
    for (i = 0; i < nCategories; i++) *category_flag(inst, categories[i]) = loggingOn != fmi3False;
    return fmi3OK;
}

static void instantiate_error(fmi3LogMessageCallback logger, fmi3InstanceEnvironment env,
                              const char *msg) {
    if (logger) logger(env, fmi3Error, "logStatusError", msg);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible,
        (void)loggingOn;
    instantiate_error(logMessage, instanceEnvironment,
                      "fmi3InstantiateModelExchange: FingerPlant supports co-simulation only.");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible,
        (void)loggingOn, (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    instantiate_error(logMessage, instanceEnvironment,
                      "fmi3InstantiateScheduledExecution: FingerPlant supports co-simulation only.");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *inst;
    size_t len;
    (void)resourcePath, (void)visible, (void)earlyReturnAllowed, (void)intermediateUpdate,
        (void)requiredIntermediateVariables;
    if (!instanceName || !*instanceName) {
        instantiate_error(logMessage, instanceEnvironment,
                          "fmi3InstantiateCoSimulation: Invalid argument instanceName = NULL or"
                          " empty.");
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, MODEL_GUID) != 0) {
        instantiate_error(logMessage, instanceEnvironment,
                          "fmi3InstantiateCoSimulation: Wrong instantiationToken, expected "
                          MODEL_GUID ".");
        return NULL;
    }
    if (eventModeUsed) {
        instantiate_error(logMessage, instanceEnvironment,
                          "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU has no"
                          " event mode (hasEventMode = false).");
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        instantiate_error(logMessage, instanceEnvironment,
                          "fmi3InstantiateCoSimulation: this FMU provides no intermediate"
                          " variables (nRequiredIntermediateVariables must be 0).");
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    len = strlen(instanceName) + 1;
    if (inst) inst->name = (char *)malloc(len);
    if (!inst || !inst->name) {
        free(inst);
        instantiate_error(logMessage, instanceEnvironment,
                          "fmi3InstantiateCoSimulation: Out of memory.");
        return NULL;
    }
    memcpy(inst->name, instanceName, len);
    inst->env = instanceEnvironment;
    inst->logger = logMessage;
    inst->log_errors = 1; /* errors are reported unless switched off by fmi3SetDebugLogging */
    inst->log_events = inst->log_all = loggingOn != fmi3False;
    inst->state = Instantiated;
    model_defaults(&inst->m);
    return inst;
}

void fmi3FreeInstance(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, MASK_fmi3FreeInstance, "fmi3FreeInstance")) return;
    free(inst->name);
    free(inst);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    ENTER(fmi3EnterInitializationMode);
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    if (!isfinite(startTime)) {
        LOG_ERROR("%s: startTime must be finite but was %g.", fname, startTime);
        return fmi3Error;
    }
    inst->m.time = startTime;
    inst->state = InitializationMode;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    char err[ERRLEN];
    ENTER(fmi3ExitInitializationMode);
    if (model_check_parameters(&inst->m, err, sizeof(err)) ||
        model_start(&inst->m, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return fmi3Error;
    }
    inst->state = StepMode;
    LOG_EVENT("%s: t = %g, q1 = %.9g rad, q2 = %.9g rad, tip (%.9g, %.9g) m, f_e = %g N.", fname,
              inst->m.time, inst->m.s[0], inst->m.s[1], inst->m.out_x, inst->m.out_y,
              inst->m.out_f_e);
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    ENTER_MASK(fmi3EnterEventMode, MASK_NONE);
    return fmi3Error;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    ENTER(fmi3Terminate);
    inst->state = Terminated;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    ENTER(fmi3Reset);
    model_defaults(&inst->m);
    inst->state = Instantiated;
    return fmi3OK;
}

/* ---------------------------------------------------------------- get / set */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    size_t i;
    ENTER_MASK(fmi3GetFloat64, MASK_GET);
    CHECK_ARRAYS(values)
    if (check_vrs(inst, fname, valueReferences, nValueReferences, "Float64")) return fmi3Error;
    refresh_initial_outputs(inst);
    for (i = 0; i < nValueReferences; i++)
        values[i] = valueReferences[i] == VR_TIME ? inst->m.time
                                                  : model_get_real(&inst->m, valueReferences[i]);
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    size_t i;
    ENTER_MASK(fmi3GetInt32, MASK_GET);
    CHECK_ARRAYS(values)
    if (check_vrs(inst, fname, valueReferences, nValueReferences, "Int32")) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        values[i] = model_get_integer(&inst->m, valueReferences[i]);
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Boolean values[], size_t nValues) {
    size_t i;
    ENTER_MASK(fmi3GetBoolean, MASK_GET);
    CHECK_ARRAYS(values)
    if (check_vrs(inst, fname, valueReferences, nValueReferences, "Boolean")) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        values[i] = model_get_boolean(&inst->m, valueReferences[i]) ? fmi3True : fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    size_t i;
    ENTER_MASK(fmi3SetFloat64, MASK_SET);
    CHECK_ARRAYS(values)
    if (check_vrs(inst, fname, valueReferences, nValueReferences, "Float64")) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        if (check_set(inst, fname, valueReferences[i], TYPE_REAL, values[i])) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) model_set_real(&inst->m, valueReferences[i], values[i]);
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    size_t i;
    ENTER_MASK(fmi3SetInt32, MASK_SET);
    CHECK_ARRAYS(values)
    if (check_vrs(inst, fname, valueReferences, nValueReferences, "Int32")) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        if (check_set(inst, fname, valueReferences[i], TYPE_INTEGER, values[i])) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        model_set_integer(&inst->m, valueReferences[i], values[i]);
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Boolean values[], size_t nValues) {
    size_t i;
    ENTER_MASK(fmi3SetBoolean, MASK_SET);
    CHECK_ARRAYS(values)
    if (check_vrs(inst, fname, valueReferences, nValueReferences, "Boolean")) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        if (check_set(inst, fname, valueReferences[i], TYPE_BOOLEAN, values[i] != fmi3False))
            return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        model_set_boolean(&inst->m, valueReferences[i], values[i] != fmi3False);
    return fmi3OK;
}

/* Types this FMU has no variable of: every value reference is refused (none for nvr = 0). */
#define NO_VARIABLES_OF_TYPE(F, TYPE, MASK, VALUES_DECL)                                           \
    fmi3Status F(fmi3Instance instance, const fmi3ValueReference valueReferences[],                \
                 size_t nValueReferences, VALUES_DECL, size_t nValues) {                           \
        ENTER_MASK(F, MASK);                                                                       \
        CHECK_ARRAYS(values)                                                                       \
        return check_vrs(inst, fname, valueReferences, nValueReferences, TYPE);                    \
    }

NO_VARIABLES_OF_TYPE(fmi3GetFloat32, "Float32", MASK_GET, fmi3Float32 values[])
NO_VARIABLES_OF_TYPE(fmi3GetInt8, "Int8", MASK_GET, fmi3Int8 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt8, "UInt8", MASK_GET, fmi3UInt8 values[])
NO_VARIABLES_OF_TYPE(fmi3GetInt16, "Int16", MASK_GET, fmi3Int16 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt16, "UInt16", MASK_GET, fmi3UInt16 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt32, "UInt32", MASK_GET, fmi3UInt32 values[])
NO_VARIABLES_OF_TYPE(fmi3GetInt64, "Int64", MASK_GET, fmi3Int64 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt64, "UInt64", MASK_GET, fmi3UInt64 values[])
NO_VARIABLES_OF_TYPE(fmi3GetString, "String", MASK_GET, fmi3String values[])
NO_VARIABLES_OF_TYPE(fmi3SetFloat32, "Float32", MASK_SET, const fmi3Float32 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt8, "Int8", MASK_SET, const fmi3Int8 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt8, "UInt8", MASK_SET, const fmi3UInt8 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt16, "Int16", MASK_SET, const fmi3Int16 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt16, "UInt16", MASK_SET, const fmi3UInt16 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt32, "UInt32", MASK_SET, const fmi3UInt32 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt64, "Int64", MASK_SET, const fmi3Int64 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt64, "UInt64", MASK_SET, const fmi3UInt64 values[])
NO_VARIABLES_OF_TYPE(fmi3SetString, "String", MASK_SET, const fmi3String values[])

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    ENTER_MASK(fmi3GetBinary, MASK_GET);
    (void)valueSizes;
    CHECK_ARRAYS(values)
    return check_vrs(inst, fname, valueReferences, nValueReferences, "Binary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    ENTER_MASK(fmi3SetBinary, MASK_SET);
    (void)valueSizes;
    CHECK_ARRAYS(values)
    return check_vrs(inst, fname, valueReferences, nValueReferences, "Binary");
}

/* ---------------------------------------------------------------- FMU state */

static int valid_saved_state(const SavedState *s) {
    return s->magic == SAVED_STATE_MAGIC && s->version == SAVED_STATE_VERSION &&
           s->size == sizeof(SavedState) && (s->state & ALL_STATES) &&
           !(s->state & (s->state - 1));
}

static SavedState *new_saved_state(fmi3FMUState *FMUState) {
    if (!*FMUState) *FMUState = calloc(1, sizeof(SavedState));
    return (SavedState *)*FMUState;
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    SavedState *s;
    ENTER_MASK(fmi3GetFMUState, MASK_STATE);
    CHECK_PTR(FMUState)
    if (*FMUState && !valid_saved_state((const SavedState *)*FMUState)) {
        LOG_ERROR("%s: *FMUState was not made by this FMU (pass NULL for a new one).", fname);
        return fmi3Error;
    }
    s = new_saved_state(FMUState);
    if (!s) {
        LOG_ERROR("%s: Out of memory.", fname);
        return fmi3Error;
    }
    s->magic = SAVED_STATE_MAGIC;
    s->version = SAVED_STATE_VERSION;
    s->size = sizeof(SavedState);
    s->state = inst->state;
    memcpy(&s->m, &inst->m, sizeof(ModelData));
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    const SavedState *s = (const SavedState *)FMUState;
    ENTER_MASK(fmi3SetFMUState, MASK_STATE);
    CHECK_PTR(FMUState)
    if (!valid_saved_state(s)) {
        LOG_ERROR("%s: FMUState was not made by this FMU.", fname);
        return fmi3Error;
    }
    inst->state = s->state;
    memcpy(&inst->m, &s->m, sizeof(ModelData));
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER_MASK(fmi3FreeFMUState, MASK_STATE);
    CHECK_PTR(FMUState)
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    ENTER_MASK(fmi3SerializedFMUStateSize, MASK_STATE);
    CHECK_PTR(FMUState)
    CHECK_PTR(size)
    *size = sizeof(SavedState);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    ENTER_MASK(fmi3SerializeFMUState, MASK_STATE);
    CHECK_PTR(FMUState)
    CHECK_PTR(serializedState)
    if (!valid_saved_state((const SavedState *)FMUState)) {
        LOG_ERROR("%s: FMUState was not made by this FMU.", fname);
        return fmi3Error;
    }
    if (size < sizeof(SavedState)) {
        LOG_ERROR("%s: size = %lu is too small, a serialized state needs %lu bytes.", fname,
                  (unsigned long)size, (unsigned long)sizeof(SavedState));
        return fmi3Error;
    }
    memcpy(serializedState, FMUState, sizeof(SavedState));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    SavedState copy, *s;
    ENTER_MASK(fmi3DeserializeFMUState, MASK_STATE);
    CHECK_PTR(serializedState)
    CHECK_PTR(FMUState)
    if (size != sizeof(SavedState)) {
        LOG_ERROR("%s: size = %lu, but a serialized state of this FMU has %lu bytes.", fname,
                  (unsigned long)size, (unsigned long)sizeof(SavedState));
        return fmi3Error;
    }
    memcpy(&copy, serializedState, sizeof(SavedState));
    if (!valid_saved_state(&copy)) {
        LOG_ERROR("%s: The bytes are not a state serialized by this FMU.", fname);
        return fmi3Error;
    }
    if (*FMUState && !valid_saved_state((const SavedState *)*FMUState)) {
        LOG_ERROR("%s: *FMUState was not made by this FMU (pass NULL for a new one).", fname);
        return fmi3Error;
    }
    s = new_saved_state(FMUState);
    if (!s) {
        LOG_ERROR("%s: Out of memory.", fname);
        return fmi3Error;
    }
    memcpy(s, &copy, sizeof(SavedState));
    return fmi3OK;
}

/* ---------------------------------------------------------------- co-simulation */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    char err[ERRLEN];
    const double h = communicationStepSize, t = currentCommunicationPoint;
    int was_in_contact;
    ENTER(fmi3DoStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_PTR(eventHandlingNeeded)
    CHECK_PTR(terminateSimulation)
    CHECK_PTR(earlyReturn)
    CHECK_PTR(lastSuccessfulTime)
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = inst->m.time;
    if (!(h > 0.0) || !isfinite(h)) {
        LOG_ERROR("%s: Communication step size must be > 0 but was %g.", fname, h);
        return fmi3Error;
    }
    if (!(fabs(t - inst->m.time) <= 1e-12 * fmax(1.0, fabs(inst->m.time)))) {
        LOG_ERROR("%s: currentCommunicationPoint = %.17g does not match the FMU's time %.17g.",
                  fname, t, inst->m.time);
        return fmi3Error;
    }
    if (model_advance(&inst->m, h, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return fmi3Error;
    }
    was_in_contact = inst->m.in_contact;
    inst->m.time = t + h;
    model_outputs(&inst->m);
    *lastSuccessfulTime = inst->m.time;
    if (inst->m.in_contact != was_in_contact)
        LOG_EVENT("%s: Contact %s at t = %.17g (x = %.9g m, x_e = %.9g m).", fname,
                  inst->m.in_contact ? "begins" : "ends", inst->m.time, inst->m.out_x,
                  inst->m.out_x_e);
    return fmi3OK;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    /* only from event mode, which this FMU does not have */
    ENTER_MASK(fmi3EnterStepMode, MASK_NONE);
    return fmi3Error;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    ENTER_MASK(fmi3GetOutputDerivatives, StepMode | Terminated);
    (void)valueReferences, (void)nValueReferences, (void)orders, (void)values, (void)nValues;
    NOT_PROVIDED("maxOutputDerivativeOrder = 0");
}

/* ---------------------------------------------------------------- not provided */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    ENTER_MASK(fmi3GetNumberOfVariableDependencies, ALL_STATES);
    (void)valueReference, (void)nDependencies;
    NOT_PROVIDED("the dependencies are in modelDescription.xml");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    ENTER_MASK(fmi3GetVariableDependencies, ALL_STATES);
    (void)dependent, (void)elementIndicesOfDependent, (void)independents,
        (void)elementIndicesOfIndependents, (void)dependencyKinds, (void)nDependencies;
    NOT_PROVIDED("the dependencies are in modelDescription.xml");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    ENTER_MASK(fmi3GetDirectionalDerivative, MASK_GET);
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed,
        (void)sensitivity, (void)nSensitivity;
    NOT_PROVIDED("providesDirectionalDerivatives = false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    ENTER_MASK(fmi3GetAdjointDerivative, MASK_GET);
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed,
        (void)sensitivity, (void)nSensitivity;
    NOT_PROVIDED("providesAdjointDerivatives = false");
}

/* No structural parameters: configuration mode cannot be entered. */
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    ENTER_MASK(fmi3EnterConfigurationMode, Instantiated | StepMode);
    NOT_PROVIDED("this FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    ENTER_MASK(fmi3ExitConfigurationMode, MASK_NONE);
    return fmi3Error;
}

/* Clocks: this FMU has none. DECLS is the parenthesized rest of the parameter list. */
#define UNPAREN(...) __VA_ARGS__
#define NO_CLOCKS(F, DECLS, ...)                                                                   \
    fmi3Status F(fmi3Instance instance, const fmi3ValueReference valueReferences[],                \
                 size_t nValueReferences, UNPAREN DECLS) {                                         \
        ENTER_MASK(F, ALL_STATES);                                                                 \
        (void)valueReferences, (void)nValueReferences, __VA_ARGS__;                                \
        NOT_PROVIDED("this FMU has no clocks");                                                    \
    }

NO_CLOCKS(fmi3GetClock, (fmi3Clock values[]), (void)values)
NO_CLOCKS(fmi3SetClock, (const fmi3Clock values[]), (void)values)
NO_CLOCKS(fmi3GetIntervalDecimal, (fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]),
          (void)intervals, (void)qualifiers)
NO_CLOCKS(fmi3GetIntervalFraction,
          (fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]),
          (void)counters, (void)resolutions, (void)qualifiers)
NO_CLOCKS(fmi3GetShiftDecimal, (fmi3Float64 shifts[]), (void)shifts)
NO_CLOCKS(fmi3GetShiftFraction, (fmi3UInt64 counters[], fmi3UInt64 resolutions[]),
          (void)counters, (void)resolutions)
NO_CLOCKS(fmi3SetIntervalDecimal, (const fmi3Float64 intervals[]), (void)intervals)
NO_CLOCKS(fmi3SetIntervalFraction, (const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]),
          (void)counters, (void)resolutions)
NO_CLOCKS(fmi3SetShiftDecimal, (const fmi3Float64 shifts[]), (void)shifts)
NO_CLOCKS(fmi3SetShiftFraction, (const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]),
          (void)counters, (void)resolutions)

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    ENTER_MASK(fmi3ActivateModelPartition, MASK_NONE);
    (void)clockReference, (void)activationTime;
    return fmi3Error;
}

/* Event mode only (and Model Exchange): never reachable here. */
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    ENTER_MASK(fmi3EvaluateDiscreteStates, MASK_NONE);
    return fmi3Error;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    ENTER_MASK(fmi3UpdateDiscreteStates, MASK_NONE);
    (void)discreteStatesNeedUpdate, (void)terminateSimulation,
        (void)nominalsOfContinuousStatesChanged, (void)valuesOfContinuousStatesChanged,
        (void)nextEventTimeDefined, (void)nextEventTime;
    return fmi3Error;
}

/* Model Exchange: an instance of this FMU is never a Model Exchange one. */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    ENTER_MASK(fmi3EnterContinuousTimeMode, MASK_NONE);
    return fmi3Error;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    ENTER_MASK(fmi3CompletedIntegratorStep, MASK_NONE);
    (void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode, (void)terminateSimulation;
    return fmi3Error;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    ENTER_MASK(fmi3SetTime, MASK_NONE);
    (void)time;
    return fmi3Error;
}

#define ME_ARRAY(F, TYPE, NAME)                                                                    \
    fmi3Status F(fmi3Instance instance, TYPE NAME[], size_t n) {                                   \
        ENTER_MASK(F, MASK_NONE);                                                                  \
        (void)NAME, (void)n;                                                                       \
        return fmi3Error;                                                                          \
    }

ME_ARRAY(fmi3SetContinuousStates, const fmi3Float64, continuousStates)
ME_ARRAY(fmi3GetContinuousStateDerivatives, fmi3Float64, derivatives)
ME_ARRAY(fmi3GetEventIndicators, fmi3Float64, eventIndicators)
ME_ARRAY(fmi3GetContinuousStates, fmi3Float64, continuousStates)
ME_ARRAY(fmi3GetNominalsOfContinuousStates, fmi3Float64, nominals)

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    ENTER_MASK(fmi3GetNumberOfEventIndicators, MASK_NONE);
    (void)nEventIndicators;
    return fmi3Error;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    ENTER_MASK(fmi3GetNumberOfContinuousStates, MASK_NONE);
    (void)nContinuousStates;
    return fmi3Error;
}
