"""Write models/telemetry/synthetic_flight.csv: SYNTHETIC telemetry of a known design (not a test).

The lightweight vehicle is flown through the native FMU from the telemetry
scenario's start (models/scenarios/telemetry.yaml) with the stated TRUTH, on a
fine grid (1 ms), and sampled at 10 Hz with a timing jitter (uniform, +-JITTER_S),
a gap (GAP_S: no samples) and a few missing cells; Gaussian noise of the stated
sigma is added per channel, with a fixed seed. The file's header says all this.

    .venv/bin/python scripts/make_synthetic_telemetry.py
    .venv/bin/python scripts/make_synthetic_telemetry.py --bias-q-dps 0.25 --tag-delay-s 0.02 \
        --output models/telemetry/biased_late_flight.csv     # models/scenarios/sensor_errors.yaml's
"""

import dataclasses
from pathlib import Path

import numpy as np

from orchestrator.builds.products import NATIVE_VEHICLE, ensure
from orchestrator.config.scenario import load_scenario
from orchestrator.fmi.master import FmuSession

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "models" / "scenarios" / "telemetry.yaml"
OUTPUT = ROOT / "models" / "telemetry" / "synthetic_flight.csv"
TRUTH = {"m": 10.0, "x_cm": -0.05, "Ixx": 0.62, "I": 5.2, "C_A_scale": 1.05}
SEED = 20261218
RATE_HZ = 10.0
DURATION_S = 12.0
JITTER_S = 0.01
GAP_S = (5.0, 6.0)
FINE_STEP_S = 0.001
COLUMNS = {  # column: (FMU output, declared unit, factor from SI, sigma in the column's unit)
    "u_mps": ("u", "m/s", 1.0, 0.5), "v_mps": ("v", "m/s", 1.0, 0.5), "w_mps": ("w", "m/s", 1.0, 0.5),
    "q_dps": ("q", "deg/s", 180 / np.pi, 0.05), "r_dps": ("r", "deg/s", 180 / np.pi, 0.05)}


def fine_flight(fmu: Path, truth: dict = TRUTH, start: dict | None = None):
    """The truth's flight on the fine grid from the telemetry scenario's start (fields of its
    InitialState in `start` replaced, SI)."""
    scenario = load_scenario(SCENARIO)
    scenario = dataclasses.replace(scenario, experiment=dataclasses.replace(
        scenario.experiment, step=FINE_STEP_S, max_step=FINE_STEP_S),
        initial_state=dataclasses.replace(scenario.initial_state, **(start or {})))
    names = tuple(output for output, *_ in COLUMNS.values())
    with FmuSession(fmu, ("truth",)) as session:
        outcome = session.instances["truth"].run(scenario.fmu_parameters("candidate", truth), names, FINE_STEP_S,
                                                 n_steps=int(round((DURATION_S + 0.1) / FINE_STEP_S)))
    if not outcome.ok:
        raise SystemExit(f"the truth failed: {outcome.message}")
    return outcome.trajectory


def main(seed: int = SEED, path: Path = OUTPUT, bias: dict | None = None, tag_delay_s: float = 0.0,
         truth: dict | None = None, wild: tuple[float, float, float] | None = None,
         start: dict | None = None, rate_hz: float = RATE_HZ) -> list[tuple[int, str]]:
    """Write the telemetry of `seed` to `path` (the shipped file: the defaults). With sensor errors:
    bias (column -> constant added, in the column's unit) and tag_delay_s (every time tag late by
    this much: the sample tagged t + delay was measured at t); wild = (fraction, low, high): that
    fraction of the cells off by low..high sigma, either sign (their own seed); start: another
    entry (InitialState fields, SI); rate_hz: the sampling rate. Returns the wild cells as (file line, column)."""
    truth = truth or TRUTH
    flight = fine_flight(ensure(NATIVE_VEHICLE).path, truth, start)
    rng = np.random.default_rng(seed)
    nominal = np.arange(0.0, DURATION_S + 1e-9, 1 / rate_hz)
    times = np.clip(nominal + rng.uniform(-JITTER_S, JITTER_S, len(nominal)), 0.0, None)
    times = times[(times < GAP_S[0]) | (times > GAP_S[1])]
    bias = bias or {}
    lines = ["# SYNTHETIC TELEMETRY, not a measured flight: made by scripts/make_synthetic_telemetry.py",
             f"# truth: {', '.join(f'{k}={v}' for k, v in truth.items())} (lightweight vehicle, telemetry.yaml start"
             + (f" with {start}" if start else "") + ")",
             f"# sampled at {rate_hz:g} Hz with jitter uniform +-{JITTER_S:g} s, "
             f"no samples in {GAP_S[0]:g}..{GAP_S[1]:g} s, three missing cells",
             f"# noise: Gaussian, seed {seed}; sigma "
             + ", ".join(f"{c} {s:g} {u}" for c, (_o, u, _f, s) in COLUMNS.items())]
    if bias or tag_delay_s:
        lines.append(f"# sensor errors: bias {bias or 'none'}; time tags late by {tag_delay_s:g} s")
    lines.append("t," + ",".join(COLUMNS))
    data = {}
    for column, (output, _unit, factor, sigma) in COLUMNS.items():
        clean = np.interp(times, flight.times, flight.channel(output)) * factor
        data[column] = clean + bias.get(column, 0.0) + rng.normal(0.0, sigma, len(times))
    wild_cells = []
    if wild:
        fraction, low, high = wild
        pick = np.random.default_rng(seed + 1)
        for column, (_output, _unit, _factor, sigma) in COLUMNS.items():
            for k in np.flatnonzero(pick.random(len(times)) < fraction):
                data[column][k] += pick.choice([-1.0, 1.0]) * pick.uniform(low, high) * sigma
                wild_cells.append((k, column))
    missing = {(7, "q_dps"), (33, "u_mps"), (71, "r_dps")}
    for k, t in enumerate(times):
        cells = ["" if (k, c) in missing else f"{data[c][k]:.9g}" for c in COLUMNS]
        lines.append(f"{t + tag_delay_s:.6f}," + ",".join(cells))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path} ({len(times)} samples)")
    header = len(lines) - len(times)         # the file's lines before the first sample
    return [(header + int(k) + 1, column) for k, column in wild_cells if (k, column) not in missing]


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=SEED, help=f"the noise seed (default {SEED}, the shipped file's)")
    parser.add_argument("--output", type=Path, default=OUTPUT, help="the CSV to write (default: the shipped file)")
    parser.add_argument("--bias-q-dps", type=float, default=0.0, help="a constant q gyro bias (deg/s)")
    parser.add_argument("--tag-delay-s", type=float, default=0.0, help="every time tag late by this much (s)")
    options = parser.parse_args()
    main(options.seed, options.output, bias={"q_dps": options.bias_q_dps} if options.bias_q_dps else None,
         tag_delay_s=options.tag_delay_s)
