"""The master's stepping loop: the compiled loop and its Python twin against a plain
reference loop, bit for bit, on both FMUs; the three-FMU system; every way a flight ends."""

import dataclasses
import threading
import time

import numpy as np
import pytest
from fmpy.fmi2 import fmi2Real, fmi2ValueReference

from orchestrator.builds.loop import holds_hash
from orchestrator.builds.products import STEPPER, ensure, source_hash
from orchestrator.config.scenario import load_scenario
from orchestrator.errors import RunError
from orchestrator.fmi import stepping
from orchestrator.fmi.master import FmuSession, Trajectory
from orchestrator.matching.evaluation import CANDIDATE_CHANNELS, TARGET_CHANNELS, Evaluator
from tests.conftest import EXAMPLE, ROOT

THRUST = ROOT / "models" / "scenarios" / "thrust_augmented.yaml"
THRUST_DESIGN = {"m": 9.0, "x_cm": -0.04, "Ixx": 0.7, "I": 6.1, "propellant_mass": 1.5,
                 "propellant_station": 0.05}
GUESS = {"m": 14.996, "x_cm": -0.07411943671561208, "Ixx": 0.7006690628140626, "I": 6.2343125}
LOOPS = ("c", "python")


@pytest.fixture(autouse=True)
def _built(loop_library):
    return loop_library


def reference_flight(instance, parameters, names, step, limit, stop_below=None) -> np.ndarray:
    """The master's loop as it was before the stepping plan, written out: getReal after
    initialisation, then doStep(n h, h) and one getReal per step, stop once altitude <= stop_below."""
    assert instance.initialise(parameters) is None
    variables = instance.session.variables
    vrs = (fmi2ValueReference * len(names))(*[variables[n].valueReference for n in names])
    values = (fmi2Real * len(names))()
    do_step, get_real = instance.raw("fmi2DoStep"), instance.raw("fmi2GetReal")
    altitude = names.index("altitude") if stop_below is not None else -1
    get_real(instance.component, vrs, len(names), values)
    rows = [list(values)]
    for n in range(limit):
        assert do_step(instance.component, n * step, step, 1) <= 1
        get_real(instance.component, vrs, len(names), values)
        rows.append(list(values))
        if altitude >= 0 and values[altitude] <= stop_below:
            break
    return np.array(rows)


@pytest.mark.parametrize("fmu", ["native", "python"])
def test_both_loops_fly_the_reference_loops_numbers_bit_for_bit(fmu, fmu_path, native_fmu_path, monkeypatch):
    scenario = load_scenario(EXAMPLE)
    path = native_fmu_path if fmu == "native" else fmu_path
    s = scenario.experiment
    target_parameters = scenario.fmu_parameters(scenario.objective.reference)
    candidate_parameters = scenario.fmu_parameters(scenario.objective.candidate, GUESS)
    with FmuSession(path) as session:
        instance = session.instances["target"]
        names = tuple(n for n in TARGET_CHANNELS if n in session.variables)
        max_steps = int(round(s.max_time / s.step))
        target = reference_flight(instance, target_parameters, names, s.step, max_steps, s.stop_altitude_m)
        candidate = reference_flight(instance, candidate_parameters, CANDIDATE_CHANNELS, s.step, len(target) - 1)
        for loop in LOOPS:
            monkeypatch.setenv("TRAJMATCH_LOOP", loop)
            assert stepping.loop_kind() == loop
            flown = instance.run(target_parameters, names, s.step, stop_below=s.stop_altitude_m,
                                 max_steps=max_steps)
            assert flown.ok, flown.message
            np.testing.assert_array_equal(flown.trajectory.values, target, err_msg=loop)
            np.testing.assert_array_equal(flown.trajectory.times, np.arange(len(target)) * s.step)
            flown = instance.run(candidate_parameters, CANDIDATE_CHANNELS, s.step, n_steps=len(target) - 1)
            np.testing.assert_array_equal(flown.trajectory.values, candidate, err_msg=loop)


def test_rows_grow_past_the_preallocated_chunk_identically(native_fmu_path, monkeypatch):
    """A run of unknown length outgrows its first chunk of rows several times (the compiled
    loop returns, the rows grow, it goes on where it stood)."""
    scenario = load_scenario(EXAMPLE)
    s = scenario.experiment
    parameters = scenario.fmu_parameters(scenario.objective.reference)
    with FmuSession(native_fmu_path) as session:
        instance = session.instances["target"]
        reference = reference_flight(instance, parameters, CANDIDATE_CHANNELS + ("altitude",), s.step, 10**6,
                                     s.stop_altitude_m)
        monkeypatch.setattr(stepping, "CHUNK_ROWS", 100)
        for loop in LOOPS:
            monkeypatch.setenv("TRAJMATCH_LOOP", loop)
            flown = instance.run(parameters, CANDIDATE_CHANNELS + ("altitude",), s.step,
                                 stop_below=s.stop_altitude_m)
            np.testing.assert_array_equal(flown.trajectory.values, reference, err_msg=loop)
    assert len(reference) > 800        # > 3 doublings of 101 rows


@pytest.mark.parametrize("fmu", ["native", "python"])
def test_a_failing_step_ends_both_loops_alike(fmu, fmu_path, native_fmu_path, monkeypatch):
    """A candidate that leaves the model's domain mid-flight: the rows up to the failed step,
    the FMU's own message and the time, the same from both loops."""
    scenario = load_scenario(EXAMPLE)
    s = scenario.experiment
    parameters = {**scenario.fmu_parameters(scenario.objective.candidate, GUESS), "w0": 3000.0, "q0": 2.0}
    outcomes = {}
    with FmuSession(native_fmu_path if fmu == "native" else fmu_path) as session:
        for loop in LOOPS:
            monkeypatch.setenv("TRAJMATCH_LOOP", loop)
            outcomes[loop] = session.instances["candidate"].run(parameters, CANDIDATE_CHANNELS, s.step,
                                                                n_steps=100_000)
    c, python = outcomes["c"], outcomes["python"]
    assert not c.ok and 1 < len(c.trajectory.times) < 100_000, c.message
    assert "(at t = " in c.message and c.message == python.message
    np.testing.assert_array_equal(c.trajectory.values, python.trajectory.values)


def test_a_refused_get_real_is_a_failed_flight_naming_the_call(native_fmu_path, monkeypatch):
    """Every status is checked: a getReal the FMU refuses (a value reference it does not
    have) ends the flight with the FMU's reason, in both loops."""
    with FmuSession(native_fmu_path) as session:
        instance = session.instances["target"]
        messages = {}
        for loop in LOOPS:
            plan = stepping.FlightPlan()
            port = plan.port(instance, ("altitude", "speed"))
            plan.ports[port].vrs[1] = 10**6
            plan.pre, plan.after, plan.records = [port], [port], [stepping.Record(port, 2)]
            assert instance.initialise({}) is None
            flown = stepping.fly(plan, 0.01, 10, kind=loop)
            assert (flown.end, flown.call, flown.time, len(flown.rows[0])) == (stepping.FAILED, stepping.GET_REAL,
                                                                              0.0, 0)
            messages[loop] = flown.problem(plan, ("ok", "warning", "discard", "error", "fatal"))
    assert messages["c"] == messages["python"]
    assert "value reference 1000000" in messages["c"] and "(at t = 0 s)" in messages["c"]


def test_the_three_fmu_system_flies_the_same_in_both_loops(monkeypatch):
    """The Jacobi transfer (recorded target -> motor -> candidate -> motor) in C and in Python:
    every component's every row equal (the system itself is checked against the direct
    closed loop in tests/system)."""
    scenario = load_scenario(THRUST)
    flights = {}
    with Evaluator(scenario) as evaluator:
        for loop in LOOPS:
            monkeypatch.setenv("TRAJMATCH_LOOP", loop)
            flights[loop] = evaluator.fly_system(THRUST_DESIGN)
        assert flights["c"].ok, flights["c"].message
        for name, trajectory in flights["c"].trajectories.items():
            np.testing.assert_array_equal(trajectory.values, flights["python"].trajectories[name].values, name)
        assert len(flights["c"].trajectories["candidate"].times) == evaluator.n_steps + 1
        # a recording shorter than the flight: a failed flight that says so, not an IndexError
        short = evaluator.target
        short = Trajectory(short.names, short.times[:50], short.values[:50])
        system = evaluator.system
        parameters = {name: scenario.fmu_parameters(name) for name in {**system.dynamic, **system.algebraic}}
        parameters["candidate"] = scenario.fmu_parameters("candidate", THRUST_DESIGN)
        outputs = {name: ("altitude",) for name in system.dynamic}
        outputs.update({name: instance.session.outputs for name, instance in system.algebraic.items()})
        ends = {}
        for loop in LOOPS:
            monkeypatch.setenv("TRAJMATCH_LOOP", loop)
            ends[loop] = system.run(parameters, outputs, scenario.experiment.step, 100, short)
    assert not ends["c"].ok and ends["c"].message == ends["python"].message
    step = scenario.experiment.step
    assert f"motor: the recorded trajectory ends before t = {50 * step:.4g} s" == ends["c"].message
    assert len(ends["c"].trajectories["candidate"].times) == 50


def test_the_compiled_loop_releases_the_gil(native_fmu_path):
    """Two threads flying their own instances through the compiled loop overlap: a thread
    spinning in Python meanwhile keeps running (ctypes releases the GIL for the call)."""
    scenario = load_scenario(EXAMPLE)
    parameters = scenario.fmu_parameters(scenario.objective.candidate, GUESS)
    with FmuSession(native_fmu_path) as session:
        instance = session.instances["candidate"]
        assert instance.initialise(parameters) is None
        plan = stepping.FlightPlan()
        port = plan.port(instance, CANDIDATE_CHANNELS)
        plan.pre, plan.after, plan.records = [port], [port], [stepping.Record(port, len(CANDIDATE_CHANNELS))]
        ticks = []
        done = threading.Event()

        def spin():
            while not done.is_set():
                ticks.append(time.perf_counter())

        spinner = threading.Thread(target=spin)
        spinner.start()
        time.sleep(0.01)
        started = time.perf_counter()
        stepping.fly(plan, 1e-4, 200_000, kind="c")     # ~0.1 s in the FMU, one foreign call
        ended = time.perf_counter()
        done.set()
        spinner.join()
    during = [t for t in ticks if started < t < ended]
    assert ended - started > 0.02
    assert len(during) > 1000, f"the spinning thread ran {len(during)} times during the flight"


def test_the_library_is_rebuilt_only_when_its_source_changes(tmp_path, monkeypatch):
    library = tmp_path / "stepper.so"
    first = ensure(STEPPER, library)
    assert first.rebuilt and holds_hash(library, source_hash(STEPPER))
    assert not ensure(STEPPER, library).rebuilt
    assert not holds_hash(library, "0" * 64)
    monkeypatch.setenv("TRAJMATCH_LOOP", "fast")
    with pytest.raises(RunError, match="TRAJMATCH_LOOP = 'fast'"):
        stepping.loop_kind()


def test_a_plan_is_checked_before_the_compiled_loop_flies_it(native_fmu_path):
    with FmuSession(native_fmu_path) as session:
        instance = session.instances["target"]
        plan = stepping.FlightPlan()
        port = plan.port(instance, ("altitude",))
        plan.records = [stepping.Record(port, 1)]
        plan.stop = (0, 3, 0.0)            # column 3 of a one-column record
        assert instance.initialise({}) is None
        with pytest.raises(RunError, match="refused by the compiled loop"):
            stepping.fly(plan, 0.01, 10, kind="c")
        bad = dataclasses.replace(plan, stop=None)
        assert stepping.fly(bad, 0.01, 10, kind="c").ok


def test_the_start_inside_the_flight_sets_every_kind_of_parameter_as_fmpy_did(native_fmu_path, monkeypatch):
    """The instance's start (reset, Boolean, String and Real parameters, initialisation) runs
    inside the flight call: runs whose Boolean and String parameters change from one run to
    the next fly what the fmpy start (FmuInstance.initialise) flies, in both loops."""
    scenario = load_scenario(EXAMPLE)
    s = scenario.experiment
    plain = scenario.fmu_parameters(scenario.objective.candidate, GUESS)
    assert isinstance(plain["earth"], str) and isinstance(plain["inverse_square_gravity"], bool)
    other = {**plain, "earth": "spherical", "inverse_square_gravity": not plain["inverse_square_gravity"],
             "h0": plain["h0"] * 0.9}
    with FmuSession(native_fmu_path) as session:
        instance = session.instances["candidate"]
        references = [reference_flight(instance, p, CANDIDATE_CHANNELS, s.step, 400) for p in (plain, other)]
        assert not np.array_equal(references[0], references[1])
        for loop in LOOPS:
            monkeypatch.setenv("TRAJMATCH_LOOP", loop)
            for k in (0, 1, 0, 1):
                flown = instance.run((plain, other)[k], CANDIDATE_CHANNELS, s.step, n_steps=400)
                assert flown.ok, flown.message
                np.testing.assert_array_equal(flown.trajectory.values, references[k], err_msg=f"{loop} {k}")


def test_a_refused_start_is_a_failed_flight_naming_the_call_and_the_next_run_recovers(native_fmu_path,
                                                                                       monkeypatch):
    """A parameter the FMU refuses at its start (here a value reference it does not have) ends
    the flight before its first row with the FMU's reason and no time; the instance's next
    run (reset again) flies the reference's numbers, in both loops alike."""
    scenario = load_scenario(EXAMPLE)
    parameters = scenario.fmu_parameters(scenario.objective.candidate, GUESS)
    with FmuSession(native_fmu_path) as session:
        instance = session.instances["candidate"]
        reference = reference_flight(instance, parameters, CANDIDATE_CHANNELS, 0.01, 50)
        messages = {}
        for loop in LOOPS:
            monkeypatch.setenv("TRAJMATCH_LOOP", loop)
            plan = stepping.FlightPlan()
            port = plan.port(instance, CANDIDATE_CHANNELS)
            plan.pre, plan.after, plan.records = [port], [port], [stepping.Record(port, len(CANDIDATE_CHANNELS))]
            typed = {"Real": {10**6: 1.0}, "Boolean": {}, "String": {}}
            plan.starts = [(0, stepping.Start(instance).prepare(typed, fresh=False))]
            instance.log.clear()
            flown = stepping.fly(plan, 0.01, 10, kind=loop)
            assert (flown.end, flown.call, flown.time, len(flown.rows[0])) == (
                stepping.FAILED, stepping.START_SET_REAL, 0.0, 0)
            messages[loop] = flown.problem(plan, ("ok", "warning", "discard", "error", "fatal"))
            again = instance.run(parameters, CANDIDATE_CHANNELS, 0.01, n_steps=50)
            assert again.ok
            np.testing.assert_array_equal(again.trajectory.values, reference, err_msg=loop)
    assert messages["c"] == messages["python"]
    assert "value reference 1000000" in messages["c"] and "(at t =" not in messages["c"]
