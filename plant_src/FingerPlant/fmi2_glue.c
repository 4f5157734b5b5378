/* FMI 2.0 layer, co-simulation and Model Exchange: the fmi2* functions, their
   arguments, status and allowed states. The entry points every glue defines alike (lifecycle,
   FMU states) are ../common/fmu_entries.h; the instance, logging, checks and FMU states live in
   ../common/fmu_core.c, the plant's part of them in fmu_common.c, the physics in model.c. */

#include <string.h>

#include "fmi2Functions.h"
#include "fmu_common.h"
#include "fmu_entries.h"

#define MASK_fmi2SetDebugLogging ALL_STATES
#define MASK_fmi2FreeInstance ALL_STATES
#define MASK_fmi2SetupExperiment Instantiated
#define MASK_fmi2EnterInitializationMode Instantiated
#define MASK_fmi2ExitInitializationMode InitializationMode
#define MASK_fmi2Terminate (StepMode | EventMode | ContinuousTimeMode)
#define MASK_fmi2Reset ALL_STATES
#define MASK_GET (InitializationMode | StepMode | EventMode | ContinuousTimeMode | Terminated)
#define MASK_SET (Instantiated | InitializationMode | StepMode | EventMode | ContinuousTimeMode)
#define MASK_fmi2GetReal MASK_GET
#define MASK_fmi2GetInteger MASK_GET
#define MASK_fmi2GetBoolean MASK_GET
#define MASK_fmi2GetString MASK_GET
#define MASK_fmi2SetReal MASK_SET
#define MASK_fmi2SetInteger MASK_SET
#define MASK_fmi2SetBoolean MASK_SET
#define MASK_fmi2SetString MASK_SET
#define MASK_fmi2GetFMUstate ALL_STATES
#define MASK_fmi2SetFMUstate ALL_STATES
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
#define MASK_fmi2GetRealStatus MASK_fmi2GetStatus
#define MASK_fmi2GetIntegerStatus MASK_fmi2GetStatus
#define MASK_fmi2GetBooleanStatus MASK_fmi2GetStatus
#define MASK_fmi2GetStringStatus MASK_fmi2GetStatus
/* Model Exchange (FMI 2.0 section 3.2.3, the state machine of an ME instance) */
#define MASK_fmi2EnterEventMode (EventMode | ContinuousTimeMode)
#define MASK_fmi2NewDiscreteStates EventMode
#define MASK_fmi2EnterContinuousTimeMode EventMode
#define MASK_fmi2CompletedIntegratorStep ContinuousTimeMode
#define MASK_fmi2SetTime (EventMode | ContinuousTimeMode)
#define MASK_fmi2SetContinuousStates ContinuousTimeMode
#define MASK_ME_GET (InitializationMode | EventMode | ContinuousTimeMode | Terminated)
#define MASK_fmi2GetDerivatives MASK_ME_GET
#define MASK_fmi2GetEventIndicators MASK_ME_GET
#define MASK_fmi2GetContinuousStates MASK_ME_GET
#define MASK_fmi2GetNominalsOfContinuousStates (Instantiated | MASK_ME_GET)

#define SAVED_STATE_MAGIC 0x46504c54u /* "FPLT" */

/* The importer's callbacks are copied: it need not keep its struct alive. */
typedef struct {
    FmuInstance fmu;
    fmi2CallbackFunctions cb;
} Instance;

#define STATUS(S) ((S) == MODEL_OK ? fmi2OK : fmi2Error)

/* One check at the top of each function: null instance, illegal call sequence. */
#define ENTER(F)                                                                                   \
    FmuInstance *inst = (FmuInstance *)c;                                                          \
    static const char *const fname = #F;                                                           \
    if (!fmu_allowed(FMU_CORE(inst), MASK_##F, fname)) return fmi2Error

/* ENTER for a function of one interface only: an instance of the other is refused. */
#define ENTER_FOR(F, ME)                                                                           \
    ENTER(F);                                                                                      \
    if (inst->model_exchange != (ME)) {                                                            \
        LOG_ERROR("%s: Illegal call: this is a %s instance.", fname,                               \
                  inst->model_exchange ? "Model Exchange" : "co-simulation");                      \
        return fmi2Error;                                                                          \
    }
#define ENTER_ME(F) ENTER_FOR(F, 1)
#define ENTER_CS(F) ENTER_FOR(F, 0)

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

/* The message becomes the format string of the variadic fmi2 logger. */
static void log_fmi2(const void *env, const char *instance_name, int error, const char *category,
                     const char *message) {
    const fmi2CallbackFunctions *cb = (const fmi2CallbackFunctions *)env;
    cb->logger(cb->componentEnvironment, instance_name, error ? fmi2Error : fmi2OK, category,
               message);
}

/* ---------------------------------------------------------------- common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

/* SetDebugLogging, FreeInstance, ExitInitializationMode, Terminate, Reset */
FMU_LIFECYCLE_ENTRIES(fmi2, fmi2Component)

static void instantiate_error(const fmi2CallbackFunctions *f, fmi2String name, const char *msg) {
    if (f && f->logger) log_fmi2(f, name ? name : "?", 1, "logStatusError", msg);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    const FmuVersion version = {"StepComplete", "FMUstate", SAVED_STATE_MAGIC, 0};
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
    if (fmuType != fmi2CoSimulation && fmuType != fmi2ModelExchange) {
        instantiate_error(functions, instanceName,
                          "fmi2Instantiate: Invalid argument fmuType (must be fmi2ModelExchange"
                          " or fmi2CoSimulation).");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        instantiate_error(functions, instanceName,
                          "fmi2Instantiate: Wrong GUID, expected " MODEL_GUID ".");
        return NULL;
    }
    inst = (Instance *)fmu_instantiate(sizeof(Instance), instanceName, loggingOn != fmi2False,
                                       &version, functions->allocateMemory,
                                       functions->freeMemory);
    if (!inst) {
        instantiate_error(functions, instanceName, "fmi2Instantiate: Out of memory.");
        return NULL;
    }
    inst->fmu.model_exchange = fmuType == fmi2ModelExchange;
    inst->cb = *functions;
    inst->fmu.core.logger = inst->cb.logger ? log_fmi2 : NULL;
    inst->fmu.core.logger_env = &inst->cb;
    return inst;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime) {
    ENTER(fmi2SetupExperiment);
    (void)toleranceDefined;
    (void)tolerance;
    return STATUS(fmu_set_start_time(inst, fname, startTime, stopTimeDefined != fmi2False,
                                     stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ENTER(fmi2EnterInitializationMode);
    inst->core.state = InitializationMode;
    return fmi2OK;
}

/* ---------------------------------------------------------------- get / set */

static fmi2Status check_vrs(FmuInstance *inst, const char *fname, const fmi2ValueReference vr[],
                            size_t nvr, VarType type) {
    size_t i;
    for (i = 0; i < nvr; i++)
        if (fmu_check_vr(inst, fname, vr[i], type)) return fmi2Error;
    return fmi2OK;
}

#define AS_IS(X) (X)
#define TO_FMI2_BOOLEAN(X) ((X) ? fmi2True : fmi2False)
#define FROM_FMI2_BOOLEAN(X) ((X) != fmi2False)

/* One getter and one setter per type; CONV converts a value between FMI and model. */
#define GETTER(F, T, TYPE, GET, CONV)                                                              \
    fmi2Status F(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, T value[]) {          \
        size_t i;                                                                                  \
        ENTER(F);                                                                                  \
        CHECK_ARRAYS(vr, value)                                                                    \
        if (check_vrs(inst, fname, vr, nvr, TYPE)) return fmi2Error;                               \
        if (TYPE == TYPE_REAL) fmu_refresh_initial_outputs(inst);                                  \
        for (i = 0; i < nvr; i++) value[i] = CONV(GET(inst, vr[i]));                                \
        return fmi2OK;                                                                             \
    }

/* Every value is checked before any is written, so a refused call changes nothing. */
#define SETTER(F, T, TYPE, SET, CONV)                                                              \
    fmi2Status F(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const T value[]) {    \
        size_t i;                                                                                  \
        ENTER(F);                                                                                  \
        CHECK_ARRAYS(vr, value)                                                                    \
        for (i = 0; i < nvr; i++)                                                                  \
            if (fmu_check_set(inst, fname, vr[i], TYPE, CONV(value[i]))) return fmi2Error;         \
        for (i = 0; i < nvr; i++) SET(&inst->m, vr[i], CONV(value[i]));                            \
        return fmi2OK;                                                                             \
    }

#define GET_REAL(I, VR) fmu_get_real(I, VR)
#define GET_INTEGER(I, VR) model_get_integer(&(I)->m, VR)
#define GET_BOOLEAN(I, VR) model_get_boolean(&(I)->m, VR)

GETTER(fmi2GetReal, fmi2Real, TYPE_REAL, GET_REAL, AS_IS)
GETTER(fmi2GetInteger, fmi2Integer, TYPE_INTEGER, GET_INTEGER, AS_IS)
GETTER(fmi2GetBoolean, fmi2Boolean, TYPE_BOOLEAN, GET_BOOLEAN, TO_FMI2_BOOLEAN)
SETTER(fmi2SetReal, fmi2Real, TYPE_REAL, model_set_real, AS_IS)
SETTER(fmi2SetInteger, fmi2Integer, TYPE_INTEGER, model_set_integer, AS_IS)
SETTER(fmi2SetBoolean, fmi2Boolean, TYPE_BOOLEAN, model_set_boolean, FROM_FMI2_BOOLEAN)

/* The String parameters (xe_table_file, ke_table_file); the strings returned stay valid
   until the next call that sets them. */
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    size_t i;
    ENTER(fmi2GetString);
    CHECK_ARRAYS(vr, value)
    if (check_vrs(inst, fname, vr, nvr, TYPE_STRING)) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = model_get_string(&inst->m, vr[i]);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    size_t i;
    ENTER(fmi2SetString);
    CHECK_ARRAYS(vr, value)
    for (i = 0; i < nvr; i++)
        if (fmu_check_set_string(inst, fname, vr[i], value[i])) return fmi2Error;
    for (i = 0; i < nvr; i++) model_set_string(&inst->m, vr[i], value[i]);
    return fmi2OK;
}

/* ---------------------------------------------------------------- FMU state */

FMU_STATE_ENTRIES(fmi2, fmi2Component, FMUstate, DeSerialize)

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
    ENTER_CS(fmi2SetRealInputDerivatives);
    (void)vr, (void)nvr, (void)order, (void)value;
    LOG_ERROR("%s: Not provided (canInterpolateInputs = false).", fname);
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    ENTER_CS(fmi2GetRealOutputDerivatives);
    (void)vr, (void)nvr, (void)order, (void)value;
    LOG_ERROR("%s: Not provided (maxOutputDerivativeOrder = 0).", fname);
    return fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    ENTER_CS(fmi2CancelStep);
    return fmi2Error;
}

/* ---------------------------------------------------------------- co-simulation */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    ENTER_CS(fmi2DoStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    return STATUS(fmu_do_step(inst, fname, currentCommunicationPoint, communicationStepSize));
}

/* doStep never returns fmi2Pending: no status to report, except the two below. */
#define NO_STATUS(F, T)                                                                            \
    fmi2Status F(fmi2Component c, const fmi2StatusKind s, T *value) {                              \
        ENTER_CS(F);                                                                               \
        (void)s;                                                                                   \
        CHECK_PTR(value)                                                                           \
        return fmi2Discard;                                                                        \
    }

NO_STATUS(fmi2GetStatus, fmi2Status)
NO_STATUS(fmi2GetIntegerStatus, fmi2Integer)
NO_STATUS(fmi2GetStringStatus, fmi2String)

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    ENTER_CS(fmi2GetRealStatus);
    CHECK_PTR(value)
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = inst->m.time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    ENTER_CS(fmi2GetBooleanStatus);
    CHECK_PTR(value)
    if (s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

/* ---------------------------------------------------------------- model exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    ENTER_ME(fmi2EnterEventMode);
    inst->core.state = EventMode;
    return fmi2OK;
}

/* The model has no discrete states: one iteration settles every event. The
   next time event is the next table row of a profile. */
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    int defined;
    double next;
    ENTER_ME(fmi2NewDiscreteStates);
    CHECK_PTR(eventInfo)
    fmu_me_new_discrete_states(inst, fname, &defined, &next);
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = defined ? fmi2True : fmi2False;
    eventInfo->nextEventTime = next;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    ENTER_ME(fmi2EnterContinuousTimeMode);
    inst->core.state = ContinuousTimeMode;
    return fmi2OK;
}

/* No step events: the model never asks for event mode after an integrator step. */
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    ENTER_ME(fmi2CompletedIntegratorStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_PTR(enterEventMode)
    CHECK_PTR(terminateSimulation)
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    ENTER_ME(fmi2SetTime);
    return STATUS(fmu_me_set_time(inst, fname, time));
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    ENTER_ME(fmi2SetContinuousStates);
    CHECK_PTR(x)
    return STATUS(fmu_me_set_states(inst, fname, x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    ENTER_ME(fmi2GetDerivatives);
    CHECK_PTR(derivatives)
    return STATUS(fmu_me_get_derivatives(inst, fname, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    ENTER_ME(fmi2GetEventIndicators);
    CHECK_PTR(eventIndicators)
    return STATUS(fmu_me_get_event_indicators(inst, fname, eventIndicators, ni));
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    ENTER_ME(fmi2GetContinuousStates);
    CHECK_PTR(x)
    return STATUS(fmu_me_get_states(inst, fname, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    ENTER_ME(fmi2GetNominalsOfContinuousStates);
    CHECK_PTR(x_nominal)
    return STATUS(fmu_me_get_nominals(inst, fname, x_nominal, nx));
}
