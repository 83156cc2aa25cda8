/* The envelope of an FMU state, one definition for both FMI versions (cosimulation.c,
   each with its own magic): a header (the version's magic and format, the state's
   size, the layer's phase and time, a checksum) followed by the model's dynamic part
   (fmu_model_state_save). The checksum is FNV-1a 64 over the header, with its
   checksum field 0, and the model's part: any single changed byte alters it. A state
   is plain bytes of one build on one platform (the size differs otherwise). */
#ifndef RV_STATE_ENVELOPE_H
#define RV_STATE_ENVELOPE_H

#include <stddef.h>

#include "communication.h"
#include "fmu_model.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

#define RV_STATE_MAX_TIME_S RV_MAX_TIME_S   /* |time| of a state at most (s): a doStep's bound */
#define RV_STATE_WHY_SIZE 4096             /* why a state was refused: room for two table paths */

/* What a layer writes and accepts: its own magic and version (a layer reads only its
   own states), and its phases, one bit each (a state holds exactly one of them). */
typedef struct {
    unsigned magic, version;
    int phases;
} rv_state_format;

typedef struct {
    unsigned magic, version;
    size_t size;
    int phase;
    double time;                   /* the layer's time (s) */
    unsigned long long checksum;
} rv_state_header;

enum { RV_STATE_NOT_OURS = 1, RV_STATE_CORRUPTED = 2, RV_STATE_BAD_FIELD = 3 };

/* Bytes of a state: the header and the model's part. */
size_t rv_state_size(void);

/* Writes a sealed state of `model` at the layer's `phase` and `time` into buffer
   (rv_state_size() bytes). */
void rv_state_write(const rv_state_format *format, int phase, double time, const fmu_model *model,
                    unsigned char *buffer);

/* 0 when buffer (rv_state_size() bytes) holds a state `format` wrote, intact, with one
   of its phases and a finite time within RV_STATE_MAX_TIME_S; otherwise RV_STATE_NOT_OURS
   (magic, version or size, each named), RV_STATE_CORRUPTED (checksum) or RV_STATE_BAD_FIELD,
   with why filled in: the message to log, "<function>: <the reason>". The magic, version
   and size are read before anything else, so a buffer of another FMU's state (at least a
   header long) is refused unread. The model's part is checked by rv_state_restore. */
int rv_state_problem(const rv_state_format *format, const unsigned char *buffer, const char *function, char *why,
                     size_t size);

/* Restores the model's part of a checked state into `model` (which checks it; when it
   refuses, the model is unchanged and why, size bytes, says why, for the layer to log)
   and returns the layer's phase and time. */
fmu_model_status rv_state_restore(const unsigned char *buffer, fmu_model *model, int *phase, double *time, char *why,
                                  size_t size);

RV_INTERNAL_END

#endif
