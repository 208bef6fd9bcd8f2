"""glibc's malloc told to keep what one run frees for the next run in the same process.

A run's PyBullet world (its client's connect and the URDF's load) allocates about 28 MB
and frees it as it closes. glibc hands blocks that large back to the kernel (those over its
mmap threshold are unmapped; the heap's top past its trim threshold is trimmed), so the next
run's world faults its pages in anew: about 7100 page faults, and making the plant took 30
ms a run of obstacle_offset instead of 13 (of a 0.3 s run; 40 runs, timed by hand). A Dask
nanny makes it worse: its MALLOC_TRIM_THRESHOLD_=65536 (distributed's default, to return
memory) also stops glibc raising its mmap threshold from 128 KiB as blocks are freed, so
more of a run's blocks are mapped and unmapped (40 runs: 14.0 s against 12.9 kept, 0.8 s of
it the worlds). With the mmap threshold at glibc's ceiling (32 MiB) and the trim threshold
at 64 MiB the blocks stay in the heap and the next run reuses them: no page fault for the
world.

`kept` does it for a block of runs and then puts back what was there before it (the
environment's MALLOC_*_THRESHOLD_, or glibc's 128 KiB) and trims the heap. glibc's own
thresholds adapt to what is freed; put back, they are fixed. Elsewhere (not glibc) it does
nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # malloc.h
KEEP = {M_MMAP_THRESHOLD: 32 << 20, M_TRIM_THRESHOLD: 64 << 20}  # bytes
GLIBC_DEFAULT = 128 << 10
ENVIRONMENT = {M_TRIM_THRESHOLD: "MALLOC_TRIM_THRESHOLD_",
               M_MMAP_THRESHOLD: "MALLOC_MMAP_THRESHOLD_"}


def available() -> bool:
    """Whether this process's malloc is glibc's (the one this module tunes)."""
    return _libc() is not None


def _libc():
    if not sys.platform.startswith("linux"):
        return None
    libc = ctypes.CDLL(None)
    glibc = hasattr(libc, "gnu_get_libc_version") and hasattr(libc, "malloc_trim")
    return libc if glibc else None


def keep() -> None:
    """Keep freed blocks of up to 32 MiB in the heap."""
    libc = _libc()
    if libc is None:
        return
    for option, value in KEEP.items():
        libc.mallopt(option, value)


def restore() -> None:
    """The thresholds as the environment (or glibc) set them, and the kept memory handed
    back to the kernel."""
    libc = _libc()
    if libc is None:
        return
    for option, name in ENVIRONMENT.items():
        value = os.environ.get(name, "")
        libc.mallopt(option, int(value) if value.isdigit() else GLIBC_DEFAULT)
    libc.malloc_trim(0)


@contextlib.contextmanager
def kept():
    """The runs inside reuse what the ones before them freed."""
    keep()
    try:
        yield
    finally:
        restore()


def world_faults() -> int:
    """The page faults of making a PyBullet world (vic's plant) after one was closed: what
    keeping the heap saves (tests and checks by hand)."""
    import resource

    from vic.plant.arm import ArmPlant

    ArmPlant().close()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    ArmPlant().close()
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
