"""The worked example on the flat, spherical and WGS-84 Earth, side by side.

    .venv/bin/python scripts/compare_earth_models.py [--latitude 0 --longitude 0 --heading 90]

Writes a copy of models/scenarios/example.yaml per Earth model (the start
point and heading apply to the round models; the flat Earth's psi = 0 is the
same heading in its own frame), runs `trajmatch optimize` on each into
runs/earth/<model>/ and prints the window (duration, downrange), J of the
similarity guess and of the optimum, and the optimum design.
"""

import argparse
import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
OUT = ROOT / "runs" / "earth"


def scenario_for(earth: str, latitude: float, longitude: float, heading: float) -> Path:
    data = yaml.safe_load(EXAMPLE.read_text(encoding="utf-8"))
    data["scenario"]["fmu"] = str((EXAMPLE.parent / data["scenario"]["fmu"]).resolve())
    for component in data["components"].values():
        component["vehicle"] = str((EXAMPLE.parent / component["vehicle"]).resolve())
    data["environment"]["earth"] = earth
    if earth != "flat":
        state = data["initial_state"]
        state.pop("psi_deg", None)
        state.update(latitude_deg=latitude, longitude_deg=longitude, heading_deg=heading)
    path = OUT / f"{earth}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def window(folder: Path) -> tuple[float, float]:
    """(duration s, horizontal distance of the target's o from its start, km)."""
    with (folder / "trajectories.csv").open(newline="") as stream:
        rows = [row for row in csv.DictReader(line for line in stream if not line.startswith("#"))]
    first, last = rows[0], rows[-1]
    dx = float(last["target_X"]) - float(first["target_X"])
    dy = float(last["target_Y"]) - float(first["target_Y"])
    return float(last["time_s"]), math.hypot(dx, dy) / 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--latitude", type=float, default=0.0, help="start latitude (deg)")
    parser.add_argument("--longitude", type=float, default=0.0, help="start longitude (deg)")
    parser.add_argument("--heading", type=float, default=90.0, help="heading of the round models (deg)")
    args = parser.parse_args()
    print("| Earth | window (s) | downrange (km) | J guess | J optimum | m | x_cm | Ixx | I |")
    print("|---|---|---|---|---|---|---|---|---|")
    for earth in ("flat", "spherical", "wgs84"):
        scenario = scenario_for(earth, args.latitude, args.longitude, args.heading)
        folder = OUT / earth
        subprocess.run([sys.executable, "-m", "orchestrator.cli.app", "optimize", str(scenario), "-o", str(folder),
                        "--force"], check=True, capture_output=True, cwd=ROOT)
        result = json.loads((folder / "result.json").read_text(encoding="utf-8"))
        duration, downrange = window(folder)
        p = result["parameters"]
        print(f"| {earth} | {duration:.2f} | {downrange:.1f} | {result['J_initial']:.4e} | {result['J']:.4e} "
              f"| {p['m']:.4f} | {p['x_cm']:+.4f} | {p['Ixx']:.4f} | {p['I']:.4f} |")


if __name__ == "__main__":
    main()
