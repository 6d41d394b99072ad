/* The instance of every interface type, and co-simulation by the classic
   fourth-order Runge-Kutta method with a fixed internal step: a communication
   step h is cut into n = ceil(h / FIXED_SOLVER_STEP - 1e-6) equal sub-steps
   (at least one), so that every sub-step is at most FIXED_SOLVER_STEP (up to
   a relative 1e-6). Inputs are held constant over the communication step.
   An event is handled at the end of the sub-step in which its relation
   changes (eventUpdate, again while relationsChanged, at most
   MAX_EVENT_PASSES times), as the Reference FMUs do. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "model.h"

#define MAX_EVENT_PASSES 100

/* The FMI layer has checked the instantiation token; NULL when memory runs out. */
ModelInstance *createModelInstance(const char *instanceName, InterfaceType type, bool loggingOn,
                                   void (*logger)(void), void *componentEnvironment) {
    ModelInstance *comp = (ModelInstance *)calloc(1, sizeof(ModelInstance));
    char *name;
    if (!comp) return NULL;
    name = (char *)malloc(strlen(instanceName) + 1);
    if (!name) {
        free(comp);
        return NULL;
    }
    strcpy(name, instanceName);
    comp->instanceName = name;
    comp->type = type;
    comp->state = Instantiated;
    comp->loggingOn = loggingOn;
    comp->logger = logger;
    comp->componentEnvironment = componentEnvironment;
    comp->time = 0.0;
    setStartValues(comp);
    return comp;
}

void freeModelInstance(ModelInstance *comp) {
    if (!comp) return;
    free((void *)comp->instanceName);
    free(comp);
}

void doFixedStep(ModelInstance *comp, double h) {
    double x0[NX], x[NX], k1[NX], k2[NX], k3[NX], k4[NX];
    const double t0 = comp->time;
    size_t i;

    getContinuousStates(comp, x0, NX);
    getDerivatives(comp, k1, NX);

    for (i = 0; i < NX; i++) x[i] = x0[i] + 0.5 * h * k1[i];
    comp->time = t0 + 0.5 * h;
    setContinuousStates(comp, x, NX);
    getDerivatives(comp, k2, NX);

    for (i = 0; i < NX; i++) x[i] = x0[i] + 0.5 * h * k2[i];
    setContinuousStates(comp, x, NX);
    getDerivatives(comp, k3, NX);

    for (i = 0; i < NX; i++) x[i] = x0[i] + h * k3[i];
    comp->time = t0 + h;
    setContinuousStates(comp, x, NX);
    getDerivatives(comp, k4, NX);

    for (i = 0; i < NX; i++) x[i] = x0[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    setContinuousStates(comp, x, NX);
}

void doStep(ModelInstance *comp, double communicationStepSize) {
    const double t0 = comp->time;
    double n = ceil(communicationStepSize / FIXED_SOLVER_STEP - 1e-6);
    double h;
    size_t k, steps, pass;

    if (n < 1.0) n = 1.0;
    steps = (size_t)n;
    h = communicationStepSize / n;
    for (k = 0; k < steps; k++) {
        doFixedStep(comp, h);
        comp->time = t0 + (double)(k + 1) * h;
        eventUpdate(comp);
        for (pass = 1; pass < MAX_EVENT_PASSES && relationsChanged(comp); pass++) eventUpdate(comp);
    }
    /* the end time is set exactly, not accumulated */
    comp->time = t0 + communicationStepSize;
    calculateValues(comp);
}
