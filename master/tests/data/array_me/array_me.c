/* An FMI 3.0 model-exchange FMU with array states, for the directional
 * derivative tests (master/tests/model_exchange.rs compiles it with cc):
 * x' = A x + u, y = x + u, x and u of 2 elements, A 2 x 2 (row-major, start
 * [[-1, 1], [0, -2]]), x(0) = (1, 1). Its fmi3GetDirectionalDerivative takes
 * the arrays whole, seed and sensitivity serialized over their elements
 * (FMI 3.0.2 section 2.2.11), and returns fmi3Error when nSeed or
 * nSensitivity is not the number of values of its knowns or unknowns: a
 * master that passes elements as variables fails here.
 * Value references: 0 time, 1 A (4 values), 2 x, 3 der(x), 4 u, 5 y.
 * The C types are written after the FMI 3.0.2 standard (section 2.2). */
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi3Instance;
typedef uint32_t fmi3ValueReference;
typedef int fmi3Status; /* 0 OK, 3 Error */
typedef const char *fmi3String;
typedef const uint8_t *fmi3Binary;

enum { OK = 0, ERROR = 3 };
enum { VR_TIME, VR_A, VR_X, VR_DER_X, VR_U, VR_Y };

typedef struct { double t, A[4], x[2], u[2]; } Model;
#define M ((Model *)inst)

/* The number of values of variable `vr` (0: no such variable). */
static size_t size_of(fmi3ValueReference vr) {
    switch (vr) {
    case VR_TIME: return 1;
    case VR_A: return 4;
    case VR_X: case VR_DER_X: case VR_U: case VR_Y: return 2;
    default: return 0;
    }
}

static void der_x(const Model *m, double dx[2]) {
    for (int i = 0; i < 2; i++) dx[i] = m->A[2 * i] * m->x[0] + m->A[2 * i + 1] * m->x[1] + m->u[i];
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res, bool visible, bool logging, void *env, void *log) {
    Model *m = calloc(1, sizeof(Model));
    if (m) {
        const double A[4] = {-1, 1, 0, -2};
        memcpy(m->A, A, sizeof A);
        m->x[0] = m->x[1] = 1;
    }
    return m;
}
void fmi3FreeInstance(fmi3Instance inst) { free(inst); }
fmi3Status fmi3EnterInitializationMode(fmi3Instance inst, bool tolDefined, double tol, double t0, bool stopDefined, double t1) {
    M->t = t0;
    return OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance inst) { return OK; }
fmi3Status fmi3Terminate(fmi3Instance inst) { return OK; }
fmi3Status fmi3EnterEventMode(fmi3Instance inst) { return OK; }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance inst) { return OK; }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance inst, bool *needUpdate, bool *terminate, bool *nominalsChanged, bool *valuesChanged, bool *nextDefined, double *next) {
    *needUpdate = *terminate = *nominalsChanged = *valuesChanged = *nextDefined = false;
    *next = 0;
    return OK;
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance inst, bool noSetPrior, bool *enterEventMode, bool *terminate) {
    *enterEventMode = *terminate = false;
    return OK;
}
fmi3Status fmi3SetTime(fmi3Instance inst, double t) {
    M->t = t;
    return OK;
}
fmi3Status fmi3SetContinuousStates(fmi3Instance inst, const double x[], size_t nx) {
    if (nx != 2) return ERROR;
    memcpy(M->x, x, sizeof M->x);
    return OK;
}
fmi3Status fmi3GetContinuousStates(fmi3Instance inst, double x[], size_t nx) {
    if (nx != 2) return ERROR;
    memcpy(x, M->x, sizeof M->x);
    return OK;
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance inst, double dx[], size_t nx) {
    if (nx != 2) return ERROR;
    der_x(M, dx);
    return OK;
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance inst, double nominals[], size_t nx) {
    if (nx != 2) return ERROR;
    nominals[0] = nominals[1] = 1;
    return OK;
}
fmi3Status fmi3GetEventIndicators(fmi3Instance inst, double z[], size_t nz) { return nz == 0 ? OK : ERROR; }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance inst, size_t *nz) {
    *nz = 0;
    return OK;
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance inst, size_t *nx) {
    *nx = 2;
    return OK;
}

/* Float64 get and set, arrays whole and serialized (FMI 3.0.2 section 2.2.6.2). */
fmi3Status fmi3GetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, double v[], size_t nv) {
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        size_t n = size_of(vr[i]);
        if (n == 0 || k + n > nv) return ERROR;
        double dx[2];
        der_x(M, dx);
        const double *src = vr[i] == VR_TIME ? &M->t : vr[i] == VR_A ? M->A : vr[i] == VR_X ? M->x : vr[i] == VR_DER_X ? dx : vr[i] == VR_U ? M->u : NULL;
        if (vr[i] == VR_Y) {
            v[k] = M->x[0] + M->u[0];
            v[k + 1] = M->x[1] + M->u[1];
        } else {
            memcpy(v + k, src, n * sizeof(double));
        }
        k += n;
    }
    return k == nv ? OK : ERROR;
}
fmi3Status fmi3SetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const double v[], size_t nv) {
    size_t k = 0;
    for (size_t i = 0; i < nvr; i++) {
        size_t n = size_of(vr[i]);
        if ((vr[i] != VR_A && vr[i] != VR_U) || k + n > nv) return ERROR;
        memcpy(vr[i] == VR_A ? M->A : M->u, v + k, n * sizeof(double));
        k += n;
    }
    return k == nv ? OK : ERROR;
}

/* d(der_x, y) / d(x, u): der_x by x is A, by u the identity; y by x and by u the identity. */
static double partial(const Model *m, fmi3ValueReference unknown, size_t i, fmi3ValueReference known, size_t j) {
    if (unknown == VR_DER_X && known == VR_X) return m->A[2 * i + j];
    if ((unknown == VR_DER_X || unknown == VR_Y) && (known == VR_X || known == VR_U)) return i == j ? 1 : 0;
    return 0;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance inst, const fmi3ValueReference unknowns[], size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
                                        const double seed[], size_t nSeed, double sensitivity[], size_t nSensitivity) {
    size_t ns = 0, nk = 0;
    for (size_t a = 0; a < nUnknowns; a++) ns += size_of(unknowns[a]);
    for (size_t b = 0; b < nKnowns; b++) nk += size_of(knowns[b]);
    if (ns != nSensitivity || nk != nSeed) return ERROR;
    size_t row = 0;
    for (size_t a = 0; a < nUnknowns; a++) {
        for (size_t i = 0; i < size_of(unknowns[a]); i++, row++) {
            double acc = 0;
            size_t col = 0;
            for (size_t b = 0; b < nKnowns; b++)
                for (size_t j = 0; j < size_of(knowns[b]); j++, col++) acc += partial(M, unknowns[a], i, knowns[b], j) * seed[col];
            sensitivity[row] = acc;
        }
    }
    return OK;
}

/* The other types: this model has no variables of them. */
#define NONE(T, name)                                                                                         \
    fmi3Status fmi3Get##name(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, T v[], size_t nv) { \
        return nvr == 0 ? OK : ERROR;                                                                         \
    }                                                                                                         \
    fmi3Status fmi3Set##name(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const T v[], size_t nv) { \
        return nvr == 0 ? OK : ERROR;                                                                         \
    }
NONE(float, Float32)
NONE(int8_t, Int8)
NONE(uint8_t, UInt8)
NONE(int16_t, Int16)
NONE(uint16_t, UInt16)
NONE(int32_t, Int32)
NONE(uint32_t, UInt32)
NONE(int64_t, Int64)
NONE(uint64_t, UInt64)
NONE(bool, Boolean)
NONE(fmi3String, String)
fmi3Status fmi3GetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, size_t sizes[], fmi3Binary v[], size_t nv) { return nvr == 0 ? OK : ERROR; }
fmi3Status fmi3SetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[], const fmi3Binary v[], size_t nv) { return nvr == 0 ? OK : ERROR; }
