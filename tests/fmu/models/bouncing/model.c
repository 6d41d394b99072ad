/* The bouncing ball's variables and continuous equations: der(h) = v, der(v) = g. */
#include "model.h"

void setStartValues(ModelInstance *comp) {
    M(h) = 1;
    M(v) = 0;
    M(g) = -9.81;
    M(e) = 0.7;
    M(v_min) = 0.1;
}

Status getFloat64(ModelInstance *comp, ValueReference vr, double *value) {
    switch (vr) {
        case vr_time: *value = comp->time; return OK;
        case vr_h: *value = M(h); return OK;
        case vr_der_h: *value = M(v); return OK;
        case vr_v: *value = M(v); return OK;
        case vr_der_v: *value = M(g); return OK;
        case vr_g: *value = M(g); return OK;
        case vr_e: *value = M(e); return OK;
        case vr_v_min: *value = M(v_min); return OK;
        case vr_ground: *value = M(ground); return OK;
        default: return Error;
    }
}

Status setFloat64(ModelInstance *comp, ValueReference vr, double value) {
    switch (vr) {
        case vr_h: M(h) = value; return OK;
        case vr_v: M(v) = value; return OK;
        case vr_g: M(g) = value; return OK;
        case vr_e: M(e) = value; return OK;
        case vr_v_min: M(v_min) = value; return OK;
        case vr_ground: M(ground) = value; return OK;
        default: return Error;
    }
}

void getContinuousStates(ModelInstance *comp, double x[], size_t nx) {
    (void)nx;
    x[0] = M(h);
    x[1] = M(v);
}

void setContinuousStates(ModelInstance *comp, const double x[], size_t nx) {
    (void)nx;
    M(h) = x[0];
    M(v) = x[1];
}

void getDerivatives(ModelInstance *comp, double dx[], size_t nx) {
    (void)nx;
    dx[0] = M(v);
    dx[1] = M(g);
}
