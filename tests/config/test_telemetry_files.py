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


# Parquet and HDF5 (issue 30, item 6): the shipped CSV's samples written as columns read as the
# same table, bit for bit; each format's own problems named; without the reader, the extra named.

def _columns():
    """The shipped CSV's columns as Python floats (float() of each cell, as the CSV reader takes
    them), None for an empty cell."""
    header, rows = _rows()
    return {name: [float(row[i]) if row[i].strip() else None for row in rows] for i, name in enumerate(header)}


def _parquet(path, columns, **types):
    pa = pytest.importorskip("pyarrow", reason="the parquet extra's pyarrow")
    import pyarrow.parquet as pq

    pq.write_table(pa.table({name: pa.array(values, types.get(name, pa.float64()))
                             for name, values in columns.items()}), path)
    return path


def _hdf5(path, columns, group="/", **dtypes):
    h5py = pytest.importorskip("h5py", reason="the hdf5 extra's h5py")
    with h5py.File(path, "w") as handle:
        node = handle.require_group(group)
        for name, values in columns.items():
            data = [np.nan if v is None else v for v in values]
            node.create_dataset(name, data=np.array(data, dtype=dtypes.get(name, np.float64)))
    return path


def _same(reference, shipped):
    assert reference.times.tobytes() == shipped.times.tobytes()
    assert reference.values.tobytes() == shipped.values.tobytes()       # the gaps' nan bits too
    assert np.isnan(shipped.values).sum() == 3                           # the file's three missing cells


def test_a_parquet_file_reads_as_the_csv_bit_for_bit(shipped, tmp_path):
    data = _parquet(tmp_path / "flight.parquet", _columns())           # the gaps as Parquet nulls
    reference = load_scenario(_scenario(tmp_path, data, "{column: t, unit: s}")).experiments[0].reference
    _same(reference, shipped)
    assert reference.row_word == "row" and reference.lines[0] == 1 and reference.lines[-1] == len(shipped.times)


def test_an_hdf5_file_reads_as_the_csv_bit_for_bit(shipped, tmp_path):
    root = _hdf5(tmp_path / "flight.h5", _columns())                     # the gaps as NaN
    _same(load_scenario(_scenario(tmp_path, root, "{column: t, unit: s}")).experiments[0].reference, shipped)
    nested = _hdf5(tmp_path / "flight.hdf5", _columns(), group="/flights/one")
    path = _scenario(tmp_path, nested, "{column: t, unit: s}")
    path.write_text(path.read_text().replace("      time:", "      group: /flights/one\n      time:", 1))
    _same(load_scenario(path).experiments[0].reference, shipped)


def test_date_times_as_parquet_timestamps_and_hdf5_texts(shipped, tmp_path):
    columns = _columns()
    stamps = [START + timedelta(seconds=t) for t in columns.pop("t")]
    pa = pytest.importorskip("pyarrow", reason="the parquet extra's pyarrow")
    data = _parquet(tmp_path / "iso.parquet", {"utc": stamps, **columns}, utc=pa.timestamp("ns", "UTC"))
    time = '{column: utc, unit: iso8601, zero: "2026-12-24T10:00:00Z"}'
    reference = load_scenario(_scenario(tmp_path, data, time)).experiments[0].reference
    assert np.max(np.abs(reference.times - shipped.times)) < 1e-9      # the file's times have 6 decimals
    texts = _hdf5(tmp_path / "iso.h5", columns)
    import h5py

    with h5py.File(texts, "a") as handle:
        handle.create_dataset("utc", data=[s.isoformat() for s in stamps], dtype=h5py.string_dtype())
    reference = load_scenario(_scenario(tmp_path, texts, time)).experiments[0].reference
    assert np.max(np.abs(reference.times - shipped.times)) < 1e-9


def test_bad_columns_are_named_by_file_row_and_column(tmp_path):
    columns = _columns()
    columns["t"][4], columns["q_dps"][7] = columns["t"][3], float("inf")
    data = _parquet(tmp_path / "bad.parquet", columns)
    message = _problems(_scenario(tmp_path, data, "{column: t, unit: s}"))
    assert f"{data}: row 5, column t: time {columns['t'][4]:g} s does not increase" in message
    assert f"{data}: row 8, column q_dps: inf is not finite" in message
    columns = _columns()
    columns["t"][2] = None
    pa = pytest.importorskip("pyarrow", reason="the parquet extra's pyarrow")
    texts = _parquet(tmp_path / "texts.parquet", {**columns, "u_mps": [str(v) for v in columns["u_mps"]]},
                     u_mps=pa.string())
    message = _problems(_scenario(tmp_path, texts, "{column: t, unit: s}"))
    assert f"{texts}: row 3, column t: the time is missing" in message
    assert f"{texts}: column u_mps: text values, not numbers" in message
    short = _columns()
    short["w_mps"] = short["w_mps"][:-1]
    h5 = _hdf5(tmp_path / "short.h5", {k: v for k, v in short.items() if k != "r_dps"})
    message = _problems(_scenario(tmp_path, h5, "{column: t, unit: s}"))
    assert f"{h5}: no column 'r_dps' (datasets in /: q_dps, t, u_mps, v_mps, w_mps)" in message
    h5 = _hdf5(tmp_path / "short2.h5", short)
    assert (f"{h5}: column w_mps: {len(short['t']) - 1} values, the time column t has {len(short['t'])}"
            in _problems(_scenario(tmp_path, h5, "{column: t, unit: s}")))
    path = _scenario(tmp_path, MODELS / "telemetry" / "synthetic_flight.csv", "{column: t, unit: s}")
    path.write_text(path.read_text().replace("      time:", "      group: /flight\n      time:", 1))
    assert "experiments[0].reference.group: '/flight': only an HDF5 file (.h5, .hdf5) has groups" in _problems(path)
    path = _scenario(tmp_path, h5, "{column: t, unit: s}")
    path.write_text(path.read_text().replace("      time:", "      group: /flight\n      time:", 1))
    assert f"{h5}: no group '/flight' (groups: /)" in _problems(path)


BLOCKER = """
import sys
from importlib.abc import MetaPathFinder

class Blocked(MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in ("pyarrow", "h5py"):
            raise ModuleNotFoundError(f"No module named {name!r} (blocked)", name=name)
        return None

sys.meta_path.insert(0, Blocked())
from orchestrator.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("suffix, extra, package", [(".parquet", "parquet", "pyarrow"), (".h5", "hdf5", "h5py")])
def test_without_the_reader_the_message_names_the_extra(tmp_path, suffix, extra, package):
    """A real process whose imports of pyarrow and h5py fail (a meta_path finder): exit 2 and the
    extra named, whatever this environment has installed. The file need not be valid: the
    reader is asked for before the file is opened."""
    import subprocess
    import sys

    data = tmp_path / f"flight{suffix}"
    data.write_bytes(b"not read")
    path = _scenario(tmp_path, data, "{column: t, unit: s}")
    done = subprocess.run([sys.executable, "-c", BLOCKER, "simulate", str(path), "-o", str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert (f"experiments[0].reference.file: {data}: reading a {'Parquet' if extra == 'parquet' else 'HDF5'} "
            f"file needs {package}, which is not installed: pip install 'trajmatch[{extra}]' (or pip install "
            f"{package})") in done.stderr
    assert "Traceback" not in done.stderr
