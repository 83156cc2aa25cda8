/* POSIX open/fdopen (the build is -std=c11); on glibc statx (2.28), as its stat and fstat
   became new symbols in 2.33 and the binary asks for glibc 2.29 at most */
#if defined(__linux__) && !defined(_GNU_SOURCE)
#define _GNU_SOURCE
#endif
#if !defined(_WIN32) && !defined(_POSIX_C_SOURCE)
#define _POSIX_C_SOURCE 200809L
#endif
#include "table_file.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#if !defined(_WIN32)
#include <fcntl.h>
#include <unistd.h>
#endif

#if defined(__GLIBC__) && defined(STATX_TYPE)
#define RV_USE_STATX 1
#endif

#if !defined(S_ISREG) && defined(S_IFMT) && defined(S_IFREG)
#define S_ISREG(m) (((m) & S_IFMT) == S_IFREG)
#endif
#if !defined(S_ISDIR) && defined(S_IFMT) && defined(S_IFDIR)
#define S_ISDIR(m) (((m) & S_IFMT) == S_IFDIR)
#endif

/* The type and size of path, or of the open fd when path is NULL: 0, or -1 (errno set). */
static int file_status(const char *path, int fd, unsigned *mode, unsigned long long *bytes)
{
#if defined(RV_USE_STATX)
    struct statx info;
    int status = path != NULL ? statx(AT_FDCWD, path, 0, STATX_TYPE | STATX_SIZE, &info)
                              : statx(fd, "", AT_EMPTY_PATH, STATX_TYPE | STATX_SIZE, &info);
    if (status != 0) return -1;
    *mode = info.stx_mode;
    *bytes = info.stx_size;
#else
    struct stat info;
    int status = path != NULL ? stat(path, &info) : fstat(fd, &info);
    if (status != 0) return -1;
    *mode = (unsigned)info.st_mode;
    *bytes = (unsigned long long)info.st_size;
#endif
    return 0;
}

/* Why a file of this type and size is not read (rv6dof.table_file.file_problem), or 0. */
static int file_problem(unsigned mode, unsigned long long bytes, char *error, size_t size)
{
    if (S_ISDIR(mode)) {
        snprintf(error, size, "is a directory, not a regular file");
        return 1;
    }
    if (!S_ISREG(mode)) {
        snprintf(error, size, "is not a regular file (a FIFO, device or socket)");
        return 1;
    }
    if (bytes > RV_TABLE_FILE_LIMIT) {
        snprintf(error, size, "is %llu bytes, more than the limit of %llu bytes (64 MiB)", bytes,
                 (unsigned long long)RV_TABLE_FILE_LIMIT);
        return 1;
    }
    return 0;
}

/* The file opened for reading, after its status was checked (before opening, so a FIFO
   never blocks; again on the open file, which the check then describes); NULL with error. */
static FILE *open_checked(const char *path, int *not_found, char *error, size_t size, size_t *length)
{
    unsigned mode = 0;
    unsigned long long bytes = 0;
    if (file_status(path, -1, &mode, &bytes) != 0) {
        *not_found = (errno == ENOENT);
        snprintf(error, size, "cannot open: %s", strerror(errno));
        return NULL;
    }
    if (file_problem(mode, bytes, error, size)) return NULL;
#if defined(_WIN32)
    FILE *stream = fopen(path, "rb");
    if (stream == NULL) {
        *not_found = (errno == ENOENT);
        snprintf(error, size, "cannot open: %s", strerror(errno));
        return NULL;
    }
#else
    int fd = open(path, O_RDONLY | O_NONBLOCK);
    if (fd < 0) {
        *not_found = (errno == ENOENT);
        snprintf(error, size, "cannot open: %s", strerror(errno));
        return NULL;
    }
    if (file_status(NULL, fd, &mode, &bytes) != 0 || file_problem(mode, bytes, error, size)) {
        if (error[0] == '\0') snprintf(error, size, "cannot read: %s", strerror(errno));
        close(fd);
        return NULL;
    }
    FILE *stream = fdopen(fd, "rb");
    if (stream == NULL) {
        snprintf(error, size, "cannot read: %s", strerror(errno));
        close(fd);
        return NULL;
    }
#endif
    *length = (size_t)bytes;
    return stream;
}

unsigned long long rv_content_hash(const char *bytes, size_t n)
{
    unsigned long long hash = 14695981039346656037ULL;
    for (size_t i = 0; i < n; i++) {
        hash ^= (unsigned char)bytes[i];
        hash *= 1099511628211ULL;
    }
    return hash;
}

int rv_table_file_open(table_file *file, const char *path, const rv_allocator *memory,
                       int *not_found, char *error, size_t size)
{
    file->text = NULL;
    file->cursor = NULL;
    file->content = 0;
    file->memory = memory;
    *not_found = 0;
    if (size > 0) error[0] = '\0';
    size_t length = 0;
    FILE *stream = open_checked(path, not_found, error, size, &length);
    if (stream == NULL) return -1;
    file->text = memory->allocate(length + 1, 1);
    if (file->text == NULL) {
        fclose(stream);
        snprintf(error, size, "out of memory reading %zu bytes", length);
        return -1;
    }
    size_t got = fread(file->text, 1, length, stream);
    int more = got == length && fgetc(stream) != EOF;   /* it grew since its status was read */
    fclose(stream);
    if (got != length || more) {
        rv_table_file_close(file);
        snprintf(error, size, "changed while being read (%zu of %zu bytes)", got, length);
        return -1;
    }
    file->text[length] = '\0';
    if (memchr(file->text, '\0', length) != NULL) {
        rv_table_file_close(file);
        snprintf(error, size, "binary file (NUL byte)");
        return -1;
    }
    file->content = rv_content_hash(file->text, length);
    file->cursor = file->text;
    return 0;
}

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

char *rv_table_file_token(table_file *file)
{
    char *c = file->cursor;
    if (c == NULL) return NULL;
    for (;;) {
        while (is_space(*c)) c++;
        if (*c != '#') break;
        while (*c != '\0' && *c != '\n') c++;
    }
    if (*c == '\0') { file->cursor = c; return NULL; }
    char *start = c;
    while (*c != '\0' && !is_space(*c) && *c != '#') c++;
    if (*c == '#') {                      /* comment right after the token: skip it too */
        *c++ = '\0';
        while (*c != '\0' && *c != '\n') c++;
    } else if (*c != '\0') {
        *c++ = '\0';
    }
    file->cursor = c;
    return start;
}

void rv_table_file_close(table_file *file)
{
    if (file->text != NULL) file->memory->release(file->text);
    file->text = NULL;
    file->cursor = NULL;
}
