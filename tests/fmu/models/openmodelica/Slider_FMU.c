/* Glue of the OpenModelica-style Slider model to model_api.h with its events (tests only): the
   runtime's relation bookkeeping as fmi2GetDerivatives, fmi2EnterEventMode and fmi2NewDiscreteStates
   drive it (relations of the last event in continuous time, recomputed during an event). */
#include <stdlib.h>
#include <string.h>
#include "model_api.h"
#include "Slider_model.h"

#define N_REALS 7
#define N_PARAMETERS 4

const char *const model_token = "{5d0e6c1a-7f3b-4c62-9a0e-8b1f2d3c4e5a}";
const size_t model_nx = 2;

typedef struct {
    DATA data;
    threadData_t thread;
    SIMULATION_DATA current;
    SIMULATION_DATA *local[1];
    MODEL_DATA model;
    SIMULATION_INFO info;
    double realVars[N_REALS];
    double realParameter[N_PARAMETERS];
    modelica_boolean relations[Slider_NRELATIONS];
    modelica_boolean relationsPre[Slider_NRELATIONS];
    modelica_boolean storedRelations[Slider_NRELATIONS];
} Instance;

static const double startValues[N_REALS + N_PARAMETERS] = {
    0, 0.5, 0, 0, 0, 0, 0,   /* x v der(x) der(v) F Ff u */
    2, 0.4, 0.3, 1           /* m mu d Fmax */
};

void *model_new(void) {
    Instance *inst = calloc(1, sizeof(Instance));
    inst->current.realVars = inst->realVars;
    inst->local[0] = &inst->current;
    inst->info.realParameter = inst->realParameter;
    inst->info.relations = inst->relations;
    inst->info.relationsPre = inst->relationsPre;
    inst->info.storedRelations = inst->storedRelations;
    inst->data.localData = inst->local;
    inst->data.modelData = &inst->model;
    inst->data.simulationInfo = &inst->info;
    Slider_setupDataStruc(&inst->data, &inst->thread);
    for (int i = 0; i < N_REALS; i++) inst->realVars[i] = startValues[i];
    for (int i = 0; i < N_PARAMETERS; i++) inst->realParameter[i] = startValues[N_REALS + i];
    return inst;
}

void model_free(void *model) { free(model); }

static void store_relations(Instance *inst) {
    memcpy(inst->relationsPre, inst->relations, sizeof inst->relations);
    memcpy(inst->storedRelations, inst->relations, sizeof inst->relations);
}

void model_initialize(void *model) {
    Instance *inst = model;
    inst->info.initial = 1;
    Slider_functionODE(&inst->data, &inst->thread);
    inst->info.initial = 0;
    store_relations(inst);
}

#include "omc_glue.h"

void model_derivatives(void *model, double dx[], size_t nx) {
    Instance *inst = model;
    Slider_functionODE(&inst->data, &inst->thread);
    for (size_t i = 0; i < nx; i++) dx[i] = inst->realVars[nx + i];
}

void model_enter_event_mode(void *model) { ((Instance *)model)->info.discreteCall = 1; }

int model_new_discrete_states(void *model) {
    Instance *inst = model;
    inst->info.discreteCall = 1;
    Slider_functionODE(&inst->data, &inst->thread);
    int changed = memcmp(inst->relations, inst->relationsPre, sizeof inst->relations) != 0;
    store_relations(inst);
    return changed;
}

void model_enter_continuous_time_mode(void *model) { ((Instance *)model)->info.discreteCall = 0; }

void model_event_indicators(void *model, double z[], size_t nz) {
    Instance *inst = model;
    double gout[Slider_NRELATIONS];
    Slider_function_ZeroCrossings(&inst->data, &inst->thread, gout);
    for (size_t i = 0; i < nz && i < Slider_NRELATIONS; i++) z[i] = gout[i];
}
