"""The performance surface J over two design parameters, and its cuts (docs/method.md, Figs. 4-6).

Defaults: J over (Ixx, I), each spanning its bounds, on the slice through the optimum
(--result: its m and x_cm) or, without one, as in the method: the mass at its upper bound
and x_cm the reference vehicle's; the scenario's linear constraints (e.g.
I <= 6.0 + m x_max^2) drawn as lines and every point marked feasible or not.
Two cuts are flown point by point (not interpolated from the grid):
  ratio: constant Ixx / (I - m x_cm^2) through the optimum (--result) or, without
         one, at the reference vehicle's ratio (the method's Fig. 5, eq. 13);
  I_max: I on its upper constraint boundary, Ixx spanning its bounds (Fig. 6).
The cuts exist only when the axes are Ixx and I.

Points stream to OUTDIR/points.csv as they finish (orchestrator.io.run_folder);
the plots and surface.json are made at the end from a tally kept as they arrive
(SurfaceTally: counts, the best feasible point, the first failures and the grid
for the plot, at most PLOT_POINTS a side), never from all the rows. The grid's
points are made as the engine takes them (SurfacePlan.points is lazy), so a grid
of 1e7 points holds one byte a point (which are done) in the driver.
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np

from rv6dof.vehicle import MassProperties, transfer_inertia

from ..builds.prepare import prepare_fmu
from ..config.design import is_shared
from ..config.parameters import DESIGN_PARAMETERS
from ..config.scenario import Scenario
from ..engines import DEFAULT_ENGINE, EngineChoice
from ..errors import InputError
from ..io.run_folder import RunFolder
from ..io.serialise import write_json
from ..limits import flag, option_problems
from ..matching.cases import Case
from ..matching.design_space import DesignSpace
from .points import SCORE_COLUMNS, RunCounts, identity, number, run_info, run_points

COLUMNS = ["key", "kind", "i", "j", *DESIGN_PARAMETERS, "feasible", *SCORE_COLUMNS]


@dataclass(frozen=True)
class SurfacePoint:
    key: str            # "grid/i/j", "ratio/k", "I_max/k"
    kind: str           # grid | ratio | I_max
    i: int              # index along x (grid) or along the cut
    j: int              # index along y (grid); -1 on a cut
    design: dict = field(hash=False)
    feasible: bool = True


class PlanPoints:
    """The plan's points, made when iterated: the grid row by row (j outer, i inner), then
    the cuts. len() without making them."""

    def __init__(self, plan: "SurfacePlan"):
        self.plan = plan

    def __len__(self) -> int:
        return len(self.plan.x_values) * len(self.plan.y_values) + len(self.plan.cuts)

    def __iter__(self):
        plan = self.plan
        for j in range(len(plan.y_values)):
            yield from (plan.grid_point(i, j) for i in range(len(plan.x_values)))
        yield from plan.cuts


@dataclass(frozen=True)
class SurfacePlan:
    """Everything that defines a surface run (and is compared on --resume)."""

    x: str
    y: str
    x_values: tuple[float, ...]
    y_values: tuple[float, ...]
    slice: dict = field(hash=False)         # the other design parameters' values
    optimum: dict | None = field(default=None, hash=False)
    ratio: float | None = None              # Ixx / (I - m x_cm^2) of the ratio cut
    ratio_source: str = ""                  # optimum | reference
    cut_points: int = 0
    cuts: tuple[SurfacePoint, ...] = ()
    notes: tuple[str, ...] = ()
    space: DesignSpace | None = field(default=None, hash=False, compare=False, repr=False)

    def parameters(self) -> dict:
        return {"x": self.x, "y": self.y, "x_values": list(self.x_values),
                "y_values": list(self.y_values), "slice": self.slice, "optimum": self.optimum,
                "ratio": self.ratio, "ratio_source": self.ratio_source, "cut_points": self.cut_points}

    def grid_point(self, i: int, j: int) -> SurfacePoint:
        design = {**self.slice, self.x: self.x_values[i], self.y: self.y_values[j]}
        feasible = self.space.feasible(self.space.to_scaled(design)) if self.space is not None else True
        return SurfacePoint(f"grid/{i}/{j}", "grid", i, j, design, feasible)

    @property
    def points(self) -> PlanPoints:
        """Every point: the grid's, made as they are read, then the cuts'."""
        return PlanPoints(self)


def _check_request(space: DesignSpace, x: str, y: str, fix: dict, cut_points: int | None) -> None:
    """The axes, the fixed values and the cut size; InputError lists every problem."""
    problems = []
    for option, name in (("--x", x), ("--y", y)):
        if name not in DESIGN_PARAMETERS:
            problems.append(f"{option} {name}: must be one of {', '.join(DESIGN_PARAMETERS)}")
        elif name not in space.free:
            problems.append(f"{option} {name}: not a free parameter of the scenario "
                            f"(optimization.free: {', '.join(space.free)}), so it has no bounds")
    if x == y:
        problems.append(f"--x and --y are both {x}")
    for name in fix:
        if name in (x, y):
            problems.append(f"--fix {name}: is an axis of the surface")
    problems += option_problems({"cut_points": cut_points}, flag)     # the CLI's and the API's one rule
    if problems:
        raise InputError("command line", problems)


def _slice(scenario: Scenario, space: DesignSpace, x: str, y: str, fix: dict,
           optimum: dict | None) -> dict:
    """The non-axis parameters' values, so that the slice goes through the optimum: with an
    optimum (--result) its values; without one the candidate's, with m at its upper bound and
    x_cm the reference vehicle's (the method's slice); --fix overrides either."""
    base = scenario.design(scenario.objective.candidate)
    base.update({k: scenario.free_value(k) for k in space.free if not is_shared(k)})    # per-experiment values
    if optimum:
        base.update(optimum)
    else:
        if "m" in space.free:
            base["m"] = scenario.optimization.bounds["m"][1]
        if "x_cm" in space.free:
            base["x_cm"] = reference_design(scenario)["x_cm"]
    base.update(fix)
    return {k: v for k, v in base.items() if k not in (x, y)}


def _cuts(scenario: Scenario, space: DesignSpace, slice_: dict, optimum: dict | None, cut_points: int,
          point) -> tuple[list, list[str], float, str]:
    """The ratio and I_max cuts through (Ixx, I) at the slice: (points, notes, ratio, its source)."""
    bounds = scenario.optimization.bounds
    ratio, source = _cut_ratio(scenario, optimum)
    m, x_cm = slice_["m"], slice_["x_cm"]
    points, notes = [], []
    # I within its bounds and constraints at the slice, Ixx = ratio I_cm within its bounds
    at = {**slice_, "Ixx": bounds["Ixx"][0], "I": bounds["I"][0]}
    i_low = max(space.clip("I", -math.inf, at), MassProperties.inertia_about_o(m, x_cm, bounds["Ixx"][0] / ratio))
    i_high = min(space.clip("I", math.inf, at), MassProperties.inertia_about_o(m, x_cm, bounds["Ixx"][1] / ratio))
    if i_low < i_high:
        points += [point(f"ratio/{k}", "ratio", k, -1,
                         {**slice_, "I": float(i), "Ixx": float(ratio * (i - transfer_inertia(m, x_cm)))})
                   for k, i in enumerate(np.linspace(i_low, i_high, cut_points))]
    else:
        notes.append(f"ratio cut: Ixx / I_cm = {ratio:.4g} leaves the bounds; not flown")
    i_max = space.upper(["I"], at)
    points += [point(f"I_max/{k}", "I_max", k, -1, {**slice_, "Ixx": float(v), "I": i_max})
               for k, v in enumerate(np.linspace(bounds["Ixx"][0], bounds["Ixx"][1], cut_points))]
    return points, notes, ratio, source


def plan_surface(scenario: Scenario, *, x: str = "Ixx", y: str = "I", grid=(41, 41),
                 fix: dict | None = None, optimum: dict | None = None,
                 cut_points: int | None = None) -> SurfacePlan:
    """The grid, the cuts and the slice, checked; InputError lists every problem."""
    space = DesignSpace.for_scenario(scenario)
    bounds = scenario.optimization.bounds
    fix = dict(fix or {})
    _check_request(space, x, y, fix, cut_points)
    nx, ny = grid
    cut_points = max(nx, ny) if cut_points is None else cut_points
    slice_ = _slice(scenario, space, x, y, fix, optimum)
    x_values = tuple(float(v) for v in np.linspace(bounds[x][0], bounds[x][1], nx))
    y_values = tuple(float(v) for v in np.linspace(bounds[y][0], bounds[y][1], ny))

    def point(key, kind, i, j, design):
        return SurfacePoint(key, kind, i, j, design, space.feasible(space.to_scaled(design)))

    cut: list = []
    notes: list[str] = []
    ratio: float | None = None
    source = ""
    if cut_points and {x, y} == {"Ixx", "I"}:
        cut, notes, ratio, source = _cuts(scenario, space, slice_, optimum, cut_points, point)
    elif cut_points:
        notes.append("cuts need --x Ixx --y I (or the reverse); none flown")
    if optimum and any(not math.isclose(optimum[k], v, rel_tol=1e-9, abs_tol=1e-12)
                       for k, v in slice_.items()):
        notes.append("the optimum is off this slice ("
                     + ", ".join(f"{k} = {optimum[k]:.4g}" for k in slice_) + "): marked at its "
                     f"({x}, {y}) only")
    return SurfacePlan(x, y, x_values, y_values, slice_, dict(optimum) if optimum else None,
                       ratio, source, cut_points if ratio is not None else 0, tuple(cut), tuple(notes), space)


def _cut_ratio(scenario: Scenario, optimum: dict | None) -> tuple[float, str]:
    """Ixx / (I - m x_cm^2) of the optimum, else of the reference vehicle (eq. 13)."""
    if optimum:
        d, source = optimum, "optimum"
    else:
        d, source = reference_design(scenario), "reference"
    return d["Ixx"] / (d["I"] - d["m"] * d["x_cm"] ** 2), source


def reference_design(scenario: Scenario) -> dict:
    """The reference vehicle's design: the scenario's reference component or, with experiments,
    the first experiment's that has one; the candidate's when every reference is a file."""
    if scenario.objective.reference:
        return scenario.design(scenario.objective.reference)
    component = next((e.reference for e in scenario.experiments if not e.from_file), None)
    return scenario.design(component if component is not None else scenario.objective.candidate)


def surface_job(scenario: Scenario, plan: SurfacePlan, outdir, *, engine: EngineChoice = DEFAULT_ENGINE,
                resume: bool = False, force: bool = False, on_start=None, on_point=None,
                drawing=None) -> dict:
    """Fly every point of the plan that OUTDIR lacks, then write surface.json and the plots
    (drawn by `drawing`'s workers, orchestrator.report.drawing; None: here)."""
    started = time.perf_counter()
    fmu = prepare_fmu(scenario.fmu, scenario.source.name)
    parameters = {"command": "surface", **identity(scenario, fmu), **plan.parameters()}
    tally = SurfaceTally(plan)
    folder = RunFolder(outdir, parameters, COLUMNS, resume=resume, force=force, inputs=scenario.inputs,
                       on_row=tally.add, info={"scenario": str(scenario.source), "fmu": str(fmu)})
    points = ((p.key, Case(design=p.design),
               {"key": p.key, "kind": p.kind, "i": p.i, "j": p.j, **p.design, "feasible": p.feasible})
              for p in tally.missing())
    counts = RunCounts(total=len(plan.points), already=tally.done)
    with folder:                      # the folder stays locked until its outputs are written
        run_points(folder, engine, scenario, fmu, points, counts, on_start, on_point, on_row=tally.add)
        summary = summarise_surface(plan, tally, counts, time.perf_counter() - started)
        summary.update(run_info(scenario, folder, engine))
        write_surface_outputs(folder, plan, scenario, tally, summary, drawing)
    return summary


PLOT_POINTS = 512
"""Most grid points a side of the plotted surface: a larger grid is drawn every k-th point
(the rows keep every point; the eye and the PNG's pixels cannot tell more)."""


@dataclass
class SurfaceArrays:
    """The rows of a run as arrays for the plots: J[j, i] on the grid, the cuts in order."""

    x_values: np.ndarray
    y_values: np.ndarray
    J: np.ndarray           # (ny, nx), nan where failed or missing
    failed: np.ndarray      # (ny, nx) bool
    feasible: np.ndarray    # (ny, nx) bool
    cuts: dict              # kind -> {"Ixx": array, "I": array, "J": array, "feasible": array}


class SurfaceTally:
    """What the summary and the plots need of the rows, kept as they arrive: one byte per
    grid point (done or not), the plotted grid (every stride-th point, at most PLOT_POINTS
    a side), the cuts' J, status counts, the best feasible grid point and the first failures."""

    FAILURES = 50

    def __init__(self, plan: SurfacePlan):
        self.plan = plan
        nx, ny = len(plan.x_values), len(plan.y_values)
        self.stride = (-(-nx // PLOT_POINTS), -(-ny // PLOT_POINTS))
        shape = (-(-ny // self.stride[1]), -(-nx // self.stride[0]))
        self.grid_done = np.zeros((ny, nx), dtype=bool)
        self.J = np.full(shape, np.nan)
        self.failed = np.zeros(shape, bool)
        self.feasible = np.ones(shape, bool)
        self.cut_J = {kind: np.full(sum(p.kind == kind for p in plan.cuts), np.nan) for kind in ("ratio", "I_max")}
        self.cut_done = {kind: np.zeros(len(v), bool) for kind, v in self.cut_J.items()}
        self.status = {"ok": 0, "failed": 0, "error": 0}
        self.best: tuple[float, int, int] | None = None
        self.failures: list = []

    @property
    def done(self) -> int:
        return int(self.grid_done.sum()) + sum(int(d.sum()) for d in self.cut_done.values())

    def add(self, cells: list[str]) -> None:
        """One row: its cells as the run folder holds them (orchestrator.io.run_folder)."""
        row = dict(zip(COLUMNS, cells, strict=True))
        kind, status = row["kind"], row["status"]
        i, j = int(row["i"]), int(row["j"])
        if status == "error":
            self.status["error"] += 1
        else:
            done = self.grid_done if kind == "grid" else self.cut_done[kind]
            at = (j, i) if kind == "grid" else i
            if done[at]:
                return
            done[at] = True
            self.status[status] = self.status.get(status, 0) + 1
        if status != "ok" and len(self.failures) < self.FAILURES:
            point = self.plan.grid_point(i, j) if kind == "grid" else self.plan.cuts[self._cut_at(kind, i)]
            self.failures.append({"key": row["key"], "design": point.design, "message": row["message"]})
        if status == "error":
            return
        value = number(row["J"]) if status == "ok" else math.nan
        if kind != "grid":
            self.cut_J[kind][i] = value
            return
        feasible = row["feasible"] == "true"
        if feasible and status == "ok" and (self.best is None or value < self.best[0]):
            self.best = (value, i, j)
        sx, sy = self.stride
        if i % sx == 0 and j % sy == 0:
            self.J[j // sy, i // sx] = value
            self.failed[j // sy, i // sx] = status != "ok"
            self.feasible[j // sy, i // sx] = feasible

    def _cut_at(self, kind: str, k: int) -> int:
        return next(n for n, p in enumerate(self.plan.cuts) if p.kind == kind and p.i == k)

    def missing(self):
        """The points not done, in the plan's order (a generator)."""
        plan = self.plan
        for j in range(len(plan.y_values)):
            for i in np.flatnonzero(~self.grid_done[j]).tolist():
                yield plan.grid_point(i, j)
        yield from (p for p in plan.cuts if not self.cut_done[p.kind][p.i])

    def arrays(self) -> SurfaceArrays:
        plan, (sx, sy) = self.plan, self.stride
        cuts = {}
        for kind, values in self.cut_J.items():
            points = [p for p in plan.cuts if p.kind == kind]
            if points:
                cuts[kind] = {"Ixx": np.array([p.design["Ixx"] for p in points]),
                              "I": np.array([p.design["I"] for p in points]), "J": values.copy(),
                              "feasible": np.array([p.feasible for p in points])}
        return SurfaceArrays(np.array(plan.x_values[::sx]), np.array(plan.y_values[::sy]), self.J,
                             self.failed, self.feasible, cuts)


def constraint_lines(scenario: Scenario, plan: SurfacePlan) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Each linear constraint's boundary in the (x, y) plane at the slice: (label, xs, ys)."""
    lines = []
    x_range = np.array([plan.x_values[0], plan.x_values[-1]])
    y_range = np.array([plan.y_values[0], plan.y_values[-1]])
    for c in scenario.optimization.constraints:
        cx, cy = c.coefficients.get(plan.x, 0.0), c.coefficients.get(plan.y, 0.0)
        rest = sum(v * plan.slice.get(k, 0.0) for k, v in c.coefficients.items() if k not in (plan.x, plan.y))
        for side, bound in (("lower", c.lower), ("upper", c.upper)):
            if bound is None or (cx == 0 and cy == 0):
                continue
            rhs = bound - rest
            terms = " ".join(f"{'+' if v >= 0 else '-'} {'' if abs(v) == 1 else f'{abs(v):g} '}{k}"
                             for k, v in c.coefficients.items())
            label = f"{c.name}: {terms.lstrip('+ ')} {'>=' if side == 'lower' else '<='} {bound:g}"
            if cy != 0:
                lines.append((label, x_range, (rhs - cx * x_range) / cy))
            else:
                lines.append((label, np.full(2, rhs / cx), y_range))
    return lines


def summarise_surface(plan: SurfacePlan, tally: SurfaceTally, counts: RunCounts, wall_time_s: float) -> dict:
    best = None
    if tally.best is not None:
        value, i, j = tally.best
        point = plan.grid_point(i, j)
        best = {"key": point.key, "design": point.design, "J": value}
    total = len(plan.points)
    scored = tally.status["ok"] + tally.status["failed"]
    return {
        "status": "complete" if scored == total else "incomplete",
        "points": total, "ok": tally.status["ok"], "failed": tally.status["failed"],
        "errors": tally.status["error"], "missing": total - scored - tally.status["error"],
        "computed_now": counts.computed, "already_done": counts.already,
        "x": plan.x, "y": plan.y, "grid": [len(plan.x_values), len(plan.y_values)],
        "slice": plan.slice, "optimum": plan.optimum, "ratio": plan.ratio,
        "ratio_source": plan.ratio_source, "cut_points": plan.cut_points,
        "best_feasible_grid_point": best, "plotted_stride": list(tally.stride),
        "failures": tally.failures, "notes": list(plan.notes), "wall_time_s": wall_time_s,
    }


def write_surface_outputs(folder: RunFolder, plan: SurfacePlan, scenario: Scenario, tally: SurfaceTally,
                          summary: dict, drawing=None) -> None:
    from ..report.drawing import Figures
    from ..report.figure import figure_title
    from ..report.html import surface_tables, write_study_report
    from ..report.study_plots import cut_figure, surface_figure
    from ..report.units import j_unit

    arrays = tally.arrays()
    labels = {"title": figure_title(scenario.name, folder.path),
              "j_unit": j_unit(scenario.objective.weights, short=True)}
    with Figures(drawing) as figures:
        figures.draw(surface_figure, folder.file("J_surface.png"), arrays, plan.x, plan.y,
                     constraint_lines(scenario, plan), plan.optimum, plan.slice, plan.notes, **labels)
        for kind, along, name in (("ratio", "I", "cut_ratio.png"), ("I_max", "Ixx", "cut_I_max.png")):
            if kind in arrays.cuts:
                figures.draw(cut_figure, folder.file(name), arrays.cuts[kind], kind, along, plan.optimum,
                             plan.ratio, plan.ratio_source, plan.slice, **labels)
        write_json(folder.file("surface.json"), summary)
    write_study_report(folder.path, command="surface", scenario=scenario.name, summary=summary,
                       tables=surface_tables(summary), figure_names=("J_surface.png", "cut_ratio.png", "cut_I_max.png"))
