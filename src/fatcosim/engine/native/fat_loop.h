#ifndef FAT_LOOP_H
#define FAT_LOOP_H

/* The master's closed loop (engine/master.py, run_stream) for a chunk of samples in one
   foreign call: per sample the output checks, the fast controller's sample (fat_step of
   control/fast_kernel, through a pointer), one recorded row, the command checks and the
   plant step through the FMU's own fmi2SetReal/fmi2DoStep/fmi2GetReal (or their FMI 3.0
   counterparts), with the factor/offset conversions of a mapped plant.

   It repeats the Python loop operation by operation, so both record the same numbers to the
   last bit (tests/test_cloop.py). Python (engine/cloop.py) owns all memory, mirrors this
   struct field by field as a ctypes Structure, turns every stop into the Python loop's
   message, and does between chunks what only Python can: hand the rows to the sink,
   progress, signals. No globals: two loops never share anything. */

#include <stdint.h>
#include <stddef.h>

#include "fat_kernel.h"

/* Why fl_run returned (FatLoop.stop). */
enum {
    FL_RUNNING = 0,          /* the ring is full or the wall-time budget is spent; the run goes on */
    FL_END = 1,              /* sample N was recorded: the run reached its end */
    FL_OUTPUT_NONFINITE = 2, /* a plant output is NaN or inf (recorded, no controller sample) */
    FL_FORCE = 3,            /* |f_e| > max_f (recorded, no controller sample) */
    FL_TORQUE_NONFINITE = 4, /* a torque command is not finite (recorded) */
    FL_TORQUE = 5,           /* |tau| > max_tau (recorded) */
    FL_POSITION = 6,         /* position error > max_pos (recorded) */
    FL_FMI = 7,              /* fmi_function returned fmi_status > Warning after the last row */
    FL_FMI3_STOPPED = 8      /* fmi3DoStep set terminateSimulation or earlyReturn */
};

/* FatLoop.fmi_function */
enum { FL_SET_REAL = 0, FL_DO_STEP = 1, FL_GET_REAL = 2 };

typedef int fl_ctl_step_fn(FatState *s);
/* a function of the FMU, cast to its FMI type where it is called */
typedef void fl_fmi_fn(void);

typedef struct {
    /* the plant: its instance and the three functions of a step, as the FMU exports them */
    void *component;
    fl_fmi_fn *set_real, *do_step, *get_real; /* fmi2SetReal/DoStep/GetReal or fmi3SetFloat64/DoStep/GetFloat64 */
    const uint32_t *vr_in;                 /* tau1, tau2 */
    const uint32_t *vr_out;                /* n_out outputs */
    double *y;                             /* the outputs (FMUPlant.y): at sample n on entry */
    const int32_t *scale_idx;              /* outputs with a conversion y = f y + o ... */
    const double *scale_fo;                /* ... and their f, o pairs */
    double in_scale[4];                    /* tau_fmu = (tau - o) / f: f1 o1 f2 o2 */
    double u[2];                           /* the inputs as sent */
    int32_t fmi_version, n_out, n_scale, has_in_scale;

    /* the controller */
    FatState *ctl;
    fl_ctl_step_fn *ctl_step;
    double f_m;                            /* the perfect sensor's f_m of the last controller sample */

    /* the grid t_n = t0 + n h, n = 0 .. N, and the limits */
    double t0, h, max_f, max_tau, max_pos;
    int64_t n, N;                          /* next sample, last sample */
    int32_t ix_e, ik_e;                    /* output index of x_e, k_e, or -1 */

    /* the recording: a ring of `capacity` rows of FL_WIDTH doubles (engine/derived.py MEASURED
       order; engine/ring.py). After each row, `*head` = `filled` (rows written) is published with
       release order; the reader publishes `*tail` (rows taken). The loop stops when the ring is
       full (filled - *tail == capacity); `slot` is the row the next sample goes into. */
    double *rows;
    int64_t *head;
    const int64_t *tail;
    int64_t filled, capacity, slot;
    double max_wall_s;                     /* return after this much wall time (0: only when full) */

    /* why the last call returned */
    int32_t stop, fmi_status, fmi_function, pad0_;
    double fail_t, fail_h;                 /* the failed plant step's t and step size */

    /* fmi3DoStep's out-arguments (fmi3Boolean is C99 bool) */
    _Bool event, term, early, pad1_;
    double last_time;

    /* run.coupling: 0 sequential (the controller at t_n sees y(t_n)), 1 jacobi (it sees
       `seen`, y(t_(n-1)); at n = 0 y(t_0)) */
    int32_t jacobi, pad2_;
    double seen[9];
} FatLoop;

/* Columns of a recorded row (engine/derived.py MEASURED). */
#define FL_WIDTH 23

#endif
