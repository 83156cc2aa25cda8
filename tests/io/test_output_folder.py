"""Output folders: atomic, never overwritten without --force; the CLI's files."""

import json
from pathlib import Path

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.errors import InputError
from orchestrator.io.output_folder import MARKER, OutputFolder
from orchestrator.io.replace_guard import write_marker
from orchestrator.io.trajectories import read_trajectories_csv, write_trajectories_csv
from rv6dof.frames import STATE_NAMES

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"


def test_folder_appears_only_when_complete(tmp_path):
    target = tmp_path / "run"
    with OutputFolder(target) as out:
        out.write_json("a.json", {"x": 1})
        assert not target.exists()                # staged beside, not in place
    assert json.loads((target / "a.json").read_text()) == {"x": 1}
    assert not list(tmp_path.glob(".run.partial-*"))


def test_existing_folder_is_refused_without_force_and_replaced_with_it(tmp_path):
    target = tmp_path / "run"
    target.mkdir()
    (target / "old.txt").write_text("keep me")
    with pytest.raises(InputError, match="pass --force"):
        OutputFolder(target)
    with pytest.raises(InputError, match="not made by trajmatch"):
        OutputFolder(target, force=True)
    assert (target / "old.txt").read_text() == "keep me"
    write_marker(target, ["old.txt"])                  # what trajmatch wrote there: replaceable
    with OutputFolder(target, force=True) as out:
        out.write_json("new.json", [])
    assert sorted(p.name for p in target.iterdir()) == sorted([MARKER, "new.json"])


def test_a_failing_run_leaves_the_previous_folder_untouched(tmp_path):
    target = tmp_path / "run"
    target.mkdir()
    (target / "old.txt").write_text("previous")
    write_marker(target, ["old.txt"])
    with pytest.raises(RuntimeError):
        with OutputFolder(target, force=True) as out:
            out.write_json("half.json", {})
            raise RuntimeError("simulated crash")
    assert sorted(p.name for p in target.iterdir()) == sorted([MARKER, "old.txt"])
    assert not list(tmp_path.glob(".run.*"))


def test_trajectories_csv_round_trips_exactly(tmp_path):
    rng = np.random.default_rng(3)
    times = np.arange(5) * 0.01
    runs = {"target": rng.normal(size=(5, 11)), "guess": rng.normal(size=(5, 11))}
    write_trajectories_csv(tmp_path / "t.csv", times, runs)
    read_times, read_runs = read_trajectories_csv(tmp_path / "t.csv")
    np.testing.assert_array_equal(read_times, times)
    for name in runs:
        np.testing.assert_array_equal(read_runs[name], runs[name])


def test_cli_refuses_to_overwrite_before_computing(tmp_path, capsys):
    target = tmp_path / "run"
    target.mkdir()
    assert main(["simulate", str(EXAMPLE), "-o", str(target)]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert list(target.iterdir()) == []


def test_cli_simulate_writes_J_epsilon_csv_and_plots(tmp_path, fmu_path):
    out = tmp_path / "sim"
    code = main(["simulate", str(EXAMPLE), "--set", "x_cm=-0.05", "--set", "Ixx=0.7",
                 "--set", "I=6.2", "-o", str(out)])
    assert code == 0
    result = json.loads((out / "result.json").read_text())
    assert result["design"]["x_cm"] == -0.05 and result["J"] > 0 and result["ok"]
    assert list(result["epsilon_channels"]) == list(STATE_NAMES)      # by name
    for name in ("trajectories.csv", "channels.png", "flight.png", "report.html"):
        assert (out / name).stat().st_size > 0


def test_cli_simulate_of_an_impossible_design_exits_2_and_says_why(tmp_path, capsys, fmu_path):
    code = main(["simulate", str(EXAMPLE), "--set", "x_cm=0.9", "-o", str(tmp_path / "bad")])
    assert code == 2
    assert "I - m x_cm^2 must be > 0" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


def test_cli_simulate_of_a_design_that_fails_in_flight_exits_1_and_says_why(tmp_path, capsys, fmu_path):
    code = main(["simulate", str(EXAMPLE), "--set", "q0=-50", "-o", str(tmp_path / "bad")])
    assert code == 1
    assert "pitch angle theta = " in capsys.readouterr().out
    assert json.loads((tmp_path / "bad" / "result.json").read_text())["status"] == "failed"


def test_cli_set_rejects_unknown_names(tmp_path, capsys):
    assert main(["simulate", str(EXAMPLE), "--set", "mass=3", "-o", str(tmp_path / "x")]) == 2
    assert "'mass' is not one of m, x_cm, Ixx, I" in capsys.readouterr().err


def test_trajectories_csv_is_the_repr_of_every_number_padded_with_empty_cells(tmp_path):
    """The bytes the per-cell writer wrote (repr of each float), a short run padded."""
    import csv

    from orchestrator.io.trajectories import flight_columns

    rng = np.random.default_rng(4)
    times = np.arange(6) * 0.01
    runs = {"target": rng.normal(size=(6, 11)) * 1e5, "guess": rng.normal(size=(4, 11))}
    runs["target"][2, 3] = np.nan
    write_trajectories_csv(tmp_path / "t.csv", times, runs, comments=("a note",))
    tables = {name: flight_columns(states) for name, states in runs.items()}
    with open(tmp_path / "expected.csv", "w", newline="") as handle:
        handle.write("# a note\n")
        writer = csv.writer(handle)
        writer.writerow(["time_s"] + [f"{r}_{c}" for r, cols in tables.items() for c in cols])
        for i, t in enumerate(times):
            writer.writerow([repr(float(t))] + [repr(float(c[i])) if i < len(c) else ""
                                                for cols in tables.values() for c in cols.values()])
    assert (tmp_path / "t.csv").read_bytes() == (tmp_path / "expected.csv").read_bytes()
    read_times, read_runs = read_trajectories_csv(tmp_path / "t.csv")
    np.testing.assert_array_equal(read_runs["guess"][:4], runs["guess"])
    assert np.isnan(read_runs["guess"][4:]).all()


def test_trajectory_csv_is_what_the_csv_module_writes(tmp_path):
    """The numeric lines are joined directly (nothing in a repr needs quoting): the file is
    byte for byte what csv.writer makes of the same cells, a run name needing quotes and
    a short (failed) run's empty cells included."""
    import csv
    import io

    from rv6dof.frames import STATE_NAMES

    times = np.linspace(0.0, 1.0, 5)
    runs = {"target": np.arange(55.0).reshape(5, 11) / 7, "m,+": np.full((3, 11), -0.1)}
    write_trajectories_csv(tmp_path / "t.csv", times, runs, comments=("a note",))
    expected = io.StringIO(newline="")
    expected.write("# a note\n")
    writer = csv.writer(expected)
    names = list(STATE_NAMES) + ["altitude", "speed"]
    writer.writerow(["time_s"] + [f"{run}_{name}" for run in runs for name in names])
    for k in range(5):
        row = [repr(float(times[k]))]
        for states in runs.values():
            if k < len(states):
                speed = np.linalg.norm(states[:, 5:8], axis=1)[k]     # as flight_columns: one norm per run
                row += [repr(float(v)) for v in states[k]] + [repr(float(-states[k, 2])), repr(float(speed))]
            else:
                row += [""] * len(names)
        writer.writerow(row)
    assert (tmp_path / "t.csv").read_bytes() == expected.getvalue().encode()
