/* A co-simulation FMU (FMI 2.0) whose Real and Integer variables share value
 * references (Real: 0 x input, 1 y output; Integer: 0 n input, 1 m output), as FMUs
 * from Dymola and other tools number each base type on its own. y = 2 x + n,
 * m = n + 1 (direct feedthrough, no state). tests/tests/shared_value_references.rs
 * compiles it with cc. The FMI 2.0 types are declared in ../fmi2_me_types.h. */
#include <stdlib.h>
#include <string.h>

#include "fmi2_me_types.h"

typedef struct { double t, x; int n; } Model;
#define M ((Model *)c)

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return 0; }
fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid, fmi2String res, const void *cb, fmi2Boolean vis, fmi2Boolean log) {
    return calloc(1, sizeof(Model));
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real t1) { M->t = t0; return 0; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return 0; }
fmi2Status fmi2Terminate(fmi2Component c) { return 0; }
fmi2Status fmi2Reset(fmi2Component c) { return 3; }
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = M->x;
        else if (vr[i] == 1) v[i] = 2.0 * M->x + M->n;
        else return 3;
    }
    return 0;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return 3; /* x is the one Real input */
        M->x = v[i];
    }
    return 0;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = M->n;
        else if (vr[i] == 1) v[i] = M->n + 1;
        else return 3;
    }
    return 0;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return 3; /* n is the one Integer input */
        M->n = v[i];
    }
    return 0;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? 3 : 0; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? 3 : 0; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? 3 : 0; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? 3 : 0; }
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) { M->t = t + h; return 0; }
fmi2Status fmi2CancelStep(fmi2Component c) { return 3; }
fmi2Status fmi2GetStatus(fmi2Component c, int kind, fmi2Status *s) { return 3; }
fmi2Status fmi2GetRealStatus(fmi2Component c, int kind, fmi2Real *v) { return 3; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, int kind, fmi2Boolean *v) { return 3; }
