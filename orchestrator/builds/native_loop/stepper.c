/* The master's stepping loop in C: any FMI 2.0 co-simulation FMU, through its own
   fmi2DoStep / fmi2GetReal / fmi2SetReal.

   fmpy loads, instantiates and initialises the FMUs; orchestrator/fmi/stepping.py
   describes one flight as a tm_plan (the FMUs' function pointers and component
   handles, the ports to read and write, the connections' moves, the arrays the
   rows go to, the stop rule) and calls tm_run through ctypes, which releases
   the GIL for the whole flight. A pythonfmu FMU takes the GIL itself in each
   call; the FMU's logger callback (a ctypes callback) takes it too.

   One communication step k (t_k = k h), as orchestrator/fmi/stepping.py's
   Python loop does it, call for call:
     1. read the ports `before` (the algebraic components' outputs);
     2. for each input port: apply its moves, then one fmi2SetReal;
     3. record row k of each record (reading its port first if read_first);
     4. stop if k is the last grid point, or (k > 0) if the stop rule holds;
     5. fmi2DoStep(t_k, h) of every unit in order; k += 1;
     6. read the ports `after` (the dynamic components' outputs at t_k+1);
     7. if row k does not fit, return TM_FULL: the caller grows the arrays and
        calls again, and the flight goes on at step 1 of the same k.
   Before k = 0 (once per flight) each unit with a `start` is started as the
   master's Python did it through fmpy, call for call: fmi2Reset (unless the
   instance is fresh), fmi2SetupExperiment(no tolerance, t = 0, no stop time),
   fmi2SetBoolean and fmi2SetString one variable at a time, one fmi2SetReal of
   every Real parameter, fmi2EnterInitializationMode, fmi2ExitInitializationMode.
   Then the ports `pre` are read once, before step 1 of k = 0.
   Every status is checked: above fmi2Warning the flight ends with TM_FAILED
   and the plan names the unit, the call, the status and t. No allocation, no
   global state: everything is in the caller's plan. */
#include <stddef.h>
#include <stdint.h>

#include "fmi2FunctionTypes.h"

#if defined(_WIN32)
#define TM_EXPORT __declspec(dllexport)
#else
#define TM_EXPORT __attribute__((visibility("default")))
#endif

#ifndef TM_SOURCE_HASH
#define TM_SOURCE_HASH "unknown"
#endif

enum { TM_DONE = 0, TM_STOPPED = 1, TM_FULL = 2, TM_FAILED = 3, TM_NO_RECORDING = 4, TM_BAD_PLAN = 5 };
enum { TM_CALL_DO_STEP = 1, TM_CALL_GET_REAL = 2, TM_CALL_SET_REAL = 3, TM_CALL_RESET = 4,
       TM_CALL_SETUP_EXPERIMENT = 5, TM_CALL_SET_BOOLEAN = 6, TM_CALL_SET_STRING = 7,
       TM_CALL_ENTER_INITIALIZATION = 8, TM_CALL_EXIT_INITIALIZATION = 9,
       TM_CALL_START_SET_REAL = 10 };

/* One live FMU instance. */
typedef struct {
    fmi2Component component;
    fmi2DoStepTYPE *do_step;
    fmi2GetRealTYPE *get_real;
    fmi2SetRealTYPE *set_real;
} tm_unit;

/* A set of Real variables of one unit, read or written in one call. */
typedef struct {
    int32_t unit;
    int32_t n;
    const fmi2ValueReference *vrs;
    fmi2Real *values;
} tm_port;

/* One connection: input slot of a port <- an output port's value (stride 0) or row k
   of a recorded column (source[k * stride], k < rows). */
typedef struct {
    int32_t slot;
    int32_t pad;
    const double *source;
    int64_t stride;
    int64_t rows;
} tm_move;

/* An input port and its moves moves[first .. first + count). */
typedef struct {
    int32_t port;
    int32_t first;
    int32_t count;
    int32_t pad;
} tm_input;

/* Row k of a component's trajectory: the port's first `width` values. */
typedef struct {
    int32_t port;
    int32_t read_first;
    int32_t width;
    int32_t pad;
    double *rows;       /* capacity x width, row major */
} tm_record;

/* How a unit starts a flight (reset NULL: the instance is fresh); its parameters' value
   references and values. */
typedef struct {
    int32_t unit;
    int32_t n_booleans, n_strings, n_reals;
    fmi2ResetTYPE *reset;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2SetStringTYPE *set_string;
    fmi2EnterInitializationModeTYPE *enter_initialization;
    fmi2ExitInitializationModeTYPE *exit_initialization;
    const fmi2ValueReference *boolean_vrs;
    const fmi2Boolean *booleans;
    const fmi2ValueReference *string_vrs;
    const fmi2String *strings;
    const fmi2ValueReference *real_vrs;
    const fmi2Real *reals;
} tm_start;

typedef struct {
    const tm_unit *units;
    const tm_port *ports;
    const int32_t *pre;
    const int32_t *before;
    const tm_input *inputs;
    const tm_move *moves;
    const tm_record *records;
    const int32_t *after;
    int32_t n_units, n_ports, n_pre, n_before, n_inputs, n_moves, n_records, n_after;
    double step;                 /* s */
    int64_t last;                /* the last grid point index (n_steps) */
    int64_t capacity;            /* rows each record's array holds */
    int32_t stop_record;         /* < 0: no stop rule */
    int32_t stop_column;
    double stop_at_or_below;     /* stop once records[stop_record] row k, column stop_column, <= this */
    /* progress, kept between calls */
    int64_t k;                   /* the current grid point */
    int64_t recorded;            /* rows written */
    int32_t started;             /* the `pre` ports were read */
    /* what failed */
    int32_t failed_unit;
    int32_t failed_call;
    int32_t failed_status;
    double failed_time;
    /* the units' starts, flown before the `pre` ports are read (n_starts 0: started already) */
    const tm_start *starts;
    int32_t n_starts;
    int32_t pad;
} tm_plan;

TM_EXPORT const char *tm_source_hash(void) { return TM_SOURCE_HASH; }

TM_EXPORT size_t tm_plan_size(void) { return sizeof(tm_plan); }

static int tm_fail(tm_plan *plan, int32_t unit, int32_t call, fmi2Status status)
{
    plan->failed_unit = unit;
    plan->failed_call = call;
    plan->failed_status = (int32_t)status;
    plan->failed_time = (double)plan->k * plan->step;
    return TM_FAILED;
}

/* fmi2Status of one FMI call: above fmi2Warning the flight fails naming the call. */
#define TM_CHECK(call, code)                                                           \
    do {                                                                               \
        fmi2Status status_ = (call);                                                   \
        if (status_ > fmi2Warning) return tm_fail(plan, start->unit, (code), status_); \
    } while (0)

static int tm_start_unit(tm_plan *plan, const tm_start *start)
{
    fmi2Component component = plan->units[start->unit].component;
    if (start->reset != NULL) TM_CHECK(start->reset(component), TM_CALL_RESET);
    TM_CHECK(start->setup_experiment(component, fmi2False, 0.0, 0.0, fmi2False, 0.0), TM_CALL_SETUP_EXPERIMENT);
    for (int32_t i = 0; i < start->n_booleans; i++)
        TM_CHECK(start->set_boolean(component, &start->boolean_vrs[i], 1, &start->booleans[i]), TM_CALL_SET_BOOLEAN);
    for (int32_t i = 0; i < start->n_strings; i++)
        TM_CHECK(start->set_string(component, &start->string_vrs[i], 1, &start->strings[i]), TM_CALL_SET_STRING);
    TM_CHECK(plan->units[start->unit].set_real(component, start->real_vrs, (size_t)start->n_reals, start->reals),
             TM_CALL_START_SET_REAL);
    TM_CHECK(start->enter_initialization(component), TM_CALL_ENTER_INITIALIZATION);
    TM_CHECK(start->exit_initialization(component), TM_CALL_EXIT_INITIALIZATION);
    return TM_DONE;
}

static int tm_start_all(tm_plan *plan)
{
    for (int32_t i = 0; i < plan->n_starts; i++) {
        int result = tm_start_unit(plan, &plan->starts[i]);
        if (result != TM_DONE) return result;
    }
    return TM_DONE;
}

static int tm_read(tm_plan *plan, int32_t index)
{
    const tm_port *port = &plan->ports[index];
    const tm_unit *unit = &plan->units[port->unit];
    fmi2Status status = unit->get_real(unit->component, port->vrs, (size_t)port->n, port->values);
    return status > fmi2Warning ? tm_fail(plan, port->unit, TM_CALL_GET_REAL, status) : TM_DONE;
}

static int tm_read_all(tm_plan *plan, const int32_t *ports, int32_t n)
{
    for (int32_t i = 0; i < n; i++) {
        int result = tm_read(plan, ports[i]);
        if (result != TM_DONE) return result;
    }
    return TM_DONE;
}

static int tm_write_inputs(tm_plan *plan)
{
    for (int32_t i = 0; i < plan->n_inputs; i++) {
        const tm_input *input = &plan->inputs[i];
        const tm_port *port = &plan->ports[input->port];
        for (int32_t m = input->first; m < input->first + input->count; m++) {
            const tm_move *move = &plan->moves[m];
            if (move->stride == 0) {
                port->values[move->slot] = *move->source;
            } else {
                if (plan->k >= move->rows) {
                    plan->failed_unit = port->unit;
                    plan->failed_time = (double)plan->k * plan->step;
                    return TM_NO_RECORDING;
                }
                port->values[move->slot] = move->source[plan->k * move->stride];
            }
        }
        const tm_unit *unit = &plan->units[port->unit];
        fmi2Status status = unit->set_real(unit->component, port->vrs, (size_t)port->n, port->values);
        if (status > fmi2Warning) return tm_fail(plan, port->unit, TM_CALL_SET_REAL, status);
    }
    return TM_DONE;
}

static int tm_record_row(tm_plan *plan)
{
    for (int32_t r = 0; r < plan->n_records; r++) {
        const tm_record *record = &plan->records[r];
        if (record->read_first) {
            int result = tm_read(plan, record->port);
            if (result != TM_DONE) return result;
        }
        const double *values = plan->ports[record->port].values;
        double *row = record->rows + plan->k * record->width;
        for (int32_t c = 0; c < record->width; c++) row[c] = values[c];
    }
    plan->recorded = plan->k + 1;
    return TM_DONE;
}

static int tm_stop_rule_holds(const tm_plan *plan)
{
    if (plan->stop_record < 0 || plan->k == 0) return 0;
    const tm_record *record = &plan->records[plan->stop_record];
    return record->rows[plan->k * record->width + plan->stop_column] <= plan->stop_at_or_below;
}

static int tm_plan_is_sound(const tm_plan *plan)
{
    if (plan->capacity <= plan->k || plan->step <= 0.0 || plan->last < 0) return 0;
    for (int32_t i = 0; i < plan->n_ports; i++)
        if (plan->ports[i].unit < 0 || plan->ports[i].unit >= plan->n_units) return 0;
    for (int32_t r = 0; r < plan->n_records; r++)
        if (plan->records[r].width > plan->ports[plan->records[r].port].n) return 0;
    if (plan->stop_record >= plan->n_records) return 0;
    if (plan->stop_record >= 0 && plan->stop_column >= plan->records[plan->stop_record].width) return 0;
    if (plan->n_starts > 0 && plan->starts == NULL) return 0;
    for (int32_t i = 0; i < plan->n_starts; i++) {
        const tm_start *start = &plan->starts[i];
        if (start->unit < 0 || start->unit >= plan->n_units || start->setup_experiment == NULL ||
            start->enter_initialization == NULL || start->exit_initialization == NULL ||
            (start->n_booleans > 0 && start->set_boolean == NULL) ||
            (start->n_strings > 0 && start->set_string == NULL))
            return 0;
    }
    return 1;
}

/* Fly the plan from where it stands; one of TM_DONE, TM_STOPPED, TM_FULL, TM_FAILED,
   TM_NO_RECORDING, TM_BAD_PLAN. plan->recorded: the rows written. */
TM_EXPORT int tm_run(tm_plan *plan)
{
    if (plan == NULL || !tm_plan_is_sound(plan)) return TM_BAD_PLAN;
    int result = TM_DONE;
    if (!plan->started) {
        plan->started = 1;
        if ((result = tm_start_all(plan)) != TM_DONE) return result;
        result = tm_read_all(plan, plan->pre, plan->n_pre);
        if (result != TM_DONE) return result;
    }
    for (;;) {
        if ((result = tm_read_all(plan, plan->before, plan->n_before)) != TM_DONE) return result;
        if ((result = tm_write_inputs(plan)) != TM_DONE) return result;
        if ((result = tm_record_row(plan)) != TM_DONE) return result;
        if (plan->k == plan->last) return TM_DONE;
        if (tm_stop_rule_holds(plan)) return TM_STOPPED;
        double t = (double)plan->k * plan->step;
        for (int32_t u = 0; u < plan->n_units; u++) {
            const tm_unit *unit = &plan->units[u];
            fmi2Status status = unit->do_step(unit->component, t, plan->step, fmi2True);
            if (status > fmi2Warning) return tm_fail(plan, u, TM_CALL_DO_STEP, status);
        }
        plan->k++;
        if ((result = tm_read_all(plan, plan->after, plan->n_after)) != TM_DONE) return result;
        if (plan->k >= plan->capacity) return TM_FULL;
    }
}
