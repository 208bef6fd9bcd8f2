"""The robot description shared by the symbolic model and the simulated plant: the WAM's
URDF (plant/wam7.urdf, package data of vic.plant) and the names and poses vic uses with it.
Base frame = world frame, z up; angles in rad."""

from vic import resources

URDF_PATH = resources.urdf()
BASE_LINK = "wam_base"
TOOL_LINK = "wam_tool"
JOINT_NAMES = tuple(f"wam_j{i}" for i in range(1, 8))
GRAVITY = (0.0, 0.0, -9.81)  # m/s^2

# Barrett's "Standard" home pose (0, -1.9, 0, 3.14, 0, 0, 0) with J4 clamped to the
# manual's 3.1 rad limit. It is wrist-singular (theta_6 = 0).
HOME = (0.0, -1.9, 0.0, 3.1, 0.0, 0.0, 0.0)

# A posture near the start of the give-water task (tool forward, elbow bent, wrist clear of
# its singularity): the seed from which a run's start configuration is solved by IK.
READY = (0.0, 0.4, 0.0, 2.2, 0.0, -1.0, 0.0)
