"""The processes of a run started in its own session (its own process group)."""

import os
import time


def assert_group_ended(pgid: int, within_s: float = 10.0) -> None:
    """Every process of the group `pgid` has ended within `within_s` s: a stopped run leaves none behind."""
    deadline = time.monotonic() + within_s
    while _group_alive(pgid):
        assert time.monotonic() < deadline, "processes of the run are left behind"
        time.sleep(0.05)


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True
