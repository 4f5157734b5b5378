/* The entry points whose bodies are the same in every glue of fatcosim's FMUs (the plant
   FingerPlant and the controller FatController, FMI 2.0 and 3.0), written once as macros of
   the FMI version: each glue expands each macro once, with its prefix P (fmi2, fmi3) and its
   instance type. Each function guards the state machine with the glue's mask
   MASK_<function>, calls the framework (fmu_core.h) or the model's hook (fmu_model.h) and maps
   the 0/1 result by the glue's STATUS(S). The glue includes its fmiXFunctions.h and its model
   header (FMU_INSTANCE and the hooks) first, and defines STATUS and the masks. */

#ifndef FATCOSIM_FMU_ENTRIES_H
#define FATCOSIM_FMU_ENTRIES_H

#include "fmu_model.h"

/* The top of every entry point: declares `inst` (from the argument `instance`) and `fname`,
   and refuses (returning ERROR) a NULL or freed instance or a call in a state outside MASK. */
#define FMU_ENTER(F, MASK, ERROR)                                                                  \
    FMU_INSTANCE *inst = (FMU_INSTANCE *)instance;                                                 \
    static const char *const fname = #F;                                                           \
    if (!fmu_allowed(FMU_CORE(inst), MASK, fname)) return ERROR

/* SetDebugLogging, FreeInstance, ExitInitializationMode, Terminate, Reset of prefix P, whose
   instance type is INSTANCE (fmi2Component, fmi3Instance). */
#define FMU_LIFECYCLE_ENTRIES(P, INSTANCE)                                                         \
    P##Status P##SetDebugLogging(INSTANCE instance, P##Boolean loggingOn, size_t nCategories,      \
                                 const P##String categories[]) {                                   \
        FMU_ENTER(P##SetDebugLogging, MASK_##P##SetDebugLogging, P##Error);                        \
        return STATUS(fmu_set_debug_logging(FMU_CORE(inst), fname, loggingOn != P##False,          \
                                            nCategories, categories));                             \
    }                                                                                              \
    void P##FreeInstance(INSTANCE instance) {                                                      \
        FMU_INSTANCE *inst = (FMU_INSTANCE *)instance;                                             \
        if (fmu_allowed(FMU_CORE(inst), MASK_##P##FreeInstance, #P "FreeInstance"))                \
            fmu_free_instance(inst);                                                               \
    }                                                                                              \
    P##Status P##ExitInitializationMode(INSTANCE instance) {                                       \
        FMU_ENTER(P##ExitInitializationMode, MASK_##P##ExitInitializationMode, P##Error);          \
        return STATUS(fmu_exit_initialization_mode(inst, fname));                                  \
    }                                                                                              \
    P##Status P##Terminate(INSTANCE instance) {                                                    \
        FMU_ENTER(P##Terminate, MASK_##P##Terminate, P##Error);                                    \
        inst->core.state = Terminated;                                                             \
        return P##OK;                                                                              \
    }                                                                                              \
    P##Status P##Reset(INSTANCE instance) {                                                        \
        FMU_ENTER(P##Reset, MASK_##P##Reset, P##Error);                                            \
        fmu_reset(inst);                                                                           \
        return P##OK;                                                                              \
    }

/* The six FMU-state functions of prefix P: S is the version's word for an FMU state
   (FMUstate, FMUState) and DESERIALIZE its spelling of that verb (DeSerialize, Deserialize).
   The framework checks every pointer argument (fmu_core.h). */
#define FMU_STATE_ENTRIES(P, INSTANCE, S, DESERIALIZE)                                             \
    P##Status P##Get##S(INSTANCE instance, P##S *state) {                                          \
        FMU_ENTER(P##Get##S, MASK_##P##Get##S, P##Error);                                          \
        return STATUS(fmu_get_state(FMU_CORE(inst), fname, state));                                \
    }                                                                                              \
    P##Status P##Set##S(INSTANCE instance, P##S state) {                                           \
        FMU_ENTER(P##Set##S, MASK_##P##Set##S, P##Error);                                          \
        return STATUS(fmu_set_state(FMU_CORE(inst), fname, state));                                \
    }                                                                                              \
    P##Status P##Free##S(INSTANCE instance, P##S *state) {                                         \
        FMU_ENTER(P##Free##S, MASK_##P##Free##S, P##Error);                                        \
        return STATUS(fmu_free_state(FMU_CORE(inst), fname, state));                               \
    }                                                                                              \
    P##Status P##Serialized##S##Size(INSTANCE instance, P##S state, size_t *size) {                \
        FMU_ENTER(P##Serialized##S##Size, MASK_##P##Serialized##S##Size, P##Error);                \
        return STATUS(fmu_serialized_state_size(FMU_CORE(inst), fname, state, size));              \
    }                                                                                              \
    P##Status P##Serialize##S(INSTANCE instance, P##S state, P##Byte bytes[], size_t size) {       \
        FMU_ENTER(P##Serialize##S, MASK_##P##Serialize##S, P##Error);                              \
        return STATUS(fmu_serialize_state(FMU_CORE(inst), fname, state, bytes, size));             \
    }                                                                                              \
    P##Status P##DESERIALIZE##S(INSTANCE instance, const P##Byte bytes[], size_t size,             \
                                P##S *state) {                                                     \
        FMU_ENTER(P##DESERIALIZE##S, MASK_##P##DESERIALIZE##S, P##Error);                          \
        return STATUS(fmu_deserialize_state(FMU_CORE(inst), fname, bytes, size, state));           \
    }

#endif
