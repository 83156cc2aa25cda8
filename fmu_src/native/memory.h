/* Memory and message plumbing shared by the model files (no FMI types here). */
#ifndef RV_MEMORY_H
#define RV_MEMORY_H

#include <stddef.h>

/* calloc-like allocate and free: the FMI layer passes the host's callbacks. */
typedef struct {
    void *(*allocate)(size_t count, size_t size);
    void (*release)(void *pointer);
} rv_allocator;

enum { RV_MESSAGE_SIZE = 4096 };

#endif
