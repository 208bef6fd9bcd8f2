"""Test helper: the processes of a process group that are still alive."""

import time
from pathlib import Path


def alive(group: int) -> list[int]:
    """Processes of the group that have not exited (zombies have)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == group and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def wait_until_gone(group: int, seconds: float = 20.0) -> list[int]:
    """The group's live processes once none is left or `seconds` have passed."""
    deadline = time.monotonic() + seconds
    while alive(group) and time.monotonic() < deadline:
        time.sleep(0.05)
    return alive(group)
