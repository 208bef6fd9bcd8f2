"""How large a run's log will be, estimated before the run from its topics and rates, so a
run whose log cannot fit on its disk is refused before it starts (docs/log.md).

The bytes of each topic's messages with their MCAP record headers were measured on the
shipped baselines (about 1330 bytes a step since /controller is protobuf; 1560 with its
JSON); zstd made them 0.41-0.43 of that on the baselines' 1.5-2.4 s runs in the Foxglove
SDK's chunks (0.49 with the JSON, 0.23 on a 9000 s run) and makes them 0.43-0.46 in vic's own
of 500 steps (11 s of give_water and one_obstacle), so the estimate takes 0.55: it errs on
the large side (tests/test_outputs.py checks it stays above every baseline, within 1.5 times).
"""

from __future__ import annotations

import shutil
from pathlib import Path

from vic.errors import InputError
from vic.logs import topics as T

RECORD = 31  # bytes of an MCAP message record around its data
MESSAGE = {T.JOINT_STATES: 300, T.EE_POSE: 120, T.EE_REFERENCE: 120, T.CONTROLLER: 480,
           T.STIFFNESS: 590, T.TF: 820, T.STIFFNESS_ELLIPSOID: 210, T.TRAIL: 3200}  # bytes of data
OBSTACLE = 100  # bytes of /obstacles data per obstacle (and message)
CLEARANCE = 90  # bytes of /arm_clearance data per obstacle, plus 40 a message
CONTACT = 30  # bytes of /contacts data per obstacle, plus 40 a message: every step, when touching
FIXED = 80_000  # the URDF, the reference's path, schemas, channels, metadata, summary, index
COMPRESSED = 0.55  # of the messages' bytes, after zstd (at most 0.43 measured)


def per_step(obstacles: int) -> float:
    """Bytes a control step adds to the log, on average."""
    every = {T.STIFFNESS: T.STIFFNESS_EVERY, T.TF: T.TF_EVERY,
             T.STIFFNESS_ELLIPSOID: T.ELLIPSOID_EVERY, T.TRAIL: T.TRAIL_EVERY}
    size = sum((data + RECORD) / every.get(topic, 1) for topic, data in MESSAGE.items())
    if obstacles:
        size += (obstacles * OBSTACLE + RECORD) / T.OBSTACLES_EVERY
        size += (obstacles * CLEARANCE + 40 + RECORD) / T.CLEARANCE_EVERY
        size += obstacles * CONTACT + 40 + RECORD  # as if always touching: an upper bound
    return size


def estimate(steps: int, obstacles: int) -> int:
    """Bytes of the log of a run of `steps` steps with `obstacles` obstacles."""
    return int(FIXED + steps * per_step(obstacles) * COMPRESSED)


def check_room(path: Path, steps: int, obstacles: int) -> int:
    """The estimate for a log at `path`; InputError naming it and the free space when it
    would not fit on the disk that holds `path`."""
    need = estimate(steps, obstacles)
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    free = shutil.disk_usage(folder).free
    if need > free:
        raise InputError(f"{path}: the log of {steps} steps would take about "
                         f"{need / 1e6:.0f} MB, and {free / 1e6:.0f} MB are free on its disk "
                         "(shorten duration or lengthen step)")
    return need
