"""Reading a file: a regular file only, of at most a limit (64 MiB for the FMUs' tables).

A directory, FIFO or device is refused by its status before it is opened (a
FIFO never blocks, /dev/zero is never read), and a file over the limit before a
byte is read. fmu_src/native/table_file.c applies the same rule to the tables, in the same
words; the orchestrator reads every input file through it too (orchestrator.io.input_file).
"""

import os
import stat
from pathlib import Path

MAX_TABLE_FILE_BYTES = 64 * 1024 * 1024
"""The largest table file read (bytes): the bundled ones are well under 1 MiB."""


class TableFileError(ValueError):
    """The path names no regular file within the size limit; the message says why."""


def file_problem(info: os.stat_result, limit: int = MAX_TABLE_FILE_BYTES) -> str | None:
    """Why a file of this status is not read (limit: the most bytes), or None."""
    if stat.S_ISDIR(info.st_mode):
        return "is a directory, not a regular file"
    if not stat.S_ISREG(info.st_mode):
        return "is not a regular file (a FIFO, device or socket)"
    if info.st_size > limit:
        whole_mib = f" ({limit >> 20} MiB)" if limit % (1 << 20) == 0 else ""
        return f"is {info.st_size} bytes, more than the limit of {limit} bytes{whole_mib}"
    return None


def read_table_bytes(path, limit: int = MAX_TABLE_FILE_BYTES) -> bytes:
    """The whole file; FileNotFoundError (an OSError) if it is missing, TableFileError
    if it is not a regular file within `limit` bytes or changes while being read."""
    path = Path(path)
    problem = file_problem(os.stat(path), limit)
    if problem:
        raise TableFileError(problem)
    descriptor = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    try:
        info = os.fstat(descriptor)  # the file opened, should it have been replaced meanwhile
        problem = file_problem(info, limit)
        if problem:
            raise TableFileError(problem)
        chunks, left = [], info.st_size + 1   # one byte more: a file that grew is refused
        while left > 0:
            chunk = os.read(descriptor, left)
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    finally:
        os.close(descriptor)
    data = b"".join(chunks)
    if len(data) != info.st_size:
        raise TableFileError(f"changed while being read ({min(len(data), info.st_size)} of {info.st_size} bytes)")
    return data
