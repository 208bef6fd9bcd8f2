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


def wait_until_catching(pid: int, signum: int, seconds: float = 20.0) -> None:
    """Return once process `pid` has a handler for `signum` (the SigCgt mask of
    /proc/PID/status): before that, a signal acts the operating system's default way."""
    deadline = time.monotonic() + seconds
    status = Path(f"/proc/{pid}/status")
    while time.monotonic() < deadline:
        for line in status.read_text().splitlines():
            if line.startswith("SigCgt:") and int(line.split()[1], 16) >> (signum - 1) & 1:
                return
        time.sleep(0.002)
    raise TimeoutError(f"process {pid} installed no handler for signal {signum}")
