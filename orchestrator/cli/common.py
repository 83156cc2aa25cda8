"""What every command shares: exit codes and printing to standard output."""

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
"""0 ok (complete), 1 the run failed, 2 bad input, 130 interrupted (Ctrl-C)."""


def say(*lines: str) -> None:
    """Print lines to standard output at once."""
    print(*lines, sep="\n", flush=True)


def check_count(value: int | None, option: str, minimum: int) -> None:
    """A command-line count (workers, starts) of at least `minimum`; InputError otherwise."""
    from ..errors import InputError

    if value is not None and value < minimum:
        raise InputError("command line", [f"{option} {value}: must be >= {minimum}"])
