"""Issue 31's composite case: two synthetic flights with a 5-sigma q gyro bias, time tags 20 ms
late and 1 % wild points at 10-30 sigma, fitted from the box centre with a bias and a time
offset per flight and a soft_l1 loss at 3 sigma (scripts/benchmarks/composite.py profiles it).

At the fit, x_cm is determined to 3e-5 of its range and the end of the steep flight moves by
13 sigma per default step (1e-4 of the range): its samples cross the loss' bend (3 sigma)
within one step, so a difference quotient of the robust residual r' was 25 % off the slope,
and at the bounds' step (1e-3) the bounds of m, I, C_A_scale and the steep flight's offset came
out 3 times too small. The plain residual r is differenced instead and carried to r' by the
chain rule (matching.loss.residual_slope): the fit converges in 1.2 times the trajectories of
the same flights without the errors (5 times before, with a step refinement), and its bounds
are those of r' differenced on a step small enough to see no bend."""

import math
import sys

import numpy as np
import pytest
import yaml

import trajmatch
from orchestrator.config.scenario import load_scenario
from orchestrator.engines.serial import SerialEngine
from orchestrator.fmi.master import FmuInstance
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.evaluation import Evaluation
from orchestrator.matching.experiments import ExperimentEvaluator, ExperimentSet
from orchestrator.matching.information import cramer_rao
from orchestrator.matching.jacobian import difference_points, slope
from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import make_synthetic_telemetry as generator  # noqa: E402

TRUTH = {"m": 12.5, "x_cm": -0.08, "Ixx": 0.66, "I": 5.9, "C_A_scale": 1.07}
BIAS_DPS, DELAY_S, SEED = 0.25, 0.020, 4
STEEP = {"flight_path_angle_deg": -40.0, "p_bar_rad_s": 4.0}
FLIGHTS = ("flight", "steep")


def _scenario(folder, errors: bool, optimization: dict | None = None) -> str:
    """The two flights (seed SEED, the steep one's SEED + 500) and sensor_errors.yaml's recipe: with
    errors, its bias and offset free per flight and soft_l1; without, neither (the clean fit)."""
    options = {"bias": {"q_dps": BIAS_DPS}, "tag_delay_s": DELAY_S, "wild": (0.01, 10.0, 30.0)} if errors else {}
    text = yaml.safe_load((ROOT / "models" / "scenarios" / "sensor_errors.yaml").read_text()
                          .replace("../vehicles/", f"{ROOT}/models/vehicles/"))
    template = text["experiments"][0]
    if not errors:
        template["reference"]["channels"]["q"].pop("bias")
        template["reference"].pop("time_offset_s")
    text["experiments"] = []
    for k, (name, state) in enumerate((("flight", None), ("steep", STEEP))):
        data = folder / f"{name}{'_errors' if errors else ''}.csv"
        start = {"flight_path_angle": math.radians(STEEP["flight_path_angle_deg"]), "p_bar": STEEP["p_bar_rad_s"]}
        generator.main(SEED + 500 * k, data, truth=TRUTH, rate_hz=20.0, start=start if state else None, **options)
        experiment = yaml.safe_load(yaml.safe_dump(template))
        experiment.update(name=name, **({"initial_state": state} if state else {}))
        experiment["reference"]["file"] = str(data)
        if errors:
            experiment["reference"]["loss"] = {"kind": "soft_l1", "scale_sigma": 3.0}
        text["experiments"].append(experiment)
    text["optimization"].update(optimization or {})
    path = folder / f"{'composite' if errors else 'clean'}.yaml"
    path.write_text(yaml.safe_dump(text, sort_keys=False))
    return str(path)


def _fit(monkeypatch, path, out):
    """The fit and the trajectories it flew (FMU runs)."""
    flown = []
    run = FmuInstance.run
    monkeypatch.setattr(FmuInstance, "run", lambda self, *a, **k: flown.append(1) or run(self, *a, **k))
    fit = trajmatch.optimise(path, out)
    monkeypatch.setattr(FmuInstance, "run", run)
    return fit, len(flown)


@pytest.fixture(scope="module")
def composite(tmp_path_factory, native_fmu_path):
    """(scenario, fit, its trajectories, the clean fit's trajectories)."""
    folder = tmp_path_factory.mktemp("composite")
    path = _scenario(folder, True)
    with pytest.MonkeyPatch.context() as monkeypatch:
        fit, flown = _fit(monkeypatch, path, folder / "run")
        return path, fit, flown, _fit(monkeypatch, _scenario(folder, False), folder / "clean")[1]


def test_the_composite_fit_converges_to_the_truth_in_twice_the_clean_fits_trajectories(composite):
    _path, fit, flown, clean = composite
    assert str(fit.status) == "converged", fit.message
    truth = {**TRUTH, **{f"bias_q@{n}": math.radians(BIAS_DPS) for n in FLIGHTS},
             **{f"time_offset@{n}": DELAY_S for n in FLIGHTS}}
    worst = {k: abs(fit.parameters[k] - truth[k]) / fit.crlb[k] for k in truth}
    assert max(worst.values()) < 3.0, worst
    assert flown <= 2 * clean, (flown, clean)     # 255 against 212 (1,386 against 278 before)


def test_its_bounds_are_those_of_the_robust_residual_on_a_step_that_sees_no_bend(composite):
    """F = sum_e J_e'^T J_e' with J_e' the central difference of r' itself at 1e-6 of each range
    (the steep flight's samples then move by at most 0.13 sigma): the reported bounds agree to 1 %."""
    path, fit, _flown, _clean = composite
    scenario = load_scenario(path)
    space = DesignSpace.for_scenario(scenario)
    z = space.to_scaled(dict(fit.parameters))
    pairs = difference_points(z, 1e-6, "central")
    with ExperimentEvaluator(scenario) as evaluator:
        each = ExperimentSet(SerialEngine(evaluator), scenario).each([space.to_design(p) for pair in pairs
                                                                      for p in pair])

    columns = {n: np.column_stack([slope(a, each[2 * i][n].residual, b, each[2 * i + 1][n].residual)
                                   for i, (a, b) in enumerate(pairs)]) for n in FLIGHTS}
    F = sum(J.T @ J for J in columns.values())
    bounds = dict(zip(space.free, cramer_rao(F).si(space.span).tolist(), strict=True))
    for name, bound in bounds.items():
        assert fit.crlb[name] == pytest.approx(bound, rel=0.01), name


def test_differencing_the_robust_residual_itself_stalls_and_a_finer_step_rescues_it(tmp_path, monkeypatch,
                                                                                      composite):
    """Without the chain rule (r' differenced, centrally as before it): TRF stalls with gain left at
    the default step, and the run refines its step (matching.optimize, _Objective.refine_step) to
    1e-6 and converges, at several times the trajectories."""
    path, _fit_done, flown, _clean = composite
    monkeypatch.setattr(Evaluation, "differenced", property(lambda evaluation: evaluation.residual))
    monkeypatch.setattr(Evaluation, "chained", lambda evaluation, columns: columns)
    text = yaml.safe_load(open(path).read())
    text["optimization"]["jacobian"] = "central"
    central = tmp_path / "central.yaml"
    central.write_text(yaml.safe_dump(text, sort_keys=False))
    fit, stalled = _fit(monkeypatch, str(central), tmp_path / "run")
    assert str(fit.status) == "converged", fit.message
    assert "finite-difference step refined to 1e-06" in fit.message
    assert stalled > 3 * flown, (stalled, flown)
