/* The hooks a model's part of the FMI framework provides to the entry points written once for
   every glue (fmu_entries.h, fmi3_entries.h): the plant's FingerPlant/fmu_common.c and the
   controller's FatController/fc_fmu.c each define them for their own instance type. The model
   header defines FMU_INSTANCE (a struct that begins with an FmuCore, `core`) and includes this
   file after it. No fmi2/fmi3 type here; each returning int gives 0 for success, else 1 and
   logged with fname. */

#ifndef FATCOSIM_FMU_MODEL_H
#define FATCOSIM_FMU_MODEL_H

#include "fmu_core.h"

#ifndef FMU_INSTANCE
#error "the model header defines FMU_INSTANCE before it includes fmu_model.h"
#endif

/* An instance of size bytes (a glue's struct that begins with an FMU_INSTANCE), in state
   Instantiated with the model's defaults; NULL if out of memory. The glue sets core.logger and
   core.logger_env. */
FMU_INTERNAL FMU_INSTANCE *fmu_instantiate(size_t size, const char *name, int logging_on,
                                           const FmuVersion *version, FmuAllocate allocate,
                                           FmuRelease release);
/* Frees the instance unless it is NULL or not live (freed already). */
FMU_INTERNAL void fmu_free_instance(FMU_INSTANCE *inst);
/* The experiment's start time (and its stop time where the model uses it). */
FMU_INTERNAL int fmu_set_start_time(FMU_INSTANCE *inst, const char *fname, double start,
                                    int stop_defined, double stop);
/* Into StepMode, from the parameters and inputs set so far. */
FMU_INTERNAL int fmu_exit_initialization_mode(FMU_INSTANCE *inst, const char *fname);
/* Back to Instantiated with the model's defaults. */
FMU_INTERNAL void fmu_reset(FMU_INSTANCE *inst);
/* One communication step from t by h; an error leaves the instance as it was. */
FMU_INTERNAL int fmu_do_step(FMU_INSTANCE *inst, const char *fname, double t, double h);
/* The time the instance is at (the last successful communication point). */
FMU_INTERNAL double fmu_time(const FMU_INSTANCE *inst);

#endif
