#ifndef model_h
#define model_h

#include <stdbool.h>
#include <stddef.h>
#include "config.h"

typedef enum { OK, Warning, Discard, Error, Fatal } Status;

typedef void (*LogMessageCallback)(void *env, int status, const char *category, const char *message);

typedef struct {
    double time;
    const char *instanceName;
    void *componentEnvironment;
    LogMessageCallback logMessage;
    bool isDirtyValues;
    ModelData *modelData;
} ModelInstance;

#define M(v) (comp->modelData->v)

void setStartValues(ModelInstance *comp);
Status calculateValues(ModelInstance *comp);
Status getFloat64(ModelInstance *comp, ValueReference vr, double values[], size_t nValues, size_t *index);
Status setFloat64(ModelInstance *comp, ValueReference vr, const double values[], size_t nValues, size_t *index);
Status getInt32(ModelInstance *comp, ValueReference vr, int32_t values[], size_t nValues, size_t *index);
Status setInt32(ModelInstance *comp, ValueReference vr, const int32_t values[], size_t nValues, size_t *index);
void getContinuousStates(ModelInstance *comp, double x[], size_t nx);
void setContinuousStates(ModelInstance *comp, const double x[], size_t nx);
Status getDerivatives(ModelInstance *comp, double dx[], size_t nx);
void logError(ModelInstance *comp, const char *message);

#endif /* model_h */
