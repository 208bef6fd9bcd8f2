"""A pinhole camera looking at the workspace: PyBullet's view and projection matrices, and
the projection of base-frame points to pixels with the same matrices."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from vic.errors import InputError
from vic.plant.arm import pybullet_module

TARGET = (0.3, 0.0, 0.42)  # m, base frame: between the WAM and the person's mouth
PRESETS = {  # name: (azimuth, elevation) deg, distance m, for the WAM (Camera.framed)
    "oblique": (40.0, -20.0, 1.15),  # the default
    "front": (90.0, -10.0, 1.3),  # from +x, facing the robot: the sideways detours
    "side": (0.0, -5.0, 1.3),  # from -y: the approach and the way back in profile
    "top": (0.0, -89.0, 1.4),
}
FOV = 45.0  # deg, vertical
NEAR, FAR = 0.05, 10.0  # m


class RenderError(InputError):
    """A render asked for what the log or the options cannot give (a camera, a span, a
    file type)."""


@dataclass(frozen=True)
class Camera:
    azimuth: float  # deg (PyBullet's yaw)
    elevation: float  # deg (pitch; negative looks down)
    distance: float  # m from the target
    width: int  # px
    height: int  # px
    target: tuple = TARGET
    preset: bool = False  # a preset: framed on the robot's reach (framed())

    def framed(self, scale: float) -> Camera:
        """A preset's view of a robot `scale` times the WAM's reach: its target and distance
        scaled (the angles kept); any other camera as it is."""
        if not self.preset:
            return self
        return dataclasses.replace(self, distance=scale * self.distance,
                                   target=tuple(scale * x for x in self.target))

    @property
    def view(self) -> list:
        return pybullet_module().computeViewMatrixFromYawPitchRoll(
            list(self.target), self.distance, self.azimuth, self.elevation, 0.0, 2)

    @property
    def projection(self) -> list:
        return pybullet_module().computeProjectionMatrixFOV(FOV, self.width / self.height, NEAR, FAR)

    def project(self, points: np.ndarray) -> np.ndarray:
        """(n, 2) pixel coordinates (x right, y down; pixel centres at .5) of base-frame
        points (n, 3) m, as the renderer draws them."""
        points = np.atleast_2d(points)
        view = np.array(self.view).reshape(4, 4).T  # PyBullet's lists are column-major
        projection = np.array(self.projection).reshape(4, 4).T
        clip = (projection @ view @ np.hstack([points, np.ones((len(points), 1))]).T).T
        ndc = clip[:, :2] / clip[:, 3:4]
        return np.column_stack([(ndc[:, 0] + 1) / 2 * self.width,
                                (1 - ndc[:, 1]) / 2 * self.height])


def camera(text: str, width: int, height: int) -> Camera:
    """A preset's name (front, side, top, oblique) or 'az,el,dist' (deg, deg, m)."""
    if text in PRESETS:
        return Camera(*PRESETS[text], width, height, preset=True)
    try:
        azimuth, elevation, distance = (float(x) for x in text.split(","))
    except ValueError:
        raise RenderError(f"camera {text!r}: expected one of {', '.join(PRESETS)} or "
                          "AZIMUTH,ELEVATION,DISTANCE (deg, deg, m)") from None
    if not distance > 0:
        raise RenderError(f"camera {text!r}: the distance must be > 0 m")
    return Camera(azimuth, elevation, distance, width, height)
