/* The contract between the generic co-simulation layer (cosimulation.c, for FMI 2 and
   FMI 3) and one model (rv6dof/slave.c, thrust_law/thrust_law_model.c): the layer
   knows nothing of the vehicle, the model knows nothing of FMI. Where a model message
   names the FMI function the host called, the layer passes its name. */
#ifndef RV_FMU_MODEL_H
#define RV_FMU_MODEL_H

#include <stddef.h>

#include "memory.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

typedef struct fmu_model fmu_model;

/* How a model message is logged: an error (fmi2Error / fmi3Error, always), or
   information (OK, category logAll, when the host turned logging on). */
typedef enum { FMU_MODEL_LOG_ERROR = 0, FMU_MODEL_LOG_INFO = 1 } fmu_model_log_kind;

/* Receives every message of the model. */
typedef void (*fmu_model_logger)(void *context, fmu_model_log_kind kind, const char *message);

/* DISCARD: refused, the model unchanged. STOPPED, from fmu_model_do_step only: the model
   stopped in this step by one of its stop rules (it left its domain, or an input is bad):
   the step is not taken, the published state stays that of the step's start, and every
   later step is refused with DISCARD. */
typedef enum { FMU_MODEL_OK = 0, FMU_MODEL_DISCARD = 1, FMU_MODEL_ERROR = 2, FMU_MODEL_STOPPED = 3 } fmu_model_status;

const char *fmu_model_guid(void);

/* A new model with its variables at their defaults; NULL when out of memory.
   resources: the FMU's resources folder (a path), or "" when the host gave none. */
fmu_model *fmu_model_new(const rv_allocator *memory, const char *resources, fmu_model_logger logger,
                         void *context);
void fmu_model_free(fmu_model *model);
/* Back to the state after fmu_model_new (variables at their defaults). */
void fmu_model_reset(fmu_model *model);

/* initialized: the host has left initialization mode (parameters are then fixed). */
fmu_model_status fmu_model_set_real(fmu_model *model, unsigned vr, double value, int initialized);
fmu_model_status fmu_model_get_real(fmu_model *model, const unsigned *vr, size_t n, double *values);
fmu_model_status fmu_model_set_boolean(fmu_model *model, unsigned vr, int value, int initialized);
fmu_model_status fmu_model_get_boolean(fmu_model *model, unsigned vr, int *value);
fmu_model_status fmu_model_set_string(fmu_model *model, unsigned vr, const char *value, int initialized);
fmu_model_status fmu_model_get_string(fmu_model *model, unsigned vr, const char **value);

/* Check parameters, load tables, build the model. Problems are logged and make
   every later step return DISCARD; the call itself returns OK then. */
fmu_model_status fmu_model_exit_initialization(fmu_model *model);
/* function: the layer's doStep (fmi2DoStep, fmi3DoStep), as messages name it. OK, DISCARD
   (refused: a bad step, or the model has stopped) or STOPPED (it stops in this step). */
fmu_model_status fmu_model_do_step(fmu_model *model, const char *function, double current_time, double step_size);

/* The dynamic part of the model (variables, state, stop reason), as plain bytes. */
size_t fmu_model_state_size(void);
void fmu_model_state_save(const fmu_model *model, void *buffer);
/* OK, or ERROR with the model unchanged and why it was refused in why (size bytes), which
   the model does not log: the layer does, naming its function. */
fmu_model_status fmu_model_state_restore(fmu_model *model, const void *buffer, char *why, size_t size);

RV_INTERNAL_END

#endif
