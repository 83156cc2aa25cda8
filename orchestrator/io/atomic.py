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
    """Yield a partial path to write; rename it onto `path` on success, remove it on failure."""
    path = Path(path)
    partial = partial_path(path)
    try:
        yield partial
        os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise


def write_atomic(path, content: str | bytes) -> Path:
    """Write text or bytes to `path` by rename."""
    with atomic_file(path) as partial:
        if isinstance(content, bytes):
            partial.write_bytes(content)
        else:
            partial.write_text(content)
    return Path(path)


def replace_folder(staging: Path, path: Path) -> Path:
    """Move a complete staging folder onto `path`, replacing a previous folder there."""
    old = None
    if path.exists():
        old = partial_path(path, "old")
        os.replace(path, old)
    os.replace(staging, path)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return path
