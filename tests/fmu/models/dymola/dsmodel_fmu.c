/* A minimal FMI 2.0 model-exchange wrapper for the Dymola-style RLC model (tests only):
   value references encode the array in their top byte, the element in the rest. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "dsblock.h"

#define GUID "{5d7e0c2a-7a1b-4f38-9a52-8c0f4e6b1d23}"

typedef struct {
    double time;
    double X[NX_], F[NX_], U[NU_], DP[NP_], W[NW_], Y[NY_];
} Instance;

double DymosimDivisionError(const char *numerator, const char *denominator) {
    fprintf(stderr, "division by zero: (%s) / (%s)\n", numerator, denominator);
    abort();
}

static double *cell(Instance *inst, fmi2ValueReference vr) {
    unsigned category = vr >> 24, index = vr & 0xFFFFFFu;
    switch (category) {
    case 1: return index < NP_ ? &inst->DP[index] : NULL;
    case 2: return index < NX_ ? &inst->X[index] : NULL;
    case 20: return index < NY_ ? &inst->Y[index] : NULL;
    case 21: return index < NU_ ? &inst->U[index] : NULL;
    case 35: return index < NX_ ? &inst->F[index] : NULL;
    case 54: return index < NW_ ? &inst->W[index] : NULL;
    default: return NULL;
    }
}

static void evaluate(Instance *inst) {
    equations_(inst->time, inst->X, inst->F, inst->U, inst->DP, inst->W, inst->Y);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String token, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)name; (void)type; (void)resources; (void)functions; (void)visible; (void)loggingOn;
    if (!token || strcmp(token, GUID) != 0) return NULL;
    Instance *inst = calloc(1, sizeof(Instance));
    inst->X[0] = 0.0;
    inst->X[1] = 1.0;
    inst->DP[0] = 0.5;
    inst->DP[1] = 0.2;
    inst->DP[2] = 1.5;
    inst->DP[3] = 0.1;
    return inst;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDefined, fmi2Real stop) {
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    ((Instance *)c)->time = start;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) { evaluate(c); return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    evaluate(c);
    for (size_t i = 0; i < nvr; i++) {
        double *p = cell(c, vr[i]);
        if (!p) return fmi2Error;
        value[i] = *p;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    for (size_t i = 0; i < nvr; i++) {
        double *p = cell(c, vr[i]);
        if (!p) return fmi2Error;
        *p = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { ((Instance *)c)->time = time; return fmi2OK; }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) ((Instance *)c)->X[i] = x[i];
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = ((Instance *)c)->X[i];
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Instance *inst = c;
    evaluate(inst);
    for (size_t i = 0; i < nx; i++) dx[i] = inst->F[i];
    return fmi2OK;
}
