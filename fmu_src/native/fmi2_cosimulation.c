/* Generic FMI 2.0 co-simulation layer: instance, state machine, callbacks, logging,
   FMU state. Knows nothing of the model behind fmu_model.h.

   Every fmi2* function is exported; what is not supported (model exchange,
   directional derivatives, input derivatives, asynchronous steps) returns
   fmi2Error with a logged message. Of the status inquiries (FMI 2.0.5, 4.2.3)
   it gives fmi2Terminated and fmi2LastSuccessfulTime; the others, which only an
   asynchronous doStep has, are fmi2Discard ("cannot be retrieved"). Errors are
   always logged through the host's logger, whatever loggingOn says. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "communication.h"
#include "fmi2Functions.h"
#include "fmu_model.h"
#include "state_envelope.h"

typedef enum {
    PHASE_INSTANTIATED = 1 << 0,
    PHASE_INITIALIZATION = 1 << 1,
    PHASE_STEP_COMPLETE = 1 << 2,
    PHASE_TERMINATED = 1 << 3,
} phase;

#define ANY_PHASE (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_COMPLETE | PHASE_TERMINATED)

typedef struct {
    char *name;
    fmi2CallbackFunctions callbacks;
    rv_allocator memory;
    fmi2Boolean logging_on;
    phase phase;
    double time;   /* where the next doStep starts (s): the start time, then each step's end;
                      the time of the published outputs (fmi2LastSuccessfulTime) */
    fmi2Boolean discarded;   /* the last fmi2DoStep returned fmi2Discard (fmi2Terminated) */
    fmu_model *model;
} instance;

/* This layer's FMU states (state_envelope.h): its phase and time, the model's dynamic part.
   Version 3: the tables named by their contents' hash (a state restores into any instance). */
static const rv_state_format STATE_FORMAT = {0x52563646u /* "RV6F" */, 3u, ANY_PHASE};

/* ---- logging ----------------------------------------------------------------- */

/* message is plain text: '%' is doubled, as the logger takes a printf format. */
static void log_text(const instance *c, fmi2Status status, const char *category, const char *text)
{
    if (c->callbacks.logger == NULL) return;
    char escaped[8192 + 512];
    size_t n = 0;
    for (const char *t = text; *t != '\0' && n + 3 < sizeof escaped; t++) {
        if (*t == '%') escaped[n++] = '%';
        escaped[n++] = *t;
    }
    escaped[n] = '\0';
    c->callbacks.logger(c->callbacks.componentEnvironment, c->name, status, category, escaped);
}

static void log_error(const instance *c, const char *format, ...)
{
    char text[8192];
    va_list arguments;
    va_start(arguments, format);
    vsnprintf(text, sizeof text, format, arguments);
    va_end(arguments);
    log_text(c, fmi2Error, "logStatusError", text);
}

/* The model's messages, prefixed with the instance name (as the Python slave logs):
   errors always, information (fmi2OK, as pythonfmu's logAll) when logging is on. */
static void model_logger(void *context, fmu_model_log_kind kind, const char *message)
{
    const instance *c = context;
    if (kind == FMU_MODEL_LOG_INFO && !c->logging_on) return;
    char text[8192 + 256];
    snprintf(text, sizeof text, "%s: %s", c->name, message);
    if (kind == FMU_MODEL_LOG_INFO) log_text(c, fmi2OK, "logAll", text);
    else log_text(c, fmi2Error, "logStatusError", text);
}

/* A stop of the model is fmi2Discard, as the Python slave's do_step returning False. */
static fmi2Status status_of(fmu_model_status status)
{
    if (status == FMU_MODEL_OK) return fmi2OK;
    return status == FMU_MODEL_DISCARD || status == FMU_MODEL_STOPPED ? fmi2Discard : fmi2Error;
}

static const char *phase_name(phase p)
{
    switch (p) {
    case PHASE_INSTANTIATED: return "instantiated";
    case PHASE_INITIALIZATION: return "initialization mode";
    case PHASE_STEP_COMPLETE: return "step mode";
    case PHASE_TERMINATED: return "terminated";
    }
    return "unknown";
}

/* NULL instance or a call not allowed in its phase: fmi2Error (logged when possible). */
static int refused(fmi2Component component, const char *function, int allowed)
{
    if (component == NULL) return 1;
    instance *c = component;
    if ((int)c->phase & allowed) return 0;
    log_error(c, "%s: not allowed in %s", function, phase_name(c->phase));
    return 1;
}

static fmi2Status unsupported(fmi2Component component, const char *function)
{
    if (component != NULL) log_error(component, "%s: not supported by this FMU (co-simulation only)", function);
    return fmi2Error;
}

/* ---- memory ------------------------------------------------------------------ */

static void *plain_allocate(size_t count, size_t size) { return calloc(count ? count : 1, size ? size : 1); }

/* The model allocates through the host's callbacks when it gave them. */
static rv_allocator allocator_of(const fmi2CallbackFunctions *functions)
{
    rv_allocator memory = {plain_allocate, free};
    if (functions->allocateMemory != NULL && functions->freeMemory != NULL) {
        memory.allocate = functions->allocateMemory;
        memory.release = functions->freeMemory;
    }
    return memory;
}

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
    if (refused(component, "fmi2SetDebugLogging", ANY_PHASE)) return fmi2Error;
    instance *c = component;
    if (nCategories > 0 && categories == NULL) {
        log_error(c, "fmi2SetDebugLogging: NULL categories for %zu categories", nCategories);
        return fmi2Error;
    }
    static const char *const known[] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                        "logStatusFatal", "logAll"};
    for (size_t i = 0; i < nCategories; i++) {
        int found = 0;
        for (size_t k = 0; k < sizeof known / sizeof known[0]; k++)
            found |= categories[i] != NULL && strcmp(categories[i], known[k]) == 0;
        if (!found) {
            log_error(c, "fmi2SetDebugLogging: unknown log category %s", categories[i] ? categories[i] : "(null)");
            return fmi2Error;
        }
    }
    c->logging_on = loggingOn;
    return fmi2OK;
}

/* ---- life cycle -------------------------------------------------------------- */

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)visible;
    if (functions == NULL || functions->logger == NULL) return NULL;
    instance probe;   /* lets errors be logged before the instance exists */
    memset(&probe, 0, sizeof probe);
    probe.callbacks = *functions;
    probe.name = (char *)(instanceName ? instanceName : "?");
    if (instanceName == NULL || instanceName[0] == '\0') {
        log_error(&probe, "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        log_error(&probe, "fmi2Instantiate: only co-simulation is supported (fmuType %d)", (int)fmuType);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, fmu_model_guid()) != 0) {
        log_error(&probe, "fmi2Instantiate: GUID %s is not this FMU's %s", fmuGUID ? fmuGUID : "(null)",
                  fmu_model_guid());
        return NULL;
    }
    rv_allocator memory = allocator_of(functions);
    instance *c = memory.allocate(1, sizeof *c);
    size_t length = strlen(instanceName) + 1;
    char *name = memory.allocate(length, 1);
    if (c == NULL || name == NULL) {
        log_error(&probe, "fmi2Instantiate: out of memory");
        if (c) memory.release(c);
        if (name) memory.release(name);
        return NULL;
    }
    memcpy(name, instanceName, length);
    c->name = name;
    c->callbacks = *functions;
    c->memory = memory;
    c->logging_on = loggingOn;
    c->phase = PHASE_INSTANTIATED;
    c->time = 0.0;
    char resources[1024];
    path_of_uri(fmuResourceLocation, resources, sizeof resources);
    c->model = fmu_model_new(&c->memory, resources, model_logger, c);
    if (c->model == NULL) {
        log_error(c, "fmi2Instantiate: out of memory");
        memory.release(name);
        memory.release(c);
        return NULL;
    }
    return c;
}

void fmi2FreeInstance(fmi2Component component)
{
    if (component == NULL) return;
    instance *c = component;
    rv_allocator memory = c->memory;
    fmu_model_free(c->model);
    memory.release(c->name);
    memory.release(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (refused(component, "fmi2SetupExperiment", PHASE_INSTANTIATED)) return fmi2Error;
    ((instance *)component)->time = startTime;   /* a bad one is named by the first doStep */
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component)
{
    if (refused(component, "fmi2EnterInitializationMode", PHASE_INSTANTIATED)) return fmi2Error;
    ((instance *)component)->phase = PHASE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component)
{
    if (refused(component, "fmi2ExitInitializationMode", PHASE_INITIALIZATION)) return fmi2Error;
    instance *c = component;
    fmi2Status status = status_of(fmu_model_exit_initialization(c->model));
    c->phase = PHASE_STEP_COMPLETE;
    c->discarded = fmi2False;
    return status;
}

fmi2Status fmi2Terminate(fmi2Component component)
{
    if (refused(component, "fmi2Terminate", PHASE_STEP_COMPLETE | PHASE_INITIALIZATION)) return fmi2Error;
    ((instance *)component)->phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component component)
{
    if (refused(component, "fmi2Reset", ANY_PHASE)) return fmi2Error;
    instance *c = component;
    fmu_model_reset(c->model);
    c->phase = PHASE_INSTANTIATED;
    c->time = 0.0;
    c->discarded = fmi2False;
    return fmi2OK;
}

/* ---- variables --------------------------------------------------------------- */

#define GET_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_COMPLETE | PHASE_TERMINATED)
#define SET_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_COMPLETE)

static int bad_arrays(instance *c, const char *function, const void *vr, size_t n, const void *values)
{
    if (n > 0 && (vr == NULL || values == NULL)) {
        log_error(c, "%s: NULL array for %zu values", function, n);
        return 1;
    }
    return 0;
}

static int initialized(const instance *c) { return c->phase != PHASE_INSTANTIATED && c->phase != PHASE_INITIALIZATION; }

fmi2Status fmi2GetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    if (refused(component, "fmi2GetReal", GET_PHASES)) return fmi2Error;
    instance *c = component;
    if (bad_arrays(c, "fmi2GetReal", vr, nvr, value)) return fmi2Error;
    return status_of(fmu_model_get_real(c->model, vr, nvr, value));
}

fmi2Status fmi2GetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    (void)value;
    if (refused(component, "fmi2GetInteger", GET_PHASES)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    log_error(component, "fmi2GetInteger: value reference %u is not an Integer variable (there are none)",
              vr ? vr[0] : 0u);
    return fmi2Error;
}

fmi2Status fmi2GetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    if (refused(component, "fmi2GetBoolean", GET_PHASES)) return fmi2Error;
    instance *c = component;
    if (bad_arrays(c, "fmi2GetBoolean", vr, nvr, value)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        int v = 0;
        if (fmu_model_get_boolean(c->model, vr[i], &v) != FMU_MODEL_OK) return fmi2Error;
        value[i] = v ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    if (refused(component, "fmi2GetString", GET_PHASES)) return fmi2Error;
    instance *c = component;
    if (bad_arrays(c, "fmi2GetString", vr, nvr, value)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_get_string(c->model, vr[i], &value[i]) != FMU_MODEL_OK) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    if (refused(component, "fmi2SetReal", SET_PHASES)) return fmi2Error;
    instance *c = component;
    if (bad_arrays(c, "fmi2SetReal", vr, nvr, value)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_set_real(c->model, vr[i], value[i], initialized(c)) != FMU_MODEL_OK) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)value;
    if (refused(component, "fmi2SetInteger", SET_PHASES)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    log_error(component, "fmi2SetInteger: value reference %u is not an Integer variable (there are none)",
              vr ? vr[0] : 0u);
    return fmi2Error;
}

fmi2Status fmi2SetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    if (refused(component, "fmi2SetBoolean", SET_PHASES)) return fmi2Error;
    instance *c = component;
    if (bad_arrays(c, "fmi2SetBoolean", vr, nvr, value)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_set_boolean(c->model, vr[i], value[i] != fmi2False, initialized(c)) != FMU_MODEL_OK)
            return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    if (refused(component, "fmi2SetString", SET_PHASES)) return fmi2Error;
    instance *c = component;
    if (bad_arrays(c, "fmi2SetString", vr, nvr, value)) return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_set_string(c->model, vr[i], value[i], initialized(c)) != FMU_MODEL_OK) return fmi2Error;
    return fmi2OK;
}

/* ---- FMU state --------------------------------------------------------------- */

static size_t state_size(void) { return rv_state_size(); }

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *FMUstate)
{
    if (refused(component, "fmi2GetFMUstate", ANY_PHASE)) return fmi2Error;
    instance *c = component;
    if (FMUstate == NULL) { log_error(c, "fmi2GetFMUstate: NULL FMUstate pointer"); return fmi2Error; }
    unsigned char *buffer = *FMUstate;
    if (buffer == NULL) {   /* a new state; an existing one is overwritten in place */
        buffer = c->memory.allocate(1, state_size());
        if (buffer == NULL) { log_error(c, "fmi2GetFMUstate: out of memory"); return fmi2Error; }
    }
    rv_state_write(&STATE_FORMAT, (int)c->phase, c->time, c->model, buffer);
    *FMUstate = buffer;
    return fmi2OK;
}

/* Logs and returns 1 unless buffer holds an FMU state this layer wrote, intact
   (rv_state_problem). The model checks its own part when the state is set. */
static int bad_state(instance *c, const unsigned char *buffer, const char *function)
{
    char why[512];
    if (rv_state_problem(&STATE_FORMAT, buffer, function, why, sizeof why) == 0) return 0;
    log_error(c, "%s", why);
    return 1;
}

static fmi2Status restore(instance *c, const unsigned char *buffer, const char *function)
{
    if (bad_state(c, buffer, function)) return fmi2Error;
    int restored_phase = 0;
    double restored_time = 0.0;
    char why[RV_STATE_WHY_SIZE] = "";
    if (rv_state_restore(buffer, c->model, &restored_phase, &restored_time, why, sizeof why) != FMU_MODEL_OK) {
        log_error(c, "%s: the FMU state was not restored (the instance is unchanged): %s", function, why);
        return fmi2Error;
    }
    c->phase = (phase)restored_phase;
    c->time = restored_time;
    c->discarded = fmi2False;   /* no step discarded since that state */
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate FMUstate)
{
    if (refused(component, "fmi2SetFMUstate", ANY_PHASE)) return fmi2Error;
    instance *c = component;
    if (FMUstate == NULL) { log_error(c, "fmi2SetFMUstate: NULL FMU state"); return fmi2Error; }
    return restore(c, FMUstate, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *FMUstate)
{
    if (refused(component, "fmi2FreeFMUstate", ANY_PHASE)) return fmi2Error;
    instance *c = component;
    if (FMUstate == NULL) { log_error(c, "fmi2FreeFMUstate: NULL FMUstate pointer"); return fmi2Error; }
    if (*FMUstate != NULL) c->memory.release(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate FMUstate, size_t *size)
{
    if (refused(component, "fmi2SerializedFMUstateSize", ANY_PHASE)) return fmi2Error;
    instance *c = component;
    if (FMUstate == NULL || size == NULL) {
        log_error(c, "fmi2SerializedFMUstateSize: NULL argument");
        return fmi2Error;
    }
    *size = state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    if (refused(component, "fmi2SerializeFMUstate", ANY_PHASE)) return fmi2Error;
    instance *c = component;
    if (FMUstate == NULL || serializedState == NULL || size < state_size()) {
        log_error(c, "fmi2SerializeFMUstate: need a state and %zu bytes, got %zu", state_size(), size);
        return fmi2Error;
    }
    if (bad_state(c, FMUstate, "fmi2SerializeFMUstate")) return fmi2Error;
    memcpy(serializedState, FMUstate, state_size());
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    if (refused(component, "fmi2DeSerializeFMUstate", ANY_PHASE)) return fmi2Error;
    instance *c = component;
    if (serializedState == NULL || FMUstate == NULL || size != state_size()) {
        log_error(c, "fmi2DeSerializeFMUstate: expected %zu bytes, got %zu", state_size(), size);
        return fmi2Error;
    }
    if (bad_state(c, (const unsigned char *)serializedState, "fmi2DeSerializeFMUstate")) return fmi2Error;
    unsigned char *buffer = *FMUstate != NULL ? *FMUstate : c->memory.allocate(1, state_size());
    if (buffer == NULL) { log_error(c, "fmi2DeSerializeFMUstate: out of memory"); return fmi2Error; }
    memcpy(buffer, serializedState, state_size());
    *FMUstate = buffer;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component component, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(component, "fmi2GetDirectionalDerivative");
}

/* ---- co-simulation ------------------------------------------------------------ */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(component, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(component, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    if (refused(component, "fmi2DoStep", PHASE_STEP_COMPLETE)) return fmi2Error;
    instance *c = component;
    /* Discard, as the Python slave (whose doStep cannot return fmi2Error); its words: prefixed
       with the instance name, and NaN as Python's :g writes it ("nan", where glibc's %g writes
       a negative NaN "-nan") */
    c->discarded = fmi2True;   /* until the step is done */
    if (rv_bad_step_size(communicationStepSize)) {
        double shown = isnan(communicationStepSize) ? fabs(communicationStepSize) : communicationStepSize;
        log_error(c, "%s: fmi2DoStep: communication step size %g s must be > 0 and finite", c->name, shown);
        return fmi2Discard;
    }
    double t = currentCommunicationPoint;
    if (rv_bad_communication_point(t, c->time)) {
        log_error(c, "%s: fmi2DoStep: currentCommunicationPoint %.17g s is not this instance's time %.17g s "
                  "(the start time, or where the last step ended; |t| <= %g s)", c->name,
                  isnan(t) ? fabs(t) : t, isnan(c->time) ? fabs(c->time) : c->time, RV_MAX_TIME_S);
        return fmi2Discard;
    }
    c->time = t;   /* the host's point, accepted as the instance's time: where a refused step leaves it */
    fmi2Status status = status_of(fmu_model_do_step(c->model, "fmi2DoStep", t, communicationStepSize));
    if (status == fmi2OK) {
        c->time = t + communicationStepSize;
        c->discarded = fmi2False;
    }
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component component) { return unsupported(component, "fmi2CancelStep"); }

/* ---- status (FMI 2.0.5, 4.2.3) ------------------------------------------------ */

/* Allowed in stepComplete, stepFailed and terminated (the table of 4.2.4); this layer's
   step mode is stepComplete and stepFailed alike. */
#define STATUS_PHASES (PHASE_STEP_COMPLETE | PHASE_TERMINATED)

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
    if (refused(component, function, STATUS_PHASES)) return 1;
    if (status_kind_name(s) == NULL) {
        log_error(component, "%s: %d is not an fmi2StatusKind", function, (int)s);
        return 1;
    }
    if (value == NULL) {
        log_error(component, "%s: NULL value pointer", function);
        return 1;
    }
    return 0;
}

/* A status this function cannot give: fmi2Discard (4.2.3: "If a status is required which
   cannot be retrieved by the slave it returns fmi2Discard"), logged. */
static fmi2Status no_status(fmi2Component component, const char *function, fmi2StatusKind s)
{
    if (s == fmi2LastSuccessfulTime)
        log_error(component, "%s: fmi2LastSuccessfulTime is a Real status (fmi2GetRealStatus)", function);
    else if (s == fmi2Terminated)
        log_error(component, "%s: fmi2Terminated is a Boolean status (fmi2GetBooleanStatus)", function);
    else
        log_error(component, "%s: %s is given only while an fmi2DoStep is pending (fmi2Pending), and this FMU "
                  "steps synchronously", function, status_kind_name(s));
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component component, const fmi2StatusKind s, fmi2Status *value)
{
    if (bad_status_call(component, "fmi2GetStatus", s, value)) return fmi2Error;
    return no_status(component, "fmi2GetStatus", s);
}

/* fmi2LastSuccessfulTime: the instance's time, where the last fmi2OK step ended (the start
   time before any), which is the time of the published outputs, the last good state. After
   a discarded step it is that step's currentCommunicationPoint. */
fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value)
{
    if (bad_status_call(component, "fmi2GetRealStatus", s, value)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime)
        return no_status(component, "fmi2GetRealStatus", s);
    *value = ((instance *)component)->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component component, const fmi2StatusKind s, fmi2Integer *value)
{
    if (bad_status_call(component, "fmi2GetIntegerStatus", s, value)) return fmi2Error;
    return no_status(component, "fmi2GetIntegerStatus", s);   /* FMI 2.0 has no Integer status */
}

/* fmi2Terminated: fmi2True after an fmi2DoStep returned fmi2Discard, until a step is done
   again: the FMU then asks the host to end the run at fmi2LastSuccessfulTime. Every step of
   a stopped model (the ground, the edge of its domain, a bad input or parameter) is
   discarded; so is a refused one (a bad step size or time, the substep cap), as in the
   Python FMU, whose wrapper says fmi2True after any discarded step. */
fmi2Status fmi2GetBooleanStatus(fmi2Component component, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (bad_status_call(component, "fmi2GetBooleanStatus", s, value)) return fmi2Error;
    if (s != fmi2Terminated) return no_status(component, "fmi2GetBooleanStatus", s);
    *value = ((instance *)component)->discarded;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component component, const fmi2StatusKind s, fmi2String *value)
{
    if (bad_status_call(component, "fmi2GetStringStatus", s, value)) return fmi2Error;
    return no_status(component, "fmi2GetStringStatus", s);
}

/* ---- model exchange (not supported) -------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component component) { return unsupported(component, "fmi2EnterEventMode"); }

fmi2Status fmi2NewDiscreteStates(fmi2Component component, fmi2EventInfo *eventInfo)
{
    (void)eventInfo;
    return unsupported(component, "fmi2NewDiscreteStates");
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component component)
{
    return unsupported(component, "fmi2EnterContinuousTimeMode");
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component component, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(component, "fmi2CompletedIntegratorStep");
}

fmi2Status fmi2SetTime(fmi2Component component, fmi2Real time)
{
    (void)time;
    return unsupported(component, "fmi2SetTime");
}

fmi2Status fmi2SetContinuousStates(fmi2Component component, const fmi2Real x[], size_t nx)
{
    (void)x; (void)nx;
    return unsupported(component, "fmi2SetContinuousStates");
}

fmi2Status fmi2GetDerivatives(fmi2Component component, fmi2Real derivatives[], size_t nx)
{
    (void)derivatives; (void)nx;
    return unsupported(component, "fmi2GetDerivatives");
}

fmi2Status fmi2GetEventIndicators(fmi2Component component, fmi2Real eventIndicators[], size_t ni)
{
    (void)eventIndicators; (void)ni;
    return unsupported(component, "fmi2GetEventIndicators");
}

fmi2Status fmi2GetContinuousStates(fmi2Component component, fmi2Real x[], size_t nx)
{
    (void)x; (void)nx;
    return unsupported(component, "fmi2GetContinuousStates");
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component component, fmi2Real x_nominal[], size_t nx)
{
    (void)x_nominal; (void)nx;
    return unsupported(component, "fmi2GetNominalsOfContinuousStates");
}
