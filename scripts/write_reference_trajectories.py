"""Rewrite tests/reference/example_trajectories.csv (the example's target and similarity guess).

Run only on purpose, after a change to the physics or the master has been
looked at and accepted:

    .venv/bin/python scripts/write_reference_trajectories.py

The file records the FMU source hash, the scenario's sha256 and the guess
design it was flown with; tests/matching/test_reference_trajectories.py
flies both again through the CLI's own path and compares every channel.
"""

from pathlib import Path

from orchestrator.builds.products import VEHICLE, ensure
from orchestrator.config.scenario import DESIGN_PARAMETERS, load_scenario
from orchestrator.io.trajectories import write_trajectories_csv
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.evaluation import Evaluator
from orchestrator.matching.similarity import guess_for

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
REFERENCE = ROOT / "tests" / "reference" / "example_trajectories.csv"


def main() -> None:
    build = ensure(VEHICLE)
    scenario = load_scenario(EXAMPLE)
    with Evaluator(scenario, build.path) as evaluator:
        guess = guess_for(scenario, evaluator, DesignSpace.for_scenario(scenario))
        flown, ok, message = evaluator.fly(guess.design)
        if not ok:
            raise SystemExit(f"the similarity guess failed: {message}")
        design = " ".join(f"{k}={guess.design[k]!r}" for k in DESIGN_PARAMETERS)
        write_trajectories_csv(REFERENCE, evaluator.target.times,
                               {"target": evaluator.target_states, "guess": flown.values},
                               comments=(f"fmu_source_hash: {build.source_hash}",
                                         f"config_sha256: {scenario.sha256}",
                                         f"guess: {design}",
                                         "written by scripts/write_reference_trajectories.py"))
    print(f"wrote {REFERENCE}")


if __name__ == "__main__":
    main()
