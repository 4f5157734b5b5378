#ifndef FINGERPLANT_FMU_COMMON_H
#define FINGERPLANT_FMU_COMMON_H

/* The plant's part of the FMI framework (plant_src/common/fmu_core.h, shared with the
   controller FatController): the instance around ModelData, the checks that depend on
   the model, the model's part of each FMI function and of an FMU state (its
   FmuStateModel). No fmi2/fmi3 type here: a glue (fmi2_glue.c, fmi3_glue.c) marshals its
   arguments, maps ModelStatus to its status enum and exports the symbols. */

#include <stddef.h>
#include "fmu_core.h"
#include "model.h"

/* Model Exchange: the continuous states are (q1, q2, dq1, dq2); their
   derivatives are (dq1, dq2, der(dq1), der(dq2)). The two accelerations are
   variables of the FMI layer, not of the model (modelDescription.xml). */
#define FMU_NX 4
#define FMU_NZ 1
#define FMU_VR_DER_DQ1 21u
#define FMU_VR_DER_DQ2 22u

/* The plant's instance: the framework's core first (FMU_CORE), then the model. */
typedef struct {
    FmuCore core;
    int model_exchange; /* a Model Exchange instance (else co-simulation) */
    ModelData m;
} FmuInstance;

/* The hooks of ../common/fmu_model.h: instantiate, free, start time, initialization, reset,
   doStep, time. */
#define FMU_INSTANCE FmuInstance
#include "fmu_model.h"

/* Checks that vr names a variable of this type, in the model's words. */
FMU_INTERNAL ModelStatus fmu_check_vr(FmuInstance *inst, const char *fname, unsigned vr,
                                      VarType type);
/* Checks one value before any is written, so a refused call changes nothing. */
FMU_INTERNAL ModelStatus fmu_check_set(FmuInstance *inst, const char *fname, unsigned vr,
                                       VarType type, double value);
/* Checks a String value before any is written (the table files). */
FMU_INTERNAL ModelStatus fmu_check_set_string(FmuInstance *inst, const char *fname, unsigned vr,
                                              const char *value);
/* Before Reals are read: in initialization mode the outputs follow the
   parameters set so far. */
FMU_INTERNAL void fmu_refresh_initial_outputs(FmuInstance *inst);

/* A Real's value: the model's variables and the FMI layer's der(dq1), der(dq2). */
FMU_INTERNAL double fmu_get_real(FmuInstance *inst, unsigned vr);

/* Model Exchange. Outputs follow the time, states and inputs set so far. */
FMU_INTERNAL void fmu_me_refresh_outputs(FmuInstance *inst);
FMU_INTERNAL ModelStatus fmu_me_set_time(FmuInstance *inst, const char *fname, double time);
FMU_INTERNAL ModelStatus fmu_me_set_states(FmuInstance *inst, const char *fname, const double x[],
                                           size_t nx);
FMU_INTERNAL ModelStatus fmu_me_get_states(FmuInstance *inst, const char *fname, double x[],
                                           size_t nx);
FMU_INTERNAL ModelStatus fmu_me_get_nominals(FmuInstance *inst, const char *fname, double x[],
                                             size_t nx);
FMU_INTERNAL ModelStatus fmu_me_get_derivatives(FmuInstance *inst, const char *fname, double dx[],
                                                size_t nx);
FMU_INTERNAL ModelStatus fmu_me_get_event_indicators(FmuInstance *inst, const char *fname,
                                                     double z[], size_t nz);
/* One event iteration: logs a contact change; *next_event_time is the next
   time event (a table row of a profile) and *defined says whether there is one. */
FMU_INTERNAL void fmu_me_new_discrete_states(FmuInstance *inst, const char *fname, int *defined,
                                             double *next_event_time);

#endif
