/* FMI 2.0 entry points (model exchange and co-simulation) over the model
   functions of model.c and the instance of cosimulation.c: the events of the
   when-equations (getEventIndicators, eventUpdate, relationsChanged); no time events,
   no FMU state, no directional derivatives. */
#include <stddef.h>
#include <string.h>

#include "fmi2Functions.h"
#include "config.h"
#include "model.h"

#define STRINGIFY_(x) #x
#define STRINGIFY(x) STRINGIFY_(x)

void logError(ModelInstance *comp, const char *message) {
    if (comp->logger) {
        ((fmi2CallbackLogger)comp->logger)(comp->componentEnvironment, comp->instanceName, fmi2Error,
                                           "logStatusError", "%s", message);
    }
}

static fmi2Status refuse(fmi2Component c, const char *message) {
    logError((ModelInstance *)c, message);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    ((ModelInstance *)c)->loggingOn = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (!fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "GUID %s does not match " STRINGIFY(MODEL_IDENTIFIER) "'s " INSTANTIATION_TOKEN,
                          fmuGUID ? fmuGUID : "(null)");
        return NULL;
    }
    return createModelInstance(instanceName ? instanceName : "",
                               fmuType == fmi2CoSimulation ? CoSimulation : ModelExchange, loggingOn,
                               (void (*)(void))functions->logger, functions->componentEnvironment);
}

void fmi2FreeInstance(fmi2Component c) { freeModelInstance((ModelInstance *)c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    ((ModelInstance *)c)->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ((ModelInstance *)c)->state = InitializationMode;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ModelInstance *comp = (ModelInstance *)c;
    calculateValues(comp);
    initializeEvents(comp);
    comp->state = comp->type == CoSimulation ? StepMode : EventMode;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ((ModelInstance *)c)->state = Terminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    ModelInstance *comp = (ModelInstance *)c;
    comp->state = Instantiated;
    comp->time = 0.0;
    setStartValues(comp);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    ModelInstance *comp = (ModelInstance *)c;
    size_t i;
    calculateValues(comp);
    for (i = 0; i < nvr; i++) {
        if (getFloat64(comp, (ValueReference)vr[i], &value[i]) != OK) {
            return refuse(c, "fmi2GetReal: unknown value reference");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    ModelInstance *comp = (ModelInstance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (setFloat64(comp, (ValueReference)vr[i], value[i]) != OK) {
            return refuse(c, "fmi2SetReal: the value reference is unknown or not settable");
        }
    }
    return fmi2OK;
}

/* The exported models have only Real variables: any other type is an error. */
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2GetInteger: the model has no Integer variables");
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2GetBoolean: the model has no Boolean variables");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2GetString: the model has no String variables");
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2SetInteger: the model has no Integer variables");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2SetBoolean: the model has no Boolean variables");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2SetString: the model has no String variables");
}

/* canGetAndSetFMUstate and canSerializeFMUstate are false in the model description. */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return refuse(c, "fmi2GetFMUstate is not supported");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    (void)FMUstate;
    return refuse(c, "fmi2SetFMUstate is not supported");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return refuse(c, "fmi2FreeFMUstate is not supported");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    (void)size;
    return refuse(c, "fmi2SerializedFMUstateSize is not supported");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return refuse(c, "fmi2SerializeFMUstate is not supported");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return refuse(c, "fmi2DeSerializeFMUstate is not supported");
}

/* providesDirectionalDerivative is false in the model description. */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return refuse(c, "fmi2GetDirectionalDerivative is not supported");
}

/* Model exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    ((ModelInstance *)c)->state = EventMode;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    eventInfo->valuesOfContinuousStatesChanged = eventUpdate((ModelInstance *)c) ? fmi2True : fmi2False;
    eventInfo->newDiscreteStatesNeeded = relationsChanged((ModelInstance *)c) ? fmi2True : fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    ((ModelInstance *)c)->state = ContinuousTimeMode;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)c;
    (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    ((ModelInstance *)c)->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    if (nx != NX) return refuse(c, "fmi2SetContinuousStates: wrong number of states");
    setContinuousStates((ModelInstance *)c, x, nx);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    if (nx != NX) return refuse(c, "fmi2GetDerivatives: wrong number of states");
    getDerivatives((ModelInstance *)c, derivatives, nx);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    if (ni != NZ) return refuse(c, "fmi2GetEventIndicators: wrong number of event indicators");
    getEventIndicators((ModelInstance *)c, eventIndicators, ni);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    if (nx != NX) return refuse(c, "fmi2GetContinuousStates: wrong number of states");
    getContinuousStates((ModelInstance *)c, x, nx);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    size_t i;
    if (nx != NX) return refuse(c, "fmi2GetNominalsOfContinuousStates: wrong number of states");
    for (i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}

/* Co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2SetRealInputDerivatives: inputs are held constant over a step");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint) {
    ModelInstance *comp = (ModelInstance *)c;
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    if (!(communicationStepSize > 0.0)) return refuse(c, "fmi2DoStep: the communication step must be positive");
    comp->time = currentCommunicationPoint;
    doStep(comp, communicationStepSize);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return refuse(c, "fmi2CancelStep: steps run synchronously and cannot be cancelled");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    if (s != fmi2DoStepStatus) return refuse(c, "fmi2GetStatus: only fmi2DoStepStatus is available");
    *value = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (s != fmi2LastSuccessfulTime) return refuse(c, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available");
    *value = ((ModelInstance *)c)->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    return refuse(c, "fmi2GetIntegerStatus: no integer status is available");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (s != fmi2Terminated) return refuse(c, "fmi2GetBooleanStatus: only fmi2Terminated is available");
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    return refuse(c, "fmi2GetStringStatus: no string status is available");
}
