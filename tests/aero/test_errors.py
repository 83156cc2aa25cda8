"""orchestrator.aero.errors: a geometry file or database that cannot be read or parsed is refused
naming the file (and the line of a syntax error), as the bad fields of a parsed one are."""

import pytest

from orchestrator.aero.database import load_database_checked
from orchestrator.aero.errors import AeroInputError
from orchestrator.aero.geometry import load_geometry


@pytest.mark.parametrize("load, suffix, text, syntax", [
    (load_database_checked, ".json", '{"format": "trajmatch-aero",\n  "version": }',
     r"broken\.json: line 2: invalid JSON"),
    (load_geometry, ".yaml", "geometry: [1, 2\n", r"broken\.yaml: line \d+: invalid YAML"),
])
def test_a_file_that_is_broken_or_absent_is_named(load, suffix, text, syntax, tmp_path):
    broken = tmp_path / f"broken{suffix}"
    broken.write_text(text, encoding="utf-8")
    with pytest.raises(AeroInputError, match=syntax):
        load(broken)
    with pytest.raises(AeroInputError, match=rf"absent\{suffix}: cannot read"):
        load(tmp_path / f"absent{suffix}")


def test_the_error_is_a_value_error():
    assert issubclass(AeroInputError, ValueError)
