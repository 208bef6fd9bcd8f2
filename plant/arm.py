"""A PyBullet simulation of a serial arm (a vic.model.robots.Robot: the WAM by default) under
joint-torque control.

Torque control done right: the default velocity motors are switched off, inertias come from
the URDF, Bullet's own link damping is zeroed and joint damping is an explicit viscous term
(tau_damping = -D dq) that the plant adds itself. Commanded torques are clipped at the URDF's
peak torques; each step reports which joints saturated and which sit at a limit.
URDF joint limits are hard stops (Bullet joint-limit constraints).

The same sequence of calls gives bit-identical states (DIRECT mode, fixed step).
Units: s, rad, rad/s, Nm, N, m. Quaternions are (w, x, y, z).
"""

from __future__ import annotations

import ctypes
import functools
import math
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vic.model.robot import GRAVITY
from vic.model.robots import WAM, Robot


@functools.cache
def pybullet_module():
    """Import pybullet, whose C code prints "pybullet build time: ..." to stderr on import,
    before every vic-run command's own output. An import error is still raised. Done when
    the first plant is made, not when this module is imported."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            import pybullet
            ctypes.CDLL(None).fflush(None)  # C's buffered output goes to /dev/null too
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return pybullet


LIMIT_TOLERANCE = 1e-3  # rad: a joint this close to (or past) a limit counts as at the limit


@dataclass(slots=True)
class StepReport:
    """What one step applied and met (made every step: a plain slotted class keeps it cheap)."""

    command: list  # the commanded torques, Nm
    applied: list  # the motor torques after saturation, Nm (damping not included)
    _plant: "ArmPlant"

    @property
    def tau(self) -> np.ndarray:
        """(N,) motor torque after saturation, Nm (damping not included)."""
        return np.array(self.applied)

    @property
    def any_saturated(self) -> bool:
        return self.applied != self.command

    @property
    def saturated(self) -> np.ndarray:
        """(N,) bool, the command exceeded the peak torque."""
        return np.array(self.applied) != np.array(self.command)

    @property
    def at_limit(self) -> np.ndarray:
        """(N,) bool, the joint is at a position limit after the step."""
        q = self._plant.state()[0]
        p = self._plant
        return (q <= p.lower + LIMIT_TOLERANCE) | (q >= p.upper - LIMIT_TOLERANCE)


@dataclass(frozen=True)
class Push:
    """An external force (N) and torque (Nm), base frame, at a link's origin, for start <= t < stop."""

    link: str
    force: np.ndarray
    torque: np.ndarray
    start: float
    stop: float


@dataclass
class Sphere:
    """A sphere obstacle; visual only unless `collides`."""

    centre: np.ndarray  # (3,) m
    radius: float  # m
    collides: bool
    body: int = field(repr=False)


class _Client:
    """PyBullet's module functions bound to one physics client (no global default client)."""

    def __init__(self, gui: bool):
        self.module = pybullet_module()
        self.id = self.module.connect(self.module.GUI if gui else self.module.DIRECT)

    def __getattr__(self, name: str):
        """A function bound to this client, or one of pybullet's constants."""
        value = getattr(self.module, name)
        if callable(value):
            value = functools.partial(value, physicsClientId=self.id)
        setattr(self, name, value)  # found directly from now on
        return value


class ArmPlant:
    """A robot in its own PyBullet world (one physics client per plant)."""

    def __init__(self, *, time_step: float = 1e-3, gui: bool = False, joint_damping=0.0,
                 q0=None, robot: Robot = WAM):
        if time_step <= 0:
            raise ValueError(f"time_step must be > 0 s, got {time_step}")
        q0 = robot.home if q0 is None else q0
        self._p, self._folder = None, None
        urdf = robot.urdf
        if robot.description != urdf.read_text():  # meshes resolved: load that copy
            self._folder = tempfile.TemporaryDirectory(prefix="vic-plant-")
            urdf = Path(self._folder.name) / urdf.name
            urdf.write_text(robot.description)
        self._p = _Client(gui)
        self._gui = gui
        self._p.setPhysicsEngineParameter(fixedTimeStep=time_step, deterministicOverlappingPairs=1)
        self._p.setGravity(*GRAVITY)
        self.time_step = time_step
        self._steps = 0
        try:
            self.robot = self._p.loadURDF(str(urdf), useFixedBase=True,
                                          flags=self._p.URDF_USE_INERTIA_FROM_FILE
                                          | self._p.URDF_USE_IMPLICIT_CYLINDER)
        except self._p.module.error:
            self.close()
            raise ValueError(f"{robot.urdf}: PyBullet cannot load this URDF") from None
        self.link_index = {robot.base_link: -1}
        by_name, others = {}, []
        for j in range(self._p.getNumJoints(self.robot)):
            info = self._p.getJointInfo(self.robot, j)
            self.link_index[info[12].decode()] = j
            if info[2] != self._p.JOINT_FIXED:
                by_name[info[1].decode()] = info
        missing = [name for name in robot.joint_names if name not in by_name]
        if missing:
            raise ValueError(f"{urdf}: no movable joint {missing[0]!r} (the robot's joints: "
                             f"{robot.joint_names})")
        joints = [by_name[name] for name in robot.joint_names]  # the chain, in order
        others = [info[0] for name, info in by_name.items() if name not in robot.joint_names]
        self.joint_names = robot.joint_names
        self.n = n = len(joints)
        self._joints = [info[0] for info in joints]
        self.lower = np.array([info[8] for info in joints])
        self.upper = np.array([info[9] for info in joints])
        self.peak_torque = np.array([info[10] for info in joints])
        self.joint_damping = np.broadcast_to(np.asarray(joint_damping, float), (n,)).copy()
        self._damped = bool(self.joint_damping.any())
        self._peak = self.peak_torque.tolist()
        self.tool_link = robot.tool_link
        self._tool = self.link_index[robot.tool_link]
        for link in self.link_index.values():
            self._p.changeDynamics(self.robot, link, linearDamping=0.0, angularDamping=0.0,
                                   jointDamping=0.0)
        # Velocity motors are on by default and would fight the torque command.
        self._p.setJointMotorControlArray(self.robot, self._joints, self._p.VELOCITY_CONTROL,
                                          forces=[0.0] * n)
        # Joints off the chain (a gripper's fingers, a camera's pan) are held where they are.
        if others:
            self._p.setJointMotorControlArray(self.robot, others, self._p.POSITION_CONTROL,
                                              targetPositions=[0.0] * len(others),
                                              forces=[1e4] * len(others))
        self.pushes: list[Push] = []
        self.obstacles: dict[str, Sphere] = {}
        self.saturation_count = 0  # steps in which at least one joint saturated
        self._glass = None
        self._state = None  # (q, dq) cached until the next step or set_state
        # the calls of every step, bound once: a partial without keywords, the client id by
        # position where it can be (each keyword merged or parsed costs a few tenths of a us)
        module, client = self._p.module, self._p.id
        self._joint_states = functools.partial(module.getJointStates, self.robot, self._joints,
                                               client)
        self._step_simulation = functools.partial(module.stepSimulation, client)
        self._set_torques = functools.partial(module.setJointMotorControlArray, self.robot,
                                              self._joints, module.TORQUE_CONTROL)
        self._client = client
        self.set_state(q0)

    # -- state ---------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time, s (counted in steps, so it does not drift)."""
        return self._steps * self.time_step

    def set_state(self, q, dq=None) -> None:
        """Teleport the joints to q (N,) rad with velocities dq (N,) rad/s (default zero)."""
        n = self.n
        q = np.asarray(q, float)
        dq = np.zeros(n) if dq is None else np.asarray(dq, float)
        if q.shape != (n,) or dq.shape != (n,):
            raise ValueError(f"q and dq must have shape ({n},), got {q.shape} and {dq.shape}")
        for j, qj, dqj in zip(self._joints, q, dq):
            self._p.resetJointState(self.robot, j, float(qj), float(dqj))
        self._state = None
        self._sync_glass()

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (N,) rad and velocities (N,) rad/s (read-only arrays)."""
        both = self.state_vector()
        return both[:self.n], both[self.n:]

    def state_vector(self) -> np.ndarray:
        """(2N,) joint positions then velocities, read-only (one array: cheap to copy on)."""
        if self._state is None:
            states = self._joint_states()
            self._state = np.array([s[0] for s in states] + [s[1] for s in states])
            self._state.flags.writeable = False
        return self._state

    def link_pose(self, link: str) -> tuple[np.ndarray, np.ndarray]:
        """Origin (3,) m and quaternion (4,) w,x,y,z of a link's URDF frame in the base frame."""
        index = self._link(link)
        if index == -1:
            pos, xyzw = self._p.getBasePositionAndOrientation(self.robot)
        else:
            state = self._p.getLinkState(self.robot, index, computeForwardKinematics=True)
            pos, xyzw = state[4], state[5]
        return np.array(pos), np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]])

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """TCP (link wam_tool) position (3,) m and quaternion (4,) w,x,y,z."""
        return self.link_pose(self.tool_link)

    # -- stepping ------------------------------------------------------------------------
    def step(self, tau) -> StepReport:
        """Apply joint torques tau (N,) Nm for one time step and advance the simulation."""
        command = np.asarray(tau, float).tolist()  # plain floats: the per-step checks stay cheap
        if len(command) != self.n or not math.isfinite(sum(command)):
            raise ValueError(f"tau must be {self.n} finite torques, got {tau!r}")
        applied = [p if t > p else (-p if t < -p else t) for t, p in zip(command, self._peak)]
        motors = applied
        if self._damped:
            motors = (np.array(applied) - self.joint_damping * self.state()[1]).tolist()
        self._set_torques(forces=motors, physicsClientId=self._client)
        if self.pushes:
            self._apply_pushes(self.time)
        self._step_simulation()
        if self._gui:
            self._sync_glass()
        self.advanced(1, int(applied != command))
        return StepReport(command, applied, self)

    def stepping_calls(self, contacts: list) -> tuple:
        """What the runner's steps in C call (vic/cosim/pybullet_steps.c), as `step` calls it:
        setJointMotorControlArray bound to the robot's joints and its keywords (the torques
        clipped, less the joint damping (`joint_damping`), go in as "forces"), stepSimulation,
        getJointStates bound to the joints; for each name of `contacts` the obstacle's
        getContactPoints with the robot (None for None); the per-step Python of the plant
        or None: before the step (k) the pushes, after it the glass drawn (gui). Their sum of
        the contact points' normal forces (item 9) is the contact force, N. Then the caller
        says how far it went (`advanced`)."""
        reads = tuple(None if name is None else functools.partial(
            self._p.getContactPoints, self.robot, self._obstacle(name).body) for name in contacts)
        before = (lambda k: self._apply_pushes(k * self.time_step)) if self.pushes else None
        return (self._set_torques, {"physicsClientId": self._client}, self._step_simulation,
                self._joint_states, reads, before, self._sync_glass if self._gui else None)

    def advanced(self, steps: int, saturated: int) -> None:
        """`steps` steps were made, `saturated` of them with a torque clipped at the peak
        torques (by `step`, or by the runner through stepping_calls)."""
        self._steps += steps
        self.saturation_count += saturated
        self._state = None

    # -- disturbances --------------------------------------------------------------------
    def push(self, link: str, force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0), *,
             start: float, duration: float) -> Push:
        """Schedule an external force/torque (base frame) at `link`'s origin over a time window."""
        self._link(link)
        force, torque = np.asarray(force, float), np.asarray(torque, float)
        if force.shape != (3,) or torque.shape != (3,):
            raise ValueError("push force and torque must have 3 components each")
        if duration <= 0:
            raise ValueError(f"push duration must be > 0 s, got {duration}")
        push = Push(link, force, torque, start, start + duration)
        self.pushes.append(push)
        return push

    def active_pushes(self, t: float | None = None) -> list[Push]:
        """The pushes acting during the step from time t (s; default: the next step), whose
        window holds it (start <= t < stop)."""
        t = self.time if t is None else t
        return [p for p in self.pushes if p.start <= t < p.stop]

    def _apply_pushes(self, t: float) -> None:
        # Bullet clears external forces after every step, so they are re-applied each step.
        for push in self.active_pushes(t):
            index = self._link(push.link)
            origin, _ = self.link_pose(push.link)
            self._p.applyExternalForce(self.robot, index, push.force.tolist(), origin.tolist(),
                                       self._p.WORLD_FRAME)
            self._p.applyExternalTorque(self.robot, index, push.torque.tolist(), self._p.WORLD_FRAME)

    def camera_image(self, width: int, height: int, view: list, projection: list) -> np.ndarray:
        """(height, width, 3) uint8 RGB of the scene through a camera (PyBullet's view and
        projection matrices, column-major lists of 16), by the software TinyRenderer: no
        display or GPU needed."""
        self._sync_glass()
        _, _, rgba, _, _ = self._p.getCameraImage(width, height, view, projection,
                                                  renderer=self._p.ER_TINY_RENDERER)
        return np.asarray(rgba, np.uint8).reshape(height, width, 4)[:, :, :3]

    # -- obstacles and the give-water scene ---------------------------------------------
    def add_obstacle(self, name: str, centre, radius: float, *, collides: bool = False,
                     rgba=(0.9, 0.2, 0.1, 0.4)) -> Sphere:
        """Add a sphere obstacle: a static body the robot collides with if `collides`, else
        visual only (the paper's are virtual safety zones)."""
        if name in self.obstacles:
            raise ValueError(f"obstacle {name!r} exists already")
        if not radius > 0:
            raise ValueError(f"obstacle {name!r}: radius must be > 0 m, got {radius}")
        centre = np.asarray(centre, float)
        visual = self._p.createVisualShape(self._p.GEOM_SPHERE, radius=radius, rgbaColor=rgba)
        shape = self._p.createCollisionShape(self._p.GEOM_SPHERE, radius=radius) if collides else -1
        body = self._p.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape,
                                       baseVisualShapeIndex=visual, basePosition=centre.tolist())
        self.obstacles[name] = Sphere(centre, float(radius), collides, body)
        return self.obstacles[name]

    def move_obstacle(self, name: str, centre) -> None:
        sphere = self._obstacle(name)
        sphere.centre = np.asarray(centre, float)
        self._p.resetBasePositionAndOrientation(sphere.body, sphere.centre.tolist(), [0, 0, 0, 1])

    def remove_obstacle(self, name: str) -> None:
        self._p.removeBody(self._obstacle(name).body)
        del self.obstacles[name]

    def obstacle_distances(self) -> dict[str, float]:
        """Per obstacle: distance (m) from the TCP to its centre; subtract the radius for clearance."""
        tcp, _ = self.tcp_pose()
        return {name: float(np.linalg.norm(tcp - s.centre)) for name, s in self.obstacles.items()}

    def add_head(self, mouth, radius: float = 0.09) -> np.ndarray:
        """A person's head (sphere and neck, visual only) whose mouth is at `mouth` (3,) m.

        The head sits behind the mouth, away from the robot's base. Returns the head centre.
        """
        skin = (0.93, 0.76, 0.62, 1.0)
        head = self._p.createVisualShape(self._p.GEOM_SPHERE, radius=radius, rgbaColor=skin)
        neck = self._p.createVisualShape(self._p.GEOM_CYLINDER, radius=0.4 * radius,
                                         length=2 * radius, rgbaColor=skin)
        self._head = (radius, self._p.createMultiBody(baseMass=0, baseVisualShapeIndex=head),
                      self._p.createMultiBody(baseMass=0, baseVisualShapeIndex=neck))
        return self.move_head(mouth)

    def move_head(self, mouth) -> np.ndarray:
        """Put the head (add_head's) with its mouth at `mouth` (3,) m; returns its centre."""
        radius, head, neck = self._head
        mouth = np.asarray(mouth, float)
        away = np.array([mouth[0], mouth[1], 0.0])
        away = away / np.linalg.norm(away) if np.linalg.norm(away) > 0 else np.array([1.0, 0, 0])
        centre = mouth + radius * away + np.array([0, 0, 0.3 * radius])
        self._p.resetBasePositionAndOrientation(head, centre.tolist(), [0, 0, 0, 1])
        self._p.resetBasePositionAndOrientation(neck, (centre - [0, 0, 1.5 * radius]).tolist(),
                                                [0, 0, 0, 1])
        return centre

    def attach_glass(self, radius: float, height: float, offset: float, axis=(0, 0, 1)) -> None:
        """Show a glass of water held at the TCP (visual only, no mass): `radius` by `height`
        m, its centre `offset` m along the tool's z axis, its axis `axis` in the tool frame
        (vic.model.geometry.glass)."""
        visual = self._p.createVisualShape(self._p.GEOM_CYLINDER, radius=radius, length=height,
                                           rgbaColor=(0.6, 0.8, 1.0, 0.5))
        body = self._p.createMultiBody(baseMass=0, baseVisualShapeIndex=visual)
        self._glass = (body, [0.0, 0.0, float(offset)], self._turn_onto(axis))
        self._sync_glass()

    def _turn_onto(self, axis) -> list:
        """The quaternion (x, y, z, w) of the shortest turn taking z onto unit vector `axis`."""
        a = np.asarray(axis, float)
        v = np.cross([0.0, 0.0, 1.0], a)
        s = float(np.linalg.norm(v))
        about = (v / s).tolist() if s > 1e-12 else [1.0, 0.0, 0.0]
        return list(self._p.getQuaternionFromAxisAngle(about, math.atan2(s, a[2])))

    def _sync_glass(self) -> None:
        """The glass (visual only: nothing touches it) put at the TCP."""
        if self._glass is None:
            return
        body, offset, turn = self._glass
        state = self._p.getLinkState(self.robot, self._tool, computeForwardKinematics=True)
        pos, orn = self._p.multiplyTransforms(state[4], state[5], offset, turn)
        self._p.resetBasePositionAndOrientation(body, pos, orn)

    # -- helpers -------------------------------------------------------------------------
    def _link(self, link: str) -> int:
        if link not in self.link_index:
            raise ValueError(f"unknown link {link!r}; links: {', '.join(self.link_index)}")
        return self.link_index[link]

    def _obstacle(self, name: str) -> Sphere:
        if name not in self.obstacles:
            raise ValueError(f"unknown obstacle {name!r}")
        return self.obstacles[name]

    def close(self) -> None:
        if self._p is not None:
            self._p.disconnect()
            self._p = None
        if self._folder is not None:
            self._folder.cleanup()
            self._folder = None

    def __enter__(self) -> "ArmPlant":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
