/* Glue of the Dymola-style RLC model to model_api.h (tests only): value references encode the
   array in their top byte, the element in the rest. */
#include <stdio.h>
#include <stdlib.h>
#include "model_api.h"
#include "dsblock.h"

const char *const model_token = "{5d7e0c2a-7a1b-4f38-9a52-8c0f4e6b1d23}";
const size_t model_nx = NX_;

typedef struct {
    double time;
    double X[NX_], F[NX_], U[NU_], DP[NP_], W[NW_], Y[NY_];
} Instance;

double DymosimDivisionError(const char *numerator, const char *denominator) {
    fprintf(stderr, "division by zero: (%s) / (%s)\n", numerator, denominator);
    abort();
}

static double *cell(Instance *inst, unsigned vr) {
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

void *model_new(void) {
    Instance *inst = calloc(1, sizeof(Instance));
    inst->X[1] = 1.0;
    inst->DP[0] = 0.5;
    inst->DP[1] = 0.2;
    inst->DP[2] = 1.5;
    inst->DP[3] = 0.1;
    return inst;
}

void model_free(void *model) { free(model); }
void model_initialize(void *model) { (void)model; }

int model_set_real(void *model, unsigned vr, double value) {
    double *p = cell(model, vr);
    if (!p) return 1;
    *p = value;
    return 0;
}

int model_get_real(void *model, unsigned vr, double *value) {
    double *p = cell(model, vr);
    if (!p) return 1;
    *value = *p;
    return 0;
}

void model_set_time(void *model, double time) { ((Instance *)model)->time = time; }

void model_set_states(void *model, const double x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) ((Instance *)model)->X[i] = x[i];
}

void model_get_states(void *model, double x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = ((Instance *)model)->X[i];
}

void model_derivatives(void *model, double dx[], size_t nx) {
    Instance *inst = model;
    equations_(inst->time, inst->X, inst->F, inst->U, inst->DP, inst->W, inst->Y);
    for (size_t i = 0; i < nx; i++) dx[i] = inst->F[i];
}
