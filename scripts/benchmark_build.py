"""Time the native FMUs' builds: each platform's compilation of the vehicle's sources, and each
whole FMU built from scratch into a scratch folder (build/ is left alone).

    .venv/bin/python scripts/benchmark_build.py [--cold-zig]

--cold-zig gives zig an empty cache (as on a fresh machine: its first run builds its
macOS libc stubs). Prints one line per platform and per FMU, in seconds.
"""

import argparse
import os
import sys
import tempfile
import time
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from orchestrator.builds.products import (  # noqa: E402
    NATIVE3_VEHICLE,
    NATIVE_THRUST_LAW,  # noqa: E402
    NATIVE_VEHICLE,  # noqa: E402
    ensure,
)
from orchestrator.builds.toolchains import TARGETS, available, compile_target  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cold-zig", action="store_true", help="an empty zig cache")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="trajmatch_build_bench_") as work:
        folder = Path(work)
        if args.cold_zig:
            os.environ["ZIG_GLOBAL_CACHE_DIR"] = str(folder / "zig-cache")
        start = time.perf_counter()
        fmus = [ensure(NATIVE_VEHICLE, folder / "RV6DOF_native.fmu", force=True),
                ensure(NATIVE3_VEHICLE, folder / "RV6DOF_native3.fmu", force=True),
                ensure(NATIVE_THRUST_LAW, folder / "ThrustLaw_native.fmu", force=True)]
        total = time.perf_counter() - start
        sources = folder / "sources"
        sources.mkdir()
        with zipfile.ZipFile(fmus[1].path) as archive:
            for name in archive.namelist():
                if name.startswith("sources/") and name.endswith((".c", ".h")):
                    (sources / Path(name).name).write_bytes(archive.read(name))
        found, missing = available(TARGETS)
        for target, command in found.items():
            begin = time.perf_counter()
            compile_target(target, command, sources, folder / f"probe{target.suffix}")
            print(f"{target.fmi3:16s} vehicle (FMI 3 sources): {time.perf_counter() - begin:5.1f} s")
        for target in missing:
            print(f"{target.fmi3:16s} no compiler ({target.install})")
    for result in fmus:
        print(result.summary())
    print(f"the three native FMUs from scratch, two compilations at a time: {total:.1f} s")


if __name__ == "__main__":
    main()
