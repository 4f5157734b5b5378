/* The master's closed loop for a chunk of samples: see fat_loop.h. */

#define _POSIX_C_SOURCE 199309L /* clock_gettime */

#include <math.h>
#include <string.h>
#include <time.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"
#include "fat_loop.h"

#define API __attribute__((visibility("default")))

/* The row of sample n, as engine/master.py records it (MEASURED order): the time, the nine
   contract outputs, x_e and k_e (NaN when the plant has none), the controller state after
   the sample, the torques (NaN when the controller did not run) and f_m. */
static void record(FatLoop *L, double t, double tau1, double tau2) {
    const FatState *s = L->ctl;
    const double *y = L->y;
    double *r = L->rows + L->slot * FL_WIDTH;
    r[0] = t;
    for (int i = 0; i < 9; i++) r[1 + i] = y[i];
    r[10] = L->ix_e >= 0 ? y[L->ix_e] : NAN;
    r[11] = L->ik_e >= 0 ? y[L->ik_e] : NAN;
    r[12] = s->xr_dot;
    r[13] = s->yr_dot;
    r[14] = s->z_x;
    r[15] = s->z_y;
    r[16] = s->omega_sum;
    /* the weights are zero until contact and integrate only in contact */
    r[17] = s->contact ? s->w_norm : 0.0;
    r[18] = s->contact ? s->w6_norm : 0.0;
    r[19] = tau1;
    r[20] = tau2;
    r[21] = s->contact ? 1.0 : 0.0;
    r[22] = L->f_m;
    if (++L->slot == L->capacity) L->slot = 0;
    L->filled++;
    __atomic_store_n(L->head, L->filled, __ATOMIC_RELEASE); /* the row is complete: publish it */
}

static int fmi_failed(FatLoop *L, int function, int status, double t, double h) {
    L->stop = FL_FMI;
    L->fmi_function = function;
    L->fmi_status = status;
    L->fail_t = t;
    L->fail_h = h;
    return FL_FMI;
}

/* Hold (tau1, tau2) over [t, t + h] and read the outputs at t + h (FMUPlant._step2/_step3). */
static int plant_step(FatLoop *L, double t, double h, double tau1, double tau2) {
    int status;
    if (L->has_in_scale) {
        L->u[0] = (tau1 - L->in_scale[1]) / L->in_scale[0];
        L->u[1] = (tau2 - L->in_scale[3]) / L->in_scale[2];
    } else {
        L->u[0] = tau1;
        L->u[1] = tau2;
    }
    if (L->fmi_version == 2) {
        fmi2Component c = L->component;
        status = ((fmi2SetRealTYPE *)L->set_real)(c, L->vr_in, 2, L->u);
        if (status > fmi2Warning) return fmi_failed(L, FL_SET_REAL, status, t, h);
        status = ((fmi2DoStepTYPE *)L->do_step)(c, t, h, fmi2True);
        if (status > fmi2Warning) return fmi_failed(L, FL_DO_STEP, status, t, h);
        status = ((fmi2GetRealTYPE *)L->get_real)(c, L->vr_out, (size_t)L->n_out, L->y);
        if (status > fmi2Warning) return fmi_failed(L, FL_GET_REAL, status, t, h);
    } else {
        fmi3Instance c = L->component;
        status = ((fmi3SetFloat64TYPE *)L->set_real)(c, L->vr_in, 2, L->u, 2);
        if (status > fmi3Warning) return fmi_failed(L, FL_SET_REAL, status, t, h);
        status = ((fmi3DoStepTYPE *)L->do_step)(c, t, h, true, &L->event, &L->term, &L->early,
                                                &L->last_time);
        if (status > fmi3Warning) return fmi_failed(L, FL_DO_STEP, status, t, h);
        if (L->term || L->early) {
            fmi_failed(L, FL_DO_STEP, status, t, h);
            return L->stop = FL_FMI3_STOPPED;
        }
        status = ((fmi3GetFloat64TYPE *)L->get_real)(c, L->vr_out, (size_t)L->n_out, L->y,
                                                      (size_t)L->n_out);
        if (status > fmi3Warning) return fmi_failed(L, FL_GET_REAL, status, t, h);
    }
    for (int k = 0; k < L->n_scale; k++) {
        int i = L->scale_idx[k];
        L->y[i] = L->scale_fo[2 * k] * L->y[i] + L->scale_fo[2 * k + 1];
    }
    return FL_RUNNING;
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Run samples from L->n until the ring is full, the run stops, or (max_wall_s > 0)
   that much wall time has passed, so that Python sees signals in time even with a slow
   plant; L->stop says why (FL_RUNNING: full or out of time). Returns L->stop. */
API int fl_run(FatLoop *L) {
    FatState *s = L->ctl;
    double *y = L->y;
    const double deadline = L->max_wall_s > 0.0 ? now_s() + L->max_wall_s : 0.0;
    L->stop = FL_RUNNING;
    for (int64_t k = 1; L->filled - __atomic_load_n(L->tail, __ATOMIC_ACQUIRE) < L->capacity; k++) {
        if (deadline > 0.0 && k % 4 == 0 && now_s() >= deadline) break;
        const int64_t n = L->n;
        const double t = L->t0 + (double)n * L->h;
        int bad = 0;
        for (int i = 0; i < L->n_out; i++) {
            if (!isfinite(y[i])) bad = 1;
        }
        if (bad) {
            record(L, t, NAN, NAN);
            L->n = n + 1;
            return L->stop = FL_OUTPUT_NONFINITE;
        }
        if (fabs(y[8]) > L->max_f) {
            record(L, t, NAN, NAN);
            L->n = n + 1;
            return L->stop = FL_FORCE;
        }
        /* run.coupling (engine/master.py): jacobi, the controller sees y(t_(n-1)), y(t_0) at n = 0 */
        if (L->jacobi && n == 0) memcpy(L->seen, y, sizeof L->seen);
        const double *m = L->jacobi ? L->seen : y;
        /* the perfect sensor (control/sensed.py): f_m = f_e */
        L->f_m = m[8];
        for (int i = 0; i < 9; i++) s->m[i] = m[i];
        s->t = t;
        L->ctl_step(s);
        const double tau1 = s->tau1, tau2 = s->tau2;
        record(L, t, tau1, tau2);
        L->n = n + 1;
        if (!(isfinite(tau1) && isfinite(tau2))) return L->stop = FL_TORQUE_NONFINITE;
        if (fabs(tau1) > L->max_tau || fabs(tau2) > L->max_tau) return L->stop = FL_TORQUE;
        if (fabs(y[5] - s->y_d) > L->max_pos || (!s->contact && fabs(y[4] - s->x_d) > L->max_pos))
            return L->stop = FL_POSITION;
        if (n == L->N) return L->stop = FL_END;
        if (L->jacobi) memcpy(L->seen, y, sizeof L->seen);
        /* the step ends exactly on the grid, as in the master */
        const double step = (L->t0 + (double)(n + 1) * L->h) - t;
        if (plant_step(L, t, step, tau1, tau2) != FL_RUNNING) return L->stop;
    }
    return L->stop;
}

/* Offset of a field of FatLoop by name (sizeof for "sizeof"), -1 for an unknown name: the
   ctypes mirror in engine/cloop.py checks its layout against this at load time. */
#define FIELD(f) if (strcmp(name, #f) == 0) return (long)offsetof(FatLoop, f)
API long fl_layout(const char *name) {
    if (strcmp(name, "sizeof") == 0) return (long)sizeof(FatLoop);
    if (strcmp(name, "width") == 0) return FL_WIDTH;
    FIELD(component); FIELD(set_real); FIELD(do_step); FIELD(get_real); FIELD(vr_in);
    FIELD(vr_out); FIELD(y); FIELD(scale_idx); FIELD(scale_fo); FIELD(in_scale); FIELD(u);
    FIELD(fmi_version); FIELD(n_out); FIELD(n_scale); FIELD(has_in_scale); FIELD(ctl);
    FIELD(ctl_step); FIELD(f_m); FIELD(t0); FIELD(h); FIELD(max_f); FIELD(max_tau);
    FIELD(max_pos); FIELD(n); FIELD(N); FIELD(ix_e); FIELD(ik_e); FIELD(rows); FIELD(head); FIELD(tail); FIELD(filled);
    FIELD(capacity); FIELD(slot); FIELD(max_wall_s); FIELD(stop); FIELD(fmi_status); FIELD(fmi_function); FIELD(pad0_);
    FIELD(fail_t); FIELD(fail_h); FIELD(event); FIELD(term); FIELD(early); FIELD(pad1_);
    FIELD(last_time); FIELD(jacobi); FIELD(pad2_); FIELD(seen);
    return -1;
}
