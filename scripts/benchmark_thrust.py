"""Thrust augmentation: the speed channel's SMM epsilon with and without thrust, over the old
window (400,000 -> 245,000 ft) and the whole window of thrust_augmented.yaml.

Usage: .venv/bin/python scripts/benchmark_thrust.py [runs/thrust/result.json]
(the design of an optimize run; default: the scenario's similarity start).
"""

import json
import sys
from pathlib import Path

import numpy as np

from orchestrator.config.scenario import load_scenario
from orchestrator.matching.evaluation import Evaluator
from orchestrator.matching.metrics import smm_epsilon, tracking_error

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "models" / "scenarios" / "thrust_augmented.yaml"
FT = 0.3048


def main() -> None:
    scenario = load_scenario(SCENARIO)
    design = json.loads(Path(sys.argv[1]).read_text())["parameters"] if len(sys.argv) > 1 else \
        {k: scenario.fmu_parameters("candidate")[k] for k in scenario.optimization.free}
    weights = scenario.objective.weights
    with Evaluator(scenario) as evaluator:
        target = evaluator.target
        altitude, speed = target.channel("altitude"), target.channel("speed")
        old = int(np.argmax(altitude <= 245000 * FT)) + 1
        motor = scenario.components["motor"].parameters
        for label, mode in (("thrust", "drag_compensation"), ("no thrust (motor mode off)", "off")):
            motor["mode"] = mode        # the same vehicle and propellant load, the law off
            flight = evaluator.fly_system(design)
            cand = flight.trajectories["candidate"]
            print(f"{label}: ok={flight.ok} {flight.message}")
            for name, end in (("400,000 -> 245,000 ft", old), (f"400,000 -> {altitude[-1] / FT:,.0f} ft", None)):
                sl = slice(0, end)
                eps_speed = np.max(np.abs(cand.channel("speed")[sl] - speed[sl])) / np.max(np.abs(speed[sl]))
                j, jc = tracking_error(target.times[sl], target.states[sl], cand.states[sl], weights)
                e, ec = smm_epsilon(target.states[sl], cand.states[sl], weights)
                print(f"  {name}: speed epsilon {eps_speed:.3g}; J {j:.4g}; epsilon {e:.3g}")
                print("    J per channel   " + " ".join(f"{n}={v:.3g}" for n, v, w in
                                                     zip(target.names[:11], jc, weights, strict=True) if w))
                print("    eps per channel " + " ".join(f"{n}={v:.3g}" for n, v, w in
                                                     zip(target.names[:11], ec, weights, strict=True) if w))
            if "thrust_applied" in cand.names:
                thrust = cand.channel("thrust_applied")
                burning = thrust > 0
                print(f"  peak thrust {thrust.max():.4g} N, total impulse "
                      f"{np.trapezoid(thrust, target.times):.4g} N s, "
                      f"burn time {burning.sum() * scenario.experiment.step:.4g} s, "
                      f"propellant left {cand.channel('propellant_remaining')[-1]:.4g} kg")


if __name__ == "__main__":
    main()
