/* FMI 3.0 co-simulation layer: the fmi3* functions, their arguments, status
   and allowed states. The instance, logging, checks and FMU states live in
   fmu_common.c (shared with fmi2_glue.c), the physics in model.c. Model
   Exchange, Scheduled Execution, event mode, clocks and configuration mode are
   not provided: their functions exist (an importer may look them all up) and
   return fmi3Error. */

#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_common.h"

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

#define SAVED_STATE_MAGIC 0x46504c33u /* "FPL3" */

typedef struct {
    fmi3LogMessageCallback logger;
    fmi3InstanceEnvironment env;
} Logger;

typedef struct {
    FmuInstance fmu;
    Logger log;
} Instance;

#define STATUS(S) ((S) == MODEL_OK ? fmi3OK : fmi3Error)

#define ENTER_MASK(F, MASK)                                                                        \
    FmuInstance *inst = (FmuInstance *)instance;                                                   \
    static const char *const fname = #F;                                                           \
    if (!fmu_allowed(FMU_CORE(inst), MASK, fname)) return fmi3Error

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

static void log_fmi3(const void *env, const char *instance_name, int error, const char *category,
                     const char *message) {
    const Logger *log = (const Logger *)env;
    (void)instance_name;
    log->logger(log->env, error ? fmi3Error : fmi3OK, category, message);
}

/* The FMI 3 type of a value reference, NULL if there is no such variable. */
static const char *fmi3_type(unsigned vr) {
    if (vr == VR_TIME) return "Float64";
    if (!model_check_vr(vr, TYPE_REAL, NULL, 0)) return "Float64";
    if (!model_check_vr(vr, TYPE_INTEGER, NULL, 0)) return "Int32";
    if (!model_check_vr(vr, TYPE_BOOLEAN, NULL, 0)) return "Boolean";
    if (!model_check_vr(vr, TYPE_STRING, NULL, 0)) return "String";
    return NULL;
}

static fmi3Status check_vrs(FmuInstance *inst, const char *fname, const fmi3ValueReference vr[],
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

/* check_vrs has let time through only as a Float64. */
static ModelStatus check_set(FmuInstance *inst, const char *fname, fmi3ValueReference vr,
                             VarType type, double value) {
    if (vr == VR_TIME) {
        LOG_ERROR("%s: Variable time is the independent variable and cannot be set.", fname);
        return MODEL_ERROR;
    }
    return fmu_check_set(inst, fname, vr, type, value);
}

static double get_float64(const ModelData *m, unsigned vr) {
    return vr == VR_TIME ? m->time : model_get_real(m, vr);
}

/* ---------------------------------------------------------------- common functions */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    ENTER(fmi3SetDebugLogging);
    return STATUS(fmu_set_debug_logging(FMU_CORE(inst), fname, loggingOn != fmi3False, nCategories,
                                        categories));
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
    const FmuVersion version = {"StepMode", "FMUState", SAVED_STATE_MAGIC, 1};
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
    inst = (Instance *)fmu_instantiate(sizeof(Instance), instanceName, loggingOn != fmi3False,
                                       &version, calloc, free);
    if (!inst) {
        instantiate_error(logMessage, instanceEnvironment,
                          "fmi3InstantiateCoSimulation: Out of memory.");
        return NULL;
    }
    inst->log.logger = logMessage;
    inst->log.env = instanceEnvironment;
    inst->fmu.core.logger = logMessage ? log_fmi3 : NULL;
    inst->fmu.core.logger_env = &inst->log;
    return inst;
}

void fmi3FreeInstance(fmi3Instance instance) {
    FmuInstance *inst = (FmuInstance *)instance;
    if (fmu_allowed(FMU_CORE(inst), MASK_fmi3FreeInstance, "fmi3FreeInstance")) fmu_free_instance(inst);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    ENTER(fmi3EnterInitializationMode);
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    if (fmu_set_start_time(inst, fname, startTime)) return fmi3Error;
    inst->core.state = InitializationMode;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    ENTER(fmi3ExitInitializationMode);
    return STATUS(fmu_exit_initialization_mode(inst, fname));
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
    fmu_reset(inst);
    return fmi3OK;
}

/* ---------------------------------------------------------------- get / set */

#define AS_IS(X) (X)
#define TO_FMI3_BOOLEAN(X) ((X) ? fmi3True : fmi3False)
#define FROM_FMI3_BOOLEAN(X) ((X) != fmi3False)

/* One getter and one setter per type with variables; NAME is its FMI 3 type,
   CONV converts a value between FMI and model. */
#define GETTER(F, T, NAME, TYPE, GET, CONV)                                                        \
    fmi3Status F(fmi3Instance instance, const fmi3ValueReference valueReferences[],                \
                 size_t nValueReferences, T values[], size_t nValues) {                            \
        size_t i;                                                                                  \
        ENTER_MASK(F, MASK_GET);                                                                   \
        CHECK_ARRAYS(values)                                                                       \
        if (check_vrs(inst, fname, valueReferences, nValueReferences, NAME)) return fmi3Error;     \
        if (TYPE == TYPE_REAL) fmu_refresh_initial_outputs(inst);                                  \
        for (i = 0; i < nValueReferences; i++)                                                     \
            values[i] = CONV(GET(&inst->m, valueReferences[i]));                                   \
        return fmi3OK;                                                                             \
    }

/* Every value is checked before any is written, so a refused call changes nothing. */
#define SETTER(F, T, NAME, TYPE, SET, CONV)                                                        \
    fmi3Status F(fmi3Instance instance, const fmi3ValueReference valueReferences[],                \
                 size_t nValueReferences, const T values[], size_t nValues) {                      \
        size_t i;                                                                                  \
        ENTER_MASK(F, MASK_SET);                                                                   \
        CHECK_ARRAYS(values)                                                                       \
        if (check_vrs(inst, fname, valueReferences, nValueReferences, NAME)) return fmi3Error;     \
        for (i = 0; i < nValueReferences; i++)                                                     \
            if (check_set(inst, fname, valueReferences[i], TYPE, CONV(values[i])))                 \
                return fmi3Error;                                                                  \
        for (i = 0; i < nValueReferences; i++) SET(&inst->m, valueReferences[i], CONV(values[i])); \
        return fmi3OK;                                                                             \
    }

GETTER(fmi3GetFloat64, fmi3Float64, "Float64", TYPE_REAL, get_float64, AS_IS)
GETTER(fmi3GetInt32, fmi3Int32, "Int32", TYPE_INTEGER, model_get_integer, AS_IS)
GETTER(fmi3GetBoolean, fmi3Boolean, "Boolean", TYPE_BOOLEAN, model_get_boolean, TO_FMI3_BOOLEAN)
SETTER(fmi3SetFloat64, fmi3Float64, "Float64", TYPE_REAL, model_set_real, AS_IS)
SETTER(fmi3SetInt32, fmi3Int32, "Int32", TYPE_INTEGER, model_set_integer, AS_IS)
SETTER(fmi3SetBoolean, fmi3Boolean, "Boolean", TYPE_BOOLEAN, model_set_boolean, FROM_FMI3_BOOLEAN)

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
NO_VARIABLES_OF_TYPE(fmi3SetFloat32, "Float32", MASK_SET, const fmi3Float32 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt8, "Int8", MASK_SET, const fmi3Int8 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt8, "UInt8", MASK_SET, const fmi3UInt8 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt16, "Int16", MASK_SET, const fmi3Int16 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt16, "UInt16", MASK_SET, const fmi3UInt16 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt32, "UInt32", MASK_SET, const fmi3UInt32 values[])
NO_VARIABLES_OF_TYPE(fmi3SetInt64, "Int64", MASK_SET, const fmi3Int64 values[])
NO_VARIABLES_OF_TYPE(fmi3SetUInt64, "UInt64", MASK_SET, const fmi3UInt64 values[])

/* The String parameters (xe_table_file, ke_table_file); the strings returned stay valid
   until the next call that sets them. */
fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, fmi3String values[], size_t nValues) {
    size_t i;
    ENTER_MASK(fmi3GetString, MASK_GET);
    CHECK_ARRAYS(values)
    if (check_vrs(inst, fname, valueReferences, nValueReferences, "String")) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        values[i] = model_get_string(&inst->m, valueReferences[i]);
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const fmi3String values[], size_t nValues) {
    size_t i;
    ENTER_MASK(fmi3SetString, MASK_SET);
    CHECK_ARRAYS(values)
    if (check_vrs(inst, fname, valueReferences, nValueReferences, "String")) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        if (fmu_check_set_string(inst, fname, valueReferences[i], values[i])) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        model_set_string(&inst->m, valueReferences[i], values[i]);
    return fmi3OK;
}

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

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER_MASK(fmi3GetFMUState, MASK_STATE);
    CHECK_PTR(FMUState)
    return STATUS(fmu_get_state(FMU_CORE(inst), fname, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    ENTER_MASK(fmi3SetFMUState, MASK_STATE);
    CHECK_PTR(FMUState)
    return STATUS(fmu_set_state(FMU_CORE(inst), fname, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER_MASK(fmi3FreeFMUState, MASK_STATE);
    CHECK_PTR(FMUState)
    return STATUS(fmu_free_state(FMU_CORE(inst), fname, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    ENTER_MASK(fmi3SerializedFMUStateSize, MASK_STATE);
    CHECK_PTR(FMUState)
    CHECK_PTR(size)
    return STATUS(fmu_serialized_state_size(FMU_CORE(inst), fname, FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    ENTER_MASK(fmi3SerializeFMUState, MASK_STATE);
    CHECK_PTR(FMUState)
    CHECK_PTR(serializedState)
    return STATUS(fmu_serialize_state(FMU_CORE(inst), fname, FMUState, serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    ENTER_MASK(fmi3DeserializeFMUState, MASK_STATE);
    CHECK_PTR(serializedState)
    CHECK_PTR(FMUState)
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
    *lastSuccessfulTime = inst->m.time;
    if (fmu_do_step(inst, fname, currentCommunicationPoint, communicationStepSize))
        return fmi3Error;
    *lastSuccessfulTime = inst->m.time;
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
