/* RV6DOF_native: the vehicle behind the FMI layer (mirror of fmu_src/RV6DOF.py and
   rv6dof/assembly.py).

   Variables, defaults and limits come from the generated interface_table.h
   (rv6dof/interface.py). Bad input never crashes: each problem is logged
   naming the parameter and its value, and every later step returns DISCARD. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "aero_database.h"
#include "atmosphere.h"
#include "body.h"
#include "domain.h"
#include "earth.h"
#include "fmu_model.h"
#include "integrator.h"
#include "interface_table.h"
#include "model.h"
#include "observations.h"
#include "propulsion.h"
#include "table_cache.h"
#include "text.h"

enum { PATH_SIZE = 1024, EARTH_SIZE = 64 };

/* A loaded table file: where it is, what identifies the file, and its contents. */
typedef struct {
    int loaded;
    char path[PATH_SIZE];
    size_t size;
    unsigned long long hash;      /* of the file's identity (table_cache.h: device, inode, size, times) */
    unsigned long long content;   /* of its bytes (rv_content_hash): what an FMU state is checked by */
} table_origin;

/* Everything an FMU state holds: plain data, copied as bytes. */
typedef struct {
    double reals[RV_N_REALS];
    int inverse_square_gravity;
    char aero_database[PATH_SIZE];
    char earth[EARTH_SIZE];       /* as set; "" reads as the default, as the Python slave's `or` */
    char atmosphere[PATH_SIZE];   /* the atmosphere table file; "" = the bundled US 1976 */
    int has_model;
    FlightModel model;            /* its table pointers are re-pointed on restore */
    double state[STATE_SIZE];
    double propellant;            /* kg left in the motor at the published state (0: none, or burnt out) */
    int burnt_out;                /* the propellant ran out (then burnout_time: when, s) */
    double burnout_time;
    double max_step;
    double time;                  /* of the published state (s): the observations' ground track */
    int stopped;
    char stopped_reason[RV_MESSAGE_SIZE];
    int observations_stale;
    table_origin aero_origin;     /* the database the model was built with */
    table_origin atmosphere_origin;   /* the atmosphere table the model was built with */
} dynamic_part;

struct fmu_model {
    rv_allocator memory;
    fmu_model_logger logger;
    void *context;
    char resources[PATH_SIZE];
    AtmosphereTable atmosphere;
    AeroTable aero;
    table_origin atmosphere_origin, aero_origin;
    dynamic_part d;
    char message[2 * RV_MESSAGE_SIZE + 256];
};

const char *fmu_model_guid(void) { return RV_GUID; }

static void report(fmu_model *model, const char *message)
{
    model->logger(model->context, FMU_MODEL_LOG_ERROR, message);
}

static void set_defaults(fmu_model *model)
{
    dynamic_part *d = &model->d;
    memset(d, 0, sizeof *d);
    for (int i = 0; i < RV_N_REALS; i++) d->reals[i] = RV_REAL_VARIABLES[i].start;
    d->inverse_square_gravity = RV_DEFAULT_INVERSE_SQUARE_GRAVITY;
    snprintf(d->aero_database, sizeof d->aero_database, "%s", RV_DEFAULT_AERO_DATABASE);
    snprintf(d->earth, sizeof d->earth, "%s", RV_DEFAULT_EARTH);
    d->max_step = d->reals[RV_VR_max_step];
    d->stopped = 1;
    snprintf(d->stopped_reason, sizeof d->stopped_reason, "not initialised");
}

fmu_model *fmu_model_new(const rv_allocator *memory, const char *resources, fmu_model_logger logger,
                         void *context)
{
    fmu_model *model = memory->allocate(1, sizeof *model);
    if (model == NULL) return NULL;
    model->memory = *memory;
    model->logger = logger;
    model->context = context;
    snprintf(model->resources, sizeof model->resources, "%s", resources ? resources : "");
    set_defaults(model);
    return model;
}

void fmu_model_free(fmu_model *model)
{
    if (model == NULL) return;
    rv_table_cache_release_atmosphere(&model->atmosphere);   /* table cache hook */
    rv_table_cache_release_aero(&model->aero);
    rv_allocator memory = model->memory;
    memory.release(model);
}

void fmu_model_reset(fmu_model *model) { set_defaults(model); }   /* tables stay loaded */

/* ---- variables ---------------------------------------------------------------- */

static fmu_model_status refuse(fmu_model *model, const char *format, unsigned vr, const char *what)
{
    snprintf(model->message, sizeof model->message, format, vr, what);
    report(model, model->message);
    return FMU_MODEL_ERROR;
}

fmu_model_status fmu_model_set_real(fmu_model *model, unsigned vr, double value, int initialized)
{
    if (vr >= RV_N_REALS) return refuse(model, "value reference %u is not a Real variable%s", vr, "");
    const rv_variable *variable = &RV_REAL_VARIABLES[vr];
    if (variable->causality == RV_OUTPUT)
        return refuse(model, "value reference %u: %s is an output and cannot be set", vr, variable->name);
    if (variable->causality == RV_PARAMETER && initialized)
        return refuse(model, "value reference %u: %s is a fixed parameter, set only before "
                      "initialization ends", vr, variable->name);
    model->d.reals[vr] = value;
    if (variable->causality == RV_INPUT && model->d.has_model)
        model->d.observations_stale = 1;   /* the derived outputs depend on the inputs */
    return FMU_MODEL_OK;
}

fmu_model_status fmu_model_get_real(fmu_model *model, const unsigned *vr, size_t n, double *values)
{
    int observes = 0;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= RV_N_REALS) return refuse(model, "value reference %u is not a Real variable%s", vr[i], "");
        if (vr[i] >= RV_FIRST_OBSERVATION) observes = 1;
    }
    dynamic_part *d = &model->d;
    if (observes && d->observations_stale) {   /* derived outputs only when asked for */
        rv_observe(d->state, &d->model, d->reals[RV_VR_thrust], d->time, d->propellant,
                   d->reals + RV_FIRST_OBSERVATION);
        d->observations_stale = 0;
    }
    for (size_t i = 0; i < n; i++) values[i] = d->reals[vr[i]];
    return FMU_MODEL_OK;
}

fmu_model_status fmu_model_set_boolean(fmu_model *model, unsigned vr, int value, int initialized)
{
    if (vr != RV_VR_inverse_square_gravity)
        return refuse(model, "value reference %u is not a Boolean variable%s", vr, "");
    if (initialized)
        return refuse(model, "value reference %u: %s is a fixed parameter, set only before "
                      "initialization ends", vr, "inverse_square_gravity");
    model->d.inverse_square_gravity = value != 0;
    return FMU_MODEL_OK;
}

fmu_model_status fmu_model_get_boolean(fmu_model *model, unsigned vr, int *value)
{
    if (vr != RV_VR_inverse_square_gravity)
        return refuse(model, "value reference %u is not a Boolean variable%s", vr, "");
    *value = model->d.inverse_square_gravity;
    return FMU_MODEL_OK;
}

/* The buffer of a String parameter, its size and name; NULL for another value reference. */
static char *string_slot(dynamic_part *d, unsigned vr, size_t *size, const char **name)
{
    if (vr == RV_VR_aero_database) {
        *size = sizeof d->aero_database;
        *name = "aero_database";
        return d->aero_database;
    }
    if (vr == RV_VR_earth) {
        *size = sizeof d->earth;
        *name = "earth";
        return d->earth;
    }
    if (vr == RV_VR_atmosphere) {
        *size = sizeof d->atmosphere;
        *name = "atmosphere";
        return d->atmosphere;
    }
    return NULL;
}

fmu_model_status fmu_model_set_string(fmu_model *model, unsigned vr, const char *value, int initialized)
{
    size_t size = 0;
    const char *name = "";
    char *slot = string_slot(&model->d, vr, &size, &name);
    if (slot == NULL) return refuse(model, "value reference %u is not a String variable%s", vr, "");
    if (initialized)
        return refuse(model, "value reference %u: %s is a fixed parameter, set only before "
                      "initialization ends", vr, name);
    if (value == NULL) value = "";
    if (strlen(value) >= size) {
        snprintf(model->message, sizeof model->message, "value reference %u: %s is longer than %zu characters",
                 vr, name, size - 1);
        report(model, model->message);
        return FMU_MODEL_ERROR;
    }
    snprintf(slot, size, "%s", value);
    return FMU_MODEL_OK;
}

fmu_model_status fmu_model_get_string(fmu_model *model, unsigned vr, const char **value)
{
    size_t size = 0;
    const char *name = "";
    const char *slot = string_slot(&model->d, vr, &size, &name);
    if (slot == NULL) return refuse(model, "value reference %u is not a String variable%s", vr, "");
    *value = slot;
    return FMU_MODEL_OK;
}

/* ---- parameter checks (rv6dof.interface.limit_problem, rv6dof.assembly) --------- */

/* Why value is not acceptable for the variable, or 0; as limit_problem. */
static int limit_problem(const rv_variable *variable, double value, char *out, size_t size)
{
    char text[RV_REPR_SIZE];
    if (!isfinite(value)) {
        snprintf(out, size, "%s = %s is not finite", variable->name, rv_repr_double(value, text));
        return 1;
    }
    if (variable->has_lower && value < variable->lower) {
        snprintf(out, size, "%s = %s must be >= %s %s", variable->name, rv_repr_double(value, text),
                 variable->lower_repr, variable->unit);
        return 1;
    }
    if (variable->has_upper && value > variable->upper) {
        snprintf(out, size, "%s = %s must be <= %s %s", variable->name, rv_repr_double(value, text),
                 variable->upper_repr, variable->unit);
        return 1;
    }
    return 0;
}

/* Log one problem and add it to the stop reason ("; "-joined, as the Python slave). */
static void add_problem(fmu_model *model, const char *problem)
{
    dynamic_part *d = &model->d;
    report(model, problem);
    size_t used = d->stopped ? strlen(d->stopped_reason) : 0;
    if (!d->stopped) d->stopped_reason[0] = '\0';
    d->stopped = 1;
    snprintf(d->stopped_reason + used, sizeof d->stopped_reason - used, "%s%s", used ? "; " : "", problem);
}

/* The value of `earth` the model is built with: str(earth or "flat"), as the Python slave. */
static const char *earth_value(const dynamic_part *d)
{
    return d->earth[0] != '\0' ? d->earth : RV_DEFAULT_EARTH;
}

/* Why `earth` is not one of its choices, or 0 (rv6dof.interface.choice_problem). */
static int choice_problem(const char *value, char *out, size_t size)
{
    static const char *const choices[RV_N_EARTH_MODELS] = {RV_EARTH_MODELS};
    for (int i = 0; i < RV_N_EARTH_MODELS; i++)
        if (strcmp(value, choices[i]) == 0) return 0;
    char text[4 * EARTH_SIZE + 8];
    size_t n = (size_t)snprintf(out, size, "earth = %s must be one of ", rv_repr_string(value, text, sizeof text));
    for (int i = 0; i < RV_N_EARTH_MODELS && n < size; i++)
        n += (size_t)snprintf(out + n, size - n, "%s%s", i ? ", " : "", choices[i]);
    return 1;
}

/* Every invalid parameter (rv6dof.assembly.parameter_problems): the Real limits, else
   the mass properties; then the choice of `earth`. The count. */
static int parameter_problems(fmu_model *model)
{
    const double *values = model->d.reals;
    char problem[512], line[600];
    int found = 0;
    for (int i = 0; i < RV_N_REAL_PARAMETERS; i++) {
        if (limit_problem(&RV_REAL_VARIABLES[i], values[i], problem, sizeof problem)) {
            snprintf(line, sizeof line, "parameter %s", problem);
            add_problem(model, line);
            found++;
        }
    }
    double m = values[RV_VR_m], x_cm = values[RV_VR_x_cm], I = values[RV_VR_I];
    double i_cm = rv_transverse_inertia_about_cm(m, x_cm, I);
    if (!found && i_cm <= 0) {   /* m, Ixx > 0 and finite values are guaranteed by the limits */
        char a[RV_REPR_SIZE], b[RV_REPR_SIZE], c[RV_REPR_SIZE], e[RV_REPR_SIZE];
        snprintf(line, sizeof line, "parameter I - m x_cm^2 = %s (I = %s, m = %s, x_cm = %s) must be > 0 kg m^2",
                 rv_repr_double(i_cm, a), rv_repr_double(I, b), rv_repr_double(m, c), rv_repr_double(x_cm, e));
        add_problem(model, line);
        found++;
    }
    if (choice_problem(earth_value(&model->d), problem, sizeof problem)) {
        snprintf(line, sizeof line, "parameter %s", problem);
        add_problem(model, line);
        found++;
    }
    return found;
}

/* Whether text holds more than blanks (Python's str.strip() is not empty). */
static int has_text(const char *text)
{
    for (; *text != '\0'; text++)
        if (*text != ' ' && *text != '\t' && *text != '\n' && *text != '\r') return 1;
    return 0;
}

/* The file a value of a table parameter names (rv6dof.assembly.table_path): absolute, or in
   the resources; empty = default_file. */
static void table_path(const fmu_model *model, const char *name, const char *default_file, char *path,
                       size_t size)
{
    while (*name == ' ' || *name == '\t' || *name == '\n' || *name == '\r') name++;
    size_t length = strlen(name);
    while (length > 0 && (name[length - 1] == ' ' || name[length - 1] == '\t' ||
                          name[length - 1] == '\n' || name[length - 1] == '\r'))
        length--;
    if (length == 0) {
        snprintf(path, size, "%s/%s", model->resources, default_file);
    } else if (name[0] == '/' || (length > 2 && name[1] == ':' && (name[2] == '\\' || name[2] == '/'))) {
        snprintf(path, size, "%.*s", (int)length, name);
    } else {
        snprintf(path, size, "%s/%.*s", model->resources, (int)length, name);
    }
}

/* Whether origin already holds path as it is now (same identity: table_cache.h); fills the
   new identity. (A stat, no read: the table cache hook.) */
static int same_file(const table_origin *origin, const char *path, table_origin *now)
{
    memset(now, 0, sizeof *now);
    snprintf(now->path, sizeof now->path, "%s", path);
    if (rv_table_identity(path, &now->size, &now->hash) != 0) return 0;
    return origin->loaded && strcmp(origin->path, path) == 0 && origin->size == now->size &&
           origin->hash == now->hash;
}

/* Load (or keep) both tables; 0, or -1 after logging the problem. */
static int load_tables(fmu_model *model)
{
    char path[PATH_SIZE + 64], error[1024], line[RV_MESSAGE_SIZE];
    table_origin now;
    int not_found = 0;
    table_path(model, model->d.atmosphere, RV_ATMOSPHERE_FILE, path, sizeof path);
    if (!same_file(&model->atmosphere_origin, path, &now)) {
        rv_table_cache_release_atmosphere(&model->atmosphere);
        model->atmosphere_origin.loaded = 0;
        if (rv_table_cache_atmosphere(path, now.size, now.hash, &model->atmosphere, &not_found, error,
                                          sizeof error)) {
            char name[PATH_SIZE + 64];
            rv_repr_string(model->d.atmosphere, name, sizeof name);
            if (!has_text(model->d.atmosphere))
                snprintf(line, sizeof line, "atmosphere table %s: %s", path, error);
            else if (not_found)
                snprintf(line, sizeof line, "parameter atmosphere = %s: file %s not found", name, path);
            else
                snprintf(line, sizeof line, "parameter atmosphere = %s: %s: %s", name, path, error);
            add_problem(model, line);
            return -1;
        }
        model->atmosphere_origin = now;
        model->atmosphere_origin.loaded = 1;
        model->atmosphere_origin.content = model->atmosphere.content;
    }
    table_path(model, model->d.aero_database, RV_DEFAULT_AERO_FILE, path, sizeof path);
    if (!same_file(&model->aero_origin, path, &now)) {
        rv_table_cache_release_aero(&model->aero);
        model->aero_origin.loaded = 0;
        if (rv_table_cache_aero(path, now.size, now.hash, &model->aero, &not_found, error, sizeof error)) {
            char name[PATH_SIZE + 64];
            rv_repr_string(model->d.aero_database, name, sizeof name);
            if (not_found)
                snprintf(line, sizeof line, "parameter aero_database = %s: file %s not found", name, path);
            else
                snprintf(line, sizeof line, "parameter aero_database = %s: %s: %s", name, path, error);
            add_problem(model, line);
            return -1;
        }
        model->aero_origin = now;
        model->aero_origin.loaded = 1;
        model->aero_origin.content = model->aero.content;
    }
    return 0;
}

/* N components of the inertial velocity of a point moving at relative_n (N) over
   the Earth (rv6dof.assembly.inertial_velocity). */
static void inertial_velocity(const RoundEarth *earth, const double position[3], double psi, double theta,
                              const double relative_n[3], double out[3])
{
    double cp = cos(psi), sp = sin(psi), ct = cos(theta), st = sin(theta);
    double u = relative_n[0], v = relative_n[1], w = relative_n[2];
    double along = ct * u + st * w;
    const double relative[3] = {cp * along - sp * v, sp * along + cp * v, -st * u + ct * w};
    double rho[3], still_air[3];
    const double rest[3] = {0.0, 0.0, 0.0};
    rv_from_centre(earth, position, rho);
    rv_air_velocity(earth, rho, rest, still_air);  /* -omega_e k x rho */
    double x = relative[0] - still_air[0], y = relative[1] - still_air[1], z = relative[2] - still_air[2];
    double horizontal = cp * x + sp * y;
    out[0] = ct * horizontal - st * z;
    out[1] = -sp * x + cp * y;
    out[2] = st * horizontal + ct * z;
}

/* The state at t = 0 from X0 ... r0, Z = -h0; on a rotating Earth (u0, v0, w0)
   is relative to the Earth (rv6dof.assembly.initial_state). */
static void initial_state(const double *values, const FlightModel *model, double state[STATE_SIZE])
{
    static const unsigned initial[STATE_SIZE] = {RV_INITIAL_STATE_VRS};
    for (int i = 0; i < STATE_SIZE; i++) state[i] = values[initial[i]];
    state[2] = -state[2];   /* Z = -h0 */
    if (model->has_earth && model->earth.omega != 0.0) {
        double inertial[3];
        inertial_velocity(&model->earth, state, state[3], state[4], state + 5, inertial);
        memcpy(state + 5, inertial, sizeof inertial);
    }
}

/* The motor's propellant of the parameters (Propellant.from_parameters). */
static Propellant motor_propellant(const double *values)
{
    Propellant propellant = {values[RV_VR_propellant_mass], values[RV_VR_specific_impulse],
                             values[RV_VR_propellant_station], values[RV_VR_propellant_kxx],
                             values[RV_VR_propellant_k]};
    return propellant;
}

/* Every invalid propulsion parameter, the body's length from the aero database
   (rv6dof.assembly.propellant_problems), logged; the count. */
static int propulsion_problems(fmu_model *model)
{
    enum { MOST = 4, ITEM = 512 };
    char found[MOST][ITEM], line[MOST * ITEM + 16];
    const Propellant propellant = motor_propellant(model->d.reals);
    int n = rv_propellant_problems(&propellant, model->d.reals[RV_VR_reference_station], model->aero.vehicle_length,
                                   &found[0][0], ITEM, MOST);
    for (int i = 0; i < n; i++) {
        snprintf(line, sizeof line, "parameter %s", found[i]);
        add_problem(model, line);
    }
    return n;
}

/* The FlightModel of d's checked parameters with the loaded tables (rv6dof.assembly.flight_model). */
static void build_flight_model(fmu_model *model, const dynamic_part *d, FlightModel *out)
{
    const double *v = d->reals;
    const Propellant propellant = motor_propellant(v);
    const char *earth_name = earth_value(d);
    RoundEarth earth;
    int round = strcmp(earth_name, "flat") != 0;
    if (round) {   /* rv6dof.assembly.earth_of */
        double body[BODY_CONSTANTS];
        EarthKind kind = rv_body_of(earth_name, v, body);
        rv_round_earth(&earth, kind, body, v[RV_VR_latitude0], v[RV_VR_longitude0], v[RV_VR_g0]);
    }
    const double scales[3] = {v[RV_VR_C_A_scale], v[RV_VR_C_N_scale], v[RV_VR_C_m_scale]};
    const double site[2] = {v[RV_VR_latitude0], v[RV_VR_longitude0]};
    rv_flight_model(out, v[RV_VR_m], v[RV_VR_x_cm], v[RV_VR_Ixx], v[RV_VR_I], v[RV_VR_g0],
                    d->inverse_square_gravity, v[RV_VR_density_scale], round ? &earth : NULL, site,
                    v[RV_VR_reference_station], scales, &model->atmosphere, &model->aero,
                    propellant.mass > 0.0 ? &propellant : NULL);
}

fmu_model_status fmu_model_exit_initialization(fmu_model *model)
{
    dynamic_part *d = &model->d;
    d->stopped = 0;
    d->stopped_reason[0] = '\0';
    d->has_model = 0;
    d->time = 0.0;
    if (parameter_problems(model) || load_tables(model) || propulsion_problems(model)) return FMU_MODEL_OK;
    const double *v = d->reals;
    /* the model first (its Earth), then the state (rv6dof.assembly.assemble) */
    build_flight_model(model, d, &d->model);
    initial_state(v, &d->model, d->state);
    char problem[1024], line[1100];
    if (rv_domain_problem(d->state, &d->model, problem, sizeof problem)) {
        snprintf(line, sizeof line, "initial state: %s", problem);
        add_problem(model, line);
        return FMU_MODEL_OK;
    }
    d->has_model = 1;
    d->aero_origin = model->aero_origin;
    d->atmosphere_origin = model->atmosphere_origin;
    d->max_step = v[RV_VR_max_step];
    d->propellant = d->model.has_propellant ? d->model.propellant.mass : 0.0;
    d->burnt_out = 0;
    d->burnout_time = 0.0;
    memcpy(d->reals + RV_FIRST_STATE, d->state, sizeof d->state);
    d->observations_stale = 1;
    return FMU_MODEL_OK;
}

fmu_model_status fmu_model_do_step(fmu_model *model, const char *function, double current_time, double step_size)
{
    dynamic_part *d = &model->d;
    char t[RV_REPR_SIZE];
    if (d->stopped) {
        snprintf(model->message, sizeof model->message, "refusing to step at t = %s s: %s",
                 rv_repr_double(current_time, t), d->stopped_reason);
        report(model, model->message);
        return FMU_MODEL_DISCARD;
    }
    char problem[1024];
    if (rv_substep_problem(step_size, d->max_step, problem, sizeof problem)) {   /* refused, not stopped */
        snprintf(model->message, sizeof model->message, "%s: %s", function, problem);
        report(model, model->message);
        return FMU_MODEL_DISCARD;
    }
    double thrust = d->reals[RV_VR_thrust];
    int failed = limit_problem(&RV_REAL_VARIABLES[RV_VR_thrust], thrust, problem, sizeof problem);
    if (!failed) {   /* one fly_step per doStep (RV6DOF.do_step), into copies */
        double state[STATE_SIZE], propellant = d->propellant, burnout = 0.0;
        int burnt_out = 0;
        memcpy(state, d->state, sizeof state);
        failed = rv_fly_step(state, &propellant, step_size, d->max_step, &d->model, thrust, &burnt_out, &burnout,
                             problem, sizeof problem);
        if (burnt_out) {   /* logged even when a later substep fails, as the Python slave */
            snprintf(model->message, sizeof model->message,
                     "propellant burnt out at t = %s s: thrust cut (0 N from then on)",
                     rv_repr_double(current_time + burnout, t));
            model->logger(model->context, FMU_MODEL_LOG_INFO, model->message);
        }
        if (!failed) {   /* a failed step keeps the published state, whole */
            memcpy(d->state, state, sizeof state);
            d->propellant = propellant;
            if (burnt_out) {
                d->burnt_out = 1;
                d->burnout_time = current_time + burnout;
            }
        }
    }
    if (failed) {   /* input or domain: the last good state stays published */
        d->stopped = 1;
        snprintf(d->stopped_reason, sizeof d->stopped_reason, "stopped at t = %s s: %s",
                 rv_repr_double(current_time, t), problem);
        report(model, d->stopped_reason);
        return FMU_MODEL_STOPPED;
    }
    d->time = current_time + step_size;
    memcpy(d->reals + RV_FIRST_STATE, d->state, sizeof d->state);
    d->observations_stale = 1;
    return FMU_MODEL_OK;
}

/* ---- FMU state ------------------------------------------------------------------ */

size_t fmu_model_state_size(void) { return sizeof(dynamic_part); }

void fmu_model_state_save(const fmu_model *model, void *buffer)
{
    memcpy(buffer, &model->d, sizeof model->d);
}

static int is_flag(int value) { return value == 0 || value == 1; }

static int terminated(const char *text, size_t size) { return memchr(text, '\0', size) != NULL; }

/* Whether the parameters of a state taken after initialisation pass every check
   exit_initialization made (limits, mass properties, earth, the motor). */
static int parameters_valid(const fmu_model *model, const dynamic_part *d)
{
    char scratch[1024];
    const double *v = d->reals;
    for (int i = 0; i < RV_N_REAL_PARAMETERS; i++)
        if (limit_problem(&RV_REAL_VARIABLES[i], v[i], scratch, sizeof scratch)) return 0;
    if (!(rv_transverse_inertia_about_cm(v[RV_VR_m], v[RV_VR_x_cm], v[RV_VR_I]) > 0.0)) return 0;
    if (choice_problem(earth_value(d), scratch, sizeof scratch)) return 0;
    enum { MOST = 4, ITEM = 512 };
    char found[MOST][ITEM];
    const Propellant propellant = motor_propellant(v);
    return rv_propellant_problems(&propellant, v[RV_VR_reference_station], model->aero.vehicle_length,
                                  &found[0][0], ITEM, MOST) == 0;
}

/* The tables of a state after initialisation, for this instance, and which of them it
   acquired for the state (the others are the instance's own, already loaded). */
typedef struct {
    AtmosphereTable atmosphere;
    AeroTable aero;
    table_origin atmosphere_origin, aero_origin;
    int fresh_atmosphere, fresh_aero;
} table_set;

static void release_fresh(table_set *set)
{
    if (set->fresh_atmosphere) rv_table_cache_release_atmosphere(&set->atmosphere);
    if (set->fresh_aero) rv_table_cache_release_aero(&set->aero);
}

/* Why a table of this instance (`here`) is not the one the state was taken with (`then`),
   into why; 0 when its contents are the same (whatever file or folder holds them). */
static int content_problem(const char *kind, const table_origin *then, const table_origin *here, char *why,
                           size_t size)
{
    if (here->size == then->size && here->content == then->content) return 0;
    if (strncmp(here->path, then->path, PATH_SIZE) == 0)
        snprintf(why, size, "the state was taken with the %s %s as it was then, and the file has changed since "
                 "(its contents differ)", kind, then->path);
    else
        snprintf(why, size, "the state was taken with the %s %s, and %s, which its parameter names here, holds "
                 "other contents", kind, then->path, here->path);
    return 1;
}

/* The tables the state's own parameters name (aero_database, atmosphere), found as
   exit_initialization finds them, from this instance's resources: those it holds when they
   are the same files, else acquired (table cache). Each must hold what the state was built
   with (its size and content hash): so a state restores into a fresh instance, one with
   other tables, or one of another copy of the FMU (another folder, another process).
   0, or 1 with why and nothing acquired. */
static int state_tables(fmu_model *model, const dynamic_part *saved, table_set *set, char *why, size_t size)
{
    char path[PATH_SIZE + 64], error[1024];
    int not_found = 0;
    table_origin now;
    memset(set, 0, sizeof *set);
    table_path(model, saved->atmosphere, RV_ATMOSPHERE_FILE, path, sizeof path);
    if (same_file(&model->atmosphere_origin, path, &now)) {
        set->atmosphere = model->atmosphere;
        set->atmosphere_origin = model->atmosphere_origin;
    } else if (rv_table_cache_atmosphere(path, now.size, now.hash, &set->atmosphere, &not_found, error,
                                         sizeof error)) {
        snprintf(why, size, "the state needs the atmosphere table %s, which does not load here: %s", path, error);
        return 1;
    } else {
        set->fresh_atmosphere = 1;
        set->atmosphere_origin = now;
        set->atmosphere_origin.loaded = 1;
        set->atmosphere_origin.content = set->atmosphere.content;
    }
    table_path(model, saved->aero_database, RV_DEFAULT_AERO_FILE, path, sizeof path);
    if (same_file(&model->aero_origin, path, &now)) {
        set->aero = model->aero;
        set->aero_origin = model->aero_origin;
    } else if (rv_table_cache_aero(path, now.size, now.hash, &set->aero, &not_found, error, sizeof error)) {
        snprintf(why, size, "the state needs the aero database %s, which does not load here: %s", path, error);
        release_fresh(set);
        return 1;
    } else {
        set->fresh_aero = 1;
        set->aero_origin = now;
        set->aero_origin.loaded = 1;
        set->aero_origin.content = set->aero.content;
    }
    if (content_problem("aero database", &saved->aero_origin, &set->aero_origin, why, size) ||
        content_problem("atmosphere table", &saved->atmosphere_origin, &set->atmosphere_origin, why, size)) {
        release_fresh(set);
        return 1;
    }
    return 0;
}

/* The instance's tables become those of set (views: nothing is acquired or released). */
static void use_tables(fmu_model *model, const table_set *set)
{
    model->atmosphere = set->atmosphere;
    model->aero = set->aero;
    model->atmosphere_origin = set->atmosphere_origin;
    model->aero_origin = set->aero_origin;
}

/* Why saved's form (bytes that passed the layer's checksum) is not one this model can
   be in, or NULL: flags, terminated texts, no model only when stopped. */
static const char *form_problem(const dynamic_part *saved)
{
    if (!is_flag(saved->inverse_square_gravity) || !is_flag(saved->has_model) || !is_flag(saved->stopped) ||
        !is_flag(saved->burnt_out) || !is_flag(saved->observations_stale) || !is_flag(saved->aero_origin.loaded) ||
        !is_flag(saved->atmosphere_origin.loaded))
        return "a flag is neither 0 nor 1";
    if (!terminated(saved->aero_database, PATH_SIZE) || !terminated(saved->earth, EARTH_SIZE) ||
        !terminated(saved->stopped_reason, RV_MESSAGE_SIZE) || !terminated(saved->aero_origin.path, PATH_SIZE) ||
        !terminated(saved->atmosphere, PATH_SIZE) || !terminated(saved->atmosphere_origin.path, PATH_SIZE))
        return "a text field is not terminated";
    if (!saved->has_model && !(saved->stopped && !saved->observations_stale)) return "no model, yet not stopped";
    return NULL;
}

/* Why a state after initialisation, on this instance's tables, is not one this model can
   be in, or NULL. Its FlightModel is rebuilt from its parameters into *rebuilt (the
   stored one is not trusted). */
static const char *flight_problem(fmu_model *model, const dynamic_part *saved, FlightModel *rebuilt)
{
    if (!parameters_valid(model, saved)) return "its parameters are not valid";
    if (saved->max_step != saved->reals[RV_VR_max_step]) return "its max_step is not its parameter's";
    build_flight_model(model, saved, rebuilt);
    char scratch[1024];
    for (int i = 0; i < STATE_SIZE; i++)
        if (!isfinite(saved->state[i]) || saved->reals[RV_FIRST_STATE + i] != saved->state[i])
            return "its state is not finite or not the published one";
    if (rv_domain_problem(saved->state, rebuilt, scratch, sizeof scratch)) return "its state is outside the domain";
    double loaded = rebuilt->has_propellant ? rebuilt->propellant.mass : 0.0;
    if (!(saved->propellant >= 0.0 && saved->propellant <= loaded) || (saved->burnt_out && saved->propellant != 0.0))
        return "its propellant is not between 0 and the motor's load";
    if (!isfinite(saved->time) || !isfinite(saved->burnout_time)) return "its time is not finite";
    return NULL;
}

static fmu_model_status not_restorable(const char *problem, char *why, size_t size)
{
    snprintf(why, size, "the FMU state is not one this FMU can be in: %s", problem);
    return FMU_MODEL_ERROR;
}

/* Checks saved's form, then (a state after initialisation) takes its tables and checks its
   flight on them; only then does the instance change: its dynamic part becomes saved's, on
   the state's tables (the ones it held before released when they are others). */
fmu_model_status fmu_model_state_restore(fmu_model *model, const void *buffer, char *why, size_t size)
{
    dynamic_part saved;
    memcpy(&saved, buffer, sizeof saved);
    const char *problem = form_problem(&saved);
    if (problem != NULL) return not_restorable(problem, why, size);
    FlightModel rebuilt;
    memset(&rebuilt, 0, sizeof rebuilt);   /* zero without a model: never read then */
    if (saved.has_model) {
        table_set tables;
        if (state_tables(model, &saved, &tables, why, size)) return FMU_MODEL_ERROR;
        table_set held = {model->atmosphere, model->aero, model->atmosphere_origin, model->aero_origin,
                          tables.fresh_atmosphere, tables.fresh_aero};
        use_tables(model, &tables);
        problem = flight_problem(model, &saved, &rebuilt);
        if (problem != NULL) {
            use_tables(model, &held);
            release_fresh(&tables);
            return not_restorable(problem, why, size);
        }
        release_fresh(&held);   /* the instance's own tables that the state's replaced */
        saved.atmosphere_origin = model->atmosphere_origin;
        saved.aero_origin = model->aero_origin;
    }
    saved.model = rebuilt;
    saved.model.atmosphere = &model->atmosphere;
    saved.model.aero = &model->aero;
    model->d = saved;
    return FMU_MODEL_OK;
}
