/* FMI 2.0 co-simulation layer of FatController: the fmi2* functions, their arguments, the
   allowed states of each (a mask per function, as plant_src/FingerPlant), logging and FMU
   states. The controller itself is model.c around the kernel fat_kernel.c.

   Timing (docs/export.md): the outputs at a communication point t_k are the kernel's sample
   at t_k from the inputs the FMU had during the step that ended there, i.e. those set at
   t_(k-1); at the start time, the sample from the inputs set in initialization mode. No
   output depends directly on an input (no feedthrough); doStep from t_(k-1) computes them. */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "config.h"
#include "model.h"

typedef enum {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepMode = 1 << 2,
    Terminated = 1 << 3
} FmuState;

#define ALL_STATES (Instantiated | InitializationMode | StepMode | Terminated)
#define MASK_fmi2SetDebugLogging ALL_STATES
#define MASK_fmi2FreeInstance ALL_STATES
#define MASK_fmi2SetupExperiment Instantiated
#define MASK_fmi2EnterInitializationMode Instantiated
#define MASK_fmi2ExitInitializationMode InitializationMode
#define MASK_fmi2Terminate StepMode
#define MASK_fmi2Reset ALL_STATES
#define MASK_GET (InitializationMode | StepMode | Terminated)
#define MASK_SET (Instantiated | InitializationMode | StepMode)
#define MASK_fmi2GetReal MASK_GET
#define MASK_fmi2GetInteger MASK_GET
#define MASK_fmi2GetBoolean MASK_GET
#define MASK_fmi2GetString MASK_GET
#define MASK_fmi2SetReal MASK_SET
#define MASK_fmi2SetInteger MASK_SET
#define MASK_fmi2SetBoolean MASK_SET
#define MASK_fmi2SetString MASK_SET
#define MASK_fmi2GetFMUstate MASK_GET
#define MASK_fmi2SetFMUstate MASK_GET
#define MASK_fmi2FreeFMUstate ALL_STATES
#define MASK_fmi2SerializedFMUstateSize ALL_STATES
#define MASK_fmi2SerializeFMUstate ALL_STATES
#define MASK_fmi2DeSerializeFMUstate ALL_STATES
#define MASK_fmi2GetDirectionalDerivative MASK_GET
#define MASK_fmi2SetRealInputDerivatives MASK_SET
#define MASK_fmi2GetRealOutputDerivatives (StepMode | Terminated)
#define MASK_fmi2DoStep StepMode
#define MASK_fmi2CancelStep 0 /* only in StepInProgress, which never happens */
#define MASK_fmi2GetStatus (StepMode | Terminated)

#define LIVE 0x4641544cu        /* "FATL" */
#define STATE_MAGIC 0x46415453u /* "FATS" */
#define STATE_VERSION 1u
#define ERRLEN 512

typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    unsigned live; /* LIVE while the instance exists */
    int log_all, log_errors, log_events;
    FmuState state;
    ModelData m;
    ModelData scratch; /* the outputs read in initialization mode are computed on a copy */
} Instance;

/* A saved FMU state: the model data, tagged. */
typedef struct {
    unsigned magic, version;
    ModelData m;
} Saved;

/* Passes one message to the importer's logger; a '%' becomes '?' (the message is the logger's
   format string, and an importer such as fmpy does not format it). */
static void fmu_log(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...) {
    char msg[ERRLEN];
    va_list ap;
    if (!inst->cb.logger) return;
    if (status == fmi2OK && !(inst->log_all || (inst->log_events && strcmp(category, "logEvents") == 0)))
        return;
    if (status != fmi2OK && !inst->log_errors) return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    for (char *p = msg; *p; p++)
        if (*p == '%') *p = '?';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, msg);
}

#define LOG_ERROR(...) fmu_log(inst, fmi2Error, "logStatusError", __VA_ARGS__)

static const char *state_name(FmuState s) {
    switch (s) {
    case Instantiated: return "Instantiated";
    case InitializationMode: return "InitializationMode";
    case StepMode: return "StepComplete";
    default: return "Terminated";
    }
}

static int allowed(Instance *inst, int mask, const char *fname) {
    if (!inst || inst->live != LIVE) return 0;
    if (!(inst->state & mask)) {
        LOG_ERROR("%s: Illegal call sequence (the instance is in state %s).", fname,
                  state_name(inst->state));
        return 0;
    }
    fmu_log(inst, fmi2OK, "logAll", "%s", fname);
    return 1;
}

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
    ENTER(fmi2SetDebugLogging);
    int on = loggingOn != fmi2False;
    if (nCategories == 0) {
        inst->log_all = inst->log_errors = inst->log_events = on;
        return fmi2OK;
    }
    CHECK_PTR(categories)
    for (size_t i = 0; i < nCategories; i++) {
        if (!categories[i]) {
            LOG_ERROR("%s: Invalid argument categories[%lu] = NULL.", fname, (unsigned long)i);
            return fmi2Error;
        }
        if (strcmp(categories[i], "logAll") && strcmp(categories[i], "logStatusError") &&
            strcmp(categories[i], "logEvents")) {
            LOG_ERROR("%s: Unknown log category (argument categories[%lu]); this FMU has"
                      " logEvents, logStatusError and logAll.", fname, (unsigned long)i);
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < nCategories; i++) {
        if (!strcmp(categories[i], "logAll")) inst->log_all = on;
        if (!strcmp(categories[i], "logStatusError")) inst->log_errors = on;
        if (!strcmp(categories[i], "logEvents")) inst->log_events = on;
    }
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
                          "fmi2Instantiate: Invalid argument fmuType (this FMU is co-simulation"
                          " only).");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        instantiate_error(functions, instanceName,
                          "fmi2Instantiate: Wrong GUID, expected " MODEL_GUID ".");
        return NULL;
    }
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (inst) inst->name = (char *)functions->allocateMemory(strlen(instanceName) + 1, 1);
    if (!inst || !inst->name) {
        if (inst) functions->freeMemory(inst);
        instantiate_error(functions, instanceName, "fmi2Instantiate: Out of memory.");
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->cb = *functions;
    inst->live = LIVE;
    inst->log_all = inst->log_events = loggingOn != fmi2False;
    inst->log_errors = 1;
    inst->state = Instantiated;
    fc_defaults(&inst->m);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, MASK_fmi2FreeInstance, "fmi2FreeInstance")) return;
    inst->live = 0;
    inst->cb.freeMemory(inst->name);
    inst->cb.freeMemory(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime) {
    ENTER(fmi2SetupExperiment);
    (void)toleranceDefined;
    (void)tolerance;
    if (!isfinite(startTime)) {
        LOG_ERROR("%s: Invalid argument startTime = %g (must be finite).", fname, startTime);
        return fmi2Error;
    }
    if (stopTimeDefined != fmi2False && !(stopTime >= startTime)) {
        LOG_ERROR("%s: Invalid argument stopTime = %g (must be >= startTime = %g).", fname,
                  stopTime, startTime);
        return fmi2Error;
    }
    inst->m.t_start = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ENTER(fmi2EnterInitializationMode);
    inst->state = InitializationMode;
    return fmi2OK;
}

/* The sample at the start time from the inputs and parameters set so far, into d. */
static fmi2Status first_sample(Instance *inst, const char *fname, ModelData *d) {
    char err[ERRLEN];
    if (fc_setup(d, err, sizeof err)) {
        LOG_ERROR("%s: %s.", fname, err);
        return fmi2Error;
    }
    fc_sample(d, d->t_start);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ENTER(fmi2ExitInitializationMode);
    if (first_sample(inst, fname, &inst->m) != fmi2OK) return fmi2Error;
    inst->state = StepMode;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ENTER(fmi2Terminate);
    inst->state = Terminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    ENTER(fmi2Reset);
    fc_defaults(&inst->m);
    inst->state = Instantiated;
    return fmi2OK;
}

/* ---------------------------------------------------------------- get / set */

#define N_OUT_VR (FC_VR_OUTPUT + FC_N_OUT)

static int is_real_vr(unsigned vr) {
    return (vr >= FC_VR_INPUT && vr < FC_VR_INPUT + FC_N_IN) || (vr >= FC_VR_OUTPUT && vr < N_OUT_VR) ||
           (vr >= FC_VR_REAL && vr < FC_VR_REAL + FC_N_REAL);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    ENTER(fmi2GetReal);
    CHECK_ARRAYS(vr, value)
    const ModelData *d = &inst->m;
    int need_outputs = 0;
    for (size_t i = 0; i < nvr; i++) {
        if (!is_real_vr(vr[i])) {
            LOG_ERROR("%s: Invalid argument vr[%lu] = %u: no Real variable has it.", fname,
                      (unsigned long)i, vr[i]);
            return fmi2Error;
        }
        if (vr[i] >= FC_VR_OUTPUT && vr[i] < N_OUT_VR) need_outputs = 1;
    }
    if (need_outputs && inst->state == InitializationMode) {
        /* the outputs follow the inputs and parameters set so far; the state is not touched */
        inst->scratch = inst->m;
        if (first_sample(inst, fname, &inst->scratch) != fmi2OK) return fmi2Error;
        d = &inst->scratch;
    }
    for (size_t i = 0; i < nvr; i++) {
        unsigned r = vr[i];
        value[i] = r < FC_VR_OUTPUT ? d->in[r - FC_VR_INPUT]
                   : r < FC_VR_REAL ? d->out[r - FC_VR_OUTPUT]
                                    : d->r[r - FC_VR_REAL];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    ENTER(fmi2SetReal);
    CHECK_ARRAYS(vr, value)
    char err[ERRLEN];
    /* every value is checked before any is written: a refused call changes nothing */
    for (size_t i = 0; i < nvr; i++) {
        unsigned r = vr[i];
        if (r >= FC_VR_INPUT && r < FC_VR_INPUT + FC_N_IN) {
            if (!isfinite(value[i])) {
                LOG_ERROR("%s: input vr %u must be finite, got %g.", fname, r, value[i]);
                return fmi2Error;
            }
            continue;
        }
        if (r >= FC_VR_REAL && r < FC_VR_REAL + FC_N_REAL) {
            if (inst->state == StepMode) {
                LOG_ERROR("%s: parameter vr %u is fixed: it can be set before"
                          " fmi2ExitInitializationMode only.", fname, r);
                return fmi2Error;
            }
            if (fc_check_real((int)(r - FC_VR_REAL), value[i], err, sizeof err)) {
                LOG_ERROR("%s: parameter vr %u %s.", fname, r, err);
                return fmi2Error;
            }
            continue;
        }
        LOG_ERROR("%s: Invalid argument vr[%lu] = %u: no Real input or parameter has it"
                  " (outputs cannot be set).", fname, (unsigned long)i, r);
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; i++) {
        unsigned r = vr[i];
        if (r < FC_VR_OUTPUT) inst->m.in[r - FC_VR_INPUT] = value[i];
        else inst->m.r[r - FC_VR_REAL] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    ENTER(fmi2GetInteger);
    CHECK_ARRAYS(vr, value)
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] < FC_VR_INTEGER || vr[i] >= FC_VR_INTEGER + FC_N_INT) {
            LOG_ERROR("%s: Invalid argument vr[%lu] = %u: no Integer variable has it.", fname,
                      (unsigned long)i, vr[i]);
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < nvr; i++) value[i] = inst->m.i[vr[i] - FC_VR_INTEGER];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    ENTER(fmi2SetInteger);
    CHECK_ARRAYS(vr, value)
    char err[ERRLEN];
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] < FC_VR_INTEGER || vr[i] >= FC_VR_INTEGER + FC_N_INT) {
            LOG_ERROR("%s: Invalid argument vr[%lu] = %u: no Integer variable has it.", fname,
                      (unsigned long)i, vr[i]);
            return fmi2Error;
        }
        if (inst->state == StepMode) {
            LOG_ERROR("%s: parameter vr %u is fixed: it can be set before"
                      " fmi2ExitInitializationMode only.", fname, vr[i]);
            return fmi2Error;
        }
        if (fc_check_int((int)(vr[i] - FC_VR_INTEGER), value[i], err, sizeof err)) {
            LOG_ERROR("%s: parameter vr %u %s.", fname, vr[i], err);
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < nvr; i++) inst->m.i[vr[i] - FC_VR_INTEGER] = value[i];
    return fmi2OK;
}

/* no Boolean or String variables */
static fmi2Status no_variable(Instance *inst, const char *fname, const fmi2ValueReference vr[],
                              size_t nvr, const void *value, const char *type) {
    CHECK_ARRAYS(vr, value)
    if (nvr > 0) {
        LOG_ERROR("%s: Invalid argument vr[0] = %u: this FMU has no %s variable.", fname, vr[0],
                  type);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    ENTER(fmi2GetBoolean);
    return no_variable(inst, fname, vr, nvr, value, "Boolean");
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    ENTER(fmi2SetBoolean);
    return no_variable(inst, fname, vr, nvr, value, "Boolean");
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    ENTER(fmi2GetString);
    return no_variable(inst, fname, vr, nvr, value, "String");
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    ENTER(fmi2SetString);
    return no_variable(inst, fname, vr, nvr, value, "String");
}

/* ---------------------------------------------------------------- FMU states */

/* A state's model data can be trusted as far as the kernel reads it (a deserialized one may
   have been made by anything). */
static int valid_model(const ModelData *d) {
    char err[ERRLEN];
    for (int k = 0; k < FC_N_INT; k++)
        if (fc_check_int(k, d->i[k], err, sizeof err)) return 0;
    if (!d->ready) return 1;
    const FatState *s = &d->s;
    if (s->n_basis != d->i[I_N_BASIS] || s->n_rows < 4 || s->n_rows > FC_MAX_WEIGHT_ROWS ||
        s->n_lin > s->n_rows || s->n_harmonics != s->n_basis / 2)
        return 0;
    for (int p = 0; p < 3; p++) {
        const FatProfile *fp = &s->prof[p];
        if (fp->n < 0 || fp->n > FC_MAX_ROWS || fp->cursor < 0 || fp->cursor > FC_MAX_ROWS ||
            fp->n_waves < 0 || fp->n_waves > FC_MAX_SINES + 1)
            return 0;
    }
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    ENTER(fmi2GetFMUstate);
    CHECK_PTR(FMUstate)
    Saved *s = (Saved *)*FMUstate;
    if (!s) s = (Saved *)inst->cb.allocateMemory(1, sizeof(Saved));
    else if (s->magic != STATE_MAGIC) {
        LOG_ERROR("%s: Invalid argument *FMUstate: not an FMU state of this FMU.", fname);
        return fmi2Error;
    }
    if (!s) {
        LOG_ERROR("%s: Out of memory.", fname);
        return fmi2Error;
    }
    s->magic = STATE_MAGIC;
    s->version = STATE_VERSION;
    s->m = inst->m;
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    ENTER(fmi2SetFMUstate);
    const Saved *s = (const Saved *)FMUstate;
    CHECK_PTR(s)
    if (s->magic != STATE_MAGIC || s->version != STATE_VERSION) {
        LOG_ERROR("%s: Invalid argument FMUstate: not an FMU state of this FMU.", fname);
        return fmi2Error;
    }
    inst->m = s->m;
    fc_bind(&inst->m);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    ENTER(fmi2FreeFMUstate);
    CHECK_PTR(FMUstate)
    Saved *s = (Saved *)*FMUstate;
    if (!s) return fmi2OK;
    if (s->magic != STATE_MAGIC) {
        LOG_ERROR("%s: Invalid argument *FMUstate: not an FMU state of this FMU.", fname);
        return fmi2Error;
    }
    s->magic = 0;
    inst->cb.freeMemory(s);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    ENTER(fmi2SerializedFMUstateSize);
    CHECK_PTR(FMUstate)
    CHECK_PTR(size)
    *size = sizeof(Saved);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
    ENTER(fmi2SerializeFMUstate);
    CHECK_PTR(FMUstate)
    CHECK_PTR(serializedState)
    const Saved *s = (const Saved *)FMUstate;
    if (s->magic != STATE_MAGIC) {
        LOG_ERROR("%s: Invalid argument FMUstate: not an FMU state of this FMU.", fname);
        return fmi2Error;
    }
    if (size < sizeof(Saved)) {
        LOG_ERROR("%s: Invalid argument size = %lu (the state needs %lu bytes).", fname,
                  (unsigned long)size, (unsigned long)sizeof(Saved));
        return fmi2Error;
    }
    memcpy(serializedState, s, sizeof(Saved));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    ENTER(fmi2DeSerializeFMUstate);
    CHECK_PTR(serializedState)
    CHECK_PTR(FMUstate)
    Saved tmp;
    if (size != sizeof(Saved)) {
        LOG_ERROR("%s: Invalid argument size = %lu (a state of this FMU has %lu bytes).", fname,
                  (unsigned long)size, (unsigned long)sizeof(Saved));
        return fmi2Error;
    }
    memcpy(&tmp, serializedState, sizeof tmp);
    if (tmp.magic != STATE_MAGIC || tmp.version != STATE_VERSION || !valid_model(&tmp.m)) {
        LOG_ERROR("%s: Invalid argument serializedState: not a state of this FMU.", fname);
        return fmi2Error;
    }
    Saved *s = (Saved *)*FMUstate;
    if (s && s->magic != STATE_MAGIC) {
        LOG_ERROR("%s: Invalid argument *FMUstate: not an FMU state of this FMU.", fname);
        return fmi2Error;
    }
    if (!s) s = (Saved *)inst->cb.allocateMemory(1, sizeof(Saved));
    if (!s) {
        LOG_ERROR("%s: Out of memory.", fname);
        return fmi2Error;
    }
    *s = tmp;
    *FMUstate = s;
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
    LOG_ERROR("%s: not provided (providesDirectionalDerivative is false).", fname);
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    ENTER(fmi2SetRealInputDerivatives);
    (void)vr, (void)nvr, (void)order, (void)value;
    LOG_ERROR("%s: not provided (canInterpolateInputs is false).", fname);
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    ENTER(fmi2GetRealOutputDerivatives);
    (void)vr, (void)nvr, (void)order, (void)value;
    LOG_ERROR("%s: not provided (maxOutputDerivativeOrder is 0).", fname);
    return fmi2Error;
}

/* ---------------------------------------------------------------- stepping */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    ENTER(fmi2DoStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    ModelData *d = &inst->m;
    const double h = d->r[R_H];
    if (!d->ready) { /* an FMU state saved before initialization was set */
        LOG_ERROR("%s: the controller is not initialized (an FMU state from before"
                  " fmi2ExitInitializationMode was set).", fname);
        return fmi2Error;
    }
    /* a sampled controller: one step is one sample period, from the sample it is at */
    const double t_now = d->t_start + (double)d->k * h;
    if (!(fabs(communicationStepSize - h) <= 1e-9 * h)) {
        LOG_ERROR("%s: Invalid argument communicationStepSize = %.17g: the controller samples"
                  " every h = %.17g s (set the parameter h to the master's step).", fname,
                  communicationStepSize, h);
        return fmi2Error;
    }
    if (!(fabs(currentCommunicationPoint - t_now) <= 1e-6 * h)) {
        LOG_ERROR("%s: Invalid argument currentCommunicationPoint = %.17g: the controller is at"
                  " t = %.17g s.", fname, currentCommunicationPoint, t_now);
        return fmi2Error;
    }
    d->k += 1;
    /* the next sample on the counted grid t_start + k h, from the inputs held over the step */
    fc_sample(d, d->t_start + (double)d->k * h);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    ENTER(fmi2CancelStep);
    return fmi2Error;
}

static fmi2Status no_status(Instance *inst, const char *fname, const void *value) {
    CHECK_PTR(value)
    LOG_ERROR("%s: no status to report (doStep is synchronous).", fname);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    ENTER(fmi2GetStatus);
    (void)s;
    return no_status(inst, fname, value);
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = (Instance *)c;
    static const char *const fname = "fmi2GetRealStatus";
    if (!allowed(inst, MASK_fmi2GetStatus, fname)) return fmi2Error;
    CHECK_PTR(value)
    if (s == fmi2LastSuccessfulTime) {
        *value = inst->m.t_start + (double)inst->m.k * inst->m.r[R_H];
        return fmi2OK;
    }
    return no_status(inst, fname, value);
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    Instance *inst = (Instance *)c;
    static const char *const fname = "fmi2GetIntegerStatus";
    if (!allowed(inst, MASK_fmi2GetStatus, fname)) return fmi2Error;
    (void)s;
    return no_status(inst, fname, value);
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *inst = (Instance *)c;
    static const char *const fname = "fmi2GetBooleanStatus";
    if (!allowed(inst, MASK_fmi2GetStatus, fname)) return fmi2Error;
    CHECK_PTR(value)
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return no_status(inst, fname, value);
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    Instance *inst = (Instance *)c;
    static const char *const fname = "fmi2GetStringStatus";
    if (!allowed(inst, MASK_fmi2GetStatus, fname)) return fmi2Error;
    (void)s;
    return no_status(inst, fname, value);
}
