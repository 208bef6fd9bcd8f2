"""The log's topics, their schemas and rates (docs/log.md), shared by writer and reader."""

from vic.controller import contract
from vic.cosim.row import layout

JOINT_STATES = "/joint_states"  # foxglove.JointStates, every control step
EE_POSE = "/ee/pose"  # foxglove.PoseInFrame, every control step
EE_REFERENCE = "/ee/reference"  # foxglove.PoseInFrame, every control step
CONTROLLER = "/controller"  # vic.Controller (protobuf; JSON before 2026-12-17), every step
STIFFNESS = "/stiffness"  # JSON, every STIFFNESS_EVERY steps
STIFFNESS_ELLIPSOID = "/stiffness/ellipsoid"  # foxglove.SceneUpdate, every ELLIPSOID_EVERY steps
TF = "/tf"  # foxglove.FrameTransforms, every TF_EVERY steps
OBSTACLES = "/obstacles"  # foxglove.SceneUpdate, every OBSTACLES_EVERY steps
PUSHES = "/pushes"  # JSON, when a push starts and when it ends
ARM_CLEARANCE = "/arm_clearance"  # JSON, every CLEARANCE_EVERY steps (with obstacles)
CONTACTS = "/contacts"  # JSON, every step the arm touches a solid obstacle, and the step after
ROBOT_DESCRIPTION = "/robot_description"  # JSON std_msgs/String {"data": URDF text}, at t = 0
REFERENCE_PATH = "/reference_path"  # foxglove.SceneUpdate: the schedule's path, at t = 0
TRAIL = "/ee/trail"  # foxglove.SceneUpdate: the TCP's path of the last 5 s, every TRAIL_EVERY

EVERY_STEP = (JOINT_STATES, EE_POSE, EE_REFERENCE, CONTROLLER)
STIFFNESS_EVERY = 10  # 100 Hz at 1 ms
TF_EVERY = 10
OBSTACLES_EVERY = 20  # 50 Hz at 1 ms
CLEARANCE_EVERY = 10  # 100 Hz at 1 ms
TRAIL_EVERY = 100  # 10 Hz at 1 ms: the TCP's trail, the last TRAIL_POINTS every TRAIL_STEP steps
TRAIL_STEP, TRAIL_POINTS = 50, 100  # 5 s at 1 ms
REFERENCE_POINTS = 500  # the reference's path at most: the schedule's samples, thinned
ELLIPSOID_EVERY = 50  # 20 Hz at 1 ms (a multiple of STIFFNESS_EVERY: same stamps as /stiffness)
ELLIPSOID_SCALE = 1e-4  # m: the ellipsoid's diameter along a principal axis per N/m of K_P
FRAME = "wam_base"
METADATA = "vic"  # the metadata record: scenario, versions, hashes, stop reason, summary
UNFINISHED = "unfinished: the log was not closed (vic-run recover finishes it)"  # until it is

# FMU outputs with a topic of their own; every other Float64 output goes to /controller.
# (The FMU's tau is logged as the torque the plant applied: /joint_states effort and
# /controller tau.)
ROUTED = {"tau": JOINT_STATES, "ee_pos": EE_POSE, "ee_quat": EE_POSE, "ref_pos": EE_REFERENCE,
          "ref_quat": EE_REFERENCE, "stiffness_pos": STIFFNESS, "stiffness_ori": STIFFNESS}


def controller_fields() -> list[str]:
    """The FMU outputs that /controller carries, in the table's order."""
    return [v.name for v in contract.outputs("Float64") if v.name not in ROUTED]


def controller_columns(n_joints: int) -> list[tuple[str, str, slice]]:
    """/controller's fields (vic.Controller but its time and mode) for a robot of n_joints:
    name, kind (double, doubles or bool) and where it sits in the row (vic.cosim.row). tau
    is the applied torque, always an array; an FMU output of one value is a double."""
    sl = layout(n_joints)
    fields = [("tau", "doubles", sl["applied"])]
    for name in controller_fields():
        part = sl[name]
        fields.append((name, "doubles" if part.stop - part.start > 1 else "double", part))
    return fields + [("saturated", "bool", sl["saturated"]), ("paused", "bool", sl["paused"])]


STIFFNESS_SCHEMA = {
    "type": "object",
    "properties": {
        "time": {"type": "number"},
        "position": {"type": "array", "items": {"type": "number"}, "description": "N/m, row-major"},
        "orientation": {"type": "array", "items": {"type": "number"},
                        "description": "N m/rad, row-major"},
        "position_column_norms": {"type": "array", "items": {"type": "number"}},
        "orientation_column_norms": {"type": "array", "items": {"type": "number"}},
    },
}
PUSH_SCHEMA = {
    "type": "object",
    "properties": {
        "time": {"type": "number"}, "link": {"type": "string"}, "active": {"type": "boolean"},
        "force": {"type": "array", "items": {"type": "number"}},
        "torque": {"type": "array", "items": {"type": "number"}},
    },
}
ROBOT_DESCRIPTION_SCHEMA = {"type": "object", "properties": {"data": {"type": "string"}}}
# the name the viewers' URDF layers look for on a topic (std_msgs/String: its one field, data)
ROBOT_DESCRIPTION_SCHEMA_NAME = "std_msgs/String"
CONTACTS_SCHEMA = {
    "type": "object",
    "properties": {
        "time": {"type": "number"},
        "obstacles": {"type": "array", "items": {"type": "string"}},
        "force": {"type": "array", "items": {"type": "number"},
                  "description": "N, per obstacle: the normal force between it and the arm"},
    },
}
ARM_CLEARANCE_SCHEMA = {
    "type": "object",
    "properties": {
        "time": {"type": "number"},
        "obstacles": {"type": "array", "items": {"type": "string"}},
        "distance": {"type": "array", "items": {"type": "number"},
                     "description": "m, per obstacle: the whole arm's clearance (negative: inside)"},
        "part": {"type": "array", "items": {"type": "string"},
                 "description": "per obstacle: the closest link, or glass"},
        "active": {"type": "array", "items": {"type": "boolean"}},
    },
}
