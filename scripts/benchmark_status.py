"""What the status and the fit quality say on synthetic telemetry of a known truth (not a test).

For each of SEEDS noise seeds, scripts/make_synthetic_telemetry.py writes the shipped
telemetry's samples with that seed's noise, and `trajmatch optimize` fits them with the
shipped recipe (models/scenarios/telemetry.yaml). Printed: how many fits end `converged`
(and how many the old test, omega <= 1e-6 alone, would have called converged), the
largest |estimate - truth| in Cramer-Rao bounds of the determined parameters (x_cm, Ixx,
I), and chi-square per degree of freedom. Then the same data with sigmas stated 10 times
too small (a mis-stated noise): every fit must carry the fit-quality warning.

    .venv/bin/python scripts/benchmark_status.py [--seeds 60]
"""

import argparse
import contextlib
import io
import json
import re
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import make_synthetic_telemetry as synthetic  # noqa: E402

from orchestrator.cli import main as trajmatch  # noqa: E402

TELEMETRY = ROOT / "models" / "scenarios" / "telemetry.yaml"
DETERMINED = ("x_cm", "Ixx", "I")


def scenario_for(folder: Path, csv: Path, sigma_factor: float = 1.0) -> Path:
    text = TELEMETRY.read_text().replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    text = text.replace("../telemetry/synthetic_flight.csv", str(csv))
    if sigma_factor != 1.0:
        text = re.sub(r"sigma: ([0-9.e-]+)", lambda m: f"sigma: {float(m.group(1)) * sigma_factor:g}", text)
    path = folder / f"scenario_{sigma_factor:g}.yaml"
    path.write_text(text)
    return path


def fit(scenario: Path, out: Path) -> dict:
    with contextlib.redirect_stdout(io.StringIO()):
        code = trajmatch(["optimize", str(scenario), "-o", str(out), "--force", "--quiet"])
    if code not in (0,):
        raise SystemExit(f"{scenario}: exit {code}")
    return json.loads((out / "result.json").read_text())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=60)
    seeds = range(1, parser.parse_args().seeds + 1)
    rows, warned, good_warned = [], 0, 0
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(temporary)
        for seed in seeds:
            csv = folder / f"flight_{seed}.csv"
            with contextlib.redirect_stdout(io.StringIO()):
                synthetic.main(seed, csv)
            result = fit(scenario_for(folder, csv), folder / f"fit_{seed}")
            bounds = result["cramer_rao"]["bounds"]["all"]
            error = max(abs(result["parameters"][p] - synthetic.TRUTH[p]) / bounds[p] for p in DETERMINED)
            rows.append((result["status"], result["optimality"]["measure"], error,
                         result["fit_quality"]["per_degree_of_freedom"]))
            good_warned += result["fit_quality"]["warning"] is not None
            wrong = fit(scenario_for(folder, csv, 0.1), folder / f"wrong_{seed}")
            warned += wrong["fit_quality"]["warning"] is not None
    n = len(rows)
    converged = sum(status == "converged" for status, *_ in rows)
    old = sum(omega <= 1e-6 for _s, omega, *_ in rows)
    errors = sorted(error for *_x, error, _q in rows)
    ratios = sorted(q for *_x, q in rows)
    print(f"{n} seeds: {converged} converged ({100 * converged / n:.0f} %); by omega <= 1e-6 alone {old}")
    print(f"largest |estimate - truth| / CRB over {', '.join(DETERMINED)}: median {errors[n // 2]:.2f}, "
          f"max {errors[-1]:.2f}")
    print(f"chi-square per degree of freedom: {ratios[0]:.3f} to {ratios[-1]:.3f}, median {ratios[n // 2]:.3f}; "
          f"{good_warned} warned")
    print(f"sigmas stated 10 x too small: {warned} of {n} fits warned")


if __name__ == "__main__":
    main()
