/* The framework of the Reference-layout bouncing ball: the instance (with the event information
   the Reference FMUs keep in it) and the functions model.c and the events file provide. */
#ifndef model_h
#define model_h

#include <stdbool.h>
#include <stddef.h>
#include "config.h"

typedef enum { OK, Warning, Discard, Error, Fatal } Status;

typedef enum {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    EventMode = 1 << 2,
    ContinuousTimeMode = 1 << 3,
    Terminated = 1 << 4
} ModelState;

#define ANY_STATE (Instantiated | InitializationMode | EventMode | ContinuousTimeMode | Terminated)

typedef struct {
    double time;
    const char *instanceName;
    ModelState state;
    bool newDiscreteStatesNeeded;
    bool terminateSimulation;
    bool nominalsOfContinuousStatesChanged;
    bool valuesOfContinuousStatesChanged;
    bool nextEventTimeDefined;
    double nextEventTime;
    ModelData *modelData;
} ModelInstance;

#define M(v) (comp->modelData->v)

/* model.c */
void setStartValues(ModelInstance *comp);
Status getFloat64(ModelInstance *comp, ValueReference vr, double *value);
Status setFloat64(ModelInstance *comp, ValueReference vr, double value);
void getContinuousStates(ModelInstance *comp, double x[], size_t nx);
void setContinuousStates(ModelInstance *comp, const double x[], size_t nx);
void getDerivatives(ModelInstance *comp, double dx[], size_t nx);

/* the events file */
void getEventIndicators(ModelInstance *comp, double z[], size_t nz);
void eventUpdate(ModelInstance *comp);

#endif /* model_h */
