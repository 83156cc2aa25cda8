/* Tables parsed once per process: instances of the FMU share the parsed, immutable
   atmosphere and aero tables of a file (docs/native_fmu.md, "Tables loaded once").

   A file is known by its path and its identity (device, inode, size, modification
   and status-change times, from stat): the same path with the same identity is
   the same table, with no read. Entries are reference-counted: acquired at
   initialisation, released when an instance loads another file or is freed; the
   last release frees the table. The cache is the one process-wide state of the
   FMU, guarded by a lock; what it holds is never written after it is parsed. */
#ifndef RV_TABLE_CACHE_H
#define RV_TABLE_CACHE_H

#include <stddef.h>

#include "aero_database.h"
#include "atmosphere.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

/* The file's size and a hash of its identity; 0, or -1 if it cannot be stat'ed. */
int rv_table_identity(const char *path, size_t *size, unsigned long long *identity);

/* Share the table of path (parsed now if no instance holds it): *table becomes a view of
   the shared arrays. 0, or -1 with error and not_found as load_atmosphere_table. */
int rv_table_cache_atmosphere(const char *path, size_t size, unsigned long long identity,
                                  AtmosphereTable *table, int *not_found, char *error, size_t error_size);
int rv_table_cache_aero(const char *path, size_t size, unsigned long long identity,
                            AeroTable *table, int *not_found, char *error, size_t error_size);

/* Give back a view acquired above (a zeroed table is ignored); *table is zeroed. */
void rv_table_cache_release_atmosphere(AtmosphereTable *table);
void rv_table_cache_release_aero(AeroTable *table);

/* Tables the cache holds now (for tests). */
size_t rv_table_cache_entries(void);

RV_INTERNAL_END

#endif
