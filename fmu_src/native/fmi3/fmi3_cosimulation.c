/* Generic FMI 3.0 co-simulation layer over the model contract fmu_model.h (the FMI 2
   layer's twin, fmi2_cosimulation.c): instance, state machine, logging, FMU state.

   Co-simulation without event mode: Instantiated -> Initialization Mode -> Step
   Mode -> Terminated, and Reset back to Instantiated. Every fmi3* function is
   exported; what is not supported (model exchange, scheduled execution, event
   and configuration modes, clocks, derivatives, variable types the model has
   none of) returns fmi3Error with a logged message. The independent variable
   `time` (value reference FMI3_TIME_VALUE_REFERENCE, from the generated
   fmi3_config.h) is kept here: the model knows nothing of FMI. A step in which the
   model stops (fmu_model.h) returns fmi3OK with terminateSimulation. Errors are always
   logged, whatever loggingOn says. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "communication.h"
#include "fmi3Functions.h"
#include "fmi3_config.h"
#include "fmu_model.h"
#include "state_envelope.h"

typedef enum {
    PHASE_INSTANTIATED = 1 << 0,
    PHASE_INITIALIZATION = 1 << 1,
    PHASE_STEP_MODE = 1 << 2,
    PHASE_TERMINATED = 1 << 3,
} phase;

#define ANY_PHASE (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_MODE | PHASE_TERMINATED)
#define SET_PHASES (PHASE_INSTANTIATED | PHASE_INITIALIZATION | PHASE_STEP_MODE)

typedef struct {
    char *name;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
    rv_allocator memory;
    fmi3Boolean logging_on;
    fmi3Boolean early_return_allowed;   /* the importer's, at instantiation */
    phase phase;
    double time;                 /* the independent variable: the last communication point reached (s) */
    fmu_model *model;
} instance;

/* This layer's FMU states (state_envelope.h, as the FMI 2 layer's): its phase and time,
   the model's dynamic part, a checksum. Version 2: the first with the checksum; 3: the
   tables named by their contents' hash (a state restores into any instance). */
static const rv_state_format STATE_FORMAT = {0x52563633u /* "RV63" */, 3u, ANY_PHASE};

/* ---- logging ----------------------------------------------------------------- */

static void log_error(const instance *c, const char *format, ...)
{
    if (c->log_message == NULL) return;
    char text[8192];
    va_list arguments;
    va_start(arguments, format);
    vsnprintf(text, sizeof text, format, arguments);
    va_end(arguments);
    c->log_message(c->environment, fmi3Error, "logStatusError", text);
}

/* The model's messages, prefixed with the instance name (as the FMI 2 twin writes them). */
static void model_logger(void *context, fmu_model_log_kind kind, const char *message)
{
    const instance *c = context;
    if (c->log_message == NULL || (kind == FMU_MODEL_LOG_INFO && !c->logging_on)) return;
    char text[8192 + 256];
    snprintf(text, sizeof text, "%s: %s", c->name, message);
    if (kind == FMU_MODEL_LOG_INFO) c->log_message(c->environment, fmi3OK, "logAll", text);
    else c->log_message(c->environment, fmi3Error, "logStatusError", text);
}

static fmi3Status status_of(fmu_model_status status)
{
    return status == FMU_MODEL_OK ? fmi3OK : status == FMU_MODEL_DISCARD ? fmi3Discard : fmi3Error;
}

static const char *phase_name(phase p)
{
    switch (p) {
    case PHASE_INSTANTIATED: return "instantiated";
    case PHASE_INITIALIZATION: return "initialization mode";
    case PHASE_STEP_MODE: return "step mode";
    case PHASE_TERMINATED: return "terminated";
    }
    return "unknown";
}

/* NULL instance or a call not allowed in its phase: refused (logged when possible). */
static int refused(fmi3Instance component, const char *function, int allowed)
{
    if (component == NULL) return 1;
    instance *c = component;
    if ((int)c->phase & allowed) return 0;
    log_error(c, "%s: not allowed in %s", function, phase_name(c->phase));
    return 1;
}

static fmi3Status unsupported(fmi3Instance component, const char *function)
{
    if (component != NULL)
        log_error(component, "%s: not supported by this FMU (co-simulation without event mode)", function);
    return fmi3Error;
}

/* A Get/Set of a type the model has no variables of: fine for none, an error otherwise. */
static fmi3Status no_variables(fmi3Instance component, const char *function, const char *type,
                               const fmi3ValueReference vr[], size_t nvr, int allowed)
{
    if (refused(component, function, allowed)) return fmi3Error;
    if (nvr == 0) return fmi3OK;
    log_error(component, "%s: value reference %u is not a %s variable (there are none)", function,
              vr ? vr[0] : 0u, type);
    return fmi3Error;
}

static int bad_arrays(instance *c, const char *function, const void *vr, size_t nvr, const void *values,
                      size_t nValues)
{
    if (nvr > 0 && (vr == NULL || values == NULL)) {
        log_error(c, "%s: NULL array for %zu values", function, nvr);
        return 1;
    }
    if (nValues != nvr) {   /* every variable is a scalar */
        log_error(c, "%s: %zu values for %zu scalar variables", function, nValues, nvr);
        return 1;
    }
    return 0;
}

static int initialized(const instance *c) { return c->phase == PHASE_STEP_MODE || c->phase == PHASE_TERMINATED; }

/* ---- inquiry, logging -------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance component, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    if (refused(component, "fmi3SetDebugLogging", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    if (nCategories > 0 && categories == NULL) {
        log_error(c, "fmi3SetDebugLogging: NULL categories for %zu categories", nCategories);
        return fmi3Error;
    }
    static const char *const known[] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                        "logStatusFatal", "logAll"};
    for (size_t i = 0; i < nCategories; i++) {
        int found = 0;
        for (size_t k = 0; k < sizeof known / sizeof known[0]; k++)
            found |= categories[i] != NULL && strcmp(categories[i], known[k]) == 0;
        if (!found) {
            log_error(c, "fmi3SetDebugLogging: unknown log category %s", categories[i] ? categories[i] : "(null)");
            return fmi3Error;
        }
    }
    c->logging_on = loggingOn;
    return fmi3OK;
}

/* ---- life cycle -------------------------------------------------------------- */

static void *plain_allocate(size_t count, size_t size) { return calloc(count ? count : 1, size ? size : 1); }

/* A native resources path, without its trailing separator (FMI 3 gives one). */
static void resources_folder(const char *path, char *out, size_t size)
{
    snprintf(out, size, "%s", path ? path : "");
    size_t n = strlen(out);
    while (n > 1 && (out[n - 1] == '/' || out[n - 1] == '\\')) out[--n] = '\0';
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)visible; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;   /* no intermediate updates */
    instance probe;   /* lets errors be logged before the instance exists */
    memset(&probe, 0, sizeof probe);
    probe.environment = instanceEnvironment;
    probe.log_message = logMessage;
    if (instanceName == NULL || instanceName[0] == '\0') {
        log_error(&probe, "fmi3InstantiateCoSimulation: missing instance name");
        return NULL;
    }
    if (instantiationToken == NULL || strcmp(instantiationToken, fmu_model_guid()) != 0) {
        log_error(&probe, "fmi3InstantiateCoSimulation: instantiation token %s is not this FMU's %s",
                  instantiationToken ? instantiationToken : "(null)", fmu_model_guid());
        return NULL;
    }
    if (eventModeUsed) {   /* FMI 3.0: only an FMU that declares hasEventMode may be asked for it */
        log_error(&probe, "fmi3InstantiateCoSimulation: eventModeUsed is true, and this FMU has no event mode "
                  "(hasEventMode=\"false\"): co-simulation in step mode only");
        return NULL;
    }
    rv_allocator memory = {plain_allocate, free};
    instance *c = memory.allocate(1, sizeof *c);
    size_t length = strlen(instanceName) + 1;
    char *name = memory.allocate(length, 1);
    if (c == NULL || name == NULL) {
        log_error(&probe, "fmi3InstantiateCoSimulation: out of memory");
        free(c);
        free(name);
        return NULL;
    }
    memcpy(name, instanceName, length);
    *c = probe;
    c->name = name;
    c->memory = memory;
    c->logging_on = loggingOn;
    c->early_return_allowed = earlyReturnAllowed;
    c->phase = PHASE_INSTANTIATED;
    char resources[1024];
    resources_folder(resourcePath, resources, sizeof resources);
    c->model = fmu_model_new(&c->memory, resources, model_logger, c);
    if (c->model == NULL) {
        log_error(c, "fmi3InstantiateCoSimulation: out of memory");
        free(name);
        free(c);
        return NULL;
    }
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage != NULL)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateModelExchange: only co-simulation is supported");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage != NULL)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: only co-simulation is supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance component)
{
    if (component == NULL) return;
    instance *c = component;
    fmu_model_free(c->model);
    free(c->name);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance component, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (refused(component, "fmi3EnterInitializationMode", PHASE_INSTANTIATED)) return fmi3Error;
    instance *c = component;
    c->phase = PHASE_INITIALIZATION;
    c->time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance component)
{
    if (refused(component, "fmi3ExitInitializationMode", PHASE_INITIALIZATION)) return fmi3Error;
    instance *c = component;
    fmi3Status status = status_of(fmu_model_exit_initialization(c->model));
    c->phase = PHASE_STEP_MODE;   /* co-simulation without event mode goes straight to step mode */
    return status;
}

fmi3Status fmi3EnterEventMode(fmi3Instance component) { return unsupported(component, "fmi3EnterEventMode"); }

fmi3Status fmi3Terminate(fmi3Instance component)
{
    if (refused(component, "fmi3Terminate", PHASE_STEP_MODE)) return fmi3Error;
    ((instance *)component)->phase = PHASE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance component)
{
    if (refused(component, "fmi3Reset", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    fmu_model_reset(c->model);
    c->phase = PHASE_INSTANTIATED;
    c->time = 0.0;
    return fmi3OK;
}

/* ---- variables --------------------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    if (refused(component, "fmi3GetFloat64", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    if (bad_arrays(c, "fmi3GetFloat64", vr, nvr, values, nValues)) return fmi3Error;
    size_t i = 0;
    while (i < nvr && vr[i] != FMI3_TIME_VALUE_REFERENCE) i++;
    if (i == nvr) return status_of(fmu_model_get_real(c->model, vr, nvr, values));   /* one call: no time */
    for (i = 0; i < nvr; i++) {
        if (vr[i] == FMI3_TIME_VALUE_REFERENCE) values[i] = c->time;
        else if (fmu_model_get_real(c->model, &vr[i], 1, &values[i]) != FMU_MODEL_OK) return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    if (refused(component, "fmi3SetFloat64", SET_PHASES)) return fmi3Error;
    instance *c = component;
    if (bad_arrays(c, "fmi3SetFloat64", vr, nvr, values, nValues)) return fmi3Error;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == FMI3_TIME_VALUE_REFERENCE) {
            log_error(c, "fmi3SetFloat64: value reference %u: time is the independent variable and cannot be set",
                      vr[i]);
            return fmi3Error;
        }
        if (fmu_model_set_real(c->model, vr[i], values[i], initialized(c)) != FMU_MODEL_OK) return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    if (refused(component, "fmi3GetBoolean", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    if (bad_arrays(c, "fmi3GetBoolean", vr, nvr, values, nValues)) return fmi3Error;
    for (size_t i = 0; i < nvr; i++) {
        int v = 0;
        if (fmu_model_get_boolean(c->model, vr[i], &v) != FMU_MODEL_OK) return fmi3Error;
        values[i] = v != 0;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    if (refused(component, "fmi3SetBoolean", SET_PHASES)) return fmi3Error;
    instance *c = component;
    if (bad_arrays(c, "fmi3SetBoolean", vr, nvr, values, nValues)) return fmi3Error;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_set_boolean(c->model, vr[i], values[i] ? 1 : 0, initialized(c)) != FMU_MODEL_OK)
            return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues)
{
    if (refused(component, "fmi3GetString", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    if (bad_arrays(c, "fmi3GetString", vr, nvr, values, nValues)) return fmi3Error;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_get_string(c->model, vr[i], &values[i]) != FMU_MODEL_OK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t nValues)
{
    if (refused(component, "fmi3SetString", SET_PHASES)) return fmi3Error;
    instance *c = component;
    if (bad_arrays(c, "fmi3SetString", vr, nvr, values, nValues)) return fmi3Error;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_set_string(c->model, vr[i], values[i], initialized(c)) != FMU_MODEL_OK) return fmi3Error;
    return fmi3OK;
}

/* The types the model has no variables of. */
#define NO_GET(type, label)                                                                                  \
    fmi3Status fmi3Get##type(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,            \
                             fmi3##type values[], size_t nValues)                                          \
    {                                                                                                        \
        (void)values; (void)nValues;                                                                         \
        return no_variables(component, "fmi3Get" #type, label, vr, nvr, ANY_PHASE);                          \
    }
#define NO_SET(type, label)                                                                                  \
    fmi3Status fmi3Set##type(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,            \
                             const fmi3##type values[], size_t nValues)                                    \
    {                                                                                                        \
        (void)values; (void)nValues;                                                                         \
        return no_variables(component, "fmi3Set" #type, label, vr, nvr, SET_PHASES);                         \
    }
#define NO_VARIABLES(type) NO_GET(type, #type) NO_SET(type, #type)

NO_VARIABLES(Float32)
NO_VARIABLES(Int8)
NO_VARIABLES(UInt8)
NO_VARIABLES(Int16)
NO_VARIABLES(UInt16)
NO_VARIABLES(Int32)
NO_VARIABLES(UInt32)
NO_VARIABLES(Int64)
NO_VARIABLES(UInt64)

fmi3Status fmi3GetBinary(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return no_variables(component, "fmi3GetBinary", "Binary", vr, nvr, ANY_PHASE);
}

fmi3Status fmi3SetBinary(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return no_variables(component, "fmi3SetBinary", "Binary", vr, nvr, SET_PHASES);
}

fmi3Status fmi3GetClock(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    (void)values;
    return no_variables(component, "fmi3GetClock", "Clock", vr, nvr, ANY_PHASE);
}

fmi3Status fmi3SetClock(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    (void)values;
    return no_variables(component, "fmi3SetClock", "Clock", vr, nvr, SET_PHASES);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance component, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    return unsupported(component, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance component, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    return unsupported(component, "fmi3GetVariableDependencies");
}

/* ---- FMU state --------------------------------------------------------------- */

static size_t state_size(void) { return rv_state_size(); }

fmi3Status fmi3GetFMUState(fmi3Instance component, fmi3FMUState *FMUState)
{
    if (refused(component, "fmi3GetFMUState", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    if (FMUState == NULL) { log_error(c, "fmi3GetFMUState: NULL FMUState pointer"); return fmi3Error; }
    unsigned char *buffer = *FMUState;
    if (buffer == NULL) {   /* a new state; an existing one is overwritten in place */
        buffer = c->memory.allocate(1, state_size());
        if (buffer == NULL) { log_error(c, "fmi3GetFMUState: out of memory"); return fmi3Error; }
    }
    rv_state_write(&STATE_FORMAT, (int)c->phase, c->time, c->model, buffer);
    *FMUState = buffer;
    return fmi3OK;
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

fmi3Status fmi3SetFMUState(fmi3Instance component, fmi3FMUState FMUState)
{
    if (refused(component, "fmi3SetFMUState", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    if (FMUState == NULL) { log_error(c, "fmi3SetFMUState: NULL FMU state"); return fmi3Error; }
    if (bad_state(c, FMUState, "fmi3SetFMUState")) return fmi3Error;
    int restored_phase = 0;
    double restored_time = 0.0;
    char why[RV_STATE_WHY_SIZE] = "";
    if (rv_state_restore(FMUState, c->model, &restored_phase, &restored_time, why, sizeof why) != FMU_MODEL_OK) {
        log_error(c, "fmi3SetFMUState: the FMU state was not restored (the instance is unchanged): %s", why);
        return fmi3Error;
    }
    c->phase = (phase)restored_phase;
    c->time = restored_time;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance component, fmi3FMUState *FMUState)
{
    if (refused(component, "fmi3FreeFMUState", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    if (FMUState == NULL) { log_error(c, "fmi3FreeFMUState: NULL FMUState pointer"); return fmi3Error; }
    if (*FMUState != NULL) c->memory.release(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance component, fmi3FMUState FMUState, size_t *size)
{
    if (refused(component, "fmi3SerializedFMUStateSize", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    if (FMUState == NULL || size == NULL) {
        log_error(c, "fmi3SerializedFMUStateSize: NULL argument");
        return fmi3Error;
    }
    *size = state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance component, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    if (refused(component, "fmi3SerializeFMUState", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    if (FMUState == NULL || serializedState == NULL || size < state_size()) {
        log_error(c, "fmi3SerializeFMUState: need a state and %zu bytes, got %zu", state_size(), size);
        return fmi3Error;
    }
    if (bad_state(c, FMUState, "fmi3SerializeFMUState")) return fmi3Error;
    memcpy(serializedState, FMUState, state_size());
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance component, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    if (refused(component, "fmi3DeserializeFMUState", ANY_PHASE)) return fmi3Error;
    instance *c = component;
    if (serializedState == NULL || FMUState == NULL || size != state_size()) {
        log_error(c, "fmi3DeserializeFMUState: expected %zu bytes, got %zu", state_size(), size);
        return fmi3Error;
    }
    if (bad_state(c, (const unsigned char *)serializedState, "fmi3DeserializeFMUState")) return fmi3Error;
    unsigned char *buffer = *FMUState != NULL ? *FMUState : c->memory.allocate(1, state_size());
    if (buffer == NULL) { log_error(c, "fmi3DeserializeFMUState: out of memory"); return fmi3Error; }
    memcpy(buffer, serializedState, state_size());
    *FMUState = buffer;
    return fmi3OK;
}

/* ---- derivatives, configuration, clocks (not supported) -------------------------- */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance component, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
                                        size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return unsupported(component, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance component, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
                                    const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
                                    size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return unsupported(component, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance component)
{
    return unsupported(component, "fmi3EnterConfigurationMode");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance component)
{
    return unsupported(component, "fmi3ExitConfigurationMode");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    return unsupported(component, "fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    return unsupported(component, "fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(component, "fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(component, "fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[])
{
    (void)vr; (void)nvr; (void)intervals;
    return unsupported(component, "fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(component, "fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(component, "fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(component, "fmi3SetShiftFraction");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance component)
{
    return unsupported(component, "fmi3EvaluateDiscreteStates");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance component, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    return unsupported(component, "fmi3UpdateDiscreteStates");
}

/* ---- model exchange (not supported) -------------------------------------------- */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance component)
{
    return unsupported(component, "fmi3EnterContinuousTimeMode");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance component, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(component, "fmi3CompletedIntegratorStep");
}

fmi3Status fmi3SetTime(fmi3Instance component, fmi3Float64 time)
{
    (void)time;
    return unsupported(component, "fmi3SetTime");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance component, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates; (void)nContinuousStates;
    return unsupported(component, "fmi3SetContinuousStates");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance component, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    (void)derivatives; (void)nContinuousStates;
    return unsupported(component, "fmi3GetContinuousStateDerivatives");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance component, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    (void)eventIndicators; (void)nEventIndicators;
    return unsupported(component, "fmi3GetEventIndicators");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance component, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    (void)continuousStates; (void)nContinuousStates;
    return unsupported(component, "fmi3GetContinuousStates");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance component, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    (void)nominals; (void)nContinuousStates;
    return unsupported(component, "fmi3GetNominalsOfContinuousStates");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance component, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return unsupported(component, "fmi3GetNumberOfEventIndicators");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance component, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return unsupported(component, "fmi3GetNumberOfContinuousStates");
}

/* ---- co-simulation ------------------------------------------------------------ */

fmi3Status fmi3EnterStepMode(fmi3Instance component)
{
    return unsupported(component, "fmi3EnterStepMode");   /* only from event mode, which this FMU has not */
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    return unsupported(component, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3DoStep(fmi3Instance component, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    if (refused(component, "fmi3DoStep", PHASE_STEP_MODE)) return fmi3Error;
    instance *c = component;
    if (eventHandlingNeeded == NULL || terminateSimulation == NULL || earlyReturn == NULL ||
        lastSuccessfulTime == NULL) {
        log_error(c, "fmi3DoStep: NULL output argument");
        return fmi3Error;
    }
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = currentCommunicationPoint;
    if (rv_bad_step_size(communicationStepSize)) {
        /* as the FMI 2 layer words it; NaN written "nan", as Python's :g does */
        double shown = isnan(communicationStepSize) ? fabs(communicationStepSize) : communicationStepSize;
        log_error(c, "%s: fmi3DoStep: communication step size %g s must be > 0 and finite", c->name, shown);
        return fmi3Error;
    }
    double t = currentCommunicationPoint;
    if (rv_bad_communication_point(t, c->time)) {   /* as the FMI 2 layer: NaN written "nan" */
        log_error(c, "%s: fmi3DoStep: currentCommunicationPoint %.17g s is not this instance's time %.17g s "
                  "(the start time, or where the last step ended; |t| <= %g s)", c->name,
                  isnan(t) ? fabs(t) : t, isnan(c->time) ? fabs(c->time) : c->time, RV_MAX_TIME_S);
        *lastSuccessfulTime = c->time;
        return fmi3Error;
    }
    c->time = t;   /* the host's point, accepted as the instance's time: where a refused step leaves it */
    *lastSuccessfulTime = c->time;
    fmu_model_status done = fmu_model_do_step(c->model, "fmi3DoStep", t, communicationStepSize);
    if (done == FMU_MODEL_OK) {
        c->time = t + communicationStepSize;
        *lastSuccessfulTime = c->time;
    } else if (done == FMU_MODEL_STOPPED) {
        /* The model stopped (the ground, the edge of its domain, a bad input; logged): fmi3OK with
           terminateSimulation, the FMU's request to end the run (4.2.1), at lastSuccessfulTime = the
           time of its outputs, the step's start (not fmi3Discard, whose output arguments are
           undefined: 2.2.4). An early return, where the importer allows one: the step ends short. */
        *terminateSimulation = fmi3True;
        *earlyReturn = c->early_return_allowed;
        return fmi3OK;
    }
    return status_of(done);
}

/* ---- scheduled execution (not supported) ---------------------------------------- */

fmi3Status fmi3ActivateModelPartition(fmi3Instance component, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    return unsupported(component, "fmi3ActivateModelPartition");
}
