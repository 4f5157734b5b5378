/* The FMI 3.0 entry points both of fatcosim's FMUs define alike (the plant FingerPlant and the
   controller FatController), written once and included by each FMI 3.0 glue
   (FingerPlant/fmi3_glue.c, FatController/fmi3_glue.c): the masks of allowed states, the
   instance around the importer's logger, the macros of the glue's own functions (ENTER_MASK,
   CHECK_PTR, CHECK_N, SCALARS, NOT_PROVIDED), instantiation, the lifecycle, the FMU states,
   doStep, the types without variables and the functions no fatcosim FMU provides
   (fmi3_unprovided.h). A glue then defines the getters and setters of its variables.

   The glue includes fmi3Functions.h and its model header (FMU_INSTANCE and the hooks of
   fmu_model.h) and defines first:
   - STATE_MAGIC, the tag of its FMU states;
   - MASK_FMU_STATE_GET_SET, the states in which fmi3GetFMUState and fmi3SetFMUState are allowed;
   - FMI3_INSTANTIATED(m), what an instance m (FMU_INSTANCE *) sets once made, as an expression;
   - no_variable(inst, fname, valueReferences, nValueReferences, values, type), 0 if the call
     to get or set a type it has no variable of (FMI 3 name `type`) is good, else 1 and logged.
   No globals: the functions are the FMU's exports, everything else is static or hidden. */

#ifndef FATCOSIM_FMI3_ENTRIES_H
#define FATCOSIM_FMI3_ENTRIES_H

#include <stdlib.h>
#include <string.h>

#include "fmu_entries.h"

#define MASK_fmi3SetDebugLogging ALL_STATES
#define MASK_fmi3FreeInstance ALL_STATES
#define MASK_fmi3EnterInitializationMode Instantiated
#define MASK_fmi3ExitInitializationMode InitializationMode
#define MASK_fmi3Terminate StepMode
#define MASK_fmi3Reset ALL_STATES
#define MASK_GET (InitializationMode | StepMode | Terminated)
#define MASK_SET (Instantiated | InitializationMode | StepMode)
#define MASK_STATE ALL_STATES
#define MASK_fmi3GetFMUState MASK_FMU_STATE_GET_SET
#define MASK_fmi3SetFMUState MASK_FMU_STATE_GET_SET
#define MASK_fmi3FreeFMUState MASK_STATE
#define MASK_fmi3SerializedFMUStateSize MASK_STATE
#define MASK_fmi3SerializeFMUState MASK_STATE
#define MASK_fmi3DeserializeFMUState MASK_STATE
#define MASK_fmi3DoStep StepMode
#define MASK_NONE 0 /* only in states this FMU never enters */

typedef struct {
    fmi3LogMessageCallback logger;
    fmi3InstanceEnvironment env;
} Logger;

typedef struct {
    FMU_INSTANCE fmu;
    Logger log;
} Instance;

#define STATUS(S) ((S) == 0 ? fmi3OK : fmi3Error)

#define ENTER_MASK(F, MASK) FMU_ENTER(F, MASK, fmi3Error)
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

/* A getter or setter of scalars F (VALUES_DECL declares its `values`): CHECK_N, then CALL (0
   for success), which sees inst, fname, valueReferences, nValueReferences and values. */
#define SCALARS(F, MASK, VALUES_DECL, CALL)                                                        \
    fmi3Status F(fmi3Instance instance, const fmi3ValueReference valueReferences[],                \
                 size_t nValueReferences, VALUES_DECL, size_t nValues) {                           \
        ENTER_MASK(F, MASK);                                                                       \
        CHECK_N                                                                                    \
        return STATUS(CALL);                                                                       \
    }

#define NOT_PROVIDED(WHY)                                                                          \
    LOG_ERROR("%s: Not provided (" WHY ").", fname);                                               \
    return fmi3Error

#define STR_(X) #X
#define STR(X) STR_(X)

static void log_fmi3(const void *env, const char *instance_name, int error, const char *category,
                     const char *message) {
    const Logger *log = (const Logger *)env;
    (void)instance_name;
    log->logger(log->env, error ? fmi3Error : fmi3OK, category, message);
}

/* ---------------------------------------------------------------- common functions */

const char *fmi3GetVersion(void) { return fmi3Version; }

static void instantiate_error(fmi3LogMessageCallback logger, fmi3InstanceEnvironment env,
                              const char *msg) {
    if (logger) logger(env, fmi3Error, "logStatusError", msg);
}

/* An interface this FMU does not have: F (PARAMS its parenthesized parameters, the rest of
   the arguments the expressions that use those beyond the five all instantiations have) is
   refused. */
#define NO_INTERFACE(F, PARAMS, ...)                                                               \
    fmi3Instance F PARAMS {                                                                        \
        (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible,           \
            (void)loggingOn, __VA_ARGS__;                                                          \
        instantiate_error(logMessage, instanceEnvironment,                                         \
                          #F ": " STR(MODEL_IDENTIFIER) " supports co-simulation only.");          \
        return NULL;                                                                               \
    }

NO_INTERFACE(fmi3InstantiateModelExchange,
             (fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
              fmi3Boolean visible, fmi3Boolean loggingOn,
              fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage),
             (void)0)
NO_INTERFACE(fmi3InstantiateScheduledExecution,
             (fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
              fmi3Boolean visible, fmi3Boolean loggingOn,
              fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
              fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lockPreemption,
              fmi3UnlockPreemptionCallback unlockPreemption),
             (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption)

/* Why no co-simulation instance can be made with these arguments; NULL: it can. */
static const char *refused(fmi3String instanceName, fmi3String instantiationToken,
                           fmi3Boolean eventModeUsed, size_t nRequiredIntermediateVariables) {
    if (!instanceName || !*instanceName)
        return "fmi3InstantiateCoSimulation: Invalid argument instanceName = NULL or empty.";
    if (!instantiationToken || strcmp(instantiationToken, MODEL_GUID) != 0)
        return "fmi3InstantiateCoSimulation: Wrong instantiationToken, expected " MODEL_GUID ".";
    if (eventModeUsed)
        return "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU has no event"
               " mode (hasEventMode = false).";
    if (nRequiredIntermediateVariables > 0)
        return "fmi3InstantiateCoSimulation: this FMU provides no intermediate variables"
               " (nRequiredIntermediateVariables must be 0).";
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    const FmuVersion version = {"StepMode", "FMUState", STATE_MAGIC, 1};
    const char *why = refused(instanceName, instantiationToken, eventModeUsed,
                              nRequiredIntermediateVariables);
    Instance *inst = NULL;
    (void)resourcePath, (void)visible, (void)earlyReturnAllowed, (void)intermediateUpdate,
        (void)requiredIntermediateVariables;
    if (!why) {
        inst = (Instance *)(void *)fmu_instantiate(sizeof(Instance), instanceName,
                                                   loggingOn != fmi3False, &version, calloc,
                                                   free);
        if (!inst) why = "fmi3InstantiateCoSimulation: Out of memory.";
    }
    if (why) {
        instantiate_error(logMessage, instanceEnvironment, why);
        return NULL;
    }
    FMI3_INSTANTIATED(&inst->fmu);
    inst->log.logger = logMessage;
    inst->log.env = instanceEnvironment;
    inst->fmu.core.logger = logMessage ? log_fmi3 : NULL;
    inst->fmu.core.logger_env = &inst->log;
    return inst;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    ENTER(fmi3EnterInitializationMode);
    (void)toleranceDefined, (void)tolerance;
    if (fmu_set_start_time(inst, fname, startTime, stopTimeDefined != fmi3False, stopTime))
        return fmi3Error;
    inst->core.state = InitializationMode;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    ENTER_MASK(fmi3EnterEventMode, MASK_NONE);
    return fmi3Error;
}

FMU_LIFECYCLE_ENTRIES(fmi3, fmi3Instance)

/* ---------------------------------------------------------------- get / set */

/* Types this FMU has no variable of (those both FMUs lack; a glue adds its own). */
#define NO_VARIABLES_OF_TYPE(F, TYPE, MASK, VALUES_DECL)                                           \
    SCALARS(F, MASK, VALUES_DECL,                                                                  \
            no_variable(inst, fname, valueReferences, nValueReferences, values, TYPE))

NO_VARIABLES_OF_TYPE(fmi3GetFloat32, "Float32", MASK_GET, fmi3Float32 values[])
NO_VARIABLES_OF_TYPE(fmi3GetInt8, "Int8", MASK_GET, fmi3Int8 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt8, "UInt8", MASK_GET, fmi3UInt8 values[])
NO_VARIABLES_OF_TYPE(fmi3GetInt16, "Int16", MASK_GET, fmi3Int16 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt16, "UInt16", MASK_GET, fmi3UInt16 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt32, "UInt32", MASK_GET, fmi3UInt32 values[])
NO_VARIABLES_OF_TYPE(fmi3GetInt64, "Int64", MASK_GET, fmi3Int64 values[])
NO_VARIABLES_OF_TYPE(fmi3GetUInt64, "UInt64", MASK_GET, fmi3UInt64 values[])
NO_VARIABLES_OF_TYPE(fmi3SetFloat32, "Float32", MASK_SET, const fmi3Float32 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt8, "Int8", MASK_SET, const fmi3Int8 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt8, "UInt8", MASK_SET, const fmi3UInt8 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt16, "Int16", MASK_SET, const fmi3Int16 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt16, "UInt16", MASK_SET, const fmi3UInt16 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt32, "UInt32", MASK_SET, const fmi3UInt32 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt64, "Int64", MASK_SET, const fmi3Int64 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt64, "UInt64", MASK_SET, const fmi3UInt64 values[])

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    ENTER_MASK(fmi3GetBinary, MASK_GET);
    (void)valueSizes;
    CHECK_N
    return STATUS(no_variable(inst, fname, valueReferences, nValueReferences, values, "Binary"));
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    ENTER_MASK(fmi3SetBinary, MASK_SET);
    (void)valueSizes;
    CHECK_N
    return STATUS(no_variable(inst, fname, valueReferences, nValueReferences, values, "Binary"));
}

/* ---------------------------------------------------------------- FMU state */

FMU_STATE_ENTRIES(fmi3, fmi3Instance, FMUState, Deserialize)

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
    *lastSuccessfulTime = fmu_time(inst);
    if (fmu_do_step(inst, fname, currentCommunicationPoint, communicationStepSize))
        return fmi3Error;
    *lastSuccessfulTime = fmu_time(inst);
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

#endif
