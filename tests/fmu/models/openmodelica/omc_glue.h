/* The model_api.h accessors every OpenModelica-style test glue shares (tests only): include after
   defining the glue's Instance (realVars, realParameter, current) and N_REALS, N_PARAMETERS. Value
   references number the realVars first, then the realParameter, as OpenModelica numbers them. */
#ifndef OMC_GLUE_H
#define OMC_GLUE_H

static double *cell(Instance *inst, unsigned vr) {
    if (vr < N_REALS) return &inst->realVars[vr];
    if (vr < N_REALS + N_PARAMETERS) return &inst->realParameter[vr - N_REALS];
    return NULL;
}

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

void model_set_time(void *model, double time) { ((Instance *)model)->current.timeValue = time; }

void model_set_states(void *model, const double x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) ((Instance *)model)->realVars[i] = x[i];
}

void model_get_states(void *model, double x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = ((Instance *)model)->realVars[i];
}

#endif
