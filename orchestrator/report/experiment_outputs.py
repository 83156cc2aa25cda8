"""What a run over a scenario's experiments writes beside result.json (docs/results.md).

For each experiment, named after it when there are several (`channels_<experiment>.png`),
plainly when there is one (`channels.png`):
- `trajectories.csv`: the flown states on the master grid (and a component reference's), SI;
- `residuals.csv`: each weighted channel against its reference, units in the headers. A file
  reference: at the file's samples used, `measured_<c> [unit]`, `fitted_<c> [unit]` (the flown
  output interpolated there, as the residual is) and `residual_<c> [sigma]` = (fitted -
  measured) / sigma; a component reference: on the grid, `target_<c>`, `<run>_<c>` and
  `residual_<c>` = run - target, in the channel's unit;
- `channels.png`: a file reference's measured samples, the fitted history and the residuals in
  sigma units (report.plots.samples_figure); a component reference's weighted channels with
  their residual panels (report.plots.channel_figure);
then one report.html with the run's tables and every figure.
"""

import csv
import math
from pathlib import Path

import numpy as np

from rv6dof.assembly import earth_of, with_defaults
from rv6dof.frames import STATE_NAMES

from ..config.experiments import FileReference
from ..io.atomic import atomic_file
from ..io.trajectories import flight_columns, write_trajectories_csv
from ..matching.experiments import fitted_samples
from ..matching.residuals import flight_views, sample_views, weighted_channel_views
from .drawing import Figures
from .figure import figure_title
from .html import write_study_report
from .plots import channel_figure, flight_figure, samples_figure
from .units import UNITS


def experiment_file(stem: str, suffix: str, experiment: str, several: bool) -> str:
    """The file of `experiment`: stem_<experiment>.suffix when the run has several, else stem.suffix."""
    return f"{stem}_{experiment}.{suffix}" if several else f"{stem}.{suffix}"


def channel_figure_names(scenario) -> list[tuple[str, str]]:
    """(file, caption) of every experiment's channel figure (and a component reference's flight
    figure), in the scenario's order."""
    several = len(scenario.experiments) > 1
    names = []
    for e in scenario.experiments:
        names.append((experiment_file("channels", "png", e.name, several),
                      f"experiment {e.name}: " + ("the measured samples, the fitted history and the residuals in "
                                                  "sigma units" if e.from_file else "every weighted channel, largest "
                                                  "share of J first, with the design minus the reference component")))
        if not e.from_file:
            names.append((experiment_file("flight", "png", e.name, several),
                          f"experiment {e.name}: altitude and speed, with the design minus the reference component"))
    return names


def write_experiment_outputs(out, scenario, flown: dict, evaluations: dict, run: str, labels: dict,
                             figures: Figures) -> None:
    """Every experiment's trajectories, residuals and channel figure (module docstring); a
    component reference's flight figure too.

    flown: experiment -> {"measured" (a file reference) or "target" (a component), run, and any
    other flight shown beside them (the short form's "guess", "nominal", "no_thrust"): Trajectory},
    as orchestrator.jobs.flights gives them; evaluations: experiment -> its Evaluation at the
    design (its J per channel orders a component's figure); run: the scored design's name."""
    several = len(scenario.experiments) > 1
    parameters = with_defaults(scenario.fmu_parameters(scenario.objective.candidate))
    earth = earth_of(parameters)
    for experiment in scenario.experiments:
        runs = flown[experiment.name]
        flight = runs[run]
        title = figure_title(scenario.name, out.path)
        if several or experiment.name != scenario.SINGLE:
            title += f" / experiment {experiment.name}"

        def name(stem: str, suffix: str, experiment=experiment) -> Path:
            return out.file(experiment_file(stem, suffix, experiment.name, several))

        if isinstance(experiment.reference, FileReference):
            if len(flight.times) == 0:
                continue                    # never flown: nothing to compare (result.json says why)
            samples = fitted_samples(experiment.reference, flight, evaluations[experiment.name].design)
            views = sample_views(experiment.reference, flight, samples, UNITS)
            figures.draw(samples_figure, name("channels", "png"), views, labels, title, run)
            write_trajectories_csv(name("trajectories", "csv"), flight.times, {run: flight.states}, earth=earth)
            _write_sample_residuals(name("residuals", "csv"), experiment, views)
            continue
        times, weights = runs["target"].times, scenario.objective.weights
        states = {label: trajectory.states for label, trajectory in runs.items()}    # "target" first
        evaluation = evaluations[experiment.name]
        channels = weighted_channel_views(times, states, weights, evaluation.J_channels, evaluation.epsilon_channels)
        if any(view.residuals for view in channels):        # a run flown beside the target
            figures.draw(channel_figure, name("channels", "png"), channels, labels, title, run)
            paths = flight_views(times, {label: flight_columns(v, earth) for label, v in states.items()})
            figures.draw(flight_figure, name("flight", "png"), paths, labels, title)
        write_trajectories_csv(name("trajectories", "csv"), times, states, earth=earth)   # while they are drawn
        if len(flight.times):
            write_grid_residuals(name("residuals", "csv"), times, states, weights, run)


def _write_table(path: Path, comments: list[str], header: list[str], columns: list[np.ndarray]) -> None:
    """A CSV of float columns (repr text; NaN an empty cell), '# ' comments first; whole or absent."""
    with atomic_file(path) as partial, open(partial, "w", newline="") as handle:
        for line in comments:
            handle.write(f"# {line}\n")
        writer = csv.writer(handle, lineterminator="\r\n")
        writer.writerow(header)
        cells = [["" if math.isnan(v) else repr(v) for v in np.asarray(c, dtype=float).tolist()] for c in columns]
        writer.writerows(zip(*cells, strict=True))


def _write_sample_residuals(path: Path, experiment, views) -> None:
    """A file reference's residuals at every sample any channel uses (empty where a channel does not)."""
    reference = experiment.reference
    used = reference.mask()
    rows = np.flatnonzero(used.any(axis=1))
    header, columns = ["time_s"], [reference.times[rows]]
    for j, view in enumerate(views):
        measured = np.full(len(rows), np.nan)
        fitted = np.full(len(rows), np.nan)
        where = used[rows, j]
        measured[where], fitted[where] = view.measured, view.fitted
        unit = view.unit or "1"
        header += [f"measured_{view.name} [{unit}]", f"fitted_{view.name} [{unit}]", f"residual_{view.name} [sigma]"]
        columns += [measured, fitted, (fitted - measured) / view.sigma]
    sigmas = ", ".join(f"{v.name} {v.sigma:.6g} {v.unit}" for v in views)
    _write_table(path, [f"experiment {experiment.name}: reference {reference.path}",
                        f"residual = (fitted - measured) / sigma; sigma (SI): {sigmas}",
                        "fitted: the flown output at the sample time (not-a-knot cubic spline through the grid)"
                        + ("; with the sensor errors: (1 + scale) y(t - time_offset) + bias"
                           if reference.sensor.terms else "")],
                 header, columns)


def write_grid_residuals(path: Path, times, states: dict, weights, run: str) -> None:
    """A component reference's weighted channels on the grid: target, run, run - target."""
    header, columns = ["time_s"], [np.asarray(times)]
    n = len(times)
    for i, (channel, weight) in enumerate(zip(STATE_NAMES, weights, strict=True)):
        if weight <= 0:
            continue
        target = np.asarray(states["target"])[:, i]
        flown = np.full(n, np.nan)
        flown[:len(states[run])] = np.asarray(states[run])[:, i]
        unit = UNITS.get(channel, "1")
        header += [f"target_{channel} [{unit}]", f"{run}_{channel} [{unit}]", f"residual_{channel} [{unit}]"]
        columns += [target, flown, flown - target]
    _write_table(path, [f"residual = {run} - target, on the master grid"], header, columns)


def _number(value, fmt: str = "{:.6g}") -> str:
    return "" if value is None else fmt.format(value)


def _parameter_table(summary: dict) -> dict:
    bounds = (summary.get("cramer_rao") or {}).get("bounds") or {}
    columns = list(bounds)
    start = summary.get("initial_guess") or {}
    rows = [[f"{p} ({UNITS.get(p, '')})", _number(start.get(p)), _number(v),
             *(_number(bounds[c].get(p), "{:.4g}") for c in columns)] for p, v in summary["parameters"].items()]
    return {"id": "parameters", "caption": "The parameters: start, value and Cramer-Rao lower bound (1 sigma) "
            "from all the experiments together and from each alone (inf, or beyond the bound range: not "
            "determined there)", "header": ["parameter", "start", "value", *(f"CRLB {c}" for c in columns)],
            "rows": rows}


def _experiment_table(summary: dict) -> dict:
    rows = [[name, e["reference"], _number(e.get("weight"), "{:g}"), _number(e["J"], "{:.6g}"),
             _number(e["epsilon"], "{:.4g}")] for name, e in summary["experiments"].items()]
    return {"id": "experiments", "caption": "The experiments at this design: J (for a file reference, "
            "the chi-square of its samples) and the SMM epsilon", "header": ["experiment", "reference", "weight",
                                                                           "J", "epsilon"], "rows": rows}


def experiment_tables(summary: dict) -> list[dict]:
    """report.html's tables of a fit or a simulate run over experiments (result.json's summary)."""
    tables = [_parameter_table(summary), *_interval_table(summary), _experiment_table(summary)]
    quality = summary.get("fit_quality")
    if quality:
        tables.append({"id": "fit_quality", "caption": "Fit quality (stated noise)",
                       "header": ["chi-square", "degrees of freedom", "chi-square per degree of freedom"],
                       "rows": [[_number(quality["chi_square"]), str(quality["degrees_of_freedom"]),
                                 _number(quality["per_degree_of_freedom"], "{:.4g}")]]})
    return tables


def _interval_table(summary: dict) -> list[dict]:
    """Each parameter's 95 % interval (result.json's intervals), its kind and why; none without."""
    intervals = summary.get("intervals") or {}
    if not intervals or "unavailable" in intervals:
        return []

    def end(found: dict, side: str) -> str:
        return _number(found[side], "{:.6g}") + (" (bound)" if found[f"{side}_open"] else "")

    return [{"id": "intervals", "caption": "95 % intervals: linear (estimate +- 1.96 bounds) where chi-square is "
             "quadratic over it, else the profile likelihood's", "header": ["parameter", "lower", "upper", "kind",
                                                                          "why"],
             "rows": [[name, end(found, "lower"), end(found, "upper"), found["method"], found["why"]]
                      for name, found in intervals.items()]}]


def identify_tables(summary: dict) -> list[dict]:
    """report.html's tables of identify over experiments: the bounds and, with them, the correlations."""
    tables = [_parameter_table(summary)]
    cramer_rao = summary.get("cramer_rao") or {}
    if "correlation" in cramer_rao:
        free = list(summary["parameters"])
        tables.append({"id": "correlation", "caption": "Parameter correlation, all the experiments together "
                       "(inverse Fisher matrix)", "header": ["", *free],
                       "rows": [[p, *(_number(v, "{:.3f}") for v in row)]
                                for p, row in zip(free, np.asarray(cramer_rao["correlation"]).tolist(), strict=True)]})
    return tables


def experiment_notes(summary: dict) -> list[str]:
    """The warnings a reader must see: a poor fit, bounds that could not be computed."""
    notes = []
    quality = summary.get("fit_quality") or {}
    if quality.get("warning"):
        notes.append(f"warning: {quality['warning']}")
    unavailable = (summary.get("cramer_rao") or {}).get("unavailable")
    if unavailable:
        notes.append(f"warning: {unavailable}; the fit stands, its uncertainty is unknown")
    from .text import sequential_lines

    notes += sequential_lines(summary)
    if summary.get("optimality"):
        o = summary["optimality"]
        notes.append(f"status {summary['status']}: {summary.get('message', '')} (optimality {o['measure']:.3g}, "
                     f"tolerance {o['tolerance']:g}; predicted gain left {o.get('predicted_gain', float('nan')):.3g})")
    return notes


def write_experiment_report(out, scenario, command: str, summary: dict, figures=()) -> Path:
    """report.html of a run over experiments: its tables, warnings, every channel figure and
    `figures` ((file, caption) pairs) after them."""
    return write_study_report(out.staging, command=command, scenario=scenario.name,
                              summary={**summary, "notes": experiment_notes(summary)},
                              tables=experiment_tables(summary),
                              figure_names=[*channel_figure_names(scenario), *figures], run=out.path.name)
