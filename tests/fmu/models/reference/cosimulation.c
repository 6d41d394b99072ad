/* The instance of the test pendulum, created the way the Reference FMUs' createModelInstance
   creates it (the model offers model exchange only, so there is no integrator here). */
#include <stdlib.h>
#include <string.h>
#include "config.h"
#include "model.h"

static void report(Logger logger, void *environment, const char *instanceName, const char *message) {
    if (!logger) return;
#if FMI_VERSION == 2
    logger(environment, instanceName, Error, "logStatusError", "%s", message);
#else
    (void)instanceName;
    logger(environment, Error, "logStatusError", message);
#endif
}

ModelInstance *createModelInstance(Logger logger, void *componentEnvironment, const char *instanceName,
                                   const char *instantiationToken, bool loggingOn, InterfaceType type) {
    ModelInstance *comp;
    if (!instanceName || strlen(instanceName) == 0) {
        report(logger, componentEnvironment, "?", "the instance needs a name");
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, INSTANTIATION_TOKEN) != 0) {
        report(logger, componentEnvironment, instanceName, "the instantiation token is not the model's");
        return NULL;
    }
    comp = calloc(1, sizeof(ModelInstance));
    if (!comp) return NULL;
    comp->modelData = calloc(1, sizeof(ModelData));
    comp->instanceName = strdup(instanceName);
    if (!comp->modelData || !comp->instanceName) {
        freeModelInstance(comp);
        return NULL;
    }
    comp->logger = logger;
    comp->componentEnvironment = componentEnvironment;
    comp->loggingOn = loggingOn;
    comp->type = type;
    comp->state = Instantiated;
    comp->time = 0;
    setStartValues(comp);
    comp->isDirtyValues = true;
    return comp;
}

void freeModelInstance(ModelInstance *comp) {
    if (!comp) return;
    free(comp->modelData);
    free((void *)comp->instanceName);
    free(comp);
}

void logError(ModelInstance *comp, const char *message) {
    report(comp->logger, comp->componentEnvironment, comp->instanceName, message);
}
