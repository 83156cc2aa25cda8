"""A fit does not depend on the order its channels are written in (issue: reliability round 4,
item 22: the shipped telemetry fit ended `converged` with its channels as u, v, w, q, r and
`stopped` as q, r, u, v, w on the same data)."""

import json
import re
from pathlib import Path

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
TELEMETRY = ROOT / "models" / "scenarios" / "telemetry.yaml"


def reordered(tmp_path: Path) -> Path:
    """telemetry.yaml with its channel lines as q, r, u, v, w (absolute paths)."""
    text = TELEMETRY.read_text().replace("../", f"{ROOT / 'models'}/")
    lines = {name: re.search(rf"^ *{name}: \{{column: .*$", text, re.M).group(0) for name in "uvwqr"}
    block = "\n".join(lines[name] for name in "uvwqr")
    assert block in text
    text = text.replace(block, "\n".join(lines[name] for name in "qruvw"))
    path = tmp_path / "reordered.yaml"
    path.write_text(text)
    return path


def test_channels_load_in_the_fmus_output_order(tmp_path):
    channels = load_scenario(reordered(tmp_path)).experiments[0].reference.channels
    assert [c.output for c in channels] == ["u", "v", "w", "q", "r"]


def test_the_telemetry_fit_is_the_same_whatever_the_channel_order(tmp_path):
    results = {}
    for name, scenario in (("shipped", TELEMETRY), ("reordered", reordered(tmp_path))):
        assert main(["optimize", str(scenario), "-o", str(tmp_path / name), "--quiet"]) == 0
        results[name] = json.loads((tmp_path / name / "result.json").read_text())
    shipped, other = results["shipped"], results["reordered"]
    assert other["status"] == shipped["status"] == "converged"
    assert other["parameters"] == shipped["parameters"]          # to the bit
    assert other["J"] == shipped["J"] and other["optimality"] == shipped["optimality"]
