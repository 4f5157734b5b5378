/* FingerPlant: dynamics, contact, profiles, variable access.
   The equations are written out in docs/plant.md. */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#define PI 3.141592653589793

static ModelStatus fail(char *err, size_t errlen, const char *fmt, ...) {
    va_list args;
    if (err && errlen > 0) {
        va_start(args, fmt);
        vsnprintf(err, errlen, fmt, args);
        va_end(args);
    }
    return MODEL_ERROR;
}

/* ---------------------------------------------------------------- defaults */

void model_defaults(ModelData *m) {
    Parameters *p = &m->p;
    int i;
    memset(m, 0, sizeof(*m));
    p->l1 = 0.045;
    p->l2 = 0.035;
    p->m1 = 0.040;
    p->m2 = 0.025;
    p->lc1 = 0.0225;
    p->lc2 = 0.0175;
    p->I1 = 6.75e-6;                 /* m1 l1^2 / 12 */
    p->I2 = 2.552083333333334e-6;    /* m2 l2^2 / 12 */
    p->g = 9.81;
    p->h_int = 1e-4;
    p->use_tip_start = 1;
    p->x0 = 0.034;
    p->y0 = 0.025;
    p->q1_0 = 1.4576867847271482;    /* inverse kinematics of (x0, y0), flexed */
    p->q2_0 = -2.0559555409901957;
    /* paper (60): x_e = 0.004 sin(2 pi (t - 0.0833) / (2/3)) + 0.0375 */
    p->xe.offset = 0.0375;
    p->xe.amplitude = 0.004;
    p->xe.period = 2.0 / 3.0;
    p->xe.phase = 0.0833;
    p->ke.offset = 40000.0;
    p->ke.period = 1.0;
    for (i = 0; i < PROFILE_MAX_SINES; i++) p->xe.sine_period[i] = p->ke.sine_period[i] = 1.0;
    model_outputs(m);
}

/* ---------------------------------------------------------------- variables */

typedef struct {
    unsigned vr;
    const char *name;
    VarKind kind;
    VarType type;
} VarInfo;

static const VarInfo scalars[] = {
    {vr_tau1, "tau1", VAR_INPUT, TYPE_REAL}, {vr_tau2, "tau2", VAR_INPUT, TYPE_REAL},
    {vr_q1, "q1", VAR_OUTPUT, TYPE_REAL}, {vr_q2, "q2", VAR_OUTPUT, TYPE_REAL},
    {vr_dq1, "dq1", VAR_OUTPUT, TYPE_REAL}, {vr_dq2, "dq2", VAR_OUTPUT, TYPE_REAL},
    {vr_x, "x", VAR_OUTPUT, TYPE_REAL}, {vr_y, "y", VAR_OUTPUT, TYPE_REAL},
    {vr_vx, "vx", VAR_OUTPUT, TYPE_REAL}, {vr_vy, "vy", VAR_OUTPUT, TYPE_REAL},
    {vr_f_e, "f_e", VAR_OUTPUT, TYPE_REAL}, {vr_x_e, "x_e", VAR_OUTPUT, TYPE_REAL},
    {vr_k_e, "k_e", VAR_OUTPUT, TYPE_REAL},
    {vr_l1, "l1", VAR_PARAMETER, TYPE_REAL}, {vr_l2, "l2", VAR_PARAMETER, TYPE_REAL},
    {vr_m1, "m1", VAR_PARAMETER, TYPE_REAL}, {vr_m2, "m2", VAR_PARAMETER, TYPE_REAL},
    {vr_lc1, "lc1", VAR_PARAMETER, TYPE_REAL}, {vr_lc2, "lc2", VAR_PARAMETER, TYPE_REAL},
    {vr_I1, "I1", VAR_PARAMETER, TYPE_REAL}, {vr_I2, "I2", VAR_PARAMETER, TYPE_REAL},
    {vr_g, "g", VAR_PARAMETER, TYPE_REAL},
    {vr_b1, "b1", VAR_PARAMETER, TYPE_REAL}, {vr_b2, "b2", VAR_PARAMETER, TYPE_REAL},
    {vr_Jm1, "Jm1", VAR_PARAMETER, TYPE_REAL}, {vr_Jm2, "Jm2", VAR_PARAMETER, TYPE_REAL},
    {vr_d_e, "d_e", VAR_PARAMETER, TYPE_REAL}, {vr_h_int, "h_int", VAR_PARAMETER, TYPE_REAL},
    {vr_x0, "x0", VAR_PARAMETER, TYPE_REAL}, {vr_y0, "y0", VAR_PARAMETER, TYPE_REAL},
    {vr_q1_0, "q1_0", VAR_PARAMETER, TYPE_REAL}, {vr_q2_0, "q2_0", VAR_PARAMETER, TYPE_REAL},
    {vr_xe_offset, "xe_offset", VAR_PARAMETER, TYPE_REAL},
    {vr_xe_amplitude, "xe_amplitude", VAR_PARAMETER, TYPE_REAL},
    {vr_xe_period, "xe_period", VAR_PARAMETER, TYPE_REAL},
    {vr_xe_phase, "xe_phase", VAR_PARAMETER, TYPE_REAL},
    {vr_ke_offset, "ke_offset", VAR_PARAMETER, TYPE_REAL},
    {vr_ke_amplitude, "ke_amplitude", VAR_PARAMETER, TYPE_REAL},
    {vr_ke_period, "ke_period", VAR_PARAMETER, TYPE_REAL},
    {vr_ke_phase, "ke_phase", VAR_PARAMETER, TYPE_REAL},
    {vr_xe_n, "xe_n", VAR_PARAMETER, TYPE_INTEGER},
    {vr_ke_n, "ke_n", VAR_PARAMETER, TYPE_INTEGER},
    {vr_use_tip_start, "use_tip_start", VAR_PARAMETER, TYPE_BOOLEAN},
    {vr_xe_table_file, "xe_table_file", VAR_PARAMETER, TYPE_STRING},
    {vr_ke_table_file, "ke_table_file", VAR_PARAMETER, TYPE_STRING},
    {vr_xe_sines_n, "xe_sines_n", VAR_PARAMETER, TYPE_INTEGER},
    {vr_ke_sines_n, "ke_sines_n", VAR_PARAMETER, TYPE_INTEGER},
    {vr_xe_chirp_amplitude, "xe_chirp_amplitude", VAR_PARAMETER, TYPE_REAL},
    {vr_xe_chirp_f0, "xe_chirp_f0", VAR_PARAMETER, TYPE_REAL},
    {vr_xe_chirp_rate, "xe_chirp_rate", VAR_PARAMETER, TYPE_REAL},
    {vr_xe_chirp_t0, "xe_chirp_t0", VAR_PARAMETER, TYPE_REAL},
    {vr_ke_chirp_amplitude, "ke_chirp_amplitude", VAR_PARAMETER, TYPE_REAL},
    {vr_ke_chirp_f0, "ke_chirp_f0", VAR_PARAMETER, TYPE_REAL},
    {vr_ke_chirp_rate, "ke_chirp_rate", VAR_PARAMETER, TYPE_REAL},
    {vr_ke_chirp_t0, "ke_chirp_t0", VAR_PARAMETER, TYPE_REAL},
};

#define N_SCALARS (sizeof(scalars) / sizeof(scalars[0]))

static const VarInfo *find_scalar(unsigned vr) {
    size_t i;
    for (i = 0; i < N_SCALARS; i++)
        if (scalars[i].vr == vr) return &scalars[i];
    return NULL;
}

static int is_table_vr(unsigned vr) { return vr >= vr_xe_t && vr < vr_table_end; }
static int is_sine_vr(unsigned vr) { return vr >= vr_xe_sine_amplitude && vr < vr_sine_end; }

const char *model_var_name(unsigned vr, char *buf, size_t len) {
    static const char *const tables[] = {"xe_t", "xe_v", "ke_t", "ke_v"};
    static const char *const sines[] = {"xe_sine_amplitude", "xe_sine_period", "xe_sine_phase",
                                        "ke_sine_amplitude", "ke_sine_period", "ke_sine_phase"};
    const VarInfo *info = find_scalar(vr);
    if (info) return info->name;
    if (is_table_vr(vr)) {
        unsigned k = vr - vr_xe_t;
        snprintf(buf, len, "%s[%u]", tables[k / PROFILE_MAX_ROWS], k % PROFILE_MAX_ROWS + 1);
        return buf;
    }
    if (is_sine_vr(vr)) {
        unsigned k = vr - vr_xe_sine_amplitude;
        snprintf(buf, len, "%s[%u]", sines[k / PROFILE_MAX_SINES], k % PROFILE_MAX_SINES + 1);
        return buf;
    }
    return "?";
}

static VarInfo lookup(unsigned vr) {
    VarInfo info = {0, NULL, VAR_UNKNOWN, TYPE_REAL};
    const VarInfo *s = find_scalar(vr);
    if (s) return *s;
    if (is_table_vr(vr) || is_sine_vr(vr)) info.kind = VAR_PARAMETER;
    return info;
}

static const char *type_name(VarType type) {
    static const char *const names[] = {"Real", "Integer", "Boolean", "String"};
    return names[type];
}

ModelStatus model_check_vr(unsigned vr, VarType type, char *err, size_t errlen) {
    char buf[32];
    VarInfo info = lookup(vr);
    if (info.kind == VAR_UNKNOWN)
        return fail(err, errlen, "Unknown value reference %u.", vr);
    if (info.type != type)
        return fail(err, errlen, "Value reference %u (%s) is a %s variable, not a %s variable.",
                    vr, model_var_name(vr, buf, sizeof(buf)), type_name(info.type),
                    type_name(type));
    return MODEL_OK;
}

ModelStatus model_check_set(unsigned vr, VarType type, double value,
                            int parameters_writable, char *err, size_t errlen) {
    char buf[32];
    VarInfo info = lookup(vr);
    const char *name = model_var_name(vr, buf, sizeof(buf));
    if (model_check_vr(vr, type, err, errlen)) return MODEL_ERROR;
    if (info.kind == VAR_OUTPUT)
        return fail(err, errlen, "Variable %s is an output and cannot be set.", name);
    if (info.kind == VAR_PARAMETER && !parameters_writable)
        return fail(err, errlen,
                    "Variable %s can only be set after instantiation or in initialization mode.",
                    name);
    if (!isfinite(value))
        return fail(err, errlen, "Variable %s must be finite but was %g.", name, value);
    return MODEL_OK;
}

/* The storage of a Real variable, NULL if vr is not a Real. */
static double *real_ptr(ModelData *m, unsigned vr) {
    Parameters *p = &m->p;
    if (is_sine_vr(vr)) {
        unsigned k = vr - vr_xe_sine_amplitude, i = k % PROFILE_MAX_SINES;
        Profile *pr = k / PROFILE_MAX_SINES < 3 ? &p->xe : &p->ke;
        switch (k / PROFILE_MAX_SINES % 3) {
        case 0: return &pr->sine_amplitude[i];
        case 1: return &pr->sine_period[i];
        default: return &pr->sine_phase[i];
        }
    }
    if (vr >= vr_xe_t && vr < vr_xe_v) return &p->xe.t[vr - vr_xe_t];
    if (vr >= vr_xe_v && vr < vr_ke_t) return &p->xe.v[vr - vr_xe_v];
    if (vr >= vr_ke_t && vr < vr_ke_v) return &p->ke.t[vr - vr_ke_t];
    if (vr >= vr_ke_v && vr < vr_table_end) return &p->ke.v[vr - vr_ke_v];
    switch (vr) {
    case vr_tau1: return &m->tau[0];
    case vr_tau2: return &m->tau[1];
    case vr_q1: return &m->s[0];
    case vr_q2: return &m->s[1];
    case vr_dq1: return &m->s[2];
    case vr_dq2: return &m->s[3];
    case vr_x: return &m->out_x;
    case vr_y: return &m->out_y;
    case vr_vx: return &m->out_vx;
    case vr_vy: return &m->out_vy;
    case vr_f_e: return &m->out_f_e;
    case vr_x_e: return &m->out_x_e;
    case vr_k_e: return &m->out_k_e;
    case vr_l1: return &p->l1;
    case vr_l2: return &p->l2;
    case vr_m1: return &p->m1;
    case vr_m2: return &p->m2;
    case vr_lc1: return &p->lc1;
    case vr_lc2: return &p->lc2;
    case vr_I1: return &p->I1;
    case vr_I2: return &p->I2;
    case vr_g: return &p->g;
    case vr_b1: return &p->b1;
    case vr_b2: return &p->b2;
    case vr_Jm1: return &p->Jm1;
    case vr_Jm2: return &p->Jm2;
    case vr_d_e: return &p->d_e;
    case vr_h_int: return &p->h_int;
    case vr_x0: return &p->x0;
    case vr_y0: return &p->y0;
    case vr_q1_0: return &p->q1_0;
    case vr_q2_0: return &p->q2_0;
    case vr_xe_offset: return &p->xe.offset;
    case vr_xe_amplitude: return &p->xe.amplitude;
    case vr_xe_period: return &p->xe.period;
    case vr_xe_phase: return &p->xe.phase;
    case vr_ke_offset: return &p->ke.offset;
    case vr_ke_amplitude: return &p->ke.amplitude;
    case vr_ke_period: return &p->ke.period;
    case vr_ke_phase: return &p->ke.phase;
    case vr_xe_chirp_amplitude: return &p->xe.chirp_amplitude;
    case vr_xe_chirp_f0: return &p->xe.chirp_f0;
    case vr_xe_chirp_rate: return &p->xe.chirp_rate;
    case vr_xe_chirp_t0: return &p->xe.chirp_t0;
    case vr_ke_chirp_amplitude: return &p->ke.chirp_amplitude;
    case vr_ke_chirp_f0: return &p->ke.chirp_f0;
    case vr_ke_chirp_rate: return &p->ke.chirp_rate;
    case vr_ke_chirp_t0: return &p->ke.chirp_t0;
    default: return NULL;
    }
}

void model_set_real(ModelData *m, unsigned vr, double value) {
    double *ptr = real_ptr(m, vr);
    if (ptr) *ptr = value;
    if (vr >= vr_xe_t && vr < vr_ke_t) m->xe_data.ready = 0;
    if (vr >= vr_ke_t && vr < vr_table_end) m->ke_data.ready = 0;
}

double model_get_real(const ModelData *m, unsigned vr) {
    const double *ptr = real_ptr((ModelData *)m, vr);
    return ptr ? *ptr : 0.0;
}

void model_set_integer(ModelData *m, unsigned vr, int value) {
    if (vr == vr_xe_n) m->p.xe.n = value, m->xe_data.ready = 0;
    if (vr == vr_ke_n) m->p.ke.n = value, m->ke_data.ready = 0;
    if (vr == vr_xe_sines_n) m->p.xe.sines_n = value;
    if (vr == vr_ke_sines_n) m->p.ke.sines_n = value;
}

int model_get_integer(const ModelData *m, unsigned vr) {
    switch (vr) {
    case vr_xe_n: return m->p.xe.n;
    case vr_ke_n: return m->p.ke.n;
    case vr_xe_sines_n: return m->p.xe.sines_n;
    case vr_ke_sines_n: return m->p.ke.sines_n;
    default: return 0;
    }
}

ModelStatus model_check_set_string(unsigned vr, const char *value, int parameters_writable,
                                   char *err, size_t errlen) {
    char buf[32];
    const char *name = model_var_name(vr, buf, sizeof(buf));
    if (model_check_vr(vr, TYPE_STRING, err, errlen)) return MODEL_ERROR;
    if (!parameters_writable)
        return fail(err, errlen,
                    "Variable %s can only be set after instantiation or in initialization mode.",
                    name);
    if (!value) return fail(err, errlen, "Variable %s: the value is NULL.", name);
    if (strlen(value) >= PROFILE_PATH_MAX)
        return fail(err, errlen, "Variable %s: the file name has %lu bytes, at most %d are taken.",
                    name, (unsigned long)strlen(value), PROFILE_PATH_MAX - 1);
    return MODEL_OK;
}

void model_set_string(ModelData *m, unsigned vr, const char *value) {
    Profile *pr = vr == vr_xe_table_file ? &m->p.xe : vr == vr_ke_table_file ? &m->p.ke : NULL;
    size_t len;
    if (!pr) return;
    len = strlen(value);
    if (len >= PROFILE_PATH_MAX) len = PROFILE_PATH_MAX - 1;
    memcpy(pr->table_file, value, len);
    pr->table_file[len] = '\0';
    if (vr == vr_xe_table_file) m->xe_data.ready = 0;
    else m->ke_data.ready = 0;
}

const char *model_get_string(const ModelData *m, unsigned vr) {
    if (vr == vr_xe_table_file) return m->p.xe.table_file;
    if (vr == vr_ke_table_file) return m->p.ke.table_file;
    return "";
}

void model_set_boolean(ModelData *m, unsigned vr, int value) {
    if (vr == vr_use_tip_start) m->p.use_tip_start = value != 0;
}

int model_get_boolean(const ModelData *m, unsigned vr) {
    return vr == vr_use_tip_start ? m->p.use_tip_start : 0;
}

/* ---------------------------------------------------------------- profiles */

/* The segment holding t, for t[0] <= t < t[n-1]: the largest i with t[i] <= t (so at a
   jump the right-hand row). The cursor makes this O(1) while the time moves forward;
   otherwise (a restored state, a big step) it is a binary search. */
static long find_segment(const Table *tab, long *cursor, double t) {
    const double *tt = tab->t;
    long i = *cursor, lo = 0, hi = tab->n - 1, k;
    if (i >= 0 && i < tab->n - 1 && tt[i] <= t) {
        for (k = 0; k < 8; k++, i++)
            if (t < tt[i + 1]) {
                *cursor = i;
                return i;
            }
    }
    while (hi - lo > 1) { /* tt[lo] <= t < tt[hi] */
        long mid = lo + (hi - lo) / 2;
        if (tt[mid] <= t) lo = mid;
        else hi = mid;
    }
    *cursor = lo;
    return lo;
}

/* Same arithmetic as fatcosim.scenario.profiles.Profile (ascending powers, as scipy's
   PPoly), so both agree to the last bit or close to it. */
static double table_value(const Table *tab, long *cursor, double t) {
    const long n = tab->n;
    const double *a;
    double s, s2;
    long i;
    if (n == 0) return 0.0;
    if (t < tab->t[0]) return tab->a[0];
    if (t >= tab->t[n - 1]) return tab->a[4 * (n - 1)];
    i = find_segment(tab, cursor, t);
    a = tab->a + 4 * i;
    s = t - tab->t[i];
    s2 = s * s;
    return a[0] + a[1] * s + a[2] * s2 + a[3] * (s2 * s);
}

static double profile_value(const Profile *p, ProfileData *d, double t) {
    double v = table_value(&d->tab, &d->cursor, t);
    int i, n = p->sines_n < PROFILE_MAX_SINES ? p->sines_n : PROFILE_MAX_SINES;
    v += p->offset;
    if (p->amplitude != 0.0) {
        double w = 2.0 * PI / p->period;
        v += p->amplitude * sin(w * (t - p->phase));
    }
    for (i = 0; i < n; i++)
        if (p->sine_amplitude[i] != 0.0) {
            double w = 2.0 * PI / p->sine_period[i];
            v += p->sine_amplitude[i] * sin(w * (t - p->sine_phase[i]));
        }
    if (p->chirp_amplitude != 0.0 && t >= p->chirp_t0) {
        double s = t - p->chirp_t0;
        v += p->chirp_amplitude * sin(2.0 * PI * (p->chirp_f0 * s + 0.5 * p->chirp_rate * s * s));
    }
    return v;
}

/* ---------------------------------------------------------------- tables */

static void table_free(Table *tab, const ModelMemory *mem) {
    if (tab->t) mem->release(tab->t);
    if (tab->a) mem->release(tab->a);
    tab->t = tab->a = NULL;
    tab->n = 0;
}

static ModelStatus table_alloc(Table *tab, long n, const ModelMemory *mem) {
    tab->n = n;
    tab->t = tab->a = NULL;
    if (n == 0) return MODEL_OK;
    tab->t = (double *)mem->allocate((size_t)n, sizeof(double));
    tab->a = (double *)mem->allocate((size_t)n * 4, sizeof(double));
    if (!tab->t || !tab->a) {
        table_free(tab, mem);
        return MODEL_ERROR;
    }
    return MODEL_OK;
}

/* Linear segments between the rows (t[i], a[4i]); zero-length ones (jumps) get slope 0. */
static void table_linear(Table *tab) {
    long i;
    for (i = 0; i < tab->n; i++) {
        double *a = tab->a + 4 * i;
        a[1] = a[2] = a[3] = 0.0;
        if (i + 1 < tab->n && tab->t[i + 1] > tab->t[i])
            a[1] = (a[4] - a[0]) / (tab->t[i + 1] - tab->t[i]);
    }
}

/* Finite, times never decreasing, at most two rows at one time; rows counted from 1. */
static ModelStatus check_table(const Table *tab, const char *what, char *err, size_t errlen) {
    long i;
    int k;
    for (i = 0; i < tab->n; i++) {
        const double *a = tab->a + 4 * i, t = tab->t[i];
        if (!isfinite(t))
            return fail(err, errlen, "%s: row %ld: the time %g is not finite.", what, i + 1, t);
        for (k = 0; k < 4; k++)
            if (!isfinite(a[k]))
                return fail(err, errlen, "%s: row %ld: coefficient a%d = %g is not finite.", what,
                            i + 1, k, a[k]);
        if (i > 0 && t < tab->t[i - 1])
            return fail(err, errlen,
                        "%s: row %ld: the time %.17g is before the previous row's %.17g (times"
                        " must not decrease).", what, i + 1, t, tab->t[i - 1]);
        if (i > 1 && t == tab->t[i - 1] && t == tab->t[i - 2])
            return fail(err, errlen,
                        "%s: rows %ld..%ld all have the time %.17g (two rows at one time make a"
                        " jump; three are ambiguous).", what, i - 1, i + 1, t);
    }
    return MODEL_OK;
}

/* The table's lowest value over all t (row values and the cubics' interior minima). */
/* A bound on |table(t)| over all t: per segment |a0| + |a1| h + |a2| h^2 + |a3| h^3 (h its
   length), |a0| for the last row (held). Not finite if the table can overflow. */
static double table_bound(const Table *tab) {
    double hi = 0.0;
    long i;
    for (i = 0; i < tab->n; i++) {
        const double *a = tab->a + 4 * i;
        double h = i + 1 < tab->n ? tab->t[i + 1] - tab->t[i] : 0.0, v = fabs(a[0]);
        if (h > 0.0) v += h * (fabs(a[1]) + h * (fabs(a[2]) + h * fabs(a[3])));
        if (!(v <= hi)) hi = v; /* NaN propagates */
    }
    return hi;
}

static double table_min(const Table *tab, double *at) {
    double lo = 0.0;
    long i;
    *at = 0.0;
    for (i = 0; i < tab->n; i++) {
        const double *a = tab->a + 4 * i;
        double cand[4], h;
        int nc = 1, k;
        cand[0] = 0.0;
        if (i + 1 < tab->n && (h = tab->t[i + 1] - tab->t[i]) > 0.0) {
            /* interior extrema: roots of a1 + 2 a2 s + 3 a3 s^2 in (0, h), and the end */
            double A = 3.0 * a[3], B = 2.0 * a[2], C = a[1];
            cand[nc++] = h;
            if (A != 0.0) {
                double disc = B * B - 4.0 * A * C;
                if (disc >= 0.0) {
                    cand[nc++] = (-B + sqrt(disc)) / (2.0 * A);
                    cand[nc++] = (-B - sqrt(disc)) / (2.0 * A);
                }
            } else if (B != 0.0) {
                cand[nc++] = -C / B;
            }
            for (k = 0; k < nc; k++)
                if (!(cand[k] >= 0.0 && cand[k] <= h)) cand[k] = 0.0;
        }
        for (k = 0; k < nc; k++) {
            double s = cand[k], v = a[0] + a[1] * s + a[2] * s * s + a[3] * s * s * s;
            if ((i == 0 && k == 0) || v < lo) {
                lo = v;
                *at = tab->t[i] + s;
            }
        }
    }
    return lo;
}

/* Splits a line into numbers at commas, semicolons and white space. Returns the number of
   fields (values[] holds the first max), *numeric = 0 if one is not a number. */
static int parse_fields(char *line, double *values, int max, int *numeric) {
    static const char *const seps = ",; \t\r\n";
    char *p = line, *end;
    int n = 0;
    *numeric = 1;
    for (;;) {
        p += strspn(p, seps);
        if (!*p) break;
        {
            double v = strtod(p, &end);
            if (end == p || (*end && !strchr(seps, *end))) {
                *numeric = 0;
                end = p + strcspn(p, seps);
            }
            if (n < max) values[n] = v;
        }
        n++;
        p = end;
    }
    return n;
}

static int blank_or_comment(const char *line) {
    line += strspn(line, " \t\r\n");
    return !*line || *line == '#';
}

#define LINE_MAX_CHARS 1024

/* Reads a table file: 2 columns (t, v: linear) or 5 (t, a0, a1, a2, a3: the segment's
   cubic); '#' comments, blank lines and a first header line are skipped. */
static ModelStatus load_table_file(Table *out, const char *path, const char *nm,
                                   const ModelMemory *mem, char *err, size_t errlen) {
    char line[LINE_MAX_CHARS];
    double vals[5];
    long lines = 0, lineno = 0, n = 0;
    int cols = 0, first = 1;
    FILE *f = fopen(path, "r");
    if (!f) return fail(err, errlen, "%s_table_file: cannot open %s.", nm, path);
    while (fgets(line, sizeof(line), f)) {
        lineno++;
        if (!strchr(line, '\n') && !feof(f)) {
            fclose(f);
            return fail(err, errlen, "%s_table_file: row %ld of %s: longer than %d characters.",
                        nm, lineno, path, LINE_MAX_CHARS - 2);
        }
        if (!blank_or_comment(line)) lines++;
        if (lines > PROFILE_MAX_FILE_ROWS) {
            fclose(f);
            return fail(err, errlen, "%s_table_file: %s has more than %ld rows.", nm, path,
                        PROFILE_MAX_FILE_ROWS);
        }
    }
    if (ferror(f) || table_alloc(out, lines, mem)) {
        int read_error = ferror(f);
        fclose(f);
        return fail(err, errlen, "%s_table_file: %s.", nm,
                    read_error ? "read error" : "out of memory for the table");
    }
    rewind(f);
    lineno = 0;
    while (fgets(line, sizeof(line), f)) {
        int numeric, k, nf;
        lineno++;
        if (blank_or_comment(line)) continue;
        nf = parse_fields(line, vals, 5, &numeric);
        if (first && !numeric) { /* a header */
            first = 0;
            continue;
        }
        first = 0;
        if (!numeric || !(nf == 2 || nf == 5) || (cols && nf != cols)) {
            fclose(f);
            table_free(out, mem);
            if (!numeric)
                return fail(err, errlen, "%s_table_file: row %ld of %s: not a number.", nm,
                            lineno, path);
            return fail(err, errlen,
                        "%s_table_file: row %ld of %s: expected %s, got %d field%s.", nm, lineno,
                        path, cols == 2 ? "2 numbers (t, v)" : cols == 5
                            ? "5 numbers (t, a0, a1, a2, a3)"
                            : "2 numbers (t, v) or 5 (t, a0, a1, a2, a3)",
                        nf, nf == 1 ? "" : "s");
        }
        cols = nf;
        for (k = 0; k < nf; k++)
            if (!isfinite(vals[k])) {
                fclose(f);
                table_free(out, mem);
                return fail(err, errlen, "%s_table_file: row %ld of %s: %g is not finite.", nm,
                            lineno, path, vals[k]);
            }
        if (n > 0 && (vals[0] < out->t[n - 1] ||
                      (n > 1 && vals[0] == out->t[n - 1] && vals[0] == out->t[n - 2]))) {
            int decreasing = vals[0] < out->t[n - 1];
            fclose(f);
            table_free(out, mem);
            return fail(err, errlen,
                        decreasing
                            ? "%s_table_file: row %ld of %s: the time %.17g is before the"
                              " previous row's (times must not decrease)."
                            : "%s_table_file: row %ld of %s: a third row at the time %.17g (two"
                              " rows at one time make a jump; three are ambiguous).",
                        nm, lineno, path, vals[0]);
        }
        out->t[n] = vals[0];
        out->a[4 * n] = vals[1];
        if (nf == 5) memcpy(out->a + 4 * n + 1, vals + 2, 3 * sizeof(double));
        n++;
    }
    fclose(f);
    if (n == 0) {
        table_free(out, mem);
        return fail(err, errlen, "%s_table_file: %s has no data rows.", nm, path);
    }
    out->n = n; /* the header, if any, was counted in lines */
    if (cols == 2) table_linear(out);
    return MODEL_OK;
}

/* The scalar rows' own checks (also done on a restored state). */
static ModelStatus check_inline_rows(const Profile *p, const char *nm, char *err, size_t errlen) {
    int i;
    if (p->n < 0 || p->n > PROFILE_MAX_ROWS)
        return fail(err, errlen, "%s_n = %d must be in 0..%d.", nm, p->n, PROFILE_MAX_ROWS);
    for (i = 1; i < p->n; i++) {
        if (p->t[i] < p->t[i - 1])
            return fail(err, errlen,
                        "%s_t[%d] = %g must not be less than %s_t[%d] = %g"
                        " (table times must not decrease).",
                        nm, i + 1, p->t[i], nm, i, p->t[i - 1]);
        if (i > 1 && p->t[i] == p->t[i - 1] && p->t[i] == p->t[i - 2])
            return fail(err, errlen,
                        "%s_t[%d..%d] all equal %g (two rows at one time make a jump; three are"
                        " ambiguous).", nm, i - 1, i + 1, p->t[i]);
    }
    if (p->table_file[0] && p->n != 0)
        return fail(err, errlen,
                    "%s_n = %d and %s_table_file are both given; the table is one or the other"
                    " (set %s_n = 0 to use the file).", nm, p->n, nm, nm);
    return MODEL_OK;
}

static ModelStatus prepare_profile(Profile *p, ProfileData *d, const char *nm,
                                   const ModelMemory *mem, char *err, size_t errlen) {
    Table tab = {0, NULL, NULL};
    int i;
    if (d->ready) return MODEL_OK;
    if (check_inline_rows(p, nm, err, errlen)) return MODEL_ERROR;
    if (p->table_file[0]) {
        if (load_table_file(&tab, p->table_file, nm, mem, err, errlen)) return MODEL_ERROR;
    } else {
        if (table_alloc(&tab, p->n, mem))
            return fail(err, errlen, "%s: out of memory for the table.", nm);
        for (i = 0; i < p->n; i++) {
            tab.t[i] = p->t[i];
            tab.a[4 * i] = p->v[i];
        }
        table_linear(&tab);
    }
    table_free(&d->tab, mem);
    d->tab = tab;
    d->cursor = 0;
    d->ready = 1;
    return MODEL_OK;
}

ModelStatus model_prepare(ModelData *m, const ModelMemory *mem, char *err, size_t errlen) {
    if (prepare_profile(&m->p.xe, &m->xe_data, "xe", mem, err, errlen)) return MODEL_ERROR;
    return prepare_profile(&m->p.ke, &m->ke_data, "ke", mem, err, errlen);
}

void model_release(ModelData *m, const ModelMemory *mem) {
    table_free(&m->xe_data.tab, mem);
    table_free(&m->ke_data.tab, mem);
    m->xe_data.ready = m->ke_data.ready = 0;
    m->xe_data.cursor = m->ke_data.cursor = 0;
}

static ModelStatus check_profile(const Profile *p, const ProfileData *d, const char *nm,
                                 int nonnegative, char *err, size_t errlen) {
    int i;
    double lowest, waves, at = 0.0, tmin;
    char what[32];
    if (check_inline_rows(p, nm, err, errlen)) return MODEL_ERROR;
    if (p->sines_n < 0 || p->sines_n > PROFILE_MAX_SINES)
        return fail(err, errlen, "%s_sines_n = %d must be in 0..%d.", nm, p->sines_n,
                    PROFILE_MAX_SINES);
    if (!(p->period > 0.0))
        return fail(err, errlen, "%s_period = %g must be > 0.", nm, p->period);
    if (!isfinite(2.0 * PI / p->period)) /* sin(inf) is NaN: the wall would vanish */
        return fail(err, errlen, "%s_period = %g is too small (2 pi / %s_period is not finite).",
                    nm, p->period, nm);
    for (i = 0; i < p->sines_n; i++) {
        if (!(p->sine_period[i] > 0.0))
            return fail(err, errlen, "%s_sine_period[%d] = %g must be > 0.", nm, i + 1,
                        p->sine_period[i]);
        if (!isfinite(2.0 * PI / p->sine_period[i]))
            return fail(err, errlen, "%s_sine_period[%d] = %g is too small (2 pi / period is not"
                        " finite).", nm, i + 1, p->sine_period[i]);
    }
    if (!isfinite(2.0 * PI * (fabs(p->chirp_f0) + fabs(p->chirp_rate))))
        return fail(err, errlen, "%s_chirp_f0 = %g and %s_chirp_rate = %g are too large (2 pi"
                    " (|f0| + |rate|) is not finite).", nm, p->chirp_f0, nm, p->chirp_rate);
    if (!d->ready)
        return fail(err, errlen, "The %s table has not been built from its parameters.", nm);
    snprintf(what, sizeof(what), "The %s table", nm);
    if (check_table(&d->tab, what, err, errlen)) return MODEL_ERROR;
    waves = fabs(p->amplitude) + fabs(p->chirp_amplitude);
    for (i = 0; i < p->sines_n; i++) waves += fabs(p->sine_amplitude[i]);
    if (!isfinite(table_bound(&d->tab) + fabs(p->offset) + waves))
        return fail(err, errlen, "The %s profile can overflow: its table (|value| <= %g), %s_offset"
                    " = %g and the amplitudes of its sinusoids and chirp (%g in all) do not sum to"
                    " a finite number.", nm, table_bound(&d->tab), nm, p->offset, waves);
    if (!nonnegative) return MODEL_OK;
    /* Conservative: the table's minimum and the waves' troughs need not coincide. */
    tmin = d->tab.n > 0 ? table_min(&d->tab, &at) : 0.0;
    lowest = tmin + p->offset - waves;
    if (lowest < 0.0) {
        int only_classic = p->sines_n == 0 && p->chirp_amplitude == 0.0;
        if (d->tab.n > 0 && !p->table_file[0] && only_classic) {
            int imin = 0;
            for (i = 1; i < p->n; i++)
                if (p->v[i] < p->v[imin]) imin = i;
            return fail(err, errlen,
                        "The %s profile can become negative: min(%s_v[1..%d]) = %s_v[%d] = %g,"
                        " plus %s_offset = %g, minus |%s_amplitude| = %g, gives %g < 0.",
                        nm, nm, p->n, nm, imin + 1, p->v[imin], nm, p->offset, nm,
                        fabs(p->amplitude), lowest);
        }
        if (d->tab.n == 0 && only_classic)
            return fail(err, errlen,
                        "The %s profile can become negative: %s_offset = %g minus"
                        " |%s_amplitude| = %g gives %g < 0.",
                        nm, nm, p->offset, nm, fabs(p->amplitude), lowest);
        return fail(err, errlen,
                    "The %s profile can become negative: the table's minimum %g (at t = %g),"
                    " plus %s_offset = %g, minus the amplitudes of its sinusoids and chirp"
                    " (%g in all), gives %g < 0.",
                    nm, tmin, at, nm, p->offset, waves, lowest);
    }
    return MODEL_OK;
}

/* ---------------------------------------------------------------- checks, start */

static ModelStatus check_nonnegative(const char *name, double value, char *err, size_t errlen) {
    if (value < 0.0) return fail(err, errlen, "%s = %g must be >= 0.", name, value);
    return MODEL_OK;
}

ModelStatus model_check_parameters(const ModelData *m, char *err, size_t errlen) {
    const Parameters *p = &m->p;
    const char *names[] = {"m1", "m2", "lc1", "lc2", "I1", "I2", "b1", "b2", "Jm1", "Jm2", "d_e"};
    const double values[] = {p->m1, p->m2, p->lc1, p->lc2, p->I1, p->I2,
                             p->b1, p->b2, p->Jm1, p->Jm2, p->d_e};
    double a, b, d, c;
    size_t i;
    /* the min the model descriptions declare: a 1 ms step is at most 1e9 substeps */
    if (!(p->h_int >= 1e-12)) return fail(err, errlen, "h_int = %g must be >= 1e-12.", p->h_int);
    if (!(p->l1 > 0.0)) return fail(err, errlen, "l1 = %g must be > 0.", p->l1);
    if (!(p->l2 > 0.0)) return fail(err, errlen, "l2 = %g must be > 0.", p->l2);
    for (i = 0; i < sizeof(values) / sizeof(values[0]); i++)
        if (check_nonnegative(names[i], values[i], err, errlen)) return MODEL_ERROR;
    /* det M is concave in cos q2, so checking cos q2 = +-1 covers every posture */
    a = p->I1 + p->I2 + p->m1 * p->lc1 * p->lc1 + p->m2 * (p->l1 * p->l1 + p->lc2 * p->lc2);
    b = p->m2 * p->l1 * p->lc2;
    d = p->I2 + p->m2 * p->lc2 * p->lc2;
    for (c = -1.0; c <= 1.0; c += 2.0)
        if (!((a + 2 * b * c + p->Jm1) * (d + p->Jm2) - (d + b * c) * (d + b * c) > 0.0 &&
              d + p->Jm2 > 0.0))
            return fail(err, errlen,
                        "The mass matrix is singular for these masses and inertias"
                        " (m1, m2, I1, I2, Jm1, Jm2).");
    if (check_profile(&p->xe, &m->xe_data, "xe", 0, err, errlen)) return MODEL_ERROR;
    return check_profile(&p->ke, &m->ke_data, "ke", 1, err, errlen);
}

ModelStatus model_start(ModelData *m, char *err, size_t errlen) {
    const Parameters *p = &m->p;
    double q1 = p->q1_0, q2 = p->q2_0;
    if (p->use_tip_start) {
        double r2 = p->x0 * p->x0 + p->y0 * p->y0;
        double c2 = (r2 - p->l1 * p->l1 - p->l2 * p->l2) / (2.0 * p->l1 * p->l2);
        if (!(fabs(c2) <= 1.0 + 1e-12))
            return fail(err, errlen,
                        "The initial tip (x0, y0) = (%g, %g) m is out of reach: its distance"
                        " %g m from the base is outside [|l1 - l2|, l1 + l2] = [%g, %g] m.",
                        p->x0, p->y0, sqrt(r2), fabs(p->l1 - p->l2), p->l1 + p->l2);
        if (c2 > 1.0) c2 = 1.0;
        if (c2 < -1.0) c2 = -1.0;
        q2 = -acos(c2); /* flexed branch */
        q1 = atan2(p->y0, p->x0) - atan2(p->l2 * sin(q2), p->l1 + p->l2 * cos(q2));
    }
    m->s[0] = q1;
    m->s[1] = q2;
    m->s[2] = 0.0;
    m->s[3] = 0.0;
    model_outputs(m);
    return MODEL_OK;
}

/* ---------------------------------------------------------------- dynamics */

/* f_e = k_e(t) (x - x_e(t)) + d_e vx while penetrating, clamped >= 0 (never pulls) */
static double contact_force(ModelData *m, double t, double x, double vx,
                            double *xe_out, double *ke_out) {
    const Parameters *p = &m->p;
    double xe = profile_value(&p->xe, &m->xe_data, t), ke = profile_value(&p->ke, &m->ke_data, t);
    double f = 0.0;
    if (x > xe) {
        f = ke * (x - xe) + p->d_e * vx;
        if (f < 0.0) f = 0.0;
    }
    if (xe_out) *xe_out = xe;
    if (ke_out) *ke_out = ke;
    return f;
}

/* M(q) qdd + C(q, qd) qd + G(q) = tau - b .* qd - J(q)^T [f_e, 0]^T,  s = (q1, q2, dq1, dq2) */
static void derivatives(ModelData *m, double t, const double s[4], double ds[4]) {
    const Parameters *p = &m->p;
    const double dq1 = s[2], dq2 = s[3];
    const double c1 = cos(s[0]), s1 = sin(s[0]), c2 = cos(s[1]), s2 = sin(s[1]);
    const double c12 = cos(s[0] + s[1]), s12 = sin(s[0] + s[1]);

    const double a = p->I1 + p->I2 + p->m1 * p->lc1 * p->lc1 + p->m2 * (p->l1 * p->l1 + p->lc2 * p->lc2);
    const double b = p->m2 * p->l1 * p->lc2;
    const double d = p->I2 + p->m2 * p->lc2 * p->lc2;
    const double M11 = a + 2.0 * b * c2 + p->Jm1, M12 = d + b * c2, M22 = d + p->Jm2;

    const double h = -b * s2;
    const double C1 = h * dq2 * dq1 + h * (dq1 + dq2) * dq2, C2 = -h * dq1 * dq1;
    const double G2 = p->m2 * p->lc2 * p->g * c12;
    const double G1 = (p->m1 * p->lc1 + p->m2 * p->l1) * p->g * c1 + G2;

    /* first row of J: dx/dq */
    const double Jx1 = -p->l1 * s1 - p->l2 * s12, Jx2 = -p->l2 * s12;
    const double x = p->l1 * c1 + p->l2 * c12, vx = Jx1 * dq1 + Jx2 * dq2;
    const double f = contact_force(m, t, x, vx, NULL, NULL);

    const double r1 = m->tau[0] - p->b1 * dq1 - C1 - G1 - Jx1 * f;
    const double r2 = m->tau[1] - p->b2 * dq2 - C2 - G2 - Jx2 * f;
    const double det = M11 * M22 - M12 * M12;

    ds[0] = dq1;
    ds[1] = dq2;
    ds[2] = (M22 * r1 - M12 * r2) / det;
    ds[3] = (M11 * r2 - M12 * r1) / det;
}

static void rk4_step(ModelData *m, double t, double h, double s[4]) {
    double k1[4], k2[4], k3[4], k4[4], tmp[4];
    int i;
    derivatives(m, t, s, k1);
    for (i = 0; i < 4; i++) tmp[i] = s[i] + 0.5 * h * k1[i];
    derivatives(m, t + 0.5 * h, tmp, k2);
    for (i = 0; i < 4; i++) tmp[i] = s[i] + 0.5 * h * k2[i];
    derivatives(m, t + 0.5 * h, tmp, k3);
    for (i = 0; i < 4; i++) tmp[i] = s[i] + h * k3[i];
    derivatives(m, t + h, tmp, k4);
    for (i = 0; i < 4; i++) s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

ModelStatus model_advance(ModelData *m, double h, char *err, size_t errlen) {
    const double hi = m->p.h_int, t0 = m->time;
    /* n substeps: n - 1 of h_int, the last one takes what is left of h (a
       shorter remainder, or h_int give or take rounding) */
    long n, k;
    double s[4];
    int i;
    if (!(h / hi <= 1e9))
        return fail(err, errlen, "A step of %g s would take more than 1e9 substeps of h_int = %g s.",
                    h, hi);
    n = (long)floor(h / hi + 1e-9);
    if (h - n * hi > 1e-12 * h) n++;
    memcpy(s, m->s, sizeof(s));
    for (k = 0; k < n - 1; k++) rk4_step(m, t0 + k * hi, hi, s);
    rk4_step(m, t0 + (n - 1) * hi, h - (n - 1) * hi, s);
    for (i = 0; i < 4; i++)
        if (!isfinite(s[i]))
            return fail(err, errlen,
                        "The state became non-finite in the step from t = %.17g by %g s"
                        " (tau1 = %g, tau2 = %g); the step was rejected.",
                        t0, h, m->tau[0], m->tau[1]);
    {
        const double t1 = t0 + h;
        const double xe = profile_value(&m->p.xe, &m->xe_data, t1);
        const double ke = profile_value(&m->p.ke, &m->ke_data, t1);
        if (!isfinite(xe) || !isfinite(ke))
            return fail(err, errlen, "The wall's profiles are not finite at t = %.17g (x_e = %g,"
                        " k_e = %g); the step was rejected.", t1, xe, ke);
    }
    memcpy(m->s, s, sizeof(s));
    return MODEL_OK;
}

void model_outputs(ModelData *m) {
    const Parameters *p = &m->p;
    const double dq1 = m->s[2], dq2 = m->s[3];
    const double c1 = cos(m->s[0]), s1 = sin(m->s[0]);
    const double c12 = cos(m->s[0] + m->s[1]), s12 = sin(m->s[0] + m->s[1]);
    m->out_x = p->l1 * c1 + p->l2 * c12;
    m->out_y = p->l1 * s1 + p->l2 * s12;
    m->out_vx = (-p->l1 * s1 - p->l2 * s12) * dq1 - p->l2 * s12 * dq2;
    m->out_vy = (p->l1 * c1 + p->l2 * c12) * dq1 + p->l2 * c12 * dq2;
    m->out_f_e = contact_force(m, m->time, m->out_x, m->out_vx, &m->out_x_e, &m->out_k_e);
    m->in_contact = m->out_f_e > 0.0;
}

/* ---------------------------------------------------------------- Model Exchange access */

void model_derivatives(ModelData *m, double ds[4]) { derivatives(m, m->time, m->s, ds); }

/* > 0 exactly when the finger presses on the wall (f_e > 0): the smaller of the
   penetration x - x_e [m] and the unclamped force k_e (x - x_e) + d_e vx [N].
   It is continuous where the profiles are, and f_e has its kinks where it crosses zero. */
double model_contact_indicator(ModelData *m) {
    const Parameters *p = &m->p;
    const double c1 = cos(m->s[0]), s1 = sin(m->s[0]);
    const double c12 = cos(m->s[0] + m->s[1]), s12 = sin(m->s[0] + m->s[1]);
    const double x = p->l1 * c1 + p->l2 * c12;
    const double vx = (-p->l1 * s1 - p->l2 * s12) * m->s[2] - p->l2 * s12 * m->s[3];
    const double pen = x - profile_value(&p->xe, &m->xe_data, m->time);
    const double f = profile_value(&p->ke, &m->ke_data, m->time) * pen + p->d_e * vx;
    return pen < f ? pen : f;
}

/* The first row time of a table after t (HUGE_VAL if none): a binary search. */
static double next_row(const Table *tab, double t) {
    long lo = 0, hi = tab->n; /* the first i with tab->t[i] > t is in [lo, hi] */
    if (tab->n <= 0 || !tab->t) return HUGE_VAL;
    while (lo < hi) {
        long mid = lo + (hi - lo) / 2;
        if (tab->t[mid] > t) hi = mid;
        else lo = mid + 1;
    }
    return lo < tab->n ? tab->t[lo] : HUGE_VAL;
}

/* A profile's value or slope is not smooth at every table row (a kink, or a jump where two
   rows share a time) and where its chirp starts: the first such time after t, HUGE_VAL if
   none. */
static double next_profile_event(const Profile *p, const ProfileData *d, double t) {
    double next = next_row(&d->tab, t);
    if (p->chirp_amplitude != 0.0 && p->chirp_t0 > t && p->chirp_t0 < next) next = p->chirp_t0;
    return next;
}

double model_next_time_event(const ModelData *m, double t) {
    double xe = next_profile_event(&m->p.xe, &m->xe_data, t);
    double ke = next_profile_event(&m->p.ke, &m->ke_data, t);
    return xe < ke ? xe : ke;
}

/* ---------------------------------------------------------------- FMU states */

size_t model_table_doubles(long xe_n, long ke_n) { return 5 * (size_t)(xe_n + ke_n); }

static double *save_table(const Table *tab, double *out) {
    if (tab->n > 0) {
        memcpy(out, tab->t, (size_t)tab->n * sizeof(double));
        memcpy(out + tab->n, tab->a, (size_t)tab->n * 4 * sizeof(double));
    }
    return out + 5 * tab->n;
}

void model_save_tables(const ModelData *m, double *out) {
    save_table(&m->ke_data.tab, save_table(&m->xe_data.tab, out));
}


/* A saved profile's own fields (memory safety first: counts, the string's NUL). */
static ModelStatus check_saved_profile(const Profile *p, const ProfileData *d, const char *nm,
                                       char *err, size_t errlen) {
    char what[48];
    long i;
    if (!memchr(p->table_file, '\0', sizeof(p->table_file)))
        return fail(err, errlen, "%s_table_file is not a terminated string.", nm);
    if (p->n < 0 || p->n > PROFILE_MAX_ROWS)
        return fail(err, errlen, "%s_n = %d must be in 0..%d.", nm, p->n, PROFILE_MAX_ROWS);
    if (p->sines_n < 0 || p->sines_n > PROFILE_MAX_SINES)
        return fail(err, errlen, "%s_sines_n = %d must be in 0..%d.", nm, p->sines_n,
                    PROFILE_MAX_SINES);
    if (d->ready != 0 && d->ready != 1)
        return fail(err, errlen, "The %s table's ready flag is %d.", nm, d->ready);
    if (d->tab.n < 0 || d->tab.n > PROFILE_MAX_FILE_ROWS)
        return fail(err, errlen, "The %s table has %ld rows, not 0..%ld.", nm, d->tab.n,
                    PROFILE_MAX_FILE_ROWS);
    if (d->cursor < 0 || d->cursor > (d->tab.n > 0 ? d->tab.n - 1 : 0))
        return fail(err, errlen, "The %s table's cursor %ld is outside its %ld rows.", nm,
                    d->cursor, d->tab.n);
    snprintf(what, sizeof(what), "The %s table", nm);
    if (check_table(&d->tab, what, err, errlen)) return MODEL_ERROR;
    if (d->ready && !p->table_file[0]) { /* built from the scalar rows: must be those rows */
        if (d->tab.n != p->n)
            return fail(err, errlen, "The %s table has %ld rows but %s_n = %d.", nm, d->tab.n,
                        nm, p->n);
        for (i = 0; i < d->tab.n; i++)
            if (d->tab.t[i] != p->t[i] || d->tab.a[4 * i] != p->v[i])
                return fail(err, errlen, "The %s table's row %ld is not (%s_t[%ld], %s_v[%ld]).",
                            nm, i + 1, nm, i + 1, nm, i + 1);
    }
    return MODEL_OK;
}

ModelStatus model_check_saved(const ModelData *saved, const double *tables, size_t n_doubles,
                              int initialized, char *err, size_t errlen) {
    ModelData view;
    const Parameters *p = &saved->p;
    unsigned vr;
    char name[48];
    long nx = saved->xe_data.tab.n, nk = saved->ke_data.tab.n;
    if (nx < 0 || nx > PROFILE_MAX_FILE_ROWS || nk < 0 || nk > PROFILE_MAX_FILE_ROWS)
        return fail(err, errlen, "The table sizes %ld and %ld are not in 0..%ld.", nx, nk,
                    PROFILE_MAX_FILE_ROWS);
    if (n_doubles != model_table_doubles(nx, nk))
        return fail(err, errlen, "The tables of %ld and %ld rows need %lu doubles, the state has"
                    " %lu.", nx, nk, (unsigned long)model_table_doubles(nx, nk),
                    (unsigned long)n_doubles);
    memcpy(&view, saved, sizeof(view));
    view.xe_data.tab.t = (double *)tables;
    view.xe_data.tab.a = (double *)tables + nx;
    view.ke_data.tab.t = (double *)tables + 5 * nx;
    view.ke_data.tab.a = (double *)tables + 5 * nx + nk;
    if (nx == 0) view.xe_data.tab.t = view.xe_data.tab.a = NULL;
    if (nk == 0) view.ke_data.tab.t = view.ke_data.tab.a = NULL;
    /* every Real variable (inputs, outputs and states, parameters, the unused rows too) by its
       name, and the clock */
    for (vr = 0; vr < vr_sine_end; vr++) {
        const double *x = real_ptr(&view, vr);
        if (x && !isfinite(*x))
            return fail(err, errlen, "%s = %g is not finite.", model_var_name(vr, name, sizeof(name)),
                        *x);
    }
    if (!isfinite(saved->time))
        return fail(err, errlen, "time = %g is not finite.", saved->time);
    if ((p->use_tip_start != 0 && p->use_tip_start != 1) ||
        (saved->in_contact != 0 && saved->in_contact != 1))
        return fail(err, errlen, "A Boolean field is neither 0 nor 1.");
    if (check_saved_profile(&view.p.xe, &view.xe_data, "xe", err, errlen) ||
        check_saved_profile(&view.p.ke, &view.ke_data, "ke", err, errlen))
        return MODEL_ERROR;
    if (initialized) return model_check_parameters(&view, err, errlen);
    return MODEL_OK;
}

static ModelStatus copy_table(Table *dst, long n, const double *src, const ModelMemory *mem) {
    if (table_alloc(dst, n, mem)) return MODEL_ERROR;
    if (n > 0) {
        memcpy(dst->t, src, (size_t)n * sizeof(double));
        memcpy(dst->a, src + n, (size_t)n * 4 * sizeof(double));
    }
    return MODEL_OK;
}

ModelStatus model_restore(ModelData *m, const ModelData *saved, const double *tables,
                          const ModelMemory *mem, char *err, size_t errlen) {
    Table xe, ke;
    long nx = saved->xe_data.tab.n, nk = saved->ke_data.tab.n;
    if (copy_table(&xe, nx, tables, mem)) return fail(err, errlen, "Out of memory.");
    if (copy_table(&ke, nk, tables + 5 * nx, mem)) {
        table_free(&xe, mem);
        return fail(err, errlen, "Out of memory.");
    }
    model_release(m, mem);
    memcpy(m, saved, sizeof(*m));
    m->xe_data.tab = xe;
    m->ke_data.tab = ke;
    return MODEL_OK;
}
