/* ThrustLaw_native: the thrust augmentation law behind the FMI layer (mirror of
   fmu_src/ThrustLaw.py and rv6dof/thrust_law.py).

   T = clamp(mass a_ref - F_Ax_aero, 0, thrust_max) in mode drag_compensation, 0
   when off; `thrust` follows the inputs at once (computed when read). Variables,
   defaults and limits come from the generated thrust_law_table.h. Bad input never
   crashes: a bad parameter or input is logged naming it and its value, the
   command is then 0 N and every later step returns DISCARD, as the Python slave. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmu_model.h"
#include "text.h"
#include "thrust_law_table.h"

enum { MODE_SIZE = 256, PROBLEMS_SIZE = 1024 };   /* input problems: three short sentences at most */

/* Everything an FMU state holds: plain data, copied as bytes. */
typedef struct {
    double reals[TL_N_REALS];
    char mode[MODE_SIZE];
    int stopped;                         /* the Python slave's _stopped is not None */
    char stopped_reason[RV_MESSAGE_SIZE];
} dynamic_part;

struct fmu_model {
    rv_allocator memory;
    fmu_model_logger logger;
    void *context;
    dynamic_part d;
    char message[2 * RV_MESSAGE_SIZE];
};

const char *fmu_model_guid(void) { return TL_GUID; }

static void report(fmu_model *model, const char *message)
{
    model->logger(model->context, FMU_MODEL_LOG_ERROR, message);
}

static fmu_model_status refuse(fmu_model *model, const char *format, unsigned vr, const char *what)
{
    snprintf(model->message, sizeof model->message, format, vr, what);
    report(model, model->message);
    return FMU_MODEL_ERROR;
}

static void set_defaults(fmu_model *model)
{
    dynamic_part *d = &model->d;
    memset(d, 0, sizeof *d);
    for (int i = 0; i < TL_N_REALS; i++) d->reals[i] = TL_REAL_STARTS[i];
    snprintf(d->mode, sizeof d->mode, "%s", TL_DEFAULT_MODE);
    d->stopped = 1;
    snprintf(d->stopped_reason, sizeof d->stopped_reason, "not initialised");
}

fmu_model *fmu_model_new(const rv_allocator *memory, const char *resources, fmu_model_logger logger,
                         void *context)
{
    (void)resources;
    fmu_model *model = memory->allocate(1, sizeof *model);
    if (model == NULL) return NULL;
    model->memory = *memory;
    model->logger = logger;
    model->context = context;
    set_defaults(model);
    return model;
}

void fmu_model_free(fmu_model *model)
{
    if (model == NULL) return;
    rv_allocator memory = model->memory;
    memory.release(model);
}

void fmu_model_reset(fmu_model *model) { set_defaults(model); }

/* ---- the law (rv6dof.thrust_law) ------------------------------------------------- */

/* thrust_command: T (N) = clamp(mass a_ref - F_Ax_aero, 0, thrust_max), 0 when off. */
static double thrust_command(const dynamic_part *d)
{
    if (strcmp(d->mode, "off") == 0) return 0.0;
    double thrust_max = d->reals[TL_VR_thrust_max];
    double demand = d->reals[TL_VR_mass] * d->reals[TL_VR_a_ref] - d->reals[TL_VR_F_Ax_aero];
    if (demand <= 0.0) return 0.0;
    return demand > thrust_max ? thrust_max : demand;
}

/* input_problems: every input that makes no command, '; '-joined into out; 0 when none. */
static int input_problems(const dynamic_part *d, char *out, size_t size)
{
    static const unsigned inputs[] = {TL_VR_a_ref, TL_VR_F_Ax_aero, TL_VR_mass};
    char value[RV_REPR_SIZE];
    size_t n = 0;
    out[0] = '\0';
    for (size_t i = 0; i < sizeof inputs / sizeof inputs[0]; i++) {
        double x = d->reals[inputs[i]];
        if (!isfinite(x) && n < size)
            n += (size_t)snprintf(out + n, size - n, "%sinput %s = %s is not finite", n ? "; " : "",
                                  TL_NAMES[inputs[i]], rv_repr_double(x, value));
    }
    double mass = d->reals[TL_VR_mass];
    if (isfinite(mass) && mass <= 0.0 && n < size)
        n += (size_t)snprintf(out + n, size - n, "%sinput mass = %s must be > 0 kg (connect the vehicle's "
                              "output mass)", n ? "; " : "", rv_repr_double(mass, value));
    return n > 0;
}

/* parameter_problems: each invalid parameter, logged on its own and '; '-joined into out. */
static int parameter_problems(fmu_model *model, char *out, size_t size)
{
    dynamic_part *d = &model->d;
    char text[RV_REPR_SIZE + MODE_SIZE], value[RV_REPR_SIZE];
    size_t n = 0;
    out[0] = '\0';
    int known = 0;
    for (int i = 0; i < TL_N_MODES; i++) known |= strcmp(d->mode, TL_MODES[i]) == 0;
    if (!known) {
        snprintf(model->message, sizeof model->message, "parameter mode = %s must be one of %s",
                 rv_repr_string(d->mode, text, sizeof text), TL_MODES_TEXT);
        report(model, model->message);
        n += (size_t)snprintf(out + n, size - n, "%s", model->message);
    }
    double thrust_max = d->reals[TL_VR_thrust_max];
    const char *limit = NULL;
    if (!isfinite(thrust_max)) limit = "is not finite";
    else if (thrust_max < TL_THRUST_MAX_LOWER) limit = "must be >= " TL_THRUST_MAX_LOWER_REPR " N";
    else if (thrust_max > TL_THRUST_MAX_UPPER) limit = "must be <= " TL_THRUST_MAX_UPPER_REPR " N";
    if (limit != NULL && n < size) {
        snprintf(model->message, sizeof model->message, "parameter thrust_max = %s %s",
                 rv_repr_double(thrust_max, value), limit);
        report(model, model->message);
        n += (size_t)snprintf(out + n, size - n, "%s%s", n ? "; " : "", model->message);
    }
    return n > 0;
}

/* ---- variables ---------------------------------------------------------------- */

fmu_model_status fmu_model_set_real(fmu_model *model, unsigned vr, double value, int initialized)
{
    if (vr >= TL_N_REALS) return refuse(model, "value reference %u is not a Real variable%s", vr, "");
    if (vr == TL_VR_thrust)
        return refuse(model, "value reference %u: %s is an output and cannot be set", vr, TL_NAMES[vr]);
    if (vr == TL_VR_thrust_max && initialized)
        return refuse(model, "value reference %u: %s is a fixed parameter, set only before "
                      "initialization ends", vr, TL_NAMES[vr]);
    model->d.reals[vr] = value;
    return FMU_MODEL_OK;
}

fmu_model_status fmu_model_get_real(fmu_model *model, const unsigned *vr, size_t n, double *values)
{
    char problems[PROBLEMS_SIZE];
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= TL_N_REALS) return refuse(model, "value reference %u is not a Real variable%s", vr[i], "");
        if (vr[i] != TL_VR_thrust) values[i] = model->d.reals[vr[i]];
        else if (model->d.stopped || input_problems(&model->d, problems, sizeof problems)) values[i] = 0.0;
        else values[i] = thrust_command(&model->d);
    }
    return FMU_MODEL_OK;
}

fmu_model_status fmu_model_set_boolean(fmu_model *model, unsigned vr, int value, int initialized)
{
    (void)value; (void)initialized;
    return refuse(model, "value reference %u is not a Boolean variable%s", vr, "");
}

fmu_model_status fmu_model_get_boolean(fmu_model *model, unsigned vr, int *value)
{
    (void)value;
    return refuse(model, "value reference %u is not a Boolean variable%s", vr, "");
}

fmu_model_status fmu_model_set_string(fmu_model *model, unsigned vr, const char *value, int initialized)
{
    if (vr != TL_VR_mode) return refuse(model, "value reference %u is not a String variable%s", vr, "");
    if (initialized)
        return refuse(model, "value reference %u: %s is a fixed parameter, set only before "
                      "initialization ends", vr, "mode");
    if (value == NULL) value = "";
    if (strlen(value) >= sizeof model->d.mode) {
        snprintf(model->message, sizeof model->message, "value reference %u: mode is longer than %zu characters",
                 vr, sizeof model->d.mode - 1);
        report(model, model->message);
        return FMU_MODEL_ERROR;
    }
    snprintf(model->d.mode, sizeof model->d.mode, "%s", value);
    return FMU_MODEL_OK;
}

fmu_model_status fmu_model_get_string(fmu_model *model, unsigned vr, const char **value)
{
    if (vr != TL_VR_mode) return refuse(model, "value reference %u is not a String variable%s", vr, "");
    *value = model->d.mode;
    return FMU_MODEL_OK;
}

/* ---- initialisation and steps (fmu_src/ThrustLaw.py) ---------------------------- */

fmu_model_status fmu_model_exit_initialization(fmu_model *model)
{
    dynamic_part *d = &model->d;
    d->stopped = parameter_problems(model, d->stopped_reason, sizeof d->stopped_reason);
    return FMU_MODEL_OK;
}

fmu_model_status fmu_model_do_step(fmu_model *model, const char *function, double current_time, double step_size)
{
    (void)function; (void)step_size;
    dynamic_part *d = &model->d;
    char t[RV_REPR_SIZE], problems[PROBLEMS_SIZE];
    if (d->stopped) {
        snprintf(model->message, sizeof model->message, "refusing to step at t = %s s: %s",
                 rv_repr_double(current_time, t), d->stopped_reason);
        report(model, model->message);
        return FMU_MODEL_DISCARD;
    }
    if (input_problems(d, problems, sizeof problems)) {
        d->stopped = 1;
        snprintf(d->stopped_reason, sizeof d->stopped_reason, "stopped at t = %s s: %s",
                 rv_repr_double(current_time, t), problems);
        report(model, d->stopped_reason);
        return FMU_MODEL_STOPPED;
    }
    return FMU_MODEL_OK;
}

/* ---- FMU state ------------------------------------------------------------------ */

size_t fmu_model_state_size(void) { return sizeof(dynamic_part); }

void fmu_model_state_save(const fmu_model *model, void *buffer) { memcpy(buffer, &model->d, sizeof model->d); }

fmu_model_status fmu_model_state_restore(fmu_model *model, const void *buffer, char *why, size_t size)
{
    (void)why; (void)size;   /* every state past the layer's checks restores (its texts terminated here) */
    dynamic_part restored;
    memcpy(&restored, buffer, sizeof restored);
    restored.mode[sizeof restored.mode - 1] = '\0';
    restored.stopped_reason[sizeof restored.stopped_reason - 1] = '\0';
    model->d = restored;
    return FMU_MODEL_OK;
}
