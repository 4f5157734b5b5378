/* FMI 3.0 co-simulation layer of FingerPlant: what is the plant's own among the fmi3*
   functions (the time variable, the FMI 3 type of each variable, the getters and setters).
   The entry points both FMUs define alike are ../common/fmi3_entries.h (with the functions no
   fatcosim FMU provides, ../common/fmi3_unprovided.h); the instance, logging, checks and FMU
   states live in ../common/fmu_core.c, the plant's part of them in fmu_common.c (shared with
   fmi2_glue.c), the physics in model.c. Model Exchange, Scheduled Execution, event mode,
   clocks and configuration mode are not provided: their functions exist (an importer may
   look them all up) and return fmi3Error. */

#include <string.h>

#include "fmi3Functions.h"
#include "fmu_common.h"

/* the independent variable "time" of modelDescription3.xml */
#define VR_TIME 0u

/* the hooks of ../common/fmi3_entries.h */
#define STATE_MAGIC 0x46504c33u /* "FPL3" */
#define MASK_FMU_STATE_GET_SET ALL_STATES
#define FMI3_INSTANTIATED(m) ((void)(m))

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

/* Get or set of a type with no variable (fmi3_entries.h): every value reference is refused
   (none for n = 0). */
static int no_variable(FmuInstance *inst, const char *fname, const fmi3ValueReference vr[],
                       size_t n, const void *values, const char *type) {
    if (n > 0 && (fmu_check_ptr(FMU_CORE(inst), fname, vr, "valueReferences") ||
                  fmu_check_ptr(FMU_CORE(inst), fname, values, "values")))
        return 1;
    return check_vrs(inst, fname, vr, n, type) != fmi3OK;
}

#include "fmi3_entries.h"

/* ---------------------------------------------------------------- get / set */

/* Scalars only (CHECK_N), and no NULL array where there are values. */
#define CHECK_ARRAYS(VALUES)                                                                       \
    CHECK_N                                                                                        \
    if (nValueReferences > 0) {                                                                    \
        CHECK_PTR(valueReferences)                                                                 \
        CHECK_PTR(VALUES)                                                                          \
    }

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
