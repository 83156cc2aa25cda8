"""Shown output cannot drift: every block of printed output in README.md and docs/*.md is
the stdout of the command its marker names, run here. tests/docs/shown.py has the markers,
the inventory (SHOWN), how each block compares and the normalisations, none of which masks a
number; `.venv/bin/python -m tests.docs.regenerate` rewrites the stale blocks.

docs/api.md's examples are doctests (tests/system/test_api_doc.py) and docs/interop.md's
recipes are run by tests/fmi/test_docs.py; they are not repeated here. About 20 s on the
2-core machine: five optimisations, each run once for all of its blocks (mars_entry, the
longest, 7-9 s).
"""

import pytest

from tests.docs import shown

# Lines the CLI prints that no other kind of block holds: an unmarked block with one is an
# output nobody checks.
TELLTALES = ("full weight  similarity guess", "parameter                   fit", "status: ", "optimality: ",
             "trajectory evaluations", "designs flown", "No thrust (the motor's mode off)", "Similarity rules",
             "Cramer-Rao lower bounds", "wrote ")


@pytest.fixture(scope="module")
def printed(tmp_path_factory, native_fmu_path):
    """The stdout lines of a command (shown.run), run once per module."""
    runs: dict[str, list[str]] = {}

    def of(command: str) -> list[str]:
        if command not in runs:
            runs[command] = shown.run(command, tmp_path_factory.mktemp("shown"))
        return runs[command]

    return of


def _begins(line: str, layout_line: str) -> bool:
    return line == layout_line or line.startswith(layout_line + " ")


def test_the_marked_blocks_are_the_inventory():
    marked = [(b.document, b.command) for b in shown.marked_blocks()]
    assert marked == [(s.document, s.command) for s in shown.SHOWN]


def test_an_unmarked_block_shows_no_printed_output():
    unmarked = [(block.where, line) for document in shown.documents() for block in shown.fenced_blocks(document)
                if not block.command for line in block.lines if any(t in line for t in TELLTALES)]
    assert unmarked == []


@pytest.mark.parametrize("entry", [s for s in shown.SHOWN if s.compared != shown.LAYOUT], ids=lambda s: s.name)
def test_the_marked_command_is_the_one_the_text_names(entry):
    """The section above the block states the marker's command (as `trajmatch ...` or `.venv/bin/trajmatch ...`)."""
    block = shown.block_of(entry)
    lines = (shown.ROOT / entry.document).read_text(encoding="utf-8").splitlines()[:block.line - 2]
    heading = max(i for i, line in enumerate(lines) if line.startswith("#"))
    assert entry.command in "\n".join(lines[heading:]), f"{block.where}: the section does not state the command"


@pytest.mark.parametrize("entry", [s for s in shown.SHOWN if s.compared != shown.LAYOUT], ids=lambda s: s.name)
def test_the_block_is_what_the_command_prints(entry, printed):
    block = shown.block_of(entry)
    assert shown.wall_time(block.lines) == shown.wall_time(shown.expected(entry, printed(entry.command))), \
        f"{block.where} is stale: `.venv/bin/python -m tests.docs.regenerate` rewrites it"


@pytest.mark.parametrize("entry", [s for s in shown.SHOWN if s.compared == shown.LAYOUT], ids=lambda s: s.name)
def test_the_layout_begins_the_printed_lines(entry, printed):
    block, lines = shown.block_of(entry), printed(entry.command)
    starts = [i for i in range(len(lines) - len(block.lines) + 1)
              if all(map(_begins, lines[i:i + len(block.lines)], block.lines))]
    assert starts, f"{block.where}: its lines begin no run of {len(block.lines)} lines of {entry.command}'s stdout"
