/* Crafted FMU states against the FingerPlant binary (issue 9, item 8): fmi2DeSerializeFMUstate
   and fmi2SetFMUstate must check every field of a state -- table sizes, counts, the file
   name's terminator, the cursor, the tables' rows, the parameters (the checks of
   initialization), the finite state -- and refuse anything else with fmi2Error and a
   logged message, leaving the instance as it was. Run natively and under valgrind by
   tests/test_plant_states.py.

     state_attack FingerPlant.so TABLE_FILE     exit status 0 if every check passes */

#define _POSIX_C_SOURCE 200809L

#include <dlfcn.h>
#include <limits.h>
#include <stddef.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "config.h"

#define FUNCS(X)                                                                                   \
    X(Instantiate) X(FreeInstance) X(SetupExperiment) X(EnterInitializationMode)                   \
    X(ExitInitializationMode) X(SetReal) X(SetInteger) X(SetString) X(GetReal) X(DoStep)           \
    X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize) X(SerializeFMUstate)   \
    X(DeSerializeFMUstate)

#include "harness_common.h"

/* The layout of fmu_common.c's SavedState; main() checks it against the serialized size. */
typedef struct {
    unsigned magic, version;
    unsigned long long size;
    int state;
    ModelData m;
} SavedView;

static const fmi2ValueReference out_vr[4] = {vr_x, vr_f_e, vr_x_e, vr_k_e};

static fmi2Component ready(const char *name, const char *table) {
    const fmi2ValueReference rvr[4] = {vr_xe_offset, vr_xe_amplitude, vr_d_e,
                                       vr_ke_sine_amplitude + 1};
    const fmi2Real rv[4] = {0.0, 0.0, 5.0, 2000.0};
    const fmi2ValueReference ivr = vr_ke_sines_n, svr = vr_xe_table_file;
    const fmi2Integer two = 2;
    fmi2Component c = F.Instantiate(name, fmi2CoSimulation, MODEL_GUID, NULL, &callbacks, 0, 0);
    CHECK(c != NULL, "instantiate");
    if (!c) return NULL;
    CHECK(F.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK, "setup");
    CHECK(F.EnterInitializationMode(c) == fmi2OK, "enter");
    CHECK(F.SetReal(c, rvr, 4, rv) == fmi2OK, "set reals");
    CHECK(F.SetInteger(c, &ivr, 1, &two) == fmi2OK, "set ke_sines_n");
    CHECK(F.SetString(c, &svr, 1, &table) == fmi2OK, "set xe_table_file");
    CHECK(F.ExitInitializationMode(c) == fmi2OK, "exit");
    return c;
}

static void run(fmi2Component c, int k0, int k1, double *out) {
    int k;
    const fmi2ValueReference tau_vr[2] = {vr_tau1, vr_tau2};
    for (k = k0; k < k1; k++) {
        fmi2Real tau[2];
        tau[0] = 0.02 + 0.01 * sin(40.0 * k * 1e-3);
        tau[1] = 0.01;
        F.SetReal(c, tau_vr, 2, tau);
        CHECK(F.DoStep(c, k * 1e-3, 1e-3, fmi2True) == fmi2OK, "doStep");
        F.GetReal(c, out_vr, 4, out + 4 * (k - k0));
    }
}

typedef void (*Mutation)(SavedView *s, double *tables);

static void m_xe_n_max(SavedView *s, double *t) { (void)t, s->m.p.xe.n = INT_MAX; }
static void m_ke_n_neg(SavedView *s, double *t) { (void)t, s->m.p.ke.n = -1; }
static void m_sines_n(SavedView *s, double *t) { (void)t, s->m.p.xe.sines_n = 1 << 30; }
static void m_ke_sines_neg(SavedView *s, double *t) { (void)t, s->m.p.ke.sines_n = -2; }
static void m_tab_n_max(SavedView *s, double *t) { (void)t, s->m.xe_data.tab.n = INT_MAX; }
static void m_tab_n_neg(SavedView *s, double *t) { (void)t, s->m.xe_data.tab.n = -3; }
static void m_tab_n_swap(SavedView *s, double *t) {
    (void)t, s->m.ke_data.tab.n += 1, s->m.xe_data.tab.n -= 1; /* same total, other split */
}
static void m_cursor_big(SavedView *s, double *t) { (void)t, s->m.xe_data.cursor = 1000000; }
static void m_cursor_neg(SavedView *s, double *t) { (void)t, s->m.xe_data.cursor = -1; }
static void m_no_nul(SavedView *s, double *t) {
    (void)t, memset(s->m.p.xe.table_file, 'A', sizeof(s->m.p.xe.table_file));
}
static void m_time_back(SavedView *s, double *t) { (void)s, t[5] = -1.0; }
static void m_three_equal(SavedView *s, double *t) { (void)s, t[5] = t[6] = t[7]; }
static void m_coef_nan(SavedView *s, double *t) { t[s->m.xe_data.tab.n + 4 * 7 + 2] = NAN; }
static void m_time_inf(SavedView *s, double *t) { (void)s, t[0] = -INFINITY; }
static void m_state_nan(SavedView *s, double *t) { (void)t, s->m.s[0] = NAN; }
static void m_clock_inf(SavedView *s, double *t) { (void)t, s->m.time = INFINITY; }
static void m_tau_nan(SavedView *s, double *t) { (void)t, s->m.tau[1] = NAN; }
static void m_h_int(SavedView *s, double *t) { (void)t, s->m.p.h_int = 0.0; }
static void m_mass(SavedView *s, double *t) { (void)t, s->m.p.m2 = -1.0; }
static void m_ke_negative(SavedView *s, double *t) { (void)t, s->m.p.ke.offset = -1e9; }
static void m_period(SavedView *s, double *t) { (void)t, s->m.p.xe.period = 0.0; }
static void m_sine_period(SavedView *s, double *t) { (void)t, s->m.p.ke.sine_period[1] = -1.0; }
static void m_param_nan(SavedView *s, double *t) { (void)t, s->m.p.xe.v[15] = NAN; }
static void m_contact(SavedView *s, double *t) { (void)t, s->m.in_contact = 7; }
static void m_tip_flag(SavedView *s, double *t) { (void)t, s->m.p.use_tip_start = 5; }
static void m_ready(SavedView *s, double *t) { (void)t, s->m.ke_data.ready = 2; }
static void m_inline_rows(SavedView *s, double *t) { (void)t, s->m.p.ke.n = 3; }
static void m_fsm_two(SavedView *s, double *t) { (void)t, s->state = 3; }
static void m_fsm_zero(SavedView *s, double *t) { (void)t, s->state = 0; }
static void m_magic(SavedView *s, double *t) { (void)t, s->magic ^= 1u; }
static void m_version(SavedView *s, double *t) { (void)t, s->version = 1; }
static void m_size(SavedView *s, double *t) { (void)t, s->size += 8; }

static const struct {
    const char *name;
    Mutation mutate;
    const char *message; /* a part of the logged message */
} MUTATIONS[] = {
    {"xe_n = 2^31-1", m_xe_n_max, "xe_n = 2147483647 must be in 0..16."},
    {"ke_n = -1", m_ke_n_neg, "ke_n = -1 must be in 0..16."},
    {"xe_sines_n = 2^30", m_sines_n, "xe_sines_n = 1073741824 must be in 0..16."},
    {"ke_sines_n = -2", m_ke_sines_neg, "ke_sines_n = -2 must be in 0..16."},
    {"table rows 2^31-1", m_tab_n_max, "The table sizes 2147483647 and 0 are not in 0..10000000."},
    {"table rows -3", m_tab_n_neg, "not in 0.."},
    {"table rows moved to the other table", m_tab_n_swap, "The ke table has 1 rows but ke_n = 0"},
    {"cursor past the table", m_cursor_big, "cursor 1000000 is outside"},
    {"cursor -1", m_cursor_neg, "cursor -1 is outside"},
    {"file name without NUL", m_no_nul, "xe_table_file is not a terminated string"},
    {"table time going back", m_time_back, "times must not decrease"},
    {"three rows at one time", m_three_equal, "three are ambiguous"},
    {"table coefficient NaN", m_coef_nan, "coefficient a2 = nan is not finite"},
    {"table time -inf", m_time_inf, "the time -inf is not finite"},
    {"q1 NaN", m_state_nan, "q1 = nan is not finite"},
    {"time inf", m_clock_inf, "time = inf is not finite"},
    {"tau2 NaN", m_tau_nan, "tau2 = nan is not finite"},
    {"h_int = 0", m_h_int, "h_int = 0 must be >= 1e-12."},
    {"m2 = -1", m_mass, "m2 = -1 must be >= 0."},
    {"k_e negative", m_ke_negative, "The ke profile can become negative"},
    {"xe_period = 0", m_period, "xe_period = 0 must be > 0."},
    {"ke_sine_period[2] = -1", m_sine_period, "ke_sine_period[2] = -1 must be > 0."},
    {"unused xe_v[16] NaN", m_param_nan, "is not finite"},
    {"in_contact = 7", m_contact, "neither 0 nor 1"},
    {"use_tip_start = 5", m_tip_flag, "neither 0 nor 1"},
    {"ready = 2", m_ready, "ready flag is 2"},
    {"scalar rows not the table", m_inline_rows, "has 0 rows but ke_n = 3"},
    {"two FMI states", m_fsm_two, "not"},
    {"no FMI state", m_fsm_zero, "not"},
    {"magic", m_magic, "not"},
    {"version 1", m_version, "not"},
    {"size header", m_size, "size"},
};
#define N_MUTATIONS (sizeof(MUTATIONS) / sizeof(MUTATIONS[0]))


/* Every double field of the model data in turn (issue 19, item 10), set to each of VALUES:
   a NaN or an infinity is refused by fmi2DeSerializeFMUstate with a message naming the field;
   a finite extreme value is refused, or the state is accepted and then every step either
   fails (fmi2Error, logged) or gives finite outputs -- the wall never silently vanishes. */
typedef struct {
    char name[40];
    size_t off;
} Field;

#define MAX_FIELDS 256
static int n_fields;
static Field fields[MAX_FIELDS];

static void add_field(const char *name, size_t off) {
    if (n_fields < MAX_FIELDS) {
        snprintf(fields[n_fields].name, sizeof(fields[n_fields].name), "%s", name);
        fields[n_fields++].off = offsetof(SavedView, m) + off;
    }
}

static void add_array(const char *name, size_t off, int n) {
    char buf[40];
    int i;
    for (i = 0; i < n; i++) {
        snprintf(buf, sizeof(buf), "%s[%d]", name, i + 1);
        add_field(buf, off + (size_t)i * sizeof(double));
    }
}

#define PROFILE_FIELDS(P, OFF)                                                                   \
    add_array(P "_t", OFF + offsetof(Profile, t), PROFILE_MAX_ROWS);                             \
    add_array(P "_v", OFF + offsetof(Profile, v), PROFILE_MAX_ROWS);                             \
    add_field(P "_offset", OFF + offsetof(Profile, offset));                                     \
    add_field(P "_amplitude", OFF + offsetof(Profile, amplitude));                               \
    add_field(P "_period", OFF + offsetof(Profile, period));                                     \
    add_field(P "_phase", OFF + offsetof(Profile, phase));                                       \
    add_array(P "_sine_amplitude", OFF + offsetof(Profile, sine_amplitude), PROFILE_MAX_SINES);  \
    add_array(P "_sine_period", OFF + offsetof(Profile, sine_period), PROFILE_MAX_SINES);        \
    add_array(P "_sine_phase", OFF + offsetof(Profile, sine_phase), PROFILE_MAX_SINES);          \
    add_field(P "_chirp_amplitude", OFF + offsetof(Profile, chirp_amplitude));                   \
    add_field(P "_chirp_f0", OFF + offsetof(Profile, chirp_f0));                                 \
    add_field(P "_chirp_rate", OFF + offsetof(Profile, chirp_rate));                             \
    add_field(P "_chirp_t0", OFF + offsetof(Profile, chirp_t0))

static void list_fields(void) {
    static const char *const finger[] = {"l1", "l2", "m1", "m2", "lc1", "lc2", "I1", "I2", "g", "b1",
                                         "b2", "Jm1", "Jm2", "d_e", "h_int", "x0", "y0", "q1_0",
                                         "q2_0"};
    static const char *const outs[] = {"x", "y", "vx", "vy", "f_e", "x_e", "k_e"};
    const size_t first[] = {offsetof(ModelData, p.l1), offsetof(ModelData, out_x)};
    size_t i;
    /* l1..q2_0 and out_x..out_k_e are consecutive doubles in config.h */
    for (i = 0; i < sizeof(finger) / sizeof(finger[0]); i++)
        add_field(finger[i], first[0] + i * sizeof(double));
    for (i = 0; i < sizeof(outs) / sizeof(outs[0]); i++)
        add_field(outs[i], first[1] + i * sizeof(double));
    add_field("tau1", offsetof(ModelData, tau));
    add_field("tau2", offsetof(ModelData, tau) + sizeof(double));
    add_field("time", offsetof(ModelData, time));
    add_field("q1", offsetof(ModelData, s));
    add_field("q2", offsetof(ModelData, s) + sizeof(double));
    add_field("dq1", offsetof(ModelData, s) + 2 * sizeof(double));
    add_field("dq2", offsetof(ModelData, s) + 3 * sizeof(double));
    PROFILE_FIELDS("xe", offsetof(ModelData, p.xe));
    PROFILE_FIELDS("ke", offsetof(ModelData, p.ke));
}

static int sweep_refused, sweep_accepted;

static void sweep_fields(fmi2Component b, const fmi2Byte *bytes, fmi2Byte *buf, size_t size) {
    const double VALUES[] = {NAN, INFINITY, -INFINITY, 1e308, -1e308, 4e-320};
    const fmi2ValueReference tau_vr[2] = {vr_tau1, vr_tau2};
    int f, v, k;
    list_fields();
    CHECK(n_fields == 19 + 7 + 7 + 2 * (8 + 2 * PROFILE_MAX_ROWS + 3 * PROFILE_MAX_SINES),
          "every double field of ModelData is listed");
    for (f = 0; f < n_fields; f++)
        for (v = 0; v < (int)(sizeof(VALUES) / sizeof(VALUES[0])); v++) {
            fmi2FMUstate st = NULL;
            fmi2Status rc;
            char what[200], named[64];
            double t;
            memcpy(buf, bytes, size);
            memcpy(buf + fields[f].off, &VALUES[v], sizeof(double));
            last_msg[0] = '\0';
            rc = F.DeSerializeFMUstate(b, buf, size, &st);
            snprintf(named, sizeof(named), "%.39s = ", fields[f].name);
            if (!isfinite(VALUES[v])) {
                snprintf(what, sizeof(what), "%.39s = %g is refused by DeSerializeFMUstate, naming the field",
                         fields[f].name, VALUES[v]);
                CHECK(rc == fmi2Error && st == NULL && strstr(last_msg, named) != NULL, what);
                if (rc == fmi2Error) sweep_refused++;
                if (rc == fmi2OK) F.FreeFMUstate(b, &st);
                continue;
            }
            if (rc == fmi2Error) {
                snprintf(what, sizeof(what), "%.39s = %g: refused with a message", fields[f].name, VALUES[v]);
                CHECK(last_msg[0] != '\0' && st == NULL, what);
                sweep_refused++;
                continue;
            }
            sweep_accepted++;
            snprintf(what, sizeof(what), "%.39s = %g: accepted, SetFMUstate", fields[f].name, VALUES[v]);
            CHECK(F.SetFMUstate(b, st) == fmi2OK, what);
            memcpy(&t, buf + offsetof(SavedView, m) + offsetof(ModelData, time), sizeof(double));
            for (k = 0; k < 20; k++) {
                fmi2Real tau[2] = {0.02, 0.01}, out[4];
                F.SetReal(b, tau_vr, 2, tau);
                last_msg[0] = '\0';
                if (F.DoStep(b, t, 1e-3, fmi2True) != fmi2OK) {
                    snprintf(what, sizeof(what), "%.39s = %g: a failed step is logged", fields[f].name,
                             VALUES[v]);
                    CHECK(last_msg[0] != '\0', what);
                    break;
                }
                t += 1e-3;
                F.GetReal(b, out_vr, 4, out);
                snprintf(what, sizeof(what), "%.39s = %g: accepted, step %d gives finite x, f_e, x_e, k_e"
                         " (%g %g %g %g)", fields[f].name, VALUES[v], k, out[0], out[1], out[2], out[3]);
                CHECK(isfinite(out[0]) && isfinite(out[1]) && isfinite(out[2]) && isfinite(out[3]), what);
            }
            F.FreeFMUstate(b, &st);
        }
}

#define K0 50
#define K1 120

/* Bad table files: each refused by fmi2ExitInitializationMode with its message, the
   instance left in initialization mode, and the good file then accepted (the error
   paths of the reader free what they allocated). */
static void check_bad_files(const char *good) {
    static const struct {
        const char *text, *message;
    } BAD[] = {
        {"t,v\n0,1\n0.2,2\n0.1,3\n", "row 4 of"},
        {"0,1\n0.2,2\n0.2,3\n0.2,4\n", "a third row"},
        {"0,1\n0.1,2,3\n", "got 3 fields"},
        {"0,1,0,0,0\n0.1,2\n", "expected 5 numbers"},
        {"0,1\n0.1,x\n", "not a number"},
        {"0,1\n0.1,nan\n", "is not finite"},
        {"# no rows\n", "has no data rows"},
        {NULL, "longer than"},
    };
    char path[4096];
    size_t i;
    for (i = 0; i < sizeof(BAD) / sizeof(BAD[0]); i++) {
        const fmi2ValueReference svr = vr_xe_table_file;
        const char *name = path;
        fmi2Component c;
        FILE *f;
        snprintf(path, sizeof(path), "%s.bad%d", good, (int)i);
        f = fopen(path, "w");
        if (!f) {
            CHECK(0, "cannot write a bad table file");
            return;
        }
        if (BAD[i].text) {
            fputs(BAD[i].text, f);
        } else {
            int k;
            fputs("0,", f);
            for (k = 0; k < 3000; k++) fputc('1', f);
            fputc('\n', f);
        }
        fclose(f);
        c = F.Instantiate("bad file", fmi2CoSimulation, MODEL_GUID, NULL, &callbacks, 0, 0);
        CHECK(c != NULL, "instantiate");
        if (!c) return;
        CHECK(F.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK, "setup");
        CHECK(F.EnterInitializationMode(c) == fmi2OK, "enter");
        CHECK(F.SetString(c, &svr, 1, &name) == fmi2OK, "set a bad file");
        last_msg[0] = '\0';
        CHECK(F.ExitInitializationMode(c) == fmi2Error, "a bad file is refused");
        CHECK(strstr(last_msg, BAD[i].message) != NULL, BAD[i].message);
        CHECK(F.SetString(c, &svr, 1, &good) == fmi2OK, "set the good file");
        CHECK(F.ExitInitializationMode(c) == fmi2OK, "then it initializes");
        F.FreeInstance(c);
        remove(path);
    }
}

int main(int argc, char **argv) {
    void *lib;
    fmi2Component a, b;
    fmi2FMUstate st = NULL, st2 = NULL;
    size_t size, i;
    fmi2Byte *bytes, *buf;
    double ref[4 * (K1 - K0)], got[4 * (K1 - K0)];
    if (argc < 3) {
        fprintf(stderr, "usage: %s FingerPlant.so TABLE_FILE\n", argv[0]);
        return 2;
    }
    lib = load_plant(argv[1]);
    if (!lib) return 2;

    check_bad_files(argv[2]);
    a = ready("a", argv[2]);
    b = ready("b", argv[2]);
    if (!a || !b) return 1;
    run(a, 0, K0, got);
    CHECK(F.GetFMUstate(a, &st) == fmi2OK, "GetFMUstate");
    CHECK(F.SerializedFMUstateSize(a, st, &size) == fmi2OK, "SerializedFMUstateSize");
    bytes = (fmi2Byte *)malloc(size);
    buf = (fmi2Byte *)malloc(size);
    CHECK(F.SerializeFMUstate(a, st, bytes, size) == fmi2OK, "SerializeFMUstate");
    {
        const SavedView *s = (const SavedView *)(const void *)bytes;
        CHECK(size == sizeof(SavedView) +
                          5 * sizeof(double) * (size_t)(s->m.xe_data.tab.n + s->m.ke_data.tab.n),
              "the serialized layout is SavedView + the tables");
        CHECK(s->m.xe_data.tab.n > 10 && s->m.ke_data.tab.n == 0, "a table file in the state");
    }
    run(a, K0, K1, ref);

    /* positive control: the untouched bytes restore in b and give a's steps */
    CHECK(F.DeSerializeFMUstate(b, bytes, size, &st2) == fmi2OK, "DeSerializeFMUstate");
    CHECK(F.SetFMUstate(b, st2) == fmi2OK, "SetFMUstate");
    run(b, K0, K1, got);
    CHECK(memcmp(ref, got, sizeof(ref)) == 0, "a restored state continues as the original");
    CHECK(F.FreeFMUstate(b, &st2) == fmi2OK && st2 == NULL, "FreeFMUstate");

    for (i = 0; i < N_MUTATIONS; i++) {
        SavedView *s = (SavedView *)(void *)buf;
        double *tables = (double *)(void *)(buf + sizeof(SavedView));
        fmi2FMUstate mem = NULL, kept;
        char what[160];
        /* serialized: fmi2DeSerializeFMUstate refuses the bytes */
        memcpy(buf, bytes, size);
        MUTATIONS[i].mutate(s, tables);
        last_msg[0] = '\0';
        snprintf(what, sizeof(what), "DeSerializeFMUstate refuses: %s", MUTATIONS[i].name);
        CHECK(F.DeSerializeFMUstate(b, buf, size, &st2) == fmi2Error && st2 == NULL, what);
        snprintf(what, sizeof(what), "DeSerializeFMUstate logs \"%s\"", MUTATIONS[i].message);
        CHECK(strstr(last_msg, MUTATIONS[i].message) != NULL, what);
        /* in memory: fmi2SetFMUstate refuses the same change to a state it made */
        CHECK(F.GetFMUstate(a, &mem) == fmi2OK, "GetFMUstate");
        kept = mem;
        {
            SavedView *ms = (SavedView *)mem;
            double *mt = (double *)(void *)((char *)mem + sizeof(SavedView));
            size_t msize = (size_t)ms->size;
            MUTATIONS[i].mutate(ms, mt);
            last_msg[0] = '\0';
            snprintf(what, sizeof(what), "SetFMUstate refuses: %s", MUTATIONS[i].name);
            CHECK(F.SetFMUstate(a, mem) == fmi2Error, what);
            CHECK(last_msg[0] != '\0', "SetFMUstate logs why");
            /* free what was allocated, whatever the mutation did to the header */
            ms->size = msize, ms->magic = ((SavedView *)(void *)bytes)->magic;
            ms->version = ((SavedView *)(void *)bytes)->version;
            ms->state = ((SavedView *)(void *)bytes)->state;
        }
        CHECK(F.FreeFMUstate(a, &kept) == fmi2OK, "FreeFMUstate");
    }
    sweep_fields(b, bytes, buf, size);
    printf("state_attack: %d fields x 6 values: %d refused, %d accepted\n", n_fields, sweep_refused,
           sweep_accepted);
    /* truncated and empty */
    CHECK(F.DeSerializeFMUstate(b, bytes, size - 1, &st2) == fmi2Error, "size - 1");
    CHECK(F.DeSerializeFMUstate(b, bytes, 0, &st2) == fmi2Error, "size 0");
    CHECK(F.DeSerializeFMUstate(b, bytes, sizeof(SavedView) - 1, &st2) == fmi2Error, "header - 1");

    /* after all that, a is where it was: rolled back to the state, it gives ref again */
    CHECK(F.SetFMUstate(a, st) == fmi2OK, "SetFMUstate (the good one)");
    run(a, K0, K1, got);
    CHECK(memcmp(ref, got, sizeof(ref)) == 0, "the refused states changed nothing");
    CHECK(F.FreeFMUstate(a, &st) == fmi2OK, "FreeFMUstate");
    free(bytes);
    free(buf);
    F.FreeInstance(a);
    F.FreeInstance(b);
    dlclose(lib);
    printf("state_attack: %d mutations, %d checks, %d failures\n", (int)N_MUTATIONS, checks,
           failures);
    return failures != 0;
}
