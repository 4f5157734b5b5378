/* Steps the FingerPlant binary for a fixed torque sequence and prints its outputs, so that the
   same program, built for linux64 (dlopen) and for win64 (mingw-w64, LoadLibrary, run under
   wine), shows whether the two binaries of one FMU give the same numbers (tests/test_win64_wine.py).

   usage: step_harness LIBRARY GUID RESOURCE_URI N_STEPS VR_TAU1 VR_TAU2 VR_OUT...

   The torques come from a joint PD law towards the posture whose tip is at (0.040, 0.025) m, 2.5 mm
   beyond the default wall, with a setpoint change at 0.25 s: +, -, * only, no libm call here, so
   any difference in the printed outputs comes from the plant binaries. Each line is the step's end time and the
   outputs in C99 hex floats (%a): exact, whatever either C library's decimal printing does. */

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef _WIN32
#include <windows.h>
#define OPEN(path) ((void *)LoadLibraryA(path))
#define SYMBOL(lib, name) ((void *)GetProcAddress((HMODULE)(lib), name))
#else
#include <dlfcn.h>
#define OPEN(path) dlopen(path, RTLD_NOW | RTLD_LOCAL)
#define SYMBOL(lib, name) dlsym(lib, name)
#endif

#include "fmi2Functions.h"

#define MAX_OUT 32

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list args;
    (void)env, (void)name, (void)category;
    fprintf(stderr, "[status %d] ", (int)status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

#define GET(var, type, name)                                                                       \
    type *var;                                                                                     \
    *(void **)(&var) = SYMBOL(lib, name);                                                          \
    if (!var) {                                                                                    \
        fprintf(stderr, "missing symbol %s\n", name);                                             \
        return 2;                                                                                  \
    }

int main(int argc, char **argv) {
    if (argc < 8 || argc - 7 > MAX_OUT) {
        fprintf(stderr, "usage: %s LIBRARY GUID RESOURCE_URI N_STEPS VR_TAU1 VR_TAU2 VR_OUT...\n",
                argv[0]);
        return 2;
    }
    void *lib = OPEN(argv[1]);
    if (!lib) {
        fprintf(stderr, "cannot load %s\n", argv[1]);
        return 2;
    }
    GET(instantiate, fmi2InstantiateTYPE, "fmi2Instantiate")
    GET(setup, fmi2SetupExperimentTYPE, "fmi2SetupExperiment")
    GET(enter, fmi2EnterInitializationModeTYPE, "fmi2EnterInitializationMode")
    GET(exit_init, fmi2ExitInitializationModeTYPE, "fmi2ExitInitializationMode")
    GET(set_real, fmi2SetRealTYPE, "fmi2SetReal")
    GET(get_real, fmi2GetRealTYPE, "fmi2GetReal")
    GET(do_step, fmi2DoStepTYPE, "fmi2DoStep")
    GET(terminate, fmi2TerminateTYPE, "fmi2Terminate")
    GET(free_instance, fmi2FreeInstanceTYPE, "fmi2FreeInstance")
    /* q_ref of the tip at (0.040, 0.025) m (inverse kinematics, flexed branch), in radians */
    const double q_ref[2] = {1.3362637815565106, -1.9022276891677825};
    const double kp = 0.5, kd = 0.005; /* N.m/rad, N.m.s/rad: about 100 rad/s, damping 0.5 */

    long n_steps = strtol(argv[4], NULL, 10);
    fmi2ValueReference vr_tau[2] = {(fmi2ValueReference)strtoul(argv[5], NULL, 10),
                                    (fmi2ValueReference)strtoul(argv[6], NULL, 10)};
    size_t n_out = (size_t)(argc - 7);
    fmi2ValueReference vr_out[MAX_OUT]; /* q1, q2, dq1, dq2 first (the PD law reads them) */
    for (size_t i = 0; i < n_out; i++) vr_out[i] = (fmi2ValueReference)strtoul(argv[7 + i], NULL, 10);

    const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("harness", fmi2CoSimulation, argv[2], argv[3], &callbacks,
                                  fmi2False, fmi2False);
    if (!c) return 3;
    const double h = 0.001; /* exact multiples below: t = n * h computed as n / 1000.0 */
    if (setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning || enter(c) > fmi2Warning ||
        exit_init(c) > fmi2Warning)
        return 3;
    double out[MAX_OUT];
    if (n_out < 4 || get_real(c, vr_out, n_out, out) > fmi2Warning) return 3;
    for (long n = 0; n < n_steps; n++) {
        double press = n < 250 ? 1.0 : 0.5; /* half the push from 0.25 s */
        fmi2Real tau[2];
        for (int j = 0; j < 2; j++) tau[j] = press * kp * (q_ref[j] - out[j]) - kd * out[2 + j];
        double t = (double)n / 1000.0;
        if (set_real(c, vr_tau, 2, tau) > fmi2Warning || do_step(c, t, h, fmi2True) > fmi2Warning ||
            get_real(c, vr_out, n_out, out) > fmi2Warning) {
            fprintf(stderr, "step %ld failed\n", n);
            return 4;
        }
        printf("%a", (double)(n + 1) / 1000.0);
        for (size_t i = 0; i < n_out; i++) printf(" %a", out[i]);
        putchar('\n');
    }
    terminate(c);
    free_instance(c);
    return 0;
}
