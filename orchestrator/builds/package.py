"""What every build shares: the error, the result, the one content hash, and finishing an FMU.

A build's content hash is over its inputs (each file's project path and bytes)
and a prefix naming what else makes it (its name, the tools' versions, the
flags); an FMU stores it in resources/build_info.json, the stepping library
compiles it in. `compile_binaries` compiles a staged FMU's sources/ for every
platform whose compiler is installed (orchestrator.builds.toolchains) into
binaries/<platform>/<modelIdentifier><suffix>; `finish` zips a stage, validates
it with fmpy and installs it atomically.
"""

import hashlib
import json
import zipfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..io.atomic import write_atomic
from ..paths import PROJECT_ROOT
from .toolchains import BuildError, Target, available, compile_all, missing_text

BUILD_INFO = "resources/build_info.json"


@dataclass(frozen=True)
class BuildResult:
    path: Path
    source_hash: str
    rebuilt: bool
    platforms: tuple[str, ...] = ()
    """The binaries/ folders a native FMU holds (none for the others)."""
    missing: str = ""
    """The platforms left out for want of a compiler, and how to get it ('' when none)."""

    def summary(self) -> str:
        """`RV6DOF_native.fmu: binaries for linux64, win64, darwin64` (and what is missing)."""
        text = f"{self.path.name}: binaries for {', '.join(self.platforms) or 'no platform'}"
        return f"{text}; {self.missing}" if self.missing else text


def _hash_name(path: Path) -> str:
    """A hashed input's name: its path in the project (or its file name outside it)."""
    path = Path(path).resolve()
    return path.relative_to(PROJECT_ROOT).as_posix() if path.is_relative_to(PROJECT_ROOT) else path.name


def content_hash(prefix: str, files: Iterable[Path]) -> str:
    """sha256 over `prefix` and each file's name and bytes: the one content hash of every build."""
    digest = hashlib.sha256(prefix.encode())
    for path in files:
        digest.update(_hash_name(path).encode())
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()


def stored_hash(fmu: Path) -> str | None:
    """The source hash recorded in an FMU, or None if it has none or is unreadable."""
    return build_info(fmu).get("source_hash")


def build_info(fmu: Path) -> dict:
    """An FMU's resources/build_info.json ({} when it has none or is unreadable)."""
    try:
        with zipfile.ZipFile(fmu) as archive:
            info = json.loads(archive.read(BUILD_INFO))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return {}
    return info if isinstance(info, dict) else {}


def fmu_sha256(fmu: Path) -> str:
    return hashlib.sha256(Path(fmu).read_bytes()).hexdigest()


def up_to_date(dest: Path, wanted: str, force: bool) -> BuildResult | None:
    """The result for `dest` when it is already built from `wanted` (and not forced), else None."""
    if force or not dest.is_file():
        return None
    info = build_info(dest)
    if info.get("source_hash") != wanted:
        return None
    return BuildResult(dest, wanted, False, tuple(info.get("platforms", ())), str(info.get("missing", "")))


def compile_binaries(stage: Path, identifier: str, targets: Sequence[Target],
                     folder: Callable[[Target], str]) -> tuple[tuple[str, ...], str]:
    """Compile stage/sources for every installed target into stage/binaries/<folder(target)>/.

    Returns (the platform folders built, the text naming those left out). The
    host's own target must be among those built: the FMU is tested here.
    """
    found, missing = available(targets)
    if not found:
        raise BuildError("no C compiler found for any platform: " + missing_text(missing, folder))
    jobs = []
    for target, command in found.items():
        binaries = stage / "binaries" / folder(target)
        binaries.mkdir(parents=True)
        jobs.append((target, command, stage / "sources", binaries / f"{identifier}{target.suffix}"))
    compile_all(jobs)
    return tuple(folder(t) for t in found), missing_text(missing, folder)


def platforms_of(fmu: Path) -> tuple[str, ...]:
    """The binaries/ folders an FMU holds, in archive order."""
    with zipfile.ZipFile(fmu) as archive:
        names = [n.split("/")[1] for n in archive.namelist() if n.startswith("binaries/") and n.count("/") >= 2]
    return tuple(dict.fromkeys(names))


def zip_stage(stage: Path, output: Path) -> None:
    with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(stage.rglob("*")):
            if path.is_file():
                archive.write(path, path.relative_to(stage).as_posix())


def install(finished: Path, dest: Path) -> None:
    """Validate a finished FMU with fmpy and write it to dest atomically; BuildError if invalid."""
    problems = validate(finished)
    if problems:
        raise BuildError("fmpy validate: " + "; ".join(problems))
    dest.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(dest, finished.read_bytes())


def finish(stage: Path, finished: Path, dest: Path) -> None:
    """Zip the stage, validate the FMU with fmpy and write it to dest atomically."""
    zip_stage(stage, finished)
    install(finished, dest)


def validate(fmu: Path) -> list[str]:
    """fmpy's validation problems for the FMU (empty when none)."""
    from fmpy.validation import validate_fmu

    return list(validate_fmu(str(fmu)))
