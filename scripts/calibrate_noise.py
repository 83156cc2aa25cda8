"""Calibration of the fit with estimated noise (a benchmark, not a test): N noise seeds of the
shipped synthetic telemetry (scripts/make_synthetic_telemetry.py), every channel's sigma
`estimate`, fitted in two boxes: the shipped bounds (models/scenarios/telemetry.yaml), which hold
most estimates of C_A_scale on a bound, and a wide one, which holds few (docs/matching.md,
"Calibration over noise seeds"). Per parameter: how often the truth lies within 2 reported Cramer-Rao bounds (95 %
expected of a calibrated bound), how many estimates end on a bound, and the empirical spread
sd(estimate - truth) over the mean reported bound; for the plain bound (result.json's
cramer_rao.bounds.all, OptimisationResult.crlb) and the corrected one (cramer_rao.corrected_bounds,
Morelli and Klein's for coloured residuals). The same for the well-determined combinations
(cramer_rao.combinations.named) and for 1 / C_A_scale and 1 / m (delta method: bound /
estimate^2), and the estimated sigmas against the true ones. Beside them, how often the tool's own 95 % interval
(result.json's intervals, OptimisationResult.intervals: the linear one where chi-square is
quadratic over it, else the profile likelihood's; studies.intervals) holds the truth, and how
many of each kind it gave.

    .venv/bin/python scripts/calibrate_noise.py --seeds 50
    .venv/bin/python scripts/calibrate_noise.py --seeds 50 --box wide
"""

import argparse
import contextlib
import io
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
from orchestrator.matching.combinations import COMBINATIONS  # noqa: E402

BOXES = {
    "shipped": {},
    # 1 / C_A_scale is what the data see (to about 0.6 of its value 0.95): C_A_scale to 5 and m
    # to 60 kg (C_A_scale / m is known to 2.5 %); I's upper bound is the I_upper constraint's
    # implied one at m = 60 (6 + 60 / 64), as least_squares needs to write it as a bound.
    "wide": {"C_A_scale": [0.2, 5.0], "m": [1.0e-6, 60.0], "I": [3.0, 6.9375]},
}
RECIPROCALS = ("C_A_scale", "m")
OUTPUTS = {"u": "u_mps", "v": "v_mps", "w": "w_mps", "q": "q_dps", "r": "r_dps"}


def scenario_for(data: Path, folder: Path, box: dict) -> Path:
    """The telemetry scenario over `data`, every sigma `estimate`, the bounds of `box` replacing
    the shipped ones."""
    text = (ROOT / "models" / "scenarios" / "telemetry.yaml").read_text()
    spec = yaml.safe_load(text.replace("../vehicles/", f"{ROOT}/models/vehicles/"))
    reference = spec["experiments"][0]["reference"]
    reference["file"] = str(data)
    for channel in reference["channels"].values():
        channel["sigma"] = "estimate"
    spec["optimization"]["bounds"].update(box)
    path = folder / "scenario.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def shipped_bounds() -> dict:
    spec = yaml.safe_load((ROOT / "models" / "scenarios" / "telemetry.yaml").read_text())
    return spec["optimization"]["bounds"]


def fit_seed(seed: int, folder: Path, box: dict) -> dict:
    """One seed's fit: its status, estimates, plain and corrected bounds, combinations, sigmas
    (declared units) and its 95 % intervals."""
    data = folder / f"flight_{seed}.csv"
    with contextlib.redirect_stdout(io.StringIO()):     # its "wrote ..." line
        generator.main(seed, data)
    fit = trajmatch.optimise(scenario_for(data, folder, box), folder / f"fit_{seed}", force=True)
    s = fit.summary
    return {"status": str(fit.status), "parameters": dict(fit.parameters), "plain": dict(fit.crlb),
            "corrected": dict((s["cramer_rao"].get("corrected_bounds") or {}).get("all", {})),
            "combinations": {row["name"]: (row["value"], row["plain"]["bound"], row["corrected"]["bound"])
                             for row in s["cramer_rao"].get("combinations", {}).get("named", [])},
            "sigmas": {o: v["sigma"] for o, v in s["noise_estimate"]["sigmas"]["flight"].items()},
            "intervals": dict(fit.intervals)}


def row(label: str, estimates, truth: float, plain, corrected, on_bound: str = "") -> str:
    e = np.asarray(estimates) - truth
    plain, corrected = np.asarray(plain), np.asarray(corrected)
    spread = float(np.std(e, ddof=1))
    return (f"  {label:22s} {np.mean(np.abs(e) <= 2 * plain):5.2f} {np.mean(np.abs(e) <= 2 * corrected):6.2f}"
            f"  {on_bound:>9s}  {spread:10.3g} {np.mean(plain):10.3g}  {spread / np.mean(plain):5.2f}"
            f" {spread / np.mean(corrected):6.2f}")


def report(name: str, box: dict, records: list[dict]) -> None:
    truth = generator.TRUTH
    bounds = {**shipped_bounds(), **box}
    done = [r for r in records if r["status"] == "converged"]
    print(f"\nbox {name}: " + ", ".join(f"{k} [{lo:g}, {hi:g}]" for k, (lo, hi) in bounds.items()))
    print(f"{len(records)} seeds, {len(done)} converged (the figures are theirs); the bound used: plain "
          "(cramer_rao.bounds.all, OptimisationResult.crlb), beside it the corrected one "
          "(cramer_rao.corrected_bounds.all)")
    print(f"  {'':22s} {'within 2 bounds':13s}  {'on bound':>9s}  {'sd(error)':>10s} {'mean bound':>10s}"
          f"  {'sd / mean bound':15s}")
    print(f"  {'':22s} {'plain':>5s} {'corr.':>6s}  {'low/high':>9s}  {'':10s} {'(plain)':>10s}  {'plain':>5s}"
          f" {'corr.':>6s}")
    for k, v in truth.items():
        estimates = [r["parameters"][k] for r in done]
        low, high = bounds[k]
        tolerance = 1e-6 * (high - low)
        on = f"{sum(x <= low + tolerance for x in estimates)}/{sum(x >= high - tolerance for x in estimates)}"
        print(row(k, estimates, v, [r["plain"][k] for r in done], [r["corrected"][k] for r in done], on))
    for combination in COMBINATIONS:
        if combination.name in done[0]["combinations"]:
            values = [r["combinations"][combination.name] for r in done]
            print(row(combination.name, [x[0] for x in values], combination.value(truth),
                      [x[1] for x in values], [x[2] for x in values]))
    for k in RECIPROCALS:       # delta method: sd(1/x) = sd(x) / x^2
        x = np.array([r["parameters"][k] for r in done])
        print(row(f"1/{k}", 1 / x, 1 / truth[k], np.array([r["plain"][k] for r in done]) / x ** 2,
                  np.array([r["corrected"][k] for r in done]) / x ** 2))
    print("  the tool's 95 % interval (intervals): holds the truth / linear, profile / open at a bound")
    for k, v in truth.items():
        found = [r["intervals"][k] for r in done]
        inside = np.mean([i["lower"] <= v <= i["upper"] for i in found])
        linear = sum(i["method"] == "linear" for i in found)
        opened = sum(i["lower_open"] or i["upper_open"] for i in found)
        print(f"  {k:22s} {inside:5.2f}   {linear}/{len(found) - linear} / {opened}")
    s = np.array([[r["sigmas"][o] for o in OUTPUTS] for r in done])
    true = np.array([generator.COLUMNS[c][3] for c in OUTPUTS.values()])
    print("  sigma estimated / true, mean (min..max): " + ", ".join(
        f"{o} {np.mean(s[:, i] / true[i]):.3f} ({np.min(s[:, i] / true[i]):.2f}..{np.max(s[:, i] / true[i]):.2f})"
        for i, o in enumerate(OUTPUTS)))


def main(seeds: int, boxes: list[str]) -> None:
    for name in boxes:
        records = []
        with tempfile.TemporaryDirectory() as tmp:
            for seed in range(1, seeds + 1):
                records.append(fit_seed(seed, Path(tmp), BOXES[name]))
        report(name, BOXES[name], records)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--box", choices=[*BOXES, "both"], default="both",
                        help="the shipped bounds, the wide box, or both (default)")
    options = parser.parse_args()
    main(options.seeds, list(BOXES) if options.box == "both" else [options.box])
