"""The stated limits on sizes a user chooses: one place, checked before any computation.

Each bounds time or memory that a value could make unbounded (a step of
1e-9 s, a 100000 x 100000 grid, a billion samples). A value outside its limit
is bad input (exit 2) naming the option or key; docs/cli.md, "Limits", lists
them. The FMU's own parameter limits are in fmu_src/rv6dof/interface.py.
"""

import math
import os
from collections.abc import Callable, Mapping
from numbers import Integral
from typing import Any

MIN_STEP_S = 1.0e-6
"""Shortest experiment.step_s (s): the FMU's shortest max_step."""
MAX_COMMUNICATION_STEPS = 200_000
"""Most communication steps of one flight, experiment.max_time_s / experiment.step_s
(each step's recorded outputs are kept: the reference's 22 channels take 35 MB at this limit)."""
MAX_GRID_POINTS = 10_000_000
"""Most points of `surface --grid NXxNY` (NX * NY; 3,162 x 3,162). The run is streamed
(docs/scale.md): the driver holds one byte per point (which are done) and a plotted grid of
at most 512 x 512, so memory does not bound it; the run folder does: ~0.7 kB of points.csv
per point, 7 GB at this limit, and 1e7 flights are 5 hours on 2 cores of the native FMU."""
MAX_CUT_POINTS = 10_000
"""Most points along each cut of `surface --cut-points`."""
MAX_SAMPLES = 10_000_000
"""Most Monte Carlo samples: robustness.samples, --samples. The run is streamed (docs/scale.md):
the driver holds one byte per sample (which are done) and bounded statistics, so memory does
not bound it; the run folder does: ~0.7 kB of points.csv per sample, 7 GB at this limit (a
P(epsilon <= tolerance) of 1e-4 is then counted from ~1,000 samples under it)."""
MAX_ROBUST_SAMPLES = 100_000
"""Most dispersed cases of the robust design: --robust, --robust-check (the optimiser holds
every sample's case and, per design, every sample's score in memory)."""
MAX_MULTISTART = 1_000
"""Most spread starts of `optimize --multistart`."""
MAX_ITERATIONS = 10_000
"""Largest optimization.max_iterations (SLSQP iterations per start)."""
MAX_OUTPUT_ERROR_PASSES = 100
"""Largest objective.output_error.max_passes."""
MAX_ROBUST_K = 10.0
"""Largest --robust-k (the weight on the standard deviation; the range is 0 to this)."""
MAX_SEED = 2**32 - 1
"""Largest seed (--seed, robustness.seed); seeds are whole numbers from 0."""
WORKERS_PER_CORE = 4
"""Most worker processes per core of this machine (--workers, optimization.workers)."""
MAX_CONSTRAINTS = 1_000
"""Most optimization.constraints (SLSQP evaluates every one at each iteration: 1,000 about double
the example's run time; the shipped scenarios have 1 to 3)."""
MAX_AERO_PANELS = 250_000
"""Most surface panels of `aero generate`'s mesh, (cap + cone + base rings) x azimuth_panels
(the example's: 30,720)."""
MAX_AERO_PANEL_ANGLES = 50_000_000
"""Most panels x alpha_total points of `aero generate` (its work; the example's 5.6 million
take about 20 s)."""
MAX_AERO_TABLE_CELLS = 250_000
"""Most alpha_total x log10 Kn cells of a generated database (the example's: 11,041)."""


def max_workers() -> int:
    """Most worker processes: WORKERS_PER_CORE per core of this machine."""
    return WORKERS_PER_CORE * (os.cpu_count() or 1)


def count_problem(name: str, value, minimum: int, maximum: int) -> str | None:
    """Why a whole-number option or key is out of [minimum, maximum], or None."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        return f"{name} {value!r}: must be a whole number"
    value = int(value)
    if value < minimum:
        return f"{name} {value}: must be >= {minimum}"
    if value > maximum:
        return f"{name} {value}: must be <= {maximum:,} (the stated limit)"
    return None


def range_problem(name: str, value: float, minimum: float, maximum: float) -> str | None:
    """Why a number is not finite or out of [minimum, maximum], or None."""
    if not math.isfinite(value):
        return f"{name} {value!r}: must be a finite number"
    if not minimum <= value <= maximum:
        return f"{name} {value!r}: must be between {minimum:g} and {maximum:g} (the stated range)"
    return None


def grid_problem(name: str, nx: int, ny: int) -> str | None:
    """Why a surface grid has too many points, or None."""
    if nx * ny > MAX_GRID_POINTS:
        return f"{name} {nx}x{ny}: {nx * ny:,} points, more than the limit of {MAX_GRID_POINTS:,}"
    return None


def count_range(option: str) -> tuple[int, int]:
    """The least and the largest value of a whole-number run option (an API keyword)."""
    return {"workers": (1, max_workers()), "multistart": (0, MAX_MULTISTART), "seed": (0, MAX_SEED),
            "samples": (1, MAX_SAMPLES), "robust": (1, MAX_ROBUST_SAMPLES),
            "robust_check": (1, MAX_ROBUST_SAMPLES),
            "cut_points": (0, MAX_CUT_POINTS)}[option]


def flag(option: str) -> str:
    """The CLI's spelling of an API keyword: cut_points -> --cut-points."""
    return "--" + option.replace("_", "-")


def option_problems(options: Mapping[str, Any], spell: Callable[[str], str] = str) -> list[str]:
    """Why run options are outside their stated limits, each named spell(keyword) (the API's
    keyword; with `flag`, the CLI's option); None is an option not given. The one check of
    the CLI (orchestrator.cli.common.check_options) and the API: the counts of count_range,
    grid (NX, NY) and robust_k."""
    problems = []
    for option, value in options.items():
        name = spell(option)
        if value is None:
            problem = None
        elif option == "grid":
            problem = _grid_problem(name, value)
        elif option == "robust_k":
            problem = range_problem(name, value, 0.0, MAX_ROBUST_K)
        else:
            problem = count_problem(name, value, *count_range(option))
            if problem is None and option == "cut_points" and value == 1:
                problem = f"{name} 1: 0 (no cuts) or at least 2"
        if problem:
            problems.append(problem)
    return problems


def _grid_problem(name: str, grid) -> str | None:
    """Why `grid` is not (NX, NY), NX and NY >= 2 and NX x NY <= MAX_GRID_POINTS, or None."""
    if (not isinstance(grid, (tuple, list)) or len(grid) != 2
            or any(isinstance(n, bool) or not isinstance(n, Integral) for n in grid)):
        return f"{name} {grid!r}: must be two whole numbers NX, NY"
    nx, ny = grid
    if nx < 2 or ny < 2:
        return f"{name} {nx}x{ny}: needs at least 2 points along each axis"
    return grid_problem(name, nx, ny)


def steps_problem(step: float, max_time: float) -> str | None:
    """Why experiment.step_s is too short for experiment.max_time_s, or None."""
    if not (math.isfinite(step) and math.isfinite(max_time)) or step <= 0:
        return None                      # the reader has reported these
    if step < MIN_STEP_S:
        return f"{step!r} must be >= {MIN_STEP_S:g} s"
    steps = max_time / step
    if steps > MAX_COMMUNICATION_STEPS:
        return (f"{step!r}: experiment.max_time_s / step_s = {steps:,.0f} communication steps, "
                f"more than the limit of {MAX_COMMUNICATION_STEPS:,}")
    return None
