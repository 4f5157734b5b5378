#ifndef FINGERPLANT_CONFIG_H
#define FINGERPLANT_CONFIG_H

/* FingerPlant: 2-link planar finger against a time-varying wall.
   Model identifier, token, value references and the model's data.
   The value references must match modelDescription.xml. */

#define MODEL_IDENTIFIER FingerPlant
#define MODEL_GUID "{8b7a6710-7d1b-4f52-b3a7-42a884a55417}"

#define PROFILE_MAX_ROWS 16

typedef enum {
    /* inputs */
    vr_tau1 = 1, vr_tau2 = 2,

    /* outputs */
    vr_q1 = 10, vr_q2, vr_dq1, vr_dq2, vr_x, vr_y, vr_vx, vr_vy, vr_f_e, vr_x_e, vr_k_e,

    /* parameters: finger */
    vr_l1 = 30, vr_l2, vr_m1, vr_m2, vr_lc1, vr_lc2, vr_I1, vr_I2, vr_g,
    vr_b1, vr_b2, vr_Jm1, vr_Jm2, vr_d_e, vr_h_int,
    vr_x0, vr_y0, vr_q1_0, vr_q2_0,

    /* parameters: environment profiles (sinusoid part) */
    vr_xe_offset = 50, vr_xe_amplitude, vr_xe_period, vr_xe_phase,
    vr_ke_offset, vr_ke_amplitude, vr_ke_period, vr_ke_phase,

    /* Integer and Boolean parameters */
    vr_xe_n = 60, vr_ke_n = 61, vr_use_tip_start = 62,

    /* table entries: xe_t[i] = vr_xe_t + i - 1, i = 1..16 */
    vr_xe_t = 100, vr_xe_v = 116, vr_ke_t = 132, vr_ke_v = 148, vr_table_end = 164
} ValueReference;

/* p(t) = table(t) + offset + amplitude*sin(2*pi*(t - phase)/period) */
typedef struct {
    int n;
    double t[PROFILE_MAX_ROWS];
    double v[PROFILE_MAX_ROWS];
    double offset, amplitude, period, phase;
} Profile;

typedef struct {
    double l1, l2, m1, m2, lc1, lc2, I1, I2, g;
    double b1, b2, Jm1, Jm2, d_e, h_int;
    double x0, y0, q1_0, q2_0;
    int use_tip_start;
    Profile xe, ke;
} Parameters;

/* Everything an FMU state has to hold; plain data, no pointers. */
typedef struct {
    Parameters p;
    double tau[2];      /* inputs, held over a communication step */
    double time;
    double s[4];        /* state: q1, q2, dq1, dq2 */
    double out_x, out_y, out_vx, out_vy, out_f_e, out_x_e, out_k_e;
    int in_contact;     /* contact flag at the last output time, for event logging */
} ModelData;

#endif
