/* The pendulum's start values, accessors by value reference, continuous states and derivatives
   (its equations are in equations.c). Fixed parameters are settable only before initialisation
   ends, as in the Reference FMUs, which reads the instance's interface type and state. */
#include "config.h"
#include "model.h"

#define ASSERT_NVALUES(N) do { if (*index + (N) > nValues) { logError(comp, "too few values"); return Error; } } while (0)

void setStartValues(ModelInstance *comp) {
    M(theta) = 0.5;
    M(omega) = 0;
    M(u) = 0;
    M(g) = 9.81;
    M(L) = 1.25;
    M(m) = 0.5;
    M(d) = 0.1;
    M(n) = N_LINKS;
    for (int i = 0; i < N_LINKS; i++) {
        M(link)[i] = 1.0 / N_LINKS;
    }
}

Status getFloat64(ModelInstance *comp, ValueReference vr, double values[], size_t nValues, size_t *index) {
    ASSERT_NVALUES(1);
    switch (vr) {
    case vr_time: values[(*index)++] = comp->time; return OK;
    case vr_theta: values[(*index)++] = M(theta); return OK;
    case vr_der_theta: values[(*index)++] = M(der_theta); return OK;
    case vr_omega: values[(*index)++] = M(omega); return OK;
    case vr_der_omega: values[(*index)++] = M(der_omega); return OK;
    case vr_u: values[(*index)++] = M(u); return OK;
    case vr_g: values[(*index)++] = M(g); return OK;
    case vr_L: values[(*index)++] = M(L); return OK;
    case vr_m: values[(*index)++] = M(m); return OK;
    case vr_d: values[(*index)++] = M(d); return OK;
    case vr_energy: values[(*index)++] = M(energy); return OK;
    default: logError(comp, "unknown value reference"); return Error;
    }
}

Status setFloat64(ModelInstance *comp, ValueReference vr, const double values[], size_t nValues, size_t *index) {
    ASSERT_NVALUES(1);
    switch (vr) {
    case vr_g:
    case vr_L:
    case vr_m:
        if (comp->type == ModelExchange && !(comp->state & (Instantiated | InitializationMode))) {
            logError(comp, "a fixed parameter can only be set before initialisation ends");
            return Error;
        }
        break;
    default:
        break;
    }
    switch (vr) {
    case vr_theta: M(theta) = values[(*index)++]; break;
    case vr_omega: M(omega) = values[(*index)++]; break;
    case vr_u: M(u) = values[(*index)++]; break;
    case vr_g: M(g) = values[(*index)++]; break;
    case vr_L: M(L) = values[(*index)++]; break;
    case vr_m: M(m) = values[(*index)++]; break;
    case vr_d: M(d) = values[(*index)++]; break;
    default: logError(comp, "cannot set this variable"); return Error;
    }
    comp->isDirtyValues = true;
    return OK;
}

Status getInt32(ModelInstance *comp, ValueReference vr, int32_t values[], size_t nValues, size_t *index) {
    ASSERT_NVALUES(1);
    if (vr != vr_n) { logError(comp, "unknown value reference"); return Error; }
    values[(*index)++] = M(n);
    return OK;
}

Status setInt32(ModelInstance *comp, ValueReference vr, const int32_t values[], size_t nValues, size_t *index) {
    ASSERT_NVALUES(1);
    if (vr != vr_n || values[*index] < 1 || values[*index] > N_LINKS) { logError(comp, "bad n"); return Error; }
    M(n) = values[(*index)++];
    comp->isDirtyValues = true;
    return OK;
}

void getContinuousStates(ModelInstance *comp, double x[], size_t nx) {
    (void)nx;
    x[0] = M(theta);
    x[1] = M(omega);
}

void setContinuousStates(ModelInstance *comp, const double x[], size_t nx) {
    (void)nx;
    M(theta) = x[0];
    M(omega) = x[1];
    comp->isDirtyValues = true;
}

Status getDerivatives(ModelInstance *comp, double dx[], size_t nx) {
    (void)nx;
    if (comp->isDirtyValues) {
        const Status status = calculateValues(comp);
        if (status != OK) return status;
        comp->isDirtyValues = false;
    }
    dx[0] = M(der_theta);
    dx[1] = M(der_omega);
    return OK;
}
