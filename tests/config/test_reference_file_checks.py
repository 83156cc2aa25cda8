"""Bad reference files and experiments refused at load (exit 2 naming file, key and value), and the
reference-file rules of docs/matching.md ("File references") that make good files read right."""

import codecs
import math
import re
from pathlib import Path

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.errors import InputError, shown

ROOT = Path(__file__).resolve().parents[2]
TEL = ROOT / "models" / "scenarios" / "telemetry.yaml"
THREE = ROOT / "models" / "scenarios" / "three_entries.yaml"
CSV = ROOT / "models" / "telemetry" / "synthetic_flight.csv"
ONE_CHANNEL = "      channels:\n        u: {column: u_mps, unit: m/s, sigma: 0.5}\n      window_s"


def copy(source: Path, folder: Path, fmu: Path, *replacements, csv: Path = CSV) -> Path:
    """A scenario with absolute paths, its reference file `csv`, and (pattern, replacement) regex
    substitutions applied (each must match)."""
    text = source.read_text()
    text = re.sub(r"^  fmu: .*$", f"  fmu: {fmu}", text, count=1, flags=re.M)
    text = text.replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    text = text.replace("../telemetry/synthetic_flight.csv", str(csv))
    for pattern, replacement in replacements:
        text, count = re.subn(pattern, replacement, text, flags=re.M | re.S)
        assert count, pattern
    path = folder / source.name
    path.write_text(text)
    return path


def one_channel(folder: Path, fmu: Path, content: str, *replacements) -> tuple[Path, Path]:
    """TEL with the single channel u from the column u_mps of a file with `content`."""
    data = folder / "reference.csv"
    data.write_text(content, encoding="utf-8")
    return copy(TEL, folder, fmu, (r"      channels:.*?\n      window_s", ONE_CHANNEL), *replacements,
                csv=data), data


def refused(path: Path) -> str:
    """The message of load_scenario's InputError."""
    with pytest.raises(InputError) as error:
        load_scenario(path)
    return str(error.value)


def refused_by_cli(path: Path, tmp_path: Path, capsys) -> str:
    """stderr of `trajmatch optimize`, which must exit 2 (bad input) without a traceback."""
    assert main(["optimize", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()
    return err


# 7: the reference's last sample used within what the experiment may fly

def test_a_sample_beyond_max_time_is_refused_naming_file_line_time_and_limit(tmp_path, native_fmu_path):
    data = tmp_path / "late.csv"
    data.write_text(CSV.read_text() + "100000.0,6000,0,300,0.1,0.1\n")
    line = len(CSV.read_text().splitlines()) + 1
    path = copy(TEL, tmp_path, native_fmu_path, (r"window_s: \[[^\]]*\]\n", ""), csv=data)
    message = refused(path)
    assert f"experiments[0].reference.file: {data}: line {line}: the last sample used, t = 100000 s" in message
    assert "experiment.max_time_s (60 s)" in message


def test_a_late_sample_outside_the_window_is_not_flown(tmp_path, native_fmu_path):
    data = tmp_path / "late.csv"
    data.write_text(CSV.read_text() + "100000.0,6000,0,300,0.1,0.1\n")
    scenario = load_scenario(copy(TEL, tmp_path, native_fmu_path, csv=data))    # window_s: [0, 12]
    reference = scenario.experiments[0].reference
    assert reference.times[reference.mask().any(axis=1)][-1] <= 12.0


# 12: window_s of two finite numbers

@pytest.mark.parametrize("window", ['["a", 12]', "[null, 12]", "[.nan, 12]", "[0, .inf]", "[0, true]", "[12, 0]"])
def test_a_window_that_is_not_two_finite_increasing_numbers_is_bad_input(tmp_path, native_fmu_path, window):
    path = copy(TEL, tmp_path, native_fmu_path, (r"window_s: \[[^\]]*\]", f"window_s: {window}"))
    message = refused(path)
    assert "experiments[0].reference.window_s: " in message
    assert "must be [start, end] in s: finite numbers, start < end" in message


def test_a_window_of_text_exits_2_without_a_traceback(tmp_path, native_fmu_path, capsys):
    path = copy(TEL, tmp_path, native_fmu_path, (r"window_s: \[[^\]]*\]", 'window_s: ["a", 12]'))
    assert "experiments[0].reference.window_s: ['a', 12] must be [start, end]" in refused_by_cli(path, tmp_path,
                                                                                                   capsys)


# 13: every channel at least two usable samples

@pytest.mark.parametrize("content, count", [
    ("t,u_mps\n0.0,7000.0\n0.1,\n0.2,nan\n", 1),      # one usable sample, at t = 0
    ("t,u_mps\n0.0,\n0.1,nan\n", 0),
])
def test_a_channel_with_fewer_than_two_usable_samples_is_refused_naming_it(tmp_path, native_fmu_path, content,
                                                                           count):
    path, data = one_channel(tmp_path, native_fmu_path, content)
    message = refused(path)
    assert (f"experiments[0].reference.channels.u: {data}: {count} usable sample{'' if count == 1 else 's'} "
            "(finite, inside window_s); a channel needs at least 2") in message


def test_a_channel_outside_the_window_is_refused_naming_it(tmp_path, native_fmu_path):
    path = copy(TEL, tmp_path, native_fmu_path, (r"window_s: \[[^\]]*\]", "window_s: [0.0, 0.05]"))
    message = refused(path)
    for channel in ("u", "v", "w", "q", "r"):
        assert f"experiments[0].reference.channels.{channel}: {CSV}: 1 usable sample " in message


def test_samples_that_end_within_the_first_step_are_flown_one_step(tmp_path, native_fmu_path):
    """Two samples 1e-12 s apart: the candidate is flown one step (the spline needs two grid points)."""
    from orchestrator.matching.experiments import case_evaluator

    path, _data = one_channel(tmp_path, native_fmu_path, "t,u_mps\n0.0,7000.0\n1e-12,7000.0\n")
    scenario = load_scenario(path)
    with case_evaluator(scenario) as evaluator:
        flown = evaluator.evaluators["flight"]
        evaluation = flown.evaluate({"m": 10.0, "x_cm": -0.05, "Ixx": 0.62, "I": 5.2, "C_A_scale": 1.0})
    assert flown.n_steps == 1
    assert evaluation.ok and len(evaluation.residual) == 2 and np.all(np.isfinite(evaluation.residual))


# 14: the time column is not a channel's

def test_the_time_column_as_a_channel_is_bad_input_naming_the_key(tmp_path, native_fmu_path, capsys):
    path = copy(TEL, tmp_path, native_fmu_path, (r"u: \{column: u_mps,", "u: {column: t,"))
    err = refused_by_cli(path, tmp_path, capsys)
    assert "experiments[0].reference.channels.u.column: 't' is the time column" in err


# 15: sigma and weight in their stated ranges

@pytest.mark.parametrize("sigma", ["1e-300", "1.0e-10", "1.0e+10", "1e300"])
def test_a_sigma_outside_its_range_is_refused(tmp_path, native_fmu_path, sigma):
    path = copy(TEL, tmp_path, native_fmu_path, (r"(u: \{column: u_mps, unit: m/s, sigma: )0.5", rf"\g<1>{sigma}"))
    message = refused(path)
    assert (f"experiments[0].reference.channels.u.sigma: {float(sigma)!r} must be between 1e-09 and 1e+09 "
            "(in its unit, m/s, or estimate)") in message


def test_sigmas_at_the_ends_of_the_range_are_accepted(tmp_path, native_fmu_path):
    path = copy(TEL, tmp_path, native_fmu_path, (r"(u: \{column: u_mps, unit: m/s, sigma: )0.5", r"\g<1>1.0e-9"),
                (r"(q: \{column: q_dps, unit: deg/s, sigma: )0.05", r"\g<1>1.0e+9"))
    channels = load_scenario(path).experiments[0].reference.channels
    assert channels[0].sigma == 1e-9 and channels[3].sigma == pytest.approx(1e9 * math.pi / 180, rel=1e-15)


@pytest.mark.parametrize("weight", ["1e300", "1.0e+7", "1.0e-7", "1e-300"])
def test_an_experiment_weight_outside_its_range_is_refused(tmp_path, native_fmu_path, weight):
    path = copy(THREE, tmp_path, native_fmu_path,
                (r"(    reference: target\n)(  - name: entry_25)", rf"\1    weight: {weight}\n\2"))
    message = refused(path)
    assert f"experiments[0].weight: {float(weight)!r} must be between 1e-06 and 1e+06" in message


# 20: every experiment starts above the stop

def test_an_experiment_starting_below_the_stop_is_refused_naming_it(tmp_path, native_fmu_path):
    path = copy(THREE, tmp_path, native_fmu_path,
                (r"\{flight_path_angle_deg: -30.0\}", "{flight_path_angle_deg: -30.0, altitude_ft: 200000}"))
    message = refused(path)
    assert ("experiment.stop.altitude_below_ft: 245000 must be below the start of experiment 'entry_30' "
            "(initial_state.altitude_ft 200000)") in message
    assert "'entry_20'" not in message and "'entry_25'" not in message


def test_a_file_experiment_starting_below_the_stop_is_refused(tmp_path, native_fmu_path):
    path = copy(TEL, tmp_path, native_fmu_path,
                (r"  - name: flight\n", "  - name: flight\n    initial_state: {altitude_ft: 245000}\n"))
    assert ("experiment.stop.altitude_below_ft: 245000 must be below the start of experiment 'flight' "
            "(initial_state.altitude_ft 245000)") in refused(path)


def test_a_single_experiment_starting_below_the_stop_is_refused(scenario_file, tmp_path):
    text = re.sub(r"^  altitude_ft: \d+", "  altitude_ft: 200000", scenario_file.read_text(), flags=re.M)
    path = tmp_path / "low.yaml"
    path.write_text(text)
    assert ("experiment.stop.altitude_below_ft: 245000 must be below initial_state.altitude_ft (200000)"
            in refused(path))


def test_only_the_experiments_starts_are_held_to_the_stop(tmp_path, native_fmu_path):
    """With experiments:, the top-level initial_state is the base of each experiment's, not a flight."""
    path = copy(THREE, tmp_path, native_fmu_path, (r"^  altitude_ft: 400000", "  altitude_ft: 200000"),
                *[(rf"\{{flight_path_angle_deg: {a}\}}", f"{{flight_path_angle_deg: {a}, altitude_ft: 400000}}")
                  for a in ("-20.0", "-25.0", "-30.0")])
    assert [e.initial_state.altitude_m for e in load_scenario(path).experiments] == [400000 * 0.3048] * 3


# 21: each channel read in its own unit

def test_two_channels_on_one_column_are_each_read_in_their_own_unit(tmp_path, native_fmu_path):
    path = copy(TEL, tmp_path, native_fmu_path,
                (r"r: \{column: r_dps, unit: deg/s,", "r: {column: q_dps, unit: rad/s,"))
    reference = load_scenario(path).experiments[0].reference
    q_dps = np.array([float(row.split(",")[4] or "nan") for row in CSV.read_text().splitlines()[5:]])
    np.testing.assert_array_equal(reference.values[:, 3], q_dps * (math.pi / 180))
    np.testing.assert_array_equal(reference.values[:, 4], q_dps)


# 26: a leading byte-order mark

def test_a_reference_file_with_a_byte_order_mark_reads_as_without(tmp_path, native_fmu_path):
    plain = load_scenario(copy(TEL, tmp_path, native_fmu_path)).experiments[0].reference
    for name, text in (("bom_comment.csv", CSV.read_text()),
                       ("bom_header.csv", "\n".join(CSV.read_text().splitlines()[4:]) + "\n")):
        data = tmp_path / name
        data.write_bytes(codecs.BOM_UTF8 + text.encode("utf-8"))
        reference = load_scenario(copy(TEL, tmp_path, native_fmu_path, csv=data)).experiments[0].reference
        np.testing.assert_array_equal(reference.times, plain.times)
        np.testing.assert_array_equal(reference.values, plain.values)


def test_a_bad_byte_after_a_byte_order_mark_is_named_at_its_offset(tmp_path, native_fmu_path):
    path, data = one_channel(tmp_path, native_fmu_path, "")
    data.write_bytes(codecs.BOM_UTF8 + b"t,u_mps\n0.0,1\xff\n")
    assert f"{data}: not UTF-8 text (invalid start byte at byte 16)" in refused(path)


# 36: plain ASCII decimal numbers only

@pytest.mark.parametrize("cell", ["6_988.9", "\u0666\u0669\u0668\u0668", "\uff16\uff19\uff18\uff18", "1e1_0",
                                  "0x1p3", "inf", "-Infinity", "\u00a07000.0", "7000.0\u2009", "--1", "1e", "."])
def test_a_cell_that_is_not_a_plain_decimal_number_is_a_bad_cell(tmp_path, native_fmu_path, cell):
    path, data = one_channel(tmp_path, native_fmu_path, f"t,u_mps\n0.0,7000.0\n0.1,{cell}\n0.2,6999.0\n")
    message = refused(path)
    assert f"experiments[0].reference.file: {data}: line 3" in message
    assert f"line 3, column 2 (u_mps): {shown(cell)} is not a number" in message


def test_a_time_that_is_not_a_plain_decimal_number_is_a_bad_cell(tmp_path, native_fmu_path):
    path, data = one_channel(tmp_path, native_fmu_path, "t,u_mps\n0.0,7000.0\n0.1,6999.0\n0_2,6998.0\n")
    assert f"{data}: line 4, column 1 (t): '0_2' is not a number" in refused(path)


def test_plain_decimal_numbers_and_the_gap_spellings_are_read(tmp_path, native_fmu_path):
    cells = ["7000", "+7000.", "-.5", "6.9e3", "6.9E+03", "690e-1", " 7000.0\t", "", "nan", "NaN"]
    rows = "".join(f"{0.1 * k:.1f},{c}\n" for k, c in enumerate(cells))
    path, _data = one_channel(tmp_path, native_fmu_path, "t,u_mps\n" + rows)
    values = load_scenario(path).experiments[0].reference.values[:, 0]
    np.testing.assert_array_equal(values[:7], [7000.0, 7000.0, -0.5, 6900.0, 6900.0, 69.0, 7000.0])
    assert np.isnan(values[7:]).all()
