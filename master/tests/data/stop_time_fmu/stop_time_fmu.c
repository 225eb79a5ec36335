/* A co-simulation FMU (FMI 2.0) that misbehaves as OpenModelica 1.13's
 * co-simulation FMUs do: when fmi2SetupExperiment announces a stop time, its
 * first fmi2DoStep integrates all the way to that stop time (and later steps
 * find nothing left to do); without one it integrates step by step.
 * Compiled by master/tests/failure_reasons.rs with cc.
 *
 * The model: x' = -x, x(t0) = 1 (output x, value reference 0), integrated
 * exactly (x <- x exp(-h)), so a correct run has x(t) = exp(-(t - t0)).
 * fmi2GetRealStatus(fmi2LastSuccessfulTime) answers the FMU's own time.
 *
 * Built with -DWITH_DEPENDENCY it also calls cosim_test_dependency() of a
 * separate shared library, so that the FMU's library cannot be loaded once
 * that library is gone (the missing-dependency test). */
#include <math.h>
#include <stdlib.h>

typedef void *fmi2Component;
typedef int fmi2Status; /* 0 OK, 3 error */
typedef int fmi2Boolean;
typedef unsigned int fmi2ValueReference;

#ifdef WITH_DEPENDENCY
double cosim_test_dependency(void);
#define RATE cosim_test_dependency()
#else
#define RATE 1.0
#endif

typedef struct { double t, stop, x; int stop_defined; } Model;
#define M ((Model *)c)

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const char *const cat[]) { return 0; }
fmi2Component fmi2Instantiate(const char *name, int type, const char *guid, const char *res, const void *cb, fmi2Boolean vis, fmi2Boolean log) {
    Model *m = calloc(1, sizeof(Model));
    if (m) m->x = 1.0;
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, double tol, double t0, fmi2Boolean sd, double t1) {
    M->t = t0;
    M->stop_defined = sd;
    M->stop = t1;
    return 0;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return 0; }
fmi2Status fmi2Terminate(fmi2Component c) { return 0; }
fmi2Status fmi2Reset(fmi2Component c) { M->t = 0; M->x = 1.0; return 0; }
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, double v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return 3;
        v[i] = M->x;
    }
    return 0;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const double v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, int v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const int v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const char *v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const char *const v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2DoStep(fmi2Component c, double t, double h, fmi2Boolean noSetPrior) {
    /* OpenModelica 1.13: with a stop time announced, the solver runs to it at once. */
    double target = M->stop_defined ? M->stop : t + h;
    if (target > M->t) {
        M->x *= exp(-RATE * (target - M->t));
        M->t = target;
    }
    return 0;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return 3; }
fmi2Status fmi2GetStatus(fmi2Component c, int kind, fmi2Status *v) { return 3; }
fmi2Status fmi2GetRealStatus(fmi2Component c, int kind, double *v) {
    if (kind != 2) return 3; /* fmi2LastSuccessfulTime */
    *v = M->t;
    return 0;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, int kind, int *v) { return 3; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, int kind, fmi2Boolean *v) { return 3; }
fmi2Status fmi2GetStringStatus(fmi2Component c, int kind, const char **v) { return 3; }
