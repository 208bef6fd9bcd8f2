"""What a warm run needs of the symbolic model without building it or importing CasADi: the
links' frame function (serialized CasADi, which the log's writer process evaluates), kept
in vic's cache under `model_key()`: the URDF, the model's code and CasADi's version."""

from __future__ import annotations

import functools
import hashlib
import json
from importlib import metadata
from pathlib import Path

from vic import cache
from vic.model.robots import WAM


@functools.cache
def model_key(robot=WAM) -> str:
    """A digest of what the model of `robot` is made from: its URDF and links, the model's
    code and CasADi's version."""
    digest = hashlib.sha256(metadata.version("casadi").encode())
    digest.update(robot.urdf.read_bytes() + f"{robot.base_link} {robot.tool_link}".encode())
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def link_frames(robot=WAM) -> tuple[list[str], str]:
    """The links of the chain to the tool (child order) and `ArmModel.link_frames`,
    serialized (casadi.Function.deserialize restores it)."""
    path = cache.folder("model") / f"link_frames-{model_key(robot)}.json"
    if not path.exists():
        from vic.model.arm import model_of

        model = model_of(robot)
        write(path, {"links": [j.child for j in model.chain.joints],
                      "function": model.link_frames.serialize()})
    data = json.loads(path.read_text())
    return data["links"], data["function"]


def write(path: Path, data: dict) -> None:
    """`data` as JSON at `path`, whole or not at all."""
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(data))
    partial.replace(path)  # never half a file under the final name
