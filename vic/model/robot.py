"""The robot vic controls today, the Barrett WAM (vic.model.robots.WAM), as the names and
poses the symbolic model and the simulated plant share. Base frame = world frame, z up;
angles in rad."""

from vic.model.robots import WAM

URDF_PATH = WAM.urdf
BASE_LINK = WAM.base_link
TOOL_LINK = WAM.tool_link
JOINT_NAMES = tuple(f"wam_j{i}" for i in range(1, 8))
GRAVITY = (0.0, 0.0, -9.81)  # m/s^2
HOME = WAM.home
READY = WAM.ready
