"""The API returns what it flew (issue "one problem, one path", item 6): `trajectories` maps each
experiment to each run's read-only NumPy structured array, "time" then every output recorded,
as fmpy.simulate_fmu returns a run (docs/api.md, "The flown trajectories").

What each array is checked against:
 - the FMU's outputs (names, in its modelDescription's order) and the experiment's grid
   t_n = n h (exact: the master computes n * h);
 - fmpy.simulate_fmu of the same FMU, parameters and step: the final state to 1e-11 of each
   channel's largest magnitude, not bit for bit, because simulate_fmu steps by
   (n + 1) h - n h, which differs from h in the last bit at most steps; the same FMU stepped
   by fmpy's FMU2Slave with doStep(n h, h), as the master steps it, is equal bit for bit;
 - trajectories.csv of the CLI's simulate (repr of each float: exact);
 - the reported optimum flown again (exact), and for a file reference the file read here
   (exact: the same float() of each cell times the stated unit factor, pi / 180 for deg/s)
   and the reported J recomputed from the arrays (rel 1e-12: another summation order).
"""

import csv
import dataclasses
import math
import shutil
from types import MappingProxyType

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.simulation import apply_start_values

import trajmatch
from orchestrator.cli import main
from rv6dof.frames import STATE_NAMES
from tests.cli.test_api_scenarios import shipped

DESIGN = {"x_cm": -0.1}
FMPY_TOLERANCE = 1e-11
"""|x_master - x_fmpy| at the final grid point / max |x| over the flight, per channel (measured:
6.4e-13 at most, in Y; the communication steps' last bits, see the module's docstring)."""


def outputs_of(fmu) -> tuple[str, ...]:
    """The FMU's outputs in its modelDescription's order (as fmpy records them)."""
    return tuple(v.name for v in fmpy.read_model_description(str(fmu)).modelVariables if v.causality == "output")


@pytest.fixture(scope="module")
def example(scenario_file):
    return trajmatch.load_scenario(scenario_file)


@pytest.fixture(scope="module")
def simulated(example):
    return trajmatch.simulate(example, DESIGN)


@pytest.fixture(scope="module")
def optimised(example, tmp_path_factory):
    return trajmatch.optimise(example, tmp_path_factory.mktemp("optimise") / "example")


@pytest.fixture(scope="module")
def fits(tmp_path_factory, native_fmu_path) -> dict:
    folder = tmp_path_factory.mktemp("fit-scenarios")
    done = {}
    for name in ("telemetry", "three_entries"):
        scenario = trajmatch.load_scenario(shipped(f"{name}.yaml", folder, native_fmu_path))
        done[name] = (scenario, trajmatch.optimise(scenario, folder / f"{name}-out"))
    return done


def assert_table(table: np.ndarray, names: tuple[str, ...], step: float, rows: int | None = None) -> None:
    """A structured float64 array: "time" on the grid n * step from 0, then `names`."""
    assert table.dtype.names == ("time", *names)
    assert all(table.dtype[name] == np.float64 for name in table.dtype.names)
    if rows is not None:
        assert len(table) == rows
    assert np.array_equal(table["time"], np.arange(len(table)) * step)
    assert table["time"][0] == 0.0 and np.allclose(np.diff(table["time"]), step, rtol=1e-9, atol=0)


def in_fmu_order(names, fmu) -> tuple[str, ...]:
    order = outputs_of(fmu)
    assert set(names) <= set(order), set(names) - set(order)
    return tuple(n for n in order if n in set(names))


def test_simulate_returns_the_target_and_the_candidate_on_the_grid(example, simulated):
    from orchestrator.matching.evaluation import TARGET_CHANNELS

    assert list(simulated.trajectories) == ["experiment"]
    runs = simulated.trajectories["experiment"]
    assert list(runs) == ["target", "candidate"]
    target, candidate = runs["target"], runs["candidate"]
    step = example.experiment.step
    # the master records every output the reference is scored and drawn by, the candidate's states
    assert_table(target, in_fmu_order(TARGET_CHANNELS, example.fmu), step)
    assert_table(candidate, STATE_NAMES, step, rows=len(target))
    assert STATE_NAMES == in_fmu_order(STATE_NAMES, example.fmu)
    # the grid ends at the first point at or below the stop altitude
    altitude = target["altitude"]
    assert altitude[-1] <= example.experiment.stop_altitude_m < altitude[-2]
    assert simulated.ok and simulated.J > 0


def test_the_candidates_final_state_is_fmpys(example, simulated):
    candidate = simulated.trajectories["experiment"]["candidate"]
    step, n = example.experiment.step, len(candidate) - 1
    design = {**example.design(example.objective.candidate), **DESIGN}
    parameters = example.fmu_parameters(example.objective.candidate, design)
    names = list(STATE_NAMES)
    fmu = str(example.fmu)
    theirs = fmpy.simulate_fmu(fmu, start_values=dict(parameters), output=names, step_size=step,
                               output_interval=step, stop_time=n * step)
    assert theirs.dtype.names == candidate.dtype.names and len(theirs) == len(candidate)
    assert np.array_equal(theirs["time"], candidate["time"])
    for name in names:
        peak = np.max(np.abs(candidate[name]))
        assert abs(theirs[name][-1] - candidate[name][-1]) <= FMPY_TOLERANCE * peak, name

    # why not bit for bit: simulate_fmu's steps, and fmpy's own instance stepped by h is equal
    grid = np.arange(n + 1) * step
    assert np.count_nonzero(np.diff(grid) != step) > n // 2
    description = fmpy.read_model_description(fmu)
    unzipped = fmpy.extract(fmu)
    slave = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="fmpy")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        apply_start_values(slave, description, dict(parameters))
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        references = [next(v.valueReference for v in description.modelVariables if v.name == name) for name in names]
        rows = [slave.getReal(references)]
        for k in range(n):
            slave.doStep(k * step, step)
            rows.append(slave.getReal(references))
    finally:
        slave.terminate()
        slave.freeInstance()
        shutil.rmtree(unzipped, ignore_errors=True)
    assert np.array_equal(np.array(rows), np.column_stack([candidate[name] for name in names]))


def test_the_arrays_are_the_cli_simulates_trajectories_csv(scenario_file, simulated, tmp_path):
    out = tmp_path / "cli"
    assert main(["simulate", str(scenario_file), "--set", f"x_cm={DESIGN['x_cm']}", "-o", str(out)]) == 0
    with open(out / "trajectories.csv", newline="") as handle:
        rows = list(csv.reader(line for line in handle if not line.startswith("#")))
    header, body = rows[0], rows[1:]
    column = {name: np.array([float(row[i]) for row in body]) for i, name in enumerate(header)}
    runs = simulated.trajectories["experiment"]
    assert np.array_equal(column["time_s"], runs["target"]["time"])
    for run in ("target", "candidate"):
        for name in STATE_NAMES:
            assert np.array_equal(column[f"{run}_{name}"], runs[run][name]), (run, name)


def test_simulate_with_out_returns_the_same_arrays(example, simulated, tmp_path):
    written = trajmatch.simulate(example, DESIGN, out=tmp_path / "sim")
    assert list(written.trajectories) == ["experiment"]
    for run, table in simulated.trajectories["experiment"].items():
        theirs = written.trajectories["experiment"][run]
        assert theirs.dtype == table.dtype and np.array_equal(theirs, table), run


def test_optimise_returns_the_flights_of_its_target_guess_and_optimum(example, simulated, optimised):
    assert list(optimised.trajectories) == ["experiment"]
    runs = optimised.trajectories["experiment"]
    assert list(runs) == ["target", "guess", "optimum"]
    step = example.experiment.step
    assert np.array_equal(runs["target"], simulated.trajectories["experiment"]["target"])
    for run, design in (("optimum", optimised.parameters), ("guess", optimised.initial_guess)):
        assert_table(runs[run], STATE_NAMES, step, rows=len(runs["target"]))
        again = trajmatch.simulate(example, dict(design))
        assert np.array_equal(runs[run], again.trajectories["experiment"]["candidate"]), run
        assert again.J == (optimised.J if run == "optimum" else optimised.J_initial), run


def _number(text: str) -> float:
    return float(text) if text.strip() else math.nan      # an empty cell: a missing sample


def _file_columns(reference) -> tuple[np.ndarray, dict]:
    """The reference file read here: the time column and each channel's column in SI."""
    factors = {"m/s": 1.0, "rad/s": 1.0, "deg/s": math.pi / 180}
    with open(reference.path, newline="") as handle:
        rows = list(csv.DictReader(line for line in handle if not line.startswith("#")))
    times = np.array([float(row["t"]) for row in rows])
    return times, {c.output: np.array([_number(row[c.column]) for row in rows]) * factors[c.unit]
                   for c in reference.channels}


def test_a_fit_returns_the_files_samples_and_the_optimum(fits):
    from scipy.interpolate import CubicSpline

    from orchestrator.matching.experiments import DataEvaluator

    scenario, result = fits["telemetry"]
    (experiment,) = scenario.experiments
    reference = experiment.reference
    assert list(result.trajectories) == ["flight"]
    runs = result.trajectories["flight"]
    assert list(runs) == ["measured", "optimum"]

    measured = runs["measured"]
    times, columns = _file_columns(reference)
    assert measured.dtype.names == ("time", "u", "v", "w", "q", "r")
    assert np.array_equal(measured["time"], times)
    for name, values in columns.items():
        assert np.array_equal(measured[name], values, equal_nan=True), name
    assert sum(np.isnan(measured[name]).sum() for name in columns) == 3      # the file's three missing cells

    optimum = runs["optimum"]
    step = scenario.experiment.step
    used = np.isfinite(reference.values).any(axis=1) & (times >= reference.window[0]) & (times <= reference.window[1])
    assert_table(optimum, STATE_NAMES, step, rows=math.ceil(times[used][-1] / step - 1e-9) + 1)
    again = DataEvaluator(scenario, experiment, scenario.fmu)
    try:
        trajectory, ok, _message = again.fly(scenario.experiment_design(dict(result.parameters), "flight"))
    finally:
        again.close()
    assert ok and np.array_equal(np.column_stack([optimum[n] for n in STATE_NAMES]), trajectory.values)

    # the reported J is these two arrays' (docs/matching.md: not-a-knot spline, (y - d) / sigma)
    J = 0.0
    for channel in reference.channels:
        d = measured[channel.output]
        keep = np.isfinite(d) & (times >= reference.window[0]) & (times <= reference.window[1])
        y = CubicSpline(optimum["time"], optimum[channel.output])(times[keep])
        J += float(np.sum(((y - d[keep]) / channel.sigma) ** 2))
    assert J == pytest.approx(result.experiments["flight"]["J"], rel=1e-12)


def test_a_fit_with_component_references_returns_their_targets_and_the_optimum(fits):
    scenario, result = fits["three_entries"]
    names = [e.name for e in scenario.experiments]
    assert list(result.trajectories) == names
    for name in names:
        runs = result.trajectories[name]
        assert list(runs) == ["target", "optimum"]
        single = scenario.for_experiment(name)
        again = trajmatch.simulate(single, scenario.experiment_design(dict(result.parameters), name))
        for run, theirs in (("target", "target"), ("optimum", "candidate")):
            assert np.array_equal(runs[run], again.trajectories["experiment"][theirs]), (name, run)
        assert again.J == result.experiments[name]["J"], name


def _arrays(result):
    for experiment, runs in result.trajectories.items():
        for run, table in runs.items():
            yield (experiment, run), table


def test_the_trajectories_are_read_only_for_good(simulated, optimised, fits):
    results = [simulated, optimised, *(result for _scenario, result in fits.values())]
    checked = 0
    for result in results:
        with pytest.raises(TypeError):
            result.trajectories["new"] = {}
        for runs in result.trajectories.values():
            assert isinstance(runs, MappingProxyType)
            with pytest.raises(TypeError):
                runs["target"] = None
        for where, table in _arrays(result):
            assert isinstance(table, np.ndarray) and not table.flags.writeable, where
            before = table.copy()
            with pytest.raises(ValueError):
                table["time"][0] = -1.0
            with pytest.raises(ValueError):
                table[0] = table[1]
            with pytest.raises(ValueError):
                table.flags.writeable = True          # its memory is immutable: no way back
            with pytest.raises(ValueError):
                table.fill(0)
            assert table.tobytes() == before.tobytes()          # nothing changed (nan-safe)
            checked += 1
        with pytest.raises(dataclasses.FrozenInstanceError):
            result.trajectories = {}                  # type: ignore[misc]
    assert checked == 2 + 3 + 2 + 6


def test_the_arrays_share_no_memory_with_each_other(optimised):
    tables = [table for _where, table in _arrays(optimised)]
    assert not any(np.shares_memory(a, b) for i, a in enumerate(tables) for b in tables[i + 1:])


def test_a_result_made_from_a_summary_alone_has_no_trajectories(optimised):
    from orchestrator.api import _optimisation_result

    result = _optimisation_result(optimised.summary, optimised.out)
    assert dict(result.trajectories) == {} and isinstance(result.trajectories, MappingProxyType)
