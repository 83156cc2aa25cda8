"""`trajmatch identify`, `optimize --robust` and the weighting keys through the command line."""

import json
import re

import pytest

from orchestrator.cli import main
from tests.matching.synthetic import write_synthetic


@pytest.fixture()
def synthetic(tmp_path, fmu_path):
    return write_synthetic(tmp_path, fmu_path)


def _edit(path, old, new):
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old,new,message", [
    ("  noise: {", "  normalise: target_peak\n  noise: {", "objective.normalise: 'target_peak' must be one of"),
    ("  noise: {", "  cost: likelihood\n  noise: {", "objective.cost: 'likelihood' must be one of"),
    ("noise: {v: 0.05", "noise: {v: -0.05", "objective.noise.v: -0.05 must be > 0"),
])
def test_bad_weighting_keys_exit_2_naming_file_key_and_value(synthetic, tmp_path, capsys, old, new, message):
    _edit(synthetic, old, new)
    assert main(["identify", str(synthetic)]) == 2
    error = capsys.readouterr().err
    assert f"{synthetic.name}: {message}" in error


def test_robust_needs_a_positive_count_and_a_robustness_block(synthetic, tmp_path, capsys):
    assert main(["optimize", str(synthetic), "-o", str(tmp_path / "a"), "--robust", "0", "--quiet"]) == 2
    assert "--robust 0: must be >= 1" in capsys.readouterr().err
    text = synthetic.read_text()
    synthetic.write_text(re.sub(r"\nrobustness:.*", "\n", text, flags=re.S))
    assert main(["optimize", str(synthetic), "-o", str(tmp_path / "b"), "--robust", "4", "--quiet"]) == 2
    assert f"{synthetic.name}: robustness: missing" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_identify_and_robust_optimize_write_their_reports(synthetic, tmp_path, capsys):
    out = tmp_path / "opt"
    assert main(["optimize", str(synthetic), "-o", str(out), "--robust", "2", "--robust-check", "3",
                 "--quiet"]) == 0
    result = json.loads((out / "result.json").read_text())
    report = result["identifiability"]
    assert report["trajectories_flown"] == 2 * len(report["free"])
    assert {"fisher", "eigenvalues", "condition_number", "correlation", "crlb", "flat"} <= report.keys()
    assert {v["source"] for v in report["noise"].values()} == {"stated"}
    robust = result["robust"]["comparison"]["designs"]
    assert set(robust) == {"nominal", "robust"} and robust["robust"]["J"]["n"] == 3
    assert (out / "sensitivity_trajectories.csv").stat().st_size > 0
    printed = capsys.readouterr().out
    assert "Identifiability" in printed and "Robust design" in printed
    # the trajectories it really flew (issue 21: "30 trajectory evaluations" where it flew 480)
    flown = result["robust"]
    assert flown["trajectories"] == flown["samples"] * result["evaluations"] > result["evaluations"]
    assert flown["comparison"]["trajectories"] == 2 + 2 * 3          # two designs: nominal + 3 cases each
    assert result["evaluations_total"] > (flown["trajectories"] + flown["comparison"]["trajectories"]
                                          + report["trajectories_flown"])
    assert (f"{result['evaluations']} robust objective evaluations of 2 dispersed cases each; "
            f"{result['evaluations_total']} trajectories flown in all") in printed
    assert main(["identify", str(synthetic), "--result", str(out / "result.json"), "-o", str(tmp_path / "id")]) == 0
    written = json.loads((tmp_path / "id" / "identifiability.json").read_text())
    page = (tmp_path / "id" / "report.html").read_text()
    assert all(f'<table id="{t}">' in page for t in ("design", "identifiability", "correlation"))
    assert written["identifiability"]["trajectories_flown"] == 2 * len(report["free"]) + 1
    assert "Cramer-Rao" in capsys.readouterr().out


def test_identify_of_the_short_form_gives_the_fits_bounds_from_the_reports_flights(synthetic, tmp_path):
    """One identify job for every scenario: the short form's identifiability report and the
    Cramer-Rao bounds of its one experiment (the fit's rule) from the same 2 n + 1 flights, equal
    to 1e-12 (the report's noise is stated, as the bounds')."""
    from orchestrator.config.scenario import load_scenario
    from orchestrator.jobs import identify_job
    from orchestrator.matching.experiments import ExperimentSet

    flown = []
    each = ExperimentSet.each

    def counted(self, designs):
        before = self.flown
        found = each(self, designs)
        flown.append(self.flown - before)
        return found

    scenario = load_scenario(synthetic)
    design = {"m": 10.0, "x_cm": -0.05, "Ixx": 0.62, "I": 5.2}
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(ExperimentSet, "each", counted)
        summary = identify_job(scenario, design)
    report, bounds = summary["identifiability"], summary["cramer_rao"]["bounds"]
    assert report["trajectories_flown"] == 2 * len(report["free"]) + 1
    assert sum(flown) == 0 and summary["cramer_rao"]["trajectories"] == 2 * len(report["free"]) + 1
    assert bounds["experiment"] == pytest.approx(report["crlb"], rel=1e-12) and bounds["all"] == bounds["experiment"]
    assert summary["reference"] == scenario.design(scenario.objective.reference)
