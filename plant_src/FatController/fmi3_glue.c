/* FMI 3.0 co-simulation layer of FatController: the fmi3* functions, the allowed states of
   each (a mask per function), their arguments and status codes. The instance, state machine,
   logging, argument checks and FMU states are the framework's (../common/fmu_core.c, shared
   with the plant), the controller's variables and stepping fc_fmu.c (shared with
   fmi2_glue.c), the functions no fatcosim FMU provides ../common/fmi3_unprovided.h. Variables:
   Float64 (inputs, outputs, Real parameters) and Int32 (Integer parameters), with the value
   references of the FMI 2.0 build. Timing: fc_fmu.h. */

#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "config.h"
#include "fc_fmu.h"

#define MASK_fmi3SetDebugLogging ALL_STATES
#define MASK_fmi3FreeInstance ALL_STATES
#define MASK_fmi3EnterInitializationMode Instantiated
#define MASK_fmi3ExitInitializationMode InitializationMode
#define MASK_fmi3Terminate StepMode
#define MASK_fmi3Reset ALL_STATES
#define MASK_GET (InitializationMode | StepMode | Terminated)
#define MASK_SET (Instantiated | InitializationMode | StepMode)
#define MASK_fmi3GetFMUState MASK_GET
#define MASK_fmi3SetFMUState MASK_GET
#define MASK_STATE ALL_STATES
#define MASK_fmi3DoStep StepMode
#define MASK_NONE 0 /* only in states this FMU never enters */

#define STATE_MAGIC 0x46415433u /* "FAT3" */

typedef struct {
    fmi3LogMessageCallback logger;
    fmi3InstanceEnvironment env;
} Logger;

typedef struct {
    FcInstance fc;
    Logger log;
} Instance;

#define STATUS(S) ((S) == 0 ? fmi3OK : fmi3Error)

#define ENTER_MASK(F, MASK)                                                                        \
    FcInstance *inst = (FcInstance *)instance;                                                     \
    static const char *const fname = #F;                                                           \
    if (!fmu_allowed(FMU_CORE(inst), MASK, fname)) return fmi3Error

#define ENTER(F) ENTER_MASK(F, MASK_##F)

#define CHECK_PTR(P)                                                                               \
    if (fmu_check_ptr(FMU_CORE(inst), fname, (const void *)(P), #P)) return fmi3Error;

/* Scalars only: nValues must equal nValueReferences. */
#define CHECK_N                                                                                    \
    if (nValues != nValueReferences) {                                                             \
        LOG_ERROR("%s: nValues = %lu does not match nValueReferences = %lu (this FMU has no"       \
                  " array variables).", fname, (unsigned long)nValues,                             \
                  (unsigned long)nValueReferences);                                                \
        return fmi3Error;                                                                          \
    }

#define NOT_PROVIDED(WHY)                                                                          \
    LOG_ERROR("%s: Not provided (" WHY ").", fname);                                               \
    return fmi3Error

static void log_fmi3(const void *env, const char *instance_name, int error, const char *category,
                     const char *message) {
    const Logger *log = (const Logger *)env;
    (void)instance_name;
    log->logger(log->env, error ? fmi3Error : fmi3OK, category, message);
}

/* ---------------------------------------------------------------- common functions */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    ENTER(fmi3SetDebugLogging);
    return STATUS(fmu_set_debug_logging(FMU_CORE(inst), fname, loggingOn != fmi3False,
                                        nCategories, categories));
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
                      "fmi3InstantiateModelExchange: FatController supports co-simulation only.");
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
                      "fmi3InstantiateScheduledExecution: FatController supports co-simulation"
                      " only.");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    const FmuVersion version = {"StepMode", "FMUState", STATE_MAGIC, 1};
    Instance *inst;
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
    inst = (Instance *)(void *)fc_instantiate(sizeof(Instance), instanceName,
                                              loggingOn != fmi3False, &version, calloc, free);
    if (!inst) {
        instantiate_error(logMessage, instanceEnvironment,
                          "fmi3InstantiateCoSimulation: Out of memory.");
        return NULL;
    }
    inst->fc.has_time = 1;
    inst->log.logger = logMessage;
    inst->log.env = instanceEnvironment;
    inst->fc.core.logger = logMessage ? log_fmi3 : NULL;
    inst->fc.core.logger_env = &inst->log;
    return inst;
}

void fmi3FreeInstance(fmi3Instance instance) {
    FcInstance *inst = (FcInstance *)instance;
    if (fmu_allowed(FMU_CORE(inst), MASK_fmi3FreeInstance, "fmi3FreeInstance"))
        fc_free_instance(inst);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    ENTER(fmi3EnterInitializationMode);
    (void)toleranceDefined, (void)tolerance;
    if (fc_set_start_time(inst, fname, startTime, stopTimeDefined != fmi3False, stopTime))
        return fmi3Error;
    inst->core.state = InitializationMode;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    ENTER(fmi3ExitInitializationMode);
    return STATUS(fc_exit_initialization_mode(inst, fname));
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    ENTER_MASK(fmi3EnterEventMode, MASK_NONE);
    return fmi3Error;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    ENTER(fmi3Terminate);
    inst->core.state = Terminated;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    ENTER(fmi3Reset);
    fc_reset(inst);
    return fmi3OK;
}

/* ---------------------------------------------------------------- get / set */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    ENTER_MASK(fmi3GetFloat64, MASK_GET);
    CHECK_N
    return STATUS(fc_get_float64(inst, fname, valueReferences, nValueReferences, values));
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    ENTER_MASK(fmi3SetFloat64, MASK_SET);
    CHECK_N
    return STATUS(fc_set_float64(inst, fname, valueReferences, nValueReferences, values));
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    ENTER_MASK(fmi3GetInt32, MASK_GET);
    CHECK_N
    return STATUS(fc_get_int32(inst, fname, valueReferences, nValueReferences, values));
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    ENTER_MASK(fmi3SetInt32, MASK_SET);
    CHECK_N
    return STATUS(fc_set_int32(inst, fname, valueReferences, nValueReferences, values));
}

/* Types this FMU has no variable of: every value reference is refused (none for n = 0). */
#define NO_VARIABLES_OF_TYPE(F, TYPE, MASK, VALUES_DECL)                                           \
    fmi3Status F(fmi3Instance instance, const fmi3ValueReference valueReferences[],                \
                 size_t nValueReferences, VALUES_DECL, size_t nValues) {                           \
        ENTER_MASK(F, MASK);                                                                       \
        CHECK_N                                                                                    \
        return STATUS(fc_no_variable(inst, fname, valueReferences, nValueReferences, values,       \
                                     TYPE));                                                       \
    }

NO_VARIABLES_OF_TYPE(fmi3GetFloat32, "Float32", MASK_GET, fmi3Float32 values[])
NO_VARIABLES_OF_TYPE(fmi3GetInt8, "Int8", MASK_GET, fmi3Int8 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt8, "UInt8", MASK_GET, fmi3UInt8 values[])
NO_VARIABLES_OF_TYPE(fmi3GetInt16, "Int16", MASK_GET, fmi3Int16 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt16, "UInt16", MASK_GET, fmi3UInt16 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt32, "UInt32", MASK_GET, fmi3UInt32 values[])
NO_VARIABLES_OF_TYPE(fmi3GetInt64, "Int64", MASK_GET, fmi3Int64 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt64, "UInt64", MASK_GET, fmi3UInt64 values[])
NO_VARIABLES_OF_TYPE(fmi3GetBoolean, "Boolean", MASK_GET, fmi3Boolean values[])
NO_VARIABLES_OF_TYPE(fmi3GetString, "String", MASK_GET, fmi3String values[])
NO_VARIABLES_OF_TYPE(fmi3SetFloat32, "Float32", MASK_SET, const fmi3Float32 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt8, "Int8", MASK_SET, const fmi3Int8 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt8, "UInt8", MASK_SET, const fmi3UInt8 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt16, "Int16", MASK_SET, const fmi3Int16 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt16, "UInt16", MASK_SET, const fmi3UInt16 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt32, "UInt32", MASK_SET, const fmi3UInt32 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt64, "Int64", MASK_SET, const fmi3Int64 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt64, "UInt64", MASK_SET, const fmi3UInt64 values[])
NO_VARIABLES_OF_TYPE(fmi3SetBoolean, "Boolean", MASK_SET, const fmi3Boolean values[])
NO_VARIABLES_OF_TYPE(fmi3SetString, "String", MASK_SET, const fmi3String values[])

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    ENTER_MASK(fmi3GetBinary, MASK_GET);
    (void)valueSizes;
    CHECK_N
    return STATUS(fc_no_variable(inst, fname, valueReferences, nValueReferences, values, "Binary"));
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    ENTER_MASK(fmi3SetBinary, MASK_SET);
    (void)valueSizes;
    CHECK_N
    return STATUS(fc_no_variable(inst, fname, valueReferences, nValueReferences, values, "Binary"));
}

/* ---------------------------------------------------------------- FMU state */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER(fmi3GetFMUState);
    return STATUS(fmu_get_state(FMU_CORE(inst), fname, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    ENTER(fmi3SetFMUState);
    return STATUS(fmu_set_state(FMU_CORE(inst), fname, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER_MASK(fmi3FreeFMUState, MASK_STATE);
    return STATUS(fmu_free_state(FMU_CORE(inst), fname, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    ENTER_MASK(fmi3SerializedFMUStateSize, MASK_STATE);
    return STATUS(fmu_serialized_state_size(FMU_CORE(inst), fname, FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    ENTER_MASK(fmi3SerializeFMUState, MASK_STATE);
    return STATUS(fmu_serialize_state(FMU_CORE(inst), fname, FMUState, serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    ENTER_MASK(fmi3DeserializeFMUState, MASK_STATE);
    return STATUS(fmu_deserialize_state(FMU_CORE(inst), fname, serializedState, size, FMUState));
}

/* ---------------------------------------------------------------- co-simulation */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    ENTER(fmi3DoStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_PTR(eventHandlingNeeded)
    CHECK_PTR(terminateSimulation)
    CHECK_PTR(earlyReturn)
    CHECK_PTR(lastSuccessfulTime)
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = fc_time(inst);
    if (fc_do_step(inst, fname, currentCommunicationPoint, communicationStepSize))
        return fmi3Error;
    *lastSuccessfulTime = fc_time(inst);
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

#include "fmi3_unprovided.h"
