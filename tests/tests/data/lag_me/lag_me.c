/* A first-order lag with a step input, as an OpenModelica-style model-exchange
 * FMU (FMI 2.0): M v' + B v = f, f = 0 before t_step and F from t_step on, the
 * switch a state event on the indicator z = t - t_step (as a Modelica tool
 * exports `if time >= t_step then F else 0`). No directional derivatives (the
 * master differentiates). Closed form: v = 0 before t_step, then
 * v = (F / B) (1 - exp(-(B / M) (t - t_step))).
 * With the Boolean parameter strict_stop (Boolean value reference 0) it is
 * strict about the stop time, as FMI 2.0.4 allows (section 2.1.6): told one by
 * fmi2SetupExperiment, it refuses fmi2SetTime after it (an importer whose solver
 * evaluates past the stop time fails on it; fmpy's CVode does).
 * tests/tests/model_exchange.rs compiles it with cc; types in ../fmi2_me_types.h. */
#include <stdlib.h>
#include <string.h>

#include "fmi2_me_types.h"

/* Value references: 0 M, 1 B, 2 F, 3 t_step, 4 v, 5 der(v), 6 f. */
enum { N_VR = 7 };
typedef struct { double t; double v[N_VR]; int stop_defined, strict; double stop; } Model;
#define M ((Model *)c)
#define V (M->v)

static void derive(Model *m) { m->v[5] = (m->v[6] - m->v[1] * m->v[4]) / m->v[0]; }

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return 0; }
fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String res, const void *cb, fmi2Boolean vis, fmi2Boolean log) {
    Model *m = calloc(1, sizeof(Model));
    if (m) {
        static const double start[N_VR] = {1, 10, 10, 0.1, 0, 0, 0};
        memcpy(m->v, start, sizeof start);
    }
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real t1) {
    M->t = t0;
    M->stop_defined = sd;
    M->stop = t1;
    return 0;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    V[6] = M->t >= V[3] ? V[2] : 0.0;
    derive(M);
    return 0;
}
fmi2Status fmi2Terminate(fmi2Component c) { return 0; }
fmi2Status fmi2Reset(fmi2Component c) { return 3; }
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    derive(M);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VR) return 3;
        v[i] = V[vr[i]];
    }
    return 0;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] > 3) return 3; /* parameters only */
        V[vr[i]] = v[i];
    }
    return 0;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { return n ? 3 : 0; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return 3;
        v[i] = M->strict;
    }
    return 0;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? 3 : 0; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? 3 : 0; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return 3; /* strict_stop, the one Boolean */
        M->strict = v[i] != 0;
    }
    return 0;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? 3 : 0; }
fmi2Status fmi2EnterEventMode(fmi2Component c) { return 0; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) {
    memset(e, 0, sizeof *e);
    V[6] = M->t >= V[3] ? V[2] : 0.0;
    return 0;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return 0; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enter, fmi2Boolean *term) {
    *enter = 0;
    *term = 0;
    return 0;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    if (M->strict && M->stop_defined && t > M->stop + 1e-12 * (M->stop > 1 ? M->stop : 1)) return 3; /* past the stop time */
    M->t = t;
    return 0;
}
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    if (n != 1) return 3;
    V[4] = x[0];
    return 0;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    if (n != 1) return 3;
    x[0] = V[4];
    return 0;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    if (n != 1) return 3;
    derive(M);
    dx[0] = V[5];
    return 0;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    if (n != 1) return 3;
    z[0] = M->t - V[3];
    return 0;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    for (size_t i = 0; i < n; i++) x[i] = 1.0;
    return 0;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[], size_t nz, const fmi2Real dz[], fmi2Real du[]) { return 3; }
/* FMU states: a copy of the model. */
fmi2Status fmi2GetFMUstate(fmi2Component c, void **s) {
    if (!*s) *s = malloc(sizeof(Model));
    if (!*s) return 3;
    memcpy(*s, c, sizeof(Model));
    return 0;
}
fmi2Status fmi2SetFMUstate(fmi2Component c, void *s) {
    if (!s) return 3;
    memcpy(c, s, sizeof(Model));
    return 0;
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, void **s) {
    free(*s);
    *s = NULL;
    return 0;
}
/* Serialization is not offered (canSerializeFMUstate is false); fmpy binds the symbols. */
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, void *s, size_t *size) { return 3; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, void *s, char bytes[], size_t size) { return 3; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const char bytes[], size_t size, void **s) { return 3; }
