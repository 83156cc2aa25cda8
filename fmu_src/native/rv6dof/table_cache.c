/* The process-wide cache of parsed tables (table_cache.h).

   The one piece of state shared by instances: a list of entries guarded by a
   spin lock (C11 atomic_flag: no thread library needed on any platform). The
   lock is held only to look up, count and link entries, never while a file is
   read or parsed: two instances that miss at once both parse, and the second
   to link finds the first's entry and frees its own copy. The tables are
   allocated with the C library's calloc/free, not the host's callbacks: an
   entry outlives the instance that parsed it. The last release frees it, so
   nothing is left when the last instance is freed (or the library unloaded). */
#if defined(__linux__)
#define _GNU_SOURCE   /* statx: glibc 2.28 (stat itself is a GLIBC_2.33 symbol) */
#elif defined(__APPLE__)
#define _DARWIN_C_SOURCE   /* st_mtimespec, st_ctimespec */
#else
#define _POSIX_C_SOURCE 200809L
#endif
#include "table_cache.h"

#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#if defined(__linux__)
#include <fcntl.h>
#endif

#if defined(_WIN32)
#include <windows.h>
#define CACHE_YIELD() SwitchToThread()
#else
#include <sched.h>
#define CACHE_YIELD() sched_yield()
#endif

enum { KIND_ATMOSPHERE, KIND_AERO };

typedef struct cache_entry {
    struct cache_entry *next;
    int kind;
    char *path;
    size_t size;
    unsigned long long identity;
    size_t users;
    AtmosphereTable atmosphere;   /* the one of `kind` is loaded */
    AeroTable aero;
} cache_entry;

static atomic_flag cache_lock = ATOMIC_FLAG_INIT;
static cache_entry *cache_head = NULL;   /* guarded by cache_lock */

static void *cache_allocate(size_t count, size_t size) { return calloc(count, size); }
static void cache_release(void *pointer) { free(pointer); }
static const rv_allocator CACHE_MEMORY = {cache_allocate, cache_release};

static void lock_cache(void)
{
    while (atomic_flag_test_and_set_explicit(&cache_lock, memory_order_acquire)) CACHE_YIELD();
}

static void unlock_cache(void) { atomic_flag_clear_explicit(&cache_lock, memory_order_release); }

int rv_table_identity(const char *path, size_t *size, unsigned long long *identity)
{
    *size = 0;
    *identity = 0;
    if (path == NULL) return -1;
#if defined(__linux__)
    struct statx s;
    if (statx(AT_FDCWD, path, 0, STATX_BASIC_STATS, &s) != 0) return -1;
    const unsigned long long fields[8] = {
        s.stx_dev_major, s.stx_dev_minor, s.stx_ino, s.stx_size,
        (unsigned long long)s.stx_mtime.tv_sec, s.stx_mtime.tv_nsec,
        (unsigned long long)s.stx_ctime.tv_sec, s.stx_ctime.tv_nsec};
    size_t bytes = (size_t)s.stx_size;
#else
    struct stat s;
    if (stat(path, &s) != 0) return -1;
#if defined(__APPLE__)
    long long mtime_ns = s.st_mtimespec.tv_nsec, ctime_ns = s.st_ctimespec.tv_nsec;
#elif defined(_WIN32)
    long long mtime_ns = 0, ctime_ns = 0;
#else
    long long mtime_ns = s.st_mtim.tv_nsec, ctime_ns = s.st_ctim.tv_nsec;
#endif
    const unsigned long long fields[8] = {
        (unsigned long long)s.st_dev, 0, (unsigned long long)s.st_ino, (unsigned long long)s.st_size,
        (unsigned long long)s.st_mtime, (unsigned long long)mtime_ns,
        (unsigned long long)s.st_ctime, (unsigned long long)ctime_ns};
    size_t bytes = (size_t)s.st_size;
#endif
    unsigned long long hash = 14695981039346656037ULL;   /* FNV-1a over the fields' bytes */
    const unsigned char *byte = (const unsigned char *)fields;
    for (size_t i = 0; i < sizeof fields; i++) {
        hash ^= byte[i];
        hash *= 1099511628211ULL;
    }
    *size = bytes;
    *identity = hash;
    return 0;
}

/* The entry for (kind, path, size, identity) with one more user, or NULL; under the lock. */
static cache_entry *take_entry(int kind, const char *path, size_t size, unsigned long long identity)
{
    for (cache_entry *e = cache_head; e != NULL; e = e->next) {
        if (e->kind == kind && e->size == size && e->identity == identity && strcmp(e->path, path) == 0) {
            e->users++;
            return e;
        }
    }
    return NULL;
}

static void free_entry(cache_entry *e)
{
    if (e->kind == KIND_ATMOSPHERE) rv_free_atmosphere_table(&e->atmosphere, &CACHE_MEMORY);
    else rv_free_aero_database(&e->aero, &CACHE_MEMORY);
    free(e->path);
    free(e);
}

static void share(const cache_entry *e, void *table)
{
    if (e->kind == KIND_ATMOSPHERE) memcpy(table, &e->atmosphere, sizeof e->atmosphere);
    else memcpy(table, &e->aero, sizeof e->aero);
}

static int acquire(int kind, const char *path, size_t size, unsigned long long identity, void *table,
                   int *not_found, char *error, size_t error_size)
{
    *not_found = 0;
    lock_cache();
    cache_entry *found = take_entry(kind, path, size, identity);
    unlock_cache();
    if (found != NULL) {
        share(found, table);   /* a user keeps it alive and its tables never change */
        return 0;
    }
    size_t length = strlen(path);
    cache_entry *fresh = calloc(1, sizeof *fresh);
    char *copy = malloc(length + 1);
    if (fresh == NULL || copy == NULL) {
        free(fresh);
        free(copy);
        snprintf(error, error_size, "out of memory for the table cache");
        return -1;
    }
    memcpy(copy, path, length + 1);
    fresh->kind = kind;   /* calloc: next NULL, tables zeroed */
    fresh->path = copy;
    fresh->size = size;
    fresh->identity = identity;
    fresh->users = 1;
    int failed = kind == KIND_ATMOSPHERE
        ? rv_load_atmosphere_table(path, &CACHE_MEMORY, &fresh->atmosphere, not_found, error, error_size)
        : rv_load_aero_database(path, &CACHE_MEMORY, &fresh->aero, not_found, error, error_size);
    if (failed) {
        free(copy);
        free(fresh);
        return -1;
    }
    lock_cache();
    found = take_entry(kind, path, size, identity);   /* another instance parsed it meanwhile? */
    if (found == NULL) {
        fresh->next = cache_head;
        cache_head = fresh;
        found = fresh;
    }
    unlock_cache();
    if (found != fresh) free_entry(fresh);
    share(found, table);
    return 0;
}

/* One user less of the entry whose arrays `data` points to; the entry if it has none left. */
static cache_entry *give_back(int kind, const void *data)
{
    cache_entry *unlinked = NULL;
    lock_cache();
    for (cache_entry **link = &cache_head; *link != NULL; link = &(*link)->next) {
        cache_entry *e = *link;
        const void *held = e->kind == KIND_ATMOSPHERE ? (const void *)e->atmosphere.at_coef
                                                      : (const void *)e->aero.nodes;
        if (e->kind == kind && held == data) {
            if (--e->users == 0) {
                *link = e->next;
                unlinked = e;
            }
            break;
        }
    }
    unlock_cache();
    return unlinked;
}

int rv_table_cache_atmosphere(const char *path, size_t size, unsigned long long identity,
                                  AtmosphereTable *table, int *not_found, char *error, size_t error_size)
{
    return acquire(KIND_ATMOSPHERE, path, size, identity, table, not_found, error, error_size);
}

int rv_table_cache_aero(const char *path, size_t size, unsigned long long identity,
                            AeroTable *table, int *not_found, char *error, size_t error_size)
{
    return acquire(KIND_AERO, path, size, identity, table, not_found, error, error_size);
}

void rv_table_cache_release_atmosphere(AtmosphereTable *table)
{
    cache_entry *e = table->at_coef != NULL ? give_back(KIND_ATMOSPHERE, table->at_coef) : NULL;
    if (e != NULL) free_entry(e);
    memset(table, 0, sizeof *table);
}

void rv_table_cache_release_aero(AeroTable *table)
{
    cache_entry *e = table->nodes != NULL ? give_back(KIND_AERO, table->nodes) : NULL;
    if (e != NULL) free_entry(e);
    memset(table, 0, sizeof *table);
}

size_t rv_table_cache_entries(void)
{
    size_t n = 0;
    lock_cache();
    for (const cache_entry *e = cache_head; e != NULL; e = e->next) n++;
    unlock_cache();
    return n;
}
