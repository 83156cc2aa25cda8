/* The FMI 2.0 co-simulation functions over the generic layer (cosimulation.h): they
   translate FMI 2's types, statuses, resource URI and callbacks, and nothing else.

   Every fmi2* function is exported; what is not supported (model exchange,
   directional derivatives, input derivatives, asynchronous steps) returns
   fmi2Error with a logged message. Of the status inquiries (FMI 2.0.5, 4.2.3)
   it gives fmi2Terminated and fmi2LastSuccessfulTime; the others, which only an
   asynchronous doStep has, are fmi2Discard ("cannot be retrieved"). */
#include <stdlib.h>
#include <string.h>

#include "cosimulation.h"
#include "fmi2Functions.h"

#define UNSUPPORTED2(name, parameters, unused) FMU_UNSUPPORTED(fmi2Status, fmi2Error, name, parameters, unused)

static fmi2Status status2(fmu_status status)
{
    switch (status) {
    case FMU_OK: return fmi2OK;
    case FMU_DISCARD: return fmi2Discard;
    case FMU_ERROR: break;
    }
    return fmi2Error;
}

/* text is plain: '%' is doubled, as the FMI 2 logger takes a printf format. */
static void write2(const fmu_instance *c, fmu_status status, const char *category, const char *text)
{
    fmi2CallbackLogger logger = (fmi2CallbackLogger)c->host_logger;
    if (logger == NULL) return;
    char escaped[8192 + 512];
    size_t n = 0;
    for (const char *t = text; *t != '\0' && n + 3 < sizeof escaped; t++) {
        if (*t == '%') escaped[n++] = '%';
        escaped[n++] = *t;
    }
    escaped[n] = '\0';
    logger(c->environment, c->name, status2(status), category, escaped);
}

/* This layer's FMU states (state_envelope.h): its phase and time, the model's dynamic part.
   Version 3: the tables named by their contents' hash (a state restores into any instance). */
static const fmu_layer LAYER = {write2, {0x52563646u /* "RV6F" */, 3u, FMU_ANY_PHASE}, "FMUstate",
                                "co-simulation only"};

/* file:///a/b%20c or file:/a/b -> /a/b c (a Windows drive letter keeps no leading '/'). */
static void path_of_uri(const char *uri, char *path, size_t size)
{
    path[0] = '\0';
    if (uri == NULL) return;
    const char *p = uri;
    if (strncmp(p, "file://", 7) == 0) {
        p += 7;
        if (strncmp(p, "localhost/", 10) == 0) p += 9;
    } else if (strncmp(p, "file:", 5) == 0) {
        p += 5;
    }
    if (p[0] == '/' && p[1] != '\0' && p[2] == ':') p++;   /* /C:/... */
    size_t n = 0;
    for (; *p != '\0' && n + 1 < size; p++) {
        if (p[0] == '%' && p[1] != '\0' && p[2] != '\0') {
            char hex[3] = {p[1], p[2], '\0'};
            char *end = NULL;
            long value = strtol(hex, &end, 16);
            if (end == hex + 2) { path[n++] = (char)value; p += 2; continue; }
        }
        path[n++] = *p;
    }
    while (n > 1 && path[n - 1] == '/') n--;
    path[n] = '\0';
}

/* ---- inquiry, logging -------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    return status2(fmu_set_debug_logging(component, __func__, loggingOn, nCategories, categories));
}

/* ---- life cycle -------------------------------------------------------------- */

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)visible;
    if (functions == NULL || functions->logger == NULL) return NULL;
    fmu_instance probe;
    fmu_probe(&probe, &LAYER, instanceName, functions->componentEnvironment, (void (*)(void))functions->logger);
    if (fmu_missing_name(&probe, __func__, instanceName)) return NULL;
    if (fmuType != fmi2CoSimulation) {
        fmu_log_error(&probe, "%s: only co-simulation is supported (fmuType %d)", __func__, (int)fmuType);
        return NULL;
    }
    if (fmu_wrong_token(&probe, __func__, "GUID", fmuGUID)) return NULL;
    char resources[1024];
    path_of_uri(fmuResourceLocation, resources, sizeof resources);
    return fmu_instantiate(&probe, __func__, fmu_allocator(functions->allocateMemory, functions->freeMemory),
                           resources, loggingOn);
}

void fmi2FreeInstance(fmi2Component component) { fmu_free_instance(component); }

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (FMU_REFUSED(component, FMU_INSTANTIATED)) return fmi2Error;
    ((fmu_instance *)component)->time = startTime;   /* a bad one is named by the first doStep */
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component)
{
    return status2(fmu_enter_initialization(component, __func__, NULL));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component)
{
    return status2(fmu_exit_initialization(component, __func__));
}

fmi2Status fmi2Terminate(fmi2Component component)
{
    return status2(fmu_terminate(component, __func__, FMU_STEP_MODE | FMU_INITIALIZATION));
}

fmi2Status fmi2Reset(fmi2Component component) { return status2(fmu_reset(component, __func__)); }

/* ---- variables --------------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    return status2(fmu_get_real(component, __func__, vr, nvr, value, nvr));
}

fmi2Status fmi2GetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    (void)value;
    return status2(fmu_no_variables(component, __func__, "an Integer", vr, nvr, FMU_ANY_PHASE));
}

fmi2Status fmi2GetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    if (FMU_REFUSED(component, FMU_ANY_PHASE)) return fmi2Error;
    fmu_instance *c = component;
    if (fmu_bad_arrays(c, __func__, vr, nvr, value, nvr)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        int v = 0;
        if (fmu_model_get_boolean(c->model, vr[i], &v) != FMU_MODEL_OK) return fmi2Error;
        value[i] = v ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    return status2(fmu_get_string(component, __func__, vr, nvr, value, nvr));
}

fmi2Status fmi2SetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    return status2(fmu_set_real(component, __func__, vr, nvr, value, nvr));
}

fmi2Status fmi2SetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)value;
    return status2(fmu_no_variables(component, __func__, "an Integer", vr, nvr, FMU_SET_PHASES));
}

fmi2Status fmi2SetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    if (FMU_REFUSED(component, FMU_SET_PHASES)) return fmi2Error;
    fmu_instance *c = component;
    if (fmu_bad_arrays(c, __func__, vr, nvr, value, nvr)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_set_boolean(c->model, vr[i], value[i] != fmi2False, fmu_initialized(c)) != FMU_MODEL_OK)
            return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    return status2(fmu_set_string(component, __func__, vr, nvr, value, nvr));
}

/* ---- FMU state --------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *FMUstate)
{
    return status2(fmu_get_state(component, __func__, FMUstate));
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate FMUstate)
{
    return status2(fmu_set_state(component, __func__, FMUstate));
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *FMUstate)
{
    return status2(fmu_free_state(component, __func__, FMUstate));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate FMUstate, size_t *size)
{
    return status2(fmu_serialized_state_size(component, __func__, FMUstate, size));
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    return status2(fmu_serialize_state(component, __func__, FMUstate, serializedState, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    return status2(fmu_deserialize_state(component, __func__, serializedState, size, FMUstate));
}

UNSUPPORTED2(fmi2GetDirectionalDerivative,
             (fmi2Component component, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
              const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]),
             (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown)

/* ---- co-simulation ------------------------------------------------------------ */

UNSUPPORTED2(fmi2SetRealInputDerivatives,
             (fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
              const fmi2Real value[]),
             (void)vr; (void)nvr; (void)order; (void)value)
UNSUPPORTED2(fmi2GetRealOutputDerivatives,
             (fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
              fmi2Real value[]),
             (void)vr; (void)nvr; (void)order; (void)value)

/* A refused step is fmi2Discard, as the Python slave's (whose doStep cannot return fmi2Error);
   so is a stop of the model. */
fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    if (FMU_REFUSED(component, FMU_STEP_MODE)) return fmi2Error;
    double reached = 0.0;
    int done = fmu_do_step(component, __func__, currentCommunicationPoint, communicationStepSize, &reached);
    if (done == FMU_STEP_REFUSED || done == FMU_MODEL_DISCARD || done == FMU_MODEL_STOPPED) return fmi2Discard;
    return done == FMU_MODEL_OK ? fmi2OK : fmi2Error;
}

UNSUPPORTED2(fmi2CancelStep, (fmi2Component component), (void)0)

/* ---- status (FMI 2.0.5, 4.2.3) ------------------------------------------------ */

/* Allowed in stepComplete, stepFailed and terminated (the table of 4.2.4); this layer's
   step mode is stepComplete and stepFailed alike. */
#define STATUS_PHASES (FMU_STEP_MODE | FMU_TERMINATED)

static const char *status_kind_name(fmi2StatusKind s)
{
    switch (s) {
    case fmi2DoStepStatus: return "fmi2DoStepStatus";
    case fmi2PendingStatus: return "fmi2PendingStatus";
    case fmi2LastSuccessfulTime: return "fmi2LastSuccessfulTime";
    case fmi2Terminated: return "fmi2Terminated";
    }
    return NULL;
}

/* fmi2Error unless the call is allowed, s is a status kind and value is not NULL (logged). */
static int bad_status_call(fmi2Component component, const char *function, fmi2StatusKind s, const void *value)
{
    if (fmu_refused(component, function, STATUS_PHASES)) return 1;
    if (status_kind_name(s) == NULL) {
        fmu_log_error(component, "%s: %d is not an fmi2StatusKind", function, (int)s);
        return 1;
    }
    if (value == NULL) {
        fmu_log_error(component, "%s: NULL value pointer", function);
        return 1;
    }
    return 0;
}

/* A status this function cannot give: fmi2Discard (4.2.3: "If a status is required which
   cannot be retrieved by the slave it returns fmi2Discard"), logged. */
static fmi2Status no_status(fmi2Component component, const char *function, fmi2StatusKind s)
{
    if (s == fmi2LastSuccessfulTime)
        fmu_log_error(component, "%s: fmi2LastSuccessfulTime is a Real status (fmi2GetRealStatus)", function);
    else if (s == fmi2Terminated)
        fmu_log_error(component, "%s: fmi2Terminated is a Boolean status (fmi2GetBooleanStatus)", function);
    else
        fmu_log_error(component, "%s: %s is given only while an fmi2DoStep is pending (fmi2Pending), and this "
                      "FMU steps synchronously", function, status_kind_name(s));
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component component, const fmi2StatusKind s, fmi2Status *value)
{
    if (bad_status_call(component, __func__, s, value)) return fmi2Error;
    return no_status(component, __func__, s);
}

/* fmi2LastSuccessfulTime: the instance's time, where the last fmi2OK step ended (the start
   time before any), which is the time of the published outputs, the last good state. After
   a discarded step it is that step's currentCommunicationPoint. */
fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value)
{
    if (bad_status_call(component, __func__, s, value)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return no_status(component, __func__, s);
    *value = ((fmu_instance *)component)->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component component, const fmi2StatusKind s, fmi2Integer *value)
{
    if (bad_status_call(component, __func__, s, value)) return fmi2Error;
    return no_status(component, __func__, s);   /* FMI 2.0 has no Integer status */
}

/* fmi2Terminated: fmi2True after an fmi2DoStep returned fmi2Discard, until a step is done
   again: the FMU then asks the host to end the run at fmi2LastSuccessfulTime. Every step of
   a stopped model (the ground, the edge of its domain, a bad input or parameter) is
   discarded; so is a refused one (a bad step size or time, the substep cap), as in the
   Python FMU, whose wrapper says fmi2True after any discarded step. */
fmi2Status fmi2GetBooleanStatus(fmi2Component component, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (bad_status_call(component, __func__, s, value)) return fmi2Error;
    if (s != fmi2Terminated) return no_status(component, __func__, s);
    *value = ((fmu_instance *)component)->discarded ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component component, const fmi2StatusKind s, fmi2String *value)
{
    if (bad_status_call(component, __func__, s, value)) return fmi2Error;
    return no_status(component, __func__, s);
}

/* ---- model exchange (not supported) -------------------------------------------- */

UNSUPPORTED2(fmi2EnterEventMode, (fmi2Component component), (void)0)
UNSUPPORTED2(fmi2NewDiscreteStates, (fmi2Component component, fmi2EventInfo *eventInfo), (void)eventInfo)
UNSUPPORTED2(fmi2EnterContinuousTimeMode, (fmi2Component component), (void)0)
UNSUPPORTED2(fmi2CompletedIntegratorStep,
             (fmi2Component component, fmi2Boolean noSetFMUStatePriorToCurrentPoint, fmi2Boolean *enterEventMode,
              fmi2Boolean *terminateSimulation),
             (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation)
UNSUPPORTED2(fmi2SetTime, (fmi2Component component, fmi2Real time), (void)time)
UNSUPPORTED2(fmi2SetContinuousStates, (fmi2Component component, const fmi2Real x[], size_t nx), (void)x; (void)nx)
UNSUPPORTED2(fmi2GetDerivatives, (fmi2Component component, fmi2Real derivatives[], size_t nx),
             (void)derivatives; (void)nx)
UNSUPPORTED2(fmi2GetEventIndicators, (fmi2Component component, fmi2Real eventIndicators[], size_t ni),
             (void)eventIndicators; (void)ni)
UNSUPPORTED2(fmi2GetContinuousStates, (fmi2Component component, fmi2Real x[], size_t nx), (void)x; (void)nx)
UNSUPPORTED2(fmi2GetNominalsOfContinuousStates, (fmi2Component component, fmi2Real x_nominal[], size_t nx),
             (void)x_nominal; (void)nx)
