/* The FMI 2.0 model-exchange layer of the test bouncing ball, shaped like the Reference FMUs' one:
   each function checks the state it is called in and leaves through one exit label;
   fmi2NewDiscreteStates runs the model's eventUpdate and reports what it did. The functions the
   model does not offer are in fmi2Unsupported.c. */
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "model.h"

#define BEGIN_FUNCTION(allowed)                     \
    Status status = OK;                             \
    ModelInstance *comp = (ModelInstance *)c;       \
    if (!comp) return fmi2Error;                    \
    if (!(comp->state & (allowed))) {               \
        status = Error;                             \
        goto TERMINATE;                             \
    }

#define END_FUNCTION() \
    TERMINATE:         \
    return (fmi2Status)status

#define CALL(f) do { const Status s_ = (f); if (s_ > status) status = s_; if (status > Warning) goto TERMINATE; } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    (void)c; (void)loggingOn; (void)n; (void)categories;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    ModelInstance *comp;
    (void)fmuResourceLocation; (void)visible; (void)loggingOn; (void)functions;
    if (fmuType != fmi2ModelExchange || !instanceName || !fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) {
        return NULL;
    }
    comp = calloc(1, sizeof(ModelInstance));
    if (!comp) return NULL;
    comp->modelData = calloc(1, sizeof(ModelData));
    if (!comp->modelData) {
        free(comp);
        return NULL;
    }
    comp->instanceName = instanceName;
    comp->state = Instantiated;
    comp->time = 0;
    setStartValues(comp);
    return comp;
}

void fmi2FreeInstance(fmi2Component c) {
    ModelInstance *comp = (ModelInstance *)c;
    if (!comp) return;
    free(comp->modelData);
    free(comp);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDefined, fmi2Real stop) {
    BEGIN_FUNCTION(Instantiated)
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    comp->time = start;
    END_FUNCTION();
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    BEGIN_FUNCTION(Instantiated)
    comp->state = InitializationMode;
    END_FUNCTION();
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    BEGIN_FUNCTION(InitializationMode)
    comp->state = EventMode;
    END_FUNCTION();
}

fmi2Status fmi2Terminate(fmi2Component c) {
    BEGIN_FUNCTION(ANY_STATE)
    comp->state = Terminated;
    END_FUNCTION();
}

fmi2Status fmi2Reset(fmi2Component c) {
    BEGIN_FUNCTION(ANY_STATE)
    comp->state = Instantiated;
    comp->time = 0;
    setStartValues(comp);
    END_FUNCTION();
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    BEGIN_FUNCTION(ANY_STATE)
    for (size_t i = 0; i < nvr; i++) CALL(getFloat64(comp, (ValueReference)vr[i], &value[i]));
    END_FUNCTION();
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    BEGIN_FUNCTION(Instantiated | InitializationMode | EventMode | ContinuousTimeMode)
    for (size_t i = 0; i < nvr; i++) CALL(setFloat64(comp, (ValueReference)vr[i], value[i]));
    END_FUNCTION();
}

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    BEGIN_FUNCTION(EventMode | ContinuousTimeMode)
    comp->state = EventMode;
    END_FUNCTION();
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    BEGIN_FUNCTION(EventMode)
    comp->newDiscreteStatesNeeded = false;
    comp->terminateSimulation = false;
    comp->nominalsOfContinuousStatesChanged = false;
    comp->valuesOfContinuousStatesChanged = false;
    comp->nextEventTimeDefined = false;
    eventUpdate(comp);
    info->newDiscreteStatesNeeded = comp->newDiscreteStatesNeeded;
    info->terminateSimulation = comp->terminateSimulation;
    info->nominalsOfContinuousStatesChanged = comp->nominalsOfContinuousStatesChanged;
    info->valuesOfContinuousStatesChanged = comp->valuesOfContinuousStatesChanged;
    info->nextEventTimeDefined = comp->nextEventTimeDefined;
    info->nextEventTime = comp->nextEventTime;
    END_FUNCTION();
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    BEGIN_FUNCTION(EventMode)
    comp->state = ContinuousTimeMode;
    END_FUNCTION();
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior, fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminate) {
    BEGIN_FUNCTION(ContinuousTimeMode)
    (void)noSetPrior;
    *enterEventMode = fmi2False;
    *terminate = fmi2False;
    END_FUNCTION();
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    BEGIN_FUNCTION(EventMode | ContinuousTimeMode)
    comp->time = time;
    END_FUNCTION();
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    BEGIN_FUNCTION(ContinuousTimeMode)
    if (nx != NX) CALL(Error);
    setContinuousStates(comp, x, nx);
    END_FUNCTION();
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    BEGIN_FUNCTION(ANY_STATE)
    if (nx != NX) CALL(Error);
    getContinuousStates(comp, x, nx);
    END_FUNCTION();
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    BEGIN_FUNCTION(ANY_STATE)
    if (nx != NX) CALL(Error);
    getDerivatives(comp, dx, nx);
    END_FUNCTION();
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    BEGIN_FUNCTION(ANY_STATE)
    if (nz != NZ) CALL(Error);
    getEventIndicators(comp, z, nz);
    END_FUNCTION();
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominals[], size_t nx) {
    (void)c;
    for (size_t i = 0; i < nx; i++) nominals[i] = 1;
    return fmi2OK;
}
