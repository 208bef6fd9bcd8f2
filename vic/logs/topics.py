"""The log's topics, their schemas and rates (docs/log.md), shared by writer and reader."""

JOINT_STATES = "/joint_states"  # foxglove.JointStates, every control step
EE_POSE = "/ee/pose"  # foxglove.PoseInFrame, every control step
EE_REFERENCE = "/ee/reference"  # foxglove.PoseInFrame, every control step
CONTROLLER = "/controller"  # JSON, every control step
STIFFNESS = "/stiffness"  # JSON, every STIFFNESS_EVERY steps
TF = "/tf"  # foxglove.FrameTransforms, every TF_EVERY steps
OBSTACLES = "/obstacles"  # foxglove.SceneUpdate, every OBSTACLES_EVERY steps
PUSHES = "/pushes"  # JSON, when a push starts and when it ends
ROBOT_DESCRIPTION = "/robot_description"  # JSON {"data": URDF text}, once at t = 0

EVERY_STEP = (JOINT_STATES, EE_POSE, EE_REFERENCE, CONTROLLER)
STIFFNESS_EVERY = 10  # 100 Hz at 1 ms
TF_EVERY = 10
OBSTACLES_EVERY = 20  # 50 Hz at 1 ms
FRAME = "wam_base"
METADATA = "vic"  # the metadata record: scenario, versions, hashes, stop reason, summary

CONTROLLER_SCHEMA = {
    "type": "object",
    "properties": {
        "time": {"type": "number", "description": "s"},
        "phase": {"type": "number", "description": "reference time t_k of Eq. (14), s"},
        "mode": {"type": "integer"},
        "tau": {"type": "array", "items": {"type": "number"}, "description": "N m, applied"},
        "wrench": {"type": "array", "items": {"type": "number"}},
        "tau_null": {"type": "array", "items": {"type": "number"}},
        "lambda": {"type": "array", "items": {"type": "number"}},
        "alpha": {"type": "array", "items": {"type": "number"}},
        "saturated": {"type": "boolean"},
        "paused": {"type": "boolean"},
    },
}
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
