/* A small C co-simulation master for the native FMU (no Python in the process).

   Usage: master LIBRARY RESOURCE_URI GUID. Loads the FMU's binary with dlopen
   (RTLD_NOW), flies the example 1500 steps of 0.01 s, checks FMU state
   get/set/serialise, a bad parameter, a domain exit, the example over the
   rotating WGS-84 Earth, a bad Earth model, a burn through burn-out with the FMU
   state taken mid-burn, negative thrust with a motor and an unsupported call, and prints
   one JSON object. Value references come from the FMU's generated
   interface_table.h. Built with the sanitizers by test_native_sanitizers.py. */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_logger.h"
#include "interface_table.h"

#define STEPS 1500
#define H 0.01
#define N_OUT (RV_N_REALS - RV_FIRST_STATE)
#define FIRST_OUTPUT RV_FIRST_STATE
#define ALTITUDE (RV_VR_altitude - RV_FIRST_STATE)

static int errors_logged = 0, burnouts_logged = 0;
static char last_error[4096];

static void on_message(fmi2Status status, const char *text)
{
    if (status == fmi2Error) {
        errors_logged++;
        snprintf(last_error, sizeof last_error, "%s", text);
    }
    if (status == fmi2OK && strstr(text, "propellant burnt out at t = ") != NULL) burnouts_logged++;
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(library, #name); \
    if (name == NULL) { printf("{\"error\": \"missing %s\"}\n", #name); return 1; }

#define CHECK(condition, what) if (!(condition)) { printf("{\"error\": \"%s\"}\n", what); return 1; }

int main(int argc, char **argv)
{
    if (argc != 4) { fprintf(stderr, "usage: master LIBRARY RESOURCE_URI GUID\n"); return 2; }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (library == NULL) { printf("{\"error\": \"dlopen: %s\"}\n", dlerror()); return 1; }
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2DoStep) LOAD(fmi2GetReal) LOAD(fmi2SetReal) LOAD(fmi2Reset)
    LOAD(fmi2Terminate) LOAD(fmi2GetFMUstate) LOAD(fmi2SetFMUstate) LOAD(fmi2FreeFMUstate)
    LOAD(fmi2SerializedFMUstateSize) LOAD(fmi2SerializeFMUstate) LOAD(fmi2DeSerializeFMUstate)
    LOAD(fmi2GetDerivatives) LOAD(fmi2GetVersion) LOAD(fmi2SetString) LOAD(fmi2GetString)
    LOAD(fmi2SetDebugLogging)

    fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("master", fmi2CoSimulation, argv[3], argv[2], &callbacks, fmi2False, fmi2False);
    CHECK(c != NULL, "instantiate");
    CHECK(fmi2Instantiate("wrong", fmi2CoSimulation, "{not-the-guid}", argv[2], &callbacks, fmi2False,
                          fmi2False) == NULL, "a wrong GUID must be refused");

    fmi2ValueReference out_vr[N_OUT];
    for (int i = 0; i < N_OUT; i++) out_vr[i] = (fmi2ValueReference)(FIRST_OUTPUT + i);
    double first[N_OUT], outputs[N_OUT], at_700[N_OUT];

    /* the example: default parameters, 1500 steps */
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK, "setup");
    CHECK(fmi2EnterInitializationMode(c) == fmi2OK, "enter");
    CHECK(fmi2ExitInitializationMode(c) == fmi2OK, "exit");
    CHECK(fmi2GetReal(c, out_vr, N_OUT, first) == fmi2OK, "getReal");
    fmi2FMUstate state = NULL;
    int ok_steps = 0;
    for (int n = 0; n < STEPS; n++) {
        if (fmi2DoStep(c, n * H, H, fmi2True) != fmi2OK) break;
        CHECK(fmi2GetReal(c, out_vr, N_OUT, outputs) == fmi2OK, "getReal in the loop");
        for (int i = 0; i < N_OUT; i++) CHECK(isfinite(outputs[i]), "an output is not finite");
        ok_steps++;
        if (n + 1 == 700) {
            memcpy(at_700, outputs, sizeof outputs);
            CHECK(fmi2GetFMUstate(c, &state) == fmi2OK, "getFMUstate");
        }
    }
    double final[N_OUT];
    memcpy(final, outputs, sizeof outputs);

    /* back to step 700 and on again: the same final outputs */
    CHECK(fmi2SetFMUstate(c, state) == fmi2OK, "setFMUstate");
    CHECK(fmi2GetReal(c, out_vr, N_OUT, outputs) == fmi2OK, "getReal after setFMUstate");
    CHECK(memcmp(outputs, at_700, sizeof outputs) == 0, "restored outputs differ from step 700");
    for (int n = 700; n < STEPS; n++) CHECK(fmi2DoStep(c, n * H, H, fmi2True) == fmi2OK, "doStep after restore");
    CHECK(fmi2GetReal(c, out_vr, N_OUT, outputs) == fmi2OK, "getReal");
    int replay_equal = memcmp(outputs, final, sizeof outputs) == 0;

    /* serialise step 700, restore from the bytes */
    size_t size = 0;
    CHECK(fmi2SerializedFMUstateSize(c, state, &size) == fmi2OK && size > 0, "serialized size");
    fmi2Byte *bytes = malloc(size);
    CHECK(bytes != NULL && fmi2SerializeFMUstate(c, state, bytes, size) == fmi2OK, "serialize");
    fmi2FMUstate copy = NULL;
    CHECK(fmi2DeSerializeFMUstate(c, bytes, size, &copy) == fmi2OK, "deserialize");
    /* one changed byte anywhere (every 37th): refused by the header or the checksum */
    int corrupt_tried = 0, corrupt_refused = 0;
    for (size_t at = 0; at < size; at += 37) {
        bytes[at] ^= 0x5a;
        fmi2FMUstate junk = NULL;
        corrupt_tried++;
        corrupt_refused += fmi2DeSerializeFMUstate(c, bytes, size, &junk) == fmi2Error && junk == NULL;
        bytes[at] ^= 0x5a;
    }
    free(bytes);
    /* bad doStep arguments and a step over the substep cap: fmi2Discard, the instance flies on */
    fmi2Status nan_step = fmi2DoStep(c, NAN, H, fmi2True);
    fmi2Status cap_step = fmi2DoStep(c, STEPS * H, 1.0e8, fmi2True);   /* 5e9 substeps of 0.02 s */
    CHECK(fmi2SetFMUstate(c, copy) == fmi2OK, "setFMUstate from bytes");
    CHECK(fmi2GetReal(c, out_vr, N_OUT, outputs) == fmi2OK, "getReal");
    int serialized_equal = memcmp(outputs, at_700, sizeof outputs) == 0;
    CHECK(fmi2FreeFMUstate(c, &copy) == fmi2OK && copy == NULL, "free state copy");
    CHECK(fmi2FreeFMUstate(c, &state) == fmi2OK && state == NULL, "free state");

    /* a bad parameter: exit OK, doStep Discard, an error logged */
    int errors_before = errors_logged;
    CHECK(fmi2Reset(c) == fmi2OK, "reset");
    fmi2ValueReference m_vr = RV_VR_m;
    double zero = 0.0;
    CHECK(fmi2SetReal(c, &m_vr, 1, &zero) == fmi2OK, "setReal m");
    CHECK(fmi2EnterInitializationMode(c) == fmi2OK, "enter");
    fmi2Status bad_exit = fmi2ExitInitializationMode(c);
    fmi2Status bad_step = fmi2DoStep(c, 0.0, H, fmi2True);
    int bad_errors = errors_logged - errors_before;
    CHECK(fmi2SetReal(c, &m_vr, 1, &zero) == fmi2Error, "a parameter set after initialization");

    /* a domain exit: h0 = 30 m goes below the ground within a few steps */
    CHECK(fmi2Reset(c) == fmi2OK, "reset");
    fmi2ValueReference h0_vr = RV_VR_h0;
    double low = 30.0;
    CHECK(fmi2SetReal(c, &h0_vr, 1, &low) == fmi2OK, "setReal h0");
    CHECK(fmi2EnterInitializationMode(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK, "init h0");
    int exit_step = -1;
    for (int n = 0; n < 100; n++) {
        fmi2Status s = fmi2DoStep(c, n * H, H, fmi2True);
        if (s != fmi2OK) { CHECK(s == fmi2Discard, "domain exit status"); exit_step = n; break; }
    }
    char domain_message[4096];
    snprintf(domain_message, sizeof domain_message, "%s", last_error);
    CHECK(strstr(domain_message, "below the ground") != NULL, "domain exit message");

    /* the example over the rotating WGS-84 Earth, 1500 steps, the ground track finite and moving */
    CHECK(fmi2Reset(c) == fmi2OK, "reset");
    fmi2ValueReference earth_vr = RV_VR_earth, site_vr[2] = {RV_VR_latitude0, RV_VR_longitude0};
    fmi2String wgs84 = "wgs84", bad_earth = "round";
    double site[2] = {0.5, -1.0};
    CHECK(fmi2SetString(c, &earth_vr, 1, &wgs84) == fmi2OK && fmi2SetReal(c, site_vr, 2, site) == fmi2OK,
          "set earth, latitude0, longitude0");
    CHECK(fmi2EnterInitializationMode(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK, "init wgs84");
    int wgs84_steps = 0;
    double track_first = NAN;
    for (int n = 0; n < STEPS; n++) {
        if (fmi2DoStep(c, n * H, H, fmi2True) != fmi2OK) break;
        CHECK(fmi2GetReal(c, out_vr, N_OUT, outputs) == fmi2OK, "getReal wgs84");
        for (int i = 0; i < N_OUT; i++) CHECK(isfinite(outputs[i]), "a wgs84 output is not finite");
        if (n == 0) track_first = outputs[RV_VR_longitude - RV_FIRST_STATE];
        if (n + 1 == 700) {
            memcpy(at_700, outputs, sizeof outputs);
            CHECK(fmi2GetFMUstate(c, &state) == fmi2OK, "getFMUstate wgs84");
        }
        wgs84_steps++;
    }
    int wgs84_moved = outputs[RV_VR_longitude - RV_FIRST_STATE] != track_first;
    memcpy(final, outputs, sizeof outputs);
    /* the state's time comes back with it: the longitude (Earth-fixed) depends on it */
    CHECK(fmi2SetFMUstate(c, state) == fmi2OK && fmi2GetReal(c, out_vr, N_OUT, outputs) == fmi2OK, "restore wgs84");
    int wgs84_replay_equal = memcmp(outputs, at_700, sizeof outputs) == 0;
    for (int n = 700; n < STEPS; n++) CHECK(fmi2DoStep(c, n * H, H, fmi2True) == fmi2OK, "doStep wgs84 restored");
    CHECK(fmi2GetReal(c, out_vr, N_OUT, outputs) == fmi2OK, "getReal");
    wgs84_replay_equal = wgs84_replay_equal && memcmp(outputs, final, sizeof outputs) == 0;
    CHECK(fmi2FreeFMUstate(c, &state) == fmi2OK, "free wgs84 state");
    fmi2String earth_now = NULL;
    CHECK(fmi2GetString(c, &earth_vr, 1, &earth_now) == fmi2OK && strcmp(earth_now, "wgs84") == 0, "get earth");
    CHECK(fmi2Reset(c) == fmi2OK, "reset");
    CHECK(fmi2SetString(c, &earth_vr, 1, &bad_earth) == fmi2OK, "set a bad earth");
    CHECK(fmi2EnterInitializationMode(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK, "init bad earth");
    CHECK(fmi2DoStep(c, 0.0, H, fmi2True) == fmi2Discard, "a bad earth must discard");
    int bad_earth_named = strstr(last_error, "parameter earth = 'round' must be one of flat, spherical, wgs84") != NULL;

    /* a motor: 1.5 kg at 400 N burns out at 8.09 s; the FMU state taken mid-burn replays
       through the burn-out (logged once per pass) to the same outputs; then the dry vehicle */
    CHECK(fmi2Reset(c) == fmi2OK, "reset");
    CHECK(fmi2SetDebugLogging(c, fmi2True, 0, NULL) == fmi2OK, "logging on");
    fmi2ValueReference motor_vr[6] = {RV_VR_propellant_mass, RV_VR_specific_impulse, RV_VR_propellant_station,
                                      RV_VR_propellant_kxx, RV_VR_propellant_k, RV_VR_thrust};
    double motor[6] = {1.5, 220.0, -0.2, 0.05, 0.1, 400.0};
    CHECK(fmi2SetReal(c, motor_vr, 6, motor) == fmi2OK, "set the motor");
    CHECK(fmi2EnterInitializationMode(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK, "init motor");
    const int burn_steps = 1000, mid = 500;
    int burn_ok = 0;
    for (int n = 0; n < burn_steps; n++) {
        if (fmi2DoStep(c, n * H, H, fmi2True) != fmi2OK) break;
        CHECK(fmi2GetReal(c, out_vr, N_OUT, outputs) == fmi2OK, "getReal burn");
        for (int i = 0; i < N_OUT; i++) CHECK(isfinite(outputs[i]), "a burn output is not finite");
        if (n + 1 == mid) {
            memcpy(at_700, outputs, sizeof outputs);
            CHECK(fmi2GetFMUstate(c, &state) == fmi2OK, "getFMUstate burn");
        }
        burn_ok++;
    }
    memcpy(final, outputs, sizeof outputs);
    int burnouts_first = burnouts_logged;
    double dry_mass = final[RV_VR_mass - RV_FIRST_STATE], left = final[RV_VR_propellant_remaining - RV_FIRST_STATE],
           applied = final[RV_VR_thrust_applied - RV_FIRST_STATE],
           mid_left = at_700[RV_VR_propellant_remaining - RV_FIRST_STATE];
    size = 0;
    CHECK(fmi2SerializedFMUstateSize(c, state, &size) == fmi2OK && size > 0, "serialized size burn");
    bytes = malloc(size);
    CHECK(bytes != NULL && fmi2SerializeFMUstate(c, state, bytes, size) == fmi2OK, "serialize burn");
    CHECK(fmi2FreeFMUstate(c, &state) == fmi2OK, "free burn state");
    CHECK(fmi2DeSerializeFMUstate(c, bytes, size, &state) == fmi2OK, "deserialize burn");
    free(bytes);
    CHECK(fmi2SetFMUstate(c, state) == fmi2OK && fmi2GetReal(c, out_vr, N_OUT, outputs) == fmi2OK, "restore burn");
    int burn_replay_equal = memcmp(outputs, at_700, sizeof outputs) == 0;
    for (int n = mid; n < burn_steps; n++) CHECK(fmi2DoStep(c, n * H, H, fmi2True) == fmi2OK, "doStep burn restored");
    CHECK(fmi2GetReal(c, out_vr, N_OUT, outputs) == fmi2OK, "getReal");
    burn_replay_equal = burn_replay_equal && memcmp(outputs, final, sizeof outputs) == 0;
    CHECK(fmi2FreeFMUstate(c, &state) == fmi2OK, "free burn state copy");
    int burnouts_replayed = burnouts_logged - burnouts_first;
    /* negative thrust with propellant left: Discard, its value named */
    CHECK(fmi2Reset(c) == fmi2OK, "reset");
    motor[5] = -20.0;
    CHECK(fmi2SetReal(c, motor_vr, 6, motor) == fmi2OK, "set the motor, pulling");
    CHECK(fmi2EnterInitializationMode(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK, "init pulling");
    CHECK(fmi2DoStep(c, 0.0, H, fmi2True) == fmi2Discard, "negative thrust with a motor must discard");
    int pulling_named = strstr(last_error, "input thrust = -20.0 N must be >= 0 N for a motor") != NULL;

    /* model exchange is not supported: fmi2Error, never a crash */
    double derivatives[11];
    fmi2Status unsupported = fmi2GetDerivatives(c, derivatives, 11);
    CHECK(fmi2Terminate(c) == fmi2OK, "terminate");
    fmi2FreeInstance(c);

    printf("{\"version\": \"%s\", \"ok_steps\": %d, \"altitude_first\": %.17g, \"altitude_final\": %.17g, "
           "\"replay_equal\": %d, \"serialized_equal\": %d, \"bad_exit\": %d, \"bad_step\": %d, "
           "\"corrupt_tried\": %d, \"corrupt_refused\": %d, \"nan_step\": %d, \"cap_step\": %d, "
           "\"bad_errors\": %d, \"exit_step\": %d, \"wgs84_steps\": %d, \"wgs84_moved\": %d, "
           "\"wgs84_replay_equal\": %d, \"bad_earth_named\": %d, \"burn_ok\": %d, \"burnouts_first\": %d, "
           "\"burnouts_replayed\": %d, \"burn_replay_equal\": %d, \"mid_left\": %.17g, \"left\": %.17g, "
           "\"dry_mass\": %.17g, \"applied\": %.17g, \"pulling_named\": %d, \"unsupported\": %d}\n",
           fmi2GetVersion(), ok_steps, first[ALTITUDE], final[ALTITUDE], replay_equal, serialized_equal,
           (int)bad_exit, (int)bad_step, corrupt_tried, corrupt_refused, (int)nan_step, (int)cap_step, bad_errors, exit_step, wgs84_steps, wgs84_moved, wgs84_replay_equal, bad_earth_named,
           burn_ok, burnouts_first, burnouts_replayed, burn_replay_equal, mid_left, left, dry_mass, applied,
           pulling_named, (int)unsupported);
    dlclose(library);
    return 0;
}
