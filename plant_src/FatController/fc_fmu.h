#ifndef FATCONTROLLER_FC_FMU_H
#define FATCONTROLLER_FC_FMU_H

/* FatController's part of the FMI framework (plant_src/common/fmu_core.h, shared with the
   plant FingerPlant): the instance around ModelData, the checks that depend on the model's
   variables, the model's part of each FMI function and of an FMU state. No fmi2/fmi3 type
   here: a glue (fmi2_glue.c, fmi3_glue.c) marshals its arguments, maps the 0/1 results to its
   status enum and exports the symbols.

   Timing (docs/export.md). Without feedthrough (parameter feedthrough = 0, the default) the
   outputs at a communication point t_k are the kernel's sample at t_k from the inputs the FMU
   had during the step that ended there, i.e. those set at t_(k-1); at the start time, the
   sample from the inputs set in initialization mode. With feedthrough = 1, the outputs at
   t_k are the sample at t_k from the inputs set at t_k: they are computed when they are
   read after an input was set (and committed by the next doStep). */

#include <stddef.h>
#include <stdint.h>

#include "fmu_core.h"
#include "model.h"

typedef struct {
    FmuCore core;
    /* the state the samples are taken from; with feedthrough, the sample of the current
       communication point is taken on `scratch` and committed by doStep */
    ModelData m;
    ModelData scratch;
    int fresh; /* feedthrough: scratch holds the sample of the inputs set since (0 after a set) */
    int has_time; /* FMI 3.0: value reference 0 is the independent variable time (read only) */
} FcInstance;

#define FC_VR_TIME 0u

/* The hooks of ../common/fmu_model.h: instantiate, free, start time, initialization, reset,
   doStep (one sample period from t, which must be the controller's sample time, by h, which
   must be h), time (of the sample the FMU is at). */
#define FMU_INSTANCE FcInstance
#include "fmu_model.h"

/* Value references are the importer's (unsigned 32 bits); every one is checked first. */
FMU_INTERNAL int fc_get_float64(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                                double value[]);
FMU_INTERNAL int fc_set_float64(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                                const double value[]);
FMU_INTERNAL int fc_get_int32(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                              int32_t value[]);
FMU_INTERNAL int fc_set_int32(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                              const int32_t value[]);
/* Get/set of a type this FMU has no variable of: n must be 0. */
FMU_INTERNAL int fc_no_variable(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                                const void *value, const char *type);
/* The FMI 3 type name of a variable ("Float64"/"Int32"), NULL if none has vr. */
FMU_INTERNAL const char *fc_type_of(const FcInstance *inst, unsigned vr);

#endif
