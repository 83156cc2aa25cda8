"""Several experiments and file references (issue 18): the synthetic telemetry fit and its
Cramer-Rao bounds, samples at their own times, shared and per-experiment parameters, bad files."""

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.engines.serial import SerialEngine
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.experiments import ExperimentSet, case_evaluator
from orchestrator.matching.optimize import Settings, optimise
from orchestrator.studies.fit import information

ROOT = Path(__file__).resolve().parents[2]
TELEMETRY = ROOT / "models" / "scenarios" / "telemetry.yaml"
TRUTH = {"m": 10.0, "x_cm": -0.05, "Ixx": 0.62, "I": 5.2, "C_A_scale": 1.05}   # scripts/make_synthetic_telemetry.py


def variant(text: str, folder: Path, fmu: Path, *, free: str | None = None, window: str | None = None) -> Path:
    """telemetry.yaml with absolute paths and its own FMU, optionally fewer free parameters or a window."""
    text = re.sub(r"^  fmu: .*$", f"  fmu: {fmu}", text, count=1, flags=re.M)
    if free:    # the others held: m = 10 kg on the candidate, C_A_scale at the FMU's 1
        text = re.sub(r"  free: \[[^\]]*\]", f"  free: [{free}]", text)
        text = re.sub(r"  constraints:.*?\n  method:", "  method:", text, flags=re.S)
        text = text.replace("    C_A_scale: [0.8, 1.2]\n", "")
        text = text.split("\n# Which flight to fly next")[0] + "\n"   # its flight_design: ranks m
        text = text.replace("    vehicle: ../vehicles/lightweight.yaml\n", "    vehicle: ../vehicles/lightweight.yaml\n"
                            "    parameters: {m: 10.0}\n")
    if window:
        text = re.sub(r"window_s: \[[^\]]*\]", f"window_s: {window}", text)
    text = text.replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    text = text.replace("../telemetry/", f"{ROOT / 'models' / 'telemetry'}/")
    path = folder / "telemetry.yaml"
    path.write_text(text)
    return path


def fit(scenario, evaluator, start: dict, **options):
    space = DesignSpace.for_scenario(scenario)
    experiments = ExperimentSet(SerialEngine(evaluator), scenario)
    settings = dataclasses.replace(Settings.of(scenario.optimization), **options)
    result = optimise(space, experiments, [("start", start)], settings)
    return space, experiments, result


def test_the_shipped_telemetry_fit_puts_the_truth_inside_three_bounds(tmp_path, native_fmu_path):
    scenario = load_scenario(variant(TELEMETRY.read_text(), tmp_path, native_fmu_path))
    with case_evaluator(scenario) as evaluator:
        space = DesignSpace.for_scenario(scenario)
        space, experiments, result = fit(scenario, evaluator, space.to_design(np.full(5, 0.5)))
        info = information(scenario, experiments, space, result.best.design)
    samples = int(scenario.experiments[0].reference.mask().sum())
    assert abs(result.best.J - samples) < 4 * np.sqrt(2 * samples)          # chi-square with n dof
    for name, truth in TRUTH.items():
        assert abs(result.best.design[name] - truth) < 3 * info.crlb["all"][name], name
    assert info.crlb["all"]["x_cm"] < 1e-3 * 0.25 * 10 and info.crlb["all"]["m"] > 1.0  # m flat: C_A / m


REFITS = 100
"""The issue asks for 20 refits. x_cm, Ixx and I are correlated here (|rho| > 0.9), so their
scatters move together and 20 refits estimate one standard deviation with a relative standard
error of 1/sqrt(38) = 16 %: with this seed 20 refits give 1.30 x the bound (the first 20 of the
100 below), other seeds 0.84 to 1.13. 100 refits (standard error 7 %) give 1.04."""


@pytest.mark.slow
def test_noisy_refits_scatter_as_the_cramer_rao_bounds(tmp_path, native_fmu_path):
    """REFITS refits of the determined parameters (x_cm, Ixx, I; m and C_A_scale are flat, see
    docs/examples.md) to the model at the truth plus seeded Gaussian noise of the stated sigma, at the
    file's own sample times (its 12 s, the gap, the missing cells). The RMS of
    (estimate - truth) / bound must be within 30 % of 1, for all and for each parameter."""
    scenario = load_scenario(variant(TELEMETRY.read_text(), tmp_path, native_fmu_path, free="x_cm, Ixx, I"))
    truth = {k: TRUTH[k] for k in ("m", "x_cm", "Ixx", "I")}
    with case_evaluator(scenario) as evaluator:
        data = evaluator.evaluators["flight"]
        reference = data.reference
        trajectory, ok, _ = data.fly(truth)
        assert ok
        columns = [data.outputs.index(c.output) for c in reference.channels]
        clean = np.column_stack([np.interp(reference.times, trajectory.times, trajectory.values[:, j])
                                 for j in columns])
        space = DesignSpace.for_scenario(scenario)
        sigma = np.array([c.sigma for c in reference.channels])
        rng = np.random.default_rng(7)
        data.reference = dataclasses.replace(reference, values=np.where(np.isnan(reference.values), np.nan, clean))
        bounds = information(scenario, ExperimentSet(SerialEngine(evaluator), scenario), space, truth).crlb["all"]
        errors = []
        for _ in range(REFITS):
            noisy = clean + rng.standard_normal(clean.shape) * sigma
            data.reference = dataclasses.replace(reference, values=np.where(np.isnan(reference.values), np.nan, noisy))
            _space, _experiments, result = fit(scenario, evaluator, truth, ftol=1e-8)   # << the bounds
            assert result.status in ("converged", "stopped")
            errors.append([(result.best.design[p] - truth[p]) / bounds[p] for p in space.free])
    errors = np.array(errors)
    assert abs(np.sqrt(np.mean(errors**2)) - 1.0) < 0.3
    assert np.all(np.abs(np.std(errors, axis=0, ddof=1) - 1.0) < 0.3)
    assert np.all(np.abs(errors) < 4.5)


BAD_FILES = [
    ("t,u_mps\n0.0,1.0\n0.1,abc\n", "line 3, column 2 (u_mps): 'abc' is not a number"),
    ("t,u_mps\n0.0,1.0\n0.0,2.0\n", "line 3, column 1 (t): time 0 s does not increase"),
    ("t,speed\n0.0,1.0\n0.1,2.0\n", "line 1: no column 'u_mps'"),
]


@pytest.mark.parametrize("content, words", BAD_FILES)
def test_a_bad_reference_file_is_bad_input_naming_file_line_and_column(tmp_path, native_fmu_path, capsys,
                                                                       content, words):
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    text = TELEMETRY.read_text().replace("../telemetry/synthetic_flight.csv", str(bad))
    text = re.sub(r"      channels:.*?\n      window_s", "      channels:\n        u: {column: u_mps, unit: m/s, "
                  "sigma: 0.5}\n      window_s", text, flags=re.S)
    path = variant(text, tmp_path, native_fmu_path)
    assert main(["optimize", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    error = capsys.readouterr().err
    assert str(bad) in error and words in error


THREE = ROOT / "models" / "scenarios" / "three_entries.yaml"


def two_experiments(folder: Path, fmu: Path, extra_experiment: str = "", free: str = "x_cm, Ixx") -> Path:
    """three_entries.yaml cut to entry_20 and entry_30 (q0 0.02 and 0.03 rad/s), 400,000 to 330,000 ft,
    the candidate at the target's m and I."""
    text = THREE.read_text()
    text = re.sub(r"^  fmu: .*$", f"  fmu: {fmu}", text, count=1, flags=re.M)
    text = text.replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    text = re.sub(r"  - name: entry_25\n.*?reference: target\n", "", text, flags=re.S)
    text = text.replace("initial_state: {flight_path_angle_deg: -30.0}",
                        "initial_state: {flight_path_angle_deg: -30.0, q_rad_s: 0.03}" + extra_experiment)
    text = text.replace("altitude_below_ft: 245000", "altitude_below_ft: 330000")
    text = text.replace("  candidate:\n    vehicle: " + f"{ROOT / 'models' / 'vehicles'}/lightweight.yaml\n",
                        "  candidate:\n    vehicle: " + f"{ROOT / 'models' / 'vehicles'}/lightweight.yaml\n"
                        "    parameters: {m: 10.0, I: 5.2}\n")
    text = re.sub(r"  free: \[[^\]]*\][^\n]*", f"  free: [{free}]", text)
    text = re.sub(r"  constraints:.*?\n  method:", "  method:", text, flags=re.S)
    q0 = "q0" in free
    text = text.replace("  start: similarity", "  start: {x_cm: -0.03, Ixx: 0.65" + (", q0: 0.025}" if q0 else "}"))
    text = text.replace("    C_A_scale: [0.8, 1.2]\n", "    q0: [0.0, 0.05]\n" if q0 else "")
    path = folder / "two.yaml"
    path.write_text(text)
    return path


def test_shared_and_per_experiment_parameters_are_recovered_together(tmp_path, native_fmu_path):
    text = two_experiments(tmp_path, native_fmu_path, free="x_cm, Ixx, q0").read_text()
    path = tmp_path / "per.yaml"
    path.write_text(text.replace("  method: least_squares", "  per_experiment: [q0]\n  method: least_squares"))
    scenario = load_scenario(path)
    assert scenario.optimization.free == ("x_cm", "Ixx", "q0@entry_20", "q0@entry_30")
    truth = {"x_cm": -0.05, "Ixx": 0.62, "q0@entry_20": 0.02, "q0@entry_30": 0.03}
    with case_evaluator(scenario) as evaluator:
        space = DesignSpace.for_scenario(scenario)
        start = scenario.optimization.start
        _space, _experiments, result = fit(scenario, evaluator, {**space.fixed, **start})
    error = np.abs(space.to_scaled(result.best.design) - space.to_scaled(truth))
    assert result.status == "converged", result.best.message
    assert error.max() <= 1e-6


def test_a_file_reference_at_its_own_times_with_a_gap_gives_the_grid_optimum(tmp_path, native_fmu_path):
    """The target's own states, written at times shifted by 4.3 ms off the grid with a 0.5 s gap and
    fitted as a file, give the optimum of the same target on the grid (a component reference) to
    1e-6 of each range. The file's values are the target flown on a 1 ms grid: the fit's linear
    interpolation from the 10 ms master grid is the only difference."""
    grid = load_scenario(two_experiments(tmp_path, native_fmu_path))
    with case_evaluator(grid) as evaluator:
        space = DesignSpace.for_scenario(grid)
        start = {**space.fixed, "x_cm": -0.03, "Ixx": 0.65}
        _s, _e, on_grid = fit(grid, evaluator, start)
    # the same flights as files
    fine = dataclasses.replace(grid, experiment=dataclasses.replace(grid.experiment, step=0.001, max_step=0.001))
    from orchestrator.fmi.master import FmuSession

    text = two_experiments(tmp_path, native_fmu_path).read_text()
    for e in grid.experiments:
        single = dataclasses.replace(fine.for_experiment(e.name), experiments=())
        with FmuSession(native_fmu_path, ("target",)) as session:
            flown = session.instances["target"].run(single.fmu_parameters("target"), ("u", "v", "w", "q", "r",
                                                                                   "altitude"), 0.001,
                                                    stop_below=single.experiment.stop_altitude_m).trajectory
        times = np.arange(0.0043, flown.times[-1] - 0.02, 0.01)
        times = times[(times < 2.0) | (times > 2.5)]
        rows = ["t,u,v,w,q,r"] + [f"{float(t)!r}," + ",".join(repr(float(np.interp(t, flown.times, flown.channel(c))))
                                                     for c in "uvwqr".replace("", " ").split()) for t in times]
        data = tmp_path / f"{e.name}.csv"
        data.write_text("\n".join(rows) + "\n")
        channels = "".join(f"        {c}: {{column: {c}, unit: {u}, sigma: {s}}}\n"
                           for c, u, s in (("u", "m/s", 1.0), ("v", "m/s", 1.0), ("w", "m/s", 1.0),
                                           ("q", "rad/s", 0.001), ("r", "rad/s", 0.001)))
        text = text.replace(f"  - name: {e.name}\n", f"  - name: {e.name}\n", 1)
        text = re.sub(rf"(  - name: {e.name}\n    initial_state: [^\n]*\n)    reference: target\n",
                      rf"\1    reference:\n      file: {data}\n      time: {{column: t, unit: s}}\n"
                      f"      channels:\n{channels}", text)
    path = tmp_path / "files.yaml"
    path.write_text(text)
    files = load_scenario(path)
    assert all(e.from_file for e in files.experiments)
    with case_evaluator(files) as evaluator:
        _s, _e, from_files = fit(files, evaluator, start)
    difference = np.abs(space.to_scaled(from_files.best.design) - space.to_scaled(on_grid.best.design))
    assert on_grid.status == "converged" and from_files.status in ("converged", "stopped")
    assert difference.max() <= 1e-6, difference


def test_the_interpolation_to_the_samples_is_far_below_the_noise(native_fmu_path):
    """The cubic spline through the 10 ms master grid against the same flight on a 1 ms grid, at
    times 4 ms off the master grid: below 1e-3 of the telemetry's sigma on every channel."""
    from orchestrator.fmi.master import FmuSession
    from orchestrator.matching.experiments import interpolate

    scenario = load_scenario(TELEMETRY)
    parameters = scenario.fmu_parameters("candidate", {"m": 10.0, "x_cm": -0.05, "Ixx": 0.62, "I": 5.2})
    names = ("u", "v", "w", "q", "r")
    with FmuSession(native_fmu_path, ("flight",)) as session:
        fine = session.instances["flight"].run(parameters, names, 0.001, n_steps=12_000).trajectory
        grid = session.instances["flight"].run(parameters, names, 0.01, n_steps=1_200).trajectory
    k = np.arange(4, 11_990, 10)                        # t = 0.004, 0.014, ... s
    error = np.max(np.abs(interpolate(grid.times, grid.values, fine.times[k]) - fine.values[k]), axis=0)
    sigma = np.array([c.sigma for c in scenario.experiments[0].reference.channels])
    assert np.all(error < 1e-3 * sigma), dict(zip(names, error, strict=True))


def test_the_experiments_fly_in_parallel_on_a_pool_with_the_serial_numbers(tmp_path, native_fmu_path):
    from orchestrator.engines.pool import ProcessPoolEngine

    scenario = load_scenario(two_experiments(tmp_path, native_fmu_path))
    designs = [{"m": 10.0, "I": 5.2, "x_cm": x, "Ixx": 0.62} for x in (-0.06, -0.05)]
    with case_evaluator(scenario) as evaluator:
        serial = ExperimentSet(SerialEngine(evaluator), scenario).map(designs)
    pool = ProcessPoolEngine(scenario, native_fmu_path, 2)
    try:
        parallel = ExperimentSet(pool, scenario).map(designs)
    finally:
        pool.close()
    assert [e.J for e in parallel] == [e.J for e in serial]
    assert serial[1].J < 1e-20 < serial[0].J
    for a, b in zip(parallel, serial, strict=True):
        np.testing.assert_array_equal(a.residual, b.residual)
