/* A minimal FMI 2.0 model-exchange wrapper for the OpenModelica-style TwoMass model (tests only). */
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "TwoMass_model.h"

#define N_REALS 7
#define N_PARAMETERS 6
#define GUID "{0b7c5f43-2a55-4d8e-a4a4-3d6f0c2e9a71}"

typedef struct {
    DATA data;
    threadData_t thread;
    SIMULATION_DATA current;
    SIMULATION_DATA *local[1];
    MODEL_DATA model;
    SIMULATION_INFO info;
    LINEAR_SYSTEM_DATA systems[1];
    double realVars[N_REALS];
    double realParameter[N_PARAMETERS];
    double A[4];
    double b[2];
} Instance;

static const double startValues[N_REALS + N_PARAMETERS] = {
    0.1, 0, 0, 0, 0, 0, 0,   /* x v der(x) der(v) a F u */
    4, 0.5, 1, 3, 0.2, 0     /* k k3 m1 m2 zeta c */
};

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String token, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)name; (void)type; (void)resources; (void)functions; (void)visible; (void)loggingOn;
    if (!token || strcmp(token, GUID) != 0) return NULL;
    Instance *inst = calloc(1, sizeof(Instance));
    inst->current.realVars = inst->realVars;
    inst->local[0] = &inst->current;
    inst->info.realParameter = inst->realParameter;
    inst->info.linearSystemData = inst->systems;
    inst->systems[0].A = inst->A;
    inst->systems[0].b = inst->b;
    inst->data.localData = inst->local;
    inst->data.modelData = &inst->model;
    inst->data.simulationInfo = &inst->info;
    TwoMass_setupDataStruc(&inst->data, &inst->thread);
    TwoMass_initialLinearSystem(1, inst->systems);
    for (int i = 0; i < N_REALS; i++) inst->realVars[i] = startValues[i];
    for (int i = 0; i < N_PARAMETERS; i++) inst->realParameter[i] = startValues[N_REALS + i];
    return inst;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDefined, fmi2Real stop) {
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    ((Instance *)c)->current.timeValue = start;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = c;
    TwoMass_updateBoundParameters(&inst->data, &inst->thread);
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *inst = c;
    TwoMass_functionODE(&inst->data, &inst->thread);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] < N_REALS) value[i] = inst->realVars[vr[i]];
        else if (vr[i] < N_REALS + N_PARAMETERS) value[i] = inst->realParameter[vr[i] - N_REALS];
        else return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *inst = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] < N_REALS) inst->realVars[vr[i]] = value[i];
        else if (vr[i] < N_REALS + N_PARAMETERS) inst->realParameter[vr[i] - N_REALS] = value[i];
        else return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { ((Instance *)c)->current.timeValue = time; return fmi2OK; }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) ((Instance *)c)->realVars[i] = x[i];
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x[i] = ((Instance *)c)->realVars[i];
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Instance *inst = c;
    TwoMass_functionODE(&inst->data, &inst->thread);
    for (size_t i = 0; i < nx; i++) dx[i] = inst->realVars[nx + i];
    return fmi2OK;
}
