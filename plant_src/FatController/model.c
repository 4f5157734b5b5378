/* FatController's model (see model.h): the parameters, their checks, the kernel's state
   derived from them, and one control sample. The kernel (fat_kernel.c) is the one fatcosim's
   own master runs; the constants set up here follow fatcosim/control/fast.py, which computes
   them with the reference Python (FATWeights, FreeSpaceAxis, Profile), operation by operation. */

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"

#define PI 3.141592653589793

static const double *prof_r(const ModelData *d, int p) { return d->r + R_PROFILES + p * P_N_REAL; }
static const int32_t *prof_i(const ModelData *d, int p) { return d->i + I_PROFILES + p * P_N_INT; }

/* The start values: the exported scenario's, written by the export into fc_start.h
   (FC_START_REALS, FC_START_INTS: every Real and Integer parameter in value-reference order). */
#include "fc_start.h"

void fc_defaults(ModelData *d) {
    static const double reals[FC_N_REAL] = FC_START_REALS;
    static const int32_t ints[FC_N_INT] = FC_START_INTS;
    memset(d, 0, sizeof *d);
    memcpy(d->r, reals, sizeof reals);
    memcpy(d->i, ints, sizeof ints);
}

ModelStatus fc_check_real(int index, double value, char *err, unsigned long size) {
    if (index < 0 || index >= FC_N_REAL) {
        snprintf(err, size, "no Real parameter %d", index);
        return MODEL_ERROR;
    }
    int rel = index >= R_PROFILES ? (index - R_PROFILES) % P_N_REAL : -1;
    /* a profile's start may be -inf (always on); everything else is finite */
    if (isnan(value) || (isinf(value) && !(rel == P_START && value < 0.0))) {
        snprintf(err, size, "must be finite, got %g", value);
        return MODEL_ERROR;
    }
    int positive = index == R_H || index == R_K_E_GUESS || index == R_M_D_X || index == R_M_D_Y ||
                   index == R_BASIS_PERIOD || index == R_L1 || index == R_L2 ||
                   rel == P_PERIOD ||
                   (rel >= P_SINE_PERIOD && rel < P_SINE_PERIOD + FC_MAX_SINES);
    if (positive && !(value > 0.0)) {
        snprintf(err, size, "must be > 0, got %g", value);
        return MODEL_ERROR;
    }
    int nonnegative = index == R_CONTACT_THRESHOLD || (index >= R_Q1 && index <= R_ROB_DELTA_EF);
    if (nonnegative && value < 0.0) {
        snprintf(err, size, "must be >= 0, got %g", value);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

ModelStatus fc_check_int(int index, int32_t value, char *err, unsigned long size) {
    if (index < 0 || index >= FC_N_INT) {
        snprintf(err, size, "no Integer parameter %d", index);
        return MODEL_ERROR;
    }
    int lo = 0, hi = 1;
    if (index == I_N_BASIS) {
        lo = 1;
        hi = FC_MAX_BASIS;
    } else if (index >= I_PROFILES) {
        int rel = (index - I_PROFILES) % P_N_INT;
        if (rel == PI_KIND) {
            lo = FC_KIND_TABLE;
            hi = FC_KIND_QUINTIC;
        } else if (rel == PI_N) {
            hi = FC_MAX_ROWS;
        } else {
            hi = FC_MAX_SINES;
        }
    }
    if (value < lo || value > hi) {
        snprintf(err, size, "must be in %d..%d, got %ld", lo, hi, (long)value);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

void fc_bind(ModelData *d) {
    FatState *s = &d->s;
    s->M = d->M;
    s->v = d->v;
    s->z = d->z;
    s->omega_coef = d->omega_coef;
    s->decay = d->decay;
    s->h_q_sc = d->h_q_sc;
    for (int p = 0; p < 3; p++) {
        s->prof[p].times = d->times[p];
        s->prof[p].coef = d->coef[p];
        s->prof[p].waves = d->waves[p];
    }
}

/* profiles.Profile.__post_init__ for a linear table, or profiles.Quintic */
static ModelStatus setup_profile(ModelData *d, int p, char *err, unsigned long size) {
    static const char *const names[3] = {"xd", "yd", "fd"};
    const double *r = prof_r(d, p);
    const int32_t *ip = prof_i(d, p);
    FatProfile *fp = &d->s.prof[p];
    memset(fp, 0, sizeof *fp);
    if (ip[PI_KIND] == FC_KIND_QUINTIC) {
        if (!(r[P_T1] > r[P_T0])) {
            snprintf(err, size, "%s_t1 must be > %s_t0, got %g <= %g", names[p], names[p], r[P_T1],
                     r[P_T0]);
            return MODEL_ERROR;
        }
        fp->kind = FAT_PROFILE_QUINTIC;
        fp->v0 = r[P_V0];
        fp->v1 = r[P_V1];
        fp->t0 = r[P_T0];
        fp->T = r[P_T1] - r[P_T0];
        return MODEL_OK;
    }
    fp->kind = FAT_PROFILE_TABLE;
    int n = ip[PI_N];
    const double *t = r + P_T, *v = r + P_V;
    for (int k = 1; k < n; k++) {
        if (t[k] < t[k - 1] || (k >= 2 && t[k] == t[k - 2])) {
            snprintf(err, size, "%s_t[%d] = %g: table times must not decrease and at most two "
                     "rows may share a time", names[p], k + 1, t[k]);
            return MODEL_ERROR;
        }
    }
    fp->n = n;
    fp->cursor = 1;
    for (int k = 0; k < n; k++) {
        d->times[p][k] = t[k];
        double *c = d->coef[p] + 4 * k;
        c[0] = v[k];
        /* a row followed by a later one: the line to it; the last row and a jump's left row: held */
        c[1] = (k + 1 < n && t[k + 1] > t[k]) ? (v[k + 1] - v[k]) / (t[k + 1] - t[k]) : 0.0;
        c[2] = c[3] = 0.0;
    }
    if (n > 0) {
        fp->t_first = t[0];
        fp->t_last = t[n - 1];
        fp->v_first = v[0];
        fp->v_last = v[n - 1];
    }
    fp->offset = r[P_OFFSET];
    fp->start = r[P_START];
    int nw = 0;
    for (int k = -1; k < ip[PI_SINES_N]; k++) {
        double a = k < 0 ? r[P_AMPLITUDE] : r[P_SINE_AMPLITUDE + k];
        double period = k < 0 ? r[P_PERIOD] : r[P_SINE_PERIOD + k];
        double phase = k < 0 ? r[P_PHASE] : r[P_SINE_PHASE + k];
        if (a == 0.0) continue;
        double w = 2.0 * PI / period;
        double *wv = d->waves[p] + 5 * nw++;
        wv[0] = a;
        wv[1] = w;
        wv[2] = a * w;
        wv[3] = a * w * w;
        wv[4] = phase;
    }
    fp->n_waves = nw;
    if (r[P_CHIRP_AMPLITUDE] != 0.0) {
        fp->has_chirp = 1;
        fp->chirp[0] = r[P_CHIRP_AMPLITUDE];
        fp->chirp[1] = r[P_CHIRP_F0];
        fp->chirp[2] = r[P_CHIRP_RATE];
        fp->chirp[3] = r[P_CHIRP_T0];
    }
    return MODEL_OK;
}

/* impedance.free_space_gains: alpha (the chosen root) and eta (the other) */
static ModelStatus free_axis(double ax[4], double m_d, double b_d, double k_d, int fast,
                             const char *axis, char *err, unsigned long size) {
    double p = b_d / m_d, q = k_d / m_d;
    double disc = p * p / 4.0 - q;
    if (disc < 0) {
        snprintf(err, size, "free-space impedance of %s (M_d %g, B_d %g, K_d %g) has complex roots; "
                 "(56) needs B_d^2 >= 4 M_d K_d", axis, m_d, b_d, k_d);
        return MODEL_ERROR;
    }
    double r = sqrt(disc);
    double slow = p / 2.0 - r, fst = p / 2.0 + r;
    ax[0] = m_d;
    ax[1] = fast ? fst : slow;
    ax[2] = fast ? slow : fst;
    ax[3] = 0.0;
    return MODEL_OK;
}

ModelStatus fc_setup(ModelData *d, char *err, unsigned long size) {
    const double *r = d->r;
    FatState *s = &d->s;
    memset(s, 0, sizeof *s);
    memset(d->M, 0, sizeof d->M);
    memset(d->v, 0, sizeof d->v);
    memset(d->z, 0, sizeof d->z);
    fc_bind(d);
    s->h = r[R_H];
    s->contact_threshold = r[R_CONTACT_THRESHOLD];
    if (free_axis(s->free_x, r[R_M_D_X], r[R_B_D_X], r[R_K_D_X], d->i[I_ROOT_X], "x", err, size) ||
        free_axis(s->free_y, r[R_M_D_Y], r[R_B_D_Y], r[R_K_D_Y], d->i[I_ROOT_Y], "y", err, size))
        return MODEL_ERROR;
    s->l1 = r[R_L1];
    s->l2 = r[R_L2];
    /* the force-controlled axis' impedance is x's */
    s->b_d = r[R_B_D_X];
    s->k_d = r[R_K_D_X];
    s->k_f = r[R_K_F];
    s->k_e_guess = r[R_K_E_GUESS];
    s->x_e_guess = r[R_X_E_GUESS];
    for (int g = 0; g < 5; g++) {
        s->gains_x[g] = r[R_K_X + 2 * g];
        s->gains_y[g] = r[R_K_Y + 2 * g];
    }
    s->rob_delta = r[R_ROB_DELTA];
    s->rob_delta_ef = r[R_ROB_DELTA_EF];
    s->rob_sgn = d->i[I_ROB_SGN];
    s->basis_omega = 2.0 * PI / r[R_BASIS_PERIOD];
    s->n_basis = d->i[I_N_BASIS];
    s->n_harmonics = s->n_basis / 2;
    /* adaptive.FATWeights: rows W1 W2 W3 W4 (W7v, W6v); s c = -b_d, -k_d, b_d, k_d (, b_d) */
    int varying = d->i[I_VARIANT] == 1;
    int m = varying ? 5 : 4, rows = varying ? 6 : 4;
    const double sc[5] = {-s->b_d, -s->k_d, s->b_d, s->k_d, s->b_d};
    const double q[5] = {r[R_Q1], r[R_Q2], r[R_Q3], r[R_Q4], r[R_Q7V]};
    double sigma = r[R_SIGMA], sigma6 = r[R_SIGMA6];
    double q6 = varying ? r[R_Q6V] : r[R_Q6];
    s->n_rows = rows;
    s->n_lin = m;
    s->varying = varying;
    s->decay_on = sigma != 0.0 || sigma6 != 0.0;
    s->w6_decay = 1.0 - s->h * sigma6 * q6;
    s->stiff_coef = -s->h * q6 * s->k_f;
    for (int k = 0; k < rows; k++) {
        int lin = k < m;
        d->omega_coef[k] = lin ? sc[k] / s->k_e_guess : 0.0;
        d->decay[k] = 1.0 - s->h * (lin ? q[k] * sigma : q6 * sigma6);
        d->h_q_sc[k] = lin ? s->h * (q[k] * sc[k]) : 0.0;
    }
    for (int p = 0; p < 3; p++) {
        if (setup_profile(d, p, err, size)) return MODEL_ERROR;
    }
    fc_bind(d); /* the profiles were cleared above */
    d->k = 0;
    d->ready = 1;
    return MODEL_OK;
}

void fc_sample(ModelData *d, double t) {
    FatState *s = &d->s;
    const double *u = d->in;
    const double l1 = d->r[R_L1], l2 = d->r[R_L2];
    const double dq1 = u[IN_DQ1], dq2 = u[IN_DQ2];
    const double c1 = cos(u[IN_Q1]), s1 = sin(u[IN_Q1]);
    const double c12 = cos(u[IN_Q1] + u[IN_Q2]), s12 = sin(u[IN_Q1] + u[IN_Q2]);
    /* the tip from the joints (the plant's forward kinematics) */
    s->m[0] = u[IN_Q1];
    s->m[1] = u[IN_Q2];
    s->m[2] = dq1;
    s->m[3] = dq2;
    s->m[4] = l1 * c1 + l2 * c12;
    s->m[5] = l1 * s1 + l2 * s12;
    s->m[6] = (-l1 * s1 - l2 * s12) * dq1 - l2 * s12 * dq2;
    s->m[7] = (l1 * c1 + l2 * c12) * dq1 + l2 * c12 * dq2;
    s->m[8] = u[IN_F_E];
    s->t = t;
    fat_step(s);
    double *o = d->out;
    o[OUT_TAU1] = s->tau1;
    o[OUT_TAU2] = s->tau2;
    o[OUT_F_D] = s->f_d;
    o[OUT_X_D] = s->x_d;
    o[OUT_Y_D] = s->y_d;
    o[OUT_E_F] = s->e_f;
    o[OUT_CONTACT] = s->contact ? 1.0 : 0.0;
    o[OUT_XR_DOT] = s->xr_dot;
    o[OUT_YR_DOT] = s->yr_dot;
    o[OUT_Z_X] = s->z_x;
    o[OUT_Z_Y] = s->z_y;
    o[OUT_OMEGA_SUM] = s->omega_sum;
    o[OUT_W_NORM] = s->contact ? s->w_norm : 0.0;
    o[OUT_W6_NORM] = s->contact ? s->w6_norm : 0.0;
}
