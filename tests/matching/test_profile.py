"""Profile-likelihood intervals (issue 31, item 5): the interval rule on known curves, and
`optimize --profile NAME` on the shipped telemetry fit."""

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import chi2

from orchestrator.cli import main
from orchestrator.matching.profile import CHI_SQUARE_95, interval, profile_grid

ROOT = Path(__file__).resolve().parents[2]
TELEMETRY = ROOT / "models" / "scenarios" / "telemetry.yaml"


def test_the_level_is_the_chi_square_quantile():
    assert CHI_SQUARE_95 == pytest.approx(chi2.ppf(0.95, 1), rel=1e-14)


def test_a_parabola_gives_the_linear_interval():
    """rise = ((x - c) / s)^2: the interval is c +- 1.96 s; linear interpolation between grid
    points of spacing d errs by at most d^2 / (8 s) x its slope's inverse: below 1e-4 s here."""
    c, s = 0.3, 0.01
    grid, centre = profile_grid(0.0, 1.0, c, 4001)
    assert grid[centre] == c and np.all(np.diff(grid) > 0)
    found = interval(grid, ((grid - c) / s) ** 2, centre)
    assert found["lower"] == pytest.approx(c - 1.959964 * s, abs=1e-4 * s)
    assert found["upper"] == pytest.approx(c + 1.959964 * s, abs=1e-4 * s)
    assert not found["lower_open"] and not found["upper_open"]
    assert found["half_width"] == pytest.approx(1.959964 * s, rel=1e-4)


def test_an_end_at_the_bound_is_open():
    grid = np.linspace(0.0, 1.0, 11)
    found = interval(grid, 10.0 * grid ** 2, 0)                 # the minimum on the lower bound
    assert found["lower"] == 0.0 and found["lower_open"]
    assert found["upper"] == pytest.approx(0.6 + (3.841458820694124 - 3.6) / (4.9 - 3.6) * 0.1, rel=1e-12)
    flat = interval(grid, np.zeros(11), 5)
    assert (flat["lower"], flat["upper"], flat["lower_open"], flat["upper_open"]) == (0.0, 1.0, True, True)
    unflown = interval(grid, [np.nan, np.nan, 1, 0.5, 0, 0, 0, 1, 2, 5, 9], 5)   # nan: not flown
    assert unflown["lower"] == 0.2 and unflown["lower_open"] and not unflown["upper_open"]


def test_the_telemetry_profiles(tmp_path, capsys):
    """x_cm, which the data determine in a linear regime, gets the Cramer-Rao interval (+-1.96
    bounds) to 5 %; m, which they see through C_A_scale/m with C_A_scale in [0.8, 1.2], gets
    [7.37, 12.04] (measured), holding the truth 10, where +-1.96 Cramer-Rao bounds (7.8) would
    span the whole range."""
    assert main(["optimize", str(TELEMETRY), "-o", str(tmp_path / "x"), "--quiet", "--profile", "x_cm"]) == 0
    result = json.loads((tmp_path / "x" / "result.json").read_text())
    found, bound = result["profile"], result["cramer_rao"]["bounds"]["all"]["x_cm"]
    assert found["parameter"] == "x_cm" and found["value"] == result["parameters"]["x_cm"]
    assert found["half_width"] == pytest.approx(1.959964 * bound, rel=0.05)
    assert found["lower"] < found["value"] < found["upper"]
    out = capsys.readouterr().out
    assert f"profile of x_cm: 95 % interval [{found['lower']:.6g}, {found['upper']:.6g}]" in out
    assert main(["optimize", str(TELEMETRY), "-o", str(tmp_path / "m"), "--quiet", "--profile", "m"]) == 0
    found = json.loads((tmp_path / "m" / "result.json").read_text())["profile"]
    assert found["lower"] == pytest.approx(7.37, abs=0.01) and found["upper"] == pytest.approx(12.04, abs=0.01)
    assert found["lower"] < 10.0 < found["upper"]


def test_profile_names_a_free_parameter(tmp_path, capsys):
    assert main(["optimize", str(TELEMETRY), "-o", str(tmp_path / "x"), "--quiet", "--profile", "Iyy"]) == 2
    assert "--profile Iyy: must be a free parameter" in capsys.readouterr().err
