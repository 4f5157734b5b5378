/* FMI 2.0 co-simulation layer of FatController: the fmi2* functions, the allowed states of
   each (a mask per function), their arguments and status codes; the entry points every glue
   defines alike (lifecycle, FMU states) are ../common/fmu_entries.h. The instance, state machine,
   logging, argument checks and FMU states are the framework's (../common/fmu_core.c, shared
   with the plant), the controller's variables and stepping fc_fmu.c, the controller itself
   model.c around the kernel fat_kernel.c. Timing: fc_fmu.h. */

#include <string.h>

#include "fmi2Functions.h"
#include "config.h"
#include "fc_fmu.h"
#include "fmu_entries.h"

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

#define STATE_MAGIC 0x46415453u /* "FATS" */

/* The importer's callbacks are copied: it need not keep its struct alive. */
typedef struct {
    FcInstance fc;
    fmi2CallbackFunctions cb;
} Instance;

#define STATUS(S) ((S) == 0 ? fmi2OK : fmi2Error)

#define ENTER(F)                                                                                   \
    FcInstance *inst = (FcInstance *)c;                                                            \
    static const char *const fname = #F;                                                           \
    if (!fmu_allowed(FMU_CORE(inst), MASK_##F, fname)) return fmi2Error

#define CHECK_PTR(P)                                                                               \
    if (fmu_check_ptr(FMU_CORE(inst), fname, (const void *)(P), #P)) return fmi2Error;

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
    const FmuVersion version = {"StepComplete", "FMUstate", STATE_MAGIC, 1};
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
    inst = (Instance *)(void *)fmu_instantiate(sizeof(Instance), instanceName,
                                               loggingOn != fmi2False, &version,
                                               functions->allocateMemory, functions->freeMemory);
    if (!inst) {
        instantiate_error(functions, instanceName, "fmi2Instantiate: Out of memory.");
        return NULL;
    }
    inst->cb = *functions;
    inst->fc.core.logger = inst->cb.logger ? log_fmi2 : NULL;
    inst->fc.core.logger_env = &inst->cb;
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

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    ENTER(fmi2GetReal);
    return STATUS(fc_get_float64(inst, fname, vr, nvr, value));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    ENTER(fmi2SetReal);
    return STATUS(fc_set_float64(inst, fname, vr, nvr, value));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    ENTER(fmi2GetInteger);
    return STATUS(fc_get_int32(inst, fname, vr, nvr, value));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    ENTER(fmi2SetInteger);
    return STATUS(fc_set_int32(inst, fname, vr, nvr, value));
}

/* no Boolean or String variables */
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    ENTER(fmi2GetBoolean);
    return STATUS(fc_no_variable(inst, fname, vr, nvr, value, "Boolean"));
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    ENTER(fmi2SetBoolean);
    return STATUS(fc_no_variable(inst, fname, vr, nvr, value, "Boolean"));
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    ENTER(fmi2GetString);
    return STATUS(fc_no_variable(inst, fname, vr, nvr, value, "String"));
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    ENTER(fmi2SetString);
    return STATUS(fc_no_variable(inst, fname, vr, nvr, value, "String"));
}

/* ---------------------------------------------------------------- FMU states */

FMU_STATE_ENTRIES(fmi2, fmi2Component, FMUstate, DeSerialize)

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
    return STATUS(fmu_do_step(inst, fname, currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    ENTER(fmi2CancelStep);
    return fmi2Error;
}

static fmi2Status no_status(FcInstance *inst, const char *fname, const void *value) {
    CHECK_PTR(value)
    LOG_ERROR("%s: no status to report (doStep is synchronous).", fname);
    return fmi2Discard;
}

#define ENTER_STATUS(F)                                                                            \
    FcInstance *inst = (FcInstance *)c;                                                            \
    static const char *const fname = #F;                                                           \
    if (!fmu_allowed(FMU_CORE(inst), MASK_fmi2GetStatus, fname)) return fmi2Error

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    ENTER_STATUS(fmi2GetStatus);
    (void)s;
    return no_status(inst, fname, value);
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    ENTER_STATUS(fmi2GetRealStatus);
    CHECK_PTR(value)
    if (s == fmi2LastSuccessfulTime) {
        *value = fmu_time(inst);
        return fmi2OK;
    }
    return no_status(inst, fname, value);
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    ENTER_STATUS(fmi2GetIntegerStatus);
    (void)s;
    return no_status(inst, fname, value);
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    ENTER_STATUS(fmi2GetBooleanStatus);
    CHECK_PTR(value)
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return no_status(inst, fname, value);
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    ENTER_STATUS(fmi2GetStringStatus);
    (void)s;
    return no_status(inst, fname, value);
}
