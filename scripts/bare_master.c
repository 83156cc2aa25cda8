/* A bare C master, the yardstick of scripts/benchmarks/loop.py: no Python in the process.

   Usage: bare_master LIBRARY RESOURCE_URI GUID STEPS REPEATS VR...
   Instantiates the FMU once (dlopen, RTLD_NOW), then REPEATS times: reset,
   setupExperiment, enter/exit initialisation (the FMU defaults: the example),
   STEPS x (fmi2DoStep + one fmi2GetReal of the VRs); then REPEATS times
   instantiate + initialise + free of a second instance while the first lives.
   Prints one JSON object: the median seconds per trajectory, per
   initialisation alone, per second-instance cycle, and the last trajectory's
   final values (to check it flew what the master flies). */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#define H 0.01
#define MOST_VRS 64

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env; (void)category;
    if (status > fmi2Warning) fprintf(stderr, "[%s] %d %s\n", name, (int)status, message);
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *values, int n)
{
    qsort(values, (size_t)n, sizeof *values, by_value);
    return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(library, #name); \
    if (name == NULL) { fprintf(stderr, "missing %s\n", #name); return 1; }

int main(int argc, char **argv)
{
    if (argc < 7) { fprintf(stderr, "usage: bare_master LIBRARY RESOURCE_URI GUID STEPS REPEATS VR...\n"); return 2; }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (library == NULL) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 1; }
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2DoStep) LOAD(fmi2GetReal) LOAD(fmi2Reset)
    int steps = atoi(argv[4]), repeats = atoi(argv[5]), n_vr = argc - 6;
    if (steps < 1 || repeats < 1 || n_vr > MOST_VRS) return 2;
    fmi2ValueReference vrs[MOST_VRS];
    for (int i = 0; i < n_vr; i++) vrs[i] = (fmi2ValueReference)strtoul(argv[6 + i], NULL, 10);
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("bare", fmi2CoSimulation, argv[3], argv[2], &callbacks, fmi2False, fmi2False);
    if (c == NULL) { fprintf(stderr, "instantiate failed\n"); return 1; }
    double *flight = malloc(sizeof(double) * (size_t)repeats), *start = malloc(sizeof(double) * (size_t)repeats);
    double values[MOST_VRS];
    for (int r = 0; r < repeats; r++) {
        double t0 = now();
        if (fmi2Reset(c) > fmi2Warning || fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning ||
            fmi2EnterInitializationMode(c) > fmi2Warning || fmi2ExitInitializationMode(c) > fmi2Warning) {
            fprintf(stderr, "initialisation failed\n");
            return 1;
        }
        if (fmi2GetReal(c, vrs, (size_t)n_vr, values) > fmi2Warning) return 1;
        double t1 = now();
        for (int n = 0; n < steps; n++) {
            if (fmi2DoStep(c, n * H, H, fmi2True) > fmi2Warning) { fprintf(stderr, "doStep failed\n"); return 1; }
            if (fmi2GetReal(c, vrs, (size_t)n_vr, values) > fmi2Warning) return 1;
        }
        flight[r] = now() - t0;
        start[r] = t1 - t0;
    }
    /* instantiate + initialise + free of a second instance while the first one lives */
    double *cycle = malloc(sizeof(double) * (size_t)repeats);
    for (int r = 0; r < repeats; r++) {
        double t0 = now();
        fmi2Component other = fmi2Instantiate("other", fmi2CoSimulation, argv[3], argv[2], &callbacks, fmi2False,
                                              fmi2False);
        if (other == NULL || fmi2SetupExperiment(other, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning ||
            fmi2EnterInitializationMode(other) > fmi2Warning || fmi2ExitInitializationMode(other) > fmi2Warning) {
            fprintf(stderr, "second instance failed\n");
            return 1;
        }
        fmi2FreeInstance(other);
        cycle[r] = now() - t0;
    }
    printf("{\"trajectory_s\": %.9g, \"initialise_s\": %.9g, \"instantiate_s\": %.9g, \"final\": [",
           median(flight, repeats), median(start, repeats), median(cycle, repeats));
    for (int i = 0; i < n_vr; i++) printf("%s%.17g", i ? ", " : "", values[i]);
    printf("]}\n");
    fmi2FreeInstance(c);
    free(flight);
    free(start);
    free(cycle);
    return 0;
}
