"""Every command on a scenario with experiments (issue "one problem, one path", item 3), on the
shipped telemetry fit (one file reference) and three_entries (three component references).

Before: a fit's run folder held result.json alone; simulate, identify, export-ssp and
similarity exited 2 ("takes a single-experiment scenario"). Now a fit and a simulate write
report.html, each experiment's channel figure, trajectories and residuals as CSV (units in the
headers); the residuals are the ones the fit minimised (their squares sum to its J), simulate
at the fit's design scores what the fit scored, and identify there gives the fit's Cramer-Rao
bounds. robustness and --robust: tests/studies/test_robust_experiments.py.
"""

import csv
import json
import zipfile

import numpy as np
import pytest

import trajmatch
from orchestrator.cli import main
from tests.conftest import ROOT

SCENARIOS = ROOT / "models" / "scenarios"
TELEMETRY, THREE = SCENARIOS / "telemetry.yaml", SCENARIOS / "three_entries.yaml"
CHANNELS = ("u", "v", "w", "q", "r")


def _run(*argv) -> int:
    return main([str(a) for a in argv])


@pytest.fixture(scope="module")
def fitted(tmp_path_factory, native_fmu_path):
    """The telemetry fit's run folder."""
    out = tmp_path_factory.mktemp("fit") / "telemetry"
    assert _run("optimize", TELEMETRY, "-o", out, "--quiet") == 0
    return out


@pytest.fixture(scope="module")
def fitted_three(tmp_path_factory, native_fmu_path):
    out = tmp_path_factory.mktemp("fit") / "three"
    assert _run("optimize", THREE, "-o", out, "--quiet") == 0
    return out


def _table(path):
    with open(path, newline="") as handle:
        rows = list(csv.reader(line for line in handle if not line.startswith("#")))
    header = rows[0]
    values = np.array([[float(v) if v else np.nan for v in row] for row in rows[1:]])
    return header, {name: values[:, i] for i, name in enumerate(header)}


def _result(folder):
    return json.loads((folder / "result.json").read_text())


def test_a_fit_writes_the_report_figures_and_csvs(fitted):
    assert {p.name for p in fitted.iterdir()} - {".trajmatch-output"} == {"result.json", "report.html", "channels.png",
                                                  "trajectories.csv", "residuals.csv", "J_history.png"}
    header, _ = _table(fitted / "residuals.csv")
    assert header[:4] == ["time_s", "measured_u [m/s]", "fitted_u [m/s]", "residual_u [sigma]"]
    assert "residual_q [sigma]" in header and "measured_q [rad/s]" in header
    html = (fitted / "report.html").read_text()
    assert "Cramer-Rao" in html and "Fit quality" in html and "data:image/png;base64," in html
    assert "experiment flight: the measured samples" in html and "J at each iteration of the solver" in html


def test_the_residuals_csv_is_the_residual_the_fit_minimised(fitted):
    """(fitted - measured) / sigma per channel, squared and summed: the fit's J (its chi-square),
    and each channel's sum its J part; the residual columns are the other two columns' difference."""
    summary = _result(fitted)
    _, columns = _table(fitted / "residuals.csv")
    sigmas = {"u": 0.5, "v": 0.5, "w": 0.5, "q": np.radians(0.05), "r": np.radians(0.05)}
    total = 0.0
    for channel in CHANNELS:
        residual = columns[f"residual_{channel} [sigma]"]
        unit = "m/s" if channel in "uvw" else "rad/s"
        recomputed = (columns[f"fitted_{channel} [{unit}]"] - columns[f"measured_{channel} [{unit}]"]) / sigmas[channel]
        used = np.isfinite(residual)
        assert np.allclose(residual[used], recomputed[used], rtol=1e-12, atol=1e-12)
        part = float(np.sum(residual[used] ** 2))
        assert part == pytest.approx(summary["J_channels"][channel], rel=1e-9)
        total += part
    assert total == pytest.approx(summary["J"], rel=1e-9)
    assert sum(np.isfinite(columns[f"residual_{c} [sigma]"]).sum() for c in CHANNELS) == \
        summary["fit_quality"]["samples"]


def test_simulate_at_the_fit_scores_what_the_fit_scored(fitted, tmp_path):
    out = tmp_path / "simulated"
    assert _run("simulate", TELEMETRY, "--result", fitted / "result.json", "-o", out) == 0
    fit, simulated = _result(fitted), _result(out)
    assert simulated["status"] == "ok"
    assert simulated["J"] == pytest.approx(fit["J"], rel=1e-12)
    assert simulated["experiments"]["flight"]["J"] == pytest.approx(fit["experiments"]["flight"]["J"], rel=1e-12)
    assert simulated["fit_quality"]["degrees_of_freedom"] == fit["fit_quality"]["samples"]   # no parameter fitted
    assert {p.name for p in out.iterdir()} - {".trajmatch-output"} == {"result.json", "report.html", "channels.png",
                                               "trajectories.csv", "residuals.csv"}


def test_identify_at_the_fit_gives_the_fits_bounds(fitted, tmp_path, capsys):
    out = tmp_path / "identified"
    assert _run("identify", TELEMETRY, "--result", fitted / "result.json", "-o", out) == 0
    identified = json.loads((out / "identifiability.json").read_text())["cramer_rao"]
    bounds, fit = identified["bounds"], _result(fitted)["cramer_rao"]
    for experiment in ("all", "flight"):
        for name, bound in fit["bounds"][experiment].items():
            assert bounds[experiment][name] == pytest.approx(bound, rel=1e-9), (experiment, name)
    for name, bound in fit["corrected_bounds"]["all"].items():      # and the same diagnostics
        assert identified["corrected_bounds"]["all"][name] == pytest.approx(bound, rel=1e-9), name
    assert [r["name"] for r in identified["combinations"]["named"]] == [r["name"] for r in fit["combinations"]["named"]]
    printed = capsys.readouterr().out
    assert "CRLB flight" in printed and "I - m x_cm^2" in printed
    assert (out / "report.html").is_file()


def test_three_experiments_each_get_their_files_and_the_grid_residuals(fitted_three, tmp_path):
    names = ("entry_20", "entry_25", "entry_30")
    files = {p.name for p in fitted_three.iterdir()}
    for name in names:
        assert {f"channels_{name}.png", f"trajectories_{name}.csv", f"residuals_{name}.csv"} <= files
        header, columns = _table(fitted_three / f"residuals_{name}.csv")
        assert "residual_w [m/s]" in header
        assert np.array_equal(columns["residual_w [m/s]"], columns["optimum_w [m/s]"] - columns["target_w [m/s]"])
    out = tmp_path / "simulated"
    assert _run("simulate", THREE, "--result", fitted_three / "result.json", "-o", out) == 0
    assert _result(out)["J"] == pytest.approx(_result(fitted_three)["J"], rel=1e-9)


def test_export_ssp_writes_each_experiment_or_the_one_named(fitted, tmp_path, capsys):
    assert _run("export-ssp", TELEMETRY, "--result", fitted / "result.json", "-o", tmp_path / "tel.ssp") == 0
    with zipfile.ZipFile(tmp_path / "tel.ssp") as archive:
        structure = archive.read("SystemStructure.ssd").decode()
    assert 'name="candidate"' in structure and 'name="target"' not in structure   # a file has no component
    assert "stop 12 s" in capsys.readouterr().out          # the fit's grid past the last sample (11.9986 s)
    assert _run("export-ssp", THREE, "-o", tmp_path / "three.ssp") == 0
    assert sorted(p.name for p in tmp_path.glob("three_*.ssp")) == ["three_entry_20.ssp", "three_entry_25.ssp",
                                                                    "three_entry_30.ssp"]
    assert _run("export-ssp", THREE, "-o", tmp_path / "one.ssp", "--experiment", "entry_25") == 0
    assert (tmp_path / "one.ssp").is_file()
    assert _run("export-ssp", THREE, "-o", tmp_path / "no.ssp", "--experiment", "entry_99") == 2
    assert "not an experiment of three_entries.yaml (entry_20, entry_25, entry_30)" in capsys.readouterr().err


def test_the_api_simulates_and_identifies_a_scenario_with_experiments(fitted):
    design = _result(fitted)["parameters"]
    simulated = trajmatch.simulate(TELEMETRY, design)
    assert simulated.ok and simulated.J == pytest.approx(_result(fitted)["J"], rel=1e-12)
    assert set(simulated.trajectories["flight"]) == {"measured", "candidate"}
    identified = trajmatch.identify(TELEMETRY, design)
    assert identified.free == tuple(design)
    assert identified.crlb["m"] == pytest.approx(_result(fitted)["cramer_rao"]["bounds"]["all"]["m"], rel=1e-9)


def test_a_surface_over_experiments_scores_each_point_as_simulate_does(fitted, tmp_path):
    """J of a grid point is the stacked J over every experiment, as simulate flies that design."""
    out = tmp_path / "surface"
    assert _run("surface", TELEMETRY, "--result", fitted / "result.json", "--grid", "3x2", "--cut-points", "0",
                "--engine", "threads", "-o", out) == 0
    with open(out / "points.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 6 and all(row["status"] == "ok" for row in rows)
    row = rows[4]
    design = {**_result(fitted)["parameters"], "Ixx": float(row["Ixx"]), "I": float(row["I"])}
    assert float(row["J"]) == pytest.approx(trajmatch.simulate(TELEMETRY, design).J, rel=1e-12)


def test_similarity_guesses_each_experiment_with_a_reference_component(capsys, tmp_path):
    """similarity on three_entries: each experiment's guess from its own flight (before: exit 2,
    "takes a single-experiment scenario"); on telemetry (a file): exit 2 naming why."""
    assert _run("similarity", THREE, "-o", tmp_path / "s") == 0
    out = capsys.readouterr().out
    assert [line.split()[1] for line in out.splitlines() if line.startswith("experiment ")] == \
        ["entry_20", "entry_25", "entry_30"]
    written = json.loads((tmp_path / "s" / "similarity.json").read_text())
    assert set(written["experiments"]) == {"entry_20", "entry_25", "entry_30"}
    for name, record in written["experiments"].items():
        guess = record["initial_guess"]
        assert guess["m"] == 14.996, name                   # the mass rule: its upper bound
        ratio = guess["Ixx"] / (guess["I"] - guess["m"] * guess["x_cm"] ** 2)
        assert ratio == pytest.approx(0.62 / (5.2 - 10.0 * 0.05**2), rel=1e-9), name   # Eq. 13: the target's
    aft = [r["initial_guess"]["x_cm"] for r in written["experiments"].values()]
    assert len(set(aft)) == 3       # each from its own flight's static margin at the stop
    assert _run("similarity", TELEMETRY) == 2
    assert "every reference is a file: similarity needs the reference's mass properties" in capsys.readouterr().err
