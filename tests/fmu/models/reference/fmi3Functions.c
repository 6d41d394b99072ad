/* The FMI 3.0 model-exchange layer of the test pendulum, shaped like the Reference FMUs' one:
   fmi3InstantiateModelExchange hands over to createModelInstance; every other function checks the
   state it is called in and leaves through one exit label. fmi3Unsupported.c holds the rest of
   the standard's functions. */
#include "fmi3Functions.h"
#include "config.h"
#include "model.h"

#define BEGIN_FUNCTION(allowed)                                 \
    Status status = OK;                                         \
    ModelInstance *comp = (ModelInstance *)instance;            \
    if (!comp) return fmi3Error;                                \
    if (!(comp->state & (allowed))) {                           \
        logError(comp, "the function is not allowed in this state"); \
        status = Error;                                         \
        goto TERMINATE;                                         \
    }

#define END_FUNCTION() \
    TERMINATE:         \
    return (fmi3Status)status

#define CALL(f) do { const Status s_ = (f); if (s_ > status) status = s_; if (status > Warning) goto TERMINATE; } while (0)

#define UPDATE_VALUES() do { if (comp->isDirtyValues) { CALL(calculateValues(comp)); comp->isDirtyValues = false; } } while (0)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t n, const fmi3String categories[]) {
    BEGIN_FUNCTION(ANY_STATE)
    (void)n; (void)categories;
    comp->loggingOn = loggingOn;
    END_FUNCTION();
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath; (void)visible;
    return createModelInstance((Logger)logMessage, instanceEnvironment, instanceName, instantiationToken, loggingOn,
                               ModelExchange);
}

void fmi3FreeInstance(fmi3Instance instance) { freeModelInstance((ModelInstance *)instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean tolDefined, fmi3Float64 tol,
                                       fmi3Float64 start, fmi3Boolean stopDefined, fmi3Float64 stop) {
    BEGIN_FUNCTION(Instantiated)
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    comp->time = start;
    comp->state = InitializationMode;
    END_FUNCTION();
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    BEGIN_FUNCTION(InitializationMode)
    UPDATE_VALUES();
    comp->state = EventMode;
    END_FUNCTION();
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    BEGIN_FUNCTION(EventMode | ContinuousTimeMode)
    comp->state = EventMode;
    END_FUNCTION();
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    BEGIN_FUNCTION(ANY_STATE)
    comp->state = Terminated;
    END_FUNCTION();
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    BEGIN_FUNCTION(ANY_STATE)
    comp->state = Instantiated;
    comp->time = 0;
    setStartValues(comp);
    comp->isDirtyValues = true;
    END_FUNCTION();
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    BEGIN_FUNCTION(ANY_STATE)
    size_t index = 0;
    UPDATE_VALUES();
    for (size_t i = 0; i < nvr; i++) CALL(getFloat64(comp, (ValueReference)vr[i], values, nValues, &index));
    END_FUNCTION();
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    BEGIN_FUNCTION(Instantiated | InitializationMode | EventMode | ContinuousTimeMode)
    size_t index = 0;
    for (size_t i = 0; i < nvr; i++) CALL(setFloat64(comp, (ValueReference)vr[i], values, nValues, &index));
    END_FUNCTION();
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues) {
    BEGIN_FUNCTION(ANY_STATE)
    size_t index = 0;
    for (size_t i = 0; i < nvr; i++) CALL(getInt32(comp, (ValueReference)vr[i], values, nValues, &index));
    END_FUNCTION();
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues) {
    BEGIN_FUNCTION(Instantiated | InitializationMode)
    size_t index = 0;
    for (size_t i = 0; i < nvr; i++) CALL(setInt32(comp, (ValueReference)vr[i], values, nValues, &index));
    END_FUNCTION();
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *needed, fmi3Boolean *terminate,
                                    fmi3Boolean *nominalsChanged, fmi3Boolean *valuesChanged,
                                    fmi3Boolean *nextTimeDefined, fmi3Float64 *nextTime) {
    BEGIN_FUNCTION(EventMode)
    *needed = fmi3False;
    *terminate = fmi3False;
    *nominalsChanged = fmi3False;
    *valuesChanged = fmi3False;
    *nextTimeDefined = fmi3False;
    *nextTime = 0;
    END_FUNCTION();
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    BEGIN_FUNCTION(EventMode)
    comp->state = ContinuousTimeMode;
    END_FUNCTION();
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetPrior, fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminate) {
    BEGIN_FUNCTION(ContinuousTimeMode)
    (void)noSetPrior;
    *enterEventMode = fmi3False;
    *terminate = fmi3False;
    END_FUNCTION();
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    BEGIN_FUNCTION(EventMode | ContinuousTimeMode)
    comp->time = time;
    END_FUNCTION();
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx) {
    BEGIN_FUNCTION(ContinuousTimeMode)
    if (nx != NX) CALL(Error);
    setContinuousStates(comp, x, nx);
    END_FUNCTION();
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx) {
    BEGIN_FUNCTION(ANY_STATE)
    if (nx != NX) CALL(Error);
    getContinuousStates(comp, x, nx);
    END_FUNCTION();
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[], size_t nx) {
    BEGIN_FUNCTION(ANY_STATE)
    if (nx != NX) CALL(Error);
    CALL(getDerivatives(comp, dx, nx));
    END_FUNCTION();
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 z[], size_t nz) {
    (void)instance; (void)z;
    return nz == NZ ? fmi3OK : fmi3Error;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nx) {
    (void)instance;
    for (size_t i = 0; i < nx; i++) nominals[i] = 1;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) { (void)instance; *n = NZ; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) { (void)instance; *n = NX; return fmi3OK; }
