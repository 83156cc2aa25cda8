"""Calibration of the fit with estimated noise (a benchmark, not a test): N noise seeds of the
shipped synthetic telemetry (scripts/make_synthetic_telemetry.py), every channel's sigma
`estimate`; per parameter, how often the truth lies within 2 reported Cramer-Rao bounds (95 %
expected of a calibrated bound), and the estimated sigmas against the true ones.

    .venv/bin/python scripts/calibrate_noise.py --seeds 50
"""

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

import make_synthetic_telemetry as generator  # noqa: E402

import trajmatch  # noqa: E402


def scenario_for(data: Path, folder: Path) -> Path:
    text = (ROOT / "models" / "scenarios" / "telemetry.yaml").read_text()
    spec = yaml.safe_load(text.replace("../vehicles/", f"{ROOT}/models/vehicles/"))
    reference = spec["experiments"][0]["reference"]
    reference["file"] = str(data)
    for channel in reference["channels"].values():
        channel["sigma"] = "estimate"
    path = folder / "scenario.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def main(seeds: int) -> None:
    truth = generator.TRUTH
    errors, sigmas, statuses = {k: [] for k in truth}, [], []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for seed in range(1, seeds + 1):
            data = folder / f"flight_{seed}.csv"
            generator.main(seed, data)
            fit = trajmatch.optimise(scenario_for(data, folder), folder / f"fit_{seed}", force=True)
            statuses.append(str(fit.status))
            for k, v in truth.items():
                errors[k].append((fit.parameters[k] - v) / fit.crlb[k])
            record = fit.summary["noise_estimate"]["sigmas"]["flight"]
            sigmas.append([record[o]["sigma"] for o in ("u", "v", "w", "q", "r")])
    print(f"{seeds} seeds: {statuses.count('converged')} converged")
    for k, e in errors.items():
        e = np.array(e)
        print(f"  {k:10s} within 2 bounds: {np.mean(np.abs(e) <= 2):.3f}   "
              f"RMS error / bound {np.sqrt(np.mean(e**2)):.3f}")
    s = np.array(sigmas)
    true = np.array([generator.COLUMNS[c][3] for c in ("u_mps", "v_mps", "w_mps", "q_dps", "r_dps")])
    print("  sigma estimated / true, mean (min..max): " + ", ".join(
        f"{o} {np.mean(s[:, i] / true[i]):.3f} ({np.min(s[:, i] / true[i]):.2f}..{np.max(s[:, i] / true[i]):.2f})"
        for i, o in enumerate("uvwqr")))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    main(parser.parse_args().seeds)
