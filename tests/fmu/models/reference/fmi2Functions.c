/* The FMI 2.0 model-exchange layer of the test pendulum, shaped like the Reference FMUs' one:
   fmi2Instantiate hands over to createModelInstance; every other function checks the state it
   is called in and leaves through one exit label, and the get/set functions loop over the
   accessors of model.c. */
#include <math.h>
#include "fmi2Functions.h"
#include "config.h"
#include "model.h"

#define BEGIN_FUNCTION(allowed)                                 \
    Status status = OK;                                         \
    ModelInstance *comp = (ModelInstance *)c;                   \
    if (!comp) return fmi2Error;                                \
    if (!(comp->state & (allowed))) {                           \
        logError(comp, "the function is not allowed in this state"); \
        status = Error;                                         \
        goto TERMINATE;                                         \
    }

#define END_FUNCTION() \
    TERMINATE:         \
    return (fmi2Status)status

#define CALL(f) do { const Status s_ = (f); if (s_ > status) status = s_; if (status > Warning) goto TERMINATE; } while (0)

#define UPDATE_VALUES() do { if (comp->isDirtyValues) { CALL(calculateValues(comp)); comp->isDirtyValues = false; } } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    BEGIN_FUNCTION(ANY_STATE)
    (void)n; (void)categories;
    comp->loggingOn = loggingOn;
    END_FUNCTION();
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    if (!functions || !functions->logger) return NULL;
    return createModelInstance((Logger)functions->logger, functions->componentEnvironment, instanceName, fmuGUID,
                               loggingOn, (InterfaceType)fmuType);
}

void fmi2FreeInstance(fmi2Component c) { freeModelInstance((ModelInstance *)c); }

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
    UPDATE_VALUES();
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
    comp->isDirtyValues = true;
    END_FUNCTION();
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    BEGIN_FUNCTION(ANY_STATE)
    size_t index = 0;
    UPDATE_VALUES();
    for (size_t i = 0; i < nvr; i++) CALL(getFloat64(comp, (ValueReference)vr[i], value, nvr, &index));
    END_FUNCTION();
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    BEGIN_FUNCTION(Instantiated | InitializationMode | EventMode | ContinuousTimeMode)
    size_t index = 0;
    for (size_t i = 0; i < nvr; i++) CALL(setFloat64(comp, (ValueReference)vr[i], value, nvr, &index));
    END_FUNCTION();
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    BEGIN_FUNCTION(ANY_STATE)
    size_t index = 0;
    for (size_t i = 0; i < nvr; i++) CALL(getInt32(comp, (ValueReference)vr[i], (int32_t *)value, nvr, &index));
    END_FUNCTION();
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    BEGIN_FUNCTION(Instantiated | InitializationMode)
    size_t index = 0;
    for (size_t i = 0; i < nvr; i++) {
        CALL(setInt32(comp, (ValueReference)vr[i], (const int32_t *)value, nvr, &index));
    }
    END_FUNCTION();
}

/* No Boolean or String variables, no FMU state. */
#define NOTHING_TO_GET_OR_SET(name, type) \
    fmi2Status name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, type value[]) { \
        (void)c; (void)vr; (void)value; return nvr == 0 ? fmi2OK : fmi2Error; }
NOTHING_TO_GET_OR_SET(fmi2GetBoolean, fmi2Boolean)
NOTHING_TO_GET_OR_SET(fmi2SetBoolean, const fmi2Boolean)
NOTHING_TO_GET_OR_SET(fmi2GetString, fmi2String)
NOTHING_TO_GET_OR_SET(fmi2SetString, const fmi2String)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) { (void)c; (void)state; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { (void)c; (void)state; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { (void)c; (void)state; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)c; (void)state; (void)size;
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    (void)c; (void)state; (void)bytes; (void)size;
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    (void)c; (void)bytes; (void)size; (void)state;
    return fmi2Error;
}

/* The Jacobian of (der(theta), der(omega)) with respect to theta, omega and u, exactly. Built with
   WRONG_JACOBIAN, d der(omega) / d theta drops its cos(theta) factor (for the cross-check's tests). */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[], size_t nu,
                                        const fmi2ValueReference known[], size_t nk, const fmi2Real dk[],
                                        fmi2Real du[]) {
    BEGIN_FUNCTION(ANY_STATE)
    const double J = M(m) * M(L) * M(L);
#ifdef WRONG_JACOBIAN
    const double dtheta = -(M(g) / M(L));
#else
    const double dtheta = -(M(g) / M(L)) * cos(M(theta));
#endif
    for (size_t i = 0; i < nu; i++) {
        du[i] = 0;
        for (size_t j = 0; j < nk; j++) {
            double partial;
            if (unknown[i] == vr_der_theta) partial = known[j] == vr_omega ? 1 : 0;
            else if (unknown[i] == vr_der_omega)
                partial = known[j] == vr_theta ? dtheta : known[j] == vr_omega ? -M(d) : known[j] == vr_u ? 1 / J : 0;
            else CALL(Error);
            du[i] += partial * dk[j];
        }
    }
    END_FUNCTION();
}

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    BEGIN_FUNCTION(EventMode | ContinuousTimeMode)
    comp->state = EventMode;
    END_FUNCTION();
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    BEGIN_FUNCTION(EventMode)
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0;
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
    CALL(getDerivatives(comp, dx, nx));
    END_FUNCTION();
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    (void)c; (void)z;
    return nz == NZ ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominals[], size_t nx) {
    (void)c;
    for (size_t i = 0; i < nx; i++) nominals[i] = 1;
    return fmi2OK;
}
