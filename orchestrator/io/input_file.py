"""The one rule for reading a user's input file: a regular file, within a size limit.

Scenarios, vehicles, result files, reference histories and every path a scenario names
go through here. A directory, FIFO or device is refused by its status before it is
opened (a FIFO never blocks, /dev/zero is never read), a file over the limit before a
byte is read, and a path in a loop of symbolic links is named as such; the checks are
rv6dof.table_file's, the rule the FMUs apply to their tables. Every refusal is an
InputError naming the file (exit 2).
"""

import errno
import os
from pathlib import Path

from rv6dof.table_file import TableFileError, file_problem, read_table_bytes

from ..errors import InputError

LINK_LOOP = "is in a loop of symbolic links"


def resolve_input(path) -> tuple[Path, str | None]:
    """(`path` absolute with its links resolved, None), or (`path` absolute, why not)
    when its links loop."""
    try:
        return Path(path).resolve(), None
    except RuntimeError:                 # Python < 3.13: "Symlink loop from ..."
        return Path(os.path.abspath(path)), LINK_LOOP
    except OSError as error:
        return Path(os.path.abspath(path)), _os_problem(Path(path), error)


def resolved_or_refused(path, what: str | Path | None = None) -> Path:
    """`path` resolved (resolve_input); InputError naming `what` (default: the path) if it cannot be."""
    resolved, problem = resolve_input(path)
    if problem is not None:
        raise InputError(what or path, [problem])
    return resolved


def input_file_problem(path, limit: int | None = None) -> str | None:
    """Why `path` is not a readable input file (missing, not a regular file, over `limit`
    bytes when given), or None."""
    try:
        info = os.stat(path)
    except OSError as error:
        return _os_problem(Path(path), error)
    return file_problem(info, limit if limit is not None else info.st_size)


def read_input_bytes(path, limit: int) -> bytes:
    """The whole file at `path`, at most `limit` bytes; InputError naming it otherwise."""
    problem = input_file_problem(path, limit)
    if problem is not None:
        raise InputError(path, [problem])
    try:
        return read_table_bytes(path, limit)
    except TableFileError as error:
        raise InputError(path, [str(error)]) from None
    except OSError as error:
        raise InputError(path, [_os_problem(Path(path), error)]) from None


def _os_problem(path: Path, error: OSError) -> str:
    if isinstance(error, FileNotFoundError):
        return f"file {path} not found"
    if error.errno == errno.ELOOP:
        return LINK_LOOP
    return f"cannot read: {error.strerror or error}"
