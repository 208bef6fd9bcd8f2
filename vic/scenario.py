"""Scenario files: TOML, checked against a schema (docs/scenarios.md).

Every problem is a ScenarioError naming the file, the key path and, where it can be found,
the line. Paths in a scenario are relative to the scenario file.
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomli_w

from vic import numbers, resources
from vic.controller import contract
from vic.errors import InputError
from vic.keys import assign
from vic.model.robots import SHIPPED, WAM, Robot, with_tool_offset
from vic.model.urdf import UrdfError


def fmu_parameters(robot: Robot = WAM) -> dict:
    """FMU parameters a scenario may set in [controller] (mode and the schedule have keys of
    their own), for `robot`'s FMU (their counts; the starts of the gains are the WAM's)."""
    return {v.name: v for v in contract.by_name(len(robot.joint_names)).values()
            if v.causality == "parameter"
            and v.name not in ("mode", "schedule")}


class ScenarioError(InputError):
    """A scenario that cannot be run."""


@dataclass(frozen=True)
class Obstacle:
    name: str
    radius: float  # m
    waypoints: np.ndarray  # (K, 4): t, x, y, z; position interpolated linearly, held outside
    appear: float  # s
    disappear: float  # s
    solid: bool = True  # a body the arm collides with in the plant; False: a ghost sphere

    def centre(self, t: float) -> np.ndarray:
        w = self.waypoints
        return np.array([np.interp(t, w[:, 0], w[:, i]) for i in (1, 2, 3)])

    def active(self, t: float) -> bool:
        return self.appear <= t < self.disappear


@dataclass(frozen=True)
class Push:
    link: str
    force: np.ndarray
    torque: np.ndarray
    start: float
    duration: float


@dataclass(frozen=True)
class Pause:
    start: float
    duration: float


@dataclass(frozen=True)
class Scenario:
    path: Path
    text: str
    name: str
    description: str
    duration: float  # s
    step: float  # s
    seed: int
    output: Path
    start: np.ndarray | None  # (7,) rad, or None: solve IK to the reference's first pose
    joint_damping: float
    mode: int
    schedule: Path | None
    demonstrations: Path | None
    period: float
    parameters: dict = field(default_factory=dict)  # FMU parameter name -> value
    condition: bool = False  # fit the demonstrations conditioned on [scene] mouth
    split_units: bool = True  # the fit's Omega spanned per unit (FitOptions.split_units)
    obstacles: tuple[Obstacle, ...] = ()
    pushes: tuple[Push, ...] = ()
    pauses: tuple[Pause, ...] = ()
    mouth: np.ndarray | None = None  # head model at this mouth position (at the start)
    # (K, 4) t, x, y, z: the mouth moving during the run (linear, held outside), or None
    mouth_waypoints: np.ndarray | None = None
    glass: tuple | None = None  # a held glass: radius, height, centre along tool z (m), axis
    robot: Robot = WAM
    overrides: tuple[str, ...] = ()  # the "KEY=VALUE" it was loaded with (vic-run run --set)
    plant: str = "pybullet"  # [plant] kind, one of PLANTS
    coupling: str = "gauss-seidel"  # [plant] coupling, one of COUPLINGS

    def papers_law(self) -> Scenario:
        """This scenario as the paper runs it: Eq. (21) repels the TCP alone (avoid_arm off),
        the self-motion has only the plain joint damping (self_motion_decay 0), the
        obstacles are virtual safety zones the arm passes through (not solid), the
        reference is the demonstrations' mean (not conditioned on the mouth) and Omega is as
        learnt (its directions mixing metres and radians: not split_units)."""
        ghosts = tuple(dataclasses.replace(ob, solid=False) for ob in self.obstacles)
        off = {"avoid_arm": False, "self_motion_decay": 0.0}
        return dataclasses.replace(self, parameters={**self.parameters, **off}, obstacles=ghosts,
                                   condition=False, split_units=False)

    @property
    def conditioned_mouth(self) -> np.ndarray | None:
        """The mouth the reference is conditioned on ([controller] condition), or None."""
        return self.mouth if self.condition else None

    @property
    def inputs(self) -> tuple[Path, ...]:
        """The files (and folders of files) a run of it reads: no output may be one."""
        return tuple(p for p in (self.path, self.schedule, self.demonstrations,
                                 None if self.robot in SHIPPED.values() else self.robot.urdf)
                     if p)


class Checker:
    """Reads typed values out of parsed TOML, reporting key paths and lines as `error`s."""

    error = ScenarioError

    def __init__(self, path: Path, text: str):
        self.path, self.lines = path, text.splitlines()

    def line_of(self, keys: tuple) -> int | None:
        """Best-effort line of a key path like ('obstacles', 1, 'radius'), or of a table: the
        deepest table header ([a], [a.b], [[a]]) on the path, then the next key inside it."""
        parts = [k for k in keys if isinstance(k, str)]
        index = next((k for k in keys if isinstance(k, int)), None)
        for n in range(len(parts), 0, -1):
            name = re.escape(".".join(parts[:n]))
            header = re.compile(rf"^\s*\[\[?\s*{name}\s*\]\]?\s*(#.*)?$")
            starts = [k for k, line in enumerate(self.lines) if header.match(line)]
            if not starts:
                continue
            start = starts[index if index is not None and index < len(starts) else 0]
            if n == len(parts):
                return start + 1
            key = re.compile(rf"^\s*{re.escape(parts[n])}\s*=")
            for k in range(start + 1, len(self.lines)):
                if self.lines[k].lstrip().startswith("["):
                    break
                if key.match(self.lines[k]):
                    return k + 1
            return start + 1
        if parts:  # a key of the top level
            key = re.compile(rf"^\s*{re.escape(parts[0])}\s*=")
            return next((k + 1 for k, line in enumerate(self.lines) if key.match(line)), None)
        return None

    def fail(self, keys: tuple, message: str):
        where = ".".join(f"[{k}]" if isinstance(k, int) else k for k in keys).replace(".[", "[")
        line = self.line_of(keys)
        at = f", line {line}" if line else ""
        raise self.error(f"{self.path}: {where or '(top level)'}{at}: {message}")

    def table(self, data, keys, allowed):
        if not isinstance(data, dict):
            self.fail(keys, "expected a table")
        unknown = sorted(set(data) - set(allowed))
        if unknown:
            self.fail(keys + (unknown[0],), f"unknown key (known: {', '.join(sorted(allowed))})")
        return data

    def number(self, data, keys, default=None, *, low=None, high=None, open_low=False):
        key = keys[-1]
        if key not in data:
            if default is None:
                self.fail(keys, "missing (a number is required)")
            return default
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(keys, f"expected a number, got {type(value).__name__} {value!r}")
        value = float(value)
        if not np.isfinite(value):
            self.fail(keys, f"must be finite, got {value}")
        allowed = numbers.Range(low, high, open_low=open_low)
        if allowed.why(value):
            self.fail(keys, f"must be {allowed.bounds()}, got {value:g}")
        return value

    def integer(self, data, keys, default, *, choices=None, allowed=None):
        value = data.get(keys[-1], default)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(keys, f"expected an integer, got {value!r}")
        if choices is not None and value not in choices:
            self.fail(keys, f"must be one of {', '.join(map(str, choices))}, got {value}")
        if allowed is not None and allowed.why(value):
            self.fail(keys, allowed.why(value))
        return value

    def waypoints(self, data, keys) -> np.ndarray:
        """(K, 4): a list of [t, x, y, z] (s, m), finite, the times increasing."""
        wp = data[keys[-1]]
        if (not isinstance(wp, list) or not wp or any(
                not isinstance(p, list) or len(p) != 4 or any(
                    isinstance(x, bool) or not isinstance(x, (int, float)) for x in p)
                for p in wp)):
            self.fail(keys, "expected a list of [t, x, y, z] lists")
        waypoints = np.array(wp, float)
        if not np.all(np.isfinite(waypoints)):
            self.fail(keys, "must be finite")
        if np.any(np.diff(waypoints[:, 0]) <= 0):
            self.fail(keys, "waypoint times must increase")
        return waypoints

    def boolean(self, data, keys, default):
        value = data.get(keys[-1], default)
        if not isinstance(value, bool):
            self.fail(keys, f"expected true or false, got {value!r}")
        return value

    def string(self, data, keys, default=None):
        value = data.get(keys[-1], default)
        if value is None:
            self.fail(keys, "missing (a string is required)")
        if not isinstance(value, str):
            self.fail(keys, f"expected a string, got {value!r}")
        return value

    def vector(self, data, keys, n, default=None):
        if keys[-1] not in data:
            if default is None:
                self.fail(keys, f"missing (a list of {n} numbers is required)")
            return np.array(default, float)
        value = data[keys[-1]]
        if (not isinstance(value, list) or len(value) != n
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            self.fail(keys, f"expected a list of {n} numbers, got {value!r}")
        out = np.array(value, float)
        if not np.all(np.isfinite(out)):
            self.fail(keys, "must be finite")
        return out

    def file(self, data, keys, must_exist=True):
        value = self.string(data, keys)
        resolved = (self.path.parent / value).resolve()
        if must_exist and not resolved.exists():
            self.fail(keys, f"{resolved} does not exist")
        return resolved


TOP = {"name", "description", "duration", "step", "seed", "output", "robot", "controller",
       "obstacles", "pushes", "pauses", "scene", "plant"}
PLANT = {"kind", "coupling"}
# the plants a run can use: PyBullet (contact, the head, rendering) or the plant FMU
# (vic.plant.export: the same arm's dynamics, no contact)
PLANTS = ("pybullet", "fmu")
# how the runner couples the controller and the plant each step (docs/scenarios.md): the
# controller's torque of the plant's present state (Gauss-Seidel), or, as fixed-step masters
# such as libcosim and ecos do, every unit stepping on the values exchanged after the last step
COUPLINGS = ("gauss-seidel", "jacobi", "jacobi-from-zero")  # docs/ssp.md
ROBOT = {"start", "joint_damping", "name", "urdf", "base_link", "tool_link", "ready",
         "packages", "tool_offset", "tool_rpy"}
CONTROLLER = {"mode", "schedule", "demonstrations", "period", "condition", "split_units"}  # and the FMU's
OBSTACLE = {"name", "radius", "position", "velocity", "waypoints", "appear", "disappear",
            "solid"}
PUSH = {"link", "force", "torque", "start", "duration"}
PAUSE = {"start", "duration"}
SCENE = {"mouth", "mouth_waypoints", "glass", "glass_radius", "glass_height", "glass_axis"}
GLASS_RADIUS = 0.035  # m, the held glass's default (the FMU's glass_radius 0 means none)


def find_file(name_or_path: str | Path, shipped: dict[str, Path], error: type, what: str) -> Path:
    """A file given by path, or by the name of a shipped one (`shipped`: name -> file); an
    `error` naming the `what`s shipped otherwise."""
    path = Path(name_or_path)
    if path.exists() or len(path.parts) > 1:
        return path
    name = path.stem if path.suffix == ".toml" else path.name
    if name in shipped:
        return shipped[name]
    raise error(f"{name_or_path}: no such file, and not a shipped {what} (shipped: "
                f"{', '.join(shipped)})")


def read_toml(path: Path, error: type) -> tuple[str, dict]:
    """The text of a TOML file and what it parses to; an `error` naming the file otherwise."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{path}: cannot read: {exc}") from None
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None


def find(name_or_path: str | Path) -> Path:
    """The file of a scenario given by path or by the name of a shipped one."""
    return find_file(name_or_path, resources.shipped_scenarios(), ScenarioError, "scenario")


def load(name_or_path: str | Path, overrides: Sequence[str] = ()) -> Scenario:
    """Read and check a scenario file, given by path or by the name of a shipped one, with
    `overrides` ("KEY=VALUE": a key path as sweeps name them, a TOML value) set in it."""
    path = find(name_or_path)
    text, data = read_toml(path, ScenarioError)
    if not overrides:
        return parse(text, data, path)
    for override in overrides:
        key, value = _override(override)
        why = assign(data, key, value)
        if why:
            raise ScenarioError(f"--set {override}: {key}: {why}")
    text = "".join(f"# --set {o}\n" for o in overrides) + tomli_w.dumps(data)
    try:
        scenario = parse(text, data, path)
    except ScenarioError as exc:
        # (the line numbers would be those of the file rewritten with the overrides)
        raise ScenarioError(f"--set {' '.join(overrides)}: "
                            f"{re.sub(r', line [0-9]+:', ':', str(exc), count=1)}") from None
    return dataclasses.replace(scenario, overrides=tuple(overrides))


def _override(text: str) -> tuple[str, object]:
    """'controller.k_avoid=300' -> ('controller.k_avoid', 300), the value read as TOML."""
    key, equals, value = text.partition("=")
    if not equals or not key.strip():
        raise ScenarioError(f"--set {text}: expected KEY=VALUE, e.g. controller.k_avoid=300")
    try:
        return key.strip(), tomllib.loads(f"value = {value.strip()}")["value"]
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"--set {text}: {key.strip()}: the value is not TOML ({exc}); "
                            "strings need quotes: KEY='\"text\"'") from None


def parse(text: str, data: dict, path: Path) -> Scenario:
    """Check a scenario given as TOML text and what it parses to; `path` names it in errors,
    and relative paths in it are relative to its folder."""
    c = Checker(path, text)
    c.table(data, (), TOP)
    arm = c.table(data.get("robot", {}), ("robot",), ROBOT)
    robot = _robot(c, arm)
    parameters_allowed = fmu_parameters(robot)
    chain = robot.chain
    start = None
    if "start" in arm:
        if arm["start"] != "reference":
            start = _configuration(c, arm, ("robot", "start"), robot)

    ctrl = c.table(data.get("controller", {}), ("controller",),
                   CONTROLLER | set(parameters_allowed))
    mode = c.integer(ctrl, ("controller", "mode"), 1, choices=tuple(range(len(contract.MODES))))
    if "schedule" in ctrl and "demonstrations" in ctrl or (
            mode and "schedule" not in ctrl and "demonstrations" not in ctrl):
        c.fail(("controller",), "give exactly one of 'schedule' (a file) or 'demonstrations' "
               "(a folder to fit); mode = 0 (gravity compensation) needs neither")
    parameters = {}
    for key in sorted(set(ctrl) & set(parameters_allowed)):
        var = parameters_allowed[key]
        keys = ("controller", key)
        if var.type == "Boolean":
            parameters[key] = c.boolean(ctrl, keys, False)
        elif var.type == "Int32":
            parameters[key] = c.integer(ctrl, keys, 0, choices=tuple(range(var.min, var.max + 1)))
        elif var.count > 1:
            parameters[key] = c.vector(ctrl, keys, var.count)
            if np.any(parameters[key] <= 0):
                c.fail(keys, "must be > 0")
        else:  # > 0, or at least the variable's own minimum where it has one
            parameters[key] = c.number(ctrl, keys, low=0.0 if var.min is None else var.min,
                                       open_low=var.min is None)
    for lo, hi in (("k_pos_min", "k_pos_max"), ("k_ori_min", "k_ori_max")):
        if lo in parameters and hi in parameters and parameters[lo] > parameters[hi]:
            c.fail(("controller", lo), f"must not exceed {hi}")
    tank = {name: parameters.get(name, parameters_allowed[name].start)
            for name in ("tank_initial", "tank_min", "tank_max", "tank_valve")}
    if tank["tank_min"] + 2 * tank["tank_valve"] > tank["tank_max"]:
        c.fail(("controller", "tank_max"), f"must be at least tank_min + 2 tank_valve "
               f"({tank['tank_min']} + 2 x {tank['tank_valve']} J)")
    if tank["tank_initial"] < tank["tank_min"]:
        c.fail(("controller", "tank_initial"), f"must be at least tank_min ({tank['tank_min']} J)")

    duration = c.number(data, ("duration",), low=0.0, open_low=True)
    step = c.number(data, ("step",), 0.001, low=0.0, high=0.1, open_low=True)
    if not 1 <= numbers.steps(duration, step) <= numbers.MAX_STEPS:
        c.fail(("duration",), f"{duration:g} s at step = {step:g} s is "
               f"{duration / step:.3g} steps; a run has 1 to {numbers.MAX_STEPS} steps")
    obstacles_data = data.get("obstacles", [])
    if not isinstance(obstacles_data, list):
        c.fail(("obstacles",), "expected an array of tables ([[obstacles]])")
    if len(obstacles_data) > contract.N_OBSTACLES:
        c.fail(("obstacles",), f"{len(obstacles_data)} obstacles, the FMU takes at most "
               f"{contract.N_OBSTACLES}")
    obstacles, names = [], set()
    for k, ob in enumerate(obstacles_data):
        keys = ("obstacles", k)
        c.table(ob, keys, OBSTACLE)
        name = c.string(ob, keys + ("name",), f"obstacle{k + 1}")
        if name in names:
            c.fail(keys + ("name",), f"duplicate obstacle name {name!r}")
        names.add(name)
        radius = c.number(ob, keys + ("radius",), low=0.0, open_low=True)
        if "waypoints" in ob:
            if "position" in ob or "velocity" in ob:
                c.fail(keys + ("waypoints",), "give either waypoints or position (and velocity)")
            waypoints = c.waypoints(ob, keys + ("waypoints",))
        else:
            position = c.vector(ob, keys + ("position",), 3)
            velocity = c.vector(ob, keys + ("velocity",), 3, (0.0, 0.0, 0.0))
            waypoints = np.array([[0.0, *position], [duration, *(position + velocity * duration)]])
        appear = c.number(ob, keys + ("appear",), 0.0, low=0.0)
        disappear = c.number(ob, keys + ("disappear",), np.inf, low=0.0) \
            if "disappear" in ob else np.inf
        if disappear <= appear:
            c.fail(keys + ("disappear",), f"must be later than appear ({appear:g} s)")
        obstacles.append(Obstacle(name, radius, waypoints, appear, disappear,
                                  c.boolean(ob, keys + ("solid",), True)))

    links = {j.child for j in chain.joints}
    pushes = []
    for k, p in enumerate(_array(c, data, "pushes")):
        keys = ("pushes", k)
        c.table(p, keys, PUSH)
        link = c.string(p, keys + ("link",), robot.tool_link)
        if link not in links:
            c.fail(keys + ("link",), f"unknown link {link!r} (links: {', '.join(sorted(links))})")
        pushes.append(Push(link, c.vector(p, keys + ("force",), 3, (0.0, 0.0, 0.0)),
                           c.vector(p, keys + ("torque",), 3, (0.0, 0.0, 0.0)),
                           c.number(p, keys + ("start",), low=0.0),
                           c.number(p, keys + ("duration",), low=0.0, open_low=True)))
    pauses = []
    for k, p in enumerate(_array(c, data, "pauses")):
        keys = ("pauses", k)
        c.table(p, keys, PAUSE)
        pauses.append(Pause(c.number(p, keys + ("start",), low=0.0),
                            c.number(p, keys + ("duration",), low=0.0, open_low=True)))

    scene = c.table(data.get("scene", {}), ("scene",), SCENE)
    plant = _plant_kind(c, data, robot, obstacles, pushes)
    coupling = c.string(data.get("plant", {}), ("plant", "coupling"), COUPLINGS[0])
    if coupling not in COUPLINGS:
        c.fail(("plant", "coupling"), f"expected one of {', '.join(map(repr, COUPLINGS))}, "
               f"got {coupling!r}")
    name = c.string(data, ("name",), path.stem)
    # the default log goes under the current directory; a given one is beside the scenario
    output = (path.parent / c.string(data, ("output",))).resolve() if "output" in data \
        else Path.cwd() / "runs" / f"{name}.mcap"
    return Scenario(
        path=path, text=text, name=name, description=c.string(data, ("description",), ""),
        duration=duration, step=step, seed=c.integer(data, ("seed",), 0, allowed=numbers.SEED),
        output=output,
        start=start, joint_damping=c.number(arm, ("robot", "joint_damping"),
                                            robot.joint_damping, low=0.0),
        mode=mode,
        schedule=c.file(ctrl, ("controller", "schedule")) if "schedule" in ctrl else None,
        demonstrations=(c.file(ctrl, ("controller", "demonstrations"))
                        if "demonstrations" in ctrl else None),
        period=c.number(ctrl, ("controller", "period"), 0.1, low=numbers.PERIOD.low,
                        high=numbers.PERIOD.high),
        condition=c.boolean(ctrl, ("controller", "condition"), False),
        split_units=c.boolean(ctrl, ("controller", "split_units"), True),
        parameters=parameters, obstacles=tuple(obstacles), pushes=tuple(pushes),
        pauses=tuple(pauses),
        mouth=c.vector(scene, ("scene", "mouth"), 3) if "mouth" in scene else None,
        mouth_waypoints=_mouth_waypoints(c, scene),
        glass=held_glass(c, scene), robot=robot, plant=plant, coupling=coupling)


def _plant_kind(c: Checker, data: dict, robot: Robot, obstacles, pushes) -> str:
    """[plant] kind; the plant FMU refuses what it does not model: contact (a solid
    obstacle) and a push anywhere but at the TCP (its wrench input)."""
    table = c.table(data.get("plant", {}), ("plant",), PLANT)
    kind = c.string(table, ("plant", "kind"), PLANTS[0])
    if kind not in PLANTS:
        c.fail(("plant", "kind"), f"expected one of {', '.join(map(repr, PLANTS))}, got {kind!r}")
    if kind != "fmu":
        return kind
    for k, ob in enumerate(obstacles):
        if ob.solid:
            c.fail(("obstacles", k, "solid"), "the plant FMU models no contact, so a solid "
                   f"obstacle needs the PyBullet plant; make it a ghost sphere (solid = false, "
                   f"or --set obstacles[{k}].solid=false)")
    for k, push in enumerate(pushes):
        if push.link != robot.tool_link:
            c.fail(("pushes", k, "link"), f"the plant FMU is pushed at the TCP only "
                   f"({robot.tool_link!r}), not at {push.link!r}")
    return kind


def _mouth_waypoints(c: Checker, scene: dict) -> np.ndarray | None:
    """[scene] mouth_waypoints: the head moving; [scene] mouth is where it is until the first."""
    if "mouth_waypoints" not in scene:
        return None
    if "mouth" not in scene:
        c.fail(("scene", "mouth_waypoints"), "needs [scene] mouth, the mouth at the start")
    return c.waypoints(scene, ("scene", "mouth_waypoints"))


def held_glass(c: Checker, scene: dict) -> tuple | None:
    """[scene] glass (a held glass at the TCP, measured in the arm's clearance), its size and
    its axis in the tool frame (default z)."""
    size = [k for k in ("glass_radius", "glass_height", "glass_axis") if k in scene]
    if not c.boolean(scene, ("scene", "glass"), False):
        if size:
            c.fail(("scene", size[0]), "only with glass = true")
        return None
    fmu = contract.by_name()  # its height and where it is held: the FMU's defaults
    radius = c.number(scene, ("scene", "glass_radius"), GLASS_RADIUS, low=0.0, open_low=True)
    height = c.number(scene, ("scene", "glass_height"), fmu["glass_height"].start, low=0.0,
                      open_low=True)
    axis = (0.0, 0.0, 1.0)
    if "glass_axis" in scene:
        axis = c.vector(scene, ("scene", "glass_axis"), 3)
        if not 0.999 < np.linalg.norm(axis) < 1.001:
            c.fail(("scene", "glass_axis"), "a unit vector (its length 1)")
    return (radius, height, fmu["glass_offset"].start, tuple(float(a) for a in axis))


def _robot(c: Checker, arm: dict) -> Robot:
    """[robot] name (a shipped robot, default the WAM), or urdf, base_link, tool_link and
    ready (a user's arm; the file relative to the scenario)."""
    own = [k for k in ("urdf", "base_link", "tool_link", "ready") if k in arm]
    if "name" in arm and own:
        c.fail(("robot", own[0]), "give either name (a shipped robot) or urdf, base_link, "
               "tool_link and ready (your own)")
    if own:
        missing = [k for k in ("urdf", "base_link", "tool_link", "ready") if k not in arm]
        if missing:
            c.fail(("robot", missing[0]), "missing (your own robot needs urdf, base_link, "
                   "tool_link and ready)")
        urdf = c.file(arm, ("robot", "urdf"))
        packages = arm.get("packages", [])
        if not isinstance(packages, list) or any(not isinstance(p, str) for p in packages):
            c.fail(("robot", "packages"), "expected a list of folders")
        robot = Robot(name=urdf.stem, title=f"arm of {urdf.name}", urdf=urdf,
                      base_link=c.string(arm, ("robot", "base_link")),
                      tool_link=c.string(arm, ("robot", "tool_link")), ready=(), home=(),
                      joint_damping=0.0, source=f"{urdf}",
                      packages=tuple((c.path.parent / p).resolve() for p in packages))
    elif "packages" in arm:
        c.fail(("robot", "packages"), "only with your own urdf")
    else:
        name = c.string(arm, ("robot", "name"), "wam")
        if name not in SHIPPED:
            c.fail(("robot", "name"), f"unknown robot {name!r} (shipped: {', '.join(SHIPPED)})")
        robot = SHIPPED[name]
    try:
        robot.chain  # noqa: B018 - reading it checks the chain (joints, inertias, links)
        robot.description  # noqa: B018 - resolving it finds every mesh, before any work
    except UrdfError as exc:
        c.fail(("robot", "urdf" if own else "name"), str(exc))
    if own:
        ready = tuple(_configuration(c, arm, ("robot", "ready"), robot))
        robot = dataclasses.replace(robot, ready=ready, home=ready)
    if "tool_offset" in arm or "tool_rpy" in arm:
        zero = np.zeros(3)
        xyz = c.vector(arm, ("robot", "tool_offset"), 3) if "tool_offset" in arm else zero
        rpy = c.vector(arm, ("robot", "tool_rpy"), 3) if "tool_rpy" in arm else zero
        robot = with_tool_offset(robot, xyz, rpy)
    return robot


def _configuration(c: Checker, data: dict, keys: tuple, robot: Robot) -> np.ndarray:
    """Joint angles (N,) rad at key path `keys`, inside the robot's limits."""
    q = c.vector(data, keys, len(robot.joint_names))
    lower = np.array([j.lower for j in robot.chain.revolute])
    upper = np.array([j.upper for j in robot.chain.revolute])
    bad = np.flatnonzero((q < lower) | (q > upper))
    if bad.size:
        j = bad[0]
        c.fail(keys, f"joint {j + 1} = {q[j]:g} rad is outside its limits "
               f"[{lower[j]:g}, {upper[j]:g}]")
    return q


def _array(c: Checker, data: dict, key: str) -> list:
    value = data.get(key, [])
    if not isinstance(value, list) or any(not isinstance(v, dict) for v in value):
        c.fail((key,), f"expected an array of tables ([[{key}]])")
    return value
