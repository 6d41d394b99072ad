/* FMI 2.0 model exchange over model_api.h (tests only): for continuous models without events, or,
   built with MODEL_EVENTS, for models whose relations change at events (model_api.h's event part). */
#include <string.h>
#include "fmi2Functions.h"
#include "model_api.h"

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    (void)c; (void)on; (void)n; (void)categories;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String token, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)name; (void)type; (void)resources; (void)functions; (void)visible; (void)loggingOn;
    if (!token || strcmp(token, model_token) != 0) return NULL;
    return model_new();
}

void fmi2FreeInstance(fmi2Component c) { model_free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDefined, fmi2Real stop) {
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    model_set_time(c, start);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { model_initialize(c); return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }
#ifdef MODEL_EVENTS
fmi2Status fmi2EnterEventMode(fmi2Component c) { model_enter_event_mode(c); return fmi2OK; }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { model_enter_continuous_time_mode(c); return fmi2OK; }
#else
fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }
#endif

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    double dx[64];
    model_derivatives(c, dx, model_nx);
    for (size_t i = 0; i < nvr; i++) {
        if (model_get_real(c, vr[i], &value[i]) != 0) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    for (size_t i = 0; i < nvr; i++) {
        if (model_set_real(c, vr[i], value[i]) != 0) return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
#ifdef MODEL_EVENTS
    info->newDiscreteStatesNeeded = model_new_discrete_states(c) ? fmi2True : fmi2False;
#else
    (void)c;
    info->newDiscreteStatesNeeded = fmi2False;
#endif
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior, fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminate) {
    (void)c; (void)noSetPrior;
    *enterEventMode = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { model_set_time(c, time); return fmi2OK; }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    model_set_states(c, x, nx);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    model_get_states(c, x, nx);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    model_derivatives(c, dx, nx);
    return fmi2OK;
}

#ifdef MODEL_EVENTS
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) { model_event_indicators(c, z, nz); return fmi2OK; }
#else
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) { (void)c; (void)z; (void)nz; return fmi2OK; }
#endif

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominals[], size_t nx) {
    (void)c;
    for (size_t i = 0; i < nx; i++) nominals[i] = 1;
    return fmi2OK;
}
