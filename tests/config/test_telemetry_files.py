"""Real telemetry files (issue "where users already are", item 6): quoted cells, as a spreadsheet
or pandas' QUOTE_ALL writes them, and absolute timestamps (Unix seconds, ISO 8601 date-times)
with a time zero. Before, a quoted header was refused ("no column 'w_mps'" while listing
'"w_mps"'), and a time column had to start at the flight's t = 0 in seconds."""

import csv
from datetime import datetime, timedelta, timezone

import numpy as np
import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.errors import InputError
from tests.conftest import ROOT

MODELS = ROOT / "models"
START = datetime(2026, 12, 24, 10, 0, 0, tzinfo=timezone.utc)
UNIX_START = 1766570400.0          # START as Unix seconds


@pytest.fixture(scope="module")
def shipped():
    return load_scenario(MODELS / "scenarios" / "telemetry.yaml").experiments[0].reference


def _rows():
    with open(MODELS / "telemetry" / "synthetic_flight.csv", newline="") as handle:
        rows = [row for row in csv.reader(handle) if row and not row[0].startswith("#")]
    return rows[0], rows[1:]


def _write(path, header, rows, **csv_options):
    with open(path, "w", newline="") as handle:
        csv.writer(handle, **csv_options).writerows([header, *rows])
    return path


def _scenario(tmp_path, data, time: str):
    text = (MODELS / "scenarios" / "telemetry.yaml").read_text()
    text = text.replace("../vehicles/", f"{MODELS}/vehicles/")
    text = text.replace("file: ../telemetry/synthetic_flight.csv", f"file: {data}")
    assert "time: {column: t, unit: s}" in text
    path = tmp_path / "scenario.yaml"
    path.write_text(text.replace("time: {column: t, unit: s}", f"time: {time}"))
    return path


def test_a_file_quoting_every_cell_reads_as_the_plain_one(shipped, tmp_path):
    header, rows = _rows()
    data = _write(tmp_path / "quoted.csv", header, rows, quoting=csv.QUOTE_ALL)
    assert data.read_text().startswith('"t","u_mps"')
    reference = load_scenario(_scenario(tmp_path, data, "{column: t, unit: s}")).experiments[0].reference
    assert np.array_equal(reference.times, shipped.times)
    assert np.array_equal(reference.values, shipped.values, equal_nan=True)


def test_iso_date_times_from_a_time_zero(shipped, tmp_path):
    header, rows = _rows()
    stamps = [(START + timedelta(seconds=float(r[0]))).isoformat().replace("+00:00", "Z") for r in rows]
    data = _write(tmp_path / "iso.csv", ["utc", *header[1:]], [[s, *r[1:]] for s, r in zip(stamps, rows, strict=True)])
    reference = load_scenario(_scenario(tmp_path, data, '{column: utc, unit: iso8601, zero: "2026-12-24T10:00:00Z"}')
                              ).experiments[0].reference
    assert np.max(np.abs(reference.times - shipped.times)) < 1e-9     # the file's times have 6 decimals
    first = load_scenario(_scenario(tmp_path, data, "{column: utc, unit: iso8601, zero: first}")).experiments[0]
    assert first.reference.times[0] == 0.0
    assert first.reference.times[1] == pytest.approx(shipped.times[1] - shipped.times[0], abs=1e-9)


def test_unix_seconds_and_milliseconds_from_a_time_zero(shipped, tmp_path):
    header, rows = _rows()
    seconds = _write(tmp_path / "unix.csv", ["unix_s", *header[1:]],
                     [[repr(UNIX_START + float(r[0])), *r[1:]] for r in rows])
    reference = load_scenario(_scenario(tmp_path, seconds, f"{{column: unix_s, unit: s, zero: {UNIX_START!r}}}")
                              ).experiments[0].reference
    assert np.max(np.abs(reference.times - shipped.times)) < 5e-7      # a double's spacing near 1.8e9 s: 2.4e-7 s
    milliseconds = _write(tmp_path / "ms.csv", ["t_ms", *header[1:]],
                          [[repr(round(float(r[0]) * 1000.0, 3)), *r[1:]] for r in rows])
    reference = load_scenario(_scenario(tmp_path, milliseconds, "{column: t_ms, unit: ms}")).experiments[0].reference
    assert np.max(np.abs(reference.times - shipped.times)) < 1e-12


def _problems(path) -> str:
    with pytest.raises(InputError) as caught:
        load_scenario(path)
    return "\n".join(caught.value.problems)


def test_bad_times_are_named(tmp_path):
    header, rows = _rows()
    stamps = [(START + timedelta(seconds=float(r[0]))).isoformat() for r in rows]
    good = [[s, *r[1:]] for s, r in zip(stamps, rows, strict=True)]
    data = _write(tmp_path / "iso.csv", ["utc", *header[1:]], good)
    assert "experiments[0].reference.time.zero: ISO 8601 times need a time zero" in \
        _problems(_scenario(tmp_path, data, "{column: utc, unit: iso8601}"))
    naive = _write(tmp_path / "naive.csv", ["utc", *header[1:]],
                   [[s.replace("+00:00", ""), *r[1:]] for s, r in zip(stamps, rows, strict=True)])
    assert "must both carry a UTC offset (e.g. Z) or neither" in \
        _problems(_scenario(tmp_path, naive, '{column: utc, unit: iso8601, zero: "2026-12-24T10:00:00Z"}'))
    broken = _write(tmp_path / "broken.csv", ["utc", *header[1:]], [good[0], ["yesterday", *rows[1][1:]], *good[2:]])
    message = _problems(_scenario(tmp_path, broken, "{column: utc, unit: iso8601, zero: first}"))
    assert "column 1 (utc): 'yesterday' is not an ISO 8601 date-time" in message
    assert "time.zero: 'soon': must be a finite number" in \
        _problems(_scenario(tmp_path, data.with_name("iso.csv"), "{column: utc, unit: s, zero: soon}"))
