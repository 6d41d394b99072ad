/* Framework shared by every FMU fmireach exports, in the layout of the
   Modelica Association's Reference FMUs: the instance, the M(v) accessor and
   the functions each file provides. sources/all.c is the one translation
   unit: it includes the FMI layer (fmi2Functions.c or fmi3Functions.c), the
   generated model (model.c) and the instance and integrator (cosimulation.c). */
#ifndef model_h
#define model_h

#include <stdbool.h>
#include <stddef.h>

#include "config.h"

typedef enum { OK, Warning, Error } Status;

typedef enum { ModelExchange, CoSimulation } InterfaceType;

/* the FMI state machine, as far as these models need it */
typedef enum {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    Terminated
} ModelState;

typedef struct {
    double time;
    const char *instanceName;
    InterfaceType type;
    ModelState state;
    bool loggingOn;
    /* the importer's logger and its environment; the FMI layer of the version
       in use casts the pointer back to its own logger type */
    void (*logger)(void);
    void *componentEnvironment;
    ModelData modelData;
} ModelInstance;

#define M(v) (comp->modelData.v)

/* model.c (generated per model) */
void setStartValues(ModelInstance *comp);
void calculateValues(ModelInstance *comp);
Status getFloat64(ModelInstance *comp, ValueReference vr, double *value);
Status setFloat64(ModelInstance *comp, ValueReference vr, double value);
void getContinuousStates(ModelInstance *comp, double x[], size_t nx);
void setContinuousStates(ModelInstance *comp, const double x[], size_t nx);
void getDerivatives(ModelInstance *comp, double dx[], size_t nx);
void getEventIndicators(ModelInstance *comp, double z[], size_t nz);
void initializeEvents(ModelInstance *comp);
bool eventUpdate(ModelInstance *comp);
bool relationsChanged(ModelInstance *comp);

/* cosimulation.c: the instance and the fixed-step integrator */
ModelInstance *createModelInstance(const char *instanceName, InterfaceType type, bool loggingOn,
                                   void (*logger)(void), void *componentEnvironment);
void freeModelInstance(ModelInstance *comp);
void doFixedStep(ModelInstance *comp, double h);
void doStep(ModelInstance *comp, double communicationStepSize);

/* the FMI layer (fmi2Functions.c or fmi3Functions.c) */
void logError(ModelInstance *comp, const char *message);

#endif /* model_h */
