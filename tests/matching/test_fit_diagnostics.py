"""Residual diagnostics and well-determined combinations of a real fit (issue 31, items 4 and 5):
the shipped telemetry (white noise by construction, scripts/make_synthetic_telemetry.py), the
same samples with a sensor bias added to u, and with their time column shifted by 10 ms."""

import json
from pathlib import Path

import pytest

from orchestrator.cli import main

ROOT = Path(__file__).resolve().parents[2]
TELEMETRY = ROOT / "models" / "scenarios" / "telemetry.yaml"
CSV = ROOT / "models" / "telemetry" / "synthetic_flight.csv"


def variant(folder: Path, shift_s: float = 0.0, bias_u: float = 0.0) -> Path:
    """telemetry.yaml on a copy of its samples: times + shift_s, u + bias_u (m/s)."""
    lines = []
    for line in CSV.read_text().splitlines():
        if line.startswith("#") or line.startswith("t,"):
            lines.append(line)
            continue
        cells = line.split(",")
        cells[0] = f"{float(cells[0]) + shift_s:.6f}"
        if cells[1]:
            cells[1] = f"{float(cells[1]) + bias_u:.9g}"
        lines.append(",".join(cells))
    csv = folder / "flight.csv"
    csv.write_text("\n".join(lines) + "\n")
    text = TELEMETRY.read_text().replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    scenario = folder / "telemetry.yaml"
    scenario.write_text(text.replace("../telemetry/synthetic_flight.csv", str(csv)))
    return scenario


def fit(scenario: Path, out: Path, capsys) -> tuple[dict, str]:
    assert main(["optimize", str(scenario), "-o", str(out), "--quiet"]) == 0
    return json.loads((out / "result.json").read_text()), capsys.readouterr().out


def test_the_shipped_telemetry_residuals_are_white_and_its_combinations_determined(tmp_path, capsys):
    """Every channel white (p > 0.01; no lag summed), so the corrected bounds are the plain ones
    rescaled by each channel's residual RMS (0.92 to 1.06): within 6 %. C_A_scale/m is known to
    2.3 % where m and C_A_scale alone are known to 69 %; I - m x_cm^2 to 0.10 %; the best
    determined direction of F is the inertia ratio's (cos 0.96). Measured on the shipped file."""
    result, out = fit(TELEMETRY, tmp_path / "fit", capsys)
    cr = result["cramer_rao"]
    channels = cr["residual_diagnostics"]["flight"]
    assert list(channels) == ["u", "v", "w", "q", "r"]
    for c in channels.values():
        assert c["white"] and c["ljung_box_p"] > 0.01 and c["lags"] == 20 and len(c["rho"]) == 20
        assert c["samples"] in (110, 111) and c["truncation_lag"] == 0 and 0.9 < c["rms"] < 1.1
        assert c["band"] == pytest.approx(1.96 / c["samples"] ** 0.5, rel=1e-12)
    assert cr["warnings"] == [] and "warning" not in out
    for name, plain in cr["bounds"]["all"].items():
        assert cr["corrected_bounds"]["all"][name] == pytest.approx(plain, rel=0.06)
    named = {r["name"]: r for r in cr["combinations"]["named"]}
    assert named["C_A_scale/m"]["plain"]["relative"] == pytest.approx(0.0231, rel=0.01)
    assert named["I - m x_cm^2"]["plain"]["relative"] == pytest.approx(0.00101, rel=0.01)
    assert named["m"]["plain"]["relative"] == pytest.approx(0.69, rel=0.01)
    assert named["C_A_scale/m"]["plain"]["relative"] < named["m"]["plain"]["relative"] / 25
    directions = cr["combinations"]["directions"]
    assert directions[0]["matches"] == "Ixx/(I - m x_cm^2)" and directions[0]["cosine"] > 0.95
    assert [d["matches"] for d in directions].count("C_A_scale/m") == 1
    assert "corrected all" in out.splitlines()[0] and "C_A_scale/m                0.104323      2.31%" in out


def test_a_sensor_bias_is_warned_of_and_named(tmp_path, capsys):
    """u + 1 m/s (2 sigma): u's residual is not white, and its mean is the likely cause; the
    other channels stay white. Measured: mean -1.23 sigma, 43 % of the residual."""
    result, out = fit(variant(tmp_path, bias_u=1.0), tmp_path / "fit", capsys)
    cr = result["cramer_rao"]
    channels = cr["residual_diagnostics"]["flight"]
    assert not channels["u"]["white"] and all(channels[c]["white"] for c in "vwqr")
    [warning] = cr["warnings"]
    assert warning.startswith("experiment flight, channel u: the residual is not white (Ljung-Box Q")
    assert "likely a sensor bias (residual mean -1.23 sigma" in warning
    assert f"warning: {warning}" in out


def test_a_time_tag_offset_colours_the_residual_and_widens_the_corrected_bounds(tmp_path, capsys):
    """Time column + 10 ms: v and w are not white; the fit's parameters absorb most of the shift
    (the rate explains 16 % of v's residual, at 2.5 ms), and the corrected bounds are 3.6 to 3.9
    times the plain ones, which would claim a precision the data do not have."""
    result, out = fit(variant(tmp_path, shift_s=0.01), tmp_path / "fit", capsys)
    cr = result["cramer_rao"]
    channels = cr["residual_diagnostics"]["flight"]
    assert [c for c, d in channels.items() if not d["white"]] == ["v", "w"]
    assert channels["v"]["truncation_lag"] > 5 and channels["v"]["rho"][0] > 0.5
    assert "a time-tag offset (the samples match the model at t -2.46 ms" in cr["warnings"][0]
    for name, plain in cr["bounds"]["all"].items():
        assert 3.0 < cr["corrected_bounds"]["all"][name] / plain < 4.5
    assert out.count("warning: experiment flight, channel") == 2


def test_a_component_reference_is_diagnosed_but_neither_corrected_nor_warned_of(tmp_path, capsys):
    """three_entries.yaml: twins flown without noise, so the residual is rounding (J 1e-24), not
    noise of the stated objective.noise: its whiteness is reported, the bounds stay the plain ones
    (no corrected column, corrected_bounds null) and nothing is warned of; the combinations
    come from F alone."""
    scenario = ROOT / "models" / "scenarios" / "three_entries.yaml"
    result, out = fit(scenario, tmp_path / "fit", capsys)
    cr = result["cramer_rao"]
    assert cr["corrected_bounds"] is None and cr["warnings"] == []
    assert list(cr["residual_diagnostics"]) == ["entry_20", "entry_25", "entry_30"]
    assert all(list(c) == ["u", "v", "w", "q", "r"] for c in cr["residual_diagnostics"].values())
    named = {r["name"]: r for r in cr["combinations"]["named"]}
    assert "corrected" not in named["C_A_scale/m"]
    assert named["C_A_scale/m"]["plain"]["relative"] == pytest.approx(0.00254, rel=0.01)
    assert "corrected all" not in out and "warning" not in out
