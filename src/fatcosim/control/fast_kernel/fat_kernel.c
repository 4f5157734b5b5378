/* The FAT controller's control sample in C (see fat_kernel.h).

   Every expression follows the reference Python (the modules of fatcosim/control)
   operation by operation, left to right, so that the results agree to
   rounding; built with -ffp-contract=off so that no multiply-add is fused.
   What still differs by an ulp at times: the dot products (numpy hands them
   to BLAS, which sums in its own order) and hypot (CPython has its own). */

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "fat_kernel.h"

#ifndef FAT_EXPORT /* the controller FMU builds it with -DFAT_EXPORT= : hidden */
#define FAT_EXPORT __attribute__((visibility("default")))
#endif

/* profiles.Profile._segment: value, slope and curvature of the table at t (right-continuous
   at jumps), with a cursor so that a forward-moving t costs O(1); bisect_right otherwise. */
static void table_segment(FatProfile *p, double t, double out[3]) {
    const double *tt = p->times;
    int32_t n = p->n;
    if (n <= 0) {
        out[0] = 0.0;
        out[1] = 0.0;
        out[2] = 0.0;
        return;
    }
    if (t >= p->t_last) {
        out[0] = p->v_last;
        out[1] = 0.0;
        out[2] = 0.0;
        return;
    }
    if (t < p->t_first) {
        out[0] = p->v_first;
        out[1] = 0.0;
        out[2] = 0.0;
        return;
    }
    /* j: bisect_right(times, t), the first row with tt[j] > t; 1 <= j <= n - 1 here.
       tt[j - 1] <= t < tt[j] identifies it, jumps (equal times) included. */
    int32_t j = p->cursor;
    if (!(j >= 1 && j < n && tt[j - 1] <= t && t < tt[j])) {
        if (j >= 1 && j + 1 < n && tt[j] <= t && t < tt[j + 1]) {
            j += 1;
        } else {
            int32_t lo = 0, hi = n;
            while (lo < hi) {
                int32_t mid = lo + (hi - lo) / 2;
                if (t < tt[mid]) {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            j = lo;
            if (j < 1) j = 1;            /* not reached for finite t; keeps NaN in bounds */
            if (j > n - 1) j = n - 1;
        }
        p->cursor = j;
    }
    int32_t i = j - 1;                   /* the right-hand row at t */
    const double *c = p->coef + 4 * (size_t)i;
    double s = t - tt[i];
    double a0 = c[0], a1 = c[1];
    if (!p->cubic) {
        out[0] = a0 + a1 * s;
        out[1] = a1;
        out[2] = 0.0;
        return;
    }
    double a2 = c[2], a3 = c[3];
    double s2 = s * s;
    out[0] = a0 + a1 * s + a2 * s2 + a3 * (s2 * s);
    out[1] = a1 + 2.0 * a2 * s + 3.0 * a3 * s2;
    out[2] = 2.0 * a2 + 6.0 * a3 * s;
}

/* profiles.Profile.eval and profiles.Quintic.eval */
static void profile_eval(FatProfile *p, const double *given, double t, double out[3]) {
    if (p->kind == FAT_PROFILE_TABLE) {
        double r[3];
        table_segment(p, t, r);
        double v = r[0], dv = r[1], d2v = r[2];
        v += p->offset;
        if (p->n_waves > 0 && t >= p->start) {
            for (int32_t k = 0; k < p->n_waves; k++) {
                const double *wv = p->waves + 5 * (size_t)k;
                double arg = wv[1] * (t - wv[4]);
                double s = sin(arg);
                v += wv[0] * s;
                dv += wv[2] * cos(arg);
                d2v -= wv[3] * s;
            }
        }
        if (p->has_chirp && t >= p->chirp[3]) {
            double amp = p->chirp[0], f0 = p->chirp[1], rate = p->chirp[2], t0 = p->chirp[3];
            double s = t - t0;
            double two_pi = 2.0 * 3.141592653589793;
            double phi = two_pi * (f0 * s + 0.5 * rate * s * s);
            double dphi = two_pi * (f0 + rate * s);
            double sn = sin(phi), cs = cos(phi);
            v += amp * sn;
            dv += amp * cs * dphi;
            d2v += amp * (cs * two_pi * rate - sn * dphi * dphi);
        }
        out[0] = v;
        out[1] = dv;
        out[2] = d2v;
    } else if (p->kind == FAT_PROFILE_QUINTIC) {
        double T = p->T;
        double s = (t - p->t0) / T;
        if (s <= 0.0) {
            out[0] = p->v0;
            out[1] = 0.0;
            out[2] = 0.0;
        } else if (s >= 1.0) {
            out[0] = p->v1;
            out[1] = 0.0;
            out[2] = 0.0;
        } else {
            double d = p->v1 - p->v0;
            double s2 = s * s;
            double pp = s2 * s * (10.0 - 15.0 * s + 6.0 * s2);
            double dp = 30.0 * s2 * pow(1.0 - s, 2.0);   /* Python's ** calls pow() */
            double d2p = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s);
            out[0] = p->v0 + d * pp;
            out[1] = d * dp / T;
            out[2] = d * d2p / (T * T);
        }
    } else {
        out[0] = given[0];
        out[1] = given[1];
        out[2] = given[2];
    }
}

/* impedance.FreeSpaceAxis.reference; ax = {m_d, alpha, eta, e_fl} */
static void free_reference(double ax[4], double e, double e_dot, double xd_dot, double xd_ddot,
                           double e_f, double h, double *xr_dot, double *xr_ddot) {
    /* (55): m_d de_fl/dt + eta m_d e_fl = e_f */
    double de_fl = e_f / ax[0] - ax[2] * ax[3];
    /* (55), (58): Z = alpha e + e_dot + e_fl = X_dot - Xr_dot */
    *xr_dot = xd_dot - ax[1] * e - ax[3];
    *xr_ddot = xd_ddot - ax[1] * e_dot - de_fl;
    ax[3] += h * de_fl;
}

/* basis.FourierBasis.__call__: [1, cos wt, sin wt, cos 2wt, ...] by angle addition */
static void basis(const FatState *s, double t, double *z) {
    int32_t n = s->n_basis;
    double c1 = cos(s->basis_omega * t), s1 = sin(s->basis_omega * t);
    double c = c1, sn = s1;
    z[0] = 1.0;
    if (n > 1) z[1] = c1;
    if (n > 2) z[2] = s1;
    for (int32_t k = 3; k < n; k += 2) {
        double c_next = c * c1 - sn * s1;
        double s_next = sn * c1 + c * s1;
        c = c_next;
        sn = s_next;
        z[k] = c;
        if (k + 1 < n) z[k + 1] = sn;
    }
}

static double dot(const double *a, const double *b, int32_t n) {
    double acc = 0.0;
    for (int32_t j = 0; j < n; j++) acc += a[j] * b[j];
    return acc;
}

/* FATController._contact_x: reference velocity and acceleration of x in
   contact; advances the weights (adaptive.FATWeights.compensators, update). */
static void contact_x(FatState *s, double t, double x, double f_e, double *xr_dot_out,
                      double *xr_ddot_out) {
    double fd[3];
    profile_eval(&s->prof[2], s->ref_in + 6, t, fd);
    double f_d = fd[0], fd_dot = fd[1];
    double e_f = f_e - f_d;
    int32_t n = s->n_basis, rows = s->n_rows, m = s->n_lin;
    double *z = s->z, *M = s->M, *v = s->v;
    basis(s, t, z);

    /* compensators: v = M Z */
    for (int32_t i = 0; i < rows; i++) v[i] = dot(M + (size_t)i * n, z, n);
    /* (9), (35): Omega1..4 (, Omega7v) = s c W_i.Z / k'_e */
    double omega_lin = dot(s->omega_coef, v, rows);
    /* (9): Omega6 = -k_f W6 e_f / k'_e; (35): Omega6v = -k_f (W6v . Z) e_f / k'_e */
    double w6z = s->varying ? v[m] : s->w6;
    s->omega6 = -s->k_f * w6z * e_f / s->k_e_guess;
    /* (9): Omega5 = (-b_d fd_dot - k_d f_d) / k'_e */
    s->omega5 = (-s->b_d * fd_dot - s->k_d * f_d) / s->k_e_guess;
    /* (27), (47): Omega_robust = delta s(e_f) / k'_e */
    if (s->rob_delta == 0.0) {
        s->omega_rob = 0.0;
    } else if (s->rob_sgn) {
        double sg = (double)((e_f > 0) - (e_f < 0));
        s->omega_rob = s->rob_delta * sg / s->k_e_guess;
    } else {
        double sg = e_f / (s->rob_delta_ef + fabs(e_f));
        s->omega_rob = s->rob_delta * sg / s->k_e_guess;
    }
    s->omega_sum = omega_lin + s->omega5 + s->omega6 + s->omega_rob;
    /* (53), (54) */
    double xr_dot = -(s->k_d * (x - s->x_e_guess) + s->omega_sum + s->k_f * e_f) / s->b_d;
    /* xr_ddot only enters rho of (57): backward difference, 0 on the first contact sample */
    double xr_ddot = s->has_prev ? (xr_dot - s->xr_dot_prev) / s->h : 0.0;
    s->xr_dot_prev = xr_dot;
    s->has_prev = 1;

    /* update: one explicit-Euler step of every law */
    if (s->decay_on) {
        /* (32): the -Q^-1 sigma W part of every law */
        for (int32_t i = 0; i < rows; i++) {
            double d = s->decay[i];
            double *row = M + (size_t)i * n;
            for (int32_t j = 0; j < n; j++) row[j] *= d;
        }
    }
    /* (10), (36): + h Q^-1 s c e_f Z, and for W6v - h Q6v^-1 k_f e_f^2 Z */
    double stiff = s->stiff_coef * e_f * e_f;
    for (int32_t i = 0; i < m; i++) {
        double a = s->h_q_sc[i] * e_f;
        double *row = M + (size_t)i * n;
        for (int32_t j = 0; j < n; j++) row[j] += a * z[j];
    }
    if (s->varying) {
        double *row = M + (size_t)m * n;
        for (int32_t j = 0; j < n; j++) row[j] += stiff * z[j];
    } else {
        /* (10), (32): W6 is a scalar */
        s->w6 = s->w6 * s->w6_decay + stiff;
    }
    /* norms of the updated weights, as FATWeights.norm / stiffness_norm */
    double all = dot(M, M, rows * n);
    s->w_norm = sqrt(all + s->w6 * s->w6);
    s->w6_norm = s->varying ? sqrt(dot(M + (size_t)m * n, M + (size_t)m * n, n)) : fabs(s->w6);

    s->f_d = f_d;
    s->e_f = e_f;
    *xr_dot_out = xr_dot;
    *xr_ddot_out = xr_ddot;
}

/* control_law.control_force, (57): F_in = F_e - K Z - rho Z / (|Z| + dz) */
static double control_force(double z, double f_e, const double g[5], double xr_ddot_norm,
                            double x_dot_norm, double xr_dot_norm) {
    double rho = g[1] * xr_ddot_norm + g[2] * x_dot_norm * xr_dot_norm + g[3];
    return f_e - g[0] * z - rho * z / (fabs(z) + g[4]);
}

/* FATController.step: one control sample from s->t and s->m; torques in s->tau1, s->tau2. */
FAT_EXPORT int fat_step(FatState *s) {
    const double *m = s->m;
    double t = s->t;
    double q1 = m[0], q2 = m[1], x = m[4], y = m[5], vx = m[6], vy = m[7], f_e = m[8];
    if (!s->contact && f_e > s->contact_threshold) {
        s->contact = 1;
        s->t_contact = t;
    }
    double xd[3], yd[3];
    profile_eval(&s->prof[0], s->ref_in, t, xd);
    profile_eval(&s->prof[1], s->ref_in + 3, t, yd);
    double xr_dot, xr_ddot, yr_dot, yr_ddot;
    /* y: free-space impedance always; no force is controlled along y (K_f,y = 0) */
    free_reference(s->free_y, y - yd[0], vy - yd[1], yd[1], yd[2], 0.0, s->h, &yr_dot, &yr_ddot);
    if (s->contact) {
        contact_x(s, t, x, f_e, &xr_dot, &xr_ddot);
    } else {
        /* free space: f_d = f_e = 0, so e_f = 0 */
        s->f_d = 0.0;
        s->e_f = f_e;
        free_reference(s->free_x, x - xd[0], vx - xd[1], xd[1], xd[2], f_e, s->h, &xr_dot,
                       &xr_ddot);
    }
    /* (58) */
    double z_x = vx - xr_dot, z_y = vy - yr_dot;
    double xr_ddot_norm = hypot(xr_ddot, yr_ddot);
    double x_dot_norm = hypot(vx, vy);
    double xr_dot_norm = hypot(xr_dot, yr_dot);
    /* (57), F_e = [f_e, 0] */
    double fx = control_force(z_x, f_e, s->gains_x, xr_ddot_norm, x_dot_norm, xr_dot_norm);
    double fy = control_force(z_y, 0.0, s->gains_y, xr_ddot_norm, x_dot_norm, xr_dot_norm);
    s->x_d = xd[0];
    s->y_d = yd[0];
    s->xr_dot = xr_dot;
    s->yr_dot = yr_dot;
    s->xr_ddot = xr_ddot;
    s->yr_ddot = yr_ddot;
    s->z_x = z_x;
    s->z_y = z_y;
    s->fx = fx;
    s->fy = fy;
    /* tau = J^T F_in, J from control_law.jacobian */
    double s1 = sin(q1), c1 = cos(q1);
    double s12 = sin(q1 + q2), c12 = cos(q1 + q2);
    double J11 = -s->l1 * s1 - s->l2 * s12, J12 = -s->l2 * s12;
    double J21 = s->l1 * c1 + s->l2 * c12, J22 = s->l2 * c12;
    s->tau1 = J11 * fx + J21 * fy;
    s->tau2 = J12 * fx + J22 * fy;
    return 0;
}

/* Layout check: the byte offset of a FatState field by name (FatProfile fields as
   "prof.<name>", offsets within FatProfile), the struct sizes as "sizeof" and
   "sizeof.prof"; -1 for an unknown name. fast.py compares its ctypes mirror with it. */
#define FIELD(name) {#name, offsetof(FatState, name)}
#define PFIELD(name) {"prof." #name, offsetof(FatProfile, name)}
FAT_EXPORT long fat_layout(const char *name) {
    static const struct { const char *name; size_t offset; } table[] = {
        {"sizeof", sizeof(FatState)}, {"sizeof.prof", sizeof(FatProfile)},
        FIELD(t), FIELD(m), FIELD(ref_in), FIELD(tau1), FIELD(tau2), FIELD(x_d), FIELD(y_d),
        FIELD(f_d), FIELD(e_f), FIELD(xr_dot), FIELD(yr_dot), FIELD(xr_ddot), FIELD(yr_ddot),
        FIELD(z_x), FIELD(z_y), FIELD(omega_sum), FIELD(fx), FIELD(fy), FIELD(omega5),
        FIELD(omega6), FIELD(omega_rob), FIELD(w_norm), FIELD(w6_norm), FIELD(t_contact),
        FIELD(xr_dot_prev), FIELD(contact), FIELD(has_prev), FIELD(h), FIELD(l1), FIELD(l2),
        FIELD(contact_threshold),
        FIELD(b_d), FIELD(k_d), FIELD(k_f), FIELD(k_e_guess), FIELD(x_e_guess), FIELD(gains_x),
        FIELD(gains_y), FIELD(rob_delta), FIELD(rob_delta_ef), FIELD(rob_sgn), FIELD(pad0_),
        FIELD(free_x), FIELD(free_y), FIELD(basis_omega), FIELD(n_basis), FIELD(n_harmonics),
        FIELD(n_rows), FIELD(n_lin), FIELD(varying), FIELD(decay_on), FIELD(w6), FIELD(w6_decay),
        FIELD(stiff_coef), FIELD(M), FIELD(v), FIELD(z), FIELD(omega_coef), FIELD(decay),
        FIELD(h_q_sc), FIELD(prof),
        PFIELD(kind), PFIELD(n), PFIELD(cursor), PFIELD(cubic), PFIELD(n_waves), PFIELD(has_chirp),
        PFIELD(offset), PFIELD(start), PFIELD(t_first), PFIELD(t_last), PFIELD(v_first),
        PFIELD(v_last), PFIELD(chirp), PFIELD(v0), PFIELD(v1), PFIELD(t0), PFIELD(T), PFIELD(times),
        PFIELD(coef), PFIELD(waves),
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++) {
        if (strcmp(table[i].name, name) == 0) return (long)table[i].offset;
    }
    return -1;
}
