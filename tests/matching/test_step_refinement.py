"""A run that stalls with gain left refines its finite-difference step (matching.optimize,
_Objective.refine_step). Two synthetic flights with a 5-sigma q gyro bias, time tags 20 ms late
and 1 % wild points at 10-30 sigma, fitted from the box centre with the bias and offset terms and a
soft_l1 loss: x_cm is determined to 2e-5 of its range there, the residual curves on the scale of
the default step (1e-4 of the range), and the central difference of its column was 27 % off the
slope (seed 3). TRF then ended by `xtol` with gain left (10.8 chi-square), status `stopped`, m and
I near 7 Cramer-Rao bounds (CRB) from the truth; refined to 1e-6, it converges with the truth
within 3 CRB (here, seed 4)."""

import math
import sys

import yaml

import trajmatch
from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import make_synthetic_telemetry as generator  # noqa: E402

TRUTH = {"m": 12.5, "x_cm": -0.08, "Ixx": 0.66, "I": 5.9, "C_A_scale": 1.07}
BIAS_DPS, DELAY_S, SEED = 0.25, 0.020, 4
STEEP = {"flight_path_angle_deg": -40.0, "p_bar_rad_s": 4.0}


def test_a_stalled_fit_refines_its_step_and_reaches_the_truth(tmp_path, native_fmu_path):
    errors = {"bias": {"q_dps": BIAS_DPS}, "tag_delay_s": DELAY_S, "wild": (0.01, 10.0, 30.0), "rate_hz": 20.0}
    generator.main(SEED, tmp_path / "flight.csv", truth=TRUTH, **errors)
    generator.main(SEED + 500, tmp_path / "steep.csv", truth=TRUTH, **errors,
                   start={"flight_path_angle": math.radians(STEEP["flight_path_angle_deg"]),
                          "p_bar": STEEP["p_bar_rad_s"]})
    text = yaml.safe_load((ROOT / "models" / "scenarios" / "sensor_errors.yaml").read_text()
                          .replace("../vehicles/", f"{ROOT}/models/vehicles/"))
    template = text["experiments"][0]
    text["experiments"] = []
    for name, state in (("flight", None), ("steep", STEEP)):
        experiment = yaml.safe_load(yaml.safe_dump(template))
        experiment.update(name=name, **({"initial_state": state} if state else {}))
        experiment["reference"].update(file=str(tmp_path / f"{name}.csv"), loss={"kind": "soft_l1", "scale_sigma": 3.0})
        text["experiments"].append(experiment)
    path = tmp_path / "two.yaml"
    path.write_text(yaml.safe_dump(text, sort_keys=False))
    fit = trajmatch.optimise(str(path), tmp_path / "run")
    assert str(fit.status) == "converged", fit.message
    assert "finite-difference step refined to 1e-06" in fit.message
    truth = {**TRUTH, **{f"bias_q@{n}": math.radians(BIAS_DPS) for n in ("flight", "steep")},
             **{f"time_offset@{n}": DELAY_S for n in ("flight", "steep")}}
    worst = {k: abs(fit.parameters[k] - truth[k]) / fit.crlb[k] for k in truth}
    assert max(worst.values()) < 3.0, worst
