/* The FMI 3.0 co-simulation functions over the generic layer (cosimulation.h): they
   translate FMI 3's types, statuses, resource path and callbacks, and nothing else.

   Co-simulation without event mode: Instantiated -> Initialization Mode -> Step
   Mode -> Terminated, and Reset back to Instantiated. Every fmi3* function is
   exported; what is not supported (model exchange, scheduled execution, event
   and configuration modes, clocks, derivatives, variable types the model has
   none of) returns fmi3Error with a logged message. The independent variable
   `time` (value reference FMI3_TIME_VALUE_REFERENCE, from the generated
   fmi3_config.h) is the instance's time: the model knows nothing of FMI. A step in
   which the model stops (fmu_model.h) returns fmi3OK with terminateSimulation. */
#include <stdio.h>
#include <string.h>

#include "cosimulation.h"
#include "fmi3Functions.h"
#include "fmi3_config.h"

static fmi3Status status3(fmu_status status)
{
    switch (status) {
    case FMU_OK: return fmi3OK;
    case FMU_DISCARD: return fmi3Discard;
    case FMU_ERROR: break;
    }
    return fmi3Error;
}

static void write3(const fmu_instance *c, fmu_status status, const char *category, const char *text)
{
    fmi3LogMessageCallback log_message = (fmi3LogMessageCallback)c->host_logger;
    if (log_message != NULL) log_message(c->environment, status3(status), category, text);
}

/* This layer's FMU states (state_envelope.h, as the FMI 2 layer's): its phase and time,
   the model's dynamic part, a checksum. Version 2: the first with the checksum; 3: the
   tables named by their contents' hash (a state restores into any instance). */
static const fmu_layer LAYER = {write3, {0x52563633u /* "RV63" */, 3u, FMU_ANY_PHASE}, "FMUState",
                                "co-simulation without event mode"};

/* A native resources path, without its trailing separator (FMI 3 gives one). */
static void resources_folder(const char *path, char *out, size_t size)
{
    snprintf(out, size, "%s", path ? path : "");
    size_t n = strlen(out);
    while (n > 1 && (out[n - 1] == '/' || out[n - 1] == '\\')) out[--n] = '\0';
}

/* ---- inquiry, logging -------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance component, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    return status3(fmu_set_debug_logging(component, __func__, loggingOn, nCategories, categories));
}

/* ---- life cycle -------------------------------------------------------------- */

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
    fmu_instance probe;
    fmu_probe(&probe, &LAYER, instanceName, instanceEnvironment, (void (*)(void))logMessage);
    if (fmu_missing_name(&probe, __func__, instanceName)) return NULL;
    if (fmu_wrong_token(&probe, __func__, "instantiation token", instantiationToken)) return NULL;
    if (eventModeUsed) {   /* FMI 3.0: only an FMU that declares hasEventMode may be asked for it */
        fmu_log_error(&probe, "%s: eventModeUsed is true, and this FMU has no event mode "
                      "(hasEventMode=\"false\"): co-simulation in step mode only", __func__);
        return NULL;
    }
    probe.early_return_allowed = earlyReturnAllowed;
    char resources[1024];
    resources_folder(resourcePath, resources, sizeof resources);
    return fmu_instantiate(&probe, __func__, fmu_allocator(NULL, NULL), resources, loggingOn);
}

/* Another interface type: refused before any instance exists. */
static fmi3Instance only_co_simulation(fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage,
                                       const char *function)
{
    fmu_instance probe;
    fmu_probe(&probe, &LAYER, NULL, environment, (void (*)(void))logMessage);
    fmu_log_error(&probe, "%s: only co-simulation is supported", function);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    return only_co_simulation(instanceEnvironment, logMessage, __func__);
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
    return only_co_simulation(instanceEnvironment, logMessage, __func__);
}

void fmi3FreeInstance(fmi3Instance component) { fmu_free_instance(component); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance component, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    return status3(fmu_enter_initialization(component, __func__, &startTime));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance component)
{
    return status3(fmu_exit_initialization(component, __func__));
}

fmi3Status fmi3Terminate(fmi3Instance component) { return status3(fmu_terminate(component, __func__, FMU_STEP_MODE)); }

fmi3Status fmi3Reset(fmi3Instance component) { return status3(fmu_reset(component, __func__)); }

/* ---- variables --------------------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    if (FMU_REFUSED(component, FMU_ANY_PHASE)) return fmi3Error;
    fmu_instance *c = component;
    if (fmu_bad_arrays(c, __func__, vr, nvr, values, nValues)) return fmi3Error;
    size_t i = 0;
    while (i < nvr && vr[i] != FMI3_TIME_VALUE_REFERENCE) i++;
    if (i == nvr) return status3(fmu_get_real(c, __func__, vr, nvr, values, nValues));   /* one call: no time */
    for (i = 0; i < nvr; i++) {
        if (vr[i] == FMI3_TIME_VALUE_REFERENCE) values[i] = c->time;
        else if (fmu_model_get_real(c->model, &vr[i], 1, &values[i]) != FMU_MODEL_OK) return fmi3Error;
    }
    return fmi3OK;
}

/* Sets the values before time, which cannot be set. */
fmi3Status fmi3SetFloat64(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    if (FMU_REFUSED(component, FMU_SET_PHASES)) return fmi3Error;
    fmu_instance *c = component;
    if (fmu_bad_arrays(c, __func__, vr, nvr, values, nValues)) return fmi3Error;
    size_t n = 0;
    while (n < nvr && vr[n] != FMI3_TIME_VALUE_REFERENCE) n++;
    if (fmu_set_real(c, __func__, vr, n, values, n) != FMU_OK) return fmi3Error;
    if (n == nvr) return fmi3OK;
    fmu_log_error(c, "%s: value reference %u: time is the independent variable and cannot be set", __func__, vr[n]);
    return fmi3Error;
}

fmi3Status fmi3GetBoolean(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    if (FMU_REFUSED(component, FMU_ANY_PHASE)) return fmi3Error;
    fmu_instance *c = component;
    if (fmu_bad_arrays(c, __func__, vr, nvr, values, nValues)) return fmi3Error;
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
    if (FMU_REFUSED(component, FMU_SET_PHASES)) return fmi3Error;
    fmu_instance *c = component;
    if (fmu_bad_arrays(c, __func__, vr, nvr, values, nValues)) return fmi3Error;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_set_boolean(c->model, vr[i], values[i] ? 1 : 0, fmu_initialized(c)) != FMU_MODEL_OK)
            return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues)
{
    return status3(fmu_get_string(component, __func__, vr, nvr, values, nValues));
}

fmi3Status fmi3SetString(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t nValues)
{
    return status3(fmu_set_string(component, __func__, vr, nvr, values, nValues));
}

/* The types the model has no variables of. */
#define NO_GET(type, what, arguments, unused)                                                                \
    fmi3Status fmi3Get##type(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, arguments)   \
    {                                                                                                        \
        unused;                                                                                              \
        return status3(fmu_no_variables(component, __func__, what, vr, nvr, FMU_ANY_PHASE));                 \
    }
#define NO_SET(type, what, arguments, unused)                                                                \
    fmi3Status fmi3Set##type(fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, arguments)   \
    {                                                                                                        \
        unused;                                                                                              \
        return status3(fmu_no_variables(component, __func__, what, vr, nvr, FMU_SET_PHASES));               \
    }
#define NO_VARIABLES(type)                                                                                   \
    NO_GET(type, "a " #type, fmi3##type values[] COMMA size_t nValues, (void)values; (void)nValues)          \
    NO_SET(type, "a " #type, const fmi3##type values[] COMMA size_t nValues, (void)values; (void)nValues)
#define COMMA ,

NO_VARIABLES(Float32)
NO_VARIABLES(Int8)
NO_VARIABLES(UInt8)
NO_VARIABLES(Int16)
NO_VARIABLES(UInt16)
NO_VARIABLES(Int32)
NO_VARIABLES(UInt32)
NO_VARIABLES(Int64)
NO_VARIABLES(UInt64)
NO_GET(Binary, "a Binary", size_t valueSizes[] COMMA fmi3Binary values[] COMMA size_t nValues,
       (void)valueSizes; (void)values; (void)nValues)
NO_SET(Binary, "a Binary", const size_t valueSizes[] COMMA const fmi3Binary values[] COMMA size_t nValues,
       (void)valueSizes; (void)values; (void)nValues)
NO_GET(Clock, "a Clock", fmi3Clock values[], (void)values)
NO_SET(Clock, "a Clock", const fmi3Clock values[], (void)values)

/* ---- FMU state --------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance component, fmi3FMUState *FMUState)
{
    return status3(fmu_get_state(component, __func__, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance component, fmi3FMUState FMUState)
{
    return status3(fmu_set_state(component, __func__, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance component, fmi3FMUState *FMUState)
{
    return status3(fmu_free_state(component, __func__, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance component, fmi3FMUState FMUState, size_t *size)
{
    return status3(fmu_serialized_state_size(component, __func__, FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance component, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    return status3(fmu_serialize_state(component, __func__, FMUState, serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance component, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    return status3(fmu_deserialize_state(component, __func__, serializedState, size, FMUState));
}

/* ---- co-simulation ------------------------------------------------------------ */

fmi3Status fmi3DoStep(fmi3Instance component, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    if (FMU_REFUSED(component, FMU_STEP_MODE)) return fmi3Error;
    fmu_instance *c = component;
    if (eventHandlingNeeded == NULL || terminateSimulation == NULL || earlyReturn == NULL ||
        lastSuccessfulTime == NULL) {
        fmu_log_error(c, "%s: NULL output argument", __func__);
        return fmi3Error;
    }
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    int done = fmu_do_step(c, __func__, currentCommunicationPoint, communicationStepSize, lastSuccessfulTime);
    if (done == FMU_MODEL_STOPPED) {
        /* The model stopped (the ground, the edge of its domain, a bad input; logged): fmi3OK with
           terminateSimulation, the FMU's request to end the run (4.2.1), at lastSuccessfulTime = the
           time of its outputs, the step's start (not fmi3Discard, whose output arguments are
           undefined: 2.2.4). An early return, where the importer allows one: the step ends short. */
        *terminateSimulation = fmi3True;
        *earlyReturn = c->early_return_allowed ? fmi3True : fmi3False;
        return fmi3OK;
    }
    if (done == FMU_MODEL_OK) return fmi3OK;
    return done == FMU_MODEL_DISCARD ? fmi3Discard : fmi3Error;
}

/* ---- not supported: model exchange, scheduled execution, event and configuration modes,
   clocks, derivatives ------------------------------------------------------------------ */

#define UNSUPPORTED3(name, parameters, unused) FMU_UNSUPPORTED(fmi3Status, fmi3Error, name, parameters, unused)

UNSUPPORTED3(fmi3EnterEventMode, (fmi3Instance component), (void)0)
UNSUPPORTED3(fmi3GetNumberOfVariableDependencies,
             (fmi3Instance component, fmi3ValueReference valueReference, size_t *nDependencies),
             (void)valueReference; (void)nDependencies)
UNSUPPORTED3(fmi3GetVariableDependencies,
             (fmi3Instance component, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
              fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
              fmi3DependencyKind dependencyKinds[], size_t nDependencies),
             (void)dependent; (void)elementIndicesOfDependent; (void)independents;
             (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies)
UNSUPPORTED3(fmi3GetDirectionalDerivative,
             (fmi3Instance component, const fmi3ValueReference unknowns[], size_t nUnknowns,
              const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
              fmi3Float64 sensitivity[], size_t nSensitivity),
             (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
             (void)sensitivity; (void)nSensitivity)
UNSUPPORTED3(fmi3GetAdjointDerivative,
             (fmi3Instance component, const fmi3ValueReference unknowns[], size_t nUnknowns,
              const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
              fmi3Float64 sensitivity[], size_t nSensitivity),
             (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
             (void)sensitivity; (void)nSensitivity)
UNSUPPORTED3(fmi3EnterConfigurationMode, (fmi3Instance component), (void)0)
UNSUPPORTED3(fmi3ExitConfigurationMode, (fmi3Instance component), (void)0)
UNSUPPORTED3(fmi3GetIntervalDecimal,
             (fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 intervals[],
              fmi3IntervalQualifier qualifiers[]),
             (void)vr; (void)nvr; (void)intervals; (void)qualifiers)
UNSUPPORTED3(fmi3GetIntervalFraction,
             (fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
              fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]),
             (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers)
UNSUPPORTED3(fmi3GetShiftDecimal,
             (fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[]),
             (void)vr; (void)nvr; (void)shifts)
UNSUPPORTED3(fmi3GetShiftFraction,
             (fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
              fmi3UInt64 resolutions[]),
             (void)vr; (void)nvr; (void)counters; (void)resolutions)
UNSUPPORTED3(fmi3SetIntervalDecimal,
             (fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 intervals[]),
             (void)vr; (void)nvr; (void)intervals)
UNSUPPORTED3(fmi3SetIntervalFraction,
             (fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 counters[],
              const fmi3UInt64 resolutions[]),
             (void)vr; (void)nvr; (void)counters; (void)resolutions)
UNSUPPORTED3(fmi3SetShiftDecimal,
             (fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 shifts[]),
             (void)vr; (void)nvr; (void)shifts)
UNSUPPORTED3(fmi3SetShiftFraction,
             (fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 counters[],
              const fmi3UInt64 resolutions[]),
             (void)vr; (void)nvr; (void)counters; (void)resolutions)
UNSUPPORTED3(fmi3EvaluateDiscreteStates, (fmi3Instance component), (void)0)
UNSUPPORTED3(fmi3UpdateDiscreteStates,
             (fmi3Instance component, fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
              fmi3Boolean *nominalsOfContinuousStatesChanged, fmi3Boolean *valuesOfContinuousStatesChanged,
              fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime),
             (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
             (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime)
UNSUPPORTED3(fmi3EnterContinuousTimeMode, (fmi3Instance component), (void)0)
UNSUPPORTED3(fmi3CompletedIntegratorStep,
             (fmi3Instance component, fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *enterEventMode,
              fmi3Boolean *terminateSimulation),
             (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation)
UNSUPPORTED3(fmi3SetTime, (fmi3Instance component, fmi3Float64 time), (void)time)
UNSUPPORTED3(fmi3SetContinuousStates,
             (fmi3Instance component, const fmi3Float64 continuousStates[], size_t nContinuousStates),
             (void)continuousStates; (void)nContinuousStates)
UNSUPPORTED3(fmi3GetContinuousStateDerivatives,
             (fmi3Instance component, fmi3Float64 derivatives[], size_t nContinuousStates),
             (void)derivatives; (void)nContinuousStates)
UNSUPPORTED3(fmi3GetEventIndicators, (fmi3Instance component, fmi3Float64 eventIndicators[], size_t nEventIndicators),
             (void)eventIndicators; (void)nEventIndicators)
UNSUPPORTED3(fmi3GetContinuousStates,
             (fmi3Instance component, fmi3Float64 continuousStates[], size_t nContinuousStates),
             (void)continuousStates; (void)nContinuousStates)
UNSUPPORTED3(fmi3GetNominalsOfContinuousStates,
             (fmi3Instance component, fmi3Float64 nominals[], size_t nContinuousStates),
             (void)nominals; (void)nContinuousStates)
UNSUPPORTED3(fmi3GetNumberOfEventIndicators, (fmi3Instance component, size_t *nEventIndicators),
             (void)nEventIndicators)
UNSUPPORTED3(fmi3GetNumberOfContinuousStates, (fmi3Instance component, size_t *nContinuousStates),
             (void)nContinuousStates)
UNSUPPORTED3(fmi3EnterStepMode, (fmi3Instance component), (void)0)   /* only from event mode, which it has not */
UNSUPPORTED3(fmi3GetOutputDerivatives,
             (fmi3Instance component, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 orders[],
              fmi3Float64 values[], size_t nValues),
             (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues)
UNSUPPORTED3(fmi3ActivateModelPartition,
             (fmi3Instance component, fmi3ValueReference clockReference, fmi3Float64 activationTime),
             (void)clockReference; (void)activationTime)
