"""Atomic writes: a file or a folder appears whole under its name, or not at all.

Everything is first written beside its destination under a hidden partial
name (".NAME.partial-PID") and renamed into place once complete, so a reader
sees the old version or the new one, never half of one.
"""

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def partial_path(path: Path, kind: str = "partial") -> Path:
    """The hidden sibling a write stages in: .NAME.<kind>-PID."""
    path = Path(path)
    return path.with_name(f".{path.name}.{kind}-{os.getpid()}")


@contextmanager
def atomic_file(path) -> Iterator[Path]:
    """Yield a partial path to write; rename it onto `path` on success, remove it on failure
(an OSError then names `path`)."""
    path = Path(path)
    partial = partial_path(path)
    try:
        yield partial
        os.replace(partial, path)
    except BaseException as error:
        partial.unlink(missing_ok=True)
        if isinstance(error, OSError) and error.errno is not None and error.filename in (None, str(partial)):
            error.filename = str(path)   # a failed write() names no file: name the one being written
        raise


def write_atomic(path, content: str | bytes) -> Path:
    """Write text or bytes to `path` by rename."""
    with atomic_file(path) as partial:
        if isinstance(content, bytes):
            partial.write_bytes(content)
        else:
            partial.write_text(content)
    return Path(path)


def replace_folder(staging: Path, path: Path, replace: bool = True) -> Path:
    """Move a complete staging folder onto `path`, replacing a previous folder there
    (only when `replace`; else FileExistsError if one appeared meanwhile).

    OSError if another process put a folder there meanwhile; `path` then holds that
    folder, whole, and `staging` is untouched.
    """
    if not replace:
        if path.exists():
            raise FileExistsError(17, "File exists", str(path))
        os.rename(staging, path)  # fails (ENOTEMPTY) if a full folder appeared since
        return path
    old = None
    if path.exists():
        old = partial_path(path, "old")
        os.replace(path, old)
    try:
        os.replace(staging, path)
    except OSError:
        if old is not None:
            try:
                os.replace(old, path)          # put the previous folder back ...
            except OSError:
                shutil.rmtree(old, ignore_errors=True)   # ... unless a newer one took its place
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return path
