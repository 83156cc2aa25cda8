/* The generic co-simulation layer of FMI 2.0 and FMI 3.0 (cosimulation.h). Errors are
   always logged through the host's logger, whatever loggingOn says; the model's
   information only when logging is on. */
#include "cosimulation.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "communication.h"

/* ---- logging, refusing ------------------------------------------------------------ */

void fmu_log_error(const fmu_instance *c, const char *format, ...)
{
    char text[8192];
    va_list arguments;
    va_start(arguments, format);
    vsnprintf(text, sizeof text, format, arguments);
    va_end(arguments);
    c->layer->write(c, FMU_ERROR, "logStatusError", text);
}

/* The model's messages, prefixed with the instance name (as the Python slave logs):
   errors always, information (OK, as pythonfmu's logAll) when logging is on. */
static void model_logger(void *context, fmu_model_log_kind kind, const char *message)
{
    const fmu_instance *c = context;
    if (kind == FMU_MODEL_LOG_INFO && !c->logging_on) return;
    char text[8192 + 256];
    snprintf(text, sizeof text, "%s: %s", c->name, message);
    if (kind == FMU_MODEL_LOG_INFO) c->layer->write(c, FMU_OK, "logAll", text);
    else c->layer->write(c, FMU_ERROR, "logStatusError", text);
}

/* A stop of the model is a discarded step, as the Python slave's do_step returning False. */
static fmu_status status_of(fmu_model_status status)
{
    if (status == FMU_MODEL_OK) return FMU_OK;
    return status == FMU_MODEL_DISCARD || status == FMU_MODEL_STOPPED ? FMU_DISCARD : FMU_ERROR;
}

static const char *phase_name(fmu_phase p)
{
    switch (p) {
    case FMU_INSTANTIATED: return "instantiated";
    case FMU_INITIALIZATION: return "initialization mode";
    case FMU_STEP_MODE: return "step mode";
    case FMU_TERMINATED: return "terminated";
    }
    return "unknown";
}

int fmu_refused(void *component, const char *function, int allowed)
{
    if (component == NULL) return 1;
    fmu_instance *c = component;
    if (allowed == FMU_NOT_SUPPORTED) {
        fmu_log_error(c, "%s: not supported by this FMU (%s)", function, c->layer->scope);
        return 1;
    }
    if ((int)c->phase & allowed) return 0;
    fmu_log_error(c, "%s: not allowed in %s", function, phase_name(c->phase));
    return 1;
}

/* ---- life cycle ---------------------------------------------------------------- */

static void *plain_allocate(size_t count, size_t size) { return calloc(count ? count : 1, size ? size : 1); }

rv_allocator fmu_allocator(void *(*allocate)(size_t count, size_t size), void (*release)(void *pointer))
{
    rv_allocator memory = {plain_allocate, free};
    if (allocate != NULL && release != NULL) {
        memory.allocate = allocate;
        memory.release = release;
    }
    return memory;
}

void fmu_probe(fmu_instance *probe, const fmu_layer *layer, const char *name, void *environment,
               void (*host_logger)(void))
{
    memset(probe, 0, sizeof *probe);
    probe->layer = layer;
    probe->name = (char *)(name ? name : "?");
    probe->environment = environment;
    probe->host_logger = host_logger;
}

int fmu_missing_name(const fmu_instance *probe, const char *function, const char *name)
{
    if (name != NULL && name[0] != '\0') return 0;
    fmu_log_error(probe, "%s: missing instance name", function);
    return 1;
}

int fmu_wrong_token(const fmu_instance *probe, const char *function, const char *word, const char *token)
{
    if (token != NULL && strcmp(token, fmu_model_guid()) == 0) return 0;
    fmu_log_error(probe, "%s: %s %s is not this FMU's %s", function, word, token ? token : "(null)",
                  fmu_model_guid());
    return 1;
}

fmu_instance *fmu_instantiate(const fmu_instance *probe, const char *function, rv_allocator memory,
                              const char *resources, int logging_on)
{
    fmu_instance *c = memory.allocate(1, sizeof *c);
    size_t length = strlen(probe->name) + 1;
    char *name = memory.allocate(length, 1);
    if (c == NULL || name == NULL) {
        fmu_log_error(probe, "%s: out of memory", function);
        if (c) memory.release(c);
        if (name) memory.release(name);
        return NULL;
    }
    memcpy(name, probe->name, length);
    *c = *probe;
    c->name = name;
    c->memory = memory;
    c->logging_on = logging_on;
    c->phase = FMU_INSTANTIATED;
    c->time = 0.0;
    c->model = fmu_model_new(&c->memory, resources, model_logger, c);
    if (c->model == NULL) {
        fmu_log_error(c, "%s: out of memory", function);
        memory.release(name);
        memory.release(c);
        return NULL;
    }
    return c;
}

void fmu_free_instance(void *component)
{
    if (component == NULL) return;
    fmu_instance *c = component;
    rv_allocator memory = c->memory;
    fmu_model_free(c->model);
    memory.release(c->name);
    memory.release(c);
}

fmu_status fmu_set_debug_logging(void *component, const char *function, int logging_on, size_t n_categories,
                                 const char *const categories[])
{
    if (fmu_refused(component, function, FMU_ANY_PHASE)) return FMU_ERROR;
    fmu_instance *c = component;
    if (n_categories > 0 && categories == NULL) {
        fmu_log_error(c, "%s: NULL categories for %zu categories", function, n_categories);
        return FMU_ERROR;
    }
    static const char *const known[] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                        "logStatusFatal", "logAll"};
    for (size_t i = 0; i < n_categories; i++) {
        int found = 0;
        for (size_t k = 0; k < sizeof known / sizeof known[0]; k++)
            found |= categories[i] != NULL && strcmp(categories[i], known[k]) == 0;
        if (!found) {
            fmu_log_error(c, "%s: unknown log category %s", function, categories[i] ? categories[i] : "(null)");
            return FMU_ERROR;
        }
    }
    c->logging_on = logging_on;
    return FMU_OK;
}

fmu_status fmu_enter_initialization(void *component, const char *function, const double *start_time)
{
    if (fmu_refused(component, function, FMU_INSTANTIATED)) return FMU_ERROR;
    fmu_instance *c = component;
    c->phase = FMU_INITIALIZATION;
    if (start_time != NULL) c->time = *start_time;
    return FMU_OK;
}

/* Co-simulation without event mode goes straight to step mode. */
fmu_status fmu_exit_initialization(void *component, const char *function)
{
    if (fmu_refused(component, function, FMU_INITIALIZATION)) return FMU_ERROR;
    fmu_instance *c = component;
    fmu_status status = status_of(fmu_model_exit_initialization(c->model));
    c->phase = FMU_STEP_MODE;
    c->discarded = 0;
    return status;
}

fmu_status fmu_terminate(void *component, const char *function, int allowed)
{
    if (fmu_refused(component, function, allowed)) return FMU_ERROR;
    ((fmu_instance *)component)->phase = FMU_TERMINATED;
    return FMU_OK;
}

fmu_status fmu_reset(void *component, const char *function)
{
    if (fmu_refused(component, function, FMU_ANY_PHASE)) return FMU_ERROR;
    fmu_instance *c = component;
    fmu_model_reset(c->model);
    c->phase = FMU_INSTANTIATED;
    c->time = 0.0;
    c->discarded = 0;
    return FMU_OK;
}

/* ---- variables --------------------------------------------------------------- */

int fmu_bad_arrays(const fmu_instance *c, const char *function, const void *vr, size_t nvr, const void *values,
                   size_t n_values)
{
    if (nvr > 0 && (vr == NULL || values == NULL)) {
        fmu_log_error(c, "%s: NULL array for %zu values", function, nvr);
        return 1;
    }
    if (n_values != nvr) {
        fmu_log_error(c, "%s: %zu values for %zu scalar variables", function, n_values, nvr);
        return 1;
    }
    return 0;
}

int fmu_initialized(const fmu_instance *c) { return c->phase == FMU_STEP_MODE || c->phase == FMU_TERMINATED; }

/* The instance when the call is allowed and its arrays are good, else NULL (logged). */
static fmu_instance *checked(void *component, const char *function, int allowed, const void *vr, size_t nvr,
                             const void *values, size_t n_values)
{
    if (fmu_refused(component, function, allowed)) return NULL;
    return fmu_bad_arrays(component, function, vr, nvr, values, n_values) ? NULL : component;
}

fmu_status fmu_get_real(void *component, const char *function, const unsigned vr[], size_t nvr, double values[],
                        size_t n_values)
{
    fmu_instance *c = checked(component, function, FMU_ANY_PHASE, vr, nvr, values, n_values);
    return c == NULL ? FMU_ERROR : status_of(fmu_model_get_real(c->model, vr, nvr, values));
}

fmu_status fmu_set_real(void *component, const char *function, const unsigned vr[], size_t nvr,
                        const double values[], size_t n_values)
{
    fmu_instance *c = checked(component, function, FMU_SET_PHASES, vr, nvr, values, n_values);
    if (c == NULL) return FMU_ERROR;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_set_real(c->model, vr[i], values[i], fmu_initialized(c)) != FMU_MODEL_OK) return FMU_ERROR;
    return FMU_OK;
}

fmu_status fmu_get_string(void *component, const char *function, const unsigned vr[], size_t nvr,
                          const char *values[], size_t n_values)
{
    fmu_instance *c = checked(component, function, FMU_ANY_PHASE, vr, nvr, values, n_values);
    if (c == NULL) return FMU_ERROR;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_get_string(c->model, vr[i], &values[i]) != FMU_MODEL_OK) return FMU_ERROR;
    return FMU_OK;
}

fmu_status fmu_set_string(void *component, const char *function, const unsigned vr[], size_t nvr,
                          const char *const values[], size_t n_values)
{
    fmu_instance *c = checked(component, function, FMU_SET_PHASES, vr, nvr, values, n_values);
    if (c == NULL) return FMU_ERROR;
    for (size_t i = 0; i < nvr; i++)
        if (fmu_model_set_string(c->model, vr[i], values[i], fmu_initialized(c)) != FMU_MODEL_OK) return FMU_ERROR;
    return FMU_OK;
}

fmu_status fmu_no_variables(void *component, const char *function, const char *what, const unsigned vr[],
                            size_t nvr, int allowed)
{
    if (fmu_refused(component, function, allowed)) return FMU_ERROR;
    if (nvr == 0) return FMU_OK;
    fmu_log_error(component, "%s: value reference %u is not %s variable (there are none)", function,
                  vr ? vr[0] : 0u, what);
    return FMU_ERROR;
}

/* ---- stepping ------------------------------------------------------------------ */

/* The Python slaves' words: prefixed with the instance name, and NaN as Python's :g writes
   it ("nan", where glibc's %g writes a negative NaN "-nan"). */
int fmu_do_step(void *component, const char *function, double t, double step_size, double *last_time)
{
    fmu_instance *c = component;
    c->discarded = 1;   /* until the step is done */
    *last_time = t;
    if (rv_bad_step_size(step_size)) {
        double shown = isnan(step_size) ? fabs(step_size) : step_size;
        fmu_log_error(c, "%s: %s: communication step size %g s must be > 0 and finite", c->name, function, shown);
        return FMU_STEP_REFUSED;
    }
    if (rv_bad_communication_point(t, c->time)) {
        fmu_log_error(c, "%s: %s: currentCommunicationPoint %.17g s is not this instance's time %.17g s "
                      "(the start time, or where the last step ended; |t| <= %g s)", c->name, function,
                      isnan(t) ? fabs(t) : t, isnan(c->time) ? fabs(c->time) : c->time, RV_MAX_TIME_S);
        *last_time = c->time;
        return FMU_STEP_REFUSED;
    }
    c->time = t;   /* the host's point, accepted as the instance's time: where a refused step leaves it */
    *last_time = c->time;
    fmu_model_status done = fmu_model_do_step(c->model, function, t, step_size);
    if (done == FMU_MODEL_OK) {
        c->time = t + step_size;
        c->discarded = 0;
        *last_time = c->time;
    }
    return (int)done;
}

/* ---- FMU state --------------------------------------------------------------- */

/* The instance when the call is allowed and given a state pointer, else NULL (logged). */
static fmu_instance *with_state_pointer(void *component, const char *function, void **state)
{
    if (fmu_refused(component, function, FMU_ANY_PHASE)) return NULL;
    fmu_instance *c = component;
    if (state != NULL) return c;
    fmu_log_error(c, "%s: NULL %s pointer", function, c->layer->state_word);
    return NULL;
}

fmu_status fmu_get_state(void *component, const char *function, void **state)
{
    fmu_instance *c = with_state_pointer(component, function, state);
    if (c == NULL) return FMU_ERROR;
    unsigned char *buffer = *state;
    if (buffer == NULL) {   /* a new state; an existing one is overwritten in place */
        buffer = c->memory.allocate(1, rv_state_size());
        if (buffer == NULL) { fmu_log_error(c, "%s: out of memory", function); return FMU_ERROR; }
    }
    rv_state_write(&c->layer->state, (int)c->phase, c->time, c->model, buffer);
    *state = buffer;
    return FMU_OK;
}

/* Logs and returns 1 unless buffer holds an FMU state this layer wrote, intact
   (rv_state_problem). The model checks its own part when the state is set. */
static int bad_state(const fmu_instance *c, const unsigned char *buffer, const char *function)
{
    char why[512];
    if (rv_state_problem(&c->layer->state, buffer, function, why, sizeof why) == 0) return 0;
    fmu_log_error(c, "%s", why);
    return 1;
}

fmu_status fmu_set_state(void *component, const char *function, const void *state)
{
    if (fmu_refused(component, function, FMU_ANY_PHASE)) return FMU_ERROR;
    fmu_instance *c = component;
    if (state == NULL) { fmu_log_error(c, "%s: NULL FMU state", function); return FMU_ERROR; }
    if (bad_state(c, state, function)) return FMU_ERROR;
    int restored_phase = 0;
    double restored_time = 0.0;
    char why[RV_STATE_WHY_SIZE] = "";
    if (rv_state_restore(state, c->model, &restored_phase, &restored_time, why, sizeof why) != FMU_MODEL_OK) {
        fmu_log_error(c, "%s: the FMU state was not restored (the instance is unchanged): %s", function, why);
        return FMU_ERROR;
    }
    c->phase = (fmu_phase)restored_phase;
    c->time = restored_time;
    c->discarded = 0;   /* no step discarded since that state */
    return FMU_OK;
}

fmu_status fmu_free_state(void *component, const char *function, void **state)
{
    fmu_instance *c = with_state_pointer(component, function, state);
    if (c == NULL) return FMU_ERROR;
    if (*state != NULL) c->memory.release(*state);
    *state = NULL;
    return FMU_OK;
}

fmu_status fmu_serialized_state_size(void *component, const char *function, const void *state, size_t *size)
{
    if (fmu_refused(component, function, FMU_ANY_PHASE)) return FMU_ERROR;
    fmu_instance *c = component;
    if (state == NULL || size == NULL) {
        fmu_log_error(c, "%s: NULL argument", function);
        return FMU_ERROR;
    }
    *size = rv_state_size();
    return FMU_OK;
}

fmu_status fmu_serialize_state(void *component, const char *function, const void *state, void *bytes,
                               size_t size)
{
    if (fmu_refused(component, function, FMU_ANY_PHASE)) return FMU_ERROR;
    fmu_instance *c = component;
    if (state == NULL || bytes == NULL || size < rv_state_size()) {
        fmu_log_error(c, "%s: need a state and %zu bytes, got %zu", function, rv_state_size(), size);
        return FMU_ERROR;
    }
    if (bad_state(c, state, function)) return FMU_ERROR;
    memcpy(bytes, state, rv_state_size());
    return FMU_OK;
}

fmu_status fmu_deserialize_state(void *component, const char *function, const void *bytes, size_t size,
                                 void **state)
{
    if (fmu_refused(component, function, FMU_ANY_PHASE)) return FMU_ERROR;
    fmu_instance *c = component;
    if (bytes == NULL || state == NULL || size != rv_state_size()) {
        fmu_log_error(c, "%s: expected %zu bytes, got %zu", function, rv_state_size(), size);
        return FMU_ERROR;
    }
    if (bad_state(c, bytes, function)) return FMU_ERROR;
    unsigned char *buffer = *state != NULL ? *state : c->memory.allocate(1, rv_state_size());
    if (buffer == NULL) { fmu_log_error(c, "%s: out of memory", function); return FMU_ERROR; }
    memcpy(buffer, bytes, rv_state_size());
    *state = buffer;
    return FMU_OK;
}
