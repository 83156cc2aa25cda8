"""Thrust augmentation's goals on a design of thrust_augmented.yaml (docs/examples.md, "Thrust-augmented
example"): the speed channel's SMM epsilon over the old window (400,000 -> 245,000 ft) <= 1e-4
and over the whole window <= 1e-3; J and epsilon per channel for both windows, with thrust and
with the motor's mode off; the lowest altitude with the speed matched (|dV|/V <= 1e-3); the
optimisation's evaluations (<= 300) and wall time (<= 60 s) from its result.json.

Usage: .venv/bin/python scripts/benchmark_thrust.py [runs/thrust/result.json]
(the design of an optimize run: its parameters, every free one; default: the scenario's start).
"""

import json
import sys
from pathlib import Path

from orchestrator.config.scenario import load_scenario
from orchestrator.matching.evaluation import Evaluator
from orchestrator.studies.thrust import thrust_study

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "models" / "scenarios" / "thrust_augmented.yaml"
GOALS = {"old": 1e-4, "whole": 1e-3}


def main() -> None:
    scenario = load_scenario(SCENARIO)
    result = json.loads(Path(sys.argv[1]).read_text()) if len(sys.argv) > 1 else None
    design = result["parameters"] if result else scenario.design(scenario.objective.candidate)
    print("design: " + ", ".join(f"{k} = {v:.6g}" for k, v in design.items()))
    with Evaluator(scenario) as evaluator:
        study = thrust_study(evaluator, design)
    names = evaluator.target.names[:11]
    weights = scenario.objective.weights
    comparison = study.comparison
    for flight, entry in comparison["flights"].items():
        print(f"{flight}: ok={entry['ok']} {entry['message']}")
        for window, goal in GOALS.items():
            if not entry["ok"]:
                continue
            scores = entry[window]
            verdict = "meets" if scores["speed_epsilon"] <= goal else "misses"
            print(f"  {comparison['windows'][window]['label']}: speed epsilon {scores['speed_epsilon']:.3g} "
                  f"({verdict} {goal:g}); J {scores['J']:.5g}; epsilon {scores['epsilon']:.4g}")
            for key in ("J_channels", "epsilon_channels"):
                print(f"    {key:16s} " + " ".join(f"{n}={v:.3g}" for n, v, w in
                                                    zip(names, scores[key].values(), weights, strict=True) if w))
        if entry["ok"]:
            matched = entry["speed_matched_to"]
            print(f"  speed matched (|dV|/V <= {comparison['speed_matched_tolerance']:g}) down to "
                  f"{matched['altitude_ft']:,.0f} ft (t = {matched['time_s']:.2f} s"
                  f"{', the whole window' if matched['whole_window'] else ''}); "
                  f"max |dV|/V {matched['max_relative_error']:.3g}")
    motor = study.summary
    print(f"motor: m_p {motor['propellant_mass_kg']:.4f} kg at {motor['propellant_station_m']:+.4f} m; "
          f"total impulse {motor['total_impulse_N_s']:.1f} N s, peak thrust {motor['peak_thrust_N']:.1f} N, "
          f"burn time {motor['burn_time_s']:.2f} s, propellant left {motor['propellant_left_kg']:.4f} kg")
    if result:
        evaluations = result.get("evaluations_total", result["evaluations"])
        print(f"optimisation ({result['fmu_kind']} FMU): {result['evaluations']} SLSQP evaluations, "
              f"{evaluations} in all ({'meets' if evaluations <= 300 else 'misses'} 300), "
              f"{result['wall_time_s']:.1f} s ({'meets' if result['wall_time_s'] <= 60 else 'misses'} 60 s)")


if __name__ == "__main__":
    main()
