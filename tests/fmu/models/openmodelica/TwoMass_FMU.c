/* Glue of the OpenModelica-style TwoMass model to model_api.h (tests only): allocates the runtime
   data, maps value references to realVars / realParameter, evaluates functionODE. */
#include <stdlib.h>
#include "model_api.h"
#include "TwoMass_model.h"

#define N_REALS 7
#define N_PARAMETERS 6

const char *const model_token = "{0b7c5f43-2a55-4d8e-a4a4-3d6f0c2e9a71}";
const size_t model_nx = 2;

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

void *model_new(void) {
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

void model_free(void *model) { free(model); }

void model_initialize(void *model) {
    Instance *inst = model;
    TwoMass_updateBoundParameters(&inst->data, &inst->thread);
}

#include "omc_glue.h"

void model_derivatives(void *model, double dx[], size_t nx) {
    Instance *inst = model;
    TwoMass_functionODE(&inst->data, &inst->thread);
    for (size_t i = 0; i < nx; i++) dx[i] = inst->realVars[nx + i];
}
