/* Whitespace-separated text tables written by the build (numbers exact, Python repr). */
#ifndef RV_TABLE_FILE_H
#define RV_TABLE_FILE_H

#include "memory.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

/* The largest table file read (bytes, 64 MiB; rv6dof.table_file.MAX_TABLE_FILE_BYTES): the
   bundled ones are well under 1 MiB. */
#define RV_TABLE_FILE_LIMIT (64ULL * 1024 * 1024)

typedef struct {
    char *text;        /* whole file, NUL-terminated; '#' starts a comment to the end of line */
    unsigned long long content;   /* FNV-1a 64 of the file's bytes, as read */
    char *cursor;
    const rv_allocator *memory;
} table_file;

/* FNV-1a 64 of n bytes: what a table's content is known by (an FMU state names its tables
   by it, whatever file or folder holds them). */
unsigned long long rv_content_hash(const char *bytes, size_t n);

/* 0 and the file read whole (its content hash in file->content), or -1 with error (file missing: not_found set). Only a
   regular file of at most RV_TABLE_FILE_LIMIT bytes is read: a directory, FIFO or
   device is refused by its status, before it is opened (never blocks). */
int rv_table_file_open(table_file *file, const char *path, const rv_allocator *memory,
                       int *not_found, char *error, size_t size);
/* The next token (NUL-terminated in place), or NULL at the end. */
char *rv_table_file_token(table_file *file);
void rv_table_file_close(table_file *file);

RV_INTERNAL_END

#endif
