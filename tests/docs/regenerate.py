"""Rewrite the stale marked blocks of README.md and docs/*.md from their commands' stdout.

    .venv/bin/python -m tests.docs.regenerate [--check]

Runs each command of tests/docs/shown.py's SHOWN once and replaces the inside of every WHOLE
or EXCERPT block that differs from what the command prints (a block that differs only in its
wall time is kept); the fences, the markers and the text around them are left alone. Prints
each change as a diff; --check writes nothing. LAYOUT blocks are written by hand.
"""

import argparse
import difflib
import sys
import tempfile
from pathlib import Path

from tests.docs import shown


def stale_blocks(scratch: Path) -> list[tuple[shown.Block, list[str]]]:
    """(block, the lines it should hold) for every stale block."""
    printed: dict[str, list[str]] = {}
    stale = []
    for entry in shown.SHOWN:
        if entry.compared == shown.LAYOUT:
            continue
        if entry.command not in printed:
            printed[entry.command] = shown.run(entry.command, scratch / str(len(printed)))
        block, lines = shown.block_of(entry), shown.expected(entry, printed[entry.command])
        if shown.wall_time(block.lines) != shown.wall_time(lines):
            stale.append((block, lines))
    return stale


def rewrite(block: shown.Block, lines: list[str]) -> None:
    path = shown.ROOT / block.document
    text = path.read_text(encoding="utf-8").split("\n")
    assert tuple(text[block.line:block.line + len(block.lines)]) == block.lines, f"{block.where} moved"
    text[block.line:block.line + len(block.lines)] = lines
    path.write_text("\n".join(text), encoding="utf-8")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="print the changes, write nothing")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as scratch:
        stale = stale_blocks(Path(scratch))
    for block, lines in sorted(stale, key=lambda s: (s[0].document, -s[0].line)):   # bottom up: lines stay put
        before, after = ([f"{line}\n" for line in side] for side in (block.lines, lines))
        sys.stdout.writelines(difflib.unified_diff(before, after, f"{block.where} (shown)", block.command))
        if not args.check:
            rewrite(block, lines)
    print(f"{len(stale)} stale block(s){'' if args.check or not stale else ' rewritten'}")
    return 1 if stale and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
