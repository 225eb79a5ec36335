/* A model-exchange FMU (FMI 2.0) that fails on purpose, for the isolation
 * tests (master/tests/isolation.rs compiles it with cc): x' = -x + u,
 * x(t0) = 1 (so x(t) = exp(-(t - t0)) with u = 0).
 * - crash_time >= 0: fmi2GetDerivatives from that time on crashes as
 *   crash_kind says (1 segfault, 2 abort, 3 hang);
 * - fail_restore = 1: fmi2SetFMUstate returns fmi2Error (and changes nothing);
 * - a set of more than 100 Reals (a malformed call) never returns: a unit
 *   stuck in a call while the master goes on writing to its host;
 * - built with -DABORT_IN_CONSTRUCTOR, the library's constructor calls
 *   abort(): loading the library kills the process that loads it.
 * The C types are written after the FMI 2.0.4 standard (sections 2.1, 3.2). */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status; /* 0 OK, 3 Error */
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged, nextEventTimeDefined;
    double nextEventTime;
} fmi2EventInfo;

#ifdef ABORT_IN_CONSTRUCTOR
__attribute__((constructor)) static void abort_on_load(void) { abort(); }
#endif

/* Reals: 0 x, 1 der(x), 2 u, 3 crash_time; Integers: 0 crash_kind, 1 fail_restore. */
typedef struct { double t, r[4]; int i[2]; } Model;
#define M ((Model *)c)

static void crash(int kind) {
    if (kind == 1) *(volatile int *)0 = 0; /* a real fault: raise() would be caught by the host's handler */
    if (kind == 2) abort();
    for (;;) sleep(1);
}

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return 0; }
fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String res, const void *cb, fmi2Boolean vis, fmi2Boolean log) {
    Model *m = calloc(1, sizeof(Model));
    if (m) {
        m->r[0] = 1.0;
        m->r[3] = -1.0;
        m->i[0] = 1;
    }
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, double tol, double t0, fmi2Boolean sd, double t1) {
    M->t = t0;
    return 0;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return 0; }
fmi2Status fmi2Terminate(fmi2Component c) { return 0; }
fmi2Status fmi2Reset(fmi2Component c) { return 3; }
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, double v[]) {
    M->r[1] = -M->r[0] + M->r[2];
    for (size_t k = 0; k < n; k++) {
        if (vr[k] > 3) return 3;
        v[k] = M->r[vr[k]];
    }
    return 0;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const double v[]) {
    if (n > 100) crash(3);
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != 2 && vr[k] != 3) return 3;
        M->r[vr[k]] = v[k];
    }
    return 0;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, int v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] > 1) return 3;
        v[k] = M->i[vr[k]];
    }
    return 0;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const int v[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] > 1) return 3;
        M->i[vr[k]] = v[k];
    }
    return 0;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, int v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const int v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n == 0 ? 0 : 3; }
fmi2Status fmi2EnterEventMode(fmi2Component c) { return 0; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) {
    memset(e, 0, sizeof *e);
    return 0;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return 0; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_set, fmi2Boolean *enter, fmi2Boolean *term) {
    *enter = 0;
    *term = 0;
    return 0;
}
fmi2Status fmi2SetTime(fmi2Component c, double t) {
    M->t = t;
    return 0;
}
fmi2Status fmi2SetContinuousStates(fmi2Component c, const double x[], size_t n) {
    if (n != 1) return 3;
    M->r[0] = x[0];
    return 0;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, double dx[], size_t n) {
    if (n != 1) return 3;
    if (M->r[3] >= 0 && M->t >= M->r[3]) crash(M->i[0]);
    dx[0] = -M->r[0] + M->r[2];
    return 0;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, double z[], size_t n) { return n == 0 ? 0 : 3; }
fmi2Status fmi2GetContinuousStates(fmi2Component c, double x[], size_t n) {
    if (n != 1) return 3;
    x[0] = M->r[0];
    return 0;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, double x[], size_t n) {
    if (n != 1) return 3;
    x[0] = 1.0;
    return 0;
}
fmi2Status fmi2GetFMUstate(fmi2Component c, void **s) {
    if (!*s) *s = malloc(sizeof(Model));
    if (!*s) return 3;
    memcpy(*s, c, sizeof(Model));
    return 0;
}
fmi2Status fmi2SetFMUstate(fmi2Component c, void *s) {
    if (M->i[1]) return 3;
    memcpy(c, s, sizeof(Model));
    return 0;
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, void **s) {
    free(*s);
    *s = NULL;
    return 0;
}
