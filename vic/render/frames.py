"""Frames of a logged run: the WAM at the logged joint state (the log's own URDF, in a
headless PyBullet world drawn by its software renderer), the obstacles where and when they
were active and the person's head, with the reference path, the TCP's trail, the stiffness
ellipsoid at the TCP and a caption drawn over it."""

from __future__ import annotations

import dataclasses
import json
import tempfile
import tomllib
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont
from scipy.spatial import ConvexHull

from vic.controller.contract import MODES
from vic.logs import topics as T
from vic.logs.ellipsoid import principal_axes
from vic.logs.reader import Run
from vic.model.robots import SHIPPED, WAM, Robot
from vic.plant.arm import ArmPlant
from vic.render.camera import Camera
from vic.scenario import Checker, ScenarioError, held_glass

AWAY = (0.0, 0.0, -50.0)  # m: where an inactive obstacle waits, out of every view
PATH_COLOUR = (90, 90, 90, 255)
TRAIL_COLOUR = (20, 90, 220, 255)
ELLIPSOID_COLOUR = (40, 120, 255, 90)
AXIS_COLOURS = ((220, 40, 40, 255), (40, 170, 40, 255), (40, 40, 220, 255))  # by eigenvalue


def _scene(run: Run) -> dict:
    """The logged scenario's [scene] table (empty if it cannot be read)."""
    try:
        scene = tomllib.loads(run.metadata.get("scenario", "")).get("scene", {})
    except tomllib.TOMLDecodeError:
        return {}
    return scene if isinstance(scene, dict) else {}


def _glass(run: Run, scene: dict) -> tuple | None:
    """The held glass as the run had it (vic.scenario.held_glass), or None (none, or a
    scene this vic cannot read)."""
    try:
        return held_glass(Checker(run.path, run.metadata.get("scenario", "")), scene)
    except ScenarioError:
        return None


def _logged_robot(run: Run) -> dict:
    """The log's `robot` metadata (empty in logs from before the robot was logged)."""
    try:
        logged = json.loads(run.metadata.get("robot", "{}"))
    except json.JSONDecodeError:
        return {}
    return logged if isinstance(logged, dict) else {}


def _robot(run: Run, urdf: Path) -> Robot:
    """The logged robot, its URDF the log's own copy at `urdf` (logs from before the robot
    was logged are the WAM's)."""
    logged = _logged_robot(run)
    shipped = SHIPPED.get(logged.get("name", "wam"), WAM)
    return dataclasses.replace(shipped, urdf=urdf,
                               base_link=logged.get("base_link", shipped.base_link),
                               tool_link=logged.get("tool_link", shipped.tool_link))


class Renderer:
    """Draws frames of `run` through `camera`. Use as a context manager (it owns a PyBullet
    client)."""

    def __init__(self, run: Run, camera: Camera):
        if not run.urdf or len(run.q) == 0:
            raise ValueError(f"{run.path}: the log has no robot description or joint states")
        self._folder = tempfile.TemporaryDirectory(prefix="vic-render-")
        urdf = Path(self._folder.name) / "robot.urdf"
        urdf.write_text(run.urdf)
        robot = _robot(run, urdf)
        self.run, self.camera = run, camera.framed(robot.reach / WAM.reach)
        self._ellipsoid_scale = _logged_robot(run).get("ellipsoid_scale", T.ELLIPSOID_SCALE)
        self.plant = ArmPlant(robot=robot, q0=run.q[0])
        scene = _scene(run)
        if scene.get("mouth") is not None:
            self.plant.add_head(scene["mouth"])
        glass = _glass(run, scene)
        if glass is not None:
            self.plant.attach_glass(*glass)
        names = {name: radius for _, entities in run.obstacles
                 for name, (_, radius) in entities.items()}
        for name, radius in names.items():
            self.plant.add_obstacle(name, AWAY, radius)
        self._obstacle_times = np.array([t for t, _ in run.obstacles])
        self._font = ImageFont.load_default(size=max(12, camera.height // 30))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        self.plant.close()
        self._folder.cleanup()

    def step_at(self, t: float) -> int:
        """The logged step shown at time t (s): the last one at or before it."""
        return _at_or_before(self.run.t, t)

    def _place_obstacles(self, t: float) -> None:
        if not len(self._obstacle_times):
            return
        entities = self.run.obstacles[_at_or_before(self._obstacle_times, t)][1]
        for name in self.plant.obstacles:
            centre = entities[name][0] if name in entities else AWAY
            self.plant.move_obstacle(name, centre)

    def frame(self, t: float, trail_from: float = 0.0) -> Image.Image:
        """The frame at time t (s), the TCP's trail drawn from `trail_from` on."""
        run, cam, k = self.run, self.camera, self.step_at(t)
        self.plant.set_state(run.q[k])
        self._place_obstacles(t)
        image = Image.fromarray(self.plant.camera_image(cam.width, cam.height, cam.view,
                                                        cam.projection)).convert("RGBA")
        layer = Image.new("RGBA", image.size)
        draw = ImageDraw.Draw(layer)
        line = max(1, cam.height // 270)
        draw.line([tuple(p) for p in cam.project(run.ref_pos)], fill=PATH_COLOUR, width=line)
        first = self.step_at(trail_from)
        if k > first:
            draw.line([tuple(p) for p in cam.project(run.ee_pos[first:k + 1])],
                      fill=TRAIL_COLOUR, width=2 * line)
        self._ellipsoid(draw, k, line)
        image = Image.alpha_composite(image, layer)
        self._caption(ImageDraw.Draw(image), k)
        return image.convert("RGB")

    def _ellipsoid(self, draw: ImageDraw.ImageDraw, k: int, line: int) -> None:
        """K_P's position block at the TCP: the outline of the projected ellipsoid (the log's
        /stiffness/ellipsoid, vic.logs.ellipsoid, from the /stiffness sample at or before the
        step) and its axes."""
        stiffness = self.run.stiffness
        if "position" not in stiffness or not len(stiffness["time"]):
            return
        j = _at_or_before(stiffness["time"], self.run.t[k])
        axes, sizes = principal_axes(np.asarray(stiffness["position"][j]).reshape(1, 3, 3),
                                     self._ellipsoid_scale)
        semi = axes[0] * np.maximum(sizes[0], 0) / 2  # columns: the semi-axes
        centre = self.run.ee_pos[k]
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
        sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1)
        pixels = self.camera.project(centre + sphere.reshape(-1, 3) @ semi.T)
        draw.polygon([tuple(p) for p in pixels[ConvexHull(pixels).vertices]],
                     fill=ELLIPSOID_COLOUR)
        for axis, colour in zip(semi.T, AXIS_COLOURS):
            ends = self.camera.project(np.array([centre - axis, centre + axis]))
            draw.line([tuple(p) for p in ends], fill=colour, width=line)

    def _caption(self, draw: ImageDraw.ImageDraw, k: int) -> None:
        controller = self.run.controller
        mode = int(controller["mode"][k]) if "mode" in controller else None
        phase = float(controller["phase"][k]) if "phase" in controller else float("nan")
        text = (f"t = {self.run.t[k]:5.2f} s   phase {phase:5.2f} s   "
                + (f"mode {mode}: {MODES[mode]}" if mode is not None else ""))
        draw.text((8, 6), text, fill=(0, 0, 0), font=self._font)


def _at_or_before(times: np.ndarray, t: float) -> int:
    """Index of the last of the increasing `times` (s) at or before t (the first if none)."""
    return int(np.clip(np.searchsorted(times, t + 1e-9, side="right") - 1, 0, len(times) - 1))
