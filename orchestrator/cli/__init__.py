"""The `trajmatch` command line: argparse, progress bars, printing, exit codes."""

from .app import build_parser, main

__all__ = ["build_parser", "main"]
