/* C-level harness for the FingerPlant FMU binary: loads the shared library
   with dlopen and calls every exported FMI 2.0 function, on the success and
   the error paths, with two instances.

     fmi_harness FingerPlant.so check       exit status 0 if every check passes
     fmi_harness FingerPlant.so bench N     N doStep calls at 1 ms, prints us/step
     fmi_harness FingerPlant.so bench N T   the same with the wall from a table: T = rows16
                                            (16 scalar rows) or a table file's path
     fmi_harness FingerPlant.so replay F    plays the call sequences of file F (the format of
                                            tests/fmi_fuzz.py, sequences separated by "end")
     fmi_harness FingerPlant.so statuses F  the same, printing each call's status on a line

   Run under valgrind by tests/test_plant_valgrind.py. */

#define _POSIX_C_SOURCE 200809L

#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"
#include "config.h"

#define FUNCS(X)                                                                                   \
    X(GetTypesPlatform) X(GetVersion) X(SetDebugLogging) X(Instantiate) X(FreeInstance)            \
    X(SetupExperiment) X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate) X(Reset)  \
    X(GetReal) X(GetInteger) X(GetBoolean) X(GetString) X(SetReal) X(SetInteger) X(SetBoolean)     \
    X(SetString) X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize)           \
    X(SerializeFMUstate) X(DeSerializeFMUstate) X(GetDirectionalDerivative)                        \
    X(SetRealInputDerivatives) X(GetRealOutputDerivatives) X(DoStep) X(CancelStep) X(GetStatus)    \
    X(GetRealStatus) X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)                 \
    X(EnterEventMode) X(NewDiscreteStates) X(EnterContinuousTimeMode) X(CompletedIntegratorStep)   \
    X(SetTime) X(SetContinuousStates) X(GetDerivatives) X(GetEventIndicators)                      \
    X(GetContinuousStates) X(GetNominalsOfContinuousStates)

#include "harness_common.h"

static void check_message(int line, const char *call, const char *substr) {
    checks++;
    if (!strstr(last_msg, substr)) {
        failures++;
        fprintf(stderr, "FAIL line %d: %s should log \"%s\" (last message: %s)\n", line, call,
                substr, last_msg);
    }
}

#define EXPECT_OK(call) CHECK((call) == fmi2OK, #call)

/* The call returns status S and logs a message containing substr. */
#define EXPECT_STATUS_MSG(S, call, substr)                                                         \
    do {                                                                                           \
        fmi2Status status_;                                                                        \
        last_msg[0] = '\0';                                                                        \
        status_ = (call);                                                                          \
        CHECK(status_ == (S), #call " status");                                                    \
        check_message(__LINE__, #call, substr);                                                    \
    } while (0)

#define EXPECT_ERROR(call, substr) EXPECT_STATUS_MSG(fmi2Error, call, substr)

#define N_OUT 11
static const fmi2ValueReference out_vr[N_OUT] = {vr_q1, vr_q2, vr_dq1, vr_dq2, vr_x, vr_y,
                                                 vr_vx, vr_vy, vr_f_e, vr_x_e, vr_k_e};
static const fmi2ValueReference tau_vr[2] = {vr_tau1, vr_tau2};

static fmi2Component instantiate(const char *name) {
    return F.Instantiate(name, fmi2CoSimulation, MODEL_GUID, NULL, &callbacks, fmi2False,
                         fmi2False);
}

/* Instantiated and initialized, the wall close enough for contact. */
static fmi2Component ready(const char *name, double xe_offset) {
    const fmi2ValueReference vr[2] = {vr_xe_offset, vr_d_e};
    const fmi2Real v[2] = {xe_offset, 5.0};
    fmi2Component c = instantiate(name);
    CHECK(c != NULL, "instantiate");
    if (!c) return NULL;
    EXPECT_OK(F.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    EXPECT_OK(F.EnterInitializationMode(c));
    EXPECT_OK(F.SetReal(c, vr, 2, v));
    EXPECT_OK(F.ExitInitializationMode(c));
    return c;
}

/* One step of a made-up torque law that pushes into the wall. */
static void step(fmi2Component c, double t, double out[N_OUT]) {
    fmi2Real tau[2];
    tau[0] = 0.02 + 0.01 * sin(40.0 * t);
    tau[1] = 0.01;
    EXPECT_OK(F.SetReal(c, tau_vr, 2, tau));
    EXPECT_OK(F.DoStep(c, t, 1e-3, fmi2True));
    EXPECT_OK(F.GetReal(c, out_vr, N_OUT, out));
}

static void check_instantiate(void) {
    fmi2CallbackFunctions no_alloc = callbacks;
    no_alloc.allocateMemory = NULL;
    CHECK(strcmp(F.GetTypesPlatform(), "default") == 0, "fmi2GetTypesPlatform");
    CHECK(strcmp(F.GetVersion(), "2.0") == 0, "fmi2GetVersion");
    CHECK(F.Instantiate("a", fmi2CoSimulation, MODEL_GUID, NULL, NULL, 0, 0) == NULL,
          "instantiate without callbacks");
    last_msg[0] = '\0';
    CHECK(F.Instantiate("a", fmi2CoSimulation, MODEL_GUID, NULL, &no_alloc, 0, 0) == NULL,
          "instantiate without allocateMemory");
    CHECK(strstr(last_msg, "allocateMemory") != NULL, "message: allocateMemory");
    CHECK(F.Instantiate("a", fmi2CoSimulation, "{wrong}", NULL, &callbacks, 0, 0) == NULL,
          "instantiate with a wrong GUID");
    CHECK(strstr(last_msg, "Wrong GUID") != NULL, "message: wrong GUID");
    CHECK(F.Instantiate("a", (fmi2Type)7, MODEL_GUID, NULL, &callbacks, 0, 0) == NULL,
          "instantiate with a bad fmuType");
    CHECK(strstr(last_msg, "fmuType") != NULL, "message: fmuType");
    CHECK(F.Instantiate(NULL, fmi2CoSimulation, MODEL_GUID, NULL, &callbacks, 0, 0) == NULL,
          "instantiate without a name");
    CHECK(strstr(last_msg, "instanceName") != NULL, "message: instanceName");
}

static void check_null_instance(void) {
    fmi2ValueReference vr = vr_tau1;
    fmi2Real r = 0;
    fmi2Integer i = 0;
    fmi2Boolean b = 0;
    fmi2String s = NULL;
    fmi2FMUstate st = NULL;
    fmi2Byte bytes[8];
    size_t n = 0;
    fmi2Status status;
    F.FreeInstance(NULL);
    CHECK(F.SetDebugLogging(NULL, fmi2True, 0, NULL) == fmi2Error, "null: SetDebugLogging");
    CHECK(F.SetupExperiment(NULL, 0, 0, 0, 0, 0) == fmi2Error, "null: SetupExperiment");
    CHECK(F.EnterInitializationMode(NULL) == fmi2Error, "null: EnterInitializationMode");
    CHECK(F.ExitInitializationMode(NULL) == fmi2Error, "null: ExitInitializationMode");
    CHECK(F.Terminate(NULL) == fmi2Error, "null: Terminate");
    CHECK(F.Reset(NULL) == fmi2Error, "null: Reset");
    CHECK(F.GetReal(NULL, &vr, 1, &r) == fmi2Error, "null: GetReal");
    CHECK(F.GetInteger(NULL, &vr, 1, &i) == fmi2Error, "null: GetInteger");
    CHECK(F.GetBoolean(NULL, &vr, 1, &b) == fmi2Error, "null: GetBoolean");
    CHECK(F.GetString(NULL, &vr, 1, &s) == fmi2Error, "null: GetString");
    CHECK(F.SetReal(NULL, &vr, 1, &r) == fmi2Error, "null: SetReal");
    CHECK(F.SetInteger(NULL, &vr, 1, &i) == fmi2Error, "null: SetInteger");
    CHECK(F.SetBoolean(NULL, &vr, 1, &b) == fmi2Error, "null: SetBoolean");
    CHECK(F.SetString(NULL, &vr, 1, &s) == fmi2Error, "null: SetString");
    CHECK(F.GetFMUstate(NULL, &st) == fmi2Error, "null: GetFMUstate");
    CHECK(F.SetFMUstate(NULL, st) == fmi2Error, "null: SetFMUstate");
    CHECK(F.FreeFMUstate(NULL, &st) == fmi2Error, "null: FreeFMUstate");
    CHECK(F.SerializedFMUstateSize(NULL, st, &n) == fmi2Error, "null: SerializedFMUstateSize");
    CHECK(F.SerializeFMUstate(NULL, st, bytes, 8) == fmi2Error, "null: SerializeFMUstate");
    CHECK(F.DeSerializeFMUstate(NULL, bytes, 8, &st) == fmi2Error, "null: DeSerializeFMUstate");
    CHECK(F.GetDirectionalDerivative(NULL, &vr, 1, &vr, 1, &r, &r) == fmi2Error,
          "null: GetDirectionalDerivative");
    CHECK(F.SetRealInputDerivatives(NULL, &vr, 1, &i, &r) == fmi2Error,
          "null: SetRealInputDerivatives");
    CHECK(F.GetRealOutputDerivatives(NULL, &vr, 1, &i, &r) == fmi2Error,
          "null: GetRealOutputDerivatives");
    CHECK(F.DoStep(NULL, 0, 1e-3, 0) == fmi2Error, "null: DoStep");
    CHECK(F.CancelStep(NULL) == fmi2Error, "null: CancelStep");
    CHECK(F.GetStatus(NULL, fmi2DoStepStatus, &status) == fmi2Error, "null: GetStatus");
    CHECK(F.GetRealStatus(NULL, fmi2LastSuccessfulTime, &r) == fmi2Error, "null: GetRealStatus");
    CHECK(F.GetIntegerStatus(NULL, fmi2DoStepStatus, &i) == fmi2Error, "null: GetIntegerStatus");
    CHECK(F.GetBooleanStatus(NULL, fmi2Terminated, &b) == fmi2Error, "null: GetBooleanStatus");
    CHECK(F.GetStringStatus(NULL, fmi2DoStepStatus, &s) == fmi2Error, "null: GetStringStatus");
}

static void check_null_arguments(fmi2Component c) {
    fmi2ValueReference vr = vr_tau1;
    fmi2Real r = 0;
    fmi2Integer i = 0;
    fmi2Boolean b = 0;
    fmi2FMUstate st = NULL;
    fmi2Byte bytes[8];
    EXPECT_ERROR(F.SetDebugLogging(c, fmi2True, 1, NULL), "categories = NULL");
    EXPECT_ERROR(F.GetReal(c, NULL, 1, &r), "vr = NULL");
    EXPECT_ERROR(F.GetReal(c, &vr, 1, NULL), "value = NULL");
    EXPECT_ERROR(F.GetInteger(c, &vr, 1, NULL), "value = NULL");
    EXPECT_ERROR(F.GetBoolean(c, NULL, 1, &b), "vr = NULL");
    EXPECT_ERROR(F.GetString(c, &vr, 1, NULL), "value = NULL");
    EXPECT_ERROR(F.SetReal(c, NULL, 1, &r), "vr = NULL");
    EXPECT_ERROR(F.SetReal(c, &vr, 1, NULL), "value = NULL");
    EXPECT_ERROR(F.SetInteger(c, NULL, 1, &i), "vr = NULL");
    EXPECT_ERROR(F.SetBoolean(c, &vr, 1, NULL), "value = NULL");
    EXPECT_ERROR(F.SetString(c, &vr, 1, NULL), "value = NULL");
    EXPECT_ERROR(F.GetFMUstate(c, NULL), "FMUstate = NULL");
    EXPECT_ERROR(F.SetFMUstate(c, NULL), "FMUstate = NULL");
    EXPECT_ERROR(F.FreeFMUstate(c, NULL), "FMUstate = NULL");
    EXPECT_OK(F.GetFMUstate(c, &st));
    EXPECT_ERROR(F.SerializedFMUstateSize(c, st, NULL), "size = NULL");
    EXPECT_ERROR(F.SerializeFMUstate(c, st, NULL, 8), "serializedState = NULL");
    EXPECT_ERROR(F.SerializeFMUstate(c, st, bytes, 8), "too small");
    EXPECT_ERROR(F.DeSerializeFMUstate(c, NULL, 8, &st), "serializedState = NULL");
    EXPECT_ERROR(F.DeSerializeFMUstate(c, bytes, 8, NULL), "FMUstate = NULL");
    EXPECT_OK(F.FreeFMUstate(c, &st));
    CHECK(st == NULL, "FreeFMUstate sets the state to NULL");
    EXPECT_ERROR(F.GetRealStatus(c, fmi2LastSuccessfulTime, NULL), "value = NULL");
    EXPECT_ERROR(F.GetBooleanStatus(c, fmi2Terminated, NULL), "value = NULL");
    EXPECT_ERROR(F.GetStatus(c, fmi2DoStepStatus, NULL), "value = NULL");
    EXPECT_ERROR(F.GetIntegerStatus(c, fmi2DoStepStatus, NULL), "value = NULL");
    EXPECT_ERROR(F.GetStringStatus(c, fmi2DoStepStatus, NULL), "value = NULL");
}

static void expect_exit_error(fmi2ValueReference vr, double value, const char *substr) {
    fmi2Component c = instantiate("bad");
    CHECK(c != NULL, "instantiate");
    if (!c) return;
    EXPECT_OK(F.EnterInitializationMode(c));
    EXPECT_OK(F.SetReal(c, &vr, 1, &value));
    EXPECT_ERROR(F.ExitInitializationMode(c), substr);
    F.FreeInstance(c);
}

static void check_bad_parameters(void) {
    const fmi2ValueReference tvr[3] = {vr_ke_t, vr_ke_t + 1, vr_ke_t + 2};
    const fmi2ValueReference nvr = vr_ke_n;
    const fmi2Real times[3] = {0.0, 0.2, 0.1}; /* decreasing (equal times are a jump) */
    fmi2Integer n = 3;
    fmi2Component c;
    expect_exit_error(vr_x0, 0.1, "out of reach");
    expect_exit_error(vr_xe_period, 0.0, "xe_period");
    expect_exit_error(vr_ke_period, -1.0, "ke_period");
    expect_exit_error(vr_ke_amplitude, 50000.0, "ke_amplitude");
    expect_exit_error(vr_h_int, 0.0, "h_int");
    expect_exit_error(vr_m2, -1.0, "m2");

    c = instantiate("bad table");
    CHECK(c != NULL, "instantiate");
    if (!c) return;
    EXPECT_OK(F.EnterInitializationMode(c));
    EXPECT_OK(F.SetReal(c, tvr, 3, times));
    EXPECT_OK(F.SetInteger(c, &nvr, 1, &n));
    EXPECT_ERROR(F.ExitInitializationMode(c), "ke_t[3]");
    n = 17;
    EXPECT_OK(F.SetInteger(c, &nvr, 1, &n));
    EXPECT_ERROR(F.ExitInitializationMode(c), "ke_n = 17");
    n = 2; /* the first two rows are fine: the instance recovers */
    EXPECT_OK(F.SetInteger(c, &nvr, 1, &n));
    EXPECT_OK(F.ExitInitializationMode(c));
    F.FreeInstance(c);
}

static void check_calls(void) {
    fmi2Component c = instantiate("calls");
    const fmi2ValueReference l1 = vr_l1, n_vr = vr_xe_n, b_vr = vr_use_tip_start, bad = 999;
    const fmi2String cats[2] = {"logEvents", "logNothing"};
    fmi2Real r = 0, tau[2] = {0, 0}, out[N_OUT], t;
    fmi2Integer i = 0;
    fmi2Boolean b = 0;
    fmi2String s = NULL;
    fmi2Status status;
    int before;
    CHECK(c != NULL, "instantiate");
    if (!c) return;

    EXPECT_ERROR(F.DoStep(c, 0.0, 1e-3, fmi2True), "fmi2DoStep: Illegal call sequence");
    EXPECT_ERROR(F.GetReal(c, out_vr, 1, &r), "fmi2GetReal: Illegal call sequence");
    EXPECT_ERROR(F.ExitInitializationMode(c), "Illegal call sequence");
    EXPECT_ERROR(F.Terminate(c), "Illegal call sequence");
    EXPECT_ERROR(F.CancelStep(c), "Illegal call sequence");
    EXPECT_ERROR(F.SetDebugLogging(c, fmi2True, 2, cats), "Unknown log category");
    EXPECT_OK(F.SetDebugLogging(c, fmi2True, 1, cats));
    EXPECT_OK(F.SetupExperiment(c, fmi2True, 1e-6, 0.0, fmi2True, 0.6));
    EXPECT_OK(F.EnterInitializationMode(c));
    EXPECT_ERROR(F.SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0), "Illegal call sequence");
    EXPECT_OK(F.GetReal(c, out_vr, N_OUT, out));
    CHECK(fabs(out[4] - 0.034) < 1e-12 && fabs(out[5] - 0.025) < 1e-12,
          "outputs in initialization mode follow x0, y0");
    EXPECT_OK(F.GetInteger(c, &n_vr, 1, &i));
    EXPECT_OK(F.GetBoolean(c, &b_vr, 1, &b));
    CHECK(i == 0 && b == fmi2True, "start values of xe_n, use_tip_start");
    EXPECT_OK(F.GetString(c, NULL, 0, NULL));
    EXPECT_OK(F.SetString(c, NULL, 0, NULL));
    EXPECT_ERROR(F.GetString(c, &l1, 1, &s), "not a String variable");
    EXPECT_ERROR(F.GetReal(c, &bad, 1, &r), "Unknown value reference 999");
    EXPECT_ERROR(F.GetInteger(c, &l1, 1, &i), "(l1) is a Real variable");
    EXPECT_ERROR(F.SetBoolean(c, &bad, 1, &b), "Unknown value reference 999");
    EXPECT_ERROR(F.SetReal(c, &out_vr[4], 1, &r), "Variable x is an output");
    r = NAN;
    EXPECT_ERROR(F.SetReal(c, tau_vr, 1, &r), "Variable tau1 must be finite");
    before = n_messages;
    EXPECT_OK(F.ExitInitializationMode(c));
    CHECK(n_messages > before, "logEvents reports the initialization");
    EXPECT_OK(F.SetDebugLogging(c, fmi2False, 0, NULL));
    EXPECT_OK(F.SetDebugLogging(c, fmi2True, 1, &(fmi2String){"logStatusError"}));

    r = 0.05;
    EXPECT_ERROR(F.SetReal(c, &l1, 1, &r), "Variable l1 can only be set after instantiation");
    i = 2;
    EXPECT_ERROR(F.SetInteger(c, &n_vr, 1, &i), "Variable xe_n can only be set");
    r = INFINITY;
    EXPECT_ERROR(F.SetReal(c, &tau_vr[1], 1, &r), "Variable tau2 must be finite");
    tau[0] = 0.01;
    tau[1] = NAN;
    EXPECT_ERROR(F.SetReal(c, tau_vr, 2, tau), "tau2 must be finite");
    EXPECT_OK(F.GetReal(c, tau_vr, 2, tau));
    CHECK(tau[0] == 0.0 && tau[1] == 0.0, "a refused fmi2SetReal changes nothing");

    EXPECT_ERROR(F.DoStep(c, 0.0, 0.0, fmi2True), "Communication step size must be > 0");
    EXPECT_ERROR(F.DoStep(c, 0.0, -1e-3, fmi2True), "Communication step size must be > 0");
    EXPECT_ERROR(F.DoStep(c, 0.0, NAN, fmi2True), "Communication step size must be > 0");
    EXPECT_ERROR(F.DoStep(c, 0.5, 1e-3, fmi2True), "does not match the FMU's time");
    EXPECT_OK(F.DoStep(c, 0.0, 0.00137, fmi2True));
    EXPECT_OK(F.GetRealStatus(c, fmi2LastSuccessfulTime, &t));
    CHECK(t == 0.00137, "the FMU's time lands on currentCommunicationPoint + h");
    EXPECT_OK(F.GetBooleanStatus(c, fmi2Terminated, &b));
    CHECK(b == fmi2False, "fmi2Terminated is false");
    CHECK(F.GetStatus(c, fmi2DoStepStatus, &status) == fmi2Discard, "GetStatus discards");
    CHECK(F.GetIntegerStatus(c, fmi2DoStepStatus, &i) == fmi2Discard, "GetIntegerStatus");
    CHECK(F.GetStringStatus(c, fmi2DoStepStatus, &s) == fmi2Discard, "GetStringStatus");
    CHECK(F.GetRealStatus(c, fmi2DoStepStatus, &r) == fmi2Discard, "GetRealStatus kind");
    EXPECT_ERROR(F.GetDirectionalDerivative(c, &l1, 1, &l1, 1, &r, &r), "Not provided");
    EXPECT_ERROR(F.SetRealInputDerivatives(c, tau_vr, 1, &i, &r), "Not provided");
    EXPECT_ERROR(F.GetRealOutputDerivatives(c, out_vr, 1, &i, &r), "Not provided");

    tau[0] = 1e300;
    tau[1] = -1e300;
    EXPECT_OK(F.SetReal(c, tau_vr, 2, tau));
    EXPECT_ERROR(F.DoStep(c, t, 1e-3, fmi2True), "non-finite");
    EXPECT_OK(F.GetRealStatus(c, fmi2LastSuccessfulTime, &r));
    EXPECT_OK(F.GetReal(c, out_vr, N_OUT, out));
    CHECK(r == t && isfinite(out[0]) && isfinite(out[2]), "a rejected step leaves the state");
    tau[0] = tau[1] = 0.0;
    EXPECT_OK(F.SetReal(c, tau_vr, 2, tau));
    EXPECT_OK(F.DoStep(c, t, 1e-3, fmi2True));

    EXPECT_OK(F.Terminate(c));
    EXPECT_OK(F.GetReal(c, out_vr, N_OUT, out));
    EXPECT_ERROR(F.DoStep(c, t + 1e-3, 1e-3, fmi2True), "Illegal call sequence");
    EXPECT_ERROR(F.SetReal(c, tau_vr, 2, tau), "Illegal call sequence");
    EXPECT_OK(F.Reset(c));
    EXPECT_OK(F.EnterInitializationMode(c));
    EXPECT_OK(F.ExitInitializationMode(c));
    EXPECT_OK(F.DoStep(c, 0.0, 1e-3, fmi2True));
    check_null_arguments(c);
    F.FreeInstance(c);
}

static void check_two_instances_and_states(void) {
    enum { N = 300, K = 120 };
    static double alone[N][N_OUT], a[N][N_OUT], b[N][N_OUT], tail[N][N_OUT];
    fmi2Component c1, c2, c3;
    fmi2FMUstate st = NULL, st2 = NULL;
    size_t size = 0;
    fmi2Byte *bytes;
    int k;

    c1 = ready("alone", 0.0355);
    if (!c1) return;
    for (k = 0; k < N; k++) step(c1, k * 1e-3, alone[k]);
    F.FreeInstance(c1);

    c1 = ready("one", 0.0355);
    c2 = ready("two", 0.036);
    if (!c1 || !c2) return;
    for (k = 0; k < N; k++) {
        step(c1, k * 1e-3, a[k]);
        step(c2, k * 1e-3, b[k]);
        if (k == K - 1) EXPECT_OK(F.GetFMUstate(c1, &st));
    }
    CHECK(memcmp(alone, a, sizeof(a)) == 0, "two interleaved instances match one run alone");
    CHECK(memcmp(a, b, sizeof(a)) != 0, "the second instance follows its own wall");
    for (k = 0; k < N; k++) CHECK(a[k][8] >= 0.0, "f_e >= 0");

    EXPECT_OK(F.SetFMUstate(c1, st));
    for (k = K; k < N; k++) step(c1, k * 1e-3, tail[k]);
    CHECK(memcmp(&a[K], &tail[K], sizeof(a[0]) * (N - K)) == 0, "SetFMUstate rolls back");

    EXPECT_OK(F.SerializedFMUstateSize(c1, st, &size));
    bytes = (fmi2Byte *)malloc(size);
    EXPECT_OK(F.SerializeFMUstate(c1, st, bytes, size));
    EXPECT_OK(F.FreeFMUstate(c1, &st));
    EXPECT_ERROR(F.DeSerializeFMUstate(c2, bytes, size - 1, &st2), "bytes");
    c3 = instantiate("three");
    EXPECT_OK(F.DeSerializeFMUstate(c3, bytes, size, &st2));
    EXPECT_OK(F.SetFMUstate(c3, st2));
    for (k = K; k < N; k++) step(c3, k * 1e-3, tail[k]);
    CHECK(memcmp(&a[K], &tail[K], sizeof(a[0]) * (N - K)) == 0, "a deserialized state too");
    EXPECT_OK(F.GetFMUstate(c3, &st2)); /* overwrite the state in place */
    EXPECT_OK(F.FreeFMUstate(c3, &st2));
    bytes[0] ^= 0x5a;
    EXPECT_ERROR(F.DeSerializeFMUstate(c3, bytes, size, &st2), "not a state serialized");
    free(bytes);
    F.FreeInstance(c1);
    F.FreeInstance(c2);
    F.FreeInstance(c3);
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* The bench's wall from a table: "rows16" puts 16 rows of (60) over 0..10 s into xe_t, xe_v;
   anything else is an xe_table_file to read. The sinusoid is off, d_e = 5 as in ready(). */
static fmi2Component ready_table(const char *name, const char *table) {
    const fmi2ValueReference vr[3] = {vr_xe_offset, vr_xe_amplitude, vr_d_e};
    const fmi2Real v[3] = {0.0, 0.0, 5.0};
    const fmi2ValueReference file_vr = vr_xe_table_file, n_vr = vr_xe_n;
    fmi2Component c = instantiate(name);
    if (!c) return NULL;
    EXPECT_OK(F.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    EXPECT_OK(F.EnterInitializationMode(c));
    EXPECT_OK(F.SetReal(c, vr, 3, v));
    if (strcmp(table, "rows16") == 0) {
        fmi2Integer n = 16;
        int i;
        for (i = 0; i < 16; i++) {
            fmi2ValueReference tv[2] = {vr_xe_t + i, vr_xe_v + i};
            fmi2Real x[2];
            x[0] = i * 10.0 / 15.0;
            x[1] = 0.0375 + 0.004 * sin(2.0 * 3.141592653589793 * (x[0] - 0.0833) / (2.0 / 3.0));
            EXPECT_OK(F.SetReal(c, tv, 2, x));
        }
        EXPECT_OK(F.SetInteger(c, &n_vr, 1, &n));
    } else {
        EXPECT_OK(F.SetString(c, &file_vr, 1, &table));
    }
    if (F.ExitInitializationMode(c) != fmi2OK) {
        fprintf(stderr, "bench: %s\n", last_msg);
        F.FreeInstance(c);
        return NULL;
    }
    return c;
}

static int bench(long n, const char *table) {
    double out[N_OUT], tau[2] = {0.0058, 0.0035}, t0, t1, sum = 0;
    long k;
    fmi2Component c = table ? ready_table("bench", table) : ready("bench", 0.0375);
    if (!c) return 1;
    t0 = now();
    for (k = 0; k < n; k++) {
        F.SetReal(c, tau_vr, 2, tau);
        if (F.DoStep(c, k * 1e-3, 1e-3, fmi2True) != fmi2OK) return 1;
        F.GetReal(c, out_vr, N_OUT, out);
        sum += out[4];
    }
    t1 = now();
    printf("c_us_per_step %.6g\n", (t1 - t0) / n * 1e6);
    printf("checksum %.17g\n", sum);
    F.FreeInstance(c);
    return 0;
}

/* ---------------------------------------------------------------- replay (the fuzzer's sample) */

#define N_SLOTS 3

typedef struct {
    fmi2Component c;
    fmi2FMUstate slots[N_SLOTS];
    unsigned char *blobs[N_SLOTS];
    size_t blob_len[N_SLOTS];
} Replay;

static double now_of(fmi2Component c) {
    fmi2Real t = 0.0;
    return F.GetRealStatus(c, fmi2LastSuccessfulTime, &t) == fmi2OK ? t : 0.0;
}

static void replay_free(Replay *r) {
    int s;
    for (s = 0; s < N_SLOTS; s++) {
        if (r->slots[s]) F.FreeFMUstate(r->c, &r->slots[s]);
        free(r->blobs[s]);
        r->blobs[s] = NULL;
        r->blob_len[s] = 0;
    }
    F.FreeInstance(r->c);
    r->c = NULL;
}

/* The bytes of slot s (or 64 zero bytes if none were serialized), in a new buffer. */
static unsigned char *blob_copy(const Replay *r, int s, size_t *len) {
    size_t n = r->blobs[s] ? r->blob_len[s] : 64;
    unsigned char *b = (unsigned char *)calloc(n ? n : 1, 1);
    if (b && r->blobs[s]) memcpy(b, r->blobs[s], n);
    *len = n;
    return b;
}

/* One call; returns its status (-1: none), or -2 for a line it does not know. */
static int replay_line(Replay *r, char *line) {
    static const fmi2String guid_bad = "{bad}";
    char op[16], a0[64], a1[64];
    int n = 0, i;
    fmi2ValueReference vr;
    fmi2Real buf[8] = {0};
    op[0] = a0[0] = a1[0] = '\0';
    if (sscanf(line, "%15s %63s %63s%n", op, a0, a1, &n) < 1) return -1;
    if (strcmp(op, "inst") == 0) {
        r->c = F.Instantiate("fuzz", strcmp(a0, "me") == 0 ? fmi2ModelExchange : fmi2CoSimulation,
                             strcmp(a1, "1") == 0 ? MODEL_GUID : guid_bad, "file:///tmp",
                             &callbacks, fmi2False, fmi2False);
        return -1;
    }
    if (strcmp(op, "setup") == 0) return F.SetupExperiment(r->c, 0, 0.0, strtod(a0, NULL), 0, 0.0);
    if (strcmp(op, "enter") == 0) return F.EnterInitializationMode(r->c);
    if (strcmp(op, "exit") == 0) return F.ExitInitializationMode(r->c);
    if (strcmp(op, "term") == 0) return F.Terminate(r->c);
    if (strcmp(op, "reset") == 0) return F.Reset(r->c);
    if (strcmp(op, "eem") == 0) return F.EnterEventMode(r->c);
    if (strcmp(op, "ect") == 0) return F.EnterContinuousTimeMode(r->c);
    if (strcmp(op, "setr") == 0 || strcmp(op, "seti") == 0 || strcmp(op, "setb") == 0) {
        vr = (fmi2ValueReference)strtoul(a0, NULL, 10);
        if (op[3] == 'r') {
            fmi2Real v = strtod(a1, NULL);
            return F.SetReal(r->c, &vr, 1, &v);
        } else {
            fmi2Integer v = (fmi2Integer)strtol(a1, NULL, 10);
            return op[3] == 'i' ? F.SetInteger(r->c, &vr, 1, &v) : F.SetBoolean(r->c, &vr, 1, &v);
        }
    }
    if (strcmp(op, "getr") == 0 || strcmp(op, "geti") == 0 || strcmp(op, "getb") == 0 ||
        strcmp(op, "gets") == 0) {
        fmi2Real rv;
        fmi2Integer iv;
        fmi2String sv = NULL;
        vr = (fmi2ValueReference)strtoul(a0, NULL, 10);
        switch (op[3]) {
        case 'r': return F.GetReal(r->c, &vr, 1, &rv);
        case 'i': return F.GetInteger(r->c, &vr, 1, &iv);
        case 'b': return F.GetBoolean(r->c, &vr, 1, &iv);
        default: return F.GetString(r->c, &vr, 1, &sv);
        }
    }
    if (strcmp(op, "nullr") == 0) {
        vr = vr_q1;
        return F.GetReal(r->c, &vr, 1, NULL);
    }
    if (strcmp(op, "step") == 0) {
        double t = strcmp(a0, "cur") == 0 ? now_of(r->c) : strtod(a0, NULL);
        return F.DoStep(r->c, t, strtod(a1, NULL), fmi2True);
    }
    if (strcmp(op, "gstate") == 0) return F.GetFMUstate(r->c, &r->slots[atoi(a0) % N_SLOTS]);
    if (strcmp(op, "sstate") == 0) return F.SetFMUstate(r->c, r->slots[atoi(a0) % N_SLOTS]);
    if (strcmp(op, "fstate") == 0) return F.FreeFMUstate(r->c, &r->slots[atoi(a0) % N_SLOTS]);
    if (strcmp(op, "ser") == 0) {
        int s = atoi(a0) % N_SLOTS, st;
        size_t size = 0;
        st = F.SerializedFMUstateSize(r->c, r->slots[s], &size);
        if (st == fmi2OK) {
            unsigned char *b = (unsigned char *)malloc(size ? size : 1);
            st = F.SerializeFMUstate(r->c, r->slots[s], (fmi2Byte *)b, size);
            if (st == fmi2OK) {
                free(r->blobs[s]);
                r->blobs[s] = b;
                r->blob_len[s] = size;
            } else {
                free(b);
            }
        }
        return st;
    }
    if (strcmp(op, "deser") == 0 || strcmp(op, "deseri") == 0) {
        int s = atoi(a0) % N_SLOTS, st;
        size_t len;
        unsigned char *b = blob_copy(r, s, &len);
        if (!b) return -1;
        if (op[5] == 'i') {
            long off = strtol(a1, NULL, 10), v = 0;
            sscanf(line + n, "%ld", &v);
            if (off >= 0 && (size_t)off + 4 <= len) {
                unsigned long u = (unsigned long)v & 0xFFFFFFFFul;
                for (i = 0; i < 4; i++) b[off + i] = (unsigned char)(u >> (8 * i));
            }
        } else {
            long trunc = strtol(a1, NULL, 10);
            int k = 0, used = 0, off, x;
            char *p = line + n;
            sscanf(p, "%d%n", &k, &used);
            p += used;
            for (i = 0; i < k && sscanf(p, "%d %d%n", &off, &x, &used) == 2; i++, p += used)
                if (off >= 0 && (size_t)off < len) b[off] ^= (unsigned char)x;
            if (trunc >= 0 && (size_t)trunc < len) len = (size_t)trunc;
        }
        st = F.DeSerializeFMUstate(r->c, (const fmi2Byte *)b, len, &r->slots[s]);
        free(b);
        return st;
    }
    if (strcmp(op, "settime") == 0) return F.SetTime(r->c, strtod(a0, NULL));
    if (strcmp(op, "setx") == 0) {
        char *p = line;
        int used = 0;
        size_t nx = (size_t)strtoul(a0, NULL, 10);
        sscanf(p, "%*s %*s%n", &used);
        p += used;
        for (i = 0; i < 4; i++) buf[i] = strtod(p, &p);
        return F.SetContinuousStates(r->c, buf, nx);
    }
    if (strcmp(op, "getdx") == 0) return F.GetDerivatives(r->c, buf, strtoul(a0, NULL, 10));
    if (strcmp(op, "getz") == 0) return F.GetEventIndicators(r->c, buf, strtoul(a0, NULL, 10));
    if (strcmp(op, "getx") == 0) return F.GetContinuousStates(r->c, buf, strtoul(a0, NULL, 10));
    if (strcmp(op, "getnom") == 0)
        return F.GetNominalsOfContinuousStates(r->c, buf, strtoul(a0, NULL, 10));
    if (strcmp(op, "nds") == 0) {
        fmi2EventInfo info;
        return F.NewDiscreteStates(r->c, &info);
    }
    if (strcmp(op, "cis") == 0) {
        fmi2Boolean e, t;
        return F.CompletedIntegratorStep(r->c, fmi2True, &e, &t);
    }
    if (strcmp(op, "log") == 0) {
        fmi2String cat = a1;
        if (strcmp(a1, "-") == 0) return F.SetDebugLogging(r->c, atoi(a0), 0, NULL);
        return F.SetDebugLogging(r->c, atoi(a0), 1, &cat);
    }
    if (strcmp(op, "status") == 0) {
        fmi2StatusKind kind = (fmi2StatusKind)atoi(a1);
        fmi2Status sv;
        fmi2Real rv;
        fmi2Integer iv;
        fmi2Boolean bv;
        fmi2String strv;
        switch (atoi(a0)) {
        case 0: return F.GetStatus(r->c, kind, &sv);
        case 1: return F.GetRealStatus(r->c, kind, &rv);
        case 2: return F.GetIntegerStatus(r->c, kind, &iv);
        case 3: return F.GetBooleanStatus(r->c, kind, &bv);
        default: return F.GetStringStatus(r->c, kind, &strv);
        }
    }
    if (strcmp(op, "free") == 0) {
        replay_free(r);
        return -1;
    }
    return -2;
}

/* Plays every sequence of the file; a status that is no fmi2Status, Fatal or Pending, or an
   unknown line, is a failure. */
static int replay(const char *path, int print_statuses) {
    char line[4096];
    Replay r;
    long n_seq = 0, n_calls = 0, bad = 0, lineno = 0;
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        return 2;
    }
    memset(&r, 0, sizeof(r));
    while (fgets(line, sizeof(line), f)) {
        int st;
        lineno++;
        line[strcspn(line, "\n")] = '\0';
        if (strcmp(line, "end") == 0) {
            if (r.c) replay_free(&r); /* a sequence without its own free */
            memset(&r, 0, sizeof(r));
            n_seq++;
            continue;
        }
        st = replay_line(&r, line);
        n_calls++;
        if (print_statuses) printf("%d\n", st);
        if (st == -2 || st < -2 || st > fmi2Error) {
            bad++;
            fprintf(stderr, "FAIL line %ld: %s -> %d\n", lineno, line, st);
        }
    }
    fclose(f);
    if (!print_statuses) printf("replay: %ld sequences, %ld calls, %ld bad\n", n_seq, n_calls, bad);
    return bad != 0;
}

int main(int argc, char **argv) {
    void *lib;
    int rc = 0;
    if (argc < 3) {
        fprintf(stderr, "usage: %s FingerPlant.so check | bench N [rows16 | TABLE_FILE] | replay FILE"
                " | statuses FILE\n", argv[0]);
        return 2;
    }
    lib = load_plant(argv[1]);
    if (!lib) return 2;
    if ((strcmp(argv[2], "replay") == 0 || strcmp(argv[2], "statuses") == 0) && argc > 3) {
        rc = replay(argv[3], argv[2][0] == 's');
    } else if (strcmp(argv[2], "bench") == 0) {
        rc = bench(argc > 3 ? atol(argv[3]) : 10000, argc > 4 ? argv[4] : NULL);
    } else {
        check_instantiate();
        check_null_instance();
        check_calls();
        check_bad_parameters();
        check_two_instances_and_states();
        printf("harness: %d checks, %d failures\n", checks, failures);
        rc = failures != 0;
    }
    dlclose(lib);
    return rc;
}
