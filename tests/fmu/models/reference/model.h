/* The framework of the Reference-layout test pendulum: the instance an instantiate function
   creates (interface type, state, time, logger, the ModelData it allocates) and the functions
   model.c, equations.c and cosimulation.c provide. all.c defines FMI_VERSION. */
#ifndef model_h
#define model_h

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "config.h"

typedef enum { OK, Warning, Discard, Error, Fatal } Status;

typedef enum { ModelExchange, CoSimulation } InterfaceType;

/* the states of the FMI state machine the model-exchange interface passes through, as flags */
typedef enum {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    EventMode = 1 << 2,
    ContinuousTimeMode = 1 << 3,
    Terminated = 1 << 4
} ModelState;

#define ANY_STATE (Instantiated | InitializationMode | EventMode | ContinuousTimeMode | Terminated)

/* the importer's logger: FMI 2 passes the instance name, FMI 3 does not */
#if FMI_VERSION == 2
typedef void (*Logger)(void *environment, const char *instanceName, int status, const char *category,
                       const char *message, ...);
#else
typedef void (*Logger)(void *environment, int status, const char *category, const char *message);
#endif

typedef struct {
    double time;
    const char *instanceName;
    InterfaceType type;
    ModelState state;
    Logger logger;
    void *componentEnvironment;
    bool loggingOn;
    bool isDirtyValues;
    ModelData *modelData;
} ModelInstance;

#define M(v) (comp->modelData->v)

/* model.c */
void setStartValues(ModelInstance *comp);
Status getFloat64(ModelInstance *comp, ValueReference vr, double values[], size_t nValues, size_t *index);
Status setFloat64(ModelInstance *comp, ValueReference vr, const double values[], size_t nValues, size_t *index);
Status getInt32(ModelInstance *comp, ValueReference vr, int32_t values[], size_t nValues, size_t *index);
Status setInt32(ModelInstance *comp, ValueReference vr, const int32_t values[], size_t nValues, size_t *index);
void getContinuousStates(ModelInstance *comp, double x[], size_t nx);
void setContinuousStates(ModelInstance *comp, const double x[], size_t nx);
Status getDerivatives(ModelInstance *comp, double dx[], size_t nx);

/* equations.c */
Status calculateValues(ModelInstance *comp);

/* cosimulation.c */
ModelInstance *createModelInstance(Logger logger, void *componentEnvironment, const char *instanceName,
                                   const char *instantiationToken, bool loggingOn, InterfaceType type);
void freeModelInstance(ModelInstance *comp);
void logError(ModelInstance *comp, const char *message);

#endif /* model_h */
