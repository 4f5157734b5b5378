/* FMI 3.0 co-simulation layer of FatController: what is the controller's own among the fmi3*
   functions (the getters and setters of its variables). The entry points both FMUs define
   alike, with the allowed states of each (a mask per function), are ../common/fmi3_entries.h
   (with the functions no fatcosim FMU provides, ../common/fmi3_unprovided.h); the instance,
   state machine, logging, argument checks and FMU states are the framework's
   (../common/fmu_core.c, shared with the plant), the controller's variables and stepping
   fc_fmu.c (shared with fmi2_glue.c). Variables: Float64 (inputs, outputs, Real parameters)
   and Int32 (Integer parameters), with the value references of the FMI 2.0 build. Timing:
   fc_fmu.h. */

#include "fmi3Functions.h"
#include "config.h"
#include "fc_fmu.h"

/* the hooks of ../common/fmi3_entries.h */
#define STATE_MAGIC 0x46415433u /* "FAT3" */
#define MASK_FMU_STATE_GET_SET (InitializationMode | StepMode | Terminated)
/* value reference 0 is the independent variable time (read only) */
#define FMI3_INSTANTIATED(m) ((m)->has_time = 1)
#define no_variable fc_no_variable

#include "fmi3_entries.h"

/* ---------------------------------------------------------------- get / set */

/* the arguments of the model's getter or setter FC */
#define FC_CALL(FC) FC(inst, fname, valueReferences, nValueReferences, values)

SCALARS(fmi3GetFloat64, MASK_GET, fmi3Float64 values[], FC_CALL(fc_get_float64))
SCALARS(fmi3SetFloat64, MASK_SET, const fmi3Float64 values[], FC_CALL(fc_set_float64))
SCALARS(fmi3GetInt32, MASK_GET, fmi3Int32 values[], FC_CALL(fc_get_int32))
SCALARS(fmi3SetInt32, MASK_SET, const fmi3Int32 values[], FC_CALL(fc_set_int32))

NO_VARIABLES_OF_TYPE(fmi3GetBoolean, "Boolean", MASK_GET, fmi3Boolean values[])
NO_VARIABLES_OF_TYPE(fmi3GetString, "String", MASK_GET, fmi3String values[])
NO_VARIABLES_OF_TYPE(fmi3SetBoolean, "Boolean", MASK_SET, const fmi3Boolean values[])
NO_VARIABLES_OF_TYPE(fmi3SetString, "String", MASK_SET, const fmi3String values[])
