"""The viewer layout of a run's log (docs/foxglove_layout.json for the WAM; docs/log.md), in the
format Foxglove's exported layouts and Lichtblick read: panels by id in `configById`, and a
`layout` tree of binary splits naming them.

    vic-run layout        rewrites docs/foxglove_layout.json of the checkout

The 3D panel shows the arm (the URDF layer on /robot_description, posed by /tf), the TCP and
reference poses, the reference's path and the TCP's trail, the obstacles and the stiffness ellipsoid at
the TCP, framed on the robot's reach. The plots: the stiffness's column norms (Fig. 5), the
TCP against the reference per axis, the obstacle activations and the energy tank. Every plot
path plots by receive time (vic's messages have no header stamp: a plot by header stamp
stays empty).
"""

from __future__ import annotations

import json
from pathlib import Path

from vic.logs import topics as T
from vic.model.robots import WAM, Robot

FILE = Path("docs") / "foxglove_layout.json"  # in the checkout


def _plot(title: str, series: list[tuple[str, str]]) -> dict:
    return {"foxglovePanelTitle": title,
            "paths": [{"value": path, "label": label, "enabled": True,
                       "timestampMethod": "receiveTime"} for path, label in series],
            "showLegend": True, "legendDisplay": "floating", "showPlotValuesInLegend": False,
            "showXAxisLabels": True, "showYAxisLabels": True, "isSynced": True,
            "xAxisVal": "timestamp", "sidebarDimension": 240}


def _scene(title: str, base_link: str, reach: float) -> dict:
    """The 3D panel, its camera looking at the robot's reach from 45 degrees up and aside."""
    return {
        "foxglovePanelTitle": title,
        "followMode": "follow-pose", "followTf": base_link,
        "cameraState": {"distance": round(1.9 * reach, 3), "perspective": True, "phi": 60,
                        "thetaOffset": 45, "target": [0, 0, 0], "targetOrientation": [0, 0, 0, 1],
                        "targetOffset": [0.3 * reach, 0, 0.25 * reach], "fovy": 45,
                        "near": 0.01, "far": 5000},
        "scene": {"transforms": {"showLabel": False, "axisScale": 0.1, "lineWidth": 0}},
        "layers": {
            "grid": {"layerId": "foxglove.Grid", "visible": True, "frameId": base_link,
                     "size": 2, "divisions": 20, "lineWidth": 1, "color": "#248eff50",
                     "position": [0, 0, 0], "rotation": [0, 0, 0], "order": 1},
            "robot": {"layerId": "foxglove.Urdf", "visible": True, "sourceType": "topic",
                      "topic": T.ROBOT_DESCRIPTION, "displayMode": "auto", "order": 2}},
        "topics": {T.ROBOT_DESCRIPTION: {"visible": True},
                   T.EE_POSE: {"visible": True, "type": "axis", "axisScale": 0.15},
                   T.EE_REFERENCE: {"visible": True, "type": "axis", "axisScale": 0.1},
                   T.REFERENCE_PATH: {"visible": True},
                   T.TRAIL: {"visible": True},
                   T.OBSTACLES: {"visible": True},
                   T.STIFFNESS_ELLIPSOID: {"visible": True}},
        "transforms": {}, "publish": {"type": "point"}, "imageMode": {}}


def _split(first, second, direction: str, percent: float = 50.0) -> dict:
    return {"first": first, "second": second, "direction": direction,
            "splitPercentage": percent}


def layout_for(title: str, base_link: str, reach: float) -> dict:
    """The layout of a robot called `title` whose base frame is `base_link` and whose reach
    is `reach` (m)."""
    plots = {
        "kp_position": _plot("K_P position column norms (N/m)", [
            (f"{T.STIFFNESS}.position_column_norms[{i}]", f"column {a}")
            for i, a in enumerate("xyz")]),
        "kp_orientation": _plot("K_P orientation column norms (N m/rad)", [
            (f"{T.STIFFNESS}.orientation_column_norms[{i}]", f"column {a}")
            for i, a in enumerate("xyz")]),
        "activation": _plot("obstacle activation lambda", [
            (f"{T.CONTROLLER}.lambda[{k}]", f"obstacle {k + 1}") for k in range(3)]),
        "tank": _plot("energy tank (J)", [(f"{T.CONTROLLER}.tank_energy", "energy")]),
        **{f"tcp_{a}": _plot(f"TCP {a} against the reference (m)", [
            (f"{T.EE_POSE}.pose.position.{a}", "performed"),
            (f"{T.EE_REFERENCE}.pose.position.{a}", "reference")]) for a in "xyz"}}
    ids = {name: f"Plot!{name}" for name in plots}
    left = _split(_split(ids["kp_position"], ids["kp_orientation"], "column"),
                  _split(ids["activation"], ids["tank"], "column"), "column")
    right = _split(ids["tcp_x"], _split(ids["tcp_y"], ids["tcp_z"], "column"), "column", 33.3)
    return {
        "configById": {"3D!scene": _scene(f"{title}, reference, obstacles and stiffness",
                                          base_link, reach),
                       **{ids[name]: config for name, config in plots.items()}},
        "globalVariables": {}, "userNodes": {}, "playbackConfig": {"speed": 1},
        "layout": _split("3D!scene", _split(left, right, "row"), "row", 50)}


def layout(robot: Robot = WAM) -> dict:
    """The layout for logs of `robot`."""
    return layout_for(robot.title, robot.base_link, robot.reach)


def text(robot: Robot = WAM) -> str:
    return json.dumps(layout(robot), indent=2) + "\n"


def panel_ids(data: dict) -> list[str]:
    """The ids the `layout` tree of a layout names, in its order."""
    def walk(node):
        return [node] if isinstance(node, str) else walk(node["first"]) + walk(node["second"])
    return walk(data["layout"])
