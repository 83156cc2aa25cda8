/* The FMU-state envelope every FMI layer uses (state_envelope.h). */
#include "state_envelope.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "memory.h"

size_t rv_state_size(void) { return sizeof(rv_state_header) + fmu_model_state_size(); }

/* FNV-1a over the header (its checksum field 0) and the model's part. */
static unsigned long long checksum_of(const unsigned char *buffer)
{
    rv_state_header header;
    memcpy(&header, buffer, sizeof header);
    header.checksum = 0;
    return rv_fnv1a(buffer + sizeof header, fmu_model_state_size(), rv_fnv1a(&header, sizeof header, RV_FNV_OFFSET));
}

void rv_state_write(const rv_state_format *format, int phase, double time, const fmu_model *model,
                    unsigned char *buffer)
{
    rv_state_header header;
    memset(&header, 0, sizeof header);   /* the padding too: the checksum covers it */
    header.magic = format->magic;
    header.version = format->version;
    header.size = rv_state_size();
    header.phase = phase;
    header.time = time;
    memcpy(buffer, &header, sizeof header);
    fmu_model_state_save(model, buffer + sizeof header);
    header.checksum = checksum_of(buffer);
    memcpy(buffer, &header, sizeof header);
}

static int one_bit(int value) { return value > 0 && (value & (value - 1)) == 0; }

int rv_state_problem(const rv_state_format *format, const unsigned char *buffer, const char *function, char *why,
                     size_t size)
{
    rv_state_header header;
    memcpy(&header, buffer, sizeof header);
    if (header.magic != format->magic) {
        snprintf(why, size, "%s: not an FMU state of this FMU: its magic number 0x%08x is not this FMI layer's "
                 "0x%08x (a state of another FMU or of the other FMI version, or no FMU state)", function,
                 header.magic, format->magic);
        return RV_STATE_NOT_OURS;
    }
    if (header.version != format->version) {
        snprintf(why, size, "%s: not an FMU state of this FMU: its format version %u is not this FMU's %u "
                 "(a state of an older or newer build)", function, header.version, format->version);
        return RV_STATE_NOT_OURS;
    }
    if (header.size != rv_state_size()) {
        snprintf(why, size, "%s: not an FMU state of this FMU: its size %zu bytes is not this FMU's %zu (a state "
                 "of another model, or of another build or platform)", function, header.size, rv_state_size());
        return RV_STATE_NOT_OURS;
    }
    if (header.checksum != checksum_of(buffer)) {
        snprintf(why, size, "%s: the FMU state's checksum does not match its bytes (corrupted): not restored",
                 function);
        return RV_STATE_CORRUPTED;
    }
    if (!one_bit(header.phase) || (header.phase & ~format->phases) != 0) {
        snprintf(why, size, "%s: the FMU state's phase %d is not one of this FMU's: not restored", function,
                 header.phase);
        return RV_STATE_BAD_FIELD;
    }
    if (!isfinite(header.time) || fabs(header.time) > RV_STATE_MAX_TIME_S) {
        snprintf(why, size, "%s: the FMU state's time is not finite or beyond %g s: not restored", function,
                 RV_STATE_MAX_TIME_S);
        return RV_STATE_BAD_FIELD;
    }
    return 0;
}

fmu_model_status rv_state_restore(const unsigned char *buffer, fmu_model *model, int *phase, double *time, char *why,
                                  size_t size)
{
    rv_state_header header;
    memcpy(&header, buffer, sizeof header);
    fmu_model_status status = fmu_model_state_restore(model, buffer + sizeof header, why, size);
    if (status == FMU_MODEL_OK) {
        *phase = header.phase;
        *time = header.time;
    }
    return status;
}
