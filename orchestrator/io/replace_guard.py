"""The one rule for what `--force` may replace and what a run may sweep: only what this tool made.

Every folder trajmatch writes (a run's output folder, its staging folder, a streaming
run's folder) carries the MARKER file. Its first line is MARKER_HEADER; the lines after
it list, relative to the folder, every file and folder the run put there. A folder
counts as trajmatch's only when its marker has that header (a file that merely has the
name, e.g. a user's or another tool's run.json, does not count), and `--force`
replaces it only when everything in it, at any depth, is listed (or is the staging
partial of a listed file, .NAME.partial-PID): a user's notes, a clone (.git) or any
other file put there later keeps the folder. A folder holding the current directory,
one of the run's input files, the home folder or a filesystem root is never replaced,
marker or not. Anything else is refused with the reason, before any work starts.

The same marker decides what a run sweeps: a killed run's staging folders beside its
output (.NAME.partial-PID, .NAME.old-PID, their process gone) are removed only when they
are folders carrying the marker; a user's .bashrc.old-2024 or .photos.old-2019/ is never touched.
"""

import os
import shutil
from collections.abc import Iterable
from pathlib import Path

from ..errors import InputError, shown
from .atomic import write_atomic
from .input_file import resolve_input

MARKER = ".trajmatch-output"
"""The file that marks a folder as a trajmatch run's output (what --force may replace)."""
MARKER_HEADER = "made by trajmatch: --force may replace this folder when it holds only these entries:"
"""The marker's first line; a marker without it is not trajmatch's."""
MAX_MARKER_BYTES = 1_000_000
"""A marker larger than this is not trajmatch's (its listing is a few lines)."""
MAX_WALKED_ENTRIES = 100_000
"""A folder with more entries than this is not replaced (trajmatch writes a few dozen)."""


def write_marker(folder, entries: Iterable[str] = ()) -> Path:
    """Write `folder`'s marker listing `entries` (relative paths, '/'-separated), by rename."""
    names = sorted({str(e) for e in entries} - {MARKER})
    return write_atomic(Path(folder) / MARKER, "\n".join([MARKER_HEADER, *names]) + "\n")


def marked_entries(folder) -> set[str] | None:
    """The entries `folder`'s marker lists, or None when it has no trajmatch marker."""
    path = Path(folder) / MARKER
    try:
        if path.is_symlink() or not path.is_file() or path.stat().st_size > MAX_MARKER_BYTES:
            return None
        lines = path.read_text(encoding="utf-8").split("\n")
    except (OSError, UnicodeDecodeError):
        return None
    if not lines or lines[0] != MARKER_HEADER:
        return None
    return {line for line in lines[1:] if line}


def is_marked(folder) -> bool:
    """True if `folder` carries a trajmatch marker (whatever else it holds)."""
    return marked_entries(folder) is not None


def tree_entries(folder: Path) -> list[str]:
    """Every file, folder and link under `folder`, relative, '/'-separated (links not
    followed), at most MAX_WALKED_ENTRIES + 1 of them."""
    found: list[str] = []
    for top, dirs, files in os.walk(folder, followlinks=False):
        relative = Path(top).relative_to(folder)
        for name in dirs + files:
            found.append((relative / name).as_posix())
            if len(found) > MAX_WALKED_ENTRIES:
                return found
    return found


def _listed(entry: str, listed: set[str]) -> bool:
    """An entry the marker lists, the marker itself, or a listed file's staging partial."""
    if entry in listed or entry == MARKER:
        return True
    head, _, name = entry.rpartition("/")
    if name.startswith(".") and ".partial-" in name:
        original = name[1:].rpartition(".partial-")[0]
        return (f"{head}/{original}" if head else original) in listed
    return False


def _holds(folder: Path, path: Path) -> bool:
    """True if `path` is `folder` or lies inside it (both resolved)."""
    return path == folder or folder in path.parents


def _resolved(path) -> Path:
    """`path` made absolute, links resolved as far as they go (a loop is left as it is)."""
    return resolve_input(path)[0]


def why_not_replaceable(folder, inputs: Iterable = ()) -> str | None:
    """Why --force must not replace the existing folder `folder`, or None if it may.

    inputs: the run's input files (a folder holding one is never replaced).
    """
    folder = _resolved(folder)
    if folder == Path(folder.anchor) or folder == _resolved(Path.home()):
        return "is a filesystem root or the home folder; --force never replaces it"
    if _holds(folder, _resolved(Path.cwd())):
        return "holds the current directory; --force never replaces it"
    for item in inputs:
        if _holds(folder, _resolved(item)):
            return f"holds this run's input {item}; --force never replaces it"
    try:
        entries = tree_entries(folder)
    except (FileNotFoundError, NotADirectoryError):
        return None                      # gone meanwhile (another run's replace): nothing to lose
    if not entries:
        return None
    repositories = [e for e in entries if e == ".git" or e.endswith("/.git")]
    if repositories:
        return f"holds a repository ({repositories[0]}); --force never replaces it"
    listed = marked_entries(folder)
    if listed is None:
        return (f"was not made by trajmatch (no {MARKER} in it); --force replaces only "
                f"trajmatch's own output folders: remove it yourself or choose another -o")
    if len(entries) > MAX_WALKED_ENTRIES:
        return f"holds more than {MAX_WALKED_ENTRIES:,} entries; trajmatch did not write them all"
    foreign = [e for e in entries if not _listed(e, listed)]
    if foreign:
        more = f" and {len(foreign) - 1} more" if len(foreign) > 1 else ""
        return (f"holds {shown(foreign[0])}{more}, which trajmatch did not write there; --force "
                "replaces only what trajmatch wrote: move it out, remove the folder yourself or choose another -o")
    return None


def check_replaceable(folder, inputs: Iterable = ()) -> None:
    """InputError naming `folder` if --force must not replace it (see why_not_replaceable)."""
    reason = why_not_replaceable(folder, inputs)
    if reason is not None:
        raise InputError(_resolved(folder), [reason])


STAGING_KINDS = ("partial", "old")
"""The staging folders a run leaves beside OUTDIR: .NAME.partial-PID (being written) and
.NAME.old-PID (the replaced folder, being removed)."""


def remove_stale_staging(folder) -> list[Path]:
    """Remove the staging folders in `folder` that a killed trajmatch run left (the name
    .NAME.partial-PID or .NAME.old-PID, a trajmatch marker inside, the process gone);
    the removed paths. Files and unmarked folders are never touched."""
    removed = []
    for entry in Path(folder).glob(".*.*-*"):
        kind, _, pid = entry.name.rpartition(".")[2].partition("-")
        if kind not in STAGING_KINDS or not pid.isdigit() or _alive(int(pid)):
            continue
        if entry.is_symlink() or not entry.is_dir() or not is_marked(entry):
            continue
        shutil.rmtree(entry, ignore_errors=True)
        removed.append(entry)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):     # another user's live process; no such pid
        return True
    return True
