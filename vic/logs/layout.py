"""The Foxglove layout shipped with vic (docs/foxglove_layout.json), built with foxglove.layouts.

    vic-run layout        rewrites docs/foxglove_layout.json of the checkout

It shows the arm (the URDF from /robot_description, posed by /tf), the TCP and reference
poses, the obstacles and the stiffness ellipsoid at the TCP in 3D, the stiffness column norms (Fig. 5), the TCP against the
reference per axis, and the obstacle activations.
"""

from __future__ import annotations

import json
from pathlib import Path

import foxglove.layouts as fl

from vic.logs import topics as T
from vic.model.robots import WAM, Robot

FILE = Path("docs") / "foxglove_layout.json"  # in the checkout


def _plot(title: str, series: list[tuple[str, str]]) -> fl.PlotPanel:
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=[fl.PlotSeries(value=path, label=label, enabled=True) for path, label in series],
        show_legend=True, is_synced=True, x_axis_val="timestamp"))


def layout(robot: Robot = WAM) -> fl.Layout:
    """The layout for logs of `robot` (its base frame is the scene's)."""
    scene = fl.ThreeDeePanel(title=f"{robot.title}, reference, obstacles and stiffness", config=fl.ThreeDeeConfig(
        follow_tf=robot.base_link, fixed_frame=robot.base_link,
        layers={"grid": fl.BaseRendererGridLayerSettings(),
                "wam": fl.BaseRendererUrdfLayerSettings(source_type="topic",
                                                        topic=T.ROBOT_DESCRIPTION,
                                                        control_mode="transforms")},
        topics={T.EE_POSE: fl.BaseRendererPoseTopicSettings(visible=True),
                T.EE_REFERENCE: fl.BaseRendererPoseTopicSettings(visible=True),
                T.OBSTACLES: fl.BaseRendererSceneUpdateTopicSettings(visible=True),
                T.STIFFNESS_ELLIPSOID: fl.BaseRendererSceneUpdateTopicSettings(visible=True)}))
    stiffness = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=_plot("K_P position column norms (N/m)", [
            (f"{T.STIFFNESS}.position_column_norms[{i}]", f"column {a}")
            for i, a in enumerate("xyz")])),
        fl.SplitItem(content=_plot("K_P orientation column norms (N m/rad)", [
            (f"{T.STIFFNESS}.orientation_column_norms[{i}]", f"column {a}")
            for i, a in enumerate("xyz")])),
    ])
    tracking = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=_plot(f"TCP {a} against the reference (m)", [
            (f"{T.EE_POSE}.pose.position.{a}", "performed"),
            (f"{T.EE_REFERENCE}.pose.position.{a}", "reference")])) for a in "xyz"
    ] + [fl.SplitItem(content=_plot("obstacle activation lambda", [
        (f"{T.CONTROLLER}.lambda[{k}]", f"obstacle {k + 1}") for k in range(3)]))])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=2, content=scene),
        fl.SplitItem(proportion=1, content=stiffness),
        fl.SplitItem(proportion=1, content=tracking),
    ]))


def text(robot: Robot = WAM) -> str:
    return json.dumps(json.loads(layout(robot).to_json()), indent=2) + "\n"

