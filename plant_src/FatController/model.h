#ifndef FATCONTROLLER_MODEL_H
#define FATCONTROLLER_MODEL_H

/* FatController's model: the FAT controller kernel (src/fatcosim/control/fast_kernel) with the
   parameters that define it and the reference profiles it owns. No FMI type here: the glue
   (fmi2_glue.c) marshals the FMI calls onto these functions.

   Variables are numbered: an input, an output, a Real parameter or an Integer parameter has
   the value reference base + index below (modelDescription.xml is generated in that order by
   src/fatcosim/export/controller.py, which lists the same names). */

#include <stdint.h>

#include "fat_kernel.h"

#define FC_MAX_ROWS 32     /* rows of a reference table (t[i], v[i]) */
#define FC_MAX_SINES 4     /* sinusoids beyond the first, per profile */
#define FC_MAX_BASIS 64    /* n_basis */
#define FC_MAX_WEIGHT_ROWS 6

/* value reference bases */
#define FC_VR_INPUT 1u
#define FC_VR_OUTPUT 10u
#define FC_VR_REAL 100u
#define FC_VR_INTEGER 1000u

enum { IN_Q1, IN_Q2, IN_DQ1, IN_DQ2, IN_F_E, FC_N_IN };
enum {
    OUT_TAU1, OUT_TAU2, OUT_F_D, OUT_X_D, OUT_Y_D, OUT_E_F,
    OUT_CONTACT, OUT_XR_DOT, OUT_YR_DOT, OUT_Z_X, OUT_Z_Y, OUT_OMEGA_SUM, OUT_W_NORM, OUT_W6_NORM,
    FC_N_OUT
};

/* One reference profile's Real parameters (profiles.Profile, profiles.Quintic). */
enum {
    P_OFFSET, P_AMPLITUDE, P_PERIOD, P_PHASE, P_START,
    P_CHIRP_AMPLITUDE, P_CHIRP_F0, P_CHIRP_RATE, P_CHIRP_T0,
    P_V0, P_V1, P_T0, P_T1,
    P_T, P_V = P_T + FC_MAX_ROWS,
    P_SINE_AMPLITUDE = P_V + FC_MAX_ROWS, P_SINE_PERIOD = P_SINE_AMPLITUDE + FC_MAX_SINES,
    P_SINE_PHASE = P_SINE_PERIOD + FC_MAX_SINES,
    P_N_REAL = P_SINE_PHASE + FC_MAX_SINES
};
enum { PI_KIND, PI_N, PI_SINES_N, P_N_INT };

/* Real parameters; the three profiles (x_d, y_d, f_d) follow R_PROFILES */
enum {
    R_H, R_L1, R_L2, R_CONTACT_THRESHOLD, R_K_E_GUESS, R_X_E_GUESS, R_K_F,
    R_B_D_X, R_B_D_Y, R_K_D_X, R_K_D_Y, R_M_D_X, R_M_D_Y,
    R_K_X, R_K_Y, R_K1_X, R_K1_Y, R_K2_X, R_K2_Y, R_K3_X, R_K3_Y, R_DZ_X, R_DZ_Y,
    R_Q1, R_Q2, R_Q3, R_Q4, R_Q6, R_Q6V, R_Q7V, R_SIGMA, R_SIGMA6,
    R_ROB_DELTA, R_ROB_DELTA_EF, R_BASIS_PERIOD,
    R_PROFILES,
    FC_N_REAL = R_PROFILES + 3 * P_N_REAL
};
/* Integer parameters; the profiles' follow I_PROFILES */
enum {
    I_N_BASIS, I_VARIANT, I_ROOT_X, I_ROOT_Y, I_ROB_SGN,
    I_PROFILES,
    FC_N_INT = I_PROFILES + 3 * P_N_INT
};

/* kinds of a profile (Integer parameter <p>_kind) */
enum { FC_KIND_TABLE = 1, FC_KIND_QUINTIC = 2 };

typedef enum { MODEL_OK = 0, MODEL_ERROR = 1 } ModelStatus;

/* Everything an FMU state holds. `s` points into this struct's own arrays; fc_bind sets those
   pointers again after a copy. */
typedef struct {
    double r[FC_N_REAL];
    int32_t i[FC_N_INT];
    double in[FC_N_IN];
    double out[FC_N_OUT];
    double t_start;
    int64_t k;             /* samples done after t_start (the output is the one of t_start + k h) */
    int32_t ready;         /* s is set up from the parameters (fc_setup) */
    int32_t pad_;
    FatState s;
    double M[FC_MAX_WEIGHT_ROWS * FC_MAX_BASIS], v[FC_MAX_WEIGHT_ROWS], z[FC_MAX_BASIS];
    double omega_coef[FC_MAX_WEIGHT_ROWS], decay[FC_MAX_WEIGHT_ROWS], h_q_sc[FC_MAX_WEIGHT_ROWS];
    double times[3][FC_MAX_ROWS], coef[3][4 * FC_MAX_ROWS], waves[3][5 * (FC_MAX_SINES + 1)];
} ModelData;

/* the error message of a failed call goes to err (size bytes) */
void fc_defaults(ModelData *d);
/* Checks the parameters and derives the kernel's state from them (weights zero). */
ModelStatus fc_setup(ModelData *d, char *err, unsigned long size);
/* The pointers of d->s into d's own arrays (after d was copied). */
void fc_bind(ModelData *d);
/* One control sample at time t from the inputs: the outputs. */
void fc_sample(ModelData *d, double t);
/* Checks a Real / Integer parameter value before it is written (index into r / i). */
ModelStatus fc_check_real(int index, double value, char *err, unsigned long size);
ModelStatus fc_check_int(int index, int32_t value, char *err, unsigned long size);

int fat_step(FatState *s);

#endif
