"""result.json, the summary of a simulate or optimize run (read back by config.design)."""

from pathlib import Path

from .serialise import write_json

RESULT_FILE = "result.json"


def write_result(folder: Path, summary: dict) -> Path:
    """The run's summary as FOLDER/result.json."""
    return write_json(Path(folder) / RESULT_FILE, summary)
