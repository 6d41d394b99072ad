/* Glue of the OpenModelica-style Heater model to model_api.h (tests only): allocates the runtime
   data and the external objects, binds the parameters (the tables) at initialisation. */
#include <stdlib.h>
#include "model_api.h"
#include "Heater_model.h"

#define N_REALS 5
#define N_PARAMETERS 1

const char *const model_token = "{8e2b9f4c-1d3a-4b7e-9c5f-0a6d2e8f1b3c}";
const size_t model_nx = 1;

typedef struct {
    DATA data;
    threadData_t thread;
    SIMULATION_DATA current;
    SIMULATION_DATA *local[1];
    MODEL_DATA model;
    SIMULATION_INFO info;
    double realVars[N_REALS];
    double realParameter[N_PARAMETERS];
    modelica_complex extObjs[2];
} Instance;

static const double startValues[N_REALS + N_PARAMETERS] = {
    30, 0, 0, 0, 0.5,   /* T der(T) P loss u */
    4                   /* C */
};

void *model_new(void) {
    Instance *inst = calloc(1, sizeof(Instance));
    inst->current.realVars = inst->realVars;
    inst->local[0] = &inst->current;
    inst->info.realParameter = inst->realParameter;
    inst->info.extObjs = inst->extObjs;
    inst->data.localData = inst->local;
    inst->data.modelData = &inst->model;
    inst->data.simulationInfo = &inst->info;
    Heater_setupDataStruc(&inst->data, &inst->thread);
    for (int i = 0; i < N_REALS; i++) inst->realVars[i] = startValues[i];
    for (int i = 0; i < N_PARAMETERS; i++) inst->realParameter[i] = startValues[N_REALS + i];
    Heater_updateBoundParameters(&inst->data, &inst->thread);
    return inst;
}

void model_free(void *model) { free(model); }

void model_initialize(void *model) { (void)model; }

#include "omc_glue.h"

void model_derivatives(void *model, double dx[], size_t nx) {
    Instance *inst = model;
    Heater_functionODE(&inst->data, &inst->thread);
    for (size_t i = 0; i < nx; i++) dx[i] = inst->realVars[nx + i];
}
