/* A portable C co-simulation master: flies one FMU binary (FMI 2 or FMI 3) and prints its outputs.

   Usage: fly_master FMI_VERSION LIBRARY RESOURCES TOKEN STEPS STEP_SIZE VRS [KIND:VR=VALUE ...]
     FMI_VERSION  2 or 3
     RESOURCES    FMI 2: the resources URI (file:///...); FMI 3: the resources path
     TOKEN        the GUID (FMI 2) or instantiation token (FMI 3)
     VRS          comma-separated value references of the Real (Float64) outputs to print
     KIND:VR=VALUE  parameters set before initialisation: r (Real), b (Boolean 0/1), s (String)
   Prints one CSV line per communication point (the start included): t and the
   outputs, each as %.17g (exact for doubles). Stops early, with exit code 3,
   when a step does not return OK. Compiles for Linux (dlopen) and for Windows
   (LoadLibrary, MinGW-w64); used by tests/native/test_platforms.py under wine
   and qemu-user. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library_handle;
static library_handle open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library_handle library, const char *name) { return (void *)GetProcAddress(library, name); }
#else
#include <dlfcn.h>
typedef void *library_handle;
static library_handle open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library_handle library, const char *name) { return dlsym(library, name); }
#endif

#include "fmi2Functions.h"
#include "fmi2_logger.h"
#include "fmi3Functions.h"

enum { MAX_OUTPUTS = 256, MAX_PARAMETERS = 256 };

typedef struct {
    char kind;
    unsigned vr;
    const char *value;
} parameter;

static void on_message(fmi2Status status, const char *text) { (void)status; (void)text; }

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env;
    fprintf(stderr, "[%s] %d %s\n", category, (int)status, message);
}

static void *need(library_handle library, const char *name)
{
    void *function = symbol(library, name);
    if (function == NULL) {
        fprintf(stderr, "missing %s\n", name);
        exit(1);
    }
    return function;
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)need(library, #name)
#define CHECK(condition, what) \
    if (!(condition)) { fprintf(stderr, "failed: %s\n", what); return 1; }

static void print_row(double t, const double *values, size_t n)
{
    printf("%.17g", t);
    for (size_t i = 0; i < n; i++) printf(",%.17g", values[i]);
    printf("\n");
}

static int fly2(library_handle library, const char *resources, const char *token, long steps, double h,
                const unsigned *vrs, size_t n, const parameter *parameters, size_t n_parameters)
{
    LOAD(fmi2Instantiate); LOAD(fmi2SetupExperiment); LOAD(fmi2EnterInitializationMode);
    LOAD(fmi2ExitInitializationMode); LOAD(fmi2DoStep); LOAD(fmi2GetReal); LOAD(fmi2SetReal);
    LOAD(fmi2SetBoolean); LOAD(fmi2SetString); LOAD(fmi2Terminate); LOAD(fmi2FreeInstance);
    fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("master", fmi2CoSimulation, token, resources, &callbacks, fmi2False,
                                      fmi2False);
    CHECK(c != NULL, "fmi2Instantiate");
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK, "fmi2SetupExperiment");
    for (size_t i = 0; i < n_parameters; i++) {
        const parameter *p = &parameters[i];
        fmi2ValueReference vr = p->vr;
        fmi2Status status = fmi2Error;
        if (p->kind == 'r') { fmi2Real v = strtod(p->value, NULL); status = fmi2SetReal(c, &vr, 1, &v); }
        if (p->kind == 'b') { fmi2Boolean v = atoi(p->value) != 0; status = fmi2SetBoolean(c, &vr, 1, &v); }
        if (p->kind == 's') { fmi2String v = p->value; status = fmi2SetString(c, &vr, 1, &v); }
        CHECK(status == fmi2OK, "setting a parameter");
    }
    CHECK(fmi2EnterInitializationMode(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK, "initialisation");
    double values[MAX_OUTPUTS];
    CHECK(fmi2GetReal(c, vrs, n, values) == fmi2OK, "fmi2GetReal");
    print_row(0.0, values, n);
    for (long k = 0; k < steps; k++) {
        if (fmi2DoStep(c, k * h, h, fmi2True) != fmi2OK) return 3;
        CHECK(fmi2GetReal(c, vrs, n, values) == fmi2OK, "fmi2GetReal");
        print_row((k + 1) * h, values, n);
    }
    CHECK(fmi2Terminate(c) == fmi2OK, "fmi2Terminate");
    fmi2FreeInstance(c);
    return 0;
}

static int fly3(library_handle library, const char *resources, const char *token, long steps, double h,
                const unsigned *vrs, size_t n, const parameter *parameters, size_t n_parameters)
{
    LOAD(fmi3InstantiateCoSimulation); LOAD(fmi3EnterInitializationMode); LOAD(fmi3ExitInitializationMode);
    LOAD(fmi3DoStep); LOAD(fmi3GetFloat64); LOAD(fmi3SetFloat64); LOAD(fmi3SetBoolean); LOAD(fmi3SetString);
    LOAD(fmi3Terminate); LOAD(fmi3FreeInstance);
    fmi3Instance c = fmi3InstantiateCoSimulation("master", token, resources, fmi3False, fmi3False, fmi3False,
                                                 fmi3False, NULL, 0, NULL, logger3, NULL);
    CHECK(c != NULL, "fmi3InstantiateCoSimulation");
    for (size_t i = 0; i < n_parameters; i++) {
        const parameter *p = &parameters[i];
        fmi3ValueReference vr = p->vr;
        fmi3Status status = fmi3Error;
        if (p->kind == 'r') { fmi3Float64 v = strtod(p->value, NULL); status = fmi3SetFloat64(c, &vr, 1, &v, 1); }
        if (p->kind == 'b') { fmi3Boolean v = atoi(p->value) != 0; status = fmi3SetBoolean(c, &vr, 1, &v, 1); }
        if (p->kind == 's') { fmi3String v = p->value; status = fmi3SetString(c, &vr, 1, &v, 1); }
        CHECK(status == fmi3OK, "setting a parameter");
    }
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK &&
          fmi3ExitInitializationMode(c) == fmi3OK, "initialisation");
    double values[MAX_OUTPUTS];
    CHECK(fmi3GetFloat64(c, vrs, n, values, n) == fmi3OK, "fmi3GetFloat64");
    print_row(0.0, values, n);
    for (long k = 0; k < steps; k++) {
        fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
        fmi3Float64 reached = 0.0;
        if (fmi3DoStep(c, k * h, h, fmi3True, &event, &terminate, &early, &reached) != fmi3OK) return 3;
        CHECK(fmi3GetFloat64(c, vrs, n, values, n) == fmi3OK, "fmi3GetFloat64");
        print_row((k + 1) * h, values, n);
    }
    CHECK(fmi3Terminate(c) == fmi3OK, "fmi3Terminate");
    fmi3FreeInstance(c);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 8) {
        fprintf(stderr, "usage: fly_master FMI_VERSION LIBRARY RESOURCES TOKEN STEPS STEP_SIZE VRS "
                        "[KIND:VR=VALUE ...]\n");
        return 2;
    }
    unsigned vrs[MAX_OUTPUTS];
    size_t n = 0;
    for (char *item = strtok(argv[7], ","); item != NULL && n < MAX_OUTPUTS; item = strtok(NULL, ","))
        vrs[n++] = (unsigned)strtoul(item, NULL, 10);
    parameter parameters[MAX_PARAMETERS];
    size_t n_parameters = 0;
    for (int i = 8; i < argc && n_parameters < MAX_PARAMETERS; i++) {
        char *equals = strchr(argv[i], '=');
        if (strlen(argv[i]) < 4 || argv[i][1] != ':' || equals == NULL) {
            fprintf(stderr, "bad parameter %s (KIND:VR=VALUE)\n", argv[i]);
            return 2;
        }
        parameters[n_parameters++] = (parameter){argv[i][0], (unsigned)strtoul(argv[i] + 2, NULL, 10), equals + 1};
    }
    library_handle library = open_library(argv[2]);
    if (library == NULL) {
        fprintf(stderr, "cannot load %s\n", argv[2]);
        return 1;
    }
    long steps = strtol(argv[5], NULL, 10);
    double h = strtod(argv[6], NULL);
    if (strcmp(argv[1], "3") == 0)
        return fly3(library, argv[3], argv[4], steps, h, vrs, n, parameters, n_parameters);
    return fly2(library, argv[3], argv[4], steps, h, vrs, n, parameters, n_parameters);
}
