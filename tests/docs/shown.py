"""The documents' blocks of printed output, the commands that print them, and how they compare.

A block of printed output in README.md or docs/*.md is marked by the line before its fence,

    <!-- output of: trajmatch optimize models/scenarios/example.yaml -o runs/example --force -->

which names the command as a reader types it at the project root. SHOWN lists every marked
block and how it compares with the command's stdout (the progress bars are on stderr):

- WHOLE: the whole stdout but the blank lines around it and the closing `wrote OUTDIR` line;
- EXCERPT: the consecutive stdout lines from the first line matching `first` to the next
  one matching `last` (the document leaves out, e.g., the similarity report before);
- LAYOUT: the block is written by hand (docs/method.md's Table 3 with the numbers left
  out); each of its lines begins one of consecutive stdout lines, the rest of that line
  starting with a space. Checked, never regenerated.

The command runs with its `-o` folder moved to a temporary one. The normalisations are
these and no others; each masks what differs between two runs of one command, never a
computed number:

- the temporary output folder is written back as the command's `-o` argument;
- the checkout's absolute path is dropped (`/work/main/models/...` -> `models/...`);
- `wall_time`, applied to both sides when comparing: the wall time that closes the
  "N iterations, ..." line ("..., 0.3 s").
"""

import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from tests.conftest import ROOT

CLI = Path(sys.executable).with_name("trajmatch")
MARKER = re.compile(r"^<!-- output of: (?P<command>.+?) -->$")
FENCE = re.compile(r"^ *```")
WALL_TIME = re.compile(r"^(?P<kept>\d+ iterations, .*, )\d+(?:\.\d+)? s$")
WHOLE, EXCERPT, LAYOUT = "whole", "excerpt", "layout"

EXAMPLE = "trajmatch optimize models/scenarios/example.yaml -o runs/example --force"
TELEMETRY = "trajmatch optimize models/scenarios/telemetry.yaml -o runs/telemetry"
SENSOR_ERRORS = "trajmatch optimize models/scenarios/sensor_errors.yaml -o runs/sensor_errors"
THREE_ENTRIES = "trajmatch optimize models/scenarios/three_entries.yaml -o runs/three_entries"
THRUST = "trajmatch optimize models/scenarios/thrust_augmented.yaml -o runs/thrust"
MARS_ENTRY = "trajmatch optimize models/scenarios/mars_entry.yaml -o runs/mars_entry"
TABLE_3 = r"\s+full weight  similarity guess\s+optimum$"


@dataclass(frozen=True)
class Shown:
    """A marked block: its name (the test id), document, command, how it compares, and for an
    EXCERPT the patterns (re.match) of its first and last lines."""

    name: str
    document: str
    command: str
    compared: str
    first: str = ""
    last: str = ""


# Every marked block, in the order of documents() and of the blocks in each document.
SHOWN = (
    Shown("readme_table_3", "README.md", EXAMPLE, EXCERPT, TABLE_3, r"epsilon \(SMM\) "),
    Shown("readme_telemetry", "README.md", TELEMETRY, EXCERPT, r"parameter\s+fit\s", r"fit quality: "),
    Shown("readme_sensor_errors", "README.md", SENSOR_ERRORS, EXCERPT, r"parameter\s+fit\s", r"fit quality: "),
    Shown("example", "docs/examples.md", EXAMPLE, EXCERPT, TABLE_3, WALL_TIME.pattern),
    Shown("telemetry", "docs/examples.md", TELEMETRY, WHOLE),
    Shown("three_entries", "docs/examples.md", THREE_ENTRIES, WHOLE),
    Shown("thrust_table_3", "docs/examples.md", THRUST, EXCERPT, TABLE_3, r"epsilon \(SMM\) "),
    Shown("thrust_comparison", "docs/examples.md", THRUST, EXCERPT, r"No thrust \(the motor's mode off\) vs thrust",
          r"no thrust: speed matched "),
    Shown("mars_entry", "docs/examples.md", MARS_ENTRY, EXCERPT, TABLE_3, r"weighting: "),
    Shown("table_3_layout", "docs/method.md", EXAMPLE, LAYOUT),
)


@dataclass(frozen=True)
class Block:
    """One fenced block: its document (relative to the root), the line of its opening fence
    (1-based), the command its marker names ("" when unmarked) and its lines."""

    document: str
    line: int
    command: str
    lines: tuple[str, ...]

    @property
    def where(self) -> str:
        return f"{self.document}:{self.line}"


def documents() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def fenced_blocks(document: Path) -> list[Block]:
    """Every fenced block of `document`, with the command of its marker if it has one."""
    text = document.read_text(encoding="utf-8").splitlines()
    blocks, start = [], None
    for number, line in enumerate(text):
        if not FENCE.match(line):
            continue
        if start is None:
            start = number
            continue
        marker = MARKER.match(text[start - 1]) if start > 0 else None
        blocks.append(Block(str(document.relative_to(ROOT)), start + 1, marker["command"] if marker else "",
                            tuple(text[start + 1:number])))
        start = None
    assert start is None, f"{document}:{start + 1}: a fence is never closed"
    return blocks


def marked_blocks() -> list[Block]:
    return [block for document in documents() for block in fenced_blocks(document) if block.command]


def block_of(entry: Shown) -> Block:
    """The block of `entry`: the n-th marked block of its document naming its command."""
    same = [s for s in SHOWN if (s.document, s.command) == (entry.document, entry.command)]
    blocks = [b for b in marked_blocks() if (b.document, b.command) == (entry.document, entry.command)]
    assert len(blocks) == len(same), f"{entry.document}: {len(blocks)} blocks marked {entry.command!r}"
    return blocks[same.index(entry)]


def wall_time(lines) -> list[str]:
    return [WALL_TIME.sub(r"\g<kept><wall time> s", line) for line in lines]


def output_folder(command: str) -> str:
    argv = shlex.split(command)
    assert argv.count("-o") == 1, f"the command names no (or several) -o folders: {command}"
    return argv[argv.index("-o") + 1]


def run(command: str, scratch: Path) -> list[str]:
    """`command` (as a marker names it) run at the project root with its `-o` folder in
    `scratch`; its stdout lines, the folder and the checkout's path as the documents write
    them. A failed command fails with its stderr."""
    argv = shlex.split(command)
    assert argv[0] in ("trajmatch", ".venv/bin/trajmatch"), f"not a trajmatch command: {command}"
    shown_folder = output_folder(command)
    folder = scratch / Path(shown_folder).name
    argv[argv.index("-o") + 1] = str(folder)
    done = subprocess.run([str(CLI), *argv[1:]], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{command}: exit {done.returncode}\n{done.stderr[-3000:]}"
    return done.stdout.replace(str(folder), shown_folder).replace(f"{ROOT}/", "").splitlines()


def expected(entry: Shown, printed: list[str]) -> list[str]:
    """What the block of a WHOLE or EXCERPT entry shows of the command's stdout `printed`."""
    if entry.compared == WHOLE:
        wrote = f"wrote {output_folder(entry.command)}"
        assert printed and printed[-1] == wrote, f"{entry.command}: its stdout does not end {wrote!r}"
        return "\n".join(printed[:-1]).strip("\n").split("\n")
    assert entry.compared == EXCERPT, entry
    starts = [i for i, line in enumerate(printed) if re.match(entry.first, line)]
    assert len(starts) == 1, f"{entry.command}: {len(starts)} lines match {entry.first!r}"
    ends = [i for i, line in enumerate(printed) if i >= starts[0] and re.match(entry.last, line)]
    assert ends, f"{entry.command}: no line after {printed[starts[0]]!r} matches {entry.last!r}"
    return printed[starts[0]:ends[0] + 1]
