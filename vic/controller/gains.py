"""vic's gains, tuned on the WAM, carried over to any robot by its apparent inertia.

A Cartesian impedance K on a TCP of apparent inertia Lambda = (J M^-1 J^T)^-1 rings at
omega = sqrt(K / Lambda) with damping ratio D / (2 sqrt(K Lambda)). Scaling every
stiffness and every damping by Lambda_robot / Lambda_WAM (per block: position, orientation)
keeps both, so the robot tracks, yields and is damped as the WAM does; a force scaled the
same way (the obstacle repulsion) deflects it as far. Lambda's block is taken as the mean of
its diagonal at the robot's ready pose (docs/fmu.md, "Gains for another robot"). The Panda's hand
puts its TCP 0.21 m beyond the wrist: about 3 times the WAM's apparent mass, 40 times its
apparent rotational inertia.

The scale is computed once per robot model and ready pose and kept in vic's cache.
"""

from __future__ import annotations

import functools
import hashlib
import json

from vic import cache
from vic.model.robots import WAM, Robot

# The FMU parameters that are gains (vic.controller.contract makes them parameters): their
# WAM values and the block of the apparent inertia whose ratio to the WAM's scales them. The
# stiffness ranges (Eq. 12) are also the fit's (vic.learning.stiffness).
GAINS = {"k_pos_min": (150.0, "pos"), "k_pos_max": (1000.0, "pos"),
         "k_ori_min": (0.5, "ori"), "k_ori_max": (6.0, "ori"),
         "null_stiffness_pos": (100.0, "pos"), "null_stiffness_arm": (600.0, "pos"),
         "null_stiffness_ori": (0.5, "ori"),
         "null_damping_pos": (35.0, "pos"), "null_damping_ori": (0.03, "ori"),
         "k_avoid": (5.0, "pos"), "k_avoid_arm": (60.0, "pos")}


def apparent_inertia(robot: Robot) -> tuple[float, float]:
    """(kg, kg m^2): the mean diagonal of the position and of the orientation block of the
    TCP's apparent inertia (J M^-1 J^T)^-1 at the robot's ready pose."""
    from vic.model.cached import model_key

    path = cache.folder("model") / f"apparent-{model_key(robot)}-{_digest(robot.ready)}.json"
    if not path.exists():
        import numpy as np

        from vic.model.cached import write
        from vic.model.arm import model_of

        model = model_of(robot)
        jac = np.array(model.jacobian(robot.ready))
        mass = np.array(model.mass_matrix(robot.ready))
        apparent = np.linalg.inv(jac @ np.linalg.solve(mass, jac.T))
        write(path, [float(np.trace(apparent[:3, :3]) / 3), float(np.trace(apparent[3:, 3:]) / 3)])
    pos, ori = json.loads(path.read_text())
    return pos, ori


def _digest(values) -> str:
    return hashlib.sha256(repr(tuple(float(v) for v in values)).encode()).hexdigest()[:12]


@functools.cache
def scale(robot: Robot) -> dict[str, float]:
    """{"pos": s, "ori": s}: the robot's apparent inertia over the WAM's (exactly 1 for the
    WAM, its gains being the reference)."""
    if robot == WAM:
        return {"pos": 1.0, "ori": 1.0}
    (pos, ori), (wam_pos, wam_ori) = apparent_inertia(robot), apparent_inertia(WAM)
    return {"pos": pos / wam_pos, "ori": ori / wam_ori}


def parameter_starts(robot: Robot) -> dict[str, float]:
    """The robot's values of the FMU's gain parameters (GAINS)."""
    s = scale(robot)
    return {name: s[block] * value for name, (value, block) in GAINS.items()}


