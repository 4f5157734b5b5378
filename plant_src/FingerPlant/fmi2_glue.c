/* FMI 2.0 co-simulation layer: instance lifecycle, state machine, logging,
   argument checks, FMU state. The physics lives in model.c. */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

/* The states this FMU can be in. doStep is synchronous and an error leaves
   the instance as it was, so StepInProgress, StepFailed, StepCanceled and the
   error state are never entered. */
typedef enum {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    Terminated = 1 << 3
} FmiState;

#define ALL_STATES (Instantiated | InitializationMode | StepComplete | Terminated)

#define MASK_fmi2SetDebugLogging ALL_STATES
#define MASK_fmi2FreeInstance ALL_STATES
#define MASK_fmi2SetupExperiment Instantiated
#define MASK_fmi2EnterInitializationMode Instantiated
#define MASK_fmi2ExitInitializationMode InitializationMode
#define MASK_fmi2Terminate StepComplete
#define MASK_fmi2Reset ALL_STATES
#define MASK_fmi2GetReal (InitializationMode | StepComplete | Terminated)
#define MASK_fmi2GetInteger MASK_fmi2GetReal
#define MASK_fmi2GetBoolean MASK_fmi2GetReal
#define MASK_fmi2GetString MASK_fmi2GetReal
#define MASK_fmi2SetReal (Instantiated | InitializationMode | StepComplete)
#define MASK_fmi2SetInteger MASK_fmi2SetReal
#define MASK_fmi2SetBoolean MASK_fmi2SetReal
#define MASK_fmi2SetString MASK_fmi2SetReal
#define MASK_fmi2GetFMUstate ALL_STATES
#define MASK_fmi2SetFMUstate ALL_STATES
#define MASK_fmi2FreeFMUstate ALL_STATES
#define MASK_fmi2SerializedFMUstateSize ALL_STATES
#define MASK_fmi2SerializeFMUstate ALL_STATES
#define MASK_fmi2DeSerializeFMUstate ALL_STATES
#define MASK_fmi2GetDirectionalDerivative (InitializationMode | StepComplete | Terminated)
#define MASK_fmi2SetRealInputDerivatives (Instantiated | InitializationMode | StepComplete)
#define MASK_fmi2GetRealOutputDerivatives (StepComplete | Terminated)
#define MASK_fmi2DoStep StepComplete
#define MASK_fmi2CancelStep 0 /* only in StepInProgress, which never happens */
#define MASK_fmi2GetStatus (StepComplete | Terminated)
#define MASK_fmi2GetRealStatus MASK_fmi2GetStatus
#define MASK_fmi2GetIntegerStatus MASK_fmi2GetStatus
#define MASK_fmi2GetBooleanStatus MASK_fmi2GetStatus
#define MASK_fmi2GetStringStatus MASK_fmi2GetStatus

typedef struct {
    char *name;
    fmi2CallbackFunctions cb;
    int log_events, log_errors, log_all;
    FmiState state;
    ModelData m;
} Instance;

#define SAVED_STATE_MAGIC 0x46504c54u /* "FPLT" */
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

/* The message is passed as the logger's format string, so it must not
   carry a '%' of its own. */
static void log_message(Instance *inst, fmi2Status status, const char *category,
                        const char *fmt, ...) {
    char msg[ERRLEN + 128];
    int *flag = category_flag(inst, category);
    va_list args;
    char *p;
    if (!inst->cb.logger || !flag || !*flag) return;
    va_start(args, fmt);
    vsnprintf(msg, sizeof(msg), fmt, args);
    va_end(args);
    for (p = msg; *p; p++)
        if (*p == '%') *p = '?';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, msg);
}

#define LOG_ERROR(...) log_message(inst, fmi2Error, "logStatusError", __VA_ARGS__)
#define LOG_EVENT(...) log_message(inst, fmi2OK, "logEvents", __VA_ARGS__)

static const char *state_name(FmiState s) {
    switch (s) {
    case Instantiated: return "Instantiated";
    case InitializationMode: return "InitializationMode";
    case StepComplete: return "StepComplete";
    case Terminated: return "Terminated";
    default: return "?";
    }
}

/* ---------------------------------------------------------------- checks */

static int allowed(Instance *inst, int mask, const char *function) {
    if (!inst) return 0;
    if (!(inst->state & mask)) {
        log_message(inst, fmi2Error, "logStatusError",
                    "%s: Illegal call sequence (the instance is in state %s).", function,
                    state_name(inst->state));
        return 0;
    }
    log_message(inst, fmi2OK, "logAll", "%s", function);
    return 1;
}

/* One check at the top of each function: null instance, illegal call sequence. */
#define ENTER(F)                                                                                   \
    Instance *inst = (Instance *)c;                                                                \
    static const char *const fname = #F;                                                           \
    if (!allowed(inst, MASK_##F, fname)) return fmi2Error

#define CHECK_PTR(P)                                                                               \
    if (!(P)) {                                                                                    \
        LOG_ERROR("%s: Invalid argument " #P " = NULL.", fname);                                   \
        return fmi2Error;                                                                          \
    }

#define CHECK_ARRAYS(VR, VALUE)                                                                    \
    if (nvr > 0) {                                                                                 \
        CHECK_PTR(VR)                                                                              \
        CHECK_PTR(VALUE)                                                                           \
    }

/* ---------------------------------------------------------------- common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    size_t i;
    ENTER(fmi2SetDebugLogging);
    if (nCategories == 0) {
        inst->log_events = inst->log_errors = inst->log_all = loggingOn != fmi2False;
        return fmi2OK;
    }
    CHECK_PTR(categories)
    for (i = 0; i < nCategories; i++) {
        if (!categories[i]) {
            LOG_ERROR("%s: Invalid argument categories[%lu] = NULL.", fname, (unsigned long)i);
            return fmi2Error;
        }
        if (!category_flag(inst, categories[i])) {
            LOG_ERROR("%s: Unknown log category (argument categories[%lu]); this FMU has"
                      " logEvents, logStatusError and logAll.", fname, (unsigned long)i);
            return fmi2Error;
        }
    }
    for (i = 0; i < nCategories; i++) *category_flag(inst, categories[i]) = loggingOn != fmi2False;
    return fmi2OK;
}

static void instantiate_error(const fmi2CallbackFunctions *f, fmi2String name, const char *msg) {
    if (f && f->logger) f->logger(f->componentEnvironment, name ? name : "?", fmi2Error,
                                  "logStatusError", msg);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    Instance *inst;
    size_t len;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) {
        instantiate_error(functions, instanceName,
                          "fmi2Instantiate: Invalid argument functions: allocateMemory and"
                          " freeMemory are required.");
        return NULL;
    }
    if (!instanceName || !*instanceName) {
        instantiate_error(functions, instanceName,
                          "fmi2Instantiate: Invalid argument instanceName = NULL or empty.");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        instantiate_error(functions, instanceName,
                          "fmi2Instantiate: FingerPlant supports co-simulation only"
                          " (fmuType must be fmi2CoSimulation).");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        instantiate_error(functions, instanceName,
                          "fmi2Instantiate: Wrong GUID, expected " MODEL_GUID ".");
        return NULL;
    }
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    len = strlen(instanceName) + 1;
    if (inst) inst->name = (char *)functions->allocateMemory(len, 1);
    if (!inst || !inst->name) {
        if (inst) functions->freeMemory(inst);
        instantiate_error(functions, instanceName, "fmi2Instantiate: Out of memory.");
        return NULL;
    }
    memcpy(inst->name, instanceName, len);
    inst->cb = *functions;
    inst->log_errors = 1; /* errors are reported unless switched off by fmi2SetDebugLogging */
    inst->log_events = inst->log_all = loggingOn != fmi2False;
    inst->state = Instantiated;
    model_defaults(&inst->m);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    fmi2CallbackFreeMemory release;
    Instance *inst = (Instance *)c;
    if (!allowed(inst, MASK_fmi2FreeInstance, "fmi2FreeInstance")) return;
    release = inst->cb.freeMemory;
    release(inst->name);
    release(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime) {
    ENTER(fmi2SetupExperiment);
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!isfinite(startTime)) {
        LOG_ERROR("%s: startTime must be finite but was %g.", fname, startTime);
        return fmi2Error;
    }
    inst->m.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ENTER(fmi2EnterInitializationMode);
    inst->state = InitializationMode;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    char err[ERRLEN];
    ENTER(fmi2ExitInitializationMode);
    if (model_check_parameters(&inst->m, err, sizeof(err)) ||
        model_start(&inst->m, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return fmi2Error;
    }
    inst->state = StepComplete;
    LOG_EVENT("%s: t = %g, q1 = %.9g rad, q2 = %.9g rad, tip (%.9g, %.9g) m, f_e = %g N.", fname,
              inst->m.time, inst->m.s[0], inst->m.s[1], inst->m.out_x, inst->m.out_y,
              inst->m.out_f_e);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ENTER(fmi2Terminate);
    inst->state = Terminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    ENTER(fmi2Reset);
    model_defaults(&inst->m);
    inst->state = Instantiated;
    return fmi2OK;
}

/* ---------------------------------------------------------------- get / set */

/* In initialization mode the outputs follow the parameters set so far. */
static void refresh_initial_outputs(Instance *inst) {
    if (inst->state == InitializationMode && !model_check_parameters(&inst->m, NULL, 0))
        model_start(&inst->m, NULL, 0);
}

static fmi2Status check_vrs(Instance *inst, const char *fname, const fmi2ValueReference vr[],
                            size_t nvr, VarType type) {
    char err[ERRLEN];
    size_t i;
    for (i = 0; i < nvr; i++)
        if (model_check_vr(vr[i], type, err, sizeof(err))) {
            LOG_ERROR("%s: %s", fname, err);
            return fmi2Error;
        }
    return fmi2OK;
}

/* Every value is checked before any is written, so a refused call changes nothing. */
static fmi2Status check_set(Instance *inst, const char *fname, fmi2ValueReference vr,
                            VarType type, double value) {
    char err[ERRLEN];
    int writable = (inst->state & (Instantiated | InitializationMode)) != 0;
    if (model_check_set(vr, type, value, writable, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    size_t i;
    ENTER(fmi2GetReal);
    CHECK_ARRAYS(vr, value)
    if (check_vrs(inst, fname, vr, nvr, TYPE_REAL)) return fmi2Error;
    refresh_initial_outputs(inst);
    for (i = 0; i < nvr; i++) value[i] = model_get_real(&inst->m, vr[i]);
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    size_t i;
    ENTER(fmi2GetInteger);
    CHECK_ARRAYS(vr, value)
    if (check_vrs(inst, fname, vr, nvr, TYPE_INTEGER)) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = model_get_integer(&inst->m, vr[i]);
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    size_t i;
    ENTER(fmi2GetBoolean);
    CHECK_ARRAYS(vr, value)
    if (check_vrs(inst, fname, vr, nvr, TYPE_BOOLEAN)) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = model_get_boolean(&inst->m, vr[i]) ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    ENTER(fmi2GetString);
    CHECK_ARRAYS(vr, value)
    return check_vrs(inst, fname, vr, nvr, TYPE_STRING); /* there are no String variables */
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    size_t i;
    ENTER(fmi2SetReal);
    CHECK_ARRAYS(vr, value)
    for (i = 0; i < nvr; i++)
        if (check_set(inst, fname, vr[i], TYPE_REAL, value[i])) return fmi2Error;
    for (i = 0; i < nvr; i++) model_set_real(&inst->m, vr[i], value[i]);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    size_t i;
    ENTER(fmi2SetInteger);
    CHECK_ARRAYS(vr, value)
    for (i = 0; i < nvr; i++)
        if (check_set(inst, fname, vr[i], TYPE_INTEGER, value[i])) return fmi2Error;
    for (i = 0; i < nvr; i++) model_set_integer(&inst->m, vr[i], value[i]);
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    size_t i;
    ENTER(fmi2SetBoolean);
    CHECK_ARRAYS(vr, value)
    for (i = 0; i < nvr; i++)
        if (check_set(inst, fname, vr[i], TYPE_BOOLEAN, value[i] != fmi2False)) return fmi2Error;
    for (i = 0; i < nvr; i++) model_set_boolean(&inst->m, vr[i], value[i] != fmi2False);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    ENTER(fmi2SetString);
    CHECK_ARRAYS(vr, value)
    return check_vrs(inst, fname, vr, nvr, TYPE_STRING);
}

/* ---------------------------------------------------------------- FMU state */

static int valid_saved_state(const SavedState *s) {
    return s->magic == SAVED_STATE_MAGIC && s->version == SAVED_STATE_VERSION &&
           s->size == sizeof(SavedState) && (s->state & ALL_STATES) &&
           !(s->state & (s->state - 1));
}

static SavedState *new_saved_state(Instance *inst, fmi2FMUstate *FMUstate) {
    if (!*FMUstate) *FMUstate = inst->cb.allocateMemory(1, sizeof(SavedState));
    return (SavedState *)*FMUstate;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    SavedState *s;
    ENTER(fmi2GetFMUstate);
    CHECK_PTR(FMUstate)
    s = new_saved_state(inst, FMUstate);
    if (!s) {
        LOG_ERROR("%s: Out of memory.", fname);
        return fmi2Error;
    }
    s->magic = SAVED_STATE_MAGIC;
    s->version = SAVED_STATE_VERSION;
    s->size = sizeof(SavedState);
    s->state = inst->state;
    memcpy(&s->m, &inst->m, sizeof(ModelData));
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    const SavedState *s = (const SavedState *)FMUstate;
    ENTER(fmi2SetFMUstate);
    CHECK_PTR(FMUstate)
    if (!valid_saved_state(s)) {
        LOG_ERROR("%s: FMUstate was not made by this FMU.", fname);
        return fmi2Error;
    }
    inst->state = s->state;
    memcpy(&inst->m, &s->m, sizeof(ModelData));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    ENTER(fmi2FreeFMUstate);
    CHECK_PTR(FMUstate)
    if (*FMUstate) inst->cb.freeMemory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    ENTER(fmi2SerializedFMUstateSize);
    CHECK_PTR(FMUstate)
    CHECK_PTR(size)
    *size = sizeof(SavedState);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    ENTER(fmi2SerializeFMUstate);
    CHECK_PTR(FMUstate)
    CHECK_PTR(serializedState)
    if (!valid_saved_state((const SavedState *)FMUstate)) {
        LOG_ERROR("%s: FMUstate was not made by this FMU.", fname);
        return fmi2Error;
    }
    if (size < sizeof(SavedState)) {
        LOG_ERROR("%s: size = %lu is too small, a serialized state needs %lu bytes.", fname,
                  (unsigned long)size, (unsigned long)sizeof(SavedState));
        return fmi2Error;
    }
    memcpy(serializedState, FMUstate, sizeof(SavedState));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    SavedState copy, *s;
    ENTER(fmi2DeSerializeFMUstate);
    CHECK_PTR(serializedState)
    CHECK_PTR(FMUstate)
    if (size != sizeof(SavedState)) {
        LOG_ERROR("%s: size = %lu, but a serialized state of this FMU has %lu bytes.", fname,
                  (unsigned long)size, (unsigned long)sizeof(SavedState));
        return fmi2Error;
    }
    memcpy(&copy, serializedState, sizeof(SavedState));
    if (!valid_saved_state(&copy)) {
        LOG_ERROR("%s: The bytes are not a state serialized by this FMU.", fname);
        return fmi2Error;
    }
    s = new_saved_state(inst, FMUstate);
    if (!s) {
        LOG_ERROR("%s: Out of memory.", fname);
        return fmi2Error;
    }
    memcpy(s, &copy, sizeof(SavedState));
    return fmi2OK;
}

/* ---------------------------------------------------------------- not provided */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    ENTER(fmi2GetDirectionalDerivative);
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown,
        (void)dvUnknown;
    LOG_ERROR("%s: Not provided (providesDirectionalDerivative = false).", fname);
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    ENTER(fmi2SetRealInputDerivatives);
    (void)vr, (void)nvr, (void)order, (void)value;
    LOG_ERROR("%s: Not provided (canInterpolateInputs = false).", fname);
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    ENTER(fmi2GetRealOutputDerivatives);
    (void)vr, (void)nvr, (void)order, (void)value;
    LOG_ERROR("%s: Not provided (maxOutputDerivativeOrder = 0).", fname);
    return fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    ENTER(fmi2CancelStep);
    return fmi2Error;
}

/* ---------------------------------------------------------------- co-simulation */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    char err[ERRLEN];
    const double h = communicationStepSize, t = currentCommunicationPoint;
    int was_in_contact;
    ENTER(fmi2DoStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!(h > 0.0) || !isfinite(h)) {
        LOG_ERROR("%s: Communication step size must be > 0 but was %g.", fname, h);
        return fmi2Error;
    }
    if (!(fabs(t - inst->m.time) <= 1e-12 * fmax(1.0, fabs(inst->m.time)))) {
        LOG_ERROR("%s: currentCommunicationPoint = %.17g does not match the FMU's time %.17g.",
                  fname, t, inst->m.time);
        return fmi2Error;
    }
    if (model_advance(&inst->m, h, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return fmi2Error;
    }
    was_in_contact = inst->m.in_contact;
    inst->m.time = t + h;
    model_outputs(&inst->m);
    if (inst->m.in_contact != was_in_contact)
        LOG_EVENT("%s: Contact %s at t = %.17g (x = %.9g m, x_e = %.9g m).", fname,
                  inst->m.in_contact ? "begins" : "ends", inst->m.time, inst->m.out_x,
                  inst->m.out_x_e);
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    ENTER(fmi2GetStatus);
    (void)s;
    CHECK_PTR(value)
    return fmi2Discard; /* doStep never returns fmi2Pending: no status to report */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    ENTER(fmi2GetRealStatus);
    CHECK_PTR(value)
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = inst->m.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    ENTER(fmi2GetIntegerStatus);
    (void)s;
    CHECK_PTR(value)
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    ENTER(fmi2GetBooleanStatus);
    CHECK_PTR(value)
    if (s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    ENTER(fmi2GetStringStatus);
    (void)s;
    CHECK_PTR(value)
    return fmi2Discard;
}
