/* Framework shared by every FMU fmireach exports: the instance, the M(v)
   accessor and the functions each model.c provides. The FMI-version specific
   entry points live in fmi2Functions.c / fmi3Functions.c. */
#ifndef model_h
#define model_h

#include <stdbool.h>
#include <stddef.h>

typedef enum { OK, Warning, Error } Status;

typedef enum { ModelExchange, CoSimulation } InterfaceType;

typedef enum {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    Terminated
} Phase;

typedef struct {
    double time;
    const char *instanceName;
    InterfaceType type;
    Phase phase;
    bool loggingOn;
    /* the importer's logger and its environment; the framework of the FMI
       version in use casts the pointer back to its own logger type */
    void (*logger)(void);
    void *environment;
    ModelData modelData;
} ModelInstance;

#define M(v) (comp->modelData.v)

/* provided by model.c (generated per model) */
void setStartValues(ModelInstance *comp);
void calculateValues(ModelInstance *comp);
Status getFloat64(ModelInstance *comp, ValueReference vr, double *value);
Status setFloat64(ModelInstance *comp, ValueReference vr, double value);
void getContinuousStates(ModelInstance *comp, double x[], size_t nx);
void setContinuousStates(ModelInstance *comp, const double x[], size_t nx);
void getDerivatives(ModelInstance *comp, double dx[], size_t nx);

/* provided by cosimulation.c */
void doFixedStep(ModelInstance *comp, double h);
void doStep(ModelInstance *comp, double communicationStepSize);

/* provided by the FMI framework in use */
void logError(ModelInstance *comp, const char *message);

#endif /* model_h */
