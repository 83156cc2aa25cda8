"""The C compilers that build the native FMUs' binaries for each platform, from this Linux machine.

One Target per platform the FMUs ship: its FMI 2 name (binaries/linux64, win64,
darwin64; None where FMI 2 has no name, as for arm64) and its FMI 3 name
(binaries/x86_64-linux, ...), the compiler command and the library suffix.

- x86_64-linux: the system compiler (`CC`, default gcc);
- aarch64-linux: Debian's gcc-aarch64-linux-gnu;
- x86_64-windows: Debian's gcc-mingw-w64-x86-64 (MinGW-w64, links msvcrt and
  KERNEL32 only; -static-libgcc so no libgcc DLL is needed);
- x86_64-darwin, aarch64-darwin: PyPI's ziglang (`python -m ziglang cc -target
  x86_64-macos.11.0`), whose clang carries the macOS SDK's headers and link stubs;
  an optional extra (MACOS_EXTRA, docs/install.md): without it these are skipped.

Every compiler gets -ffp-contract=off -fno-fast-math: no fused multiply-add, so
each platform does the Python core's arithmetic operation for operation (aarch64
and clang contract by default). A target's command can be replaced with an
environment variable (`TRAJMATCH_CC_X86_64_WINDOWS="x86_64-w64-mingw32-gcc"`);
a target whose compiler is not installed is skipped, and the build says so.
"""

import functools
import os
import shlex
import shutil
import subprocess
import sys
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from importlib import metadata
from importlib.util import find_spec
from pathlib import Path

COMMON_FLAGS = ("-std=c11", "-O2", "-ffp-contract=off", "-fno-fast-math", "-Wall", "-Wextra", "-Werror")
"""No FMA contraction and no fast math: the C arithmetic is the Python core's, operation for operation."""
ELF_FLAGS = ("-fPIC", "-fvisibility=hidden")
"""Only the FMI functions (declared with visibility default by the FMI headers) are exported."""
LTO_FLAGS = ("-flto",)
"""GCC's link-time optimisation: calls between the source files are inlined (the example's
trajectory 6 % faster, 1.05 against 1.12 ms), the arithmetic unchanged (no contraction, no
fast math). Not for the macOS targets: zig links Mach-O without it ("LTO requires using LLD")."""
MACOS_DEPLOYMENT = ".11.0"
"""The oldest macOS the dylibs load on (11, Big Sur: the first with arm64); zig's default is its newest SDK's."""


MACOS_EXTRA = "pip install 'trajmatch[macos]'"
"""How to get ziglang, the macOS targets' compiler (411 MB, so not a dependency of running)."""


class BuildError(RuntimeError):
    """An FMU or the stepping library could not be built (a compiler missing or failing, an
    input missing), or failed validation."""


@dataclass(frozen=True)
class Target:
    """One platform: FMI 2 and FMI 3 names, how to compile for it, how to install its compiler."""

    fmi3: str
    fmi2: str | None
    suffix: str
    flags: tuple[str, ...]
    install: str

    @property
    def variable(self) -> str:
        """The environment variable that replaces this target's compiler command."""
        return "TRAJMATCH_CC_" + self.fmi3.upper().replace("-", "_")

    def command(self) -> list[str] | None:
        """The compiler command (argv prefix), or None when it is not installed."""
        override = os.environ.get(self.variable)
        if override is not None:
            words = shlex.split(override)
        elif self.fmi3 == "x86_64-linux":
            words = [os.environ.get("CC", "gcc")]
        elif self.fmi3 == "aarch64-linux":
            words = ["aarch64-linux-gnu-gcc"]
        elif self.fmi3 == "x86_64-windows":
            words = ["x86_64-w64-mingw32-gcc"]
        else:
            if find_spec("ziglang") is None:
                return None
            words = [sys.executable, "-m", "ziglang", "cc", "-target",
                     self.fmi3.replace("darwin", "macos") + MACOS_DEPLOYMENT]
        return words if words and shutil.which(words[0]) else None


TARGETS = (
    Target("x86_64-linux", "linux64", ".so", ELF_FLAGS + LTO_FLAGS, "apt-get install gcc (or set CC)"),
    Target("x86_64-windows", "win64", ".dll", ("-s", "-static-libgcc", *LTO_FLAGS),
           "apt-get install gcc-mingw-w64-x86-64"),
    Target("x86_64-darwin", "darwin64", ".dylib", ELF_FLAGS, MACOS_EXTRA),
    Target("aarch64-linux", None, ".so", ELF_FLAGS + LTO_FLAGS, "apt-get install gcc-aarch64-linux-gnu"),
    Target("aarch64-darwin", None, ".dylib", ELF_FLAGS, MACOS_EXTRA),
)
TARGET_BY_NAME = {target.fmi3: target for target in TARGETS}
HOST_TARGET = TARGET_BY_NAME["x86_64-linux"]


def host_compiler() -> list[str]:
    """The host's C compiler command (CC, default gcc, or $TRAJMATCH_CC_X86_64_LINUX): the one
    lookup for the linux64 binaries, the stepping library and the tests' programs."""
    command = HOST_TARGET.command()
    if command is None:
        raise BuildError(f"C compiler {os.environ.get('CC', 'gcc')!r} not found (set CC, or apt-get install -y gcc)")
    return command


def fmi_header_dir() -> Path:
    """The FMI 2.0 and 3.0 headers shipped with fmpy, which every native source includes."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def fmi2_targets() -> tuple[Target, ...]:
    return tuple(t for t in TARGETS if t.fmi2 is not None)


def version(command: Sequence[str]) -> str:
    """The compiler's first line of `--version` (for the build's content hash)."""
    if "ziglang" in command:   # the wheel's version is its zig's (and SDK's); no interpreter to start
        return f"zig {metadata.version('ziglang')}"
    done = subprocess.run([*command, "--version"], capture_output=True, text=True, timeout=120)
    return (done.stdout.splitlines() or ["unknown"])[0]


@functools.cache
def _cached_version(command: tuple[str, ...]) -> str:
    return version(command)


def toolchain_signature(targets: Sequence[Target]) -> str:
    """The compilers' versions and the platforms without one: a new or missing compiler rebuilds."""
    found, missing = available(targets)
    lines = [f"{t.fmi3}: {_cached_version(tuple(command))} {' '.join(command[1:])}" for t, command in found.items()]
    return "\n".join(lines + [f"{t.fmi3}: missing" for t in missing]) + "\n"


def compile_target(target: Target, command: Sequence[str], sources: Path, output: Path) -> None:
    """Compile every .c in `sources` into the shared library `output` for `target` (libc and libm only)."""
    files = sorted(str(p) for p in Path(sources).glob("*.c"))
    name = [f"-Wl,-install_name,@rpath/{output.name}"] if target.suffix == ".dylib" else []
    argv = [*command, *COMMON_FLAGS, *target.flags, "-shared", "-I", str(sources), *files,
            "-o", str(output), "-lm", *name]
    env = dict(os.environ, ZIG_GLOBAL_CACHE_DIR=os.environ.get(
        "ZIG_GLOBAL_CACHE_DIR", str(Path.home() / ".cache" / "zig")))
    done = subprocess.run(argv, capture_output=True, text=True, timeout=600, env=env)
    if done.returncode != 0:
        raise BuildError(f"{target.fmi3}: {' '.join(argv)}:\n{done.stderr[-4000:]}")


def available(targets: Sequence[Target]) -> tuple[dict[Target, list[str]], list[Target]]:
    """({target: compiler command} for those installed, [targets whose compiler is missing])."""
    found, missing = {}, []
    for target in targets:
        command = target.command()
        if command is None:
            missing.append(target)
        else:
            found[target] = command
    return found, missing


def compile_all(jobs: Sequence[tuple[Target, list[str], Path, Path]], workers: int = 2) -> None:
    """Run the compilations (target, command, sources, output) two at a time; the first error raises."""
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for future in [pool.submit(compile_target, *job) for job in jobs]:
            future.result()


def missing_text(missing: Sequence[Target], platform_name) -> str:
    """'no darwin64 (pip install 'trajmatch[macos]', ...)'-style text for the targets left out."""
    return "; ".join(f"no {platform_name(t)} ({t.install}, or set {t.variable})" for t in missing)
