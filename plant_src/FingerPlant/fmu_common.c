/* The plant's part of the FMI framework; see fmu_common.h and ../common/fmu_core.h. */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmu_common.h"

static int is_derivative_vr(unsigned vr);

static ModelMemory memory_of(const FmuInstance *inst) {
    ModelMemory mem;
    mem.allocate = inst->core.allocate;
    mem.release = inst->core.release;
    return mem;
}

/* ---------------------------------------------------------------- FMU state (model part) */

/* The payload of an FMU state (fmu_core.c has the header): the model data (its table
   pointers NULL), then the tables' doubles (model_save_tables). */
#define SAVED_LAYOUT 3u

static size_t saved_size(const FmuCore *core) {
    const ModelData *m = &((const FmuInstance *)(const void *)core)->m;
    size_t md = (sizeof(ModelData) + 7u) / 8u * 8u;
    return md + model_table_doubles(m->xe_data.tab.n, m->ke_data.tab.n) * sizeof(double);
}

static size_t model_bytes(void) { return (sizeof(ModelData) + 7u) / 8u * 8u; }

static void saved_save(const FmuCore *core, void *payload) {
    const FmuInstance *inst = (const FmuInstance *)(const void *)core;
    ModelData *m = (ModelData *)payload;
    memcpy(m, &inst->m, sizeof(ModelData));
    m->xe_data.tab.t = m->xe_data.tab.a = NULL;
    m->ke_data.tab.t = m->ke_data.tab.a = NULL;
    model_save_tables(&inst->m, (double *)(void *)((char *)payload + model_bytes()));
}

/* A co-simulation state never goes into a Model Exchange instance, nor back. */
static int state_fits_instance(const FmuInstance *inst, int state) {
    int me_only = EventMode | ContinuousTimeMode;
    return inst->model_exchange ? !(state & StepMode) : !(state & me_only);
}

/* Every field, with the checks of initialization (issue 9). */
static int saved_check(const FmuCore *core, const void *payload, size_t size, int state,
                       char *err) {
    const FmuInstance *inst = (const FmuInstance *)(const void *)core;
    int initialized = (state & (StepMode | EventMode | ContinuousTimeMode | Terminated)) != 0;
    if (!state_fits_instance(inst, state)) {
        snprintf(err, ERRLEN, "it was made by a %s instance, this one is %s.",
                 inst->model_exchange ? "co-simulation" : "Model Exchange",
                 inst->model_exchange ? "Model Exchange" : "co-simulation");
        return 1;
    }
    if (size < model_bytes()) {
        snprintf(err, ERRLEN, "it holds %lu bytes, fewer than the model's data.",
                 (unsigned long)size);
        return 1;
    }
    return model_check_saved((const ModelData *)payload,
                             (const double *)(const void *)((const char *)payload + model_bytes()),
                             (size - model_bytes()) / sizeof(double), initialized, err, ERRLEN)
               ? 1
               : 0;
}

static int saved_restore(FmuCore *core, const void *payload, size_t size, int state, char *err) {
    FmuInstance *inst = (FmuInstance *)(void *)core;
    ModelMemory mem = memory_of(inst);
    (void)size;
    (void)state;
    return model_restore(&inst->m, (const ModelData *)payload,
                         (const double *)(const void *)((const char *)payload + model_bytes()),
                         &mem, err, ERRLEN)
               ? 1
               : 0;
}

static const FmuStateModel saved_model = {SAVED_LAYOUT, (sizeof(ModelData) + 7u) / 8u * 8u,
                                          saved_size, saved_save, saved_check, saved_restore};

/* ---------------------------------------------------------------- instance */

FmuInstance *fmu_instantiate(size_t size, const char *name, int logging_on,
                             const FmuVersion *version, FmuAllocate allocate,
                             FmuRelease release) {
    FmuInstance *inst = (FmuInstance *)(void *)fmu_core_new(size, name, logging_on, version,
                                                            &saved_model, allocate, release);
    if (!inst) return NULL;
    inst->model_exchange = 0;
    model_defaults(&inst->m);
    return inst;
}

void fmu_free_instance(FmuInstance *inst) {
    ModelMemory mem;
    if (!fmu_core_live(FMU_CORE(inst))) return;
    mem = memory_of(inst);
    model_release(&inst->m, &mem);
    fmu_core_free(FMU_CORE(inst));
}

/* ---------------------------------------------------------------- lifecycle, doStep */

/* The plant's model has no use for a stop time. */
int fmu_set_start_time(FmuInstance *inst, const char *fname, double start_time, int stop_defined,
                       double stop) {
    (void)stop_defined, (void)stop;
    if (!isfinite(start_time)) {
        LOG_ERROR("%s: startTime must be finite but was %g.", fname, start_time);
        return MODEL_ERROR;
    }
    inst->m.time = start_time;
    return MODEL_OK;
}

int fmu_exit_initialization_mode(FmuInstance *inst, const char *fname) {
    char err[ERRLEN];
    ModelMemory mem = memory_of(inst);
    if (model_prepare(&inst->m, &mem, err, sizeof(err)) ||
        model_check_parameters(&inst->m, err, sizeof(err)) ||
        model_start(&inst->m, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return MODEL_ERROR;
    }
    inst->core.state = inst->model_exchange ? EventMode : StepMode;
    LOG_EVENT("%s: t = %g, q1 = %.9g rad, q2 = %.9g rad, tip (%.9g, %.9g) m, f_e = %g N.", fname,
              inst->m.time, inst->m.s[0], inst->m.s[1], inst->m.out_x, inst->m.out_y,
              inst->m.out_f_e);
    if (inst->m.p.xe.table_file[0])
        LOG_EVENT("%s: xe_table_file %s: %ld rows read.", fname, inst->m.p.xe.table_file,
                  inst->m.xe_data.tab.n);
    if (inst->m.p.ke.table_file[0])
        LOG_EVENT("%s: ke_table_file %s: %ld rows read.", fname, inst->m.p.ke.table_file,
                  inst->m.ke_data.tab.n);
    return MODEL_OK;
}

void fmu_reset(FmuInstance *inst) {
    ModelMemory mem = memory_of(inst);
    model_release(&inst->m, &mem);
    model_defaults(&inst->m);
    inst->core.state = Instantiated;
}

int fmu_do_step(FmuInstance *inst, const char *fname, double t, double h) {
    char err[ERRLEN];
    int was_in_contact;
    if (fmu_check_step_size(FMU_CORE(inst), fname, h)) return MODEL_ERROR;
    if (!(fabs(t - inst->m.time) <= 1e-12 * fmax(1.0, fabs(inst->m.time)))) {
        LOG_ERROR("%s: currentCommunicationPoint = %.17g does not match the FMU's time %.17g.",
                  fname, t, inst->m.time);
        return MODEL_ERROR;
    }
    if (model_advance(&inst->m, h, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return MODEL_ERROR;
    }
    was_in_contact = inst->m.in_contact;
    inst->m.time = t + h;
    model_outputs(&inst->m);
    if (inst->m.in_contact != was_in_contact)
        LOG_EVENT("%s: Contact %s at t = %.17g (x = %.9g m, x_e = %.9g m).", fname,
                  inst->m.in_contact ? "begins" : "ends", inst->m.time, inst->m.out_x,
                  inst->m.out_x_e);
    return MODEL_OK;
}

double fmu_time(const FmuInstance *inst) { return inst->m.time; }

/* ---------------------------------------------------------------- get / set */

ModelStatus fmu_check_vr(FmuInstance *inst, const char *fname, unsigned vr, VarType type) {
    char err[ERRLEN];
    if (is_derivative_vr(vr)) {
        if (type == TYPE_REAL) return MODEL_OK;
        LOG_ERROR("%s: Value reference %u (der(dq%u)) is a Real variable.", fname, vr,
                  vr == FMU_VR_DER_DQ1 ? 1u : 2u);
        return MODEL_ERROR;
    }
    if (model_check_vr(vr, type, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

ModelStatus fmu_check_set(FmuInstance *inst, const char *fname, unsigned vr, VarType type,
                          double value) {
    char err[ERRLEN];
    int writable = (inst->core.state & (Instantiated | InitializationMode)) != 0;
    if (is_derivative_vr(vr)) {
        LOG_ERROR("%s: Variable der(dq%u) is a state derivative and cannot be set.", fname,
                  vr == FMU_VR_DER_DQ1 ? 1u : 2u);
        return MODEL_ERROR;
    }
    if (model_check_set(vr, type, value, writable, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

void fmu_refresh_initial_outputs(FmuInstance *inst) {
    ModelMemory mem = memory_of(inst);
    if (inst->core.state == InitializationMode && !model_prepare(&inst->m, &mem, NULL, 0) &&
        !model_check_parameters(&inst->m, NULL, 0))
        model_start(&inst->m, NULL, 0);
    else
        fmu_me_refresh_outputs(inst);
}

ModelStatus fmu_check_set_string(FmuInstance *inst, const char *fname, unsigned vr,
                                 const char *value) {
    char err[ERRLEN];
    int writable = (inst->core.state & (Instantiated | InitializationMode)) != 0;
    if (model_check_set_string(vr, value, writable, err, sizeof(err))) {
        LOG_ERROR("%s: %s", fname, err);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

/* ---------------------------------------------------------------- Model Exchange */

static int is_derivative_vr(unsigned vr) { return vr == FMU_VR_DER_DQ1 || vr == FMU_VR_DER_DQ2; }

double fmu_get_real(FmuInstance *inst, unsigned vr) {
    double ds[FMU_NX];
    if (!is_derivative_vr(vr)) return model_get_real(&inst->m, vr);
    model_derivatives(&inst->m, ds);
    return ds[vr == FMU_VR_DER_DQ1 ? 2 : 3];
}

void fmu_me_refresh_outputs(FmuInstance *inst) {
    /* in_contact is the contact at the last event, which the outputs must not move */
    int contact = inst->m.in_contact;
    if (!inst->model_exchange || !(inst->core.state & (EventMode | ContinuousTimeMode | Terminated)))
        return;
    model_outputs(&inst->m);
    inst->m.in_contact = contact;
}

static ModelStatus check_n(FmuInstance *inst, const char *fname, const char *what, size_t n,
                           size_t want) {
    if (n == want) return MODEL_OK;
    LOG_ERROR("%s: %s = %lu, but this FMU has %lu.", fname, what, (unsigned long)n,
              (unsigned long)want);
    return MODEL_ERROR;
}

ModelStatus fmu_me_set_time(FmuInstance *inst, const char *fname, double time) {
    if (!isfinite(time)) {
        LOG_ERROR("%s: time must be finite but was %g.", fname, time);
        return MODEL_ERROR;
    }
    inst->m.time = time;
    return MODEL_OK;
}

ModelStatus fmu_me_set_states(FmuInstance *inst, const char *fname, const double x[], size_t nx) {
    size_t i;
    if (check_n(inst, fname, "nx", nx, FMU_NX)) return MODEL_ERROR;
    for (i = 0; i < FMU_NX; i++)
        if (!isfinite(x[i])) {
            LOG_ERROR("%s: x[%lu] must be finite but was %g.", fname, (unsigned long)i, x[i]);
            return MODEL_ERROR;
        }
    memcpy(inst->m.s, x, sizeof(inst->m.s));
    return MODEL_OK;
}

ModelStatus fmu_me_get_states(FmuInstance *inst, const char *fname, double x[], size_t nx) {
    if (check_n(inst, fname, "nx", nx, FMU_NX)) return MODEL_ERROR;
    fmu_refresh_initial_outputs(inst);
    memcpy(x, inst->m.s, sizeof(inst->m.s));
    return MODEL_OK;
}

ModelStatus fmu_me_get_nominals(FmuInstance *inst, const char *fname, double x[], size_t nx) {
    size_t i;
    if (check_n(inst, fname, "nx", nx, FMU_NX)) return MODEL_ERROR;
    for (i = 0; i < FMU_NX; i++) x[i] = 1.0; /* rad, rad/s */
    return MODEL_OK;
}

ModelStatus fmu_me_get_derivatives(FmuInstance *inst, const char *fname, double dx[], size_t nx) {
    if (check_n(inst, fname, "nx", nx, FMU_NX)) return MODEL_ERROR;
    fmu_refresh_initial_outputs(inst);
    model_derivatives(&inst->m, dx);
    return MODEL_OK;
}

ModelStatus fmu_me_get_event_indicators(FmuInstance *inst, const char *fname, double z[],
                                        size_t nz) {
    if (check_n(inst, fname, "ni", nz, FMU_NZ)) return MODEL_ERROR;
    fmu_refresh_initial_outputs(inst);
    z[0] = model_contact_indicator(&inst->m);
    return MODEL_OK;
}

void fmu_me_new_discrete_states(FmuInstance *inst, const char *fname, int *defined,
                                double *next_event_time) {
    int contact;
    double next = model_next_time_event(&inst->m, inst->m.time);
    fmu_me_refresh_outputs(inst);
    contact = inst->m.out_f_e > 0.0;
    if (contact != inst->m.in_contact)
        LOG_EVENT("%s: Contact %s at t = %.17g (x = %.9g m, x_e = %.9g m).", fname,
                  contact ? "begins" : "ends", inst->m.time, inst->m.out_x, inst->m.out_x_e);
    inst->m.in_contact = contact;
    *defined = isfinite(next);
    *next_event_time = *defined ? next : 0.0;
}
