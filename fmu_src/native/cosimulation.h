/* The generic co-simulation layer shared by FMI 2.0 and FMI 3.0 (cosimulation.c), as
   Reference-FMUs' cosimulation.c: the instance (name, allocator, phase, time, the
   host's logger), the phase machine, logging, refused and unsupported calls, the
   variable access of fmu_model.h and the FMU state through the envelope
   (state_envelope.h). It knows neither the model behind fmu_model.h nor an FMI
   version's types: fmi2Functions.c and fmi3Functions.c translate those (types,
   statuses, resource locations, the host's callbacks) and call in here, naming
   their function (__func__) for the messages. */
#ifndef RV_COSIMULATION_H
#define RV_COSIMULATION_H

#include <stddef.h>

#include "fmu_model.h"
#include "state_envelope.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

/* One bit each, the same in FMI 2 and FMI 3 (stepComplete there, Step Mode here): a
   state written by either layer stores it. */
typedef enum {
    FMU_INSTANTIATED = 1 << 0,
    FMU_INITIALIZATION = 1 << 1,
    FMU_STEP_MODE = 1 << 2,
    FMU_TERMINATED = 1 << 3,
} fmu_phase;

#define FMU_ANY_PHASE (FMU_INSTANTIATED | FMU_INITIALIZATION | FMU_STEP_MODE | FMU_TERMINATED)
#define FMU_SET_PHASES (FMU_INSTANTIATED | FMU_INITIALIZATION | FMU_STEP_MODE)
#define FMU_NOT_SUPPORTED 0   /* `allowed` of a call the FMU does not support in any phase */

/* The FMI statuses this layer returns, numbered as both FMI versions number them. */
typedef enum { FMU_OK = 0, FMU_DISCARD = 2, FMU_ERROR = 3 } fmu_status;

typedef struct fmu_instance fmu_instance;

/* What one FMI version gives the generic layer. */
typedef struct {
    /* Writes plain text to the host's logger (nothing when the host gave none). */
    void (*write)(const fmu_instance *c, fmu_status status, const char *category, const char *text);
    rv_state_format state;        /* its FMU states' magic and version (state_envelope.h) */
    const char *state_word;       /* how it spells its FMU state type: FMUstate, FMUState */
    const char *scope;            /* what the FMU supports, for "not supported" messages */
} fmu_layer;

struct fmu_instance {
    const fmu_layer *layer;
    char *name;
    void *environment;                   /* the host's, passed back with every message */
    void (*host_logger)(void);           /* the host's logger, which the layer's write casts back */
    rv_allocator memory;
    int logging_on;
    int early_return_allowed;            /* FMI 3: the importer's, at instantiation */
    fmu_phase phase;
    double time;   /* where the next doStep starts (s): the start time, then each step's end;
                      the time of the published outputs (the last successful time) */
    int discarded; /* the last doStep was not done (FMI 2: fmi2Terminated) */
    fmu_model *model;
};

/* NULL component, or a call not allowed in its phase (logged "<function>: not allowed in
   <phase>") or not supported at all (allowed FMU_NOT_SUPPORTED, logged): 1, the call refused.
   From an FMI function, FMU_REFUSED names it. */
int fmu_refused(void *component, const char *function, int allowed);
#define FMU_REFUSED(component, allowed) fmu_refused((component), __func__, (allowed))
/* An FMI function the FMU does not support (its first parameter `component`): refused with a
   logged message, `error` returned; `unused` voids the other parameters. */
#define FMU_UNSUPPORTED(type, error, name, parameters, unused)                                               \
    type name parameters                                                                                     \
    {                                                                                                        \
        unused;                                                                                              \
        FMU_REFUSED(component, FMU_NOT_SUPPORTED);                                                           \
        return error;                                                                                        \
    }

/* An error message (printf format) to the host, always. */
void fmu_log_error(const fmu_instance *c, const char *format, ...);

/* The host's allocate and release when it gives both, calloc and free otherwise. */
rv_allocator fmu_allocator(void *(*allocate)(size_t count, size_t size), void (*release)(void *pointer));

/* An instance on the stack, to log through before the instance exists. */
void fmu_probe(fmu_instance *probe, const fmu_layer *layer, const char *name, void *environment,
               void (*host_logger)(void));
/* 1 (logged) when the host gave no instance name. */
int fmu_missing_name(const fmu_instance *probe, const char *function, const char *name);
/* 1 (logged) when token (the word the version calls it: GUID, instantiation token) is not the model's. */
int fmu_wrong_token(const fmu_instance *probe, const char *function, const char *word, const char *token);
/* The instance of probe's name and host with a new model (resources: a folder path), or NULL (logged). */
fmu_instance *fmu_instantiate(const fmu_instance *probe, const char *function, rv_allocator memory,
                              const char *resources, int logging_on);
void fmu_free_instance(void *component);

fmu_status fmu_set_debug_logging(void *component, const char *function, int logging_on, size_t n_categories,
                                 const char *const categories[]);
/* start_time: where the steps start (FMI 3 gives it here; FMI 2 in fmi2SetupExperiment), or NULL. */
fmu_status fmu_enter_initialization(void *component, const char *function, const double *start_time);
fmu_status fmu_exit_initialization(void *component, const char *function);
fmu_status fmu_terminate(void *component, const char *function, int allowed);
fmu_status fmu_reset(void *component, const char *function);

/* 1 (logged) when an array is NULL for nvr > 0 or n_values is not nvr (every variable is a scalar). */
int fmu_bad_arrays(const fmu_instance *c, const char *function, const void *vr, size_t nvr, const void *values,
                   size_t n_values);
/* 1 while the host may still set parameters (before leaving initialization). */
int fmu_initialized(const fmu_instance *c);
fmu_status fmu_get_real(void *component, const char *function, const unsigned vr[], size_t nvr, double values[],
                        size_t n_values);
fmu_status fmu_set_real(void *component, const char *function, const unsigned vr[], size_t nvr,
                        const double values[], size_t n_values);
fmu_status fmu_get_string(void *component, const char *function, const unsigned vr[], size_t nvr,
                          const char *values[], size_t n_values);
fmu_status fmu_set_string(void *component, const char *function, const unsigned vr[], size_t nvr,
                          const char *const values[], size_t n_values);
/* A Get/Set of a type the model has none of (`what`: "an Integer"): fine for none, an error otherwise. */
fmu_status fmu_no_variables(void *component, const char *function, const char *what, const unsigned vr[],
                            size_t nvr, int allowed);

/* doStep: OK (done), STOPPED (the model stopped in it), DISCARD or ERROR (the model refused
   it), or FMU_STEP_REFUSED: a bad step size or communication point (logged), or the call
   refused (no instance, not in step mode). last_time: the time of the outputs after the call. */
enum { FMU_STEP_REFUSED = -1 };
int fmu_do_step(void *component, const char *function, double t, double step_size, double *last_time);

fmu_status fmu_get_state(void *component, const char *function, void **state);
fmu_status fmu_set_state(void *component, const char *function, const void *state);
fmu_status fmu_free_state(void *component, const char *function, void **state);
fmu_status fmu_serialized_state_size(void *component, const char *function, const void *state, size_t *size);
fmu_status fmu_serialize_state(void *component, const char *function, const void *state, void *bytes,
                               size_t size);
fmu_status fmu_deserialize_state(void *component, const char *function, const void *bytes, size_t size,
                                 void **state);

RV_INTERNAL_END

#endif
