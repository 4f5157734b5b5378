/* FatController's part of the FMI framework; see fc_fmu.h and ../common/fmu_core.h. */

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "config.h"
#include "fc_fmu.h"

#ifndef FC_FEEDTHROUGH
#define FC_FEEDTHROUGH 0 /* the export's --feedthrough builds with 1 */
#endif

#define N_OUT_VR (FC_VR_OUTPUT + FC_N_OUT)

static int is_input(unsigned vr) { return vr >= FC_VR_INPUT && vr < FC_VR_INPUT + FC_N_IN; }
static int is_output(unsigned vr) { return vr >= FC_VR_OUTPUT && vr < N_OUT_VR; }
static int is_real_param(unsigned vr) { return vr >= FC_VR_REAL && vr < FC_VR_REAL + FC_N_REAL; }
static int is_int_param(unsigned vr) { return vr >= FC_VR_INTEGER && vr < FC_VR_INTEGER + FC_N_INT; }

const char *fc_type_of(const FcInstance *inst, unsigned vr) {
    if (vr == FC_VR_TIME && inst->has_time) return "Float64";
    if (is_input(vr) || is_output(vr) || is_real_param(vr)) return "Float64";
    if (is_int_param(vr)) return "Int32";
    return NULL;
}

/* ---------------------------------------------------------------- FMU state (model part) */

#define SAVED_LAYOUT 2u
#define PAYLOAD_BYTES ((sizeof(ModelData) + 7u) / 8u * 8u)

static size_t saved_size(const FmuCore *core) {
    (void)core;
    return PAYLOAD_BYTES;
}

static void saved_save(const FmuCore *core, void *payload) {
    memcpy(payload, &((const FcInstance *)(const void *)core)->m, sizeof(ModelData));
}

/* A state's model data can be trusted as far as the kernel reads it (a deserialized one may
   have been made by anything). */
static int saved_check(const FmuCore *core, const void *payload, size_t size, int state,
                       char *err) {
    const ModelData *d = (const ModelData *)payload;
    const FatState *s = &d->s;
    int k;
    (void)core;
    (void)state;
    if (size != PAYLOAD_BYTES) {
        snprintf(err, ERRLEN, "it holds %lu bytes of model data, this FMU %lu.",
                 (unsigned long)size, (unsigned long)PAYLOAD_BYTES);
        return 1;
    }
    for (k = 0; k < FC_N_INT; k++)
        if (fc_check_int(k, d->i[k], err, ERRLEN)) return 1;
    if (!d->ready) return 0;
    if (s->n_basis != d->i[I_N_BASIS] || s->n_rows < 4 || s->n_rows > FC_MAX_WEIGHT_ROWS ||
        s->n_lin > s->n_rows || s->n_harmonics != s->n_basis / 2 || d->k < 0) {
        snprintf(err, ERRLEN, "its kernel state does not fit its parameters.");
        return 1;
    }
    for (k = 0; k < 3; k++) {
        const FatProfile *fp = &s->prof[k];
        if (fp->n < 0 || fp->n > FC_MAX_ROWS || fp->cursor < 0 || fp->cursor > FC_MAX_ROWS ||
            fp->n_waves < 0 || fp->n_waves > FC_MAX_SINES + 1) {
            snprintf(err, ERRLEN, "its reference profile %d is out of range.", k + 1);
            return 1;
        }
    }
    return 0;
}

static int saved_restore(FmuCore *core, const void *payload, size_t size, int state, char *err) {
    FcInstance *inst = (FcInstance *)(void *)core;
    (void)size;
    (void)state;
    (void)err;
    memcpy(&inst->m, payload, sizeof(ModelData));
    fc_bind(&inst->m);
    inst->fresh = 0;
    return 0;
}

static const FmuStateModel saved_model = {SAVED_LAYOUT, PAYLOAD_BYTES, saved_size, saved_save,
                                          saved_check, saved_restore};

/* ---------------------------------------------------------------- lifecycle */

FcInstance *fmu_instantiate(size_t size, const char *name, int logging_on,
                            const FmuVersion *version, FmuAllocate allocate, FmuRelease release) {
    FcInstance *inst = (FcInstance *)(void *)fmu_core_new(size, name, logging_on, version,
                                                          &saved_model, allocate, release);
    if (!inst) return NULL;
    fc_defaults(&inst->m);
    return inst;
}

void fmu_free_instance(FcInstance *inst) { fmu_core_free(FMU_CORE(inst)); }

int fmu_set_start_time(FcInstance *inst, const char *fname, double start, int stop_defined,
                      double stop) {
    if (fmu_check_finite(FMU_CORE(inst), fname, start, "startTime")) return 1;
    if (stop_defined && !(stop >= start)) {
        LOG_ERROR("%s: Invalid argument stopTime = %g (must be >= startTime = %g).", fname, stop,
                  start);
        return 1;
    }
    inst->m.t_start = start;
    return 0;
}

/* The kernel set up from the parameters (d->ready), logged if they are bad. */
static int setup(FcInstance *inst, const char *fname, ModelData *d) {
    char err[ERRLEN];
    if (fc_setup(d, err, sizeof err)) {
        LOG_ERROR("%s: %s.", fname, err);
        return 1;
    }
    return 0;
}

/* The sample at the controller's time from the inputs set so far, into scratch (m untouched). */
static int sample_on_scratch(FcInstance *inst, const char *fname) {
    inst->scratch = inst->m;
    fc_bind(&inst->scratch);
    if (!inst->scratch.ready && setup(inst, fname, &inst->scratch)) return 1;
    fc_sample(&inst->scratch, fmu_time(inst));
    inst->fresh = 1;
    return 0;
}

int fmu_exit_initialization_mode(FcInstance *inst, const char *fname) {
    if (setup(inst, fname, &inst->m)) return 1;
    inst->m.k = 0;
    inst->fresh = 0;
    /* without feedthrough the sample at t_start is taken now, from the inputs set so far */
    if (!FC_FEEDTHROUGH) fc_sample(&inst->m, inst->m.t_start);
    inst->core.state = StepMode;
    LOG_EVENT("%s: t = %g, h = %g s, %s.", fname, inst->m.t_start, inst->m.r[R_H],
              FC_FEEDTHROUGH ? "outputs at t_k from the inputs set at t_k (feedthrough)"
                             : "outputs at t_k from the inputs held over the step that ends there");
    return 0;
}

void fmu_reset(FcInstance *inst) {
    fc_defaults(&inst->m);
    inst->fresh = 0;
    inst->core.state = Instantiated;
}

double fmu_time(const FcInstance *inst) {
    return inst->m.t_start + (double)inst->m.k * inst->m.r[R_H];
}

/* ---------------------------------------------------------------- get / set */

static int check_vrs(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                     const char *type) {
    size_t i;
    for (i = 0; i < n; i++) {
        const char *have = fc_type_of(inst, vr[i]);
        if (!have || strcmp(have, type) != 0) {
            LOG_ERROR("%s: Invalid argument vr[%lu] = %u: no %s variable has it.", fname,
                      (unsigned long)i, vr[i], type);
            return 1;
        }
    }
    return 0;
}

static int check_arrays(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                        const void *value) {
    if (n == 0) return 0;
    return fmu_check_ptr(FMU_CORE(inst), fname, vr, "vr") ||
           fmu_check_ptr(FMU_CORE(inst), fname, value, "value");
}

int fc_get_float64(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                   double value[]) {
    const ModelData *d = &inst->m;
    int need_outputs = 0;
    size_t i;
    if (check_arrays(inst, fname, vr, n, value) || check_vrs(inst, fname, vr, n, "Float64"))
        return 1;
    for (i = 0; i < n; i++)
        if (is_output(vr[i])) need_outputs = 1;
    if (need_outputs && (inst->core.state == InitializationMode || FC_FEEDTHROUGH)) {
        /* initialization mode: the outputs follow the inputs and parameters set so far;
           feedthrough: the sample of this communication point from the inputs set at it */
        if (!inst->fresh && sample_on_scratch(inst, fname)) return 1;
        d = &inst->scratch;
    }
    for (i = 0; i < n; i++) {
        unsigned r = vr[i];
        value[i] = r == FC_VR_TIME ? fmu_time(inst)
                   : is_input(r) ? d->in[r - FC_VR_INPUT]
                   : is_output(r) ? d->out[r - FC_VR_OUTPUT]
                                  : d->r[r - FC_VR_REAL];
    }
    return 0;
}

static int fixed(FcInstance *inst, const char *fname, unsigned vr) {
    if (inst->core.state != StepMode && inst->core.state != Terminated) return 0;
    LOG_ERROR("%s: parameter vr %u is fixed: it can be set before ExitInitializationMode only.",
              fname, vr);
    return 1;
}

int fc_set_float64(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                   const double value[]) {
    char err[ERRLEN], arg[48];
    size_t i;
    if (check_arrays(inst, fname, vr, n, value)) return 1;
    /* every value is checked before any is written: a refused call changes nothing */
    for (i = 0; i < n; i++) {
        unsigned r = vr[i];
        if (is_input(r)) {
            snprintf(arg, sizeof arg, "input vr %u", r);
            if (fmu_check_finite(FMU_CORE(inst), fname, value[i], arg)) return 1;
            continue;
        }
        if (is_real_param(r)) {
            if (fixed(inst, fname, r)) return 1;
            if (fc_check_real((int)(r - FC_VR_REAL), value[i], err, sizeof err)) {
                LOG_ERROR("%s: parameter vr %u %s.", fname, r, err);
                return 1;
            }
            continue;
        }
        LOG_ERROR("%s: Invalid argument vr[%lu] = %u: no Float64 input or parameter has it"
                  " (outputs cannot be set).", fname, (unsigned long)i, r);
        return 1;
    }
    for (i = 0; i < n; i++) {
        unsigned r = vr[i];
        if (is_input(r)) inst->m.in[r - FC_VR_INPUT] = value[i];
        else inst->m.r[r - FC_VR_REAL] = value[i];
    }
    if (n > 0) inst->fresh = 0;
    return 0;
}

int fc_get_int32(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                 int32_t value[]) {
    size_t i;
    if (check_arrays(inst, fname, vr, n, value) || check_vrs(inst, fname, vr, n, "Int32"))
        return 1;
    for (i = 0; i < n; i++) value[i] = inst->m.i[vr[i] - FC_VR_INTEGER];
    return 0;
}

int fc_set_int32(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                 const int32_t value[]) {
    char err[ERRLEN];
    size_t i;
    if (check_arrays(inst, fname, vr, n, value) || check_vrs(inst, fname, vr, n, "Int32"))
        return 1;
    for (i = 0; i < n; i++) {
        if (fixed(inst, fname, vr[i])) return 1;
        if (fc_check_int((int)(vr[i] - FC_VR_INTEGER), value[i], err, sizeof err)) {
            LOG_ERROR("%s: parameter vr %u %s.", fname, vr[i], err);
            return 1;
        }
    }
    for (i = 0; i < n; i++) inst->m.i[vr[i] - FC_VR_INTEGER] = value[i];
    if (n > 0) inst->fresh = 0;
    return 0;
}

int fc_no_variable(FcInstance *inst, const char *fname, const unsigned vr[], size_t n,
                   const void *value, const char *type) {
    if (check_arrays(inst, fname, vr, n, value)) return 1;
    if (n > 0) {
        LOG_ERROR("%s: Invalid argument vr[0] = %u: this FMU has no %s variable.", fname, vr[0],
                  type);
        return 1;
    }
    return 0;
}

/* ---------------------------------------------------------------- stepping */

int fmu_do_step(FcInstance *inst, const char *fname, double t, double step) {
    ModelData *d = &inst->m;
    const double h = d->r[R_H];
    double t_now;
    if (!d->ready) { /* an FMU state saved before initialization was set */
        LOG_ERROR("%s: the controller is not initialized (an FMU state from before"
                  " ExitInitializationMode was set).", fname);
        return 1;
    }
    if (fmu_check_step_size(FMU_CORE(inst), fname, step)) return 1;
    /* a sampled controller: one step is one sample period, from the sample it is at */
    t_now = fmu_time(inst);
    if (!(fabs(step - h) <= 1e-9 * h)) {
        LOG_ERROR("%s: Invalid argument communicationStepSize = %.17g: the controller samples"
                  " every h = %.17g s (set the parameter h to the master's step).", fname, step, h);
        return 1;
    }
    if (!(fabs(t - t_now) <= 1e-6 * h)) {
        LOG_ERROR("%s: Invalid argument currentCommunicationPoint = %.17g: the controller is at"
                  " t = %.17g s.", fname, t, t_now);
        return 1;
    }
    if (FC_FEEDTHROUGH) {
        /* the sample of t_k from the inputs set at t_k, as read (or now) is committed */
        if (!inst->fresh && sample_on_scratch(inst, fname)) return 1;
        inst->m = inst->scratch;
        fc_bind(&inst->m);
        inst->fresh = 0;
        d->k += 1;
        return 0;
    }
    d->k += 1;
    /* the next sample on the counted grid t_start + k h, from the inputs held over the step */
    fc_sample(d, d->t_start + (double)d->k * h);
    return 0;
}
